//! The paper's evaluation: Monte Carlo over the built-in scenarios, a compute-latency model,
//! Tables I–III, safety counts, value accuracy and a statistical safety verdict.

mod accuracy;
mod latency;
mod montecarlo;
#[cfg(not(target_arch = "wasm32"))]
pub mod plots;
pub mod publish;
mod reproduce;
mod stats;
mod tables;
mod unseen;
mod verify;

pub use accuracy::{AccuracyRow, ReachAccuracyRow, accuracy, reach_accuracy};
pub use latency::{CalibrationError, LatencyCalibration, LatencyMode};
pub(crate) use montecarlo::method_controller;
pub use montecarlo::{METHODS, McMethod, RunRow, monte_carlo_run, perturbation, salt, world_name};
pub use reproduce::{
    ModelSource, Progress, Report, ReproduceConfig, ReproduceError, ScenarioNetworks, TrainRow,
    reproduce,
};
pub use stats::{binomial_cdf, clopper_pearson_upper, mean_std};
pub use tables::{Table, Tables, reduction_pct, tables};
pub use unseen::{UnseenRow, unseen_runs, unseen_table, unseen_worlds};
pub use verify::{VerifyRow, verify, verify_runs};
