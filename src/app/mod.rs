//! The egui app: world editor, heatmap layers, live training, runs and Monte Carlo.
//!
//! The same core as the CLI (`scenario`, `hjr`, `pinn`, `sim`, `report`) does every computation;
//! this layer only schedules it (time-sliced per frame) and draws it. It never panics on user
//! input: every edit is validated first and refused with a visible message.

mod heat;
mod panels;
pub mod platform;
mod plot;
mod view;
#[cfg(target_arch = "wasm32")]
pub mod web;

pub use heat::Layer;
pub use platform::log_line;

use crate::dynamics::BoxDynamics;
use crate::hjr::{self, Grid, Method, SolveSettings, ValueGrid};
use crate::pinn::{
    NeuroHjrController, NeuroHjrSettings, PinnWeights, Preset, TrainConfig, Trainer, v_true,
};
use crate::report::{ReproduceConfig, perturbation};
use crate::scenario::{Point, Scenario};
use crate::share::{SharedState, parse_url};
use crate::sim::{
    Controller, HjrController, HjrControllerSettings, Latency, Metrics, RolloutConfig, RunRecord,
    StraightController, rollout,
};
use std::sync::{Arc, Mutex};
use web_time::Instant;

/// Storage key of the shared state (eframe persistence).
const KEY_STATE: &str = "neurohjr.state";
/// Storage key of the trained weights.
const KEY_WEIGHTS: &str = "neurohjr.weights";
/// Heatmap resolution while training (nodes per axis).
const FIELD_TRAINING: usize = 64;
/// Heatmap resolution at rest.
const FIELD_IDLE: usize = 128;
/// Grid of the min-time layer (0.25 m spacing, the sweep solver).
const GRID_T_NODES: usize = 181;
/// Epochs between `neurohjr: epoch` log lines.
const LOG_EVERY: usize = 50;

/// A controller the run panel can roll out.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ctrl {
    /// The learned NeuroHJR switching controller.
    NeuroHjr,
    /// Conventional grid HJR, replanning on sensing.
    Hjr,
    /// The straight line to the goal (no avoidance).
    Straight,
}

impl Ctrl {
    /// All controllers, in table order.
    pub const ALL: [Ctrl; 3] = [Ctrl::NeuroHjr, Ctrl::Hjr, Ctrl::Straight];

    /// Name in logs and tables.
    pub fn name(self) -> &'static str {
        match self {
            Ctrl::NeuroHjr => "neurohjr",
            Ctrl::Hjr => "hjr",
            Ctrl::Straight => "straight",
        }
    }

    fn color(self) -> egui::Color32 {
        match self {
            Ctrl::NeuroHjr => egui::Color32::from_rgb(200, 40, 160),
            Ctrl::Hjr => egui::Color32::from_rgb(230, 120, 0),
            Ctrl::Straight => egui::Color32::from_rgb(90, 90, 90),
        }
    }
}

/// A dropped file's name and its bytes (or why they could not be read).
type Dropped = (String, Result<Vec<u8>, String>);

/// A status message under the top bar.
struct Message {
    text: String,
    error: bool,
    at: Instant,
}

/// The cached fields behind the heatmap layers.
#[derive(Default)]
struct Fields {
    /// Nodes per axis of `v_net`/`v_true`.
    n: usize,
    /// (scenario version, weights version) the fields were computed for.
    key: (u64, u64),
    v_net: Vec<f64>,
    u_net: Vec<Point>,
    v_true: Vec<f64>,
    contour: Vec<[Point; 2]>,
    /// Min-time T on [`GRID_T_NODES`] (scenario version it belongs to).
    grid_t: Option<(u64, ValueGrid)>,
    texture: Option<egui::TextureHandle>,
    texture_key: Option<(Layer, u64, u64, usize)>,
    range: (f64, f64),
}

/// Monte Carlo in progress or done, for the current world.
struct MonteCarlo {
    runs: usize,
    done: usize,
    /// Per run: NeuroHJR metrics (when a network exists) and HJR metrics.
    results: Vec<(Option<Metrics>, Metrics)>,
    started: Instant,
}

/// Training throughput and frame-rate meters.
struct Meters {
    frames: Vec<f64>,
    epochs_at: Vec<(f64, usize)>,
    /// Per frame: milliseconds of training and of the rest of the app's own CPU work (fields,
    /// layout); drawing by the browser comes on top.
    cpu_ms: Vec<(f64, f64)>,
    /// The current frame's training time and start.
    frame_train_ms: f64,
    frame_start: Option<Instant>,
    last_stats: f64,
    t0: Instant,
}

impl Meters {
    fn now(&self) -> f64 {
        self.t0.elapsed().as_secs_f64()
    }

    fn fps(&self) -> f64 {
        let n = self.frames.len();
        if n < 2 {
            return 0.0;
        }
        let span = self.frames[n - 1] - self.frames[0];
        if span > 0.0 {
            (n - 1) as f64 / span
        } else {
            0.0
        }
    }

    fn epochs_per_s(&self) -> f64 {
        match (self.epochs_at.first(), self.epochs_at.last()) {
            (Some(a), Some(b)) if b.0 > a.0 => (b.1 - a.1) as f64 / (b.0 - a.0),
            _ => 0.0,
        }
    }
}

/// The training time slice: the budget holds on average. Each frame adds the budget to a credit
/// (banked up to one step beyond it), and a step runs while the credit covers the last step's
/// duration, so a budget shorter than one step trains every few frames instead of slowing every
/// frame.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TrainBudget {
    credit_ms: f64,
    step_ms: f64,
}

impl TrainBudget {
    /// Starts a frame with `budget_ms` of training time.
    pub fn begin_frame(&mut self, budget_ms: f64) {
        self.credit_ms = (self.credit_ms + budget_ms).min(budget_ms + self.step_ms);
    }

    /// Whether another step fits (the last step's duration predicts the next).
    pub fn may_step(&self) -> bool {
        self.credit_ms > 0.0 && self.credit_ms >= self.step_ms
    }

    /// Records a step that took `ms`.
    pub fn spent(&mut self, ms: f64) {
        self.step_ms = ms;
        self.credit_ms -= ms;
    }
}

/// The app.
pub struct NeuroHjrApp {
    state: SharedState,
    /// Bumped on every committed world edit.
    scenario_version: u64,
    trainer: Option<Trainer>,
    training: bool,
    /// Milliseconds of training per frame.
    budget_ms: f64,
    train_budget: TrainBudget,
    /// `?selftest=panic` was in the URL: panic on the first frame.
    selftest_panic: bool,
    weights: Option<PinnWeights>,
    weights_version: u64,
    snapshot_at: f64,
    log_from: usize,
    fields: Fields,
    layer: Layer,
    show_contour: bool,
    show_arrows: bool,
    runs: Vec<(Ctrl, RunRecord)>,
    run_enabled: [bool; 3],
    hjr_method: Method,
    latency_measured: bool,
    /// NeuroHJR's one-step safety check (`NeuroHjrSettings::shield`); off shows the network alone.
    shield: bool,
    playhead: f64,
    playing: bool,
    speed: f64,
    mc: Option<MonteCarlo>,
    mc_runs: usize,
    sweep: Vec<(f64, Ctrl, Metrics)>,
    message: Option<Message>,
    view: view::ViewState,
    json_text: String,
    screenshot: Arc<Mutex<Option<Arc<egui::ColorImage>>>>,
    /// Dropped files read (asynchronously on the web), waiting to be imported.
    inbox: Arc<Mutex<Vec<Dropped>>>,
    shot_rect: Option<egui::Rect>,
    meters: Meters,
    ready_logged: bool,
    last_url: String,
    url_at: f64,
}

/// Installs the embedded fonts (eframe's `default_fonts` feature cannot be resolved here, see
/// `../shared/notes/web-toolchain.md`): without them every glyph renders as a box.
pub fn install_fonts(ctx: &egui::Context) {
    use egui::{FontData, FontDefinitions, FontFamily};
    let mut fonts = FontDefinitions::empty();
    let add = |fonts: &mut FontDefinitions, name: &str, bytes: &'static [u8]| {
        fonts
            .font_data
            .insert(name.to_owned(), Arc::new(FontData::from_static(bytes)));
    };
    add(
        &mut fonts,
        "Ubuntu-Light",
        epaint_default_fonts::UBUNTU_LIGHT,
    );
    add(&mut fonts, "Hack", epaint_default_fonts::HACK_REGULAR);
    add(&mut fonts, "egui-icons", epaint_default_fonts::EGUI_ICONS);
    fonts.families.insert(
        FontFamily::Proportional,
        vec!["Ubuntu-Light".into(), "egui-icons".into()],
    );
    fonts.families.insert(
        FontFamily::Monospace,
        vec!["Hack".into(), "Ubuntu-Light".into(), "egui-icons".into()],
    );
    ctx.set_fonts(fonts);
}

fn train_config(st: &SharedState) -> TrainConfig {
    let preset = if st.preset == "paper" {
        Preset::Paper
    } else {
        Preset::Interactive
    };
    let mut c = TrainConfig::preset(preset);
    c.epochs = st.epochs;
    c.lr = st.lr;
    c.seed = st.seed;
    c.sampling.n_collocation = st.n_collocation;
    c.sampling.n_boundary = st.n_boundary;
    c
}

impl NeuroHjrApp {
    /// The app from eframe's creation context: state from the URL when it carries one, else
    /// from the last session's storage, else the default scenario.
    pub fn new(cc: &eframe::CreationContext<'_>) -> Self {
        install_fonts(&cc.egui_ctx);
        if let Some(rs) = &cc.wgpu_render_state {
            let info = rs.adapter.get_info();
            log_line(&format!("renderer {:?} {}", info.backend, info.name));
        }
        let stored_state = cc
            .storage
            .and_then(|s| s.get_string(KEY_STATE))
            .and_then(|t| serde_json::from_str::<SharedState>(&t).ok())
            .filter(|s| s.validate().is_ok());
        let stored_weights = cc
            .storage
            .and_then(|s| s.get_string(KEY_WEIGHTS))
            .and_then(|t| PinnWeights::from_json(&t).ok());
        let (query, fragment) = platform::url_parts();
        Self::with_state(query, fragment, stored_state, stored_weights)
    }

    /// The app from a URL (query and fragment) and what storage held; used by `new` and by
    /// headless tests.
    pub fn with_state(
        query: String,
        fragment: String,
        stored_state: Option<SharedState>,
        stored_weights: Option<PinnWeights>,
    ) -> Self {
        let req = parse_url(&query, &fragment);
        let mut message = None;
        let mut source = "default";
        let state = match req.state {
            Some(Ok(s)) => {
                source = "url";
                s
            }
            Some(Err(e)) => {
                log_line(&format!("refused link: {e}"));
                message = Some(Message {
                    text: format!("link refused, showing the default scenario: {e}"),
                    error: true,
                    at: Instant::now(),
                });
                SharedState::default()
            }
            None => match stored_state {
                Some(s) => {
                    source = "storage";
                    s
                }
                None => SharedState::default(),
            },
        };
        log_line(&format!(
            "state {source} obstacles={} scenario={}",
            state.scenario.obstacles.len(),
            state.scenario.content_hash()
        ));
        // Weights from storage are kept only for the world they were trained on.
        let weights = stored_weights
            .filter(|w| source != "url" || w.scenario_hash == state.scenario.content_hash())
            .filter(|w| w.validate().is_ok());
        let json_text = state.scenario.to_json();
        let mut app = Self {
            state,
            scenario_version: 1,
            trainer: None,
            training: false,
            budget_ms: 30.0,
            train_budget: TrainBudget::default(),
            selftest_panic: req.selftest_panic,
            weights_version: u64::from(weights.is_some()),
            weights,
            snapshot_at: 0.0,
            log_from: 0,
            fields: Fields::default(),
            layer: Layer::VNet,
            show_contour: true,
            show_arrows: false,
            runs: Vec::new(),
            run_enabled: [true, true, false],
            hjr_method: Method::Sweep,
            latency_measured: false,
            shield: true,
            playhead: 0.0,
            playing: false,
            speed: 4.0,
            mc: None,
            mc_runs: 20,
            sweep: Vec::new(),
            message,
            view: view::ViewState::default(),
            json_text,
            screenshot: Arc::new(Mutex::new(None)),
            inbox: Arc::new(Mutex::new(Vec::new())),
            shot_rect: None,
            meters: Meters {
                frames: Vec::new(),
                epochs_at: Vec::new(),
                cpu_ms: Vec::new(),
                frame_train_ms: 0.0,
                frame_start: None,
                last_stats: 0.0,
                t0: Instant::now(),
            },
            ready_logged: false,
            last_url: String::new(),
            url_at: 0.0,
        };
        if app.weights.is_none() {
            app.layer = Layer::VTrue;
        }
        if req.autotrain {
            app.start_training();
        }
        app
    }

    /// Whether training is running.
    pub fn is_training(&self) -> bool {
        self.training
    }

    /// The current shared state (scenario and settings).
    pub fn state(&self) -> &SharedState {
        &self.state
    }

    fn info(&mut self, text: impl Into<String>) {
        self.message = Some(Message {
            text: text.into(),
            error: false,
            at: Instant::now(),
        });
    }

    fn refuse(&mut self, text: impl Into<String>) {
        let text = text.into();
        if self.message.as_ref().is_none_or(|m| m.text != text) {
            // One "refused" in the log line, whether or not the message starts with it.
            let why = text.strip_prefix("refused: ").unwrap_or(&text);
            log_line(&format!("refused {why}"));
        }
        self.message = Some(Message {
            text,
            error: true,
            at: Instant::now(),
        });
    }

    /// Applies a new world if it validates; otherwise refuses it with the reason and keeps the
    /// current one. `what` is logged as `neurohjr: edit <what>`.
    fn commit_scenario(&mut self, s: Scenario, what: &str) -> bool {
        if let Err(e) = s.validate() {
            self.refuse(format!("refused: {e}"));
            return false;
        }
        self.state.scenario = s;
        self.world_changed(what);
        true
    }

    /// Everything that depends on the world follows an edit: the trainer resamples and keeps its
    /// weights, fields and runs are recomputed, the URL is updated.
    fn world_changed(&mut self, what: &str) {
        self.scenario_version += 1;
        if let Some(t) = self.trainer.as_mut() {
            t.set_scenario(&self.state.scenario);
        }
        self.runs.clear();
        self.mc = None;
        self.sweep.clear();
        self.json_text = self.state.scenario.to_json();
        log_line(&format!("edit {what}"));
        self.info(format!("edited: {what}"));
    }

    fn ensure_trainer(&mut self) -> bool {
        if self.trainer.is_some() {
            return true;
        }
        let cfg = train_config(&self.state);
        match Trainer::new(&self.state.scenario, cfg, self.weights.as_ref()) {
            Ok(t) => {
                self.log_from = t.epoch;
                self.trainer = Some(t);
                true
            }
            Err(e) => {
                // Weights of another shape: start fresh rather than fail.
                match Trainer::new(&self.state.scenario, train_config(&self.state), None) {
                    Ok(t) => {
                        self.info(format!("started from fresh weights ({e})"));
                        self.trainer = Some(t);
                        true
                    }
                    Err(e) => {
                        self.refuse(format!("cannot train: {e}"));
                        false
                    }
                }
            }
        }
    }

    fn start_training(&mut self) {
        if self.ensure_trainer() {
            self.training = true;
            self.meters.epochs_at.clear();
            if self.layer == Layer::VTrue || self.layer == Layer::None {
                self.layer = Layer::VNet;
            }
        }
    }

    fn reset_training(&mut self) {
        self.training = false;
        self.trainer = None;
        self.weights = None;
        self.weights_version += 1;
        self.runs.retain(|(c, _)| *c != Ctrl::NeuroHjr);
        match Trainer::new(&self.state.scenario, train_config(&self.state), None) {
            Ok(t) => {
                self.log_from = 0;
                self.trainer = Some(t);
                self.info("training reset to seeded initial weights");
            }
            Err(e) => self.refuse(format!("cannot train: {e}")),
        }
    }

    /// Rebuilds the trainer after a change of preset or point counts, warm from the current
    /// weights.
    fn rebuild_trainer(&mut self) {
        let was = self.training;
        self.snapshot();
        self.trainer = None;
        if self.ensure_trainer() {
            self.training = was;
        }
    }

    fn snapshot(&mut self) {
        if let Some(t) = &self.trainer
            && t.epoch > 0
            && let Ok(w) = t.weights()
        {
            self.weights = Some(w);
            self.weights_version += 1;
        }
    }

    /// One frame's training: steps until the time budget is spent, logs, snapshots the weights
    /// a few times a second for the heatmap.
    fn train_slice(&mut self) {
        if !self.training {
            return;
        }
        let target = self.state.epochs;
        let Some(t) = self.trainer.as_mut() else {
            self.training = false;
            return;
        };
        self.train_budget.begin_frame(self.budget_ms);
        let mut restored = false;
        while t.epoch < target && self.train_budget.may_step() {
            let clock = Instant::now();
            let r = t.step(1);
            restored |= r.nan_restored;
            self.train_budget.spent(clock.elapsed().as_secs_f64() * 1e3);
        }
        let epoch = t.epoch;
        // One log line per LOG_EVERY epochs: the mean total loss since the last line.
        while self.log_from + LOG_EVERY <= epoch {
            let a = self.log_from;
            let b = a + LOG_EVERY;
            let hist = &t.history;
            let off = hist.len().saturating_sub(epoch - a);
            let chunk: Vec<f64> = hist.iter().skip(off).take(b - a).map(|l| l.total).collect();
            if !chunk.is_empty() {
                let mean = chunk.iter().sum::<f64>() / chunk.len() as f64;
                log_line(&format!("epoch {b} loss {mean:.6}"));
            }
            self.log_from = b;
        }
        let now = self.meters.now();
        self.meters.epochs_at.push((now, epoch));
        if restored {
            self.refuse("non-finite loss: last good weights restored, Adam restarted");
        }
        let done = epoch >= target;
        if done || now - self.snapshot_at > 0.5 {
            self.snapshot_at = now;
            self.snapshot();
        }
        if done {
            self.training = false;
            log_line(&format!("trained epochs={epoch}"));
            self.info(format!("training finished at epoch {epoch}"));
        }
    }

    /// Recomputes the fields whose inputs changed.
    fn update_fields(&mut self) {
        let n = if self.training {
            FIELD_TRAINING
        } else {
            FIELD_IDLE
        };
        let key = (self.scenario_version, self.weights_version);
        if self.fields.key != key || self.fields.n != n {
            let s = &self.state.scenario;
            let grid = Grid::new(s.world, n);
            let clip = train_config(&self.state).sampling.value_clip;
            let mut vt = Vec::with_capacity(grid.len());
            for j in 0..grid.ny {
                for i in 0..grid.nx {
                    vt.push(v_true(grid.node(i, j), s, clip));
                }
            }
            self.fields.v_true = vt;
            match &self.weights {
                Some(w) => {
                    let (values, u) = w.field(&grid);
                    let vg = ValueGrid {
                        grid,
                        values,
                        work: 0,
                    };
                    self.fields.contour = vg.contour(0.0);
                    self.fields.v_net = vg.values;
                    self.fields.u_net = u;
                }
                None => {
                    self.fields.v_net.clear();
                    self.fields.u_net.clear();
                    self.fields.contour.clear();
                }
            }
            self.fields.key = key;
            self.fields.n = n;
        }
        let need_t = self.layer == Layer::GridT;
        let stale = self
            .fields
            .grid_t
            .as_ref()
            .is_none_or(|(v, _)| *v != self.scenario_version);
        if need_t && stale {
            let st = SolveSettings::new(Method::Sweep, GRID_T_NODES);
            match hjr::solve(&self.state.scenario, &st) {
                Ok(v) => self.fields.grid_t = Some((self.scenario_version, v)),
                Err(e) => self.refuse(format!("grid solve failed: {e}")),
            }
        }
    }

    /// The heatmap texture for the chosen layer (built only when its inputs changed).
    fn heat_texture(&mut self, ctx: &egui::Context) -> Option<egui::TextureId> {
        let f = &self.fields;
        let available = match self.layer {
            Layer::None => false,
            Layer::VNet | Layer::Error => !f.v_net.is_empty(),
            Layer::VTrue => true,
            Layer::GridT => f.grid_t.is_some(),
        };
        if !available {
            return None;
        }
        let key = (self.layer, self.scenario_version, self.weights_version, f.n);
        if f.texture_key != Some(key) || f.texture.is_none() {
            let (values, nx): (Vec<f64>, usize) = match self.layer {
                Layer::Error => (
                    f.v_net
                        .iter()
                        .zip(&f.v_true)
                        .map(|(a, b)| (a - b).abs())
                        .collect(),
                    f.n,
                ),
                Layer::GridT => match &f.grid_t {
                    Some((_, g)) => (g.values.clone(), g.grid.nx),
                    None => return None,
                },
                Layer::VTrue => (f.v_true.clone(), f.n),
                _ => (f.v_net.clone(), f.n),
            };
            // Signed layers share V_true's symmetric range, so colours stay put while training.
            let range = if self.layer.diverging() {
                heat::range_of(Layer::VTrue, &f.v_true)
            } else {
                heat::range_of(self.layer, &values)
            };
            let img = heat::image(self.layer, &values, nx, nx, range);
            let opts = egui::TextureOptions::LINEAR;
            let f = &mut self.fields;
            f.range = range;
            match f.texture.as_mut() {
                Some(t) => t.set(img, opts),
                None => f.texture = Some(ctx.load_texture("heatmap", img, opts)),
            }
            f.texture_key = Some(key);
        }
        self.fields.texture.as_ref().map(egui::TextureHandle::id)
    }

    fn rollout_config(&self, sensor_range: f64) -> RolloutConfig {
        RolloutConfig {
            dynamics: BoxDynamics::default(),
            sensor_range,
            max_time: 300.0,
            latency: if self.latency_measured {
                Latency::Measured
            } else {
                Latency::None
            },
        }
    }

    fn controller(&self, c: Ctrl) -> Option<Box<dyn Controller>> {
        let d = BoxDynamics::default();
        match c {
            Ctrl::NeuroHjr => self.weights.as_ref().map(|w| {
                Box::new(NeuroHjrController::new(
                    w.clone(),
                    NeuroHjrSettings {
                        shield: self.shield,
                        ..NeuroHjrSettings::default()
                    },
                    d,
                )) as Box<dyn Controller>
            }),
            Ctrl::Hjr => Some(Box::new(HjrController::new(
                HjrControllerSettings {
                    method: self.hjr_method,
                    ..HjrControllerSettings::default()
                },
                d,
            ))),
            Ctrl::Straight => Some(Box::new(StraightController { dynamics: d })),
        }
    }

    /// Rolls out the enabled controllers from the world's start and logs each result.
    fn run_all(&mut self) {
        self.runs.clear();
        let s = self.state.scenario.clone();
        let cfg = self.rollout_config(self.state.sensor_range);
        let mut skipped = false;
        for (k, c) in Ctrl::ALL.into_iter().enumerate() {
            if !self.run_enabled[k] {
                continue;
            }
            let Some(mut ctrl) = self.controller(c) else {
                skipped = true;
                continue;
            };
            let rec = rollout(&s, s.start, None, ctrl.as_mut(), &cfg);
            let m = &rec.metrics;
            log_line(&format!(
                "run {} reached={} time={:.2} length={:.2}",
                c.name(),
                m.reached,
                m.time_s,
                m.path_length_m
            ));
            self.runs.push((c, rec));
        }
        self.playhead = 0.0;
        self.playing = true;
        if skipped {
            self.info("NeuroHJR skipped: train a network first");
        }
    }

    fn start_monte_carlo(&mut self) {
        self.mc = Some(MonteCarlo {
            runs: self.mc_runs.clamp(1, 1000),
            done: 0,
            results: Vec::new(),
            started: Instant::now(),
        });
    }

    /// One frame's Monte Carlo: perturbed runs (start ±0.5 m, sensed obstacles σ 0.05 m, the
    /// CLI's `reproduce` perturbation) until the frame budget is spent.
    fn monte_carlo_slice(&mut self) {
        let Some(mc) = self.mc.as_ref() else {
            return;
        };
        if mc.done >= mc.runs {
            return;
        }
        let clock = Instant::now();
        let s = self.state.scenario.clone();
        let rc = ReproduceConfig::default();
        let cfg = self.rollout_config(self.state.sensor_range);
        let salt = u64::from_str_radix(&s.content_hash(), 16).unwrap_or(0);
        loop {
            let Some(mc) = self.mc.as_ref() else {
                return;
            };
            if mc.done >= mc.runs || clock.elapsed().as_secs_f64() * 1e3 > self.budget_ms {
                break;
            }
            let k = mc.done;
            let (start, sensed) = perturbation(&s, &rc, salt, k);
            let nn = self
                .controller(Ctrl::NeuroHjr)
                .map(|mut c| rollout(&s, start, Some(&sensed), c.as_mut(), &cfg).metrics);
            let hjr = self
                .controller(Ctrl::Hjr)
                .map(|mut c| rollout(&s, start, Some(&sensed), c.as_mut(), &cfg).metrics);
            if let (Some(mc), Some(h)) = (self.mc.as_mut(), hjr) {
                mc.results.push((nn, h));
                mc.done += 1;
                if mc.done == mc.runs {
                    log_line(&format!(
                        "montecarlo runs={} seconds={:.1}",
                        mc.runs,
                        mc.started.elapsed().as_secs_f64()
                    ));
                }
            }
        }
    }

    /// Sensor-radius sweep (3 / 5 / 7 m) of both controllers from the world's start.
    fn sensor_sweep(&mut self) {
        self.sweep.clear();
        let s = self.state.scenario.clone();
        for rho in [3.0, 5.0, 7.0] {
            let cfg = self.rollout_config(rho);
            for c in [Ctrl::NeuroHjr, Ctrl::Hjr] {
                if let Some(mut ctrl) = self.controller(c) {
                    let m = rollout(&s, s.start, None, ctrl.as_mut(), &cfg).metrics;
                    self.sweep.push((rho, c, m));
                }
            }
        }
    }

    /// Puts the state into the page URL when it changed; returns the URL to share.
    fn share_url(&mut self) -> String {
        let frag = format!("s={}", self.state.encode());
        if frag != self.last_url {
            self.last_url.clone_from(&frag);
            platform::set_fragment(&frag)
        } else {
            platform::current_url(&frag)
        }
    }

    fn export_png(&mut self, ctx: &egui::Context) {
        let slot = self.screenshot.clone();
        ctx.send_viewport_cmd(egui::ViewportCommand::Screenshot(
            egui::ScreenshotCallback::new(move |img| {
                if let Ok(mut s) = slot.lock() {
                    *s = Some(img);
                }
            }),
        ));
        ctx.request_repaint();
    }

    fn finish_png(&mut self, ctx: &egui::Context) {
        let img = self.screenshot.lock().ok().and_then(|mut s| s.take());
        let Some(img) = img else {
            return;
        };
        let ppp = ctx.pixels_per_point();
        let rect = self.shot_rect.unwrap_or(egui::Rect::EVERYTHING);
        let [w, h] = img.resolution();
        let x0 = ((rect.left() * ppp).max(0.0) as usize).min(w);
        let y0 = ((rect.top() * ppp).max(0.0) as usize).min(h);
        let x1 = ((rect.right() * ppp) as usize).clamp(x0, w);
        let y1 = ((rect.bottom() * ppp) as usize).clamp(y0, h);
        let (cw, ch) = (x1 - x0, y1 - y0);
        let mut rgba = Vec::with_capacity(cw * ch * 4);
        for y in y0..y1 {
            for x in x0..x1 {
                rgba.extend_from_slice(&img.pixels()[y * w + x].to_srgba_unmultiplied());
            }
        }
        let mut png = Vec::new();
        let enc = image::codecs::png::PngEncoder::new(&mut png);
        let res = image::ImageEncoder::write_image(
            enc,
            &rgba,
            cw as u32,
            ch as u32,
            image::ExtendedColorType::Rgba8,
        );
        match res
            .map_err(|e| e.to_string())
            .and_then(|()| platform::save_file("neurohjr-view.png", "image/png", &png))
        {
            Ok(m) => self.info(m),
            Err(e) => self.refuse(e),
        }
    }

    /// Files dropped on the window: a scenario JSON or a weights JSON (read asynchronously in
    /// the browser, handled on a later frame).
    fn handle_drops(&mut self, ctx: &egui::Context) {
        let files = ctx.input(|i| i.raw.dropped_files.clone());
        for f in files {
            let name = f.path().display().to_string();
            #[cfg(not(target_arch = "wasm32"))]
            {
                let got = f.bytes();
                self.push_dropped(&name, got);
            }
            #[cfg(target_arch = "wasm32")]
            {
                let inbox = self.inbox.clone();
                let ctx = ctx.clone();
                wasm_bindgen_futures::spawn_local(async move {
                    let got = f.bytes_async().await;
                    if let Ok(mut q) = inbox.lock() {
                        q.push((name, got));
                    }
                    ctx.request_repaint();
                });
            }
        }
        let ready: Vec<_> = self
            .inbox
            .lock()
            .map(|mut q| std::mem::take(&mut *q))
            .unwrap_or_default();
        for (name, got) in ready {
            self.push_dropped(&name, got);
        }
    }

    fn push_dropped(&mut self, name: &str, got: Result<Vec<u8>, String>) {
        match got {
            Err(e) => self.refuse(format!("{name}: cannot read: {e}")),
            Ok(b) if b.len() > 8 * 1024 * 1024 => {
                self.refuse(format!("{name}: larger than 8 MiB, ignored"));
            }
            Ok(b) => {
                let text = String::from_utf8_lossy(&b).to_string();
                self.import_text(&text);
            }
        }
    }

    /// Imports a scenario or weights JSON text, refusing it with the reason when invalid.
    fn import_text(&mut self, text: &str) {
        if text.contains("\"hidden\"") && text.contains("\"value\"") {
            match PinnWeights::from_json(text) {
                Ok(w) => {
                    self.weights = Some(w);
                    self.weights_version += 1;
                    self.trainer = None;
                    self.training = false;
                    self.info("weights imported");
                    log_line("edit import weights");
                }
                Err(e) => self.refuse(format!("weights refused: {e}")),
            }
            return;
        }
        match Scenario::from_json(text) {
            Ok(s) => {
                self.commit_scenario(s, "import scenario");
            }
            Err(e) => self.refuse(format!("scenario refused: {e}")),
        }
    }

    /// Keyboard shortcuts (when no text field has focus): Space trains or pauses, R runs the
    /// controllers, P plays or pauses the rollout, M starts a Monte Carlo, S saves a PNG of the
    /// world view.
    fn shortcuts(&mut self, ctx: &egui::Context) {
        if ctx.egui_wants_keyboard_input() {
            return;
        }
        let (space, r, p, m, save) = ctx.input(|i| {
            (
                i.key_pressed(egui::Key::Space),
                i.key_pressed(egui::Key::R),
                i.key_pressed(egui::Key::P),
                i.key_pressed(egui::Key::M),
                i.key_pressed(egui::Key::S),
            )
        });
        if save {
            self.export_png(ctx);
        }
        if space {
            if self.training {
                self.training = false;
                self.snapshot();
            } else {
                self.start_training();
            }
        }
        if r {
            self.run_all();
        }
        if p {
            self.playing = !self.playing;
        }
        if m {
            self.start_monte_carlo();
        }
    }

    fn frame_bookkeeping(&mut self, ctx: &egui::Context) {
        let now = self.meters.now();
        // Meters over the last 3 s (at least two frames).
        self.meters.frames.push(now);
        while self.meters.frames.len() > 2 && now - self.meters.frames[0] > 3.0 {
            self.meters.frames.remove(0);
        }
        while self.meters.epochs_at.len() > 2 && now - self.meters.epochs_at[0].0 > 3.0 {
            self.meters.epochs_at.remove(0);
        }
        let keep = self.meters.frames.len();
        while self.meters.cpu_ms.len() > keep {
            self.meters.cpu_ms.remove(0);
        }
        let busy =
            self.training || self.playing || self.mc.as_ref().is_some_and(|m| m.done < m.runs);
        if busy && now - self.meters.last_stats > 5.0 {
            self.meters.last_stats = now;
            let n = self.meters.cpu_ms.len().max(1) as f64;
            let (train, other) = self
                .meters
                .cpu_ms
                .iter()
                .fold((0.0, 0.0), |a, c| (a.0 + c.0 / n, a.1 + c.1 / n));
            log_line(&format!(
                "stats fps={:.1} epochs_per_s={:.1} train_ms={train:.1} app_ms={other:.1}",
                self.meters.fps(),
                self.meters.epochs_per_s()
            ));
        }
        if self.playing {
            let t_end = self
                .runs
                .iter()
                .map(|(_, r)| r.trace.last().map_or(0.0, |s| s.t))
                .fold(0.0, f64::max);
            let dt = ctx.input(|i| f64::from(i.stable_dt)).min(0.1);
            self.playhead = (self.playhead + dt * self.speed).min(t_end);
            if self.playhead >= t_end {
                self.playing = false;
            }
        }
        if let Some(m) = &self.message
            && !m.error
            && m.at.elapsed().as_secs_f64() > 8.0
        {
            self.message = None;
        }
        let shot = self.screenshot.lock().map(|s| s.is_some()).unwrap_or(false);
        if busy || shot {
            ctx.request_repaint();
        }
    }
}

impl NeuroHjrApp {
    /// One frame's work before drawing: dropped files, shortcuts, a training slice, Monte Carlo,
    /// fields, screenshots. What eframe calls `logic`; public for headless tests.
    pub fn tick(&mut self, ctx: &egui::Context) {
        // `?selftest=panic`: the error overlay's self-test, a deliberate panic.
        assert!(
            !self.selftest_panic,
            "selftest=panic: a deliberate panic, to show the error overlay"
        );
        self.meters.frame_start = Some(Instant::now());
        self.handle_drops(ctx);
        self.shortcuts(ctx);
        let clock = Instant::now();
        self.train_slice();
        self.meters.frame_train_ms = clock.elapsed().as_secs_f64() * 1e3;
        self.monte_carlo_slice();
        self.update_fields();
        self.finish_png(ctx);
        self.frame_bookkeeping(ctx);
        // The URL follows the state (twice a second at most, not during a drag), so that the
        // address bar is always a link to what is shown.
        let now = self.meters.now();
        if self.ready_logged && !self.view.dragging() && now - self.url_at > 0.5 {
            self.url_at = now;
            self.share_url();
        }
    }

    /// Draws the whole app into `ui` and handles its input. What eframe calls `ui`; public for
    /// headless tests.
    pub fn show(&mut self, ui: &mut egui::Ui) {
        let ctx = ui.ctx().clone();
        panels::top_bar(self, ui);
        panels::left_panel(self, ui);
        panels::right_panel(self, ui);
        egui::CentralPanel::default().show(ui, |ui| view::world_view(self, ui, &ctx));
        if let Some(t0) = self.meters.frame_start.take() {
            let total = t0.elapsed().as_secs_f64() * 1e3;
            let train = self.meters.frame_train_ms;
            self.meters.cpu_ms.push((train, (total - train).max(0.0)));
        }
        if !self.ready_logged {
            self.ready_logged = true;
            log_line("ready");
            self.share_url();
        }
    }

    /// The world rectangle on screen (points) at the last frame: maps [0, W] × [0, H], y up.
    pub fn world_rect(&self) -> Option<egui::Rect> {
        self.view.logged_rect
    }
}

impl eframe::App for NeuroHjrApp {
    fn logic(&mut self, ctx: &egui::Context, _frame: &mut eframe::Frame) {
        self.tick(ctx);
    }

    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        self.show(ui);
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        if let Ok(t) = serde_json::to_string(&self.state) {
            storage.set_string(KEY_STATE, t);
        }
        if let Some(w) = &self.weights {
            storage.set_string(KEY_WEIGHTS, w.to_json());
        }
    }
}
