//! The Monte Carlo: perturbed runs of each method on a world, as Tables I–III count them.

use super::ReproduceConfig;
use super::latency::latency;
use crate::dynamics::unsafe_distance;
use crate::pinn::{Engage, NeuroHjrSettings, PinnWeights, SwitchRule, network_controller};
use crate::scenario::{Point, Scenario};
use crate::sim::{
    Controller, HjrController, HjrControllerSettings, Metrics, RolloutConfig, rollout,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// One Monte Carlo run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunRow {
    /// Built-in scenario name.
    pub scenario: String,
    /// The method.
    pub method: McMethod,
    /// Run index (the same perturbation for both methods).
    pub run: usize,
    /// Sensor range ρ, m.
    #[serde(alias = "sensor_radius")]
    pub sensor_range: f64,
    /// NeuroHJR's switching rule (the configured one on the grid HJR's rows).
    #[serde(default)]
    pub switch: SwitchRule,
    /// The perturbed start.
    pub start: Point,
    /// Metrics.
    pub metrics: Metrics,
}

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

crate::names!(McMethod, "method", {
    NeuroHjr => "neurohjr",
    NeuroHjrAlone => "neurohjr-alone",
    Hjr => "hjr",
    NeuroHjrT => "neurohjr-t",
    NeuroHjrTAlone => "neurohjr-t-alone",
});

impl McMethod {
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
/// network's only when `w` is given, NeuroHJR-T's only when `wt` is). [`reproduce`] and the
/// app's Monte Carlo panel both run this, so the panel's figures for a built-in equal
/// `reproduce`'s under the same settings.
///
/// [`reproduce`]: super::reproduce()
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
            sensor_range: rho,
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
