//! Optimal control from a grid value: u* = −u_max·sign(∇T) with a dead band, and a one-step safety
//! check that falls back to the best safe box control.

use super::ValueGrid;
use crate::dynamics::{BoxDynamics, segment_unsafe_distance};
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
}

impl Default for PolicySettings {
    fn default() -> Self {
        Self {
            dead_band: 0.05,
            lookahead: 0.0,
            dip_tolerance: 0.0,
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
    let far = settings.lookahead.min(here).max(dynamics.dt);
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
    let probe = |u: Point| [p[0] + ahead * u[0], p[1] + ahead * u[1]];
    let safe = |u: Point| {
        check.is_none_or(|(known, rd)| {
            let q = dynamics.step(p, u);
            segment_unsafe_distance(p, q, known, rd) >= 0.0
        })
    };
    // Along the way to the probe: T never more than the tolerance above T here.
    let steps = ((ahead / 0.25).ceil() as usize).max(1);
    let no_climb = |u: Point| {
        ahead <= dynamics.dt
            || (1..steps).all(|k| {
                let t = ahead * k as f64 / steps as f64;
                field.time([p[0] + t * u[0], p[1] + t * u[1]]) <= here + settings.dip_tolerance
            })
    };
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
    }
}
