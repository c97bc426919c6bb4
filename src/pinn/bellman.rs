//! NeuroHJR-T's targets: the Bellman principle of the minimum-time HJB, T(x) = min over
//! straight box moves of [time of the move + T(end)], evaluated on a frozen copy of the network
//! with the world's geometry (unsafe discs as a slow region, the world edge as a wall, the goal
//! disc as T = 0). No grid value enters.

use super::reach::{ReachSettings, time_from_raw};
use crate::dynamics::chebyshev_time_to_disc;
use crate::scenario::{Point, Scenario};
use serde::{Deserialize, Serialize};

/// A batch evaluator of the frozen network's raw value-head output at points.
pub type RawEval<'a> = dyn Fn(&[[f32; 2]]) -> Vec<f32> + 'a;

/// Move lengths of the candidates, in seconds at full speed.
pub const MOVE_SECONDS: [f64; 3] = [1.0, 3.0, 9.0];

/// Directions of the candidates: the unit box's 4 vertices and 4 edge midpoints (|u|∞ = 1).
/// Under box control any displacement is an axis move and a diagonal one at the same time as the
/// straight move, so these 8 lose nothing in free space.
pub fn move_directions() -> Vec<Point> {
    let mut v = Vec::with_capacity(8);
    for k in 0..8 {
        let a = std::f64::consts::TAU * k as f64 / 8.0;
        let (c, s) = (a.cos(), a.sin());
        let m = c.abs().max(s.abs());
        v.push([c / m, s / m]);
    }
    v
}

/// The world's geometry as the targets see it.
#[derive(Debug, Clone)]
pub struct Geometry {
    /// World size.
    pub world: Point,
    /// Goal centre.
    pub goal: Point,
    /// Goal radius.
    pub goal_radius: f64,
    /// Obstacle centres.
    pub obstacles: Vec<Point>,
    /// Radius of the slow region: R_d + margin.
    pub slow_radius: f64,
    /// Speed fraction inside it.
    pub floor: f64,
    /// Control bound.
    pub u_max: f64,
}

/// The geometric barrier NeuroHJR-T's time carries inside the slow region (the unsafe discs
/// grown by the margin): B(x) = slope · max(0, margin − l(x)), slope = (1/floor − 1)/u_max s/m,
/// the extra time the slow ground costs to leave. The network learns T − B, which is smooth
/// where T itself climbs steeply, and the policy follows T = T_learned + B (as the grid's T is
/// ∞ inside the unsafe discs). Zero outside the slow region.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Barrier {
    /// Obstacle centres.
    pub obstacles: Vec<Point>,
    /// Radius of the slow region, m.
    pub slow_radius: f64,
    /// s per m of depth.
    pub slope: f64,
}

impl Barrier {
    /// B and ∇B at `p`.
    pub fn value_grad(&self, p: Point) -> (f64, Point) {
        let (l, g) = crate::dynamics::unsafe_distance_grad(p, &self.obstacles, self.slow_radius);
        if l >= 0.0 {
            (0.0, [0.0, 0.0])
        } else {
            (-l * self.slope, [-g[0] * self.slope, -g[1] * self.slope])
        }
    }

    /// B at `p`.
    pub fn value(&self, p: Point) -> f64 {
        let l = crate::dynamics::unsafe_distance(p, &self.obstacles, self.slow_radius);
        (-l).max(0.0) * self.slope
    }

    /// Whether the barrier is well formed (finite, non-negative).
    pub fn is_valid(&self) -> bool {
        self.slow_radius.is_finite()
            && self.slow_radius >= 0.0
            && self.slope.is_finite()
            && self.slope >= 0.0
            && self.obstacles.iter().flatten().all(|c| c.is_finite())
    }
}

impl Geometry {
    /// The barrier of this geometry.
    pub fn barrier(&self) -> Barrier {
        Barrier {
            obstacles: self.obstacles.clone(),
            slow_radius: self.slow_radius,
            slope: (1.0 / self.floor - 1.0) / self.u_max,
        }
    }

    /// The geometry of `s` under `w`'s speed field.
    pub fn new(s: &Scenario, w: &ReachSettings, u_max: f64) -> Self {
        Self {
            world: s.world,
            goal: s.goal,
            goal_radius: s.goal_radius,
            obstacles: s.obstacles.clone(),
            slow_radius: s.unsafe_radius() + w.margin,
            floor: w.floor,
            u_max,
        }
    }

    /// Fraction of the segment a→b inside the slow discs (their chords summed, at most 1).
    pub fn slow_fraction(&self, a: Point, b: Point) -> f64 {
        let f: f64 = self
            .obstacles
            .iter()
            .filter_map(|o| line_circle(a, b, *o, self.slow_radius))
            .map(|(t1, t2)| (t2.min(1.0) - t1.max(0.0)).max(0.0))
            .sum();
        f.min(1.0)
    }

    /// Where along a→b (a fraction) the segment first enters the goal disc, if it does.
    pub fn goal_entry(&self, a: Point, b: Point) -> Option<f64> {
        if crate::scenario::dist(a, self.goal) <= self.goal_radius {
            return Some(0.0);
        }
        let (t, _) = line_circle(a, b, self.goal, self.goal_radius)?;
        (0.0..=1.0).contains(&t).then_some(t)
    }

    /// The upper bound value iteration starts from: 4·(W + H)/u_max.
    pub fn cap(&self) -> f64 {
        8.0 * self.t_scale()
    }

    /// The world's time scale (W + H)/(2·u_max): the fit is mean((T − T*)²)/T_scale.
    pub fn t_scale(&self) -> f64 {
        (self.world[0] + self.world[1]) / (2.0 * self.u_max)
    }

    fn inside(&self, p: Point) -> bool {
        p[0] >= 0.0 && p[1] >= 0.0 && p[0] <= self.world[0] && p[1] <= self.world[1]
    }

    /// Time of the straight move a→b taking `secs` at full speed, with the slow region's share
    /// at its speed; `None` when b leaves the world.
    fn move_time(&self, a: Point, b: Point, secs: f64) -> Option<f64> {
        if !self.inside(b) {
            return None;
        }
        let f = self.slow_fraction(a, b);
        Some(secs * ((1.0 - f) + f / self.floor))
    }
}

/// Where the line a + t·(b − a) meets the circle (`centre`, `r`): the parameters t₁ ≤ t₂, or
/// `None` when it misses it (or a = b).
fn line_circle(a: Point, b: Point, centre: Point, r: f64) -> Option<(f64, f64)> {
    let d = [b[0] - a[0], b[1] - a[1]];
    let dd = d[0] * d[0] + d[1] * d[1];
    if dd <= 0.0 {
        return None;
    }
    let m = [a[0] - centre[0], a[1] - centre[1]];
    let bq = m[0] * d[0] + m[1] * d[1];
    let disc = bq * bq - dd * (m[0] * m[0] + m[1] * m[1] - r * r);
    if disc < 0.0 {
        return None;
    }
    let sq = disc.sqrt();
    Some(((-bq - sq) / dd, (-bq + sq) / dd))
}

/// One point's candidate moves: the cost of each, and the end point whose T the frozen network
/// supplies (`None`: the move reaches the goal, no T to add).
pub fn candidates(g: &Geometry, x: Point, dirs: &[Point], out: &mut Vec<(f64, Option<Point>)>) {
    out.clear();
    // Straight at the goal centre: the box time to the disc along the segment.
    let d = [g.goal[0] - x[0], g.goal[1] - x[1]];
    let linf = d[0].abs().max(d[1].abs());
    if let Some(t) = g.goal_entry(x, g.goal) {
        let end = [x[0] + t * d[0], x[1] + t * d[1]];
        let secs = t * linf / g.u_max;
        if let Some(c) = g.move_time(x, end, secs) {
            out.push((c, None));
        }
    }
    // The two box-optimal elbows at the goal centre (diagonal then axis, axis then diagonal),
    // each of time T₀ when free of the slow region.
    let (ax, ay) = (d[0].abs(), d[1].abs());
    let (sx, sy) = (d[0].signum(), d[1].signum());
    let m = ax.min(ay);
    let diag = [sx * m, sy * m];
    let axis = [d[0] - diag[0], d[1] - diag[1]];
    let t0 = chebyshev_time_to_disc(x, g.goal, g.goal_radius, g.u_max);
    for first in [diag, axis] {
        let mid = [x[0] + first[0], x[1] + first[1]];
        if g.slow_fraction(x, mid) == 0.0 && g.slow_fraction(mid, g.goal) == 0.0 {
            out.push((t0, None));
            break;
        }
    }
    for u in dirs {
        for &h in &MOVE_SECONDS {
            let step = h * g.u_max;
            let b = [x[0] + step * u[0], x[1] + step * u[1]];
            if let Some(t) = g.goal_entry(x, b) {
                let end = [x[0] + t * step * u[0], x[1] + t * step * u[1]];
                if let Some(c) = g.move_time(x, end, t * h) {
                    out.push((c, None));
                }
                continue;
            }
            if let Some(c) = g.move_time(x, b, h) {
                out.push((c, Some(b)));
            }
        }
    }
}

/// T at `points` by the frozen network's raw outputs `raw(points)` (a batch evaluator) plus the
/// barrier, or, when there is no network yet, the cap [`Geometry::cap`] everywhere: value
/// iteration from above carries the exact value outwards from the goal one move per refresh,
/// where from below (T₀) it creeps up by the local deficit and leaves a wall tunnelled.
fn frozen_times(
    g: &Geometry,
    barrier: &Barrier,
    points: &[[f32; 2]],
    raw: Option<&RawEval<'_>>,
) -> Vec<f64> {
    let b = |p: &[f32; 2]| barrier.value([f64::from(p[0]), f64::from(p[1])]);
    let t0 = |p: &[f32; 2]| {
        chebyshev_time_to_disc(
            [f64::from(p[0]), f64::from(p[1])],
            g.goal,
            g.goal_radius,
            g.u_max,
        )
    };
    match raw {
        Some(f) => {
            let v = f(points);
            points
                .iter()
                .zip(v)
                .map(|(p, r)| time_from_raw(t0(p), f64::from(r)) + b(p))
                .collect()
        }
        None => points.iter().map(|_| g.cap()).collect(),
    }
}

/// The Bellman targets of the learned part at `points`: min over the candidate moves of
/// [cost + T_frozen(end)] less the barrier at the point, never below T₀ (the obstacle-free
/// time, a lower bound of the truth).
///
/// With `chain` > 1 the target follows the frozen network's choice for up to `chain` moves and
/// adds their exact costs before it takes T_frozen at the last end (an n-step target): the
/// min over noisy estimates, which biases a one-move target low by about the fit's noise and
/// compounds with the number of moves to the goal, is then taken once every `chain` moves.
/// A chain stops early at a move that reaches the goal (exact). The first refresh (no network:
/// the cap everywhere) uses one move.
pub fn targets(
    g: &Geometry,
    points: &[[f32; 2]],
    raw: Option<&RawEval<'_>>,
    chain: usize,
) -> Vec<f32> {
    let dirs = move_directions();
    let barrier = g.barrier();
    let chain = if raw.is_some() { chain.max(1) } else { 1 };
    // Each point's chain: where it stands, what its moves so far cost, and its target once done.
    let mut pos: Vec<Point> = points
        .iter()
        .map(|p| [f64::from(p[0]), f64::from(p[1])])
        .collect();
    let mut spent = vec![0.0_f64; points.len()];
    let mut result = vec![f64::INFINITY; points.len()];
    let mut active: Vec<usize> = (0..points.len()).collect();
    let mut buf = Vec::new();
    for link in 0..chain {
        if active.is_empty() {
            break;
        }
        let mut per_point: Vec<Vec<(f64, Option<Point>)>> = Vec::with_capacity(active.len());
        let mut ends: Vec<[f32; 2]> = Vec::new();
        for &i in &active {
            candidates(g, pos[i], &dirs, &mut buf);
            for (_, e) in &buf {
                if let Some(e) = e {
                    ends.push([e[0] as f32, e[1] as f32]);
                }
            }
            per_point.push(buf.clone());
        }
        let t_end = frozen_times(g, &barrier, &ends, raw);
        let mut k = 0;
        let mut next = Vec::with_capacity(active.len());
        for (&i, cands) in active.iter().zip(&per_point) {
            // The best move: its value, its cost and its end (`None`: at the goal).
            let mut best = (f64::INFINITY, 0.0, None);
            for (c, e) in cands {
                let v = match e {
                    Some(_) => {
                        let t = c + t_end[k];
                        k += 1;
                        t
                    }
                    None => *c,
                };
                if v < best.0 {
                    best = (v, *c, *e);
                }
            }
            match best.2 {
                Some(end) if link + 1 < chain && best.0.is_finite() => {
                    spent[i] += best.1;
                    pos[i] = end;
                    next.push(i);
                }
                _ => result[i] = spent[i] + best.0,
            }
        }
        active = next;
    }
    points
        .iter()
        .zip(result)
        .map(|(p, best)| {
            let x = [f64::from(p[0]), f64::from(p[1])];
            let t0 = chebyshev_time_to_disc(x, g.goal, g.goal_radius, g.u_max);
            (best - barrier.value(x)).max(t0) as f32
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn geometry(obstacles: Vec<Point>) -> Geometry {
        Geometry {
            world: [45.0, 45.0],
            goal: [40.0, 40.0],
            goal_radius: 0.5,
            obstacles,
            slow_radius: 3.0,
            floor: 0.1,
            u_max: 1.0,
        }
    }

    #[test]
    fn free_space_targets_of_t0_are_t0() {
        // T₀ is a fixed point of the Bellman operator without obstacles (up to the straight
        // move at the centre, which may be a little longer off the axes and diagonals).
        let g = geometry(vec![]);
        let pts: Vec<[f32; 2]> = vec![[1.0, 1.0], [10.0, 30.0], [44.0, 2.0], [39.0, 40.0]];
        let t = targets(&g, &pts, None, 1);
        for (p, t) in pts.iter().zip(t) {
            let t0 = chebyshev_time_to_disc([f64::from(p[0]), f64::from(p[1])], g.goal, 0.5, 1.0);
            assert!((f64::from(t) - t0).abs() < 1e-4, "{p:?}: {t} vs {t0}");
        }
    }

    #[test]
    fn slow_fraction_of_a_chord() {
        let g = geometry(vec![[10.0, 0.0]]);
        // A segment through the disc's centre along x from 0 to 20: chord 6 of length 20.
        let f = g.slow_fraction([0.0, 0.0], [20.0, 0.0]);
        assert!((f - 0.3).abs() < 1e-12);
        assert_eq!(g.slow_fraction([0.0, 5.0], [20.0, 5.0]), 0.0);
    }
}
