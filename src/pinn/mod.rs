//! NeuroHJR: the physics-informed network (P_x, P_y) → (u_x, u_y, V), its input gradient by
//! forward-mode tangents, the four losses, sampling, training and the switching controller.

pub mod bellman;
mod config;
mod controller;
mod fused;
pub mod kernel;
mod loss;
mod model;
mod reach;
mod sampling;
mod train;
mod weights;

pub use config::{Activation, ModelConfig, PinnError};
pub use controller::{
    CHECK_DIRECTIONS, ControlSource, Engage, NeuroHjrController, NeuroHjrSettings, ReachController,
    ReachControllerSettings, SwitchRule, network_controller, safety_check,
};
pub use fused::{FusedNet, NetGrads, OutputGrads, Outputs, Tape, tanh_fast};
pub use loss::{Batch, LossComponents, LossWeights, losses, losses_of, v_true};
pub use model::{Dense, Forward, PinnModel};
pub use reach::{
    ReachBatch, ReachSettings, ValueKind, reach_loss, reach_loss_of, t0_with_grad, time_from_raw,
    time_grad_from_raw,
};
pub use sampling::{Samples, SamplingConfig, normal, sample, sample_after_edit};
pub use train::{
    MAX_EPOCHS, MAX_NAN_STREAK, MIN_REFRESHES, Preset, RETRAIN_LR_FRACTION, RETRAIN_REFRESHES,
    StepReport, TrainConfig, Trainer, VACATED_POINTS, VACATED_POINTS_TOTAL,
};
pub use weights::{Layer, PinnWeights};
