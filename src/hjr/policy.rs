//! Optimal control from a grid value: u* = −u_max·sign(∇T) with a dead band, and a one-step safety
//! check that falls back to the best safe box control.

use super::ValueGrid;
use crate::dynamics::{BoxDynamics, step_keeps_out, unsafe_distance};
use crate::scenario::Point;

/// Settings of the grid policy.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PolicySettings {
    /// Gradient components below this fraction of |∇T|₁ are treated as zero (no chatter on the
    /// diagonals). Default 0.05.
    pub dead_band: f64,
    /// How far ahead a command is judged, s: the descent check and the fallback compare T at
    /// p + max(Δt, lookahead)·u. Default 0 (one step, the grid policy). A learned T has small
    /// dips that a one-step judgement takes for minima; NeuroHJR-T judges over 2 s.
    pub lookahead: f64,
    /// With a lookahead: how far T may rise along the way (probed every 0.25 s) for a command
    /// still to count as lowering T, s. Dips of a learned T are smaller; a barrier climbs far
    /// faster, so a command that would cross one is not taken. Default 0.
    pub dip_tolerance: f64,
    /// With a [`StallGuard`]: where no command lowers T, a move whose T a lookahead on is at most
    /// this above T here counts as level, and the walk takes it rather than stopping, s.
    /// Default 0 (off: the plain policy, which stays where nothing lowers T). NeuroHJR-T: 0.1
    /// (docs/method.md).
    pub level_tolerance: f64,
    /// With a [`StallGuard`]: where the policy rocks on the spot, hold the command across the
    /// ridge of T it rocks on. Default false (the grid policy); NeuroHJR-T: true.
    pub ridge_hold: bool,
    /// Where the fallback's best of the nine [`BOX_CANDIDATES`] is to stay (every safe move
    /// climbs, or none is safe), it also tries this many directions spread evenly round the
    /// box's edge and takes the safe one that lowers T most, if any. Beside a disc whose rim the
    /// descent would cut, the nine are the tangent's neighbours 45° apart: the one inwards is
    /// unsafe, the ones outwards climb, and the vehicle stayed there for good (the grid HJR,
    /// scenario-3, run 23 of `reproduce`'s interactive preset with Godunov flux: 255 s on one
    /// spot); a direction near the tangent slides along the rim. Only where it would stay: taking
    /// a ring direction wherever none of the nine lowers T (instead of the least climb) made 5 of
    /// 150 runs rock until the timeout. Default 32; 0: the nine only (NeuroHJR-T, whose
    /// [`StallGuard`] handles its stalls).
    pub ring: usize,
}

impl Default for PolicySettings {
    fn default() -> Self {
        Self {
            dead_band: 0.05,
            lookahead: 0.0,
            dip_tolerance: 0.0,
            level_tolerance: 0.0,
            ridge_hold: false,
            ring: 32,
        }
    }
}

/// The nine candidate controls of the box: its vertices, edge midpoints and zero (unit scale).
pub const BOX_CANDIDATES: [Point; 9] = [
    [1.0, 1.0],
    [1.0, 0.0],
    [1.0, -1.0],
    [0.0, 1.0],
    [0.0, -1.0],
    [-1.0, 1.0],
    [-1.0, 0.0],
    [-1.0, -1.0],
    [0.0, 0.0],
];

/// `n` directions evenly spaced round the circle from +x, each at the full box speed (scaled
/// to |u|∞ = `u_max`): the ring the grid policy's fallback ([`PolicySettings::ring`]) and
/// NeuroHJR's one-step safety check choose from.
pub fn box_ring(n: usize, u_max: f64) -> impl Iterator<Item = Point> {
    (0..n).map(move |k| {
        let a = std::f64::consts::TAU * k as f64 / n as f64;
        let (c, s) = (a.cos(), a.sin());
        let scale = u_max / c.abs().max(s.abs());
        [c * scale, s * scale]
    })
}

/// A value grid turned into a feedback law.
#[derive(Debug, Clone)]
pub struct HjrPolicy {
    /// The value T.
    pub value: ValueGrid,
    /// Policy settings.
    pub settings: PolicySettings,
}

/// A time-to-reach value a box policy can follow: the grid's T or a learned one.
pub trait TimeField {
    /// T at `p`, s; ∞ where the goal is unreachable or `p` is outside the field.
    fn time(&self, p: Point) -> f64;
    /// ∇T at `p`, when defined.
    fn time_gradient(&self, p: Point) -> Option<Point>;
    /// A second key ranking candidates of equal T (the grid's corner bound); T itself by default.
    fn tie_break(&self, p: Point, _u_max: f64) -> f64 {
        self.time(p)
    }
}

impl TimeField for ValueGrid {
    fn time(&self, p: Point) -> f64 {
        self.interpolate(p)
    }
    fn time_gradient(&self, p: Point) -> Option<Point> {
        self.gradient(p)
    }
    fn tie_break(&self, p: Point, u_max: f64) -> f64 {
        self.corner_bound(p, u_max)
    }
}

/// u* = −u_max·sign(∇T) with the dead band, kept when it lowers T (and, with `check`, passes
/// the one-step safety check against those obstacles and that unsafe radius); otherwise the
/// (safe) candidate of [`BOX_CANDIDATES`] with the lowest T after one step. `None` where T is
/// infinite. The grid policy and NeuroHJR-T share this code.
pub fn box_control(
    field: &dyn TimeField,
    p: Point,
    check: Option<(&[Point], f64)>,
    settings: &PolicySettings,
    dynamics: &BoxDynamics,
) -> Option<Point> {
    let here = field.time(p);
    if !here.is_finite() {
        return None;
    }
    // Judged over the lookahead (no further than the goal, T away) first, then over one step
    // where no command lowers T that far ahead (a narrow passage).
    let far = horizon(settings, here, dynamics);
    let mut fallback = None;
    for ahead in [far, dynamics.dt] {
        match judge(field, p, here, ahead, check, settings, dynamics) {
            (u, true) => return Some(u),
            (u, false) => {
                fallback.get_or_insert(u);
            }
        }
        if far <= dynamics.dt {
            break;
        }
    }
    fallback
}

/// How far ahead a command is judged first where T here is `here`: the lookahead, no further
/// than the goal, at least one step, s.
fn horizon(settings: &PolicySettings, here: f64, dynamics: &BoxDynamics) -> f64 {
    settings.lookahead.min(here).max(dynamics.dt)
}

/// Where `u` takes the vehicle from `p` in `t` seconds (unclamped: the candidates are in the box).
fn along(p: Point, u: Point, t: f64) -> Point {
    [p[0] + t * u[0], p[1] + t * u[1]]
}

/// Along the way from `p` to the probe `ahead` seconds on along `u`: T never more than the dip
/// tolerance above T `here` (probed every 0.25 s; always true one step ahead).
fn no_climb(
    field: &dyn TimeField,
    p: Point,
    u: Point,
    here: f64,
    ahead: f64,
    settings: &PolicySettings,
    dynamics: &BoxDynamics,
) -> bool {
    let steps = ((ahead / 0.25).ceil() as usize).max(1);
    ahead <= dynamics.dt
        || (1..steps).all(|k| {
            let t = ahead * k as f64 / steps as f64;
            field.time(along(p, u, t)) <= here + settings.dip_tolerance
        })
}

/// [`box_control`] judged `ahead` seconds ahead: the command and whether it lowers T.
fn judge(
    field: &dyn TimeField,
    p: Point,
    here: f64,
    ahead: f64,
    check: Option<(&[Point], f64)>,
    settings: &PolicySettings,
    dynamics: &BoxDynamics,
) -> (Point, bool) {
    let probe = |u: Point| along(p, u, ahead);
    let safe = |u: Point| safe_step(p, u, check, dynamics);
    let no_climb = |u: Point| no_climb(field, p, u, here, ahead, settings, dynamics);
    if let Some(g) = field.time_gradient(p) {
        let norm = g[0].abs() + g[1].abs();
        if norm > 0.0 && norm.is_finite() {
            let band = settings.dead_band * norm;
            let comp = |c: f64| {
                if c.abs() < band {
                    0.0
                } else {
                    -dynamics.u_max * c.signum()
                }
            };
            let u = [comp(g[0]), comp(g[1])];
            let next = field.time(probe(u));
            if (u[0] != 0.0 || u[1] != 0.0) && safe(u) && next < here && no_climb(u) {
                return (u, true);
            }
        }
    }
    // Fallback: the safe candidate with the lowest value after one step, ranked by T and, among
    // equals, by the tie-break (never flat).
    let mut best: Option<((f64, f64), Point)> = None;
    for c in BOX_CANDIDATES {
        let u = [c[0] * dynamics.u_max, c[1] * dynamics.u_max];
        if !safe(u) || !no_climb(u) {
            continue;
        }
        let q = probe(u);
        let v = (field.time(q), field.tie_break(q, dynamics.u_max));
        if v.0.is_finite()
            && best.is_none_or(|(bv, _)| v.0 < bv.0 - 1e-9 || (v.0 <= bv.0 + 1e-9 && v.1 < bv.1))
        {
            best = Some((v, u));
        }
    }
    // The plain fallback would stand still (no safe move, or staying is its best): the ring
    // round the box's edge ([`PolicySettings::ring`]). Only then: where the fallback's best is a
    // move, even one that climbs, it is taken.
    if settings.ring > 0 && best.is_none_or(|(_, u)| u == [0.0, 0.0]) {
        let mut slide: Option<(f64, Point)> = None;
        for u in box_ring(settings.ring, dynamics.u_max) {
            if !safe(u) || !no_climb(u) {
                continue;
            }
            let v = field.time(probe(u));
            if v < here && slide.is_none_or(|(b, _)| v < b) {
                slide = Some((v, u));
            }
        }
        if let Some((_, u)) = slide {
            return (u, true);
        }
    }
    match best {
        Some((v, u)) => (u, v.0 < here),
        None => ([0.0, 0.0], false),
    }
}

impl HjrPolicy {
    /// Control at `p` given the obstacles known to the planner; `None` where T is infinite (the goal
    /// is unreachable from here with what is known).
    pub fn control(
        &self,
        p: Point,
        known: &[Point],
        unsafe_radius: f64,
        dynamics: &BoxDynamics,
    ) -> Option<Point> {
        box_control(
            &self.value,
            p,
            Some((known, unsafe_radius)),
            &self.settings,
            dynamics,
        )
        .or_else(|| escape(p, known, unsafe_radius, dynamics))
    }
}

/// From inside a known unsafe disc deep enough that the grid's T is ∞ all round (a disc sensed
/// only once the vehicle was well in it: a sensor range under a step), the direction of
/// [`box_ring`] that gets out fastest; `None` outside the discs (T is ∞ there because the goal is
/// unreachable). Without it the grid HJR called such a run unreachable (ρ = 0 on scenario-2).
fn escape(p: Point, known: &[Point], rd: f64, dynamics: &BoxDynamics) -> Option<Point> {
    let here = unsafe_distance(p, known, rd);
    if here >= -INSIDE_DEPTH {
        return None;
    }
    box_ring(32, dynamics.u_max)
        .map(|u| (unsafe_distance(dynamics.step(p, u), known, rd), u))
        .filter(|(d, _)| *d > here)
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, u)| u)
}

/// How many past positions [`StallGuard`] compares with, to see the policy rock.
const ROCK_MEMORY: usize = 8;

/// [`box_control`] kept from stopping and from rocking on a learned T, for NeuroHJR-T. Two
/// rules, each only where the plain policy would not get on (a run the plain policy drives on
/// is driven the same, command for command):
///
/// - **A level walk.** Where no command lowers T (so the box policy's best is to stay), it takes
///   a *level* move — T a lookahead on at most [`PolicySettings::level_tolerance`] above T here,
///   no climb beyond the dip tolerance on the way, safe under `check` — and keeps taking the same
///   one while it stays level. While it walks, a command that would turn back against the walk
///   (a one-step dip back into the spot it left) is not taken. At most `max_steps` level steps
///   are taken until T has fallen by the tolerance below where the walk began; then it is the
///   plain policy again (which stops). A learned T's barrier can refuse the one descending way
///   out of a disc's slow margin while a sideways move is level (the truth's T is flat along the
///   box's minor axis): walking it frees the vehicle where the plain policy stalls.
/// - **Holding across a ridge** ([`PolicySettings::ridge_hold`]). Where the vehicle comes back
///   within half a step of where it was in the last `ROCK_MEMORY` (8) steps (the policy rocks
///   between two sides of a ridge of the learned T, each side's lookahead pointing across to the
///   other), it holds the command it is about to repeat for up to the lookahead's span (at least
///   one step), turning back against it only where the held command no longer lowers T.
///
/// docs/method.md, "Where NeuroHJR-T stopped: a level walk and a hold across ridges".
#[derive(Debug, Clone)]
pub struct StallGuard {
    /// The level move taken last step, if the last step was one.
    last: Option<Point>,
    /// Level moves taken since the count began.
    steps: usize,
    /// T where the count began (∞: no count).
    from: f64,
    /// The last positions, newest last.
    recent: std::collections::VecDeque<Point>,
    /// The held command and the steps it is still held for.
    hold: Option<(Point, usize)>,
}

impl Default for StallGuard {
    fn default() -> Self {
        Self {
            last: None,
            steps: 0,
            from: f64::INFINITY,
            recent: std::collections::VecDeque::with_capacity(ROCK_MEMORY + 1),
            hold: None,
        }
    }
}

impl StallGuard {
    /// Forgets the walk and the hold (a new run).
    pub fn reset(&mut self) {
        *self = Self::default();
    }

    /// Whether the last command was a level move.
    pub fn walking(&self) -> bool {
        self.last.is_some()
    }

    /// Whether a command is held across a ridge.
    pub fn holding(&self) -> bool {
        self.hold.is_some()
    }

    /// The command at `p`: [`box_control`]'s, a level move where that is to stay (or to turn
    /// back against the walk), or the held command where that turns back across a ridge.
    pub fn control(
        &mut self,
        field: &dyn TimeField,
        p: Point,
        check: Option<(&[Point], f64)>,
        settings: &PolicySettings,
        dynamics: &BoxDynamics,
        max_steps: usize,
    ) -> Option<Point> {
        let u = box_control(field, p, check, settings, dynamics)?;
        let here = field.time(p);
        let ahead = horizon(settings, here, dynamics);
        let u = if settings.ridge_hold {
            self.ridge(field, p, u, here, ahead, check, settings, dynamics)
        } else {
            u
        };
        let tol = settings.level_tolerance;
        if tol <= 0.0 || tol.is_nan() {
            return Some(u);
        }
        if here < self.from - tol {
            // T has fallen by the tolerance: a fresh count.
            self.last = None;
            self.steps = 0;
            self.from = f64::INFINITY;
        }
        let back = self.last.is_some_and(|l| u[0] * l[0] + u[1] * l[1] < 0.0);
        if (u != [0.0, 0.0] && !back) || self.steps >= max_steps {
            self.last = None;
            return Some(u);
        }
        let level = |c: Point| {
            let v = field.time(along(p, c, ahead));
            (v.is_finite()
                && v <= here + tol
                && safe_step(p, c, check, dynamics)
                && no_climb(field, p, c, here, ahead, settings, dynamics))
            .then_some(v)
        };
        let pick = match self.last.filter(|&c| level(c).is_some()) {
            Some(c) => Some(c),
            None => BOX_CANDIDATES
                .iter()
                .map(|c| [c[0] * dynamics.u_max, c[1] * dynamics.u_max])
                .filter(|c| *c != [0.0, 0.0])
                .filter(|c| self.last.is_none_or(|l| c[0] * l[0] + c[1] * l[1] >= 0.0))
                .filter_map(|c| level(c).map(|v| (v, c)))
                .min_by(|a, b| a.0.total_cmp(&b.0))
                .map(|(_, c)| c),
        };
        match pick {
            Some(c) => {
                if self.from.is_infinite() {
                    self.from = here;
                }
                self.last = Some(c);
                self.steps += 1;
                Some(c)
            }
            None => {
                self.last = None;
                Some(u)
            }
        }
    }

    /// The hold across a ridge: the plain command `u`, or the held one.
    #[allow(clippy::too_many_arguments)]
    fn ridge(
        &mut self,
        field: &dyn TimeField,
        p: Point,
        u: Point,
        here: f64,
        ahead: f64,
        check: Option<(&[Point], f64)>,
        settings: &PolicySettings,
        dynamics: &BoxDynamics,
    ) -> Point {
        let half = 0.5 * dynamics.dt * dynamics.u_max;
        let rocked = self
            .recent
            .iter()
            .any(|q| (q[0] - p[0]).hypot(q[1] - p[1]) < half);
        self.recent.push_back(p);
        if self.recent.len() > ROCK_MEMORY {
            self.recent.pop_front();
        }
        if self.hold.is_none() && rocked && u != [0.0, 0.0] {
            let span = ((ahead / dynamics.dt).round() as usize).max(1);
            self.hold = Some((u, span));
        }
        let Some((c, left)) = self.hold else {
            return u;
        };
        self.hold = (left > 1).then_some((c, left - 1));
        let lowers = || {
            field.time(along(p, c, ahead)) < here
                && safe_step(p, c, check, dynamics)
                && no_climb(field, p, c, here, ahead, settings, dynamics)
        };
        if u[0] * c[0] + u[1] * c[1] < 0.0 && lowers() {
            c
        } else {
            u
        }
    }
}

/// How deep inside a known unsafe disc the vehicle must be for [`safe_step`]'s way out to
/// apply, m: deeper than the rounding of a position on a disc's rim.
const INSIDE_DEPTH: f64 = 1e-9;

/// One step from `p` along `u` is safe under `check` (always, without one): it keeps out of the
/// known unsafe discs, or, from inside one (a disc sensed only once the vehicle was in it: a
/// sensor range under a step), it gets no deeper ([`step_keeps_out`], the rule NeuroHJR's
/// safety check applies too). Without the way out every step from inside was refused and the
/// vehicle held still for good (the grid HJR at ρ = 0.1 m on scenario-2: 285 s on one spot).
fn safe_step(p: Point, u: Point, check: Option<(&[Point], f64)>, dynamics: &BoxDynamics) -> bool {
    check.is_none_or(|(known, rd)| {
        let here = unsafe_distance(p, known, rd);
        step_keeps_out(p, dynamics.step(p, u), known, rd, here, INSIDE_DEPTH)
    })
}
