//! The egui app: world editor, heatmap layers, live training, runs and Monte Carlo.
//!
//! The same core as the CLI (`scenario`, `hjr`, `pinn`, `sim`, `report`) does every computation,
//! in the compute worker (`crate::worker`: a thread natively, a Web Worker in the browser); this
//! layer sends it the world and the settings, draws what it answers, and never blocks on it. It
//! never panics on user input: every edit is validated first and refused with a visible message.

mod client;
mod fields;
mod heat;
mod io;
mod layout;
mod panels;
pub mod platform;
mod plot;
mod runs;
mod training;
mod view;
#[cfg(target_arch = "wasm32")]
pub mod web;

pub use client::BackendKind;
pub use heat::Layer;
pub use layout::{NARROW_WIDTH, Panels, Side};
pub use platform::log_line;

use crate::pinn::{PinnWeights, TrainConfig};
use crate::scenario::Scenario;
use crate::share::{SharedState, parse_url};
use crate::sim::ControllerKind;
use crate::worker::{FromWorker, RunSettings, ToWorker, WorldSpec};
use client::WorkerClient;
use fields::Fields;
use runs::Runs;
use training::TrainView;
use web_time::Instant;

/// Storage key of the shared state (eframe persistence).
const KEY_STATE: &str = "neurohjr.state";
/// Storage key of the trained weights.
const KEY_WEIGHTS: &str = "neurohjr.weights";
/// Grid of the min-time layer (0.25 m spacing, the sweep solver).
const GRID_T_NODES: usize = 181;
/// Milliseconds of work per frame for the synchronous test backend.
const INLINE_MS: f64 = 30.0;

/// The colour of a controller's path and name.
fn kind_color(c: ControllerKind) -> egui::Color32 {
    match c {
        ControllerKind::NeuroHjr => egui::Color32::from_rgb(200, 40, 160),
        ControllerKind::Hjr => egui::Color32::from_rgb(230, 120, 0),
        ControllerKind::Straight => egui::Color32::from_rgb(90, 90, 90),
    }
}

/// Where the start-up state came from (the `neurohjr: state` log line).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StateSource {
    /// A link's `#s=…`.
    Url,
    /// The storage the app wrote when it last closed.
    Storage,
    /// Neither: the default scenario.
    Default,
}

crate::names!(StateSource, "state source", {
    Url => "url",
    Storage => "storage",
    Default => "default",
});

/// A status message under the top bar.
struct Message {
    text: String,
    error: bool,
    at: Instant,
}

/// Frame-rate meter.
struct Meters {
    frames: Vec<f64>,
    /// Per frame: milliseconds of the app's own CPU work (messages, fields, layout); drawing by
    /// the browser comes on top.
    app_ms: Vec<f64>,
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
}

/// Whether this build honours `?selftest=panic` (a deliberate panic on the first frame, which the
/// browser test uses to check the error overlay): only when built with the environment variable
/// `NEUROHJR_SELFTEST` set (`scripts/browser-test.sh` does), so a link cannot crash a served app.
pub const SELFTEST_BUILD: bool = option_env!("NEUROHJR_SELFTEST").is_some();

/// The app.
pub struct NeuroHjrApp {
    state: SharedState,
    /// Bumped on every committed world edit; the worker's results name the version they are for.
    scenario_version: u64,
    worker: WorkerClient,
    /// The context to wake when worker messages arrive (none in headless tests).
    wake: Option<egui::Context>,
    train: TrainView,
    /// Retrain after every committed edit (from the current weights and Adam state).
    live_retrain: bool,
    /// Steps of such a retrain.
    retrain_steps: usize,
    /// How runs are made (sent to the worker whenever it changes).
    run_settings: RunSettings,
    sent_runs: Option<RunSettings>,
    sent_config: Option<TrainConfig>,
    sent_grid_t: usize,
    /// `?selftest=panic` was in the URL of a [`SELFTEST_BUILD`]: panic on the first frame.
    selftest_panic: bool,
    /// `?stats=1`: repaint continuously and log the meters even when idle.
    stats: bool,
    fields: Fields,
    layer: Layer,
    show_contour: bool,
    show_arrows: bool,
    runs: Runs,
    message: Option<Message>,
    view: view::ViewState,
    panels: Panels,
    json_text: String,
    io: io::Io,
    meters: Meters,
    ready_logged: bool,
    last_url: String,
    url_at: f64,
}

/// Installs the embedded fonts (eframe's `default_fonts` feature needs an
/// `epaint_default_fonts` release the registry lacks, so the crate embeds the previous one):
/// without them every glyph renders as a box.
pub fn install_fonts(ctx: &egui::Context) {
    use egui::{FontData, FontDefinitions, FontFamily};
    use std::sync::Arc;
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

/// The training settings of a shared state.
fn train_config(st: &SharedState) -> TrainConfig {
    let mut c = TrainConfig::preset(st.preset);
    c.epochs = st.epochs;
    c.lr = st.lr;
    c.seed = st.seed;
    c.sampling.n_collocation = st.n_collocation;
    c.sampling.n_boundary = st.n_boundary;
    c.model.world = st.scenario.world;
    c
}

impl NeuroHjrApp {
    /// The app from eframe's creation context: state from the URL when it carries one, else
    /// from the storage it wrote when it last closed, else the default scenario; its worker a thread natively
    /// and a Web Worker in the browser.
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
        Self::with_backend(
            query,
            fragment,
            stored_state,
            stored_weights,
            BackendKind::Real,
            Some(cc.egui_ctx.clone()),
        )
    }

    /// The app from a URL (query and fragment) and what storage held, with the synchronous test
    /// worker (its work is done inside [`NeuroHjrApp::tick`]); for headless tests.
    pub fn with_state(
        query: String,
        fragment: String,
        stored_state: Option<SharedState>,
        stored_weights: Option<PinnWeights>,
    ) -> Self {
        Self::with_backend(
            query,
            fragment,
            stored_state,
            stored_weights,
            BackendKind::Inline,
            None,
        )
    }

    /// The app from a URL and storage, with the given worker backend; `wake` is repainted when
    /// the worker has news.
    pub fn with_backend(
        query: String,
        fragment: String,
        stored_state: Option<SharedState>,
        stored_weights: Option<PinnWeights>,
        backend: BackendKind,
        wake: Option<egui::Context>,
    ) -> Self {
        let req = parse_url(&query, &fragment);
        let mut message = None;
        let mut source = StateSource::Default;
        let state = match req.state {
            Some(Ok(s)) => {
                source = StateSource::Url;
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
                    source = StateSource::Storage;
                    s
                }
                None => SharedState::default(),
            },
        };
        log_line(&format!(
            "state {} obstacles={} scenario={}",
            source.name(),
            state.scenario.obstacles.len(),
            state.scenario.content_hash()
        ));
        // Weights from storage are kept only for the world they were trained on.
        let weights = stored_weights
            .filter(|w| {
                source != StateSource::Url || w.scenario_hash == state.scenario.content_hash()
            })
            .filter(|w| w.validate().is_ok());
        let json_text = state.scenario.to_json();
        let run_settings = RunSettings {
            sensor_range: state.sensor_range,
            ..RunSettings::default()
        };
        let retrain_steps = state.preset.retrain_steps();
        let mut app = Self {
            state,
            scenario_version: 1,
            worker: WorkerClient::start(backend, wake.clone()),
            wake,
            train: TrainView::default(),
            live_retrain: true,
            retrain_steps,
            run_settings,
            sent_runs: None,
            sent_config: None,
            sent_grid_t: 0,
            selftest_panic: req.selftest_panic && SELFTEST_BUILD,
            stats: req.stats,
            fields: Fields::default(),
            layer: Layer::VNet,
            show_contour: true,
            show_arrows: false,
            runs: Runs::default(),
            message,
            view: view::ViewState::default(),
            panels: Panels::default(),
            json_text,
            io: io::Io::default(),
            meters: Meters {
                frames: Vec::new(),
                app_ms: Vec::new(),
                frame_start: None,
                last_stats: 0.0,
                t0: Instant::now(),
            },
            ready_logged: false,
            last_url: String::new(),
            url_at: 0.0,
        };
        app.sync_worker(weights);
        if app.train.weights.is_none() {
            app.layer = Layer::VTrue;
        }
        if req.autotrain {
            app.start_training();
        }
        app
    }

    /// Sends the worker everything it needs for the current state: the world, the weights (when
    /// given), the run settings and the grid layer (at start-up and after a restart).
    fn sync_worker(&mut self, weights: Option<PinnWeights>) {
        self.send_world(None);
        if let Some(w) = weights {
            self.train.set_weights(w.clone());
            self.worker.send(ToWorker::Weights(Box::new(w)));
        }
        self.sent_runs = None;
        self.sent_grid_t = 0;
        self.sync_settings();
    }

    fn send_world(&mut self, retrain: Option<usize>) {
        let config = train_config(&self.state);
        self.sent_config = Some(config);
        self.worker.send(ToWorker::World {
            world: Box::new(WorldSpec {
                version: self.scenario_version,
                scenario: self.state.scenario.clone(),
                config,
            }),
            retrain,
        });
    }

    /// Sends the run settings, the training settings and the grid-layer request when they
    /// changed since they were last sent.
    fn sync_settings(&mut self) {
        self.run_settings.sensor_range = self.state.sensor_range;
        if self.sent_runs.as_ref() != Some(&self.run_settings) {
            self.sent_runs = Some(self.run_settings.clone());
            self.worker
                .send(ToWorker::Runs(Box::new(self.run_settings.clone())));
        }
        let config = train_config(&self.state);
        if self.sent_config != Some(config) {
            self.sent_config = Some(config);
            self.worker.send(ToWorker::Config(Box::new(config)));
        }
        let grid_t = if matches!(self.layer, Layer::GridT | Layer::TError) {
            GRID_T_NODES
        } else {
            0
        };
        if grid_t != self.sent_grid_t {
            self.sent_grid_t = grid_t;
            self.worker.send(ToWorker::GridT { nodes: grid_t });
        }
    }

    /// Whether training is running.
    pub fn is_training(&self) -> bool {
        self.train.training
    }

    /// The current training epoch.
    pub fn epoch(&self) -> usize {
        self.train.epoch
    }

    /// Whether a V_nn field is shown (the heatmap and contour of a network).
    pub fn has_network_field(&self) -> bool {
        !self.fields.v_net.is_empty()
    }

    /// Shows the heat layer `layer` (what the layer selector does).
    pub fn set_layer(&mut self, layer: Layer) {
        self.layer = layer;
    }

    /// The node counts `[nx, ny]` of the grid T layer the worker sent for the current world,
    /// if it has.
    pub fn grid_t_nodes(&self) -> Option<[usize; 2]> {
        self.fields
            .grid_t
            .as_ref()
            .filter(|(v, _)| *v == self.scenario_version)
            .map(|(_, g)| [g.grid.nx, g.grid.ny])
    }

    /// The node counts `[nx, ny]` of the network's field (V_nn, u_nn), if one is shown.
    pub fn network_field_nodes(&self) -> Option<[usize; 2]> {
        (!self.fields.v_net.is_empty()).then_some(self.fields.n)
    }

    /// The newest weights, if any.
    pub fn weights(&self) -> Option<&PinnWeights> {
        self.train.weights.as_ref()
    }

    /// The current shared state (scenario and settings).
    pub fn state(&self) -> &SharedState {
        &self.state
    }

    /// The runs shown, newest per controller.
    pub fn runs(&self) -> &[(ControllerKind, crate::sim::RunRecord)] {
        &self.runs.runs
    }

    /// Why the compute worker is not running, if it is not.
    pub fn worker_stopped(&self) -> Option<&str> {
        self.worker.stopped()
    }

    /// The status line's text and whether it is an error.
    pub fn message(&self) -> Option<(&str, bool)> {
        self.message.as_ref().map(|m| (m.text.as_str(), m.error))
    }

    /// Sets how runs are made (the run panel; tests).
    pub fn set_run_settings(&mut self, s: RunSettings) {
        self.run_settings = s;
    }

    /// Sets the sensor range ρ (the slider; tests). The live runs follow.
    pub fn set_sensor_range(&mut self, rho: f64) {
        if rho.is_finite() && rho > 0.0 {
            self.state.sensor_range = rho;
        }
    }

    /// Steps of the retrain after each edit.
    pub fn set_retrain_steps(&mut self, n: usize) {
        self.retrain_steps = n.clamp(1, 20_000);
    }

    /// Starts a new worker after the old one stopped, and gives it the current state (the
    /// "Restart worker" button).
    pub fn restart_worker(&mut self) {
        self.worker.restart(self.wake.clone());
        let weights = self.train.weights.clone();
        let training = self.train.training;
        self.sync_worker(weights);
        if training {
            self.start_training();
        }
        log_line("worker restarted");
        self.info("compute worker restarted");
    }

    /// Steps of the retrain after each edit (by default the preset's,
    /// [`crate::pinn::Preset::retrain_steps`]).
    pub fn retrain_steps(&self) -> usize {
        self.retrain_steps
    }

    /// Turns live retraining after edits on or off.
    pub fn set_live_retrain(&mut self, on: bool) {
        self.live_retrain = on;
    }

    /// Imports a scenario or weights JSON text as a paste or a dropped file would; false (with the
    /// reason in the status line) when it was refused, in which case nothing changed.
    pub fn import_json(&mut self, text: &str) -> bool {
        let before = (self.state.clone(), self.train.weights_version);
        self.import_text(text);
        (self.state.clone(), self.train.weights_version) != before
    }

    /// Sends a message to the worker (tests, the self-test of the error path).
    pub fn send_to_worker(&mut self, msg: ToWorker) {
        self.worker.send(msg);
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

    /// Everything that depends on the world follows an edit: the worker gets the new world (it
    /// resamples, retrains from the current weights when live retraining is on, and recomputes
    /// the live runs), the old runs and Monte Carlo go, the URL follows.
    fn world_changed(&mut self, what: &str) {
        self.scenario_version += 1;
        // Retrain when there is a network (or one in training) to carry on from.
        let retrain = (self.live_retrain && (self.train.weights.is_some() || self.train.training))
            .then_some(self.retrain_steps);
        self.send_world(retrain);
        if retrain.is_some() {
            self.train.training = true;
        }
        self.runs.world_changed();
        self.json_text = self.state.scenario.to_json();
        log_line(&format!("edit {what}"));
        self.info(format!("edited: {what}"));
    }

    /// Starts (or continues) training: to the epoch target, or, once it is reached, for another
    /// retrain budget.
    fn start_training(&mut self) {
        let until = if self.train.epoch >= self.state.epochs {
            self.train.epoch + self.retrain_steps
        } else {
            self.state.epochs
        };
        self.sync_settings();
        self.worker.send(ToWorker::Train { until });
        self.train.training = true;
        let kind = crate::pinn::TrainConfig::preset(self.state.preset)
            .model
            .kind;
        if self.layer == Layer::VTrue || self.layer == Layer::None || !self.layer.fits(kind) {
            self.layer = Layer::network(kind);
        }
    }

    fn pause_training(&mut self) {
        self.worker.send(ToWorker::Pause);
        self.train.training = false;
        log_line("train paused");
    }

    fn step_training(&mut self) {
        self.sync_settings();
        self.worker.send(ToWorker::Step { n: 1 });
    }

    /// Back to seeded initial weights (the Reset button): the network, its field and its route
    /// are forgotten.
    pub fn reset_training(&mut self) {
        self.worker.send(ToWorker::Reset);
        self.train.clear();
        self.fields.clear_net();
        self.runs.forget(ControllerKind::NeuroHjr);
        self.info("training reset to seeded initial weights");
    }

    /// Takes the worker's messages.
    fn receive(&mut self) {
        let msgs = self.worker.receive(INLINE_MS);
        for m in msgs {
            self.take(m);
        }
    }

    fn take(&mut self, m: FromWorker) {
        match m {
            FromWorker::Ready => log_line("worker ready"),
            FromWorker::Progress {
                epoch,
                target,
                training,
                losses,
                epochs_per_s,
                step_ms,
                nan_restored,
                ..
            } => {
                self.train.progress(epoch, target, training, losses);
                self.train.epochs_per_s = epochs_per_s;
                self.train.step_ms = step_ms;
                if nan_restored {
                    self.refuse("non-finite loss: last good weights restored, Adam restarted");
                }
            }
            FromWorker::Snapshot { weights, field, .. } => {
                let kind = weights.config.kind;
                self.train.set_weights(*weights);
                self.fields.set_net(field, self.train.weights_version, kind);
                // The heatmap follows the network's kind (V_nn or T_nn).
                if !self.layer.fits(kind) {
                    self.layer = Layer::network(kind);
                }
            }
            FromWorker::Trained { epochs } => {
                self.train.training = false;
                log_line(&format!("trained epochs={epochs}"));
                self.info(format!("training finished at epoch {epochs}"));
            }
            FromWorker::Run {
                world,
                kind,
                live,
                record,
                weights_epoch,
            } => {
                if world == self.scenario_version {
                    self.runs.take_run(kind, *record, live, weights_epoch);
                }
            }
            FromWorker::GridT {
                world,
                nx,
                ny,
                values,
            } => {
                if world == self.scenario_version {
                    self.fields
                        .set_grid_t(world, &self.state.scenario, [nx, ny], &values);
                }
            }
            FromWorker::MonteCarlo {
                world,
                runs,
                results,
                seconds,
            } => {
                if world == self.scenario_version {
                    self.runs.take_monte_carlo(runs, results, seconds);
                }
            }
            FromWorker::Sweep { world, rows } => {
                if world == self.scenario_version {
                    self.runs.sweep = rows;
                }
            }
            FromWorker::Error { message, fatal } => {
                if fatal {
                    self.train.training = false;
                    log_line(&format!("worker error {message}"));
                    self.message = Some(Message {
                        text: format!("{message} — press \"Restart worker\""),
                        error: true,
                        at: Instant::now(),
                    });
                } else {
                    self.refuse(message);
                }
            }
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
            if self.train.training {
                self.pause_training();
            } else {
                self.start_training();
            }
        }
        if r {
            self.run_now();
        }
        if p {
            self.runs.toggle_play();
        }
        if m {
            self.start_monte_carlo();
        }
    }

    /// Rolls out the chosen controllers now (the Run button, key R).
    fn run_now(&mut self) {
        self.sync_settings();
        self.worker.send(ToWorker::RunNow);
        self.runs.run_requested();
        if self
            .run_settings
            .controllers
            .contains(&ControllerKind::NeuroHjr)
            && self.train.weights.is_none()
        {
            self.info("NeuroHJR skipped: train a network first");
        }
    }

    fn start_monte_carlo(&mut self) {
        self.sync_settings();
        let runs = self.runs.mc_runs.clamp(1, 1000);
        self.worker.send(ToWorker::MonteCarlo { runs });
        self.runs.monte_carlo_started(runs);
    }

    fn sensor_sweep(&mut self) {
        self.sync_settings();
        self.worker.send(ToWorker::SensorSweep {
            radii: vec![3.0, 5.0, 7.0],
        });
        self.runs.sweep.clear();
    }

    fn busy(&self) -> bool {
        self.stats || self.train.training || self.runs.playing || self.runs.monte_carlo_running()
    }

    fn frame_bookkeeping(&mut self, ctx: &egui::Context) {
        let now = self.meters.now();
        // Meters over the last 3 s (at least two frames).
        self.meters.frames.push(now);
        while self.meters.frames.len() > 2 && now - self.meters.frames[0] > 3.0 {
            self.meters.frames.remove(0);
        }
        let keep = self.meters.frames.len();
        while self.meters.app_ms.len() > keep {
            self.meters.app_ms.remove(0);
        }
        if self.busy() && now - self.meters.last_stats > 5.0 {
            self.meters.last_stats = now;
            let n = self.meters.app_ms.len().max(1) as f64;
            let app_ms = self.meters.app_ms.iter().sum::<f64>() / n;
            log_line(&format!(
                "stats fps={:.1} epochs_per_s={:.1} step_ms={:.1} app_ms={app_ms:.1} training={}",
                self.meters.fps(),
                self.train.epochs_per_s,
                self.train.step_ms,
                self.train.training,
            ));
        }
        let dt = ctx.input(|i| f64::from(i.stable_dt)).min(0.1);
        self.runs.advance_playhead(dt);
        if let Some(m) = &self.message
            && !m.error
            && m.at.elapsed().as_secs_f64() > 8.0
        {
            self.message = None;
        }
        if self.busy() || self.io.screenshot_pending() {
            ctx.request_repaint();
        }
    }

    // What the panels (`panels.rs`) and the world view (`view.rs`) read and edit, by job: they go
    // through these, never through the fields. Edits of the settings are committed to the worker
    // by `show` after the panels have run.

    /// The world and training settings, for display.
    pub(super) fn settings(&self) -> &SharedState {
        &self.state
    }

    /// The world and training settings, for a widget to edit.
    pub(super) fn settings_mut(&mut self) -> &mut SharedState {
        &mut self.state
    }

    /// Zoom, pan, tool and drag of the world view.
    pub(super) fn view_state(&self) -> &view::ViewState {
        &self.view
    }

    /// Zoom, pan, tool and drag of the world view, to change.
    pub(super) fn view_state_mut(&mut self) -> &mut view::ViewState {
        &mut self.view
    }

    /// Which side panels show.
    pub fn panels(&self) -> &Panels {
        &self.panels
    }

    /// Which side panels show, to change (what the top bar's "Settings" and "Runs" toggle).
    pub fn panels_mut(&mut self) -> &mut Panels {
        &mut self.panels
    }

    /// Training progress as the worker reports it.
    pub(super) fn train_view(&self) -> &TrainView {
        &self.train
    }

    /// Runs, playback, Monte Carlo and sweep results.
    pub(super) fn runs_state(&self) -> &Runs {
        &self.runs
    }

    /// Runs, playback, Monte Carlo and sweep results, to change (playback, run counts).
    pub(super) fn runs_state_mut(&mut self) -> &mut Runs {
        &mut self.runs
    }

    /// The compute worker's client (ready, stopped).
    pub(super) fn worker_client(&self) -> &WorkerClient {
        &self.worker
    }

    /// How runs are made.
    pub(super) fn run_settings(&self) -> &RunSettings {
        &self.run_settings
    }

    /// How runs are made, to change (sent to the worker when it changed).
    pub(super) fn run_settings_mut(&mut self) -> &mut RunSettings {
        &mut self.run_settings
    }

    /// The heat layer shown.
    pub(super) fn layer(&self) -> Layer {
        self.layer
    }

    /// The heat layer shown, for a selector.
    pub(super) fn layer_mut(&mut self) -> &mut Layer {
        &mut self.layer
    }

    /// The overlays: (V_nn = 0 contour, control arrows).
    pub(super) fn overlays(&self) -> (bool, bool) {
        (self.show_contour, self.show_arrows)
    }

    /// The overlays' switches: (V_nn = 0 contour, control arrows).
    pub(super) fn overlays_mut(&mut self) -> (&mut bool, &mut bool) {
        (&mut self.show_contour, &mut self.show_arrows)
    }

    /// Live retraining: (on, steps per edit).
    pub(super) fn live_retrain(&self) -> (bool, usize) {
        (self.live_retrain, self.retrain_steps)
    }

    /// Live retraining's switch and budget: (on, steps per edit).
    pub(super) fn live_retrain_mut(&mut self) -> (&mut bool, &mut usize) {
        (&mut self.live_retrain, &mut self.retrain_steps)
    }

    /// The scenario JSON text field.
    pub(super) fn json_text_mut(&mut self) -> &mut String {
        &mut self.json_text
    }

    /// The heat fields.
    pub(super) fn fields(&self) -> &Fields {
        &self.fields
    }

    /// The frame meter's current rate.
    pub(super) fn fps(&self) -> f64 {
        self.meters.fps()
    }

    /// Where the world view was drawn, for the PNG export.
    pub(super) fn set_shot_rect(&mut self, area: egui::Rect) {
        self.io.shot_rect = Some(area);
    }

    /// The version of the world the results must name.
    pub(super) fn scenario_version(&self) -> u64 {
        self.scenario_version
    }

    /// One frame's work before drawing: the worker's messages, dropped files, shortcuts, fields,
    /// screenshots. What eframe calls `logic`; public for headless tests.
    pub fn tick(&mut self, ctx: &egui::Context) {
        // `?selftest=panic`: the error overlay's self-test, a deliberate panic.
        assert!(
            !self.selftest_panic,
            "selftest=panic: a deliberate panic, to show the error overlay"
        );
        self.meters.frame_start = Some(Instant::now());
        self.receive();
        self.handle_drops(ctx);
        self.shortcuts(ctx);
        let clip = train_config(&self.state).sampling.value_clip;
        self.fields
            .update(&self.state.scenario, self.scenario_version, clip);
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
        let width = ctx.content_rect().width();
        if self.panels.fit(width) {
            self.info("a narrow window: the top bar's Settings and Runs show the side panels");
        }
        panels::top_bar(self, ui);
        panels::left_panel(self, ui, width);
        panels::right_panel(self, ui, width);
        egui::CentralPanel::default().show(ui, |ui| view::world_view(self, ui, &ctx));
        // What the panels changed goes to the worker at once (not during a drag's preview).
        if !self.view.dragging() {
            self.sync_settings();
        }
        if let Some(t0) = self.meters.frame_start.take() {
            self.meters.app_ms.push(t0.elapsed().as_secs_f64() * 1e3);
        }
        if !self.ready_logged {
            self.ready_logged = true;
            log_line("ready");
            self.share_url();
        }
    }

    /// The world view's whole rectangle on screen (points: the world, its margins and the colour
    /// bar) at the last frame.
    pub fn view_area(&self) -> Option<egui::Rect> {
        self.view.area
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
        if let Some(w) = &self.train.weights {
            storage.set_string(KEY_WEIGHTS, w.to_json());
        }
    }
}
