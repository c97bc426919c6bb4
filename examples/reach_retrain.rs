//! Live retraining of a NeuroHJR-T network after an edit, as the app's worker does it: trains
//! (or `LOAD`s) a `reach` network on a world, moves one obstacle onto the straight line from the
//! start to the goal, retrains from the weights for a budget and drives the result alone:
//! `cargo run --release --example reach_retrain -- scenario-1`.
//!
//! Environment: `LOAD=FILE` / `SAVE=FILE` (the network before the edit), `OBST` (the obstacle
//! moved, default 0), `ONTO=route` (onto the network's own route half-way, not the line), `BUDGETS` (comma-separated retrain steps, default `0,300`), `INTERVALS`
//! (comma-separated refresh intervals during the retrain, default the trainer's own rule),
//! `RULE=old` (no `Trainer::begin_retrain`: the schedule's end, refreshes as in training), `LR`
//! (a constant rate for the retrain), `CONTINUE=1` (without `LOAD`: the first budget continues
//! the training's own trainer and Adam state, as the worker does; later budgets start anew from
//! the weights), `RADIUS=r` (the edit sets the obstacle radius to r instead of moving a disc),
//! `SAVE_EDIT=PREFIX` (writes the edited world to `PREFIX.json` and each budget's
//! retrained weights to `PREFIX-<budget>.json`, for `reach_probe`'s `LOAD=` and `STALL=1`).

use neurohjr::Scenario;
use neurohjr::pinn::{
    PinnWeights, Preset, ReachController, ReachControllerSettings, TrainConfig, Trainer,
};
use neurohjr::sim::{RolloutConfig, rollout};
use std::time::Instant;

fn list(k: &str) -> Option<Vec<usize>> {
    std::env::var(k)
        .ok()
        .map(|v| v.split(',').filter_map(|x| x.trim().parse().ok()).collect())
}

fn main() -> Result<(), String> {
    let name = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "scenario-1".into());
    let s = Scenario::builtin(&name)
        .or_else(|_| Scenario::hard(&name))
        .map_err(|e| e.to_string())?;
    let cfg = TrainConfig::preset(Preset::Reach);
    let mut kept = None;
    let w = match std::env::var("LOAD") {
        Ok(f) => PinnWeights::from_json(&std::fs::read_to_string(f).map_err(|e| e.to_string())?)
            .map_err(|e| e.to_string())?,
        Err(_) => {
            let mut t = Trainer::new(&s, cfg, None).map_err(|e| e.to_string())?;
            t.train(cfg.epochs, &mut |_| true);
            let w = t.weights().map_err(|e| e.to_string())?;
            kept = Some(t);
            w
        }
    };
    if let Ok(f) = std::env::var("SAVE") {
        std::fs::write(f, w.to_json()).map_err(|e| e.to_string())?;
    }
    // The edit: obstacle k onto its projection on the start-goal line.
    let k: usize = std::env::var("OBST")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(0);
    let mut e = s.clone();
    let (a, b) = (s.start, s.goal);
    let o = *e.obstacles.get(k).ok_or("no such obstacle")?;
    if let Some(r) = std::env::var("RADIUS")
        .ok()
        .and_then(|v| v.parse::<f64>().ok())
    {
        // `RADIUS=r`: the edit is the obstacle radius (every disc), not a move.
        e.obstacle_radius = r;
    } else if std::env::var("ONTO").is_ok_and(|v| v == "route") {
        // Onto the network's own route, half-way along it.
        let st = ReachControllerSettings {
            safety_check: false,
            ..Default::default()
        };
        let mut ctl = ReachController::new(w.clone(), st, Default::default());
        let r = rollout(&s, s.start, None, &mut ctl, &RolloutConfig::default());
        e.obstacles[k] = r.trace.get(r.trace.len() / 2).map_or(o, |t| t.p);
    } else {
        let d = [b[0] - a[0], b[1] - a[1]];
        let f = ((o[0] - a[0]) * d[0] + (o[1] - a[1]) * d[1]) / (d[0] * d[0] + d[1] * d[1]);
        e.obstacles[k] = [a[0] + f * d[0], a[1] + f * d[1]];
    }
    e.validate().map_err(|e| e.to_string())?;
    println!(
        "edit: obstacle {k} {o:?} -> {:?}, radius {} -> {}",
        e.obstacles[k], s.obstacle_radius, e.obstacle_radius
    );
    let save_edit = std::env::var("SAVE_EDIT").ok();
    if let Some(prefix) = &save_edit {
        std::fs::write(format!("{prefix}.json"), e.to_json()).map_err(|e| e.to_string())?;
    }
    let budgets = list("BUDGETS").unwrap_or_else(|| vec![0, 300]);
    let intervals = list("INTERVALS").unwrap_or_else(|| vec![0]);
    for &budget in &budgets {
        for &interval in &intervals {
            if budget == 0 && interval != intervals[0] {
                continue;
            }
            let clock = Instant::now();
            let mut c = cfg;
            if interval > 0 {
                c.reach.refresh = interval;
            }
            if let Some(lr) = std::env::var("LR").ok().and_then(|v| v.parse::<f64>().ok()) {
                c.lr = lr;
                c.lr_end = None;
            }
            // `CONTINUE=1`: the trainer of the first training goes on (its Adam state too), as
            // the app's worker does; it serves one budget only.
            let mut t = match kept.take() {
                Some(mut t) if std::env::var("CONTINUE").is_ok() => {
                    t.set_scenario(&e);
                    t
                }
                _ => {
                    // A trainer on the world before the edit, told of the edit as the worker is.
                    let mut t = Trainer::new(&s, c, Some(&w)).map_err(|e| e.to_string())?;
                    t.set_scenario(&e);
                    t
                }
            };
            if std::env::var("RULE").is_ok_and(|v| v == "old") {
                t.step(budget);
            } else {
                t.begin_retrain(budget);
                t.step(budget);
            }
            let refreshes = t.refreshes;
            let nw = t.weights().map_err(|e| e.to_string())?;
            let train_s = clock.elapsed().as_secs_f64();
            if let Some(prefix) = &save_edit {
                std::fs::write(format!("{prefix}-{budget}.json"), nw.to_json())
                    .map_err(|e| e.to_string())?;
            }
            let acc = neurohjr::report::reach_accuracy(&name, &e, &nw, 181);
            let st = ReachControllerSettings {
                safety_check: false,
                ..Default::default()
            };
            let mut ctl = ReachController::new(nw, st, Default::default());
            let m = rollout(&e, e.start, None, &mut ctl, &RolloutConfig::default()).metrics;
            println!(
                "budget {budget} interval {interval} refreshes {refreshes}: {train_s:.1} s | median {:.2} s | reached={} time={:.1} s ratio={:.3} violated={} clearance={:.2}",
                acc.median_error_s,
                m.reached,
                m.time_s,
                m.time_s / acc.t_start_grid,
                m.violated,
                m.min_clearance_m
            );
        }
    }
    Ok(())
}
