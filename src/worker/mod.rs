//! The compute worker: training, runs, the Monte Carlo and the grid layer off the UI thread,
//! behind one message protocol — a thread natively, a Web Worker in the browser.

mod engine;
pub mod protocol;
#[cfg(not(target_arch = "wasm32"))]
mod thread;
#[cfg(target_arch = "wasm32")]
pub mod web;

pub use engine::{
    Engine, FIELD_EVERY_S, FIELD_IDLE, FIELD_TRAINING, MAX_GRID_T_NODES, MAX_MONTE_CARLO_RUNS,
    MAX_SWEEP_RANGES, RUN_SHARE, SNAPSHOT_EVERY_S,
};
pub use protocol::{FromWorker, McRun, NetField, RunSettings, SweepRow, ToWorker, WorldSpec};
#[cfg(not(target_arch = "wasm32"))]
pub use thread::ThreadWorker;

/// The text of a panic's payload.
pub fn panic_text(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| (*s).to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "a panic with no message".into())
}
