//! NeuroHJR-T: the reach-avoid minimum time T(x) to the goal disc, learned from the HJB alone.
//!
//! The network's value head gives a raw output v; the time is factored over the obstacle-free
//! time T₀ (the Chebyshev distance to the goal disc, exact without obstacles):
//! T = T₀ · (1 + softplus(v)), so T = 0 on the goal and T ≥ T₀ everywhere, as the truth.
//!
//! The loss is the HJB in its dynamic-programming form (fitted value iteration): every
//! `refresh` steps the targets T*(x) = min over straight box moves of [time of the move +
//! T_frozen(end)] are recomputed from a frozen copy of the network and the world's geometry
//! ([`super::bellman`]); in between the network fits them. Moves up to 9 s long carry the goal's
//! information round a wall in a few refreshes, where a residual of |∇T|₁ = 1/u_max has a second,
//! wrong minimum that tunnels through the wall (docs/method.md has both measured). No grid value
//! enters the loss.

use super::model::PinnModel;
use crate::dynamics::chebyshev_time_to_disc;
use crate::scenario::Point;
use burn::tensor::Tensor;
use burn::tensor::activation::softplus;
use serde::{Deserialize, Serialize};

/// What the value head means.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ValueKind {
    /// The paper's safety value V ≈ max{V_F, −V_B} (a signed distance), with the control head.
    #[default]
    Safety,
    /// NeuroHJR-T: the minimum time T to the goal disc avoiding the unsafe discs, in seconds;
    /// the control is −u_max·sign(∇T).
    Reach,
}

crate::names!(ValueKind, "value kind", {
    Safety => "safety",
    Reach => "reach",
});

/// NeuroHJR-T's training settings. Defaults chosen by measurement (docs/method.md).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ReachSettings {
    /// Adam steps between two refreshes of the Bellman targets (each evaluates the frozen
    /// network at every point's candidate moves). Default 600 (25 refreshes in the preset's
    /// 15 000 steps).
    pub refresh: usize,
    /// Speed inside the slow region, a fraction of u_max: the unsafe discs enter the Bellman
    /// moves as ground that costs 1/floor times more to cross (so crossing a disc costs more than going
    /// round), and the policy's T carries the barrier that cost implies. Default 0.05.
    pub floor: f64,
    /// The slow region is the unsafe discs grown by this margin, m. Default 0.2.
    pub margin: f64,
    /// Moves a target follows the frozen network's choice for before it takes the frozen T
    /// (an n-step Bellman target, [`super::bellman::targets`]): the min over noisy estimates
    /// is taken once per `chain` moves instead of at every move. Default 3; a settings file
    /// without it (written before it existed) means 1, what that training used.
    #[serde(default = "one_move")]
    pub chain: usize,
}

impl Default for ReachSettings {
    fn default() -> Self {
        Self {
            refresh: 600,
            floor: 0.05,
            margin: 0.2,
            chain: 3,
        }
    }
}

/// The chain length of settings written before chains existed.
fn one_move() -> usize {
    1
}

impl ReachSettings {
    /// Whether the settings are in range.
    pub fn is_valid(&self) -> bool {
        (1..=100_000).contains(&self.refresh)
            && self.floor > 0.0
            && self.floor <= 1.0
            && self.margin.is_finite()
            && self.margin >= 0.0
            && self.margin <= 10.0
            && (1..=64).contains(&self.chain)
    }
}

/// T₀, the obstacle-free minimum time from `x` to the disc (`centre`, `radius`) under box control,
/// and its gradient (|∇T₀|₁ = 1/u_max outside the disc, 0 inside).
pub fn t0_with_grad(x: Point, centre: Point, radius: f64, u_max: f64) -> (f64, Point) {
    let t = chebyshev_time_to_disc(x, centre, radius, u_max);
    if t <= 0.0 {
        return (0.0, [0.0, 0.0]);
    }
    let dx = x[0] - centre[0];
    let dy = x[1] - centre[1];
    let (ax, ay) = (dx.abs(), dy.abs());
    let tm = t * u_max;
    let x_major = ax >= ay;
    let (a, b) = if x_major { (ax, ay) } else { (ay, ax) };
    // Face region (b ≤ a − r): T₀ = (a − r)/u_max; corner region: (a − t)² + (b − t)² = r², whose
    // implicit derivative is t_a = (a − t)/((a − t) + (b − t)).
    let (ga, gb) = if b <= a - radius {
        (1.0, 0.0)
    } else {
        let (ea, eb) = ((a - tm).max(0.0), (b - tm).max(0.0));
        let s = ea + eb;
        if s > 1e-12 {
            (ea / s, eb / s)
        } else {
            (0.5, 0.5)
        }
    };
    let (gx, gy) = if x_major { (ga, gb) } else { (gb, ga) };
    (t, [gx * dx.signum() / u_max, gy * dy.signum() / u_max])
}

/// T from the raw value-head output: T₀ · (1 + softplus(v)).
pub fn time_from_raw(t0: f64, v: f64) -> f64 {
    let sp = if v > 20.0 { v } else { v.exp().ln_1p() };
    t0 * (1.0 + sp)
}

/// T and ∇T from the raw output v, its gradient ∇v, T₀ and ∇T₀:
/// ∇T = (1 + softplus(v))·∇T₀ + T₀·σ(v)·∇v.
pub fn time_grad_from_raw(t0: f64, g0: Point, v: f64, gv: Point) -> (f64, Point) {
    let tau = time_from_raw(1.0, v);
    let sig = 1.0 / (1.0 + (-v).exp());
    (
        t0 * tau,
        [
            tau * g0[0] + t0 * sig * gv[0],
            tau * g0[1] + t0 * sig * gv[1],
        ],
    )
}

/// The per-point data the reach loss needs, on the device.
#[derive(Debug, Clone)]
pub struct ReachBatch {
    /// T₀ [N, 1].
    pub t0: Tensor<2>,
    /// The Bellman target [N, 1] (T₀ until the first refresh).
    pub target: Tensor<2>,
}

/// The NeuroHJR-T fit: mean((T − target)²)/T_scale with T = T₀·(1 + softplus(v)), and the parts
/// `[fit, mean T (s), 0, 0]` (the slots keep the shape of the safety kind's four).
pub fn reach_loss(
    model: &PinnModel,
    p: Tensor<2>,
    b: &ReachBatch,
    t_scale: f64,
) -> (Tensor<1>, [Tensor<1>; 4]) {
    reach_loss_of(model.forward(p, false).v, b, t_scale)
}

/// [`reach_loss`] of the raw value-head outputs `v` [N, 1] (the loss graph alone, for outputs
/// from the trainer's fused pass as leaf tensors).
pub fn reach_loss_of(v: Tensor<2>, b: &ReachBatch, t_scale: f64) -> (Tensor<1>, [Tensor<1>; 4]) {
    let t = b.t0.clone().mul(softplus(v, 1.0).add_scalar(1.0));
    let fit = t.clone().sub(b.target.clone()).square().mean();
    let mean_t = t.mean();
    let zero = mean_t.clone().mul_scalar(0.0);
    (
        fit.clone().div_scalar(t_scale),
        [fit, mean_t, zero.clone(), zero],
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn t0_gradient_matches_finite_differences() {
        let c = [40.0, 40.0];
        for &p in &[
            [1.0, 1.0],
            [10.0, 30.0],
            [39.8, 30.0],
            [39.9, 39.3],
            [44.0, 20.0],
            [20.0, 44.0],
            [39.0, 39.2],
        ] {
            let (t, g) = t0_with_grad(p, c, 0.5, 1.0);
            let h = 1e-6;
            let fx = (chebyshev_time_to_disc([p[0] + h, p[1]], c, 0.5, 1.0)
                - chebyshev_time_to_disc([p[0] - h, p[1]], c, 0.5, 1.0))
                / (2.0 * h);
            let fy = (chebyshev_time_to_disc([p[0], p[1] + h], c, 0.5, 1.0)
                - chebyshev_time_to_disc([p[0], p[1] - h], c, 0.5, 1.0))
                / (2.0 * h);
            assert!(t > 0.0);
            assert!((g[0] - fx).abs() < 1e-5, "{p:?}: {g:?} vs {fx} {fy}");
            assert!((g[1] - fy).abs() < 1e-5, "{p:?}: {g:?} vs {fx} {fy}");
            assert!((g[0].abs() + g[1].abs() - 1.0).abs() < 1e-9);
        }
    }
}
