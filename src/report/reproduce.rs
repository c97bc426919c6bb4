//! `reproduce`: the whole evaluation in one call, its settings and its report.

use super::latency::{CalibrationError, LatencyCalibration};
use super::montecarlo::METHODS;
use super::unseen::unseen_worlds;
use super::{
    AccuracyRow, LatencyMode, McMethod, ReachAccuracyRow, RunRow, UnseenRow, VerifyRow, accuracy,
    monte_carlo_run, reach_accuracy, unseen_runs, verify,
};
use crate::hjr::Method;
use crate::pinn::{PinnWeights, Preset, SwitchRule, TrainConfig, ValueKind};
use crate::scenario::{Scenario, ScenarioError};
use serde::{Deserialize, Serialize};

/// Settings of a reproduction. Defaults: the paper's protocol.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReproduceConfig {
    /// Monte Carlo runs per scenario and method. Default 50.
    pub runs: usize,
    /// Training preset of the networks. Default paper.
    pub preset: Preset,
    /// Latency model. Default modeled.
    pub latency: LatencyMode,
    /// Sensor range ρ of Tables I, II and the safety table, m. Default 5.
    #[serde(alias = "sensor_radius")]
    pub sensor_range: f64,
    /// Sensor ranges of Table III, m. Default 3, 5, 7.
    #[serde(alias = "ablation_radii")]
    pub ablation_ranges: Vec<f64>,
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
            sensor_range: 5.0,
            ablation_ranges: vec![3.0, 5.0, 7.0],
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

/// Why [`reproduce`] refused its settings or stopped; the settings are checked before any work.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ReproduceError {
    /// `runs` outside 1..=100 000.
    #[error("runs must be in 1..=100000, got {0}")]
    Runs(usize),
    /// The latency model's constants are out of range.
    #[error(transparent)]
    Calibration(#[from] CalibrationError),
    /// More than 100 random worlds in Table III.
    #[error("at most 100 random worlds in the ablation")]
    TooManyRandomWorlds,
    /// A world of the evaluation could not be built.
    #[error("{world}: {source}")]
    World {
        /// Which world (`random world 7`, `u-trap`).
        world: String,
        /// Why.
        source: ScenarioError,
    },
    /// The [`ModelSource`] failed (a cache that cannot be read or written, a refused training).
    #[error("{0}")]
    Model(String),
}

/// The evaluation's random world `seed`: 10 discs in the built-ins' 7 m corridor (Table III's
/// `random-<seed>` worlds and the unseen-world benchmark's).
pub(super) fn random_world(seed: u64) -> Result<Scenario, ReproduceError> {
    Scenario::random(seed, 10, crate::scenario::Placement::Corridor(7.0)).map_err(|source| {
        ReproduceError::World {
            world: format!("random world {seed}"),
            source,
        }
    })
}

/// Runs the whole evaluation.
pub fn reproduce(
    cfg: &ReproduceConfig,
    models: &ModelSource<'_>,
    progress: &mut Progress<'_>,
) -> Result<Report, ReproduceError> {
    if cfg.runs == 0 || cfg.runs > 100_000 {
        return Err(ReproduceError::Runs(cfg.runs));
    }
    cfg.calibration.validate()?;
    if cfg.ablation_random_seeds.len() > 100 {
        return Err(ReproduceError::TooManyRandomWorlds);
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
        .map(|name| {
            Scenario::builtin(name).map_err(|source| ReproduceError::World {
                world: name.clone(),
                source,
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    let builtins = names.len();
    for seed in &cfg.ablation_random_seeds {
        names.push(format!("random-{seed}"));
        scenarios.push(random_world(*seed)?);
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
        let (w, seconds, cached) = result.map_err(ReproduceError::Model)?;
        training.push(TrainRow::of(name, &w, seconds, cached));
        weights.push((name.to_string(), s, w));
    }
    let mut reach_weights: Vec<PinnWeights> = Vec::new();
    for (name, result) in names.iter().zip(reach_trained) {
        let (w, seconds, cached) = result.map_err(ReproduceError::Model)?;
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
            rho: cfg.sensor_range,
            switch: cfg.switch,
            methods: &METHODS,
        });
    }
    for (i, (name, s, w)) in weights.iter().chain(&extra).enumerate() {
        let builtin = i < weights.len();
        for rho in &cfg.ablation_ranges {
            if !builtin || (*rho - cfg.sensor_range).abs() > 1e-12 {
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
) -> Result<Vec<UnseenRow>, ReproduceError> {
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
        let ((w, seconds, cached), wt) = result.map_err(ReproduceError::Model)?;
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
