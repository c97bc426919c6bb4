//! The paper's evaluation: Monte Carlo over the built-in scenarios, a compute-latency model,
//! Tables I–III, safety counts, value accuracy and a statistical safety verdict.

#[cfg(not(target_arch = "wasm32"))]
pub mod plots;
pub mod publish;
mod stats;
mod tables;
mod unseen;

pub use stats::{binomial_cdf, clopper_pearson_upper, mean_std};
pub use tables::{Table, Tables, tables};
pub use unseen::{UnseenRow, unseen_runs, unseen_table, unseen_worlds};

use crate::dynamics::unsafe_distance;
use crate::hjr::{self, HjrPolicy, Method, PolicySettings, SolveSettings};
use crate::pinn::{
    Engage, NeuroHjrSettings, PinnWeights, Preset, SwitchRule, TrainConfig, ValueKind,
    network_controller,
};
use crate::scenario::{Point, Scenario};
use crate::sim::{
    Controller, HjrController, HjrControllerSettings, Latency, Metrics, RolloutConfig, rollout,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// How compute time stalls the vehicle in the evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
#[cfg_attr(not(target_arch = "wasm32"), derive(clap::ValueEnum))]
#[cfg_attr(not(target_arch = "wasm32"), value(rename_all = "lower"))]
pub enum LatencyMode {
    /// Motion time only.
    None,
    /// The measured wall time of each computation on this machine.
    Measured,
    /// Work units × a fixed constant ([`LatencyCalibration`], calibrated once by `neurohjr
    /// bench --only latency_calibration`), so the same inputs give the same tables anywhere.
    #[cfg_attr(not(target_arch = "wasm32"), value(alias = "modelled"))]
    Modeled,
}

impl std::str::FromStr for LatencyMode {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "none" => Ok(Self::None),
            "measured" => Ok(Self::Measured),
            "modeled" | "modelled" => Ok(Self::Modeled),
            o => Err(format!("unknown latency `{o}` (none|measured|modeled)")),
        }
    }
}

/// The modelled latency's constants: seconds per unit of work. The defaults are the median of
/// three runs of `neurohjr bench --only latency_calibration` (each the median of 9) on a
/// 2-core x86-64 machine, otherwise idle; pass your own with `reproduce --calibration FILE`
/// (that command's output line).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LatencyCalibration {
    /// Seconds per grid node update of a level-set solve.
    pub grid_s_per_unit: f64,
    /// Seconds per network evaluation (one forward pass with its input gradient).
    pub nn_s_per_eval: f64,
}

impl Default for LatencyCalibration {
    fn default() -> Self {
        Self {
            grid_s_per_unit: CALIBRATED_GRID_S_PER_UNIT,
            nn_s_per_eval: CALIBRATED_NN_S_PER_EVAL,
        }
    }
}

/// [`LatencyCalibration::default`]'s seconds per grid node update.
const CALIBRATED_GRID_S_PER_UNIT: f64 = 3.2e-8;
/// [`LatencyCalibration::default`]'s seconds per network evaluation.
const CALIBRATED_NN_S_PER_EVAL: f64 = 1.6e-5;

/// Why a latency calibration was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CalibrationError {
    /// A constant is not a positive number below one second.
    #[error("latency calibration `{field}` must be in (0, 1) s, got {value}")]
    OutOfRange {
        /// The field.
        field: &'static str,
        /// Its value.
        value: f64,
    },
    /// No line of the text is a JSON object with both constants.
    #[error(
        "no line is a JSON object with `grid_s_per_unit` and `nn_s_per_eval` (the output of \
         `neurohjr bench --only latency_calibration`)"
    )]
    Missing,
}

impl LatencyCalibration {
    /// Both constants finite, positive and below one second.
    pub fn validate(&self) -> Result<(), CalibrationError> {
        for (field, value) in [
            ("grid_s_per_unit", self.grid_s_per_unit),
            ("nn_s_per_eval", self.nn_s_per_eval),
        ] {
            if !(value.is_finite() && value > 0.0 && value < 1.0) {
                return Err(CalibrationError::OutOfRange { field, value });
            }
        }
        Ok(())
    }

    /// Reads the first line of `text` that is a JSON object with both constants (other fields
    /// are ignored, so the whole output of `neurohjr bench` is accepted), validated.
    pub fn parse(text: &str) -> Result<Self, CalibrationError> {
        let c = text
            .lines()
            .find_map(|l| serde_json::from_str::<Self>(l.trim()).ok())
            .ok_or(CalibrationError::Missing)?;
        c.validate()?;
        Ok(c)
    }

    /// Measures the constants on this machine once: one level-set solve of scenario-1 on 91
    /// nodes, and 2000 evaluations of `weights`.
    pub fn measure(weights: &PinnWeights) -> Self {
        let s = Scenario::builtin("scenario-1").unwrap_or_default();
        let st = SolveSettings::new(Method::Levelset, 91);
        let clock = web_time::Instant::now();
        let work = hjr::solve(&s, &st).map(|v| v.work).unwrap_or(1).max(1);
        let grid = clock.elapsed().as_secs_f64() / work as f64;
        let clock = web_time::Instant::now();
        for k in 0..2000 {
            std::hint::black_box(weights.eval_with_grad([k as f64 * 0.02, 10.0]));
        }
        let nn = clock.elapsed().as_secs_f64() / 2000.0;
        Self {
            grid_s_per_unit: grid,
            nn_s_per_eval: nn,
        }
    }
}

/// Settings of a reproduction. Defaults: the paper's protocol.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReproduceConfig {
    /// Monte Carlo runs per scenario and method. Default 50.
    pub runs: usize,
    /// Training preset of the networks. Default paper.
    pub preset: Preset,
    /// Latency model. Default modeled.
    pub latency: LatencyMode,
    /// Sensor radius of Tables I, II and the safety table, m. Default 5.
    pub sensor_radius: f64,
    /// Sensor radii of Table III. Default 3, 5, 7.
    pub ablation_radii: Vec<f64>,
    /// Scenario of Table III. Default scenario-2.
    pub ablation_scenario: String,
    /// Start perturbation, uniform ±this per axis, m. Default 0.5.
    pub start_jitter: f64,
    /// Sensed obstacle positions perturbed by N(0, σ²) per axis, m. Default 0.05.
    pub sensor_sigma: f64,
    /// Verification rollouts per scenario. Default 1000.
    pub verify_k: usize,
    /// Verification confidence 1 − β. Default β = 1e-3.
    pub beta: f64,
    /// Grid nodes of the value-accuracy comparison. Default 181.
    pub accuracy_nodes: usize,
    /// Conventional HJR grid method. Default level set.
    pub hjr_method: Method,
    /// Seed of all perturbations. Default 2024.
    pub seed: u64,
    /// Constants of the modelled latency. Default [`LatencyCalibration::default`].
    #[serde(default)]
    pub calibration: LatencyCalibration,
    /// NeuroHJR's switching rule in Tables I and II, the safety table and the verification.
    /// Default [`SwitchRule::default`]. Table III shows both rules.
    #[serde(default)]
    pub switch: SwitchRule,
    /// Seeds of random worlds (10 obstacles in the built-ins' 7 m corridor, named
    /// `random-<seed>`) that Table III covers beside the built-ins, each with its own network.
    /// Default none.
    #[serde(default)]
    pub ablation_random_seeds: Vec<u64>,
    /// Train and evaluate NeuroHJR-T (the `reach` preset) beside NeuroHJR. Default true.
    #[serde(default = "yes")]
    pub reach: bool,
    /// NeuroHJR-T's training steps when not the preset's (`--quick`: 1000).
    #[serde(default)]
    pub reach_epochs: Option<usize>,
    /// NeuroHJR's training steps when not the preset's. Default none (the preset's).
    #[serde(default)]
    pub epochs: Option<usize>,
    /// Random worlds of the unseen-world benchmark ([`unseen_worlds`]; the hard worlds join
    /// them), each with its own networks; 0 leaves the benchmark out. Default 20, `--quick` 2.
    #[serde(default)]
    pub unseen: usize,
}

fn yes() -> bool {
    true
}

impl Default for ReproduceConfig {
    fn default() -> Self {
        Self {
            runs: 50,
            preset: Preset::Paper,
            latency: LatencyMode::Modeled,
            sensor_radius: 5.0,
            ablation_radii: vec![3.0, 5.0, 7.0],
            ablation_scenario: "scenario-2".into(),
            start_jitter: 0.5,
            sensor_sigma: 0.05,
            verify_k: 1000,
            beta: 1e-3,
            accuracy_nodes: 181,
            hjr_method: Method::Levelset,
            seed: 2024,
            calibration: LatencyCalibration::default(),
            switch: SwitchRule::default(),
            ablation_random_seeds: Vec::new(),
            reach: true,
            reach_epochs: None,
            epochs: None,
            unseen: 20,
        }
    }
}

impl ReproduceConfig {
    /// The `--quick` settings: 5 runs, the interactive preset, 200 verification rollouts.
    pub fn quick() -> Self {
        Self {
            runs: 5,
            preset: Preset::Interactive,
            verify_k: 200,
            reach_epochs: Some(1000),
            unseen: 2,
            ..Self::default()
        }
    }
}

/// One Monte Carlo run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunRow {
    /// Built-in scenario name.
    pub scenario: String,
    /// The method.
    pub method: McMethod,
    /// Run index (the same perturbation for both methods).
    pub run: usize,
    /// Sensor radius, m.
    pub sensor_radius: f64,
    /// NeuroHJR's switching rule (the configured one on the grid HJR's rows).
    #[serde(default)]
    pub switch: SwitchRule,
    /// The perturbed start.
    pub start: Point,
    /// Metrics.
    pub metrics: Metrics,
}

/// Value accuracy of one network.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AccuracyRow {
    /// Scenario.
    pub scenario: String,
    /// Mean |V_nn − V_true| over the grid nodes.
    pub mae: f64,
    /// Largest |V_nn − V_true|.
    pub max_error: f64,
    /// IoU of the safe sets {V_nn ≥ 0} and {V_true ≥ 0}.
    pub safe_iou: f64,
    /// Mean angle between the network's control and the grid-optimal control on free space,
    /// degrees.
    pub control_angle_deg: f64,
}

/// The statistical safety verdict of one network.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VerifyRow {
    /// Scenario.
    pub scenario: String,
    /// Rollouts from uniform safe starts.
    pub k: usize,
    /// Rollouts that entered an unsafe disc.
    pub violations: usize,
    /// Rollouts that reached the goal.
    pub reached: usize,
    /// Clopper-Pearson upper bound on the violation rate at confidence 1 − β.
    pub upper_bound: f64,
    /// β.
    pub beta: f64,
    /// Whether the controller's one-step safety check was on (false: the network alone).
    #[serde(default)]
    #[serde(alias = "shield")]
    pub safety_check: bool,
    /// Steps the safety check replaced, over all K rollouts.
    #[serde(default, alias = "vetoed_steps", alias = "shielded_steps")]
    pub safety_check_steps: usize,
    /// Rollouts that left the world rectangle.
    #[serde(default)]
    pub left_world: usize,
    /// Which network: the paper's safety value or NeuroHJR-T.
    #[serde(default)]
    pub kind: ValueKind,
}

/// NeuroHJR-T's learned time against the sweep solver's T on one world.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReachAccuracyRow {
    /// Scenario.
    pub scenario: String,
    /// Grid nodes per axis.
    pub nodes: usize,
    /// Nodes compared: at least 0.5 m from every unsafe disc, with a finite sweep T.
    pub compared: usize,
    /// Median |T_nn − T_sweep|, s.
    pub median_error_s: f64,
    /// 95th percentile of |T_nn − T_sweep|, s.
    pub p95_error_s: f64,
    /// Largest |T_nn − T_sweep|, s.
    pub max_error_s: f64,
    /// T_nn at the start, s.
    pub t_start_nn: f64,
    /// The sweep solver's T at the start, s.
    pub t_start_grid: f64,
}

/// Compares a NeuroHJR-T model's T with the sweep solver's on `nodes` per axis.
pub fn reach_accuracy(name: &str, s: &Scenario, w: &PinnWeights, nodes: usize) -> ReachAccuracyRow {
    let grid = hjr::solve(s, &SolveSettings::new(Method::Sweep, nodes)).ok();
    let mut errs = Vec::new();
    let (mut t_start_grid, mut t_start_nn) = (f64::NAN, f64::NAN);
    if let Some(g) = &grid {
        let (tn, _) = w.field(&g.grid);
        let rd = s.unsafe_radius();
        for j in 0..g.grid.ny {
            for i in 0..g.grid.nx {
                let p = g.grid.node(i, j);
                let k = g.grid.idx(i, j);
                if unsafe_distance(p, &s.obstacles, rd) >= 0.5 && g.values[k].is_finite() {
                    errs.push((tn[k] - g.values[k]).abs());
                }
            }
        }
        t_start_grid = g.interpolate(s.start);
        t_start_nn = crate::hjr::TimeField::time(w, s.start);
    }
    errs.sort_by(f64::total_cmp);
    let q = |f: f64| {
        if errs.is_empty() {
            f64::NAN
        } else {
            errs[((errs.len() - 1) as f64 * f).round() as usize]
        }
    };
    ReachAccuracyRow {
        scenario: name.to_string(),
        nodes,
        compared: errs.len(),
        median_error_s: q(0.5),
        p95_error_s: q(0.95),
        max_error_s: q(1.0),
        t_start_nn,
        t_start_grid,
    }
}

/// Training cost of one network (offline compute, reported, never hidden).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainRow {
    /// Scenario.
    pub scenario: String,
    /// Wall time of the training, s (as recorded when it was trained).
    pub seconds: f64,
    /// Epochs.
    pub epochs: usize,
    /// Taken from the cache.
    pub cached: bool,
    /// Which network.
    #[serde(default)]
    pub kind: ValueKind,
}

impl TrainRow {
    /// The row of network `w` of world `name`, trained in `seconds` or taken from the cache.
    pub fn of(name: &str, w: &PinnWeights, seconds: f64, cached: bool) -> Self {
        Self {
            scenario: name.to_string(),
            seconds,
            epochs: w.epochs,
            cached,
            kind: w.config.kind,
        }
    }
}

/// Everything a reproduction measured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Report {
    /// The settings (with the modelled latency's constants in `config.calibration`).
    pub config: ReproduceConfig,
    /// The latency constants measured on this machine at the start of the run, for comparison
    /// (not used by the model).
    pub measured_here: LatencyCalibration,
    /// Every run.
    pub runs: Vec<RunRow>,
    /// Value accuracy per scenario.
    pub accuracy: Vec<AccuracyRow>,
    /// Verification per scenario.
    pub verification: Vec<VerifyRow>,
    /// Training per scenario.
    pub training: Vec<TrainRow>,
    /// NeuroHJR-T's accuracy per scenario.
    #[serde(default)]
    pub reach_accuracy: Vec<ReachAccuracyRow>,
    /// The unseen-world benchmark's runs.
    #[serde(default)]
    pub unseen: Vec<UnseenRow>,
    /// The networks used, one entry per built-in scenario (not written to the JSON report).
    #[serde(skip)]
    pub networks: Vec<ScenarioNetworks>,
}

/// A built-in scenario of a reproduction and the networks it was run with.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioNetworks {
    /// The scenario's name (`scenario-1` …).
    pub name: String,
    /// The world.
    pub scenario: Scenario,
    /// NeuroHJR's network (the configured preset's kind).
    pub neurohjr: PinnWeights,
    /// NeuroHJR-T's network; `None` with `reach` off.
    pub reach: Option<PinnWeights>,
}

/// A trained network for a scenario, from a cache or freshly trained: `(weights, seconds,
/// cached)`. The CLI supplies one that caches on disk. Called for the three built-ins at once
/// (in parallel natively: each trainer is single-threaded), hence `Sync`.
pub type ModelSource<'a> =
    dyn Fn(&Scenario, &TrainConfig) -> Result<(PinnWeights, f64, bool), String> + Sync + 'a;

/// Progress: a message and the fraction done.
pub type Progress<'a> = dyn FnMut(&str, f64) + 'a;

/// A perturbed start and sensed obstacle set for run `k` of scenario `s`.
pub fn perturbation(
    s: &Scenario,
    cfg: &ReproduceConfig,
    salt: u64,
    k: usize,
) -> (Point, Vec<Point>) {
    let mut rng = ChaCha8Rng::seed_from_u64(
        cfg.seed ^ salt.rotate_left(17) ^ (k as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15),
    );
    let rd = s.unsafe_radius();
    let mut start = s.start;
    for _ in 0..100 {
        let c = [
            s.start[0] + (rng.random::<f64>() * 2.0 - 1.0) * cfg.start_jitter,
            s.start[1] + (rng.random::<f64>() * 2.0 - 1.0) * cfg.start_jitter,
        ];
        if s.contains(c) && unsafe_distance(c, &s.obstacles, rd) >= 0.0 {
            start = c;
            break;
        }
    }
    let sensed = s
        .obstacles
        .iter()
        .map(|o| {
            [
                o[0] + cfg.sensor_sigma * crate::pinn::normal(&mut rng),
                o[1] + cfg.sensor_sigma * crate::pinn::normal(&mut rng),
            ]
        })
        .collect();
    (start, sensed)
}

fn latency(mode: LatencyMode, per_unit: f64) -> Latency {
    match mode {
        LatencyMode::None => Latency::None,
        LatencyMode::Measured => Latency::Measured,
        LatencyMode::Modeled => Latency::Modeled(per_unit),
    }
}

/// The salt of world `name`'s perturbations ([`perturbation`], [`monte_carlo_run`]).
pub fn salt(name: &str) -> u64 {
    name.bytes()
        .fold(0u64, |h, b| h.wrapping_mul(31).wrapping_add(u64::from(b)))
}

/// A method of the evaluation's tables.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum McMethod {
    /// NeuroHJR with its one-step safety check (the default).
    #[serde(rename = "neurohjr")]
    NeuroHjr,
    /// The same network without the check: the network's own record.
    #[serde(rename = "neurohjr-alone")]
    NeuroHjrAlone,
    /// Conventional grid HJR.
    #[serde(rename = "hjr")]
    Hjr,
    /// NeuroHJR-T (the learned reach-avoid time's policy) with the one-step safety check.
    #[serde(rename = "neurohjr-t")]
    NeuroHjrT,
    /// NeuroHJR-T alone.
    #[serde(rename = "neurohjr-t-alone")]
    NeuroHjrTAlone,
}

impl McMethod {
    /// The name in the tables and `report.json`.
    pub fn name(self) -> &'static str {
        match self {
            McMethod::NeuroHjr => "neurohjr",
            McMethod::NeuroHjrAlone => "neurohjr-alone",
            McMethod::Hjr => "hjr",
            McMethod::NeuroHjrT => "neurohjr-t",
            McMethod::NeuroHjrTAlone => "neurohjr-t-alone",
        }
    }

    /// Whether the method drives the paper's network (and so has a switching rule).
    pub fn is_network(self) -> bool {
        matches!(self, McMethod::NeuroHjr | McMethod::NeuroHjrAlone)
    }

    /// Whether the method drives the NeuroHJR-T network.
    pub fn is_reach(self) -> bool {
        matches!(self, McMethod::NeuroHjrT | McMethod::NeuroHjrTAlone)
    }

    /// Whether the method's one-step safety check is off (the network alone).
    pub fn is_alone(self) -> bool {
        matches!(self, McMethod::NeuroHjrAlone | McMethod::NeuroHjrTAlone)
    }
}

/// The Monte Carlo's methods, in table order.
pub const METHODS: [McMethod; 5] = [
    McMethod::NeuroHjr,
    McMethod::NeuroHjrAlone,
    McMethod::Hjr,
    McMethod::NeuroHjrT,
    McMethod::NeuroHjrTAlone,
];

/// Run `k` of the Monte Carlo on world `name`: the start and sensed obstacles perturbed as
/// [`perturbation`] with the name's salt, then each of `methods` from there (the paper's
/// network's only when `w` is given, NeuroHJR-T's only when `wt` is). [`reproduce`] and the app's Monte Carlo panel both run this, so the
/// panel's figures for a built-in equal `reproduce`'s under the same settings.
#[allow(clippy::too_many_arguments)]
pub fn monte_carlo_run(
    name: &str,
    s: &Scenario,
    w: Option<&PinnWeights>,
    wt: Option<&PinnWeights>,
    cfg: &ReproduceConfig,
    rho: f64,
    switch: SwitchRule,
    methods: &[McMethod],
    k: usize,
) -> Vec<RunRow> {
    let (start, sensed) = perturbation(s, cfg, salt(name), k);
    let mut out = Vec::with_capacity(methods.len());
    for &method in methods {
        let net = if method.is_reach() { wt } else { w };
        let Some(mut ctrl) = method_controller(method, net, switch, cfg) else {
            continue;
        };
        let per_unit = if method == McMethod::Hjr {
            cfg.calibration.grid_s_per_unit
        } else {
            cfg.calibration.nn_s_per_eval
        };
        let rc = RolloutConfig {
            sensor_range: rho,
            latency: latency(cfg.latency, per_unit),
            ..Default::default()
        };
        let rec = rollout(s, start, Some(&sensed), ctrl.as_mut(), &rc);
        out.push(RunRow {
            scenario: name.to_string(),
            method,
            run: k,
            sensor_radius: rho,
            switch,
            start,
            metrics: rec.metrics,
        });
    }
    out
}

/// The controller of `method` as the evaluation drives it: the grid HJR with the configured
/// solver, or `net` (the method's network; `None`: the method cannot run) with the method's
/// safety check and NeuroHJR's switching rule `switch`.
pub(crate) fn method_controller(
    method: McMethod,
    net: Option<&PinnWeights>,
    switch: SwitchRule,
    cfg: &ReproduceConfig,
) -> Option<Box<dyn Controller + Send>> {
    match (method, net) {
        (McMethod::Hjr, _) => Some(Box::new(HjrController::new(
            HjrControllerSettings {
                method: cfg.hjr_method,
                ..Default::default()
            },
            Default::default(),
        ))),
        (_, Some(net)) => Some(network_controller(
            net,
            NeuroHjrSettings {
                safety_check: !method.is_alone(),
                switch,
                ..NeuroHjrSettings::default()
            },
            Engage::default(),
            Default::default(),
        )),
        (_, None) => None,
    }
}

/// The name a world goes by in the Monte Carlo (it salts the perturbations): a built-in's name
/// when `s` is one, else `world-<content hash>`.
pub fn world_name(s: &Scenario) -> String {
    crate::scenario::BUILTIN_NAMES
        .iter()
        .find(|n| Scenario::builtin(n).is_ok_and(|b| b == *s))
        .map_or_else(|| format!("world-{}", s.content_hash()), |n| n.to_string())
}

/// Tables I and II's reduction: (HJR − NeuroHJR) / HJR in percent; `None` without a positive
/// HJR figure.
pub fn reduction_pct(neurohjr: f64, hjr: f64) -> Option<f64> {
    (hjr > 0.0).then(|| (hjr - neurohjr) / hjr * 100.0)
}

/// V_nn against V_true and the network's control against the grid-optimal control.
pub fn accuracy(name: &str, s: &Scenario, w: &PinnWeights, nodes: usize, clip: f64) -> AccuracyRow {
    let grid = hjr::Grid::uniform(s.world, nodes);
    let (mut sum, mut max, mut inter, mut union) = (0.0, 0.0f64, 0usize, 0usize);
    let t = hjr::solve(s, &SolveSettings::new(Method::Sweep, nodes)).ok();
    let policy = t.map(|value| HjrPolicy {
        value,
        settings: PolicySettings::default(),
    });
    let (mut ang, mut n_ang) = (0.0, 0usize);
    let rd = s.unsafe_radius();
    let dynamics = crate::dynamics::BoxDynamics::default();
    for j in 0..grid.ny {
        for i in 0..grid.nx {
            let p = grid.node(i, j);
            let (u, v) = w.eval(p);
            let vt = crate::pinn::v_true(p, s, clip);
            let e = (v - vt).abs();
            sum += e;
            max = max.max(e);
            let (a, b) = (v >= 0.0, vt >= 0.0);
            inter += usize::from(a && b);
            union += usize::from(a || b);
            if let Some(pol) = &policy
                && unsafe_distance(p, &s.obstacles, rd) > 0.0
                && crate::dynamics::goal_distance(p, s) > 0.0
                && let Some(us) = pol.control(p, &s.obstacles, rd, &dynamics)
            {
                let (nu, ns) = (u[0].hypot(u[1]), us[0].hypot(us[1]));
                if nu > 1e-9 && ns > 1e-9 {
                    let c = ((u[0] * us[0] + u[1] * us[1]) / (nu * ns)).clamp(-1.0, 1.0);
                    ang += c.acos().to_degrees();
                    n_ang += 1;
                }
            }
        }
    }
    AccuracyRow {
        scenario: name.to_string(),
        mae: sum / grid.len() as f64,
        max_error: max,
        safe_iou: if union > 0 {
            inter as f64 / union as f64
        } else {
            1.0
        },
        control_angle_deg: if n_ang > 0 {
            ang / n_ang as f64
        } else {
            f64::NAN
        },
    }
}

/// The verification's `cfg.verify_k` uniform safe starts on `s` (outside every unsafe disc and
/// the goal region), drawn from `cfg.seed` and the world's `name`: the same starts in every run.
fn verify_starts(name: &str, s: &Scenario, cfg: &ReproduceConfig) -> Vec<Point> {
    let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed ^ salt(name) ^ 0xabcd);
    let rd = s.unsafe_radius();
    let mut starts = Vec::with_capacity(cfg.verify_k);
    while starts.len() < cfg.verify_k {
        let p = [
            rng.random::<f64>() * s.world[0],
            rng.random::<f64>() * s.world[1],
        ];
        if unsafe_distance(p, &s.obstacles, rd) >= 0.0 && crate::dynamics::goal_distance(p, s) > 0.0
        {
            starts.push(p);
        }
    }
    starts
}

/// The verification's rollouts: a controller made by `make` driven from each of the
/// `cfg.verify_k` uniform safe starts of [`verify`] (the same starts in every run, on all cores
/// natively), sensor range `cfg.sensor_radius`; each start with its run's metrics, in order.
/// [`verify`] rolls out a network's own controller; experiments pass their own settings.
pub fn verify_runs(
    name: &str,
    s: &Scenario,
    cfg: &ReproduceConfig,
    make: impl Fn() -> Box<dyn Controller + Send> + Sync + Send,
) -> Vec<(Point, Metrics)> {
    let starts = verify_starts(name, s, cfg);
    let metrics = crate::par::map(&starts, |p| {
        let mut c = make();
        let rc = RolloutConfig {
            sensor_range: cfg.sensor_radius,
            ..Default::default()
        };
        rollout(s, *p, None, c.as_mut(), &rc).metrics
    });
    starts.into_iter().zip(metrics).collect()
}

/// Rolls out a network's controller (NeuroHJR or NeuroHJR-T, by its kind) from `k` uniform safe
/// starts and bounds the violation rate, with its one-step safety check on or off
/// (`safety_check`; off verifies the network alone).
pub fn verify(
    name: &str,
    s: &Scenario,
    w: &PinnWeights,
    cfg: &ReproduceConfig,
    safety_check: bool,
) -> VerifyRow {
    let settings = NeuroHjrSettings {
        safety_check,
        switch: cfg.switch,
        ..NeuroHjrSettings::default()
    };
    let runs = verify_runs(name, s, cfg, || {
        network_controller(w, settings, Engage::default(), Default::default())
    });
    let results: Vec<_> = runs
        .iter()
        .map(|(_, m)| (m.violated, m.reached, m.safety_check_steps, m.left_world))
        .collect();
    let violations = results.iter().filter(|r| r.0).count();
    VerifyRow {
        scenario: name.to_string(),
        k: cfg.verify_k,
        violations,
        reached: results.iter().filter(|r| r.1).count(),
        upper_bound: clopper_pearson_upper(violations, cfg.verify_k, cfg.beta),
        beta: cfg.beta,
        safety_check,
        safety_check_steps: results.iter().map(|r| r.2).sum(),
        left_world: results.iter().filter(|r| r.3).count(),
        kind: w.config.kind,
    }
}

/// Runs the whole evaluation.
pub fn reproduce(
    cfg: &ReproduceConfig,
    models: &ModelSource<'_>,
    progress: &mut Progress<'_>,
) -> Result<Report, String> {
    if cfg.runs == 0 || cfg.runs > 100_000 {
        return Err(format!("runs must be in 1..=100000, got {}", cfg.runs));
    }
    cfg.calibration.validate().map_err(|e| e.to_string())?;
    if cfg.ablation_random_seeds.len() > 100 {
        return Err("at most 100 random worlds in the ablation".into());
    }
    let mut train = TrainConfig::preset(cfg.preset);
    if let Some(e) = cfg.epochs {
        train.epochs = e;
    }
    let mut names: Vec<String> = crate::scenario::BUILTIN_NAMES
        .iter()
        .map(|n| n.to_string())
        .collect();
    let mut scenarios = names
        .iter()
        .map(|name| Scenario::builtin(name).map_err(|e| e.to_string()))
        .collect::<Result<Vec<_>, _>>()?;
    let builtins = names.len();
    for seed in &cfg.ablation_random_seeds {
        names.push(format!("random-{seed}"));
        scenarios.push(
            Scenario::random(*seed, 10, crate::scenario::Placement::Corridor(7.0))
                .map_err(|e| format!("random world {seed}: {e}"))?,
        );
    }
    progress(&format!("networks for {}", names.join(", ")), 0.0);
    let trained = crate::par::map(&scenarios, |s| models(s, &train));
    let mut reach_train = TrainConfig::preset(Preset::Reach);
    if let Some(e) = cfg.reach_epochs {
        reach_train.epochs = e;
    }
    // NeuroHJR-T on the built-ins (Tables I-III's rows, accuracy, verification).
    let reach_trained = if cfg.reach {
        progress("NeuroHJR-T networks", 0.15);
        crate::par::map(&scenarios[..builtins], |s| models(s, &reach_train))
    } else {
        Vec::new()
    };
    let mut weights = Vec::new();
    let mut training = Vec::new();
    for ((name, s), result) in names.iter().zip(scenarios).zip(trained) {
        let (w, seconds, cached) = result?;
        training.push(TrainRow::of(name, &w, seconds, cached));
        weights.push((name.to_string(), s, w));
    }
    let mut reach_weights: Vec<PinnWeights> = Vec::new();
    for (name, result) in names.iter().zip(reach_trained) {
        let (w, seconds, cached) = result?;
        training.push(TrainRow::of(name, &w, seconds, cached));
        reach_weights.push(w);
    }
    // The random worlds are in Table III only.
    let extra = weights.split_off(builtins);
    let measured_here = LatencyCalibration::measure(&weights[0].2);
    // Every Monte Carlo run is one job of one list, mapped over the cores in one go (the rows
    // keep the list's order): Tables I and II's runs on each built-in, then Table III on every
    // world — both methods at the other radii with the configured rule, NeuroHJR with the
    // other rule at every radius (the grid HJR has no switching rule), NeuroHJR-T alone at the
    // other radii.
    struct Job<'a> {
        name: &'a str,
        s: &'a Scenario,
        w: &'a PinnWeights,
        wt: Option<&'a PinnWeights>,
        rho: f64,
        switch: SwitchRule,
        methods: &'a [McMethod],
    }
    let mut jobs: Vec<Job<'_>> = Vec::new();
    for (i, (name, s, w)) in weights.iter().enumerate() {
        jobs.push(Job {
            name,
            s,
            w,
            wt: reach_weights.get(i),
            rho: cfg.sensor_radius,
            switch: cfg.switch,
            methods: &METHODS,
        });
    }
    for (i, (name, s, w)) in weights.iter().chain(&extra).enumerate() {
        let builtin = i < weights.len();
        for rho in &cfg.ablation_radii {
            if !builtin || (*rho - cfg.sensor_radius).abs() > 1e-12 {
                jobs.push(Job {
                    name,
                    s,
                    w,
                    wt: reach_weights.get(i),
                    rho: *rho,
                    switch: cfg.switch,
                    methods: &[McMethod::NeuroHjr, McMethod::Hjr, McMethod::NeuroHjrTAlone],
                });
            }
            for rule in SwitchRule::ALL.into_iter().filter(|r| *r != cfg.switch) {
                jobs.push(Job {
                    name,
                    s,
                    w,
                    wt: None,
                    rho: *rho,
                    switch: rule,
                    methods: &[McMethod::NeuroHjr],
                });
            }
        }
    }
    progress(
        &format!(
            "Monte Carlo and sensor radius: {} runs",
            jobs.len() * cfg.runs
        ),
        0.3,
    );
    let runs_of: Vec<(usize, usize)> = (0..jobs.len())
        .flat_map(|j| (0..cfg.runs).map(move |k| (j, k)))
        .collect();
    let runs: Vec<RunRow> = crate::par::map(&runs_of, |&(j, k)| {
        let job = &jobs[j];
        monte_carlo_run(
            job.name,
            job.s,
            Some(job.w),
            job.wt,
            cfg,
            job.rho,
            job.switch,
            job.methods,
            k,
        )
    })
    .into_iter()
    .flatten()
    .collect();
    let mut accuracy_rows = Vec::new();
    let mut verification = Vec::new();
    for (i, (name, s, w)) in weights.iter().enumerate() {
        progress(
            &format!("accuracy and verification {name}"),
            0.8 + 0.06 * i as f64,
        );
        accuracy_rows.push(accuracy(
            name,
            s,
            w,
            cfg.accuracy_nodes,
            train.sampling.value_clip,
        ));
        for safety_check in [false, true] {
            verification.push(verify(name, s, w, cfg, safety_check));
        }
    }
    let mut reach_accuracy_rows = Vec::new();
    for ((name, s, _), wt) in weights.iter().zip(&reach_weights) {
        progress(
            &format!("NeuroHJR-T accuracy and verification {name}"),
            0.95,
        );
        reach_accuracy_rows.push(reach_accuracy(name, s, wt, cfg.accuracy_nodes));
        for safety_check in [false, true] {
            verification.push(verify(name, s, wt, cfg, safety_check));
        }
    }
    let unseen = unseen_benchmark(cfg, models, &train, &reach_train, &mut training, progress)?;
    progress("done", 1.0);
    let mut reach_weights = reach_weights.into_iter();
    let networks = weights
        .into_iter()
        .map(|(name, scenario, neurohjr)| ScenarioNetworks {
            name,
            scenario,
            neurohjr,
            reach: reach_weights.next(),
        })
        .collect();
    Ok(Report {
        config: cfg.clone(),
        measured_here,
        runs,
        accuracy: accuracy_rows,
        verification,
        training,
        reach_accuracy: reach_accuracy_rows,
        unseen,
        networks,
    })
}

/// The unseen-world benchmark of [`reproduce`]: both networks of every world of
/// [`unseen_worlds`] (their training rows appended to `training`), then [`unseen_runs`].
fn unseen_benchmark(
    cfg: &ReproduceConfig,
    models: &ModelSource<'_>,
    train: &TrainConfig,
    reach_train: &TrainConfig,
    training: &mut Vec<TrainRow>,
    progress: &mut Progress<'_>,
) -> Result<Vec<UnseenRow>, String> {
    let worlds = unseen_worlds(cfg)?;
    if worlds.is_empty() {
        return Ok(Vec::new());
    }
    progress(&format!("unseen worlds: {} networks", worlds.len()), 0.96);
    let trained = crate::par::map(&worlds, |(_, s)| {
        let w = models(s, train)?;
        let wt = if cfg.reach {
            Some(models(s, reach_train)?)
        } else {
            None
        };
        Ok::<_, String>((w, wt))
    });
    let mut nets = Vec::with_capacity(worlds.len());
    for ((name, _), result) in worlds.iter().zip(trained) {
        let ((w, seconds, cached), wt) = result?;
        training.push(TrainRow::of(name, &w, seconds, cached));
        if let Some((wt, seconds, cached)) = &wt {
            training.push(TrainRow::of(name, wt, *seconds, *cached));
        }
        nets.push((w, wt.map(|t| t.0)));
    }
    progress("unseen worlds: runs", 0.98);
    let jobs: Vec<usize> = (0..worlds.len()).collect();
    let rows = crate::par::map(&jobs, |&i| {
        let (name, s) = &worlds[i];
        unseen_runs(name, s, &nets[i].0, nets[i].1.as_ref(), cfg)
    });
    Ok(rows.into_iter().flatten().collect())
}
