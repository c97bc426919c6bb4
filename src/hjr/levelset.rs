//! Level-set solver of the reach-avoid HJ PDE φ_τ + u_max(|φ_x| + |φ_y|) = 0, φ ← max(φ, −l)
//! after each step, with walls (no motion) deep inside the unsafe discs: Lax-Friedrichs
//! Hamiltonian, ENO2/WENO5 upwind derivatives, TVD-RK2/3, CFL step. T(x) is the first time the
//! zero level set reaches x.

use super::sweep::DIRS;
use super::{Flux, Setup, SolveSettings, Spatial, Temporal, ValueGrid};
use crate::dynamics::{chebyshev_time_to_disc, goal_distance, unsafe_distance};
use crate::scenario::Scenario;

/// Ghost cells on each side (WENO5 needs three).
const GHOST: usize = 3;

/// Nodes deeper inside an unsafe disc than this many cells, nodes inside two or more discs, and
/// the edge nodes inside a disc that overhangs the world's edge are wall nodes ([`Scheme::Wall`]);
/// the shallower rim keeps the obstacle clamp φ ≥ −l, which
/// carries the disc's edge between nodes. Measured (docs/method.md, "Walls inside the discs"):
/// 1 and 1.5 cells cost accuracy beside every disc (the wall's staircase), 2.5 and 3 let the
/// front creep through the `wall` world at 121 nodes or spike beside single discs.
const CORE_DEPTH: f64 = 2.0;

/// How a node's rate is computed.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Scheme {
    /// WENO5 derivatives (the default).
    Weno5,
    /// ENO2 derivatives (`Spatial::Eno2`).
    Eno2,
    /// A wall node: no rate (0).
    Wall,
}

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
    /// Per padded node, how its rate is computed: [`Scheme`]. A wall node ([`Scheme::Wall`],
    /// [`CORE_DEPTH`]) has no rate and its value is never evolved: before every stage it is
    /// filled from the free side along each axis, rising into the wall like the
    /// ghost cells at the world's edge ([`Field::fill_walls`]), so the front cannot enter —
    /// the vehicle may not move there, a state constraint — and the value beside a wall stays
    /// a time to go. With the clamp alone the disc's inside holds φ = −l, the depth, which a
    /// node behind the disc reads as nearly reached: WENO5 against that let the front creep
    /// through a wall of overlapping discs, and ENO2 inside the discs instead costs accuracy
    /// beside every disc (docs/method.md, "Alternatives considered").
    scheme: Vec<Scheme>,
    /// Per interior row, its runs of nodes of one scheme as (first, end) padded columns,
    /// half-open, and the scheme ([`Field::find_walls`]), so that a stage does not rescan them.
    spans: Vec<Vec<(usize, usize, Scheme)>>,
    /// The wall runs along rows and along columns ([`WallRun`]); both empty without walls.
    runs_x: Vec<WallRun>,
    runs_y: Vec<WallRun>,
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

    /// Fills the wall nodes of `p` (the field the x-stencils read) along rows and, where there
    /// are walls, those of `py` (the same field for the y-stencils, written beside `p` by
    /// [`Field::stage`]) along columns; then the ghost cells of both. Each run of wall nodes
    /// between two free nodes is filled half from each end, from the end's value rising by its
    /// last difference per cell, never below it (the ghost rule): from outside, a wall looks
    /// like the world's edge, so no stencil reads across it.
    fn fill_walls(&self, p: &mut [f64], py: Option<&mut [f64]>) {
        for r in &self.runs_x {
            r.fill(p);
        }
        self.fill_ghosts(p);
        if let Some(py) = py {
            for r in &self.runs_y {
                r.fill(py);
            }
            self.fill_ghosts(py);
        }
    }

    /// Finds the wall runs of [`Self::scheme`] along rows and columns, and each row's
    /// [`Self::spans`].
    fn find_walls(&mut self) {
        let (pw, nx, ny) = (self.pw, self.nx, self.ny);
        self.spans = (GHOST..GHOST + ny)
            .map(|jp| {
                let at = |i: usize| self.scheme[jp * pw + i];
                let mut spans = Vec::new();
                let mut i = GHOST;
                while i < GHOST + nx {
                    let mut end = i + 1;
                    while end < GHOST + nx && at(end) == at(i) {
                        end += 1;
                    }
                    spans.push((i, end, at(i)));
                    i = end;
                }
                spans
            })
            .collect();
        let runs_x = WallRun::find(&self.scheme, ny, nx, 1, |j, i| self.pidx(i, j));
        let runs_y = WallRun::find(&self.scheme, nx, ny, pw, |i, j| self.pidx(i, j));
        (self.runs_x, self.runs_y) = (runs_x, runs_y);
    }

    /// One TVD-RK stage: at the interior nodes of the padded field `p` (ghosts already
    /// filled), the right-hand side L(p) = −Ĥ(p⁻, p⁺), then `out` = `kind`'s combination of `phi`
    /// (the step's start), `p` and dt·L. With the obstacle term `obst` (the step's last stage),
    /// `out` is then clamped from below by it and from above by `phi` (the tube). Only the
    /// interior of `out` is written (its ghosts are filled afterwards), and of `out_y` if given.
    /// Rows are independent, so natively they are split over the cores, one parallel section a
    /// stage.
    #[allow(clippy::too_many_arguments)]
    fn stage(
        &self,
        p: &[f64],
        py: &[f64],
        phi: &[f64],
        obst: Option<&[f64]>,
        kind: Stage,
        out: &mut [f64],
        out_y: Option<&mut [f64]>,
    ) {
        let (pw, nx, ny) = (self.pw, self.nx, self.ny);
        let ih = (1.0 / self.hx, 1.0 / self.hy);
        let (u, flux, wide, dt) = (self.u_max, self.flux, self.wide, self.dt);
        for_rows(out, out_y, pw, |jp, row| {
            if !(GHOST..GHOST + ny).contains(&jp) {
                return;
            }
            let base = jp * pw;
            // −Ĥ into the row's interior, over runs of nodes of one scheme, one loop per scheme,
            // so that each is branch-free over its run and vectorises; wall nodes get rate 0
            // (their values are filled, never evolved).
            for &(i, end, kind) in &self.spans[jp - GHOST] {
                if kind == Scheme::Wall {
                    row[i..end].fill(0.0);
                    continue;
                }
                let r = Run {
                    p,
                    py,
                    ih,
                    base,
                    pw,
                    cols: (i, end),
                    u,
                    weno: kind == Scheme::Weno5,
                    flux,
                };
                rate_run(wide, r, row);
            }
            let k0 = base + GHOST;
            let (phi, p) = (&phi[k0..][..nx], &p[k0..][..nx]);
            let row = &mut row[GHOST..][..nx];
            // One loop per stage kind (a match inside the loop kept it scalar).
            let nodes = row.iter_mut().zip(p).zip(phi);
            match kind {
                Stage::Euler => nodes.for_each(|((v, &p), _)| *v = p + dt * *v),
                Stage::Blend(a, b) => {
                    nodes.for_each(|((v, &p), &f)| *v = a * f + b * (p + dt * *v))
                }
                Stage::Third => {
                    nodes.for_each(|((v, &p), &f)| *v = f / 3.0 + 2.0 / 3.0 * (p + dt * *v));
                }
            }
            // The step's last stage: the obstacle clamp, then the tube (the reach set never
            // shrinks: the step's result is never above its start).
            if let Some(obst) = obst {
                for ((v, &o), &f) in row.iter_mut().zip(&obst[k0..][..nx]).zip(phi) {
                    if *v < o {
                        *v = o;
                    }
                    *v = v.min(f);
                }
            }
        });
    }
}

/// A run of wall nodes along one axis of the padded field: `len` nodes from padded index
/// `first`, `stride` apart (1 along a row, the padded width along a column), and the free node
/// that ends it on each side, if the world has one there, with the node behind that end (if it
/// is a free node of the world too).
struct WallRun {
    first: usize,
    len: usize,
    stride: usize,
    left: Option<(usize, Option<usize>)>,
    right: Option<(usize, Option<usize>)>,
}

impl WallRun {
    /// Every wall run along the `count` lines of `n` nodes of the padded `scheme`; `at(line, m)`
    /// is the padded index of the m-th node of a line.
    fn find(
        scheme: &[Scheme],
        count: usize,
        n: usize,
        stride: usize,
        at: impl Fn(usize, usize) -> usize,
    ) -> Vec<WallRun> {
        let wall = |k: usize| scheme[k] == Scheme::Wall;
        let mut runs = Vec::new();
        for line in 0..count {
            let free = |m: usize| (m < n && !wall(at(line, m))).then(|| at(line, m));
            let mut m = 0;
            while m < n {
                if !wall(at(line, m)) {
                    m += 1;
                    continue;
                }
                let s = m;
                while m < n && wall(at(line, m)) {
                    m += 1;
                }
                let left = s
                    .checked_sub(1)
                    .map(|a| (at(line, a), a.checked_sub(1).and_then(free)));
                let right = (m < n).then(|| (at(line, m), free(m + 1)));
                runs.push(WallRun {
                    first: at(line, s),
                    len: m - s,
                    stride,
                    left,
                    right,
                });
            }
        }
        runs
    }

    /// Fills the run in `p` from its free ends (see [`Field::fill_walls`]).
    fn fill(&self, p: &mut [f64]) {
        let (k0, n, st) = (self.first, self.len, self.stride);
        // An end's value and its rise per cell into the wall (0 without a free node behind it).
        let end = |(at, behind): (usize, Option<usize>)| {
            let a = p[at];
            (a, behind.map_or(0.0, |b| (a - p[b]).abs()))
        };
        let (left, right) = (self.left.map(end), self.right.map(end));
        let split = match (left, right) {
            (Some(_), Some(_)) => n.div_ceil(2),
            (Some(_), None) => n,
            (None, Some(_)) => 0,
            (None, None) => {
                // A whole line inside obstacles: no free node's stencil on this axis reads it;
                // any finite value keeps the wall nodes' own rates finite.
                for q in 0..n {
                    p[k0 + q * st] = 1e9;
                }
                return;
            }
        };
        if let Some((a, rise)) = left {
            for q in 0..split {
                p[k0 + q * st] = a + (q + 1) as f64 * rise;
            }
        }
        if let Some((a, rise)) = right {
            for q in split..n {
                p[k0 + q * st] = a + (n - q) as f64 * rise;
            }
        }
    }
}

/// One run of nodes of one scheme in a padded row: what [`rate_row`] reads.
#[derive(Clone, Copy)]
struct Run<'a> {
    /// The padded field the x-stencils read (ghosts and walls filled along rows).
    p: &'a [f64],
    /// The same field for the y-stencils (walls filled along columns).
    py: &'a [f64],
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
        py,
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
    let (y0, y1) = (&py[k0 - 3 * pw..][..n], &py[k0 - 2 * pw..][..n]);
    let (y2, y3) = (&py[k0 - pw..][..n], &py[k0..][..n]);
    let (y4, y5, y6) = (
        &py[k0 + pw..][..n],
        &py[k0 + 2 * pw..][..n],
        &py[k0 + 3 * pw..][..n],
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
/// natively, in order in wasm32 ([`crate::par::for_each_mut`]), and copies each row into the
/// same row of `mirror` if given (in the same task, so the copy costs no serial pass). Each row
/// is written by one call only, so the result does not depend on the split.
fn for_rows(
    data: &mut [f64],
    mirror: Option<&mut [f64]>,
    width: usize,
    f: impl Fn(usize, &mut [f64]) + Sync + Send,
) {
    const ROWS: usize = 8;
    let mirror: &mut [f64] = mirror.unwrap_or_default();
    let copy = !mirror.is_empty();
    let mut mirrored = mirror.chunks_mut(width * ROWS);
    let mut blocks: Vec<(usize, &mut [f64], &mut [f64])> = data
        .chunks_mut(width * ROWS)
        .enumerate()
        .map(|(b, block)| (b, block, mirrored.next().unwrap_or_default()))
        .collect();
    crate::par::for_each_mut(&mut blocks, |(b, block, m)| {
        for (r, row) in block.chunks_mut(width).enumerate() {
            f(*b * ROWS + r, row);
            if copy {
                m[r * width..][..width].copy_from_slice(row);
            }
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
///
/// Written with one division: the candidate stencils' constant denominators are multiplied
/// out (×1/6) and the weights' a_k = c_k / q_k, q_k = (β_k + ε)², are brought to the common
/// denominator q₁q₂q₃, so (Σ a_k p_k) / Σ a_k = (Σ c_k p_k Π_{m≠k} q_m) / Σ c_k Π_{m≠k} q_m.
/// The thirteen divisions of the textbook form were the solve's slowest instructions (`perf
/// annotate`); without them the `wall` world's solve at 181 nodes took 1.05 s instead of 1.33.
/// The answer is the same up to rounding. ε has a floor of 1e-40 so that the products of two q
/// stay normal numbers where every difference is zero (q ≥ 1e-80).
#[inline(always)]
fn weno5(v1: f64, v2: f64, v3: f64, v4: f64, v5: f64) -> f64 {
    const SIXTH: f64 = 1.0 / 6.0;
    const B: f64 = 13.0 / 12.0;
    let p1 = (2.0 * v1 - 7.0 * v2 + 11.0 * v3) * SIXTH;
    let p2 = (-v2 + 5.0 * v3 + 2.0 * v4) * SIXTH;
    let p3 = (2.0 * v3 + 5.0 * v4 - v5) * SIXTH;
    let s1 = B * (v1 - 2.0 * v2 + v3).powi(2) + 0.25 * (v1 - 4.0 * v2 + 3.0 * v3).powi(2);
    let s2 = B * (v2 - 2.0 * v3 + v4).powi(2) + 0.25 * (v2 - v4).powi(2);
    let s3 = B * (v3 - 2.0 * v4 + v5).powi(2) + 0.25 * (3.0 * v3 - 4.0 * v4 + v5).powi(2);
    let vmax = v1 * v1 + v2 * v2 + v3 * v3 + v4 * v4 + v5 * v5;
    let eps = 1e-6 * vmax + 1e-40;
    let (q1, q2, q3) = ((s1 + eps).powi(2), (s2 + eps).powi(2), (s3 + eps).powi(2));
    let (b1, b2, b3) = (0.1 * q2 * q3, 0.6 * q1 * q3, 0.3 * q1 * q2);
    (b1 * p1 + b2 * p2 + b3 * p3) / (b1 + b2 + b3)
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
        scheme: vec![
            match settings.spatial {
                Spatial::Eno2 => Scheme::Eno2,
                Spatial::Weno5 => Scheme::Weno5,
            };
            pw * ph
        ],
        spans: Vec::new(),
        runs_x: Vec::new(),
        runs_y: Vec::new(),
        wide: crate::par::avx_detected(),
    };
    let rd = s.unsafe_radius();
    let h = g.hx.max(g.hy);
    let barrier = 2.0 * h;
    // Obstacle term −l (positive inside the unsafe discs), at the padded interior.
    let mut obst = vec![f64::NEG_INFINITY; pw * ph];
    let mut phi = vec![0.0; pw * ph];
    for j in 0..ny {
        for i in 0..nx {
            let p = g.node(i, j);
            let k = f.pidx(i, j);
            let l = unsafe_distance(p, &s.obstacles, rd);
            obst[k] = -l;
            // The implicit target function: the Chebyshev distance to the goal disc outside it
            // (the natural one for box control, |∇φ₀|₁ = 1), the Euclidean depth inside.
            let gd = goal_distance(p, s);
            let phi0 = if gd > 0.0 {
                chebyshev_time_to_disc(p, s.goal, s.goal_radius, 1.0)
            } else {
                gd
            };
            phi[k] = phi0.max(-l);
            // Walls: deep inside a disc, inside two (a lens, however shallow: the saddle between
            // two discs is where the front crept through), or inside a disc that overhangs the
            // world's edge and on that edge's line of nodes (the same saddle between the disc and
            // the edge: with Godunov flux the front crept along it on scenario-2, 2.1 s early;
            // walls two cells deep from the edge cost accuracy there instead, max |ΔT| 0.82 s
            // against 0.37 s on scenario-1 at 181 nodes).
            let (mut count, mut overhang) = (0, false);
            for c in &s.obstacles {
                if (p[0] - c[0]).hypot(p[1] - c[1]) < rd {
                    count += 1;
                    // Per edge: the disc crosses it and the node is on it.
                    let near = |centre: f64, at: f64, edge: f64| {
                        (centre - edge).abs() < rd && (at - edge).abs() < 0.5 * h
                    };
                    overhang |= near(c[0], p[0], 0.0)
                        || near(c[0], p[0], s.world[0])
                        || near(c[1], p[1], 0.0)
                        || near(c[1], p[1], s.world[1]);
                }
            }
            if l < 0.0 && (-l > CORE_DEPTH * h || count >= 2 || overhang) {
                f.scheme[k] = Scheme::Wall;
                // Never reached, never clamped to (the fill sets the value).
                obst[k] = f64::INFINITY;
            }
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
    let mut t = setup.init.clone();
    for (k, v) in t.iter_mut().enumerate() {
        let (i, j) = (k % nx, k / nx);
        if v.is_infinite() && phi[f.pidx(i, j)] <= 0.0 && obst[f.pidx(i, j)] <= 0.0 {
            *v = 0.0;
        }
    }
    let dt = f.dt;
    let patience = 3.0 * h / settings.u_max;
    let mut s1 = vec![0.0; pw * ph];
    let mut s2 = vec![0.0; pw * ph];
    let mut s3 = vec![0.0; pw * ph];
    // With walls, each stage's field has a copy for the y-stencils (walls filled along
    // columns); without, the y-stencils read the field itself.
    f.find_walls();
    let walls = !f.runs_x.is_empty();
    let copy = |on: bool| if on { vec![0.0; pw * ph] } else { Vec::new() };
    let (mut phi_y, mut s1_y) = (copy(walls), copy(walls));
    let (mut s2_y, mut s3_y) = (copy(walls), copy(walls));
    if walls {
        phi_y.copy_from_slice(&phi);
    }
    // The field the y-stencils read: its copy, or itself.
    fn y<'a>(copy: &'a [f64], field: &'a [f64]) -> &'a [f64] {
        if copy.is_empty() { field } else { copy }
    }
    fn some(v: &mut [f64]) -> Option<&mut [f64]> {
        (!v.is_empty()).then_some(v)
    }
    let mut tau = 0.0;
    let mut last_change = 0.0;
    let mut work = 0u64;
    let interior = (nx * ny) as u64;
    // The horizon: no path on the grid is longer than every node once (the solve stops long
    // before, when nothing arrives for `patience`; the bound only keeps a 1000 m world's far
    // nodes from being cut off at a fixed horizon).
    let horizon = settings
        .max_time
        .max((nx * ny) as f64 * g.hx.max(g.hy) / settings.u_max);
    while tau < horizon && tau - last_change <= patience {
        // The obstacle clamp after the step's last stage only, as hj_reachability's value
        // postprocessor (clamping every stage as well: mean |ΔT| beside the discs within 2 %,
        // the `wall` world's max 0.89 s against 0.49 s at 181 nodes).
        let last = Some(obst.as_slice());
        f.fill_walls(&mut phi, some(&mut phi_y));
        f.stage(
            &phi,
            y(&phi_y, &phi),
            &phi,
            None,
            Stage::Euler,
            &mut s1,
            some(&mut s1_y),
        );
        f.fill_walls(&mut s1, some(&mut s1_y));
        // The last stage writes the step's result (clamped, the tube applied) and its y-copy
        // into scratch fields, which then trade places with φ: `old` is the step's start.
        let old = match settings.temporal {
            Temporal::Rk2 => {
                let s1y = y(&s1_y, &s1);
                let blend = Stage::Blend(0.5, 0.5);
                f.stage(&s1, s1y, &phi, last, blend, &mut s2, some(&mut s2_y));
                work += 2 * interior;
                std::mem::swap(&mut phi, &mut s2);
                std::mem::swap(&mut phi_y, &mut s2_y);
                &s2
            }
            Temporal::Rk3 => {
                let s1y = y(&s1_y, &s1);
                let blend = Stage::Blend(0.75, 0.25);
                f.stage(&s1, s1y, &phi, None, blend, &mut s2, some(&mut s2_y));
                f.fill_walls(&mut s2, some(&mut s2_y));
                let s2y = y(&s2_y, &s2);
                f.stage(&s2, s2y, &phi, last, Stage::Third, &mut s3, some(&mut s3_y));
                work += 3 * interior;
                std::mem::swap(&mut phi, &mut s3);
                std::mem::swap(&mut phi_y, &mut s3_y);
                &s3
            }
        };
        // Record first arrivals.
        for j in 0..ny {
            for i in 0..nx {
                let k = f.pidx(i, j);
                let (new, n) = (phi[k], j * nx + i);
                if new <= 0.0 && t[n].is_infinite() && obst[k] <= 0.0 {
                    let old = old[k];
                    let frac = if old > 0.0 { old / (old - new) } else { 0.0 };
                    t[n] = tau + dt * frac;
                    last_change = tau + dt;
                }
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
        let py: Vec<f64> = (0..pw * ph).map(|_| rng.random_range(-3.0..3.0)).collect();
        let base = 5 * pw;
        for weno in [true, false] {
            for flux in [Flux::LaxFriedrichs, Flux::Godunov] {
                for end in GHOST + 1..pw - GHOST {
                    let run = (GHOST, end);
                    let (mut plain, mut wide) = (vec![0.0; pw], vec![0.0; pw]);
                    let ih = (4.0, 1.0 / 0.3);
                    let r = Run {
                        p: &p,
                        py: &py,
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

    /// WENO5 as Jiang and Peng write it (a division per candidate stencil and weight; ε's
    /// floor as in [`weno5`], which only matters where every difference is below 1e-17).
    fn weno5_textbook(v1: f64, v2: f64, v3: f64, v4: f64, v5: f64) -> f64 {
        let p1 = v1 / 3.0 - 7.0 * v2 / 6.0 + 11.0 * v3 / 6.0;
        let p2 = -v2 / 6.0 + 5.0 * v3 / 6.0 + v4 / 3.0;
        let p3 = v3 / 3.0 + 5.0 * v4 / 6.0 - v5 / 6.0;
        let s1 =
            13.0 / 12.0 * (v1 - 2.0 * v2 + v3).powi(2) + 0.25 * (v1 - 4.0 * v2 + 3.0 * v3).powi(2);
        let s2 = 13.0 / 12.0 * (v2 - 2.0 * v3 + v4).powi(2) + 0.25 * (v2 - v4).powi(2);
        let s3 =
            13.0 / 12.0 * (v3 - 2.0 * v4 + v5).powi(2) + 0.25 * (3.0 * v3 - 4.0 * v4 + v5).powi(2);
        let vmax = v1 * v1 + v2 * v2 + v3 * v3 + v4 * v4 + v5 * v5;
        let eps = 1e-6 * vmax + 1e-40;
        let a1 = 0.1 / (s1 + eps).powi(2);
        let a2 = 0.6 / (s2 + eps).powi(2);
        let a3 = 0.3 / (s3 + eps).powi(2);
        (a1 * p1 + a2 * p2 + a3 * p3) / (a1 + a2 + a3)
    }

    #[test]
    fn weno5_with_one_division_is_the_textbook_reconstruction() {
        // Smooth, kinked (one difference jumps), flat, tiny and huge differences: the
        // common-denominator form agrees to rounding and stays finite.
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let mut cases: Vec<[f64; 5]> = vec![
            [0.0; 5],
            [1e-30, -1e-30, 0.0, 1e-30, 0.0],
            [1.0, 1.0, 1.0, 1.0, 1.0],
            [1.0, 1.0, 1.0, -1.0, -1.0],
            [4e9, 4e9, 1.0, 0.5, 0.5],
            [0.0, 0.0, 0.0, 0.0, 4e9],
        ];
        for _ in 0..20_000 {
            let scale = 10f64.powi(rng.random_range(-8..10));
            let mut v = [0.0; 5];
            for x in &mut v {
                *x = scale * rng.random_range(-1.0..1.0);
            }
            if rng.random_bool(0.3) {
                v[rng.random_range(0..5)] *= -50.0;
            }
            cases.push(v);
        }
        for [a, b, c, d, e] in cases {
            let (ours, book) = (weno5(a, b, c, d, e), weno5_textbook(a, b, c, d, e));
            assert!(ours.is_finite(), "{ours} at {:?}", [a, b, c, d, e]);
            let size = [a, b, c, d, e].iter().fold(0.0f64, |m, x| m.max(x.abs()));
            assert!(
                (ours - book).abs() <= 1e-12 * size,
                "{ours} against {book} at {:?}",
                [a, b, c, d, e]
            );
        }
    }

    /// A field of `nx` × `ny` interior nodes with the given wall flags (padded), its runs found.
    fn walled(nx: usize, ny: usize, wall_at: impl Fn(usize, usize) -> bool) -> Field {
        let (pw, ph) = (nx + 2 * GHOST, ny + 2 * GHOST);
        let mut f = Field {
            nx,
            ny,
            pw,
            ph,
            hx: 1.0,
            hy: 1.0,
            u_max: 1.0,
            flux: Flux::LaxFriedrichs,
            dt: 0.25,
            scheme: vec![Scheme::Weno5; pw * ph],
            spans: Vec::new(),
            runs_x: Vec::new(),
            runs_y: Vec::new(),
            wide: false,
        };
        for j in 0..ny {
            for i in 0..nx {
                if wall_at(i, j) {
                    let k = f.pidx(i, j);
                    f.scheme[k] = Scheme::Wall;
                }
            }
        }
        f.find_walls();
        f
    }

    #[test]
    fn walls_are_filled_from_their_free_ends_like_the_world_edge() {
        // Three equal rows of 12: free 0–2, wall 3–7, free 8–9, wall 10–11 (to the world's
        // edge), so each wall column is a whole line inside walls.
        let f = walled(12, 3, |i, _| (3..8).contains(&i) || i >= 10);
        let mut p = vec![f64::NAN; f.pw * f.ph];
        let free = [5.0, 4.0, 2.0, 0.0, 0.0, 0.0, 0.0, 0.0, 7.0, 8.5, 0.0, 0.0];
        for j in 0..3 {
            for (i, v) in free.iter().enumerate() {
                let k = f.pidx(i, j);
                p[k] = if f.scheme[k] == Scheme::Wall {
                    f64::INFINITY
                } else {
                    *v
                };
            }
        }
        let mut py = p.clone();
        f.fill_walls(&mut p, Some(&mut py));
        // From the left end (2, rising by |2 − 4| = 2 a cell) over the first three, from the
        // right end (7, by 1.5) over the last two; the edge run from 8.5 by 1.5.
        let want = [
            5.0, 4.0, 2.0, 4.0, 6.0, 8.0, 10.0, 8.5, 7.0, 8.5, 10.0, 11.5,
        ];
        for j in 0..3 {
            let row: Vec<f64> = (0..12).map(|i| p[f.pidx(i, j)]).collect();
            assert_eq!(row, want, "row {j}");
            for (i, v) in free.iter().enumerate() {
                let k = f.pidx(i, j);
                if f.scheme[k] == Scheme::Wall {
                    assert!(py[k].is_finite(), "column {i}: {}", py[k]);
                } else {
                    assert_eq!(py[k], *v, "a free node changed in the y-field");
                }
            }
        }
        // Ghosts filled, nothing left unset.
        assert!(p.iter().chain(&py).all(|v| v.is_finite()));
    }

    #[test]
    fn the_front_never_enters_a_wall_and_the_value_beside_it_stays_a_time() {
        // A disc in the middle of a free world: the wall nodes stay unreached and the nodes in
        // the disc's lee are reached no earlier than the way around it allows (the sweep's T,
        // less the level set's own error).
        let s = Scenario {
            obstacles: vec![[20.0, 20.0]],
            ..Scenario::default()
        };
        let settings = SolveSettings::new(super::super::Method::Levelset, 91);
        let setup = super::super::setup(&s, &settings);
        let v = solve(&s, &settings, setup);
        let sweep = super::super::solve(&s, &SolveSettings::new(super::super::Method::Sweep, 91))
            .expect("sweep");
        let g = v.grid;
        for j in 0..g.ny {
            for i in 0..g.nx {
                let p = g.node(i, j);
                let l = unsafe_distance(p, &s.obstacles, s.unsafe_radius());
                let (a, b) = (v.at(i, j), sweep.at(i, j));
                if l < 0.0 {
                    assert!(a.is_infinite(), "inside the disc at {p:?}: {a}");
                } else if b.is_finite() {
                    assert!(a > b - 1.0, "at {p:?}: {a} against the sweep's {b}");
                }
            }
        }
    }
}
