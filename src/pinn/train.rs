//! Training: our own loop (Adam, full batch or mini-batches), step-wise for a UI, with NaN
//! recovery, warm starts and progress callbacks.

use super::bellman::Geometry;
use super::fused::{FusedNet, NetGrads, OutputGrads, Outputs, Tape};
use super::loss::{Batch, LossComponents, LossWeights, losses_of};
use super::model::PinnModel;
use super::reach::{ReachBatch, ReachSettings, ValueKind, reach_loss_of};
use super::sampling::{Samples, SamplingConfig, sample};
use super::{ModelConfig, PinnError, PinnWeights};
use crate::scenario::{Point, Scenario};
use burn::module::Module;
use burn::optim::{AdamConfig, GradientsParams, ModuleOptimizer};
use burn::tensor::{Device, Int, Tensor, TensorData};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::borrow::Cow;

/// The most optimiser steps a training may be set to (the paper: 10 000), so that every training
/// ends: about 14 h at the paper's full batch here.
pub const MAX_EPOCHS: usize = 1_000_000;

/// A named set of training settings.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
#[cfg_attr(not(target_arch = "wasm32"), derive(clap::ValueEnum))]
#[cfg_attr(not(target_arch = "wasm32"), value(rename_all = "lower"))]
pub enum Preset {
    /// The paper: 13 000 points, full batch, Adam 1e-3, 10 000 epochs.
    Paper,
    /// A usable policy quickly: the same points, mini-batches of 512, 1500 steps, value warm-up,
    /// reweighted losses (see [`TrainConfig::preset`]).
    Interactive,
    /// NeuroHJR-T: the reach-avoid minimum time from the HJB alone (see [`TrainConfig::preset`]).
    Reach,
}

crate::names!(Preset, "preset", {
    Interactive => "interactive",
    Paper => "paper",
    Reach => "reach",
});

impl Preset {
    /// Steps of the app's live retrain after an edit, by default: 300 for the paper's kind, 1000
    /// for NeuroHJR-T, whose time must move its shadow behind a moved obstacle (300 steps left
    /// 4 of 12 edited built-ins stalled, 1000 none: `cargo run --release --example
    /// reach_retrain`, docs/method.md).
    pub fn retrain_steps(self) -> usize {
        match self {
            Preset::Paper | Preset::Interactive => 300,
            Preset::Reach => 1000,
        }
    }
}

/// Training settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrainConfig {
    /// Network shape.
    pub model: ModelConfig,
    /// Points.
    pub sampling: SamplingConfig,
    /// Loss weights.
    pub weights: LossWeights,
    /// Adam learning rate. Default 1e-3.
    pub lr: f64,
    /// Optimiser steps ("epochs"; one step per epoch with the full batch).
    pub epochs: usize,
    /// Mini-batch size; `None`: full batch.
    pub batch: Option<usize>,
    /// Seed of the weights, the points and the batches.
    pub seed: u64,
    /// Δt of the one-step prediction in L_obstacle, s. Default 0.1.
    pub dt: f64,
    /// First steps that train L_value alone, so that ∇V is meaningful before the control losses
    /// act (otherwise L_goal saturates the control head first). Paper: 0.
    pub value_warmup: usize,
    /// Cosine decay of the learning rate from `lr` to this over `epochs`; `None`: constant.
    #[serde(default)]
    pub lr_end: Option<f64>,
    /// NeuroHJR-T's settings (used when `model.kind` is [`ValueKind::Reach`]).
    #[serde(default)]
    pub reach: ReachSettings,
}

impl TrainConfig {
    /// The settings of a preset.
    pub fn preset(p: Preset) -> Self {
        let base = Self {
            model: ModelConfig::default(),
            sampling: SamplingConfig::default(),
            weights: LossWeights::default(),
            lr: 1e-3,
            epochs: 10_000,
            batch: None,
            seed: 0,
            dt: 0.1,
            value_warmup: 0,
            lr_end: None,
            reach: ReachSettings::default(),
        };
        match p {
            Preset::Paper => base,
            // Chosen by measurement on the built-ins (docs/method.md): with the paper's weights
            // the control head saturates towards the goal within a few hundred steps and never
            // learns to avoid; a value warm-up, a sharper first layer, a larger step and weights
            // that let L_PDE and L_obstacle (over a 1 s prediction) outweigh L_goal give a
            // usable policy in 1500 mini-batch steps (~20 s here).
            Preset::Interactive => Self {
                model: ModelConfig {
                    first_gain: 5.0,
                    ..base.model
                },
                weights: LossWeights {
                    pde: 30.0,
                    value: 1.0,
                    obstacle: 10.0,
                    goal: 0.1,
                },
                lr: 3e-3,
                epochs: 1500,
                batch: Some(512),
                dt: 1.0,
                value_warmup: 500,
                ..base
            },
            // NeuroHJR-T (src/pinn/reach.rs; chosen by measurement, docs/method.md).
            Preset::Reach => Self {
                model: ModelConfig {
                    first_gain: 15.0,
                    kind: ValueKind::Reach,
                    ..base.model
                },
                sampling: SamplingConfig {
                    n_collocation: 4000,
                    n_boundary: 2000,
                    outside_only: true,
                    ..base.sampling
                },
                lr: 3e-3,
                lr_end: Some(1e-4),
                epochs: 15_000,
                batch: Some(1024),
                ..base
            },
        }
    }

    /// Steps between two refreshes of NeuroHJR-T's targets outside a retrain: `reach.refresh`,
    /// or fewer when the epoch target would otherwise see less than [`MIN_REFRESHES`] of them
    /// (at least 1). [`Trainer::refresh_interval`] is this, shortened during a retrain.
    pub fn refresh_interval(&self) -> usize {
        self.reach
            .refresh
            .min(self.epochs.div_ceil(MIN_REFRESHES))
            .max(1)
    }

    /// [`Self::refresh_interval`] during a live retrain of `steps` steps: shortened so that the
    /// retrain sees at least [`RETRAIN_REFRESHES`] refreshes (at least 1).
    pub fn retrain_refresh_interval(&self, steps: usize) -> usize {
        self.refresh_interval()
            .min(steps.div_ceil(RETRAIN_REFRESHES))
            .max(1)
    }

    /// Checks the settings.
    pub fn validate(&self) -> Result<(), PinnError> {
        self.model.validate()?;
        let bad = |field, why: &str| {
            Err(PinnError::Setting {
                field,
                why: why.to_string(),
            })
        };
        if !(self.lr > 0.0 && self.lr < 1.0) {
            return bad("lr", "must be in (0, 1)");
        }
        if self.epochs > MAX_EPOCHS {
            return bad("epochs", "at most 1 000 000");
        }
        if self.sampling.n_collocation + self.sampling.n_boundary == 0 {
            return bad("sampling", "needs at least one point");
        }
        if self.sampling.n_collocation + self.sampling.n_boundary > 1_000_000 {
            return bad("sampling", "at most 1 000 000 points");
        }
        if self.batch == Some(0) {
            return bad("batch", "must be positive");
        }
        if self.lr_end.is_some_and(|e| !(e > 0.0 && e <= self.lr)) {
            return bad("lr_end", "must be in (0, lr]");
        }
        if !self.reach.is_valid() {
            return bad(
                "reach",
                "refresh in 1..=100000, floor in (0, 1], margin in [0, 10] m, chain in 1..=64",
            );
        }
        if !(self.dt > 0.0 && self.dt.is_finite()) {
            return bad("dt", "must be positive");
        }
        let w = self.weights;
        if ![w.pde, w.value, w.obstacle, w.goal]
            .iter()
            .all(|v| v.is_finite() && *v >= 0.0)
        {
            return bad("weights", "must be finite and non-negative");
        }
        Ok(())
    }
}

impl Default for TrainConfig {
    fn default() -> Self {
        Self::preset(Preset::Interactive)
    }
}

/// What one call of [`Trainer::step`] did.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StepReport {
    /// Steps taken so far.
    pub epoch: usize,
    /// Losses at the last step (before its update).
    pub loss: LossComponents,
    /// A non-finite loss was met: the last good weights were restored and Adam restarted.
    pub nan_restored: bool,
    /// [`MAX_NAN_STREAK`] non-finite losses in a row: training cannot go on (the trainer takes no
    /// more steps).
    #[serde(default)]
    pub diverged: bool,
}

/// Non-finite losses in a row after which training gives up (each one restores the last good
/// weights, so a streak means the restored state itself fails).
pub const MAX_NAN_STREAK: usize = 20;

/// The fewest Bellman target refreshes a NeuroHJR-T training of `epochs` steps gets (see
/// [`Trainer::refresh_interval`]): the preset's 15 000 steps at one refresh every 600.
pub const MIN_REFRESHES: usize = 25;

/// Points a NeuroHJR-T retrain adds round each disc an edit moved away or deleted
/// ([`super::sampling::sample_after_edit`]): where the old network still holds that disc's
/// barrier. 800 cleared the wall edits that stalled with none (docs/method.md).
pub const VACATED_POINTS: usize = 800;

/// At most this many such points in all (a randomised world vacates every disc).
pub const VACATED_POINTS_TOTAL: usize = 2400;

/// The fewest Bellman target refreshes a retrain after an edit gets (see
/// [`Trainer::begin_retrain`]): the old network's time is too low where an obstacle now stands,
/// and value iteration from below raises it by about one move per refresh, so the refreshes of a
/// retrain must come close together (measured: `cargo run --release --example reach_retrain`).
pub const RETRAIN_REFRESHES: usize = 12;

/// The fraction of `lr` a decaying schedule (`lr_end` set) restarts from for a retrain: at the
/// schedule's end (1e-4 for the reach preset) a few hundred steps barely move the network; a
/// third of its start (1e-3) is the rate measured (`examples/reach_retrain.rs`, docs/method.md).
pub const RETRAIN_LR_FRACTION: f64 = 1.0 / 3.0;

/// The training loop over one scenario.
///
/// ```
/// use neurohjr::pinn::{Preset, TrainConfig, Trainer};
/// use neurohjr::Scenario;
/// let s = Scenario::builtin("scenario-1").unwrap();
/// let mut cfg = TrainConfig::preset(Preset::Interactive);
/// cfg.model.hidden = 16;
/// cfg.sampling.n_collocation = 200;
/// cfg.sampling.n_boundary = 100;
/// let mut t = Trainer::new(&s, cfg, None).unwrap();
/// let r = t.step(5);
/// assert_eq!(r.epoch, 5);
/// let w = t.weights().unwrap(); // portable weights: JSON, plain-Rust evaluation
/// let (_u, v) = w.eval([10.0, 10.0]);
/// assert!(v.is_finite());
/// ```
pub struct Trainer {
    cfg: TrainConfig,
    device: Device,
    model: Option<PinnModel>,
    last_good: Option<PinnModel>,
    optim: ModuleOptimizer,
    data: Batch,
    n: usize,
    rng: ChaCha8Rng,
    unsafe_radius: f64,
    geometry: Geometry,
    points_host: Vec<[f32; 2]>,
    refreshed_at: Option<usize>,
    /// The retrain in progress after an edit: (first step, steps).
    retrain: Option<(usize, usize)>,
    /// Bellman target refreshes so far (NeuroHJR-T).
    pub refreshes: usize,
    scenario_hash: String,
    /// Steps taken.
    pub epoch: usize,
    /// Times a non-finite loss forced a restore.
    pub nan_events: usize,
    /// Non-finite losses since the last finite one.
    nan_streak: usize,
    /// Loss after every step.
    pub history: Vec<LossComponents>,
    /// The fused pass's activations and scratch, reused from step to step.
    tape: Tape,
}

fn to_tensor(rows: &[[f32; 2]], device: &Device) -> Tensor<2> {
    let flat: Vec<f32> = rows.iter().flatten().copied().collect();
    Tensor::<2>::from_data(TensorData::new(flat, [rows.len(), 2]), device)
}

fn column(v: &[f32], scale: f32, device: &Device) -> Tensor<2> {
    let v: Vec<f32> = v.iter().map(|x| x * scale).collect();
    let n = v.len();
    Tensor::<2>::from_data(TensorData::new(v, [n, 1]), device)
}

impl Batch {
    /// The samples as tensors on `device` (T₀ in seconds at speed `u_max`; the reach targets start
    /// at T₀).
    pub fn from_samples(s: &Samples, u_max: f64, device: &Device) -> Batch {
        let t0 = column(&s.t0, (1.0 / u_max) as f32, device);
        Batch {
            reach: ReachBatch {
                target: t0.clone(),
                t0,
            },
            p: to_tensor(&s.points, device),
            v_true: Tensor::<2>::from_data(TensorData::new(s.v_true.clone(), [s.len(), 1]), device),
            r_goal: to_tensor(&s.r_goal, device),
            nearest: to_tensor(&s.nearest, device),
        }
    }
}

/// A fused pass's outputs as leaf tensors that keep their gradients, for burn's loss graph.
struct OutputLeaves {
    u: Tensor<2>,
    v: Tensor<2>,
    v_x: Option<Tensor<2>>,
    v_y: Option<Tensor<2>>,
}

impl OutputLeaves {
    fn new(o: &Outputs, device: &Device) -> Self {
        let n = o.v.len();
        let leaf = |v: &[f32], cols: usize| {
            Tensor::<2>::from_data(TensorData::new(v.to_vec(), [n, cols]), device).require_grad()
        };
        let tangents = o.v_x.len() == n && o.v_y.len() == n;
        Self {
            u: leaf(&o.u, 2),
            v: leaf(&o.v, 1),
            v_x: tangents.then(|| leaf(&o.v_x, 1)),
            v_y: tangents.then(|| leaf(&o.v_y, 1)),
        }
    }

    fn forward(&self) -> super::model::Forward {
        super::model::Forward {
            u: self.u.clone(),
            v: self.v.clone(),
            v_x: self.v_x.clone(),
            v_y: self.v_y.clone(),
        }
    }

    /// The loss's gradients with respect to the outputs (zeros where it does not use one).
    fn grads(&self, g: &burn::tensor::Gradients) -> OutputGrads {
        let read = |t: Option<&Tensor<2>>| {
            t.and_then(|t| t.grad(g))
                .and_then(|t| t.into_data().try_into_vec::<f32>().ok())
                .unwrap_or_default()
        };
        OutputGrads {
            u: read(Some(&self.u)),
            v: read(Some(&self.v)),
            v_x: read(self.v_x.as_ref()),
            v_y: read(self.v_y.as_ref()),
        }
    }
}

/// The fused backward's gradients as burn's parameter gradients of `model`, for Adam.
fn net_grads_params(model: &PinnModel, g: &NetGrads) -> GradientsParams {
    let mut out = GradientsParams::new();
    let mut put = |dense: &super::model::Dense, (w, b): &(Vec<f32>, Vec<f32>)| {
        let [d_in, d_out] = dense.w.val().dims();
        let device = dense.w.val().inner().device();
        out.register(
            dense.w.id,
            Tensor::<2>::from_data(TensorData::new(w.clone(), [d_in, d_out]), &device),
        );
        out.register(
            dense.b.id,
            Tensor::<2>::from_data(TensorData::new(b.clone(), [1, d_out]), &device),
        );
    };
    for (dense, g) in model.hidden.iter().zip(&g.hidden) {
        put(dense, g);
    }
    put(&model.control, &g.control);
    put(&model.value, &g.value);
    out
}

impl Trainer {
    /// A trainer on the CPU (`flex` with autodiff) for scenario `s`, from `warm` weights when
    /// given (their shape must match `cfg.model`), else from seeded initial weights.
    pub fn new(
        s: &Scenario,
        cfg: TrainConfig,
        warm: Option<&PinnWeights>,
    ) -> Result<Self, PinnError> {
        cfg.validate()?;
        let mut cfg = cfg;
        cfg.model.world = s.world;
        cfg.model.goal = s.goal;
        cfg.model.goal_radius = s.goal_radius;
        let device = Device::flex().autodiff();
        let model = match warm {
            Some(w) => {
                w.validate()?;
                if w.config.hidden != cfg.model.hidden || w.config.depth != cfg.model.depth {
                    return Err(PinnError::Model(
                        "warm-start weights have another shape".into(),
                    ));
                }
                if w.config.kind != cfg.model.kind {
                    return Err(PinnError::Model(format!(
                        "warm-start weights are a {} network, the settings train a {} one",
                        w.config.kind.name(),
                        cfg.model.kind.name()
                    )));
                }
                w.to_model(&device)
            }
            None => PinnModel::init(&cfg.model, cfg.seed, &device),
        };
        let samples = sample(s, &cfg.sampling, cfg.seed.wrapping_add(1));
        let data = Batch::from_samples(&samples, cfg.model.u_max, &device);
        Ok(Self {
            n: samples.len(),
            cfg,
            optim: AdamConfig::new().init(),
            model: Some(model),
            last_good: None,
            data,
            rng: ChaCha8Rng::seed_from_u64(cfg.seed.wrapping_add(2)),
            unsafe_radius: s.unsafe_radius(),
            geometry: Geometry::new(s, &cfg.reach, cfg.model.u_max),
            points_host: samples.points.clone(),
            refreshed_at: None,
            retrain: None,
            refreshes: usize::from(warm.is_some()),
            scenario_hash: s.content_hash(),
            device,
            epoch: warm.map_or(0, |w| w.epochs),
            nan_events: 0,
            nan_streak: 0,
            history: Vec::new(),
            tape: Tape::default(),
        })
    }

    /// The settings.
    pub fn config(&self) -> &TrainConfig {
        &self.cfg
    }

    /// Number of training points.
    pub fn points(&self) -> usize {
        self.n
    }

    /// Moves to a new scenario, keeping the weights (warm start) and Adam's state: points and
    /// targets are sampled anew.
    pub fn set_scenario(&mut self, s: &Scenario) {
        // NeuroHJR-T's old network still holds the barrier of every disc that moved away, so
        // its retrain also samples the ground they vacated.
        let vacated: Vec<Point> = match self.cfg.model.kind {
            ValueKind::Reach => self
                .geometry
                .obstacles
                .iter()
                .filter(|o| !s.obstacles.contains(o))
                .copied()
                .collect(),
            ValueKind::Safety => Vec::new(),
        };
        let per_disc = VACATED_POINTS.min(VACATED_POINTS_TOTAL / vacated.len().max(1));
        let samples = super::sampling::sample_after_edit(
            s,
            &self.cfg.sampling,
            self.cfg.seed.wrapping_add(1),
            &vacated,
            per_disc,
        );
        self.data = Batch::from_samples(&samples, self.cfg.model.u_max, &self.device);
        self.points_host = samples.points.clone();
        self.geometry = Geometry::new(s, &self.cfg.reach, self.cfg.model.u_max);
        self.refreshed_at = None;
        self.n = samples.len();
        self.unsafe_radius = s.unsafe_radius();
        self.scenario_hash = s.content_hash();
        self.cfg.model.goal = s.goal;
        self.cfg.model.goal_radius = s.goal_radius;
    }

    /// Changes the learning rate from the next step on.
    pub fn set_lr(&mut self, lr: f64) {
        if lr > 0.0 && lr < 1.0 {
            self.cfg.lr = lr;
        }
    }

    /// The learning rate of the next step: `lr`, or its cosine decay towards `lr_end` (held at
    /// `lr_end` after `epochs`). During a retrain ([`Trainer::begin_retrain`]) a decaying
    /// schedule runs again over the retrain's steps, from [`RETRAIN_LR_FRACTION`] × `lr`, when
    /// that is the larger.
    pub fn lr_now(&self) -> f64 {
        let cosine = |from: f64, end: f64, f: f64| {
            end + 0.5 * (from - end) * (1.0 + (std::f64::consts::PI * f.clamp(0.0, 1.0)).cos())
        };
        match self.cfg.lr_end {
            Some(end) if self.cfg.epochs > 0 => {
                let main = cosine(self.cfg.lr, end, self.epoch as f64 / self.cfg.epochs as f64);
                match self.retrain_now() {
                    Some((from, n)) => main.max(cosine(
                        self.cfg.lr * RETRAIN_LR_FRACTION,
                        end,
                        (self.epoch - from) as f64 / n as f64,
                    )),
                    None => main,
                }
            }
            _ => self.cfg.lr,
        }
    }

    /// Steps between two refreshes of NeuroHJR-T's targets: `reach.refresh`, or fewer when the
    /// epoch target would otherwise see less than [`MIN_REFRESHES`] of them (each refresh carries
    /// the goal's value one move further out, so a short training needs them closer together),
    /// or, during a retrain, fewer when the retrain would see less than [`RETRAIN_REFRESHES`].
    pub fn refresh_interval(&self) -> usize {
        match self.retrain_now() {
            Some((_, n)) => self.cfg.retrain_refresh_interval(n),
            None => self.cfg.refresh_interval(),
        }
    }

    /// Starts a retrain of `steps` steps from the current weights (after an edit, with
    /// [`Trainer::set_scenario`]): for its steps, NeuroHJR-T's targets are refreshed at least
    /// [`RETRAIN_REFRESHES`] times and a decaying learning rate restarts (see
    /// [`Trainer::lr_now`]). The paper's kind keeps its constant rate.
    pub fn begin_retrain(&mut self, steps: usize) {
        self.retrain = (steps > 0).then_some((self.epoch, steps));
    }

    /// The retrain in progress, if the current step is inside one.
    fn retrain_now(&self) -> Option<(usize, usize)> {
        self.retrain
            .filter(|&(from, n)| self.epoch >= from && self.epoch < from.saturating_add(n))
    }

    /// Recomputes NeuroHJR-T's Bellman targets now from the current network (what every
    /// `reach.refresh` steps do; the bench times it).
    pub fn refresh_now(&mut self) {
        if let Some(m) = self.model.take() {
            self.refresh_targets(&m);
            self.model = Some(m);
        }
    }

    /// Recomputes NeuroHJR-T's Bellman targets from a frozen copy of `model` (from the cap
    /// before a fresh network's first refresh).
    fn refresh_targets(&mut self, model: &PinnModel) {
        let frozen = model.clone().valid();
        let eval = |pts: &[[f32; 2]]| frozen.values_at(pts).0;
        let raw: Option<&super::bellman::RawEval<'_>> = if self.refreshes == 0 {
            None
        } else {
            Some(&eval)
        };
        let t =
            super::bellman::targets(&self.geometry, &self.points_host, raw, self.cfg.reach.chain);
        let n = t.len();
        self.data.reach.target = Tensor::<2>::from_data(TensorData::new(t, [n, 1]), &self.device);
        self.refreshed_at = Some(self.epoch);
        self.refreshes += 1;
    }

    /// Takes `n` optimiser steps and reports the last.
    pub fn step(&mut self, n: usize) -> StepReport {
        let mut report = StepReport {
            epoch: self.epoch,
            loss: self.history.last().copied().unwrap_or_default(),
            nan_restored: false,
            diverged: self.nan_streak >= MAX_NAN_STREAK,
        };
        for _ in 0..n {
            if self.nan_streak >= MAX_NAN_STREAK {
                report.diverged = true;
                break;
            }
            let Some(model) = self.model.take() else {
                break;
            };
            if self.cfg.model.kind == ValueKind::Reach
                && self
                    .refreshed_at
                    .is_none_or(|at| self.epoch >= at + self.refresh_interval())
            {
                self.refresh_targets(&model);
            }
            let (batch, points) = match self.cfg.batch {
                Some(b) if b < self.n => {
                    let idx: Vec<usize> = (0..b)
                        .map(|_| {
                            ((self.rng.random::<f64>() * self.n as f64) as usize).min(self.n - 1)
                        })
                        .collect();
                    let points: Vec<[f32; 2]> = idx.iter().map(|&i| self.points_host[i]).collect();
                    let idx: Vec<i64> = idx.iter().map(|&i| i as i64).collect();
                    let idx = Tensor::<1, Int>::from_data(TensorData::new(idx, [b]), &self.device);
                    (self.data.select(idx), Cow::Owned(points))
                }
                // The full batch: the points as they are, no copy per step.
                _ => (
                    self.data.clone(),
                    Cow::Borrowed(self.points_host.as_slice()),
                ),
            };
            let weights = if self.epoch < self.cfg.value_warmup {
                LossWeights {
                    pde: 0.0,
                    obstacle: 0.0,
                    goal: 0.0,
                    ..self.cfg.weights
                }
            } else {
                self.cfg.weights
            };
            // The network runs fused (forward with tangents, hand-written backward); the loss
            // graph is burn's, on the outputs as leaf tensors.
            let net = match FusedNet::from_model(&model) {
                Ok(net) => net,
                Err(_) => {
                    self.model = Some(model);
                    break;
                }
            };
            let tangents = self.cfg.model.kind == ValueKind::Safety;
            let out = net.forward_into(&points, tangents, &mut self.tape);
            let leaves = OutputLeaves::new(&out, &self.device);
            let (total, parts) = match self.cfg.model.kind {
                ValueKind::Safety => losses_of(
                    leaves.forward(),
                    &batch,
                    &weights,
                    self.unsafe_radius,
                    self.cfg.dt,
                ),
                ValueKind::Reach => {
                    reach_loss_of(leaves.v.clone(), &batch.reach, self.geometry.t_scale())
                }
            };
            let read = |t: Tensor<1>| f64::from(t.into_scalar::<f32>());
            let loss = LossComponents {
                total: read(total.clone()),
                pde: read(parts[0].clone()),
                value: read(parts[1].clone()),
                obstacle: read(parts[2].clone()),
                goal: read(parts[3].clone()),
            };
            if !loss.total.is_finite() {
                // Restore the last good weights and restart Adam, whose moments saw the blow-up.
                self.model = Some(self.last_good.clone().unwrap_or(model));
                self.optim = AdamConfig::new().init();
                self.nan_events += 1;
                self.nan_streak += 1;
                report.nan_restored = true;
                continue;
            }
            self.nan_streak = 0;
            self.last_good = Some(model.clone());
            let g = leaves.grads(&total.backward());
            let grads = net_grads_params(&model, &net.backward(&mut self.tape, &g));
            let lr = self.lr_now();
            self.model = Some(self.optim.step(lr, model, grads));
            self.epoch += 1;
            self.history.push(loss);
            report.epoch = self.epoch;
            report.loss = loss;
        }
        report
    }

    /// Trains up to the configured epochs; `progress` sees each report and returns false to
    /// cancel. Steps are taken `chunk` at a time between callbacks.
    pub fn train(
        &mut self,
        chunk: usize,
        progress: &mut dyn FnMut(&StepReport) -> bool,
    ) -> StepReport {
        let mut last = self.step(0);
        while self.epoch < self.cfg.epochs {
            let n = chunk.max(1).min(self.cfg.epochs - self.epoch);
            last = self.step(n);
            if last.diverged || !progress(&last) {
                break;
            }
        }
        last
    }

    /// The current weights, portable.
    pub fn weights(&self) -> Result<PinnWeights, PinnError> {
        let m = self
            .model
            .as_ref()
            .or(self.last_good.as_ref())
            .ok_or_else(|| PinnError::Model("no model".into()))?;
        let mut w = PinnWeights::from_model(
            &m.clone().valid(),
            self.cfg.model,
            self.scenario_hash.clone(),
            self.epoch,
        )?;
        if self.cfg.model.kind == ValueKind::Reach {
            w.barrier = Some(self.geometry.barrier());
        }
        Ok(w)
    }

    /// The burn model being trained (for tests and batch evaluation).
    pub fn model(&self) -> Option<&PinnModel> {
        self.model.as_ref()
    }
}
