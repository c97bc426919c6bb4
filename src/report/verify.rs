//! The statistical safety verdict: rollouts from uniform safe starts and the Clopper-Pearson
//! bound on their violation rate.

use super::{ReproduceConfig, clopper_pearson_upper, salt};
use crate::dynamics::unsafe_distance;
use crate::pinn::{Engage, NeuroHjrSettings, PinnWeights, ValueKind, network_controller};
use crate::scenario::{Point, Scenario};
use crate::sim::{Controller, Metrics, RolloutConfig, rollout};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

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
/// natively), sensor range `cfg.sensor_range`; each start with its run's metrics, in order.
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
            sensor_range: cfg.sensor_range,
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
