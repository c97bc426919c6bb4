//! Grid HJR ("conventional HJR"): minimum-time reach-avoid value T(x) on a node grid, by a
//! level-set PDE solver or by fast sweeping, and the optimal-control lookup.

mod levelset;
mod policy;
mod sweep;

pub use policy::{
    BOX_CANDIDATES, HjrPolicy, PolicySettings, StallGuard, TimeField, box_control, box_ring,
};

use crate::dynamics::{chebyshev_time_to_disc, segment_unsafe_distance, unsafe_distance};
use crate::scenario::{Point, Scenario};
use serde::{Deserialize, Serialize};

/// Which grid method solves for T.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
#[cfg_attr(not(target_arch = "wasm32"), derive(clap::ValueEnum))]
#[cfg_attr(not(target_arch = "wasm32"), value(rename_all = "lower"))]
pub enum Method {
    /// Time-dependent HJ PDE with the level-set toolbox scheme (Godunov or Lax-Friedrichs flux,
    /// ENO2/WENO5, TVD-RK).
    Levelset,
    /// Fast sweeping (Gauss-Seidel, 4 orderings) of the steady equation, semi-Lagrangian 8-neighbour
    /// update, exact for box control in free space.
    Sweep,
}

crate::names!(Method, "method", {
    Levelset => "levelset",
    Sweep => "sweep",
});

/// Spatial derivative approximation of the level-set method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Spatial {
    /// Second-order essentially non-oscillatory upwind differences.
    Eno2,
    /// Fifth-order weighted ENO (Jiang–Peng).
    Weno5,
}

/// Time integrator of the level-set method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Temporal {
    /// TVD Runge–Kutta of order 2 (Heun).
    Rk2,
    /// TVD Runge–Kutta of order 3 (Shu–Osher).
    Rk3,
}

/// Numerical Hamiltonian of the level-set method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Flux {
    /// Lax-Friedrichs with α = u_max per axis (ToolboxLS / hj_reachability). For this
    /// Hamiltonian it equals Godunov except at local minima along an axis, where its dissipation
    /// pushes the value up: fronts crawl along channels one or two cells wide.
    LaxFriedrichs,
    /// Godunov: the exact upwind flux of the separable H = u_max(|p_x| + |p_y|).
    Godunov,
}

/// Why solver settings were refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SolveError {
    /// Too few or too many nodes per axis.
    #[error("`nodes` must be between 3 and 4001 per axis, got {0}")]
    Nodes(usize),
    /// CFL number outside (0, 1].
    #[error("`cfl` must be in (0, 1], got {0}")]
    Cfl(f64),
    /// Non-positive or non-finite bound.
    #[error("`{0}` must be positive and finite")]
    NonPositive(&'static str),
}

/// Settings of a grid solve. Defaults: sweep, 181 nodes, WENO5 + RK3, Godunov flux, CFL 0.5,
/// u_max 1.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SolveSettings {
    /// The method.
    pub method: Method,
    /// Nodes along the world's longer side; the shorter side gets as many as keep the cells
    /// (nearly) square ([`Grid::uniform`]). Default 181.
    pub nodes: usize,
    /// Level set: spatial scheme. Default WENO5.
    pub spatial: Spatial,
    /// Level set: time integrator. Default RK3.
    pub temporal: Temporal,
    /// Level set: numerical Hamiltonian. Default Godunov: as fast as Lax-Friedrichs and closer to
    /// the exact value in free space and beside obstacles (`scripts/compare_hj_reachability.py`,
    /// docs/method.md "Godunov by default").
    pub flux: Flux,
    /// Level set: CFL number. Default 0.5.
    pub cfl: f64,
    /// Level set: time horizon, s, at least: the solve runs to the larger of this and the longest
    /// path the grid can hold (every node once, `nx · ny · max(hx, hy) / u_max`), so that no
    /// reachable node of a large world is cut off, and stops earlier, as it always does, once
    /// the zero level set stops moving. Default 1000.
    pub max_time: f64,
    /// Control bound per axis, m/s. Default 1.
    pub u_max: f64,
}

impl Default for SolveSettings {
    fn default() -> Self {
        Self {
            method: Method::Sweep,
            nodes: 181,
            spatial: Spatial::Weno5,
            temporal: Temporal::Rk3,
            flux: Flux::Godunov,
            cfl: 0.5,
            max_time: 1000.0,
            u_max: 1.0,
        }
    }
}

impl SolveSettings {
    /// Settings for `method` with `nodes` per axis, other fields default.
    pub fn new(method: Method, nodes: usize) -> Self {
        Self {
            method,
            nodes,
            ..Self::default()
        }
    }

    /// Checks the settings.
    pub fn validate(&self) -> Result<(), SolveError> {
        if !(3..=4001).contains(&self.nodes) {
            return Err(SolveError::Nodes(self.nodes));
        }
        if !(self.cfl > 0.0 && self.cfl <= 1.0) {
            return Err(SolveError::Cfl(self.cfl));
        }
        if !(self.max_time > 0.0 && self.max_time.is_finite()) {
            return Err(SolveError::NonPositive("max_time"));
        }
        if !(self.u_max > 0.0 && self.u_max.is_finite()) {
            return Err(SolveError::NonPositive("u_max"));
        }
        Ok(())
    }
}

/// A uniform node grid over the world: x_i = i·W/(n−1), y_j = j·H/(n−1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grid {
    /// Nodes along x.
    pub nx: usize,
    /// Nodes along y.
    pub ny: usize,
    /// Spacing along x, m.
    pub hx: f64,
    /// Spacing along y, m.
    pub hy: f64,
}

impl Grid {
    /// The grid with `nodes` per axis over a world of size `world`.
    pub fn new(world: Point, nodes: usize) -> Self {
        Self::sized(world, [nodes, nodes])
    }

    /// The grid of (nearly) square cells with `nodes` along the world's longer side: the shorter
    /// side gets as many nodes as make its spacing closest to the longer side's (at least 3), so
    /// a 90 m × 30 m world at 181 nodes is 181 × 61 nodes of 0.5 m. The same as
    /// [`Grid::new`] for a square world. This is the grid of [`solve`]: a square node count
    /// over an elongated world would make the cells thin, and the level set's time step, set
    /// by the smaller spacing, as small (400 m × 20 m at 401 nodes: 1 m × 0.05 m cells).
    pub fn uniform(world: Point, nodes: usize) -> Self {
        let n = nodes.max(2);
        let (long, short) = (world[0].max(world[1]), world[0].min(world[1]));
        let ratio = if long > 0.0 { short / long } else { 1.0 };
        let m = (((n - 1) as f64 * ratio).round() as usize + 1).clamp(3.min(n), n);
        let nodes = if world[0] >= world[1] { [n, m] } else { [m, n] };
        Self::sized(world, nodes)
    }

    /// The grid of (nearly) square cells with about `n`² nodes in all, the cost of an `n` × `n`
    /// grid spread over the world's shape: the app's network field (128² nodes; a 400 m × 20 m
    /// corridor gets 569 × 29 where an `n` × `n` grid had 3.1 m × 0.16 m cells). The same as
    /// [`Grid::new`] for a square world.
    pub fn with_budget(world: Point, n: usize) -> Self {
        let (long, short) = (world[0].max(world[1]), world[0].min(world[1]));
        let aspect = if short > 0.0 && long.is_finite() {
            long / short
        } else {
            1.0
        };
        let nodes = ((n.max(2) - 1) as f64 * aspect.sqrt()).round() as usize + 1;
        Self::uniform(world, nodes.min(4001))
    }

    /// The grid of `[nx, ny]` nodes over a world of size `world` (each count at least 2).
    pub fn sized(world: Point, nodes: [usize; 2]) -> Self {
        let (nx, ny) = (nodes[0].max(2), nodes[1].max(2));
        Self {
            nx,
            ny,
            hx: world[0] / (nx - 1) as f64,
            hy: world[1] / (ny - 1) as f64,
        }
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.nx * self.ny
    }

    /// Whether the grid has no nodes (never, for a constructed grid).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Flat index of node (i, j).
    pub fn idx(&self, i: usize, j: usize) -> usize {
        j * self.nx + i
    }

    /// Position of node (i, j).
    pub fn node(&self, i: usize, j: usize) -> Point {
        [i as f64 * self.hx, j as f64 * self.hy]
    }
}

/// T at the nodes of a grid (s); `f64::INFINITY` where unsafe or unreachable.
#[derive(Debug, Clone, PartialEq)]
pub struct ValueGrid {
    /// The grid.
    pub grid: Grid,
    /// Values, row-major with y_j rows (index j·nx + i).
    pub values: Vec<f64>,
    /// Work done by the solve: node updates (sweep) or node-stage updates (level set). The
    /// deterministic cost that the modelled compute latency is built on.
    pub work: u64,
}

impl ValueGrid {
    /// Value at node (i, j).
    pub fn at(&self, i: usize, j: usize) -> f64 {
        self.values[self.grid.idx(i, j)]
    }

    /// Bilinear interpolation at `p` over the finite corners of its cell (weights renormalised);
    /// ∞ when all four corners are infinite or `p` is outside the grid.
    pub fn interpolate(&self, p: Point) -> f64 {
        let g = &self.grid;
        let fx = p[0] / g.hx;
        let fy = p[1] / g.hy;
        let (wmax, hmax) = ((g.nx - 1) as f64, (g.ny - 1) as f64);
        if !(fx >= -1e-9 && fy >= -1e-9 && fx <= wmax + 1e-9 && fy <= hmax + 1e-9) {
            return f64::INFINITY;
        }
        let fx = fx.clamp(0.0, wmax);
        let fy = fy.clamp(0.0, hmax);
        let i = (fx.floor() as usize).min(g.nx - 2);
        let j = (fy.floor() as usize).min(g.ny - 2);
        let (tx, ty) = (fx - i as f64, fy - j as f64);
        let corners = [
            (self.at(i, j), (1.0 - tx) * (1.0 - ty)),
            (self.at(i + 1, j), tx * (1.0 - ty)),
            (self.at(i, j + 1), (1.0 - tx) * ty),
            (self.at(i + 1, j + 1), tx * ty),
        ];
        let (mut sum, mut wsum) = (0.0, 0.0);
        for (v, w) in corners {
            if v.is_finite() {
                sum += v * w;
                wsum += w;
            }
        }
        if wsum > 1e-12 {
            sum / wsum
        } else if corners.iter().any(|(v, _)| v.is_finite()) {
            // `p` sits on a node or edge whose own weight is zero: take the nearest finite corner.
            corners
                .iter()
                .filter(|(v, _)| v.is_finite())
                .map(|(v, _)| *v)
                .fold(f64::INFINITY, f64::min)
        } else {
            f64::INFINITY
        }
    }

    /// An upper bound of T at `p` that is never flat: the least, over the finite corners c of
    /// p's cell, of T(c) + |p − c|∞ / u_max (go straight to the corner, then follow the plan).
    /// The policy's fallback ranks candidate steps by it where the bilinear interpolant is flat
    /// (a cell with a single finite corner).
    pub fn corner_bound(&self, p: Point, u_max: f64) -> f64 {
        let g = &self.grid;
        let fx = p[0] / g.hx;
        let fy = p[1] / g.hy;
        if !(fx > -1e-9
            && fy > -1e-9
            && fx < (g.nx - 1) as f64 + 1e-9
            && fy < (g.ny - 1) as f64 + 1e-9)
        {
            return f64::INFINITY;
        }
        let i = (fx.floor().max(0.0) as usize).min(g.nx - 2);
        let j = (fy.floor().max(0.0) as usize).min(g.ny - 2);
        let mut best = f64::INFINITY;
        for (ci, cj) in [(i, j), (i + 1, j), (i, j + 1), (i + 1, j + 1)] {
            let v = self.at(ci, cj);
            if v.is_finite() {
                let c = g.node(ci, cj);
                let d = (p[0] - c[0]).abs().max((p[1] - c[1]).abs());
                best = best.min(v + d / u_max);
            }
        }
        best
    }

    /// ∇T at `p` by central differences of the interpolant with step one grid spacing (one-sided
    /// where one side is infinite); `None` where T is infinite.
    pub fn gradient(&self, p: Point) -> Option<Point> {
        let c = self.interpolate(p);
        if !c.is_finite() {
            return None;
        }
        let h = [self.grid.hx, self.grid.hy];
        let mut g = [0.0; 2];
        for k in 0..2 {
            let mut a = p;
            let mut b = p;
            a[k] -= h[k];
            b[k] += h[k];
            let (va, vb) = (self.interpolate(a), self.interpolate(b));
            g[k] = match (va.is_finite(), vb.is_finite()) {
                (true, true) => (vb - va) / (2.0 * h[k]),
                (true, false) => (c - va) / h[k],
                (false, true) => (vb - c) / h[k],
                (false, false) => 0.0,
            };
        }
        Some(g)
    }

    /// The level set {value = `level`} as line segments, by marching squares with linear
    /// interpolation along cell edges (cells with a non-finite corner are skipped; a saddle cell
    /// is split by its centre value).
    pub fn contour(&self, level: f64) -> Vec<[Point; 2]> {
        let g = &self.grid;
        let mut out = Vec::new();
        for j in 0..g.ny.saturating_sub(1) {
            for i in 0..g.nx.saturating_sub(1) {
                // Corners counter-clockwise from (i, j).
                let c = [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)];
                let v = c.map(|(a, b)| self.at(a, b) - level);
                if v.iter().any(|x| !x.is_finite()) {
                    continue;
                }
                let p = c.map(|(a, b)| g.node(a, b));
                let mut cuts: Vec<(usize, Point)> = Vec::with_capacity(4);
                for e in 0..4 {
                    let (a, b) = (e, (e + 1) % 4);
                    if (v[a] < 0.0) != (v[b] < 0.0) {
                        let t = v[a] / (v[a] - v[b]);
                        cuts.push((
                            e,
                            [
                                p[a][0] + t * (p[b][0] - p[a][0]),
                                p[a][1] + t * (p[b][1] - p[a][1]),
                            ],
                        ));
                    }
                }
                match cuts.len() {
                    2 => out.push([cuts[0].1, cuts[1].1]),
                    4 => {
                        // Saddle: pair the edges so that the centre's sign is kept together.
                        let centre = v.iter().sum::<f64>() / 4.0;
                        if (centre < 0.0) == (v[0] < 0.0) {
                            out.push([cuts[0].1, cuts[1].1]);
                            out.push([cuts[2].1, cuts[3].1]);
                        } else {
                            out.push([cuts[0].1, cuts[3].1]);
                            out.push([cuts[1].1, cuts[2].1]);
                        }
                    }
                    _ => {}
                }
            }
        }
        out
    }

    /// Writes the documented CSV layout: one line per y_j (j = 0 first), one column per x_i, `inf`
    /// where infinite.
    pub fn to_csv(&self) -> String {
        let mut out = String::with_capacity(self.values.len() * 8);
        for j in 0..self.grid.ny {
            for i in 0..self.grid.nx {
                if i > 0 {
                    out.push(',');
                }
                let v = self.at(i, j);
                if v.is_finite() {
                    out.push_str(&format!("{v:.6}"));
                } else {
                    out.push_str("inf");
                }
            }
            out.push('\n');
        }
        out
    }
}

/// Node classes shared by both methods.
pub(crate) struct Setup {
    /// The grid.
    pub grid: Grid,
    /// Node lies inside an unsafe disc.
    pub unsafe_node: Vec<bool>,
    /// Initial T: exact values in a band at the goal, ∞ elsewhere.
    pub init: Vec<f64>,
}

/// Classifies the nodes: unsafe nodes, and the goal band (nodes within 1.5 cells of the goal disc
/// whose straight segment to the goal is clear) initialised with the exact obstacle-free time.
pub(crate) fn setup(s: &Scenario, settings: &SolveSettings) -> Setup {
    let grid = Grid::uniform(s.world, settings.nodes);
    let rd = s.unsafe_radius();
    let band = 1.5 * grid.hx.max(grid.hy);
    let mut unsafe_node = vec![false; grid.len()];
    let mut init = vec![f64::INFINITY; grid.len()];
    for j in 0..grid.ny {
        for i in 0..grid.nx {
            let p = grid.node(i, j);
            let k = grid.idx(i, j);
            if unsafe_distance(p, &s.obstacles, rd) < 0.0 {
                unsafe_node[k] = true;
                continue;
            }
            let g = crate::scenario::dist(p, s.goal) - s.goal_radius;
            if g <= band && segment_unsafe_distance(p, s.goal, &s.obstacles, rd) >= 0.0 {
                init[k] = chebyshev_time_to_disc(p, s.goal, s.goal_radius, settings.u_max);
            }
        }
    }
    Setup {
        grid,
        unsafe_node,
        init,
    }
}

/// Solves for T on the grid of `settings` with the chosen method.
///
/// ```
/// use neurohjr::hjr::{Method, SolveSettings, solve};
/// use neurohjr::Scenario;
/// // No obstacles: the minimum time under box control is the Chebyshev distance to the goal
/// // disc, (40 − 1) − 0.5 = 38.5 s from the start.
/// let t = solve(&Scenario::default(), &SolveSettings::new(Method::Sweep, 91)).unwrap();
/// assert!((t.interpolate([1.0, 1.0]) - 38.5).abs() < 0.3);
/// ```
pub fn solve(s: &Scenario, settings: &SolveSettings) -> Result<ValueGrid, SolveError> {
    settings.validate()?;
    let setup = setup(s, settings);
    Ok(match settings.method {
        Method::Sweep => sweep::solve(s, settings, setup),
        Method::Levelset => levelset::solve(s, settings, setup),
    })
}
