//! Holonomic first-order vehicle x' = u with box control, and the signed distances l(x), g(x).

use crate::scenario::{Point, Scenario};

/// The paper's vehicle: x' = u, |u_x|, |u_y| ≤ `u_max`, explicit Euler with step `dt`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoxDynamics {
    /// Control bound per axis, m/s. Default 1.
    pub u_max: f64,
    /// Time step, s. Default 0.1.
    pub dt: f64,
}

impl Default for BoxDynamics {
    fn default() -> Self {
        Self {
            u_max: 1.0,
            dt: 0.1,
        }
    }
}

impl BoxDynamics {
    /// Clamps a control into the box; NaN components become 0.
    pub fn clamp(&self, u: Point) -> Point {
        let c = |v: f64| {
            if v.is_nan() {
                0.0
            } else {
                v.clamp(-self.u_max, self.u_max)
            }
        };
        [c(u[0]), c(u[1])]
    }

    /// One explicit Euler step with the clamped control.
    pub fn step(&self, x: Point, u: Point) -> Point {
        let u = self.clamp(u);
        [x[0] + self.dt * u[0], x[1] + self.dt * u[1]]
    }
}

/// Signed distance to the unsafe set: l(x) = min_i(|x − o_i| − R_d); +∞ without obstacles.
/// Negative inside an unsafe disc.
pub fn unsafe_distance(x: Point, obstacles: &[Point], unsafe_radius: f64) -> f64 {
    obstacles
        .iter()
        .map(|o| ((x[0] - o[0]).powi(2) + (x[1] - o[1]).powi(2)).sqrt() - unsafe_radius)
        .fold(f64::INFINITY, f64::min)
}

/// l(x) and its gradient (unit vector away from the nearest obstacle; zero without obstacles or at
/// a centre).
pub fn unsafe_distance_grad(x: Point, obstacles: &[Point], unsafe_radius: f64) -> (f64, Point) {
    let mut best = (f64::INFINITY, [0.0, 0.0]);
    for o in obstacles {
        let d = [x[0] - o[0], x[1] - o[1]];
        let r = (d[0] * d[0] + d[1] * d[1]).sqrt();
        let l = r - unsafe_radius;
        if l < best.0 {
            let g = if r > 0.0 {
                [d[0] / r, d[1] / r]
            } else {
                [0.0, 0.0]
            };
            best = (l, g);
        }
    }
    best
}

/// Signed distance to the goal disc: g(x) = |x − goal| − goal radius (negative inside).
pub fn goal_distance(x: Point, s: &Scenario) -> f64 {
    ((x[0] - s.goal[0]).powi(2) + (x[1] - s.goal[1]).powi(2)).sqrt() - s.goal_radius
}

/// Smallest distance from the segment a→b to point c.
pub fn segment_point_distance(a: Point, b: Point, c: Point) -> f64 {
    let d = [b[0] - a[0], b[1] - a[1]];
    let len2 = d[0] * d[0] + d[1] * d[1];
    let t = if len2 > 0.0 {
        (((c[0] - a[0]) * d[0] + (c[1] - a[1]) * d[1]) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let p = [a[0] + t * d[0], a[1] + t * d[1]];
    ((p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2)).sqrt()
}

/// Smallest signed distance of the segment a→b to the unsafe discs (negative: it enters one).
pub fn segment_unsafe_distance(a: Point, b: Point, obstacles: &[Point], unsafe_radius: f64) -> f64 {
    obstacles
        .iter()
        .map(|o| segment_point_distance(a, b, *o) - unsafe_radius)
        .fold(f64::INFINITY, f64::min)
}

/// The one-step safety rule of both policies (the grid's and the networks'): the step p → q
/// keeps out of the unsafe discs (its segment clears them), or, from more than `depth` inside
/// one (`here`: [`unsafe_distance`] of `p`, passed in so a caller judging many steps from `p`
/// computes it once), it gets no deeper. NeuroHJR's safety check takes depth 0; the grid policy
/// 1e-9 m, so that a position rounded onto a disc's rim is judged as outside.
pub fn step_keeps_out(
    p: Point,
    q: Point,
    obstacles: &[Point],
    unsafe_radius: f64,
    here: f64,
    depth: f64,
) -> bool {
    if here < -depth {
        unsafe_distance(q, obstacles, unsafe_radius) > here
    } else {
        segment_unsafe_distance(p, q, obstacles, unsafe_radius) >= 0.0
    }
}

/// Exact minimum time to reach the goal disc from `x` under box control with no obstacles:
/// the Chebyshev (L∞) distance from `x` to the disc, over `u_max`.
pub fn chebyshev_time_to_disc(x: Point, centre: Point, radius: f64, u_max: f64) -> f64 {
    let ax = (x[0] - centre[0]).abs();
    let ay = (x[1] - centre[1]).abs();
    let (a, b) = if ax >= ay { (ax, ay) } else { (ay, ax) };
    if a * a + b * b <= radius * radius {
        return 0.0;
    }
    // The set {L∞ ≤ t} ⊕ disc(r) is a square with rounded corners. Face region first.
    let t_face = a - radius;
    let t = if b <= t_face {
        t_face
    } else {
        // Corner region: (a − t)² + (b − t)² = r².
        let s = a + b;
        let disc = (2.0 * radius * radius - (a - b) * (a - b)).max(0.0);
        (s - disc.sqrt()) / 2.0
    };
    t.max(0.0) / u_max
}
