//! Simulation: the sensor, the `Controller` trait and its grid-based controllers, the rollout loop
//! and its metrics.

pub(crate) mod controllers;
mod rollout;
mod sensor;

pub use controllers::{
    HjrController, HjrControllerSettings, MAX_REPLAN_NODES, StraightController, replan_nodes,
};
pub use rollout::{
    LOOP_CELL, LOOP_STEPS, Latency, Metrics, PROGRESS_M, PROGRESS_S, Reason, Rollout,
    RolloutConfig, RunEvent, RunRecord, STALL_RADIUS, STALL_STEPS, TraceStep, rollout,
};
pub use sensor::Sensor;

use crate::scenario::{Point, Scenario};
use serde::{Deserialize, Serialize};

/// Which law produced a step's control (the app colours the trace by it).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// Straight line to the goal.
    Straight,
    /// NeuroHJR network control (avoidance).
    Neural,
    /// NeuroHJR's command replaced by the one-step safety check against the sensed obstacles
    /// (the check the grid policy also makes): the nearest safe direction was driven instead.
    #[serde(rename = "safety_check", alias = "vetoed", alias = "shield")]
    SafetyCheck,
    /// Grid HJR optimal control.
    Hjr,
    /// Holding still while a plan is computed (latency model).
    Hold,
}

/// The controllers the app, the CLI and the tables name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
#[cfg_attr(not(target_arch = "wasm32"), derive(clap::ValueEnum))]
#[cfg_attr(not(target_arch = "wasm32"), value(rename_all = "lower"))]
pub enum ControllerKind {
    /// The learned NeuroHJR switching controller.
    NeuroHjr,
    /// Conventional grid HJR, replanning on sensing.
    Hjr,
    /// The straight line to the goal (no avoidance).
    Straight,
}

crate::names!(ControllerKind, "controller", {
    NeuroHjr => "neurohjr",
    Hjr => "hjr",
    Straight => "straight",
});

/// What a controller sees at one step.
#[derive(Debug, Clone, Copy)]
pub struct Observation<'a> {
    /// Simulation time, s.
    pub t: f64,
    /// Vehicle position.
    pub position: Point,
    /// The map as known so far: the scenario with only the sensed obstacles, at their sensed
    /// positions.
    pub map: &'a Scenario,
    /// Increases by one each time a new obstacle is sensed.
    pub map_version: u64,
}

/// A controller's answer for one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlOutput {
    /// Velocity command (clamped to the box by the dynamics).
    pub u: Point,
    /// Which law produced it.
    pub mode: Mode,
    /// A new plan was computed at this step (for the latency model).
    pub replanned: bool,
    /// Deterministic work of this step's computation (grid node updates, network evaluations),
    /// for the modelled latency.
    pub work: u64,
    /// The controller finds the goal unreachable from here.
    pub unreachable: bool,
}

impl ControlOutput {
    /// A plain command with no plan, no work and a reachable goal.
    pub fn simple(u: Point, mode: Mode) -> Self {
        Self {
            u,
            mode,
            replanned: false,
            work: 0,
            unreachable: false,
        }
    }
}

/// One capability: turn an observation into a control.
pub trait Controller {
    /// Short name used by the CLI, the tables and the log lines.
    fn name(&self) -> &str;
    /// Forgets any state from an earlier run.
    fn reset(&mut self) {}
    /// The control for this step.
    fn control(&mut self, obs: &Observation<'_>) -> ControlOutput;
}
