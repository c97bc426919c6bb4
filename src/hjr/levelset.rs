//! Level-set solver of the reach-avoid HJ PDE φ_τ + u_max(|φ_x| + |φ_y|) = 0, φ ← max(φ, −l):
//! Lax-Friedrichs Hamiltonian, ENO2/WENO5 upwind derivatives, TVD-RK2/3, CFL step. T(x) is the
//! first time the zero level set reaches x.

use super::sweep::DIRS;
use super::{Flux, Setup, SolveSettings, Spatial, Temporal, ValueGrid};
use crate::dynamics::{chebyshev_time_to_disc, goal_distance, unsafe_distance};
use crate::scenario::Scenario;

/// Ghost cells on each side (WENO5 needs three).
const GHOST: usize = 3;

/// How a TVD-RK stage combines the step's start φ, the stage's input p and its rate L(p).
#[derive(Clone, Copy)]
enum Stage {
    /// p + dt·L (the first stage of both schemes).
    Euler,
    /// a·φ + b·(p + dt·L) (RK2's second stage, RK3's second).
    Blend(f64, f64),
    /// φ/3 + 2/3·(p + dt·L) (RK3's third).
    Third,
}

/// A padded field's geometry and the scheme's constants.
struct Field {
    nx: usize,
    ny: usize,
    /// Padded width and height.
    pw: usize,
    ph: usize,
    hx: f64,
    hy: f64,
    u_max: f64,
    flux: Flux,
    /// Time step, s.
    dt: f64,
    /// Per padded node: updated with ENO2 — every node with `Spatial::Eno2`; with WENO5 the
    /// nodes inside an unsafe disc or a barrier, where WENO5 against the obstacle clamp's kinks
    /// is not monotone enough and lets the front creep through a wall of overlapping discs
    /// (measured, and the wider and narrower zones tried: docs/method.md, "The level set").
    eno2: Vec<bool>,
    /// The CPU has AVX: [`rate_run`] takes the AVX build of its loop.
    wide: bool,
}

impl Field {
    fn pidx(&self, i: usize, j: usize) -> usize {
        (j + GHOST) * self.pw + i + GHOST
    }

    /// Fills ghost cells by linear extrapolation away from the boundary value, never below it: the
    /// vehicle stays in the world, so nothing may flow in from outside (a plain linear
    /// extrapolation lets the front leak around a disc that overhangs the world's edge).
    fn fill_ghosts(&self, p: &mut [f64]) {
        let (pw, ph) = (self.pw, self.ph);
        for j in GHOST..GHOST + self.ny {
            let row = j * pw;
            let (a, b) = (p[row + GHOST], p[row + GHOST + 1]);
            for g in 0..GHOST {
                p[row + g] = a + (GHOST - g) as f64 * (a - b).abs();
            }
            let last = row + GHOST + self.nx - 1;
            let (a, b) = (p[last], p[last - 1]);
            for g in 1..=GHOST {
                p[last + g] = a + g as f64 * (a - b).abs();
            }
        }
        for i in 0..pw {
            let (a, b) = (p[GHOST * pw + i], p[(GHOST + 1) * pw + i]);
            for g in 0..GHOST {
                p[g * pw + i] = a + (GHOST - g) as f64 * (a - b).abs();
            }
            let last = (GHOST + self.ny - 1) * pw + i;
            let (a, b) = (p[last], p[last - pw]);
            for g in 1..=GHOST {
                p[last + g * pw] = a + g as f64 * (a - b).abs();
            }
        }
        debug_assert_eq!(p.len(), pw * ph);
    }

    /// One TVD-RK stage: at the interior nodes of the padded field `p` (ghosts already
    /// filled), the right-hand side L(p) = −Ĥ(p⁻, p⁺), then `out` = `kind`'s combination of `phi`
    /// (the step's start), `p` and dt·L, clamped from below by the obstacle term `obst`. Only
    /// the interior of `out` is written (its ghosts are filled afterwards). Rows are independent,
    /// so natively they are split over the cores, one parallel section a stage.
    fn stage(&self, p: &[f64], phi: &[f64], obst: &[f64], kind: Stage, out: &mut [f64]) {
        let (pw, nx, ny) = (self.pw, self.nx, self.ny);
        let ih = (1.0 / self.hx, 1.0 / self.hy);
        let (u, flux, wide, dt, eno2) = (self.u_max, self.flux, self.wide, self.dt, &self.eno2);
        for_rows(out, pw, |jp, row| {
            if !(GHOST..GHOST + ny).contains(&jp) {
                return;
            }
            let base = jp * pw;
            // −Ĥ into the row's interior, over runs of nodes of one scheme (ENO2 inside
            // obstacles), one loop per scheme, so that each is branch-free over its run and
            // vectorises.
            let mut i = GHOST;
            while i < GHOST + nx {
                let eno = eno2[base + i];
                let mut end = i + 1;
                while end < GHOST + nx && eno2[base + end] == eno {
                    end += 1;
                }
                let r = Run {
                    p,
                    ih,
                    base,
                    pw,
                    cols: (i, end),
                    u,
                    weno: !eno,
                    flux,
                };
                rate_run(wide, r, row);
                i = end;
            }
            let k0 = base + GHOST;
            let (phi, p, obst) = (&phi[k0..][..nx], &p[k0..][..nx], &obst[k0..][..nx]);
            let row = &mut row[GHOST..][..nx];
            for (n, v) in row.iter_mut().enumerate() {
                let next = match kind {
                    Stage::Euler => p[n] + dt * *v,
                    Stage::Blend(a, b) => a * phi[n] + b * (p[n] + dt * *v),
                    Stage::Third => phi[n] / 3.0 + 2.0 / 3.0 * (p[n] + dt * *v),
                };
                *v = if next < obst[n] { obst[n] } else { next };
            }
        });
    }
}

/// One run of nodes of one scheme in a padded row: what [`rate_row`] reads.
#[derive(Clone, Copy)]
struct Run<'a> {
    /// The padded field (ghosts filled).
    p: &'a [f64],
    /// Inverse spacings 1/hx, 1/hy.
    ih: (f64, f64),
    /// Padded index of the row's first column, and the padded width.
    base: usize,
    pw: usize,
    /// Padded columns, half-open.
    cols: (usize, usize),
    /// u_max.
    u: f64,
    /// WENO5 (else ENO2), and the numerical Hamiltonian.
    weno: bool,
    flux: Flux,
}

/// [`rate_row`] for the run's scheme and flux into `row`, through its AVX build where the CPU
/// has AVX (x86-64: four f64 lanes instead of SSE2's two). The same operations in the same
/// order either way (no fused multiply-add is enabled), so the answer is bit-for-bit the same.
fn rate_run(wide: bool, r: Run<'_>, row: &mut [f64]) {
    #[cfg(target_arch = "x86_64")]
    if wide {
        // SAFETY: `wide` is true only where the CPU has AVX ([`crate::par::avx_detected`]).
        unsafe { rate_run_avx(r, row) };
        return;
    }
    let _ = wide;
    rate_run_plain(r, row);
}

/// [`rate_run_plain`] compiled for AVX.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
fn rate_run_avx(r: Run<'_>, row: &mut [f64]) {
    rate_run_plain(r, row);
}

/// [`rate_row`] for the run's scheme and flux, for the target's baseline features.
#[inline(always)]
fn rate_run_plain(r: Run<'_>, row: &mut [f64]) {
    match (r.weno, r.flux) {
        (true, Flux::LaxFriedrichs) => rate_row::<true, true>(r, row),
        (true, Flux::Godunov) => rate_row::<true, false>(r, row),
        (false, Flux::LaxFriedrichs) => rate_row::<false, true>(r, row),
        (false, Flux::Godunov) => rate_row::<false, false>(r, row),
    }
}

/// −Ĥ at the run's padded columns of its row (WENO5 or ENO2, Lax-Friedrichs or Godunov, by the
/// const parameters), written into `row` at the same columns.
#[inline(always)]
fn rate_row<const WENO: bool, const LF: bool>(r: Run<'_>, row: &mut [f64]) {
    let Run {
        p,
        ih: (ihx, ihy),
        base,
        pw,
        cols: run,
        u,
        ..
    } = r;
    // The stencil as windows of the field, one a stencil offset, each as long as the run: the
    // loop below then reads them without bounds checks and vectorises. The backward
    // differences d_m = (φ_{k+m} − φ_{k+m−1})/h, m = −2 … 3, come from neighbouring windows.
    let (k0, n) = (base + run.0, run.1 - run.0);
    let (x0, x1, x2, x3) = (
        &p[k0 - 3..][..n],
        &p[k0 - 2..][..n],
        &p[k0 - 1..][..n],
        &p[k0..][..n],
    );
    let (x4, x5, x6) = (&p[k0 + 1..][..n], &p[k0 + 2..][..n], &p[k0 + 3..][..n]);
    let (y0, y1) = (&p[k0 - 3 * pw..][..n], &p[k0 - 2 * pw..][..n]);
    let (y2, y3) = (&p[k0 - pw..][..n], &p[k0..][..n]);
    let (y4, y5, y6) = (
        &p[k0 + pw..][..n],
        &p[k0 + 2 * pw..][..n],
        &p[k0 + 3 * pw..][..n],
    );
    let out = &mut row[run.0..run.1];
    for t in 0..n {
        let (xm, xp) = one_sided::<WENO>([
            (x1[t] - x0[t]) * ihx,
            (x2[t] - x1[t]) * ihx,
            (x3[t] - x2[t]) * ihx,
            (x4[t] - x3[t]) * ihx,
            (x5[t] - x4[t]) * ihx,
            (x6[t] - x5[t]) * ihx,
        ]);
        let (ym, yp) = one_sided::<WENO>([
            (y1[t] - y0[t]) * ihy,
            (y2[t] - y1[t]) * ihy,
            (y3[t] - y2[t]) * ihy,
            (y4[t] - y3[t]) * ihy,
            (y5[t] - y4[t]) * ihy,
            (y6[t] - y5[t]) * ihy,
        ]);
        let h = if LF {
            // Lax-Friedrichs: H(p̄) − α(p⁺ − p⁻)/2 with α = u_max on each axis.
            u * (0.5 * (xm + xp)).abs() + u * (0.5 * (ym + yp)).abs()
                - 0.5 * u * (xp - xm)
                - 0.5 * u * (yp - ym)
        } else {
            // Godunov, exact per axis for the separable H = u(|p_x| + |p_y|).
            u * godunov_abs(xm, xp) + u * godunov_abs(ym, yp)
        };
        out[t] = -h;
    }
}

/// Runs `f(row index, row)` on every `width`-long row of `data`, a few rows a task on all cores
/// natively, in order in wasm32 ([`crate::par::for_each_mut`]). Each row is written by one call
/// only, so the result does not depend on the split.
fn for_rows(data: &mut [f64], width: usize, f: impl Fn(usize, &mut [f64]) + Sync + Send) {
    const ROWS: usize = 8;
    let mut blocks: Vec<(usize, &mut [f64])> = data.chunks_mut(width * ROWS).enumerate().collect();
    crate::par::for_each_mut(&mut blocks, |(b, block)| {
        for (r, row) in block.chunks_mut(width).enumerate() {
            f(*b * ROWS + r, row);
        }
    });
}

/// Godunov flux of |p| from the left and right derivatives: min over [p⁻, p⁺] when p⁻ ≤ p⁺,
/// max over [p⁺, p⁻] otherwise.
#[inline(always)]
fn godunov_abs(pm: f64, pp: f64) -> f64 {
    if pm <= pp {
        if pm <= 0.0 && pp >= 0.0 {
            0.0
        } else {
            pm.abs().min(pp.abs())
        }
    } else {
        pm.abs().max(pp.abs())
    }
}

/// ENO selection: the argument of smaller magnitude.
#[inline(always)]
fn eno_pick(a: f64, b: f64) -> f64 {
    if a.abs() <= b.abs() { a } else { b }
}

/// One WENO5 reconstruction from five differences (Jiang–Peng weights).
#[inline(always)]
fn weno5(v1: f64, v2: f64, v3: f64, v4: f64, v5: f64) -> f64 {
    let p1 = v1 / 3.0 - 7.0 * v2 / 6.0 + 11.0 * v3 / 6.0;
    let p2 = -v2 / 6.0 + 5.0 * v3 / 6.0 + v4 / 3.0;
    let p3 = v3 / 3.0 + 5.0 * v4 / 6.0 - v5 / 6.0;
    let s1 = 13.0 / 12.0 * (v1 - 2.0 * v2 + v3).powi(2) + 0.25 * (v1 - 4.0 * v2 + 3.0 * v3).powi(2);
    let s2 = 13.0 / 12.0 * (v2 - 2.0 * v3 + v4).powi(2) + 0.25 * (v2 - v4).powi(2);
    let s3 = 13.0 / 12.0 * (v3 - 2.0 * v4 + v5).powi(2) + 0.25 * (3.0 * v3 - 4.0 * v4 + v5).powi(2);
    let vmax = v1 * v1 + v2 * v2 + v3 * v3 + v4 * v4 + v5 * v5;
    let eps = 1e-6 * vmax + 1e-99;
    let a1 = 0.1 / (s1 + eps).powi(2);
    let a2 = 0.6 / (s2 + eps).powi(2);
    let a3 = 0.3 / (s3 + eps).powi(2);
    (a1 * p1 + a2 * p2 + a3 * p3) / (a1 + a2 + a3)
}

/// Left (D⁻) and right (D⁺) derivative at a node from the six backward differences around it,
/// `d = [d₋₂, d₋₁, d₀, d₁, d₂, d₃]` (d_m = (φ_{k+m} − φ_{k+m−1})/h along the axis): WENO5 or,
/// when not `WENO`, ENO2 (which reads d₋₁ … d₂ only).
#[inline(always)]
fn one_sided<const WENO: bool>(d: [f64; 6]) -> (f64, f64) {
    let [dm2, dm1, d0, d1, d2, d3] = d;
    if WENO {
        let minus = weno5(dm2, dm1, d0, d1, d2);
        let plus = weno5(d3, d2, d1, d0, dm1);
        (minus, plus)
    } else {
        let minus = d0 + 0.5 * eno_pick(d0 - dm1, d1 - d0);
        let plus = d1 - 0.5 * eno_pick(d1 - d0, d2 - d1);
        (minus, plus)
    }
}

pub(super) fn solve(s: &Scenario, settings: &SolveSettings, setup: Setup) -> ValueGrid {
    let g = setup.grid;
    let (nx, ny) = (g.nx, g.ny);
    let pw = nx + 2 * GHOST;
    let ph = ny + 2 * GHOST;
    let mut f = Field {
        nx,
        ny,
        pw,
        ph,
        hx: g.hx,
        hy: g.hy,
        u_max: settings.u_max,
        flux: settings.flux,
        dt: settings.cfl / (settings.u_max / g.hx + settings.u_max / g.hy),
        eno2: vec![false; pw * ph],
        wide: crate::par::avx_detected(),
    };
    let rd = s.unsafe_radius();
    let barrier = 2.0 * g.hx.max(g.hy);
    // Obstacle term −l (positive inside the unsafe discs), at the padded interior.
    let mut obst = vec![f64::NEG_INFINITY; pw * ph];
    let mut phi = vec![0.0; pw * ph];
    for j in 0..ny {
        for i in 0..nx {
            let p = g.node(i, j);
            let k = f.pidx(i, j);
            let l = unsafe_distance(p, &s.obstacles, rd);
            // Inside an unsafe disc the clamp is at least a fifth of a cell: a node just inside
            // the edge has −l ≈ 0, and a barrier that low lets the non-monotone WENO/RK update
            // carry the front across thin walls. Higher barriers distort the value beside every
            // obstacle (measured against the 361-node sweep: mean |ΔT| 0.09 s at two cells,
            // 0.05 s at a fifth, like hj_reachability's 0.047 s).
            obst[k] = if l < 0.0 { (-l).max(0.1 * barrier) } else { -l };
            // The implicit target function: the Chebyshev distance to the goal disc outside it
            // (the natural one for box control, |∇φ₀|₁ = 1), the Euclidean depth inside.
            let g = goal_distance(p, s);
            let phi0 = if g > 0.0 {
                chebyshev_time_to_disc(p, s.goal, s.goal_radius, 1.0)
            } else {
                g
            };
            phi[k] = phi0.max(-l);
        }
    }
    // Thin features: where the move between two safe nodes crosses an unsafe disc (touching
    // discs, a lens between overlapping discs), the grid has no node inside the obstacle and the
    // front would leak through. Such nodes become a barrier one cell high.
    let mask = super::sweep::blocked_moves(s, &setup);
    for j in 0..ny {
        for i in 0..nx {
            let n = j * nx + i;
            if setup.unsafe_node[n] {
                continue;
            }
            let thin = DIRS.iter().enumerate().any(|(bit, &(di, dj))| {
                // Axis moves only: a diagonal between two safe nodes clips a disc rim often, and
                // marking those would inflate every obstacle by a cell.
                let (ni, nj) = (i as i64 + di, j as i64 + dj);
                (di == 0 || dj == 0)
                    && mask[n] & (1 << bit) != 0
                    && ni >= 0
                    && nj >= 0
                    && (ni as usize) < nx
                    && (nj as usize) < ny
                    && !setup.unsafe_node[nj as usize * nx + ni as usize]
            });
            if thin {
                let k = f.pidx(i, j);
                obst[k] = obst[k].max(barrier);
                phi[k] = phi[k].max(barrier);
            }
        }
    }
    // ENO2 everywhere, or (WENO5) at the obstacle nodes: inside an unsafe disc, or a barrier.
    for (e, o) in f.eno2.iter_mut().zip(&obst) {
        *e = settings.spatial == Spatial::Eno2 || *o > 0.0;
    }
    let mut t = setup.init.clone();
    for (k, v) in t.iter_mut().enumerate() {
        let (i, j) = (k % nx, k / nx);
        if v.is_infinite() && phi[f.pidx(i, j)] <= 0.0 && obst[f.pidx(i, j)] <= 0.0 {
            *v = 0.0;
        }
    }
    let dt = f.dt;
    let patience = 3.0 * g.hx.max(g.hy) / settings.u_max;
    let mut s1 = vec![0.0; pw * ph];
    let mut s2 = vec![0.0; pw * ph];
    let mut s3 = vec![0.0; pw * ph];
    let mut tau = 0.0;
    let mut last_change = 0.0;
    let mut work = 0u64;
    let interior = (nx * ny) as u64;
    while tau < settings.max_time && tau - last_change <= patience {
        f.fill_ghosts(&mut phi);
        f.stage(&phi, &phi, &obst, Stage::Euler, &mut s1);
        f.fill_ghosts(&mut s1);
        let next = match settings.temporal {
            Temporal::Rk2 => {
                f.stage(&s1, &phi, &obst, Stage::Blend(0.5, 0.5), &mut s2);
                work += 2 * interior;
                &s2
            }
            Temporal::Rk3 => {
                f.stage(&s1, &phi, &obst, Stage::Blend(0.75, 0.25), &mut s2);
                f.fill_ghosts(&mut s2);
                f.stage(&s2, &phi, &obst, Stage::Third, &mut s3);
                work += 3 * interior;
                &s3
            }
        };
        // Tube: the reach set never shrinks. Record first arrivals.
        for j in 0..ny {
            for i in 0..nx {
                let k = f.pidx(i, j);
                let new = next[k].min(phi[k]);
                let n = j * nx + i;
                if t[n].is_infinite() && new <= 0.0 && obst[k] <= 0.0 {
                    let old = phi[k];
                    let frac = if old > 0.0 { old / (old - new) } else { 0.0 };
                    t[n] = tau + dt * frac;
                    last_change = tau + dt;
                }
                phi[k] = new;
            }
        }
        tau += dt;
    }
    ValueGrid {
        grid: g,
        values: t,
        work,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    #[test]
    fn the_avx_build_of_the_rate_is_the_baseline_bit_for_bit() {
        // Every scheme and flux, on a rough random field (kinks everywhere, as beside the
        // obstacle clamp), over runs of every length up to past the vector width.
        if !crate::par::avx_detected() {
            return;
        }
        let (pw, ph) = (40, 12);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let p: Vec<f64> = (0..pw * ph).map(|_| rng.random_range(-3.0..3.0)).collect();
        let base = 5 * pw;
        for weno in [true, false] {
            for flux in [Flux::LaxFriedrichs, Flux::Godunov] {
                for end in GHOST + 1..pw - GHOST {
                    let run = (GHOST, end);
                    let (mut plain, mut wide) = (vec![0.0; pw], vec![0.0; pw]);
                    let ih = (4.0, 1.0 / 0.3);
                    let r = Run {
                        p: &p,
                        ih,
                        base,
                        pw,
                        cols: run,
                        u: 1.0,
                        weno,
                        flux,
                    };
                    rate_run(false, r, &mut plain);
                    rate_run(true, r, &mut wide);
                    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                    assert_eq!(bits(&plain), bits(&wide), "weno {weno} {flux:?} {run:?}");
                    assert!(plain[run.0..run.1].iter().all(|v| v.is_finite()));
                }
            }
        }
    }
}
