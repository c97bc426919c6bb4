//! Fast sweeping of |T_x| + |T_y| = 1/u_max: Gauss-Seidel over the four orderings with the
//! semi-Lagrangian 8-neighbour update (axis and diagonal moves both take one step's time).

use super::{Setup, SolveSettings, ValueGrid};
use crate::dynamics::segment_unsafe_distance;
use crate::scenario::Scenario;

/// The eight neighbour offsets.
pub(crate) const DIRS: [(i64, i64); 8] = [
    (-1, -1),
    (0, -1),
    (1, -1),
    (-1, 0),
    (1, 0),
    (-1, 1),
    (0, 1),
    (1, 1),
];

/// For every node a bit mask of the neighbour moves whose segment enters an unsafe disc.
pub(crate) fn blocked_moves(s: &Scenario, setup: &Setup) -> Vec<u8> {
    let g = setup.grid;
    let rd = s.unsafe_radius();
    let reach = rd + 1.5 * g.hx.max(g.hy);
    let mut mask = vec![0u8; g.len()];
    for o in &s.obstacles {
        // Only nodes near this obstacle can have a blocked move because of it.
        let i0 = (((o[0] - reach) / g.hx).floor().max(0.0)) as usize;
        let i1 = (((o[0] + reach) / g.hx).ceil() as usize).min(g.nx - 1);
        let j0 = (((o[1] - reach) / g.hy).floor().max(0.0)) as usize;
        let j1 = (((o[1] + reach) / g.hy).ceil() as usize).min(g.ny - 1);
        if o[0] + reach < 0.0 || o[1] + reach < 0.0 {
            continue;
        }
        for j in j0..=j1 {
            for i in i0..=i1 {
                let k = g.idx(i, j);
                if setup.unsafe_node[k] {
                    continue;
                }
                let p = g.node(i, j);
                for (b, (di, dj)) in DIRS.iter().enumerate() {
                    let (ni, nj) = (i as i64 + di, j as i64 + dj);
                    if ni < 0 || nj < 0 || ni >= g.nx as i64 || nj >= g.ny as i64 {
                        continue;
                    }
                    let q = g.node(ni as usize, nj as usize);
                    if segment_unsafe_distance(p, q, std::slice::from_ref(o), rd) < 0.0 {
                        mask[k] |= 1 << b;
                    }
                }
            }
        }
    }
    mask
}

pub(super) fn solve(s: &Scenario, settings: &SolveSettings, setup: Setup) -> ValueGrid {
    let g = setup.grid;
    let mask = blocked_moves(s, &setup);
    let mut t = setup.init.clone();
    let axis_x = g.hx / settings.u_max;
    let axis_y = g.hy / settings.u_max;
    let diag = g.hx.max(g.hy) / settings.u_max;
    let cost: [f64; 8] = [diag, axis_y, diag, axis_x, axis_x, diag, axis_y, diag];
    let (nx, ny) = (g.nx as i64, g.ny as i64);
    let mut work = 0u64;
    loop {
        let mut changed = false;
        for order in 0..4 {
            let (rev_i, rev_j) = (order & 1 == 1, order & 2 == 2);
            for jj in 0..ny {
                let j = if rev_j { ny - 1 - jj } else { jj };
                for ii in 0..nx {
                    let i = if rev_i { nx - 1 - ii } else { ii };
                    let k = (j * nx + i) as usize;
                    if setup.unsafe_node[k] {
                        continue;
                    }
                    work += 1;
                    let m = mask[k];
                    let mut best = t[k];
                    for (b, (di, dj)) in DIRS.iter().enumerate() {
                        let (ni, nj) = (i + di, j + dj);
                        if ni < 0 || nj < 0 || ni >= nx || nj >= ny || m & (1 << b) != 0 {
                            continue;
                        }
                        let cand = t[(nj * nx + ni) as usize] + cost[b];
                        if cand < best {
                            best = cand;
                        }
                    }
                    if best < t[k] - 1e-12 {
                        t[k] = best;
                        changed = true;
                    }
                }
            }
        }
        if !changed {
            break;
        }
    }
    ValueGrid {
        grid: g,
        values: t,
        work,
    }
}
