//! The four NeuroHJR losses, each a scalar tensor, and their weighted sum.

use super::model::PinnModel;
use crate::dynamics::{goal_distance, unsafe_distance};
use crate::scenario::{Point, Scenario};
use burn::tensor::Tensor;
use serde::{Deserialize, Serialize};

/// The composite target V_true = max{V_F, −V_B} (paper eq. 9) with V_F = l (signed distance to
/// the unsafe set, clipped at `clip`) and V_B = g (signed distance to the goal disc).
pub fn v_true(p: Point, s: &Scenario, clip: f64) -> f64 {
    let l = unsafe_distance(p, &s.obstacles, s.unsafe_radius()).min(clip);
    l.max(-goal_distance(p, s))
}

/// Weights of the loss terms. Defaults: all 1 (the paper).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LossWeights {
    /// L_PDE weight.
    pub pde: f64,
    /// L_value weight.
    pub value: f64,
    /// L_obstacle weight.
    pub obstacle: f64,
    /// L_goal weight.
    pub goal: f64,
}

impl Default for LossWeights {
    fn default() -> Self {
        Self {
            pde: 1.0,
            value: 1.0,
            obstacle: 1.0,
            goal: 1.0,
        }
    }
}

/// Loss values read back after a step. For [`super::ValueKind::Reach`] the slots hold the
/// Bellman fit mean((T − T*)²) in s² (`pde`), the mean learned time T over the points in s
/// (`value`) and 0 (`obstacle`, `goal`).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct LossComponents {
    /// Weighted sum.
    pub total: f64,
    /// mean((V_x u_x + V_y u_y)²).
    pub pde: f64,
    /// mean((V − V_true)²).
    pub value: f64,
    /// mean(max(0, R_d − d(p + Δt·u))²).
    pub obstacle: f64,
    /// −mean(⟨u, r̂_goal⟩).
    pub goal: f64,
}

/// A batch of points and targets on one device.
#[derive(Debug, Clone)]
pub struct Batch {
    /// Points [N, 2].
    pub p: Tensor<2>,
    /// V_true [N, 1].
    pub v_true: Tensor<2>,
    /// Unit vectors to the goal [N, 2].
    pub r_goal: Tensor<2>,
    /// Nearest obstacle centres [N, 2].
    pub nearest: Tensor<2>,
    /// NeuroHJR-T's per-point data.
    pub reach: super::reach::ReachBatch,
}

impl Batch {
    /// The rows `idx` of this batch.
    pub fn select(&self, idx: Tensor<1, burn::tensor::Int>) -> Batch {
        Batch {
            p: self.p.clone().select(0, idx.clone()),
            v_true: self.v_true.clone().select(0, idx.clone()),
            r_goal: self.r_goal.clone().select(0, idx.clone()),
            nearest: self.nearest.clone().select(0, idx.clone()),
            reach: super::reach::ReachBatch {
                t0: self.reach.t0.clone().select(0, idx.clone()),
                target: self.reach.target.clone().select(0, idx),
            },
        }
    }
}

/// The four losses as scalar tensors `[pde, value, obstacle, goal]` and their weighted sum.
/// L_obstacle is evaluated at the one-step prediction p + Δt·u (the paper penalises predicted
/// trajectories; at p itself it would not depend on the weights).
pub fn losses(
    model: &PinnModel,
    b: &Batch,
    w: &LossWeights,
    unsafe_radius: f64,
    dt: f64,
) -> (Tensor<1>, [Tensor<1>; 4]) {
    losses_of(model.forward(b.p.clone(), true), b, w, unsafe_radius, dt)
}

/// [`losses`] of a forward pass's outputs `f` at the batch's points (with tangents): the loss
/// graph alone, so that the outputs may come from another implementation of the network (the
/// trainer's fused pass) as leaf tensors.
pub fn losses_of(
    f: super::model::Forward,
    b: &Batch,
    w: &LossWeights,
    unsafe_radius: f64,
    dt: f64,
) -> (Tensor<1>, [Tensor<1>; 4]) {
    let ux = f.u.clone().narrow(1, 0, 1);
    let uy = f.u.clone().narrow(1, 1, 1);
    let (vx, vy) = match (f.v_x, f.v_y) {
        (Some(x), Some(y)) => (x, y),
        // Without tangents the PDE term is taken as zero (every caller passes them).
        _ => {
            let z = f.v.clone().mul_scalar(0.0);
            (z.clone(), z)
        }
    };
    let pde = vx.mul(ux).add(vy.mul(uy)).square().mean();
    let value = f.v.sub(b.v_true.clone()).square().mean();
    let q = b.p.clone().add(f.u.clone().mul_scalar(dt));
    let d = q
        .sub(b.nearest.clone())
        .square()
        .sum_dim(1)
        .add_scalar(1e-12)
        .sqrt();
    let obstacle = d
        .neg()
        .add_scalar(unsafe_radius)
        .clamp_min(0.0)
        .square()
        .mean();
    let goal = f.u.mul(b.r_goal.clone()).sum_dim(1).mean().neg();
    let total = pde
        .clone()
        .mul_scalar(w.pde)
        .add(value.clone().mul_scalar(w.value))
        .add(obstacle.clone().mul_scalar(w.obstacle))
        .add(goal.clone().mul_scalar(w.goal));
    (total, [pde, value, obstacle, goal])
}
