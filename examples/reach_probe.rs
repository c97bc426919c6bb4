//! Trains a NeuroHJR-T network (`reach` preset) on one world and prints its accuracy against the
//! sweep solver and its routes alone: `cargo run --release --example reach_probe -- wall`.
//!
//! The world is a built-in (`scenario-1` …) or a hard world (`wall`, `u-trap`, `dense-30`,
//! `goal-cluster`) or `random-<seed>` (10 discs in the built-ins' corridor) or `crowded-<seed>-<n>`
//! (the scaling study's n discs anywhere) or a scenario file `NAME.json`. Environment overrides for experiments: `EPOCHS`, `LR`, `LREND` (0: constant),
//! `REFRESH`, `CHAIN`, `FLOOR`, `MARGIN`, `GAIN`, `BATCH`, `NC`, `NB`, `HIDDEN`, `SEED`, `LOOK` (lookahead s), `DIP` (dip
//! tolerance s); `START=x,y` moves the start; `SAVE=FILE` writes the weights, `LOAD=FILE` skips training; `MAP=1` prints the
//! mean signed error T_nn − T_sweep over 5 m blocks (top row: the top of the world); `STALL=1`
//! prints the route from the start (every 2 s) and T_nn / T_sweep on a 0.5 m lattice round
//! where it ended (top row: +2 m); `LEVEL` sets the level walk's tolerance, s (0: off), `HOLD=0` turns the hold across ridges off;
//! `VERIFY=k` rolls the network alone out from `reproduce`'s k uniform safe starts and prints how
//! many reach, stall or violate, and the starts that do not reach (`VERIFY_OUT=FILE`: every
//! start's outcome and time).

use neurohjr::Scenario;
use neurohjr::dynamics::unsafe_distance;
use neurohjr::hjr;
use neurohjr::pinn::{
    Engage, PinnWeights, Preset, ReachController, ReachControllerSettings, TrainConfig, Trainer,
};
use neurohjr::sim::{RolloutConfig, rollout};
use std::time::Instant;

fn env(k: &str) -> Option<f64> {
    std::env::var(k).ok().and_then(|v| v.parse::<f64>().ok())
}

fn main() -> Result<(), String> {
    let name = std::env::args().nth(1).unwrap_or_else(|| "wall".into());
    let s = match name
        .strip_prefix("random-")
        .and_then(|k| k.parse::<u64>().ok())
    {
        Some(seed) => Scenario::random(seed, 10, neurohjr::scenario::Placement::Corridor(7.0)),
        None if name.starts_with("crowded-") => {
            // crowded-SEED-N: the scaling study's worlds (`Placement::Crowded`).
            let mut parts = name["crowded-".len()..].split('-').map(str::parse::<u64>);
            match (parts.next(), parts.next()) {
                (Some(Ok(seed)), Some(Ok(n))) => {
                    Scenario::random(seed, n as usize, neurohjr::scenario::Placement::Crowded)
                }
                _ => return Err(format!("`{name}`: expected crowded-SEED-N")),
            }
        }
        None if name.ends_with(".json") => std::fs::read_to_string(&name)
            .map_err(|e| neurohjr::scenario::ScenarioError::Json(e.to_string()))
            .and_then(|t| Scenario::from_json(&t)),
        None => Scenario::builtin(&name).or_else(|_| Scenario::hard(&name)),
    }
    .map_err(|e| e.to_string())?;
    let mut s = s;
    if let Ok(v) = std::env::var("START") {
        let xy: Vec<f64> = v.split(',').filter_map(|t| t.trim().parse().ok()).collect();
        match xy[..] {
            [x, y] => s.start = [x, y],
            _ => return Err(format!("START=`{v}`: expected x,y")),
        }
    }
    let mut cfg = TrainConfig::preset(Preset::Reach);
    if let Some(v) = env("EPOCHS") {
        cfg.epochs = v as usize;
    }
    if let Some(v) = env("LR") {
        cfg.lr = v;
    }
    if let Some(v) = env("LREND") {
        cfg.lr_end = (v > 0.0).then_some(v);
    }
    if let Some(v) = env("REFRESH") {
        cfg.reach.refresh = v as usize;
    }
    if let Some(v) = env("FLOOR") {
        cfg.reach.floor = v;
    }
    if let Some(v) = env("CHAIN") {
        cfg.reach.chain = v as usize;
    }
    if let Some(v) = env("MARGIN") {
        cfg.reach.margin = v;
    }
    if let Some(v) = env("GAIN") {
        cfg.model.first_gain = v;
    }
    if let Some(v) = env("BATCH") {
        cfg.batch = Some(v as usize);
    }
    if let Some(v) = env("NC") {
        cfg.sampling.n_collocation = v as usize;
    }
    if let Some(v) = env("SEED") {
        cfg.seed = v as u64;
    }
    if let Some(v) = env("NB") {
        cfg.sampling.n_boundary = v as usize;
    }
    if let Some(v) = env("HIDDEN") {
        cfg.model.hidden = v as usize;
    }
    let clock = Instant::now();
    let w = match std::env::var("LOAD") {
        Ok(f) => PinnWeights::from_json(&std::fs::read_to_string(f).map_err(|e| e.to_string())?)
            .map_err(|e| e.to_string())?,
        Err(_) => {
            let mut t = Trainer::new(&s, cfg, None).map_err(|e| e.to_string())?;
            t.train(cfg.epochs.div_ceil(5).max(1), &mut |r| {
                eprintln!(
                    "epoch {} fit {:.3} s² mean T {:.2} s ({:.1} s)",
                    r.epoch,
                    r.loss.pde,
                    r.loss.value,
                    clock.elapsed().as_secs_f64()
                );
                true
            });
            t.weights().map_err(|e| e.to_string())?
        }
    };
    let train_s = clock.elapsed().as_secs_f64();
    if let Ok(f) = std::env::var("SAVE") {
        std::fs::write(f, w.to_json()).map_err(|e| e.to_string())?;
    }
    let acc = neurohjr::report::reach_accuracy(&name, &s, &w, 181);
    if env("MAP").is_some() {
        let grid = hjr::solve(&s, &hjr::SolveSettings::new(hjr::Method::Sweep, 181))
            .map_err(|e| e.to_string())?;
        let (tn, _) = w.field(&grid.grid);
        let rd = s.unsafe_radius();
        let blocks = (s.world[0].max(s.world[1]) / 5.0).ceil() as usize;
        for bj in (0..blocks).rev() {
            let mut line = String::new();
            for bi in 0..blocks {
                let (mut e, mut n) = (0.0, 0);
                for j in 0..grid.grid.ny {
                    for i in 0..grid.grid.nx {
                        let p = grid.grid.node(i, j);
                        let k = grid.grid.idx(i, j);
                        if (p[0] / 5.0) as usize == bi
                            && (p[1] / 5.0) as usize == bj
                            && unsafe_distance(p, &s.obstacles, rd) >= 0.5
                            && grid.values[k].is_finite()
                        {
                            e += tn[k] - grid.values[k];
                            n += 1;
                        }
                    }
                }
                line += &format!("{:>6.1}", if n > 0 { e / n as f64 } else { f64::NAN });
            }
            println!("{line}");
        }
    }
    if env("STALL").is_some() {
        use neurohjr::hjr::TimeField;
        let grid = hjr::solve(&s, &hjr::SolveSettings::new(hjr::Method::Sweep, 181))
            .map_err(|e| e.to_string())?;
        let st = ReachControllerSettings {
            safety_check: false,
            ..Default::default()
        };
        let mut c = ReachController::new(w.clone(), st, Default::default());
        let r = rollout(&s, s.start, None, &mut c, &RolloutConfig::default());
        let route: Vec<String> = r
            .trace
            .iter()
            .step_by(20)
            .map(|t| format!("({:.1}, {:.1})", t.p[0], t.p[1]))
            .collect();
        println!("route {}", route.join(" "));
        let p = r.trace.last().map_or(s.start, |t| t.p);
        println!(
            "end {p:?}: T_nn {:.2}, T_sweep {:.2}, grad T_nn {:?}",
            w.time(p),
            grid.interpolate(p),
            w.time_gradient(p)
        );
        for dj in (-4..=4).rev() {
            let row: Vec<String> = (-4..=4)
                .map(|di| {
                    let q = [p[0] + f64::from(di) * 0.5, p[1] + f64::from(dj) * 0.5];
                    format!("{:6.2}/{:6.2}", w.time(q), grid.interpolate(q))
                })
                .collect();
            println!("{}", row.join(" "));
        }
    }
    let settings = |engage| {
        let mut st = ReachControllerSettings {
            engage,
            safety_check: false,
            ..Default::default()
        };
        if let Some(v) = env("LOOK") {
            st.policy.lookahead = v;
        }
        if let Some(v) = env("DIP") {
            st.policy.dip_tolerance = v;
        }
        if let Some(v) = env("LEVEL") {
            st.policy.level_tolerance = v;
        }
        if let Some(v) = env("HOLD") {
            st.policy.ridge_hold = v != 0.0;
        }
        st
    };
    if let Some(k) = env("VERIFY") {
        let cfg = neurohjr::report::ReproduceConfig {
            verify_k: k as usize,
            ..Default::default()
        };
        let results = neurohjr::report::verify_runs(&name, &s, &cfg, || {
            Box::new(ReachController::new(
                w.clone(),
                settings(Engage::Start),
                Default::default(),
            ))
        });
        let reached = results.iter().filter(|r| r.1.reached).count();
        let violated = results.iter().filter(|r| r.1.violated).count();
        let mean_t: f64 = results
            .iter()
            .filter(|r| r.1.reached)
            .map(|r| r.1.time_s)
            .sum::<f64>()
            / reached.max(1) as f64;
        println!(
            "verify {name}: {} starts, reached {reached}, violated {violated}, mean time reached {mean_t:.3} s",
            results.len()
        );
        if let Ok(f) = std::env::var("VERIFY_OUT") {
            let lines: Vec<String> = results
                .iter()
                .map(|(p, m)| format!("{} {} {} {}", p[0], p[1], m.reached, m.time_s))
                .collect();
            std::fs::write(f, lines.join("\n") + "\n").map_err(|e| e.to_string())?;
        }
        for (p, m) in results.iter().filter(|r| !r.1.reached) {
            println!(
                "  not reached from ({:.2}, {:.2}): {:?} after {:.1} s",
                p[0], p[1], m.reason, m.time_s
            );
        }
    }
    let mut runs = String::new();
    for engage in [Engage::Start, Engage::Sensed] {
        let st = settings(engage);
        let mut c = ReachController::new(w.clone(), st, Default::default());
        let m = rollout(&s, s.start, None, &mut c, &RolloutConfig::default()).metrics;
        runs += &format!(
            " | alone, engaged {}: reached={} time={:.1} s ratio={:.3} violated={} min_clearance={:.3}",
            engage.name(),
            m.reached,
            m.time_s,
            m.time_s / acc.t_start_grid,
            m.violated,
            m.min_clearance_m
        );
    }
    println!(
        "{name}: train {train_s:.1} s | median {:.3} p95 {:.3} max {:.2} s | T(start) nn {:.2} sweep {:.2}{runs}",
        acc.median_error_s, acc.p95_error_s, acc.max_error_s, acc.t_start_nn, acc.t_start_grid
    );
    Ok(())
}
