//! The messages between the UI and the compute worker, the same natively (a thread) and in the
//! browser (a Web Worker, as JSON text).

use crate::hjr::Method;
use crate::pinn::{LossComponents, NeuroHjrSettings, PinnWeights, SwitchRule, TrainConfig};
use crate::scenario::{Point, Scenario};
use crate::sim::{ControllerKind, Metrics, RunRecord};
use serde::{Deserialize, Serialize};

/// How the runs are made.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunSettings {
    /// The controllers to roll out from the world's start, in table order.
    pub controllers: Vec<ControllerKind>,
    /// The grid HJR's solver. Default the sweep (fast in the browser).
    pub hjr_method: Method,
    /// NeuroHJR's one-step safety check. Default on.
    pub safety_check: bool,
    /// When NeuroHJR switches to the network. Default [`SwitchRule::default`].
    #[serde(default)]
    pub switch: SwitchRule,
    /// Sensor range ρ, m. Default 5.
    pub sensor_range: f64,
    /// Charge the measured compute time as a hold (else motion time only). Default off.
    pub latency_measured: bool,
    /// Time limit of one run, s, in the paper's 45 m world (a larger world scales it:
    /// [`crate::sim::RolloutConfig::time_limit`]). Default 300.
    pub max_time: f64,
    /// Recompute the routes by themselves: NeuroHJR's on every weights snapshot, the others on
    /// every edit. Default on.
    pub live: bool,
}

impl Default for RunSettings {
    fn default() -> Self {
        Self {
            controllers: vec![ControllerKind::NeuroHjr, ControllerKind::Hjr],
            hjr_method: Method::Sweep,
            safety_check: true,
            switch: SwitchRule::default(),
            sensor_range: 5.0,
            latency_measured: false,
            max_time: 300.0,
            live: true,
        }
    }
}

impl RunSettings {
    /// NeuroHJR's controller settings from these.
    pub fn neurohjr(&self) -> NeuroHjrSettings {
        NeuroHjrSettings {
            safety_check: self.safety_check,
            switch: self.switch,
            ..NeuroHjrSettings::default()
        }
    }
}

/// A world and its training settings. `version` increases with every committed edit; every
/// result names the version it was computed for, so the UI drops stale ones.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WorldSpec {
    /// Edit counter.
    pub version: u64,
    /// The world.
    pub scenario: Scenario,
    /// Training settings (preset, epochs, learning rate, points).
    pub config: TrainConfig,
}

/// UI → worker.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ToWorker {
    /// A new world: supersedes (cancels) every job of an older one. The trainer resamples its
    /// points and keeps its weights and Adam state; with `retrain` (the live retrain budget,
    /// steps) training goes on for that many more steps, whether or not it had finished. Live
    /// runs and the requested grid layer are recomputed.
    World {
        /// The world.
        world: Box<WorldSpec>,
        /// Steps to retrain after this edit (`None`: no retrain).
        retrain: Option<usize>,
    },
    /// Training settings changed without a world edit (preset, points, learning rate, epochs):
    /// the trainer is rebuilt warm from the current weights.
    Config(Box<TrainConfig>),
    /// Trains until epoch `until`.
    Train {
        /// Target epoch.
        until: usize,
    },
    /// Stops training after the current step.
    Pause,
    /// Takes `n` steps, then stops.
    Step {
        /// Steps.
        n: usize,
    },
    /// Back to seeded initial weights (epoch 0), not training.
    Reset,
    /// Replaces the weights (an import, or storage at start-up); the trainer restarts from them.
    Weights(Box<PinnWeights>),
    /// How runs are made; with `live` the routes are recomputed at once.
    Runs(Box<RunSettings>),
    /// Rolls out the chosen controllers now.
    RunNow,
    /// Perturbed runs of NeuroHJR and the grid HJR (the `reproduce` perturbation).
    MonteCarlo {
        /// Number of runs.
        runs: usize,
    },
    /// NeuroHJR and the grid HJR from the start at each sensor range.
    SensorSweep {
        /// Sensor ranges, m.
        radii: Vec<f64>,
    },
    /// Cancels the Monte Carlo or sweep in progress.
    Cancel,
    /// The grid minimum-time layer at `nodes` per axis is wanted (recomputed on every edit from
    /// now on); 0: not wanted.
    GridT {
        /// Nodes per axis.
        nodes: usize,
    },
    /// Panics inside the worker on purpose: the self-test of the error path.
    Panic,
}

/// The network's value and control at the nodes of an nx × ny grid over the world
/// ([`crate::hjr::Grid::with_budget`]: square cells; empty: no new field, the last one stands).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NetField {
    /// Nodes along x.
    pub nx: usize,
    /// Nodes along y.
    pub ny: usize,
    /// V at each node, row-major with y rows (x fastest).
    pub v: Vec<f32>,
    /// u at each node.
    pub u: Vec<[f32; 2]>,
}

/// A Monte Carlo run's results.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct McRun {
    /// The perturbed start.
    pub start: Point,
    /// NeuroHJR (when a network exists).
    pub neurohjr: Option<Metrics>,
    /// The grid HJR.
    pub hjr: Metrics,
}

/// One row of the sensor-radius sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepRow {
    /// Sensor range, m.
    pub radius: f64,
    /// Controller.
    pub kind: ControllerKind,
    /// Its run.
    pub metrics: Metrics,
}

/// Worker → UI.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FromWorker {
    /// The worker has started and takes messages.
    Ready,
    /// Training progress.
    Progress {
        /// World version trained on.
        world: u64,
        /// Steps taken.
        epoch: usize,
        /// Target epoch.
        target: usize,
        /// Whether training goes on.
        training: bool,
        /// Losses of the epochs `epoch - losses.len() + 1 ..= epoch` (only the new ones).
        losses: Vec<LossComponents>,
        /// Steps per second over the last few seconds.
        epochs_per_s: f64,
        /// Milliseconds the worker spent per step on average lately.
        step_ms: f64,
        /// A non-finite loss forced a restore since the last progress.
        nan_restored: bool,
    },
    /// The current weights and their heatmap field.
    Snapshot {
        /// World version.
        world: u64,
        /// Weights.
        weights: Box<PinnWeights>,
        /// V and u on a grid.
        field: NetField,
    },
    /// A training target was reached.
    Trained {
        /// Steps taken.
        epochs: usize,
    },
    /// A run.
    Run {
        /// World version it was computed for.
        world: u64,
        /// Epoch of the weights NeuroHJR drove with (`None` for the others).
        weights_epoch: Option<usize>,
        /// Controller.
        kind: ControllerKind,
        /// Whether it was a live (automatic) run.
        live: bool,
        /// The run.
        record: Box<RunRecord>,
    },
    /// The grid minimum-time layer (sweep solver): T at nx × ny nodes of the solver's grid
    /// ([`crate::hjr::Grid::uniform`]), row by row, `None` where infinite.
    GridT {
        /// World version.
        world: u64,
        /// Nodes along x.
        nx: usize,
        /// Nodes along y.
        ny: usize,
        /// T, s.
        values: Vec<Option<f32>>,
    },
    /// Monte Carlo progress: the runs finished since the last message.
    MonteCarlo {
        /// World version.
        world: u64,
        /// Runs asked for.
        runs: usize,
        /// New results.
        results: Vec<McRun>,
        /// Wall time so far, s.
        seconds: f64,
    },
    /// The sensor sweep.
    Sweep {
        /// World version.
        world: u64,
        /// Rows.
        rows: Vec<SweepRow>,
    },
    /// Something failed: `fatal` when the worker has stopped (a panic).
    Error {
        /// What happened.
        message: String,
        /// The worker is gone and must be restarted.
        fatal: bool,
    },
}

impl ToWorker {
    /// JSON text (the browser's wire format).
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).unwrap_or_default()
    }

    /// Parses JSON text.
    pub fn from_json(text: &str) -> Result<Self, String> {
        serde_json::from_str(text).map_err(|e| e.to_string())
    }
}

impl FromWorker {
    /// JSON text (the browser's wire format).
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).unwrap_or_else(|e| {
            serde_json::to_string(&FromWorker::Error {
                message: format!("cannot encode a worker message: {e}"),
                fatal: false,
            })
            .unwrap_or_default()
        })
    }

    /// Parses JSON text.
    pub fn from_json(text: &str) -> Result<Self, String> {
        serde_json::from_str(text).map_err(|e| e.to_string())
    }
}
