//! Collocation points: N_c uniform in the safe region, N_b near the unsafe-disc boundaries, and
//! their per-point targets.

use super::loss::v_true;
use crate::dynamics::unsafe_distance;
use crate::scenario::{Point, Scenario};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// Where and how many points. Defaults: the paper's N_c = 8000, N_b = 5000; boundary points at
/// radius R_d + N(0, 0.5 m) around a uniformly chosen obstacle; V_true clipped at 10 m.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SamplingConfig {
    /// Uniform points in the safe region (l ≥ 0). Default 8000.
    pub n_collocation: usize,
    /// Points near the unsafe-disc boundaries. Default 5000.
    pub n_boundary: usize,
    /// Standard deviation of the boundary points' radial offset from R_d, metres. Default 0.5.
    pub boundary_sigma: f64,
    /// V_true = max{min(l, clip), −g}: the clip keeps the target bounded far from obstacles
    /// (and finite without any). Default 10 m.
    pub value_clip: f64,
    /// Keep the boundary points outside the unsafe discs too (NeuroHJR-T learns T only where
    /// the HJB holds; its barrier inside is geometric). Default false (the paper's: both sides).
    #[serde(default)]
    pub outside_only: bool,
}

impl Default for SamplingConfig {
    fn default() -> Self {
        Self {
            n_collocation: 8000,
            n_boundary: 5000,
            boundary_sigma: 0.5,
            value_clip: 10.0,
            outside_only: false,
        }
    }
}

/// The sampled points and their targets, f32 like the network.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Samples {
    /// Points \[N\]\[2\], metres.
    pub points: Vec<[f32; 2]>,
    /// V_true at each point.
    pub v_true: Vec<f32>,
    /// Unit vector to the goal at each point.
    pub r_goal: Vec<[f32; 2]>,
    /// Centre of the nearest obstacle (far away when there is none).
    pub nearest: Vec<[f32; 2]>,
    /// T₀, the obstacle-free time to the goal disc at u_max 1 (NeuroHJR-T's factor), s.
    pub t0: Vec<f32>,
}

impl Samples {
    /// Number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }
    /// Whether there are no points.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }
}

/// A standard normal draw (Box–Muller; platform independent).
pub fn normal(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = rng.random::<f64>().max(1e-300);
    let u2: f64 = rng.random();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// Samples the collocation and boundary points of `s` with `seed`.
pub fn sample(s: &Scenario, cfg: &SamplingConfig, seed: u64) -> Samples {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let rd = s.unsafe_radius();
    let [w, h] = s.world;
    let mut pts: Vec<Point> = Vec::with_capacity(cfg.n_collocation + cfg.n_boundary);
    let mut tries = 0usize;
    while pts.len() < cfg.n_collocation && tries < 1000 * (cfg.n_collocation + 1) {
        tries += 1;
        let p = [rng.random::<f64>() * w, rng.random::<f64>() * h];
        if unsafe_distance(p, &s.obstacles, rd) >= 0.0 {
            pts.push(p);
        }
    }
    let mut made = 0;
    tries = 0;
    while made < cfg.n_boundary && tries < 1000 * (cfg.n_boundary + 1) {
        tries += 1;
        let p = if s.obstacles.is_empty() {
            [rng.random::<f64>() * w, rng.random::<f64>() * h]
        } else {
            let k = ((rng.random::<f64>() * s.obstacles.len() as f64) as usize)
                .min(s.obstacles.len() - 1);
            let a = rng.random::<f64>() * std::f64::consts::TAU;
            let r = rd + cfg.boundary_sigma * normal(&mut rng);
            let o = s.obstacles[k];
            [o[0] + r * a.cos(), o[1] + r * a.sin()]
        };
        if !s.contains(p) {
            continue;
        }
        if cfg.outside_only && unsafe_distance(p, &s.obstacles, rd) < 0.0 {
            continue;
        }
        pts.push(p);
        made += 1;
    }
    labelled(pts, s, cfg)
}

/// [`sample`], plus `per_disc` points uniform within R_d + 1 m of each of `vacated` (where
/// obstacles stood before an edit) that lie in `s`'s safe set: a retrain after a drag sees the
/// ground the old network still holds a disc on as densely as the new discs' edges.
pub fn sample_after_edit(
    s: &Scenario,
    cfg: &SamplingConfig,
    seed: u64,
    vacated: &[Point],
    per_disc: usize,
) -> Samples {
    let mut out = sample(s, cfg, seed);
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5eed_ed17);
    let rd = s.unsafe_radius();
    let reach = rd + 1.0;
    let mut extra = Vec::new();
    for c in vacated {
        let (mut made, mut tries) = (0, 0);
        while made < per_disc && tries < 100 * (per_disc + 1) {
            tries += 1;
            let a = rng.random::<f64>() * std::f64::consts::TAU;
            let r = reach * rng.random::<f64>().sqrt();
            let p = [c[0] + r * a.cos(), c[1] + r * a.sin()];
            if s.contains(p) && unsafe_distance(p, &s.obstacles, rd) >= 0.0 {
                extra.push(p);
                made += 1;
            }
        }
    }
    let more = labelled(extra, s, cfg);
    out.points.extend(more.points);
    out.v_true.extend(more.v_true);
    out.r_goal.extend(more.r_goal);
    out.nearest.extend(more.nearest);
    out.t0.extend(more.t0);
    out
}

/// The samples' targets at `pts`.
fn labelled(pts: Vec<Point>, s: &Scenario, cfg: &SamplingConfig) -> Samples {
    let mut out = Samples::default();
    for p in pts {
        out.points.push([p[0] as f32, p[1] as f32]);
        out.v_true.push(v_true(p, s, cfg.value_clip) as f32);
        let d = [s.goal[0] - p[0], s.goal[1] - p[1]];
        let n = (d[0] * d[0] + d[1] * d[1]).sqrt();
        out.r_goal.push(if n > 1e-9 {
            [(d[0] / n) as f32, (d[1] / n) as f32]
        } else {
            [0.0, 0.0]
        });
        let near = s
            .obstacles
            .iter()
            .min_by(|a, b| crate::scenario::dist(**a, p).total_cmp(&crate::scenario::dist(**b, p)))
            .copied()
            .unwrap_or([1e4, 1e4]);
        out.nearest.push([near[0] as f32, near[1] as f32]);
        out.t0
            .push(crate::dynamics::chebyshev_time_to_disc(p, s.goal, s.goal_radius, 1.0) as f32);
    }
    out
}
