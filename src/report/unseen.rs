//! The unseen-world benchmark: every method on seeded random worlds that nothing was tuned on,
//! and on the hard worlds, judged against the grid optimum of each.

use super::{McMethod, ReproduceConfig, ReproduceError, Table};
use crate::hjr::{self, Method, SolveSettings};
use crate::pinn::{PinnWeights, SwitchRule};
use crate::scenario::Scenario;
use crate::sim::{Metrics, Reason, RolloutConfig, rollout};
use serde::{Deserialize, Serialize};

/// The benchmark's worlds for `cfg`: `cfg.unseen` random worlds of 10 discs in the built-ins'
/// 7 m corridor, seeded `cfg.seed + 1`, `cfg.seed + 2`, … (named `random-<seed>`), then the
/// hard worlds ([`Scenario::HARD`]); none when `cfg.unseen` is 0.
pub fn unseen_worlds(cfg: &ReproduceConfig) -> Result<Vec<(String, Scenario)>, ReproduceError> {
    if cfg.unseen == 0 {
        return Ok(Vec::new());
    }
    let mut out = Vec::with_capacity(cfg.unseen + Scenario::HARD.len());
    for k in 0..cfg.unseen as u64 {
        let seed = cfg.seed.wrapping_add(1 + k);
        let s = super::reproduce::random_world(seed)?;
        out.push((format!("random-{seed}"), s));
    }
    for name in Scenario::HARD {
        out.push((
            name.to_string(),
            Scenario::hard(name).map_err(|source| ReproduceError::World {
                world: name.to_string(),
                source,
            })?,
        ));
    }
    Ok(out)
}

/// One run of the benchmark: a method from the world's own start, with exact sensing and no
/// latency (the time is motion time, comparable with the optimum).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UnseenRow {
    /// The world (`random-<seed>` or a hard world's name).
    pub world: String,
    /// The method.
    pub method: McMethod,
    /// NeuroHJR's switching rule (the configured rule for the other methods, which have none).
    pub switch: SwitchRule,
    /// Sensor range ρ, m.
    pub sensor_range: f64,
    /// The sweep solver's T(start) with every obstacle known, s (+∞ where unreachable).
    pub optimum_s: f64,
    /// The run.
    pub metrics: Metrics,
}

impl UnseenRow {
    /// Travel time over the optimum, for a run that reached.
    pub fn ratio(&self) -> Option<f64> {
        (self.metrics.reached && self.optimum_s > 0.0 && self.optimum_s.is_finite())
            .then(|| self.metrics.time_s / self.optimum_s)
    }

    /// Time at which a run that ended early (not at the goal, not at the time limit) ended,
    /// over the optimum.
    pub fn ended_ratio(&self) -> Option<f64> {
        let early = self
            .metrics
            .reason
            .is_some_and(|r| r != Reason::Timeout && r != Reason::Collided);
        (early && self.optimum_s > 0.0 && self.optimum_s.is_finite())
            .then(|| self.metrics.time_s / self.optimum_s)
    }
}

/// Every method on world `name`: the grid HJR at the configured sensor range, NeuroHJR (with its
/// safety check) by both switching rules at every radius of Table III, and NeuroHJR-T alone
/// (`wt`) at the configured range.
pub fn unseen_runs(
    name: &str,
    s: &Scenario,
    w: &PinnWeights,
    wt: Option<&PinnWeights>,
    cfg: &ReproduceConfig,
) -> Vec<UnseenRow> {
    let optimum_s = hjr::solve(s, &SolveSettings::new(Method::Sweep, cfg.accuracy_nodes))
        .map_or(f64::NAN, |g| g.interpolate(s.start));
    // (method, the rule, ρ): the grid HJR and NeuroHJR-T alone have no rule of their own.
    let mut plan = vec![(McMethod::Hjr, cfg.switch, cfg.sensor_range)];
    for rule in SwitchRule::ALL {
        for &rho in &cfg.ablation_ranges {
            plan.push((McMethod::NeuroHjr, rule, rho));
        }
    }
    plan.push((McMethod::NeuroHjrTAlone, cfg.switch, cfg.sensor_range));
    plan.into_iter()
        .filter_map(|(method, switch, rho)| {
            let net = if method.is_reach() { wt } else { Some(w) };
            let mut ctrl = super::method_controller(method, net, switch, cfg)?;
            let rc = RolloutConfig {
                sensor_range: rho,
                ..Default::default()
            };
            let rec = rollout(s, s.start, None, ctrl.as_mut(), &rc);
            Some(UnseenRow {
                world: name.to_string(),
                method,
                switch,
                sensor_range: rho,
                optimum_s,
                metrics: rec.metrics,
            })
        })
        .collect()
}

/// The value at quantile `q` of sorted `xs` (nearest rank), or `None` when empty.
fn quantile(xs: &[f64], q: f64) -> Option<f64> {
    (!xs.is_empty()).then(|| xs[((xs.len() - 1) as f64 * q).round() as usize])
}

/// The benchmark's table: per method, rule and sensor range, how the worlds' runs ended and
/// their time over the optimum.
pub fn unseen_table(rows: &[UnseenRow]) -> Table {
    let mut keys: Vec<(McMethod, Option<SwitchRule>, f64)> = Vec::new();
    for r in rows {
        let key = (
            r.method,
            r.method.is_network().then_some(r.switch),
            r.sensor_range,
        );
        if !keys.contains(&key) {
            keys.push(key);
        }
    }
    let fmt = |x: Option<f64>| x.map_or("–".to_string(), |v| format!("{v:.3}"));
    let out_rows = keys
        .iter()
        .map(|&(method, rule, rho)| {
            let x: Vec<&UnseenRow> = rows
                .iter()
                .filter(|r| {
                    r.method == method
                        && r.sensor_range == rho
                        && (rule.is_none() || Some(r.switch) == rule)
                })
                .collect();
            let count = |f: &dyn Fn(&UnseenRow) -> bool| x.iter().filter(|r| f(r)).count();
            let early = |reason| count(&|r: &UnseenRow| r.metrics.reason == Some(reason));
            let mut ratios: Vec<f64> = x.iter().filter_map(|r| r.ratio()).collect();
            ratios.sort_by(f64::total_cmp);
            let within = |k: f64| ratios.iter().filter(|&&q| q <= k).count().to_string();
            let ended = x
                .iter()
                .filter_map(|r| r.ended_ratio())
                .fold(None, |a: Option<f64>, q| Some(a.map_or(q, |a| a.max(q))));
            vec![
                method.name().to_string(),
                rule.map_or("–".into(), |r| r.name().to_string()),
                format!("{rho:.0}"),
                x.len().to_string(),
                count(&|r| r.metrics.reached).to_string(),
                within(1.10),
                within(1.25),
            ]
            .into_iter()
            .chain(Reason::EARLY.map(|e| early(e).to_string()))
            .chain([
                early(Reason::Timeout).to_string(),
                count(&|r| r.metrics.collided).to_string(),
                count(&|r| r.metrics.violated).to_string(),
                fmt(quantile(&ratios, 0.5)),
                fmt(quantile(&ratios, 0.95)),
                fmt(ratios.last().copied()),
                fmt(ended),
            ])
            .collect()
        })
        .collect();
    let mut worlds: Vec<&str> = rows.iter().map(|r| r.world.as_str()).collect();
    worlds.dedup();
    Table {
        name: "unseen".into(),
        title: format!(
            "Unseen worlds: each method once from the start of {} worlds ({}), exact sensing, \
             no latency; time over the sweep solver's optimum with every obstacle known",
            worlds.len(),
            worlds.join(", ")
        ),
        header: [
            "method",
            "switch",
            "sensor radius (m)",
            "worlds",
            "reached",
            "reached ≤ 1.10 × optimum",
            "reached ≤ 1.25 × optimum",
        ]
        .into_iter()
        .map(String::from)
        .chain(Reason::EARLY.map(|e| e.name().to_string()))
        .chain(
            [
                "timeouts",
                "collisions",
                "unsafe-disc violations",
                "time / optimum median",
                "p95",
                "worst",
                "ended early: latest / optimum",
            ]
            .map(String::from),
        )
        .collect(),
        rows: out_rows,
    }
}
