//! The compute worker's engine: one state machine that trains, rolls out, runs the Monte Carlo
//! and solves the grid layer in bounded slices, driven by [`ToWorker`] messages and answering with
//! [`FromWorker`] ones. The native thread, the browser's Web Worker and the tests' synchronous
//! backend all run this same code.

use super::protocol::{FromWorker, McRun, NetField, RunSettings, SweepRow, ToWorker, WorldSpec};
use crate::dynamics::BoxDynamics;
use crate::hjr::{self, Grid, Method, SolveSettings};
use crate::pinn::{Engage, PinnWeights, TrainConfig, Trainer, ValueKind, network_controller};
use crate::report::{LatencyMode, McMethod, ReproduceConfig, monte_carlo_run, world_name};
use crate::sim::{
    Controller, ControllerKind, HjrController, HjrControllerSettings, Latency, Rollout,
    RolloutConfig, StraightController,
};
use std::collections::VecDeque;
use web_time::Instant;

/// Seconds between weight snapshots while training (the UI's heatmap and live runs follow them).
pub const SNAPSHOT_EVERY_S: f64 = 0.5;
/// Seconds between heatmap fields while training (the snapshots between carry the weights only,
/// with an empty field: the field is a forward pass over every node).
pub const FIELD_EVERY_S: f64 = 1.0;
/// Heatmap nodes per axis in a snapshot while training.
pub const FIELD_TRAINING: usize = 64;
/// Heatmap nodes per axis when training stops.
pub const FIELD_IDLE: usize = 128;
/// Share of a slice a run under way takes while training goes on (all of it otherwise).
pub const RUN_SHARE: f64 = 0.125;
/// Control steps of a run between clock checks.
const RUN_CHUNK: usize = 64;
/// The most Monte Carlo runs one request may ask for (more is clamped to it).
pub const MAX_MONTE_CARLO_RUNS: usize = 1000;
/// The most sensor ranges one sweep request may list (the rest are dropped).
pub const MAX_SWEEP_RANGES: usize = 16;
/// The most nodes per axis of the grid T layer (a finer request is clamped to it).
pub const MAX_GRID_T_NODES: usize = 721;

/// A queued job.
#[derive(Debug, Clone, PartialEq)]
enum Job {
    /// Roll out one controller from the start.
    Run { kind: ControllerKind, live: bool },
    /// The grid minimum-time layer.
    GridT,
}

/// A run being advanced.
struct ActiveRun {
    kind: ControllerKind,
    live: bool,
    weights_epoch: Option<usize>,
    controller: Box<dyn Controller>,
    rollout: Rollout,
}

/// A Monte Carlo in progress.
struct McJob {
    runs: usize,
    done: usize,
    started: Instant,
}

/// A sensor sweep in progress: the rows still to run.
struct SweepJob {
    todo: VecDeque<(f64, ControllerKind)>,
    rows: Vec<SweepRow>,
}

/// The worker's state.
pub struct Engine {
    world: Option<WorldSpec>,
    trainer: Option<Trainer>,
    weights: Option<PinnWeights>,
    /// Train until this epoch while `training`.
    target: usize,
    training: bool,
    runs: RunSettings,
    grid_t_nodes: usize,
    jobs: VecDeque<Job>,
    active: Option<ActiveRun>,
    mc: Option<McJob>,
    sweep: Option<SweepJob>,
    out: Vec<FromWorker>,
    /// Entries of the trainer's loss history already reported.
    losses_sent: usize,
    last_snapshot: Option<Instant>,
    last_field: Option<Instant>,
    /// (time, epoch) samples of the last few seconds, for the rate.
    rate: VecDeque<(Instant, usize)>,
    step_ms: f64,
    nan_restored: bool,
    progress_dirty: bool,
}

impl Default for Engine {
    fn default() -> Self {
        Self::new()
    }
}

impl Engine {
    /// An engine with no world yet.
    pub fn new() -> Self {
        Self {
            world: None,
            trainer: None,
            weights: None,
            target: 0,
            training: false,
            runs: RunSettings::default(),
            grid_t_nodes: 0,
            jobs: VecDeque::new(),
            active: None,
            mc: None,
            sweep: None,
            out: Vec::new(),
            losses_sent: 0,
            last_snapshot: None,
            last_field: None,
            rate: VecDeque::new(),
            step_ms: 0.0,
            nan_restored: false,
            progress_dirty: false,
        }
    }

    /// Whether there is work to do (training, runs, Monte Carlo, a sweep, queued jobs). An idle
    /// engine waits for the next message.
    pub fn busy(&self) -> bool {
        self.training
            || self.active.is_some()
            || !self.jobs.is_empty()
            || self.mc.is_some()
            || self.sweep.is_some()
    }

    /// Whether training is running.
    pub fn is_training(&self) -> bool {
        self.training
    }

    /// The current epoch (0 without a trainer).
    pub fn epoch(&self) -> usize {
        self.trainer.as_ref().map_or_else(
            || self.weights.as_ref().map_or(0, |w| w.epochs),
            |t| t.epoch,
        )
    }

    fn error(&mut self, message: impl Into<String>) {
        self.out.push(FromWorker::Error {
            message: message.into(),
            fatal: false,
        });
    }

    fn world_version(&self) -> u64 {
        self.world.as_ref().map_or(0, |w| w.version)
    }

    /// Takes one message.
    pub fn handle(&mut self, msg: ToWorker) {
        match msg {
            ToWorker::World { world, retrain } => self.set_world(*world, retrain),
            ToWorker::Config(cfg) => self.set_config(*cfg),
            ToWorker::Train { until } => {
                if self.ensure_trainer() {
                    self.target = until;
                    self.training = self.epoch() < until;
                    self.progress_dirty = true;
                    if !self.training {
                        self.finish_training();
                    }
                }
            }
            ToWorker::Step { n } => {
                if self.ensure_trainer() {
                    self.target = self.epoch() + n;
                    self.training = n > 0;
                    self.progress_dirty = true;
                }
            }
            ToWorker::Pause => {
                if self.training {
                    self.training = false;
                    self.progress_dirty = true;
                    self.snapshot(FIELD_IDLE);
                    self.queue_live_neurohjr();
                }
            }
            ToWorker::Reset => self.reset(),
            ToWorker::Weights(w) => match w.validate() {
                Ok(()) => {
                    self.weights = Some(*w);
                    self.trainer = None;
                    self.training = false;
                    self.progress_dirty = true;
                    self.snapshot(FIELD_IDLE);
                    self.queue_live_neurohjr();
                }
                Err(e) => self.error(format!("weights refused: {e}")),
            },
            ToWorker::Runs(settings) => {
                self.runs = *settings;
                // New settings supersede the runs under way.
                self.jobs.retain(|j| !matches!(j, Job::Run { .. }));
                self.active = None;
                if self.runs.live {
                    self.queue_runs(true);
                }
            }
            ToWorker::RunNow => {
                self.jobs.retain(|j| !matches!(j, Job::Run { .. }));
                self.active = None;
                self.queue_runs(false);
            }
            ToWorker::MonteCarlo { runs } => {
                self.mc = Some(McJob {
                    runs: runs.clamp(1, MAX_MONTE_CARLO_RUNS),
                    done: 0,
                    started: Instant::now(),
                });
            }
            ToWorker::SensorSweep { radii } => {
                let mut todo = VecDeque::new();
                for r in radii
                    .into_iter()
                    .filter(|r| r.is_finite() && *r > 0.0)
                    .take(MAX_SWEEP_RANGES)
                {
                    todo.push_back((r, ControllerKind::NeuroHjr));
                    todo.push_back((r, ControllerKind::Hjr));
                }
                self.sweep = Some(SweepJob {
                    todo,
                    rows: Vec::new(),
                });
            }
            ToWorker::Cancel => {
                self.mc = None;
                self.sweep = None;
            }
            ToWorker::GridT { nodes } => {
                self.grid_t_nodes = nodes.min(MAX_GRID_T_NODES);
                self.jobs.retain(|j| *j != Job::GridT);
                if self.grid_t_nodes >= 2 {
                    self.jobs.push_front(Job::GridT);
                }
            }
            ToWorker::Panic => panic!("selftest: a deliberate panic in the compute worker"),
        }
    }

    fn set_world(&mut self, world: WorldSpec, retrain: Option<usize>) {
        // Everything computed for the old world is superseded.
        self.jobs.clear();
        self.active = None;
        self.mc = None;
        self.sweep = None;
        let config_changed = self
            .world
            .as_ref()
            .is_some_and(|w| !same_training(&w.config, &world.config));
        let size_changed = self
            .world
            .as_ref()
            .is_some_and(|w| w.scenario.world != world.scenario.world);
        self.world = Some(world);
        if config_changed || size_changed {
            self.rebuild_trainer();
        } else if let (Some(t), Some(w)) = (self.trainer.as_mut(), self.world.as_ref()) {
            t.set_scenario(&w.scenario);
        }
        if let Some(n) = retrain
            && n > 0
            && (self.trainer.is_some() || self.weights.is_some())
            && self.ensure_trainer()
        {
            let from = self.epoch();
            if let Some(t) = self.trainer.as_mut() {
                t.begin_retrain(n);
            }
            self.target = if self.training {
                self.target.max(from + n)
            } else {
                from + n
            };
            self.training = true;
            self.progress_dirty = true;
        }
        if self.grid_t_nodes >= 2 {
            self.jobs.push_back(Job::GridT);
        }
        if self.runs.live {
            self.queue_runs(true);
        }
    }

    fn set_config(&mut self, cfg: TrainConfig) {
        if let Some(w) = self.world.as_mut() {
            if same_training(&w.config, &cfg) {
                w.config = cfg;
                if let Some(t) = self.trainer.as_mut() {
                    t.set_lr(cfg.lr);
                }
                return;
            }
            w.config = cfg;
            self.rebuild_trainer();
        }
    }

    /// Drops the trainer, keeping its weights, so that the next step builds a new one (new
    /// settings or world size), warm from them.
    fn rebuild_trainer(&mut self) {
        if let Some(t) = &self.trainer
            && t.epoch > 0
            && let Ok(w) = t.weights()
        {
            self.weights = Some(w);
        }
        self.trainer = None;
        if self.training && !self.ensure_trainer() {
            self.training = false;
        }
    }

    fn reset(&mut self) {
        self.training = false;
        self.trainer = None;
        self.weights = None;
        self.target = 0;
        self.jobs.retain(|j| {
            !matches!(
                j,
                Job::Run {
                    kind: ControllerKind::NeuroHjr,
                    ..
                }
            )
        });
        if self
            .active
            .as_ref()
            .is_some_and(|a| a.kind == ControllerKind::NeuroHjr)
        {
            self.active = None;
        }
        self.ensure_trainer();
        self.progress_dirty = true;
    }

    /// A trainer for the current world, warm from the current weights (fresh when they do not
    /// fit). False (with an error message) when there is no world or it cannot train.
    fn ensure_trainer(&mut self) -> bool {
        if self.trainer.is_some() {
            return true;
        }
        let Some(w) = self.world.as_ref() else {
            self.error("no world to train on yet");
            return false;
        };
        let made = Trainer::new(&w.scenario, w.config, self.weights.as_ref()).or_else(|e| {
            if self.weights.is_some() {
                Trainer::new(&w.scenario, w.config, None)
                    .map_err(|e2| format!("cannot train: {e2}"))
                    .inspect(|_| {
                        self.out.push(FromWorker::Error {
                            message: format!("started from fresh weights ({e})"),
                            fatal: false,
                        });
                    })
            } else {
                Err(format!("cannot train: {e}"))
            }
        });
        match made {
            Ok(t) => {
                self.losses_sent = 0;
                self.trainer = Some(t);
                true
            }
            Err(e) => {
                self.error(e);
                false
            }
        }
    }

    fn queue_runs(&mut self, live: bool) {
        for kind in self.runs.controllers.clone() {
            if kind == ControllerKind::NeuroHjr && self.weights.is_none() {
                continue;
            }
            self.jobs.push_back(Job::Run { kind, live });
        }
    }

    /// A live NeuroHJR run on the newest weights, unless one is queued already (one under way
    /// keeps going; the queued one follows it).
    fn queue_live_neurohjr(&mut self) {
        let wanted = self.runs.live
            && self.weights.is_some()
            && self.runs.controllers.contains(&ControllerKind::NeuroHjr);
        let queued = self.jobs.iter().any(|j| {
            matches!(
                j,
                Job::Run {
                    kind: ControllerKind::NeuroHjr,
                    ..
                }
            )
        });
        // One queued behind a running one: the run that follows drives the newest weights (the
        // last snapshot of a training would otherwise be left with an older route).
        if wanted && !queued {
            self.jobs.push_back(Job::Run {
                kind: ControllerKind::NeuroHjr,
                live: true,
            });
        }
    }

    fn rollout_config(&self, sensor_range: f64) -> RolloutConfig {
        RolloutConfig {
            dynamics: BoxDynamics::default(),
            sensor_range,
            max_time: self.runs.max_time,
            latency: if self.runs.latency_measured {
                Latency::Measured
            } else {
                Latency::None
            },
        }
    }

    fn controller(&self, kind: ControllerKind) -> Option<Box<dyn Controller>> {
        let d = BoxDynamics::default();
        match kind {
            // By the network's kind (NeuroHJR-T takes the run settings' safety check).
            ControllerKind::NeuroHjr => self.weights.as_ref().map(|w| {
                network_controller(w, self.runs.neurohjr(), Engage::default(), d)
                    as Box<dyn Controller>
            }),
            ControllerKind::Hjr => Some(Box::new(HjrController::new(
                HjrControllerSettings {
                    method: self.runs.hjr_method,
                    ..HjrControllerSettings::default()
                },
                d,
            ))),
            ControllerKind::Straight => Some(Box::new(StraightController { dynamics: d })),
        }
    }

    fn start_job(&mut self, job: Job) {
        let Some(world) = self.world.as_ref() else {
            return;
        };
        match job {
            Job::GridT => {
                let n = self.grid_t_nodes;
                let st = SolveSettings::new(Method::Sweep, n);
                match hjr::solve(&world.scenario, &st) {
                    Ok(v) => {
                        let values = v
                            .values
                            .iter()
                            .map(|t| t.is_finite().then_some(*t as f32))
                            .collect();
                        self.out.push(FromWorker::GridT {
                            world: world.version,
                            nx: v.grid.nx,
                            ny: v.grid.ny,
                            values,
                        });
                    }
                    Err(e) => self.error(format!("grid solve failed: {e}")),
                }
            }
            Job::Run { kind, live } => {
                let Some(mut controller) = self.controller(kind) else {
                    return;
                };
                let s = &world.scenario;
                let cfg = self.rollout_config(self.runs.sensor_range);
                let rollout = Rollout::new(s, s.start, None, controller.as_mut(), &cfg);
                self.active = Some(ActiveRun {
                    kind,
                    live,
                    weights_epoch: (kind == ControllerKind::NeuroHjr)
                        .then(|| self.weights.as_ref().map(|w| w.epochs))
                        .flatten(),
                    controller,
                    rollout,
                });
            }
        }
    }

    /// Advances the active run for about `ms`; emits it when it ends.
    fn advance_run(&mut self, ms: f64) {
        let clock = Instant::now();
        let Some(a) = self.active.as_mut() else {
            return;
        };
        loop {
            if a.rollout.advance(a.controller.as_mut(), RUN_CHUNK) {
                break;
            }
            if elapsed_ms(clock) >= ms {
                return;
            }
        }
        if let Some(a) = self.active.take() {
            self.out.push(FromWorker::Run {
                world: self.world_version(),
                weights_epoch: a.weights_epoch,
                kind: a.kind,
                live: a.live,
                record: Box::new(a.rollout.finish()),
            });
        }
    }

    /// Trains for about `ms`.
    fn train_for(&mut self, ms: f64) {
        let clock = Instant::now();
        let Some(t) = self.trainer.as_mut() else {
            self.training = false;
            return;
        };
        while t.epoch < self.target {
            let c = Instant::now();
            let r = t.step(1);
            self.nan_restored |= r.nan_restored;
            if r.diverged {
                self.training = false;
                self.progress_dirty = true;
                self.out.push(FromWorker::Error {
                    message: format!(
                        "training diverged at epoch {}: non-finite losses in a row; try a \
                         smaller learning rate",
                        t.epoch
                    ),
                    fatal: false,
                });
                return;
            }
            let dt = elapsed_ms(c);
            self.step_ms = if self.step_ms > 0.0 {
                0.8 * self.step_ms + 0.2 * dt
            } else {
                dt
            };
            self.progress_dirty = true;
            if elapsed_ms(clock) >= ms {
                break;
            }
        }
        let epoch = t.epoch;
        let now = Instant::now();
        self.rate.push_back((now, epoch));
        while self.rate.len() > 2
            && self
                .rate
                .front()
                .is_some_and(|(t0, _)| now.duration_since(*t0).as_secs_f64() > 3.0)
        {
            self.rate.pop_front();
        }
        if epoch >= self.target {
            self.finish_training();
        } else if self
            .last_snapshot
            .is_none_or(|s| now.duration_since(s).as_secs_f64() >= SNAPSHOT_EVERY_S)
        {
            self.snapshot(FIELD_TRAINING);
            self.queue_live_neurohjr();
        }
    }

    fn finish_training(&mut self) {
        self.training = false;
        self.progress_dirty = true;
        self.snapshot(FIELD_IDLE);
        self.flush_progress();
        self.out.push(FromWorker::Trained {
            epochs: self.epoch(),
        });
        self.queue_live_neurohjr();
    }

    /// Sends the current weights and their field at `n` nodes per axis (while training, only
    /// every [`FIELD_EVERY_S`]; an empty field means "unchanged").
    fn snapshot(&mut self, n: usize) {
        let now = Instant::now();
        self.last_snapshot = Some(now);
        if let Some(t) = &self.trainer
            && t.epoch > 0
        {
            match t.weights() {
                Ok(w) => self.weights = Some(w),
                Err(e) => {
                    self.error(format!("cannot read the weights: {e}"));
                    return;
                }
            }
        }
        let (Some(w), Some(world)) = (self.weights.as_ref(), self.world.as_ref()) else {
            return;
        };
        let due = !self.training
            || self
                .last_field
                .is_none_or(|t| now.duration_since(t).as_secs_f64() >= FIELD_EVERY_S);
        let field = if due {
            self.last_field = Some(now);
            let grid = Grid::with_budget(world.scenario.world, n);
            let (v, u) = w.field(&grid);
            NetField {
                nx: grid.nx,
                ny: grid.ny,
                v: v.into_iter().map(|x| x as f32).collect(),
                u: u.into_iter().map(|p| [p[0] as f32, p[1] as f32]).collect(),
            }
        } else {
            NetField {
                nx: 0,
                ny: 0,
                v: Vec::new(),
                u: Vec::new(),
            }
        };
        self.out.push(FromWorker::Snapshot {
            world: world.version,
            weights: Box::new(w.clone()),
            field,
        });
    }

    fn flush_progress(&mut self) {
        if !self.progress_dirty {
            return;
        }
        self.progress_dirty = false;
        let (epoch, losses) = match &self.trainer {
            Some(t) => {
                let from = self.losses_sent.min(t.history.len());
                self.losses_sent = t.history.len();
                (t.epoch, t.history[from..].to_vec())
            }
            None => (self.epoch(), Vec::new()),
        };
        let epochs_per_s = match (self.rate.front(), self.rate.back()) {
            (Some(a), Some(b)) if b.0 > a.0 => {
                (b.1 - a.1) as f64 / b.0.duration_since(a.0).as_secs_f64()
            }
            _ => 0.0,
        };
        self.out.push(FromWorker::Progress {
            world: self.world_version(),
            epoch,
            target: self.target,
            training: self.training,
            losses,
            epochs_per_s,
            step_ms: self.step_ms,
            nan_restored: std::mem::take(&mut self.nan_restored),
        });
    }

    /// One Monte Carlo run (NeuroHJR and the grid HJR from the same perturbation), through
    /// `report`'s Monte Carlo, so that a built-in's figures equal `reproduce`'s under the same
    /// settings.
    fn monte_carlo_run(&mut self) {
        let (Some(mc), Some(world)) = (self.mc.as_ref(), self.world.as_ref()) else {
            self.mc = None;
            return;
        };
        let k = mc.done;
        let cfg = ReproduceConfig {
            hjr_method: self.runs.hjr_method,
            latency: if self.runs.latency_measured {
                LatencyMode::Measured
            } else {
                LatencyMode::None
            },
            ..ReproduceConfig::default()
        };
        // The network's row is NeuroHJR's or NeuroHJR-T's by the network's kind.
        let reach = self
            .weights
            .as_ref()
            .is_some_and(|w| w.config.kind == ValueKind::Reach);
        let (w, wt, nn) = if reach {
            (None, self.weights.as_ref(), McMethod::NeuroHjrT)
        } else {
            (self.weights.as_ref(), None, McMethod::NeuroHjr)
        };
        let rows = monte_carlo_run(
            &world_name(&world.scenario),
            &world.scenario,
            w,
            wt,
            &cfg,
            self.runs.sensor_range,
            self.runs.switch,
            &[nn, McMethod::Hjr],
            k,
        );
        let pick = |m: McMethod| rows.iter().find(|r| r.method == m);
        let Some(hjr) = pick(McMethod::Hjr) else {
            return;
        };
        let run = McRun {
            start: hjr.start,
            neurohjr: pick(nn).map(|r| r.metrics.clone()),
            hjr: hjr.metrics.clone(),
        };
        let version = world.version;
        if let Some(mc) = self.mc.as_mut() {
            mc.done += 1;
            self.out.push(FromWorker::MonteCarlo {
                world: version,
                runs: mc.runs,
                results: vec![run],
                seconds: mc.started.elapsed().as_secs_f64(),
            });
            if mc.done >= mc.runs {
                self.mc = None;
            }
        }
    }

    /// One row of the sensor sweep.
    fn sweep_row(&mut self) {
        let Some(world) = self.world.as_ref() else {
            self.sweep = None;
            return;
        };
        let s = world.scenario.clone();
        let version = world.version;
        let Some((radius, kind)) = self.sweep.as_mut().and_then(|j| j.todo.pop_front()) else {
            return;
        };
        if let Some(mut c) = self.controller(kind) {
            let cfg = self.rollout_config(radius);
            let mut r = Rollout::new(&s, s.start, None, c.as_mut(), &cfg);
            while !r.advance(c.as_mut(), usize::MAX) {}
            if let Some(j) = self.sweep.as_mut() {
                j.rows.push(SweepRow {
                    radius,
                    kind,
                    metrics: r.finish().metrics,
                });
            }
        }
        if self.sweep.as_ref().is_some_and(|j| j.todo.is_empty())
            && let Some(j) = self.sweep.take()
        {
            self.out.push(FromWorker::Sweep {
                world: version,
                rows: j.rows,
            });
        }
    }

    /// Works for about `budget_ms` (one slice between messages) and returns what it has to say.
    /// Queued jobs start first; then a run under way takes [`RUN_SHARE`] of the slice and
    /// training (and a Monte Carlo or sweep) the rest, so that the routes follow training
    /// without slowing it by more than that share.
    pub fn work(&mut self, budget_ms: f64) -> Vec<FromWorker> {
        let clock = Instant::now();
        while elapsed_ms(clock) < budget_ms {
            if self.active.is_none()
                && let Some(job) = self.jobs.pop_front()
            {
                self.start_job(job);
                continue;
            }
            let mut did = false;
            if self.active.is_some() {
                self.advance_run(budget_ms * RUN_SHARE);
                did = true;
            }
            if self.training {
                self.train_for(budget_ms * (1.0 - RUN_SHARE));
                did = true;
            }
            if self.mc.is_some() {
                self.monte_carlo_run();
                did = true;
            } else if self.sweep.is_some() {
                self.sweep_row();
                did = true;
            }
            if !did {
                break;
            }
        }
        self.flush_progress();
        std::mem::take(&mut self.out)
    }
}

/// Whether two training settings differ only in what a running trainer can take (the epoch
/// target and the learning rate).
fn same_training(a: &TrainConfig, b: &TrainConfig) -> bool {
    let strip = |c: &TrainConfig| TrainConfig {
        epochs: 0,
        lr: 0.0,
        model: crate::pinn::ModelConfig {
            world: [0.0, 0.0],
            ..c.model
        },
        ..*c
    };
    strip(a) == strip(b)
}

fn elapsed_ms(since: Instant) -> f64 {
    since.elapsed().as_secs_f64() * 1e3
}
