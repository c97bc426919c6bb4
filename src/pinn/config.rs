//! The network's shape and the errors of building, training or loading one.

use super::ValueKind;
use serde::{Deserialize, Serialize};

/// Hidden-layer activation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Activation {
    /// tanh (the paper's).
    Tanh,
}

/// Network shape. Defaults: the paper's 3 hidden layers × 128, tanh, u_max 1.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ModelConfig {
    /// Hidden width. Default 128.
    pub hidden: usize,
    /// Hidden layers. Default 3.
    pub depth: usize,
    /// Activation. Default tanh.
    pub activation: Activation,
    /// Control bound per axis (the control head's tanh is scaled by it). Default 1.
    pub u_max: f64,
    /// Scale of the first layer's initial weights over Glorot's (a tanh MLP on [−1, 1] starts
    /// very smooth; obstacles are ~1/15 of the world). Default 1.
    pub first_gain: f64,
    /// World size for the input normalisation x̂ = 2x/W − 1. Default 45 × 45.
    pub world: [f64; 2],
    /// What the value head means. Default the paper's safety value (and files without the field
    /// load as that).
    #[serde(default)]
    pub kind: ValueKind,
    /// Goal centre, for the factored time of [`ValueKind::Reach`]. Default (40, 40).
    #[serde(default = "default_goal")]
    pub goal: [f64; 2],
    /// Goal radius, m, for the factored time. Default 0.5.
    #[serde(default = "default_goal_radius")]
    pub goal_radius: f64,
}

fn default_goal() -> [f64; 2] {
    [40.0, 40.0]
}

fn default_goal_radius() -> f64 {
    0.5
}

impl Default for ModelConfig {
    fn default() -> Self {
        Self {
            hidden: 128,
            depth: 3,
            activation: Activation::Tanh,
            first_gain: 1.0,
            u_max: 1.0,
            world: [45.0, 45.0],
            kind: ValueKind::Safety,
            goal: default_goal(),
            goal_radius: default_goal_radius(),
        }
    }
}

/// Why a PINN setting, model file or training run was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PinnError {
    /// A configuration value is out of range.
    #[error("invalid setting `{field}`: {why}")]
    Setting {
        /// The field.
        field: &'static str,
        /// What is wrong.
        why: String,
    },
    /// A model file could not be read.
    #[error("invalid model file: {0}")]
    Model(String),
}

impl ModelConfig {
    /// The input normalisation's scale: x̂ = s ⊙ x − 1 with s = (2/W, 2/H), so that the world
    /// maps onto [−1, 1]².
    pub fn input_scale(&self) -> [f32; 2] {
        [(2.0 / self.world[0]) as f32, (2.0 / self.world[1]) as f32]
    }

    /// Checks the configuration.
    pub fn validate(&self) -> Result<(), PinnError> {
        if !(1..=1024).contains(&self.hidden) {
            return Err(PinnError::Setting {
                field: "hidden",
                why: format!("must be in 1..=1024, got {}", self.hidden),
            });
        }
        if !(1..=8).contains(&self.depth) {
            return Err(PinnError::Setting {
                field: "depth",
                why: format!("must be in 1..=8, got {}", self.depth),
            });
        }
        if !(self.first_gain > 0.0 && self.first_gain <= 100.0) {
            return Err(PinnError::Setting {
                field: "first_gain",
                why: "must be in (0, 100]".into(),
            });
        }
        if !(self.u_max > 0.0 && self.u_max.is_finite()) {
            return Err(PinnError::Setting {
                field: "u_max",
                why: "must be positive".into(),
            });
        }
        if !(self.world[0] > 0.0 && self.world[1] > 0.0 && self.world.iter().all(|w| w.is_finite()))
        {
            return Err(PinnError::Setting {
                field: "world",
                why: "must be positive".into(),
            });
        }
        if !(self.goal.iter().all(|g| g.is_finite())
            && self.goal_radius > 0.0
            && self.goal_radius.is_finite())
        {
            return Err(PinnError::Setting {
                field: "goal",
                why: "must be finite with a positive radius".into(),
            });
        }
        Ok(())
    }
}
