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
}

impl Default for PolicySettings {
    fn default() -> Self {
        Self { dead_band: 0.05 }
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
        let here = self.value.interpolate(p);
        if !here.is_finite() {
            return None;
        }
        let safe = |u: Point| {
            let q = dynamics.step(p, u);
            segment_unsafe_distance(p, q, known, unsafe_radius) >= 0.0
        };
        if let Some(g) = self.value.gradient(p) {
            let norm = g[0].abs() + g[1].abs();
            if norm > 0.0 {
                let band = self.settings.dead_band * norm;
                let comp = |c: f64| {
                    if c.abs() < band {
                        0.0
                    } else {
                        -dynamics.u_max * c.signum()
                    }
                };
                let u = [comp(g[0]), comp(g[1])];
                let next = self.value.interpolate(dynamics.step(p, u));
                if (u[0] != 0.0 || u[1] != 0.0) && safe(u) && next < here {
                    return Some(u);
                }
            }
        }
        // Fallback: the safe candidate with the lowest value after one step, ranked by the
        // interpolant and, among equals, by the corner bound (never flat).
        let mut best: Option<((f64, f64), Point)> = None;
        for c in BOX_CANDIDATES {
            let u = [c[0] * dynamics.u_max, c[1] * dynamics.u_max];
            if !safe(u) {
                continue;
            }
            let q = dynamics.step(p, u);
            let v = (
                self.value.interpolate(q),
                self.value.corner_bound(q, dynamics.u_max),
            );
            if v.0.is_finite()
                && best
                    .is_none_or(|(bv, _)| v.0 < bv.0 - 1e-9 || (v.0 <= bv.0 + 1e-9 && v.1 < bv.1))
            {
                best = Some((v, u));
            }
        }
        Some(best.map_or([0.0, 0.0], |(_, u)| u))
    }
}
