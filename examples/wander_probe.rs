//! Trains the paper's network (interactive preset) on seeded random worlds and prints every
//! NeuroHJR run (both switch rules, ρ 3 / 5 / 7 m) with its outcome and the grid optimum:
//! `cargo run --release --example wander_probe -- 1 2 3 4` (world seeds; `SEED` the training
//! seed, default 1; `TRACE=DIR` writes each run that does not reach as `DIR/<seed>-<rule>-<ρ>.csv`
//! with t, x, y, mode).

use neurohjr::Scenario;
use neurohjr::hjr::{self, Method, SolveSettings};
use neurohjr::pinn::{
    NeuroHjrController, NeuroHjrSettings, Preset, SwitchRule, TrainConfig, Trainer,
};
use neurohjr::scenario::Placement;
use neurohjr::sim::{Mode, RolloutConfig, rollout};

fn main() -> Result<(), String> {
    let seeds: Vec<u64> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let train_seed: u64 = std::env::var("SEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1);
    let trace = std::env::var("TRACE").ok();
    for seed in seeds {
        let s = Scenario::random(seed, 10, Placement::Corridor(7.0)).map_err(|e| e.to_string())?;
        let t =
            hjr::solve(&s, &SolveSettings::new(Method::Sweep, 181)).map_err(|e| e.to_string())?;
        let opt = t.interpolate(s.start);
        let mut cfg = TrainConfig::preset(Preset::Interactive);
        cfg.seed = train_seed;
        let mut tr = Trainer::new(&s, cfg, None).map_err(|e| e.to_string())?;
        tr.train(cfg.epochs, &mut |_| true);
        let w = tr.weights().map_err(|e| e.to_string())?;
        if std::env::var("FIELD").is_ok() {
            // The control head's alignment with the goal direction, cos(u, r̂), on a 5 m lattice
            // (top row: y = 40), with the value V beside it.
            for j in (0..=8).rev() {
                let mut line = String::new();
                for i in 0..=8 {
                    let p = [i as f64 * 5.0 + 1.0, j as f64 * 5.0 + 1.0];
                    let (u, v, _) = w.eval_with_grad(p);
                    let r = [s.goal[0] - p[0], s.goal[1] - p[1]];
                    let c = (u[0] * r[0] + u[1] * r[1])
                        / (u[0].hypot(u[1]) * r[0].hypot(r[1])).max(1e-9);
                    line += &format!("{c:6.2}/{v:5.2} ");
                }
                println!("{line}");
            }
        }
        for rule in SwitchRule::ALL {
            for rho in [3.0, 5.0, 7.0] {
                let settings = NeuroHjrSettings {
                    switch: rule,
                    ..NeuroHjrSettings::default()
                };
                let mut c = NeuroHjrController::new(w.clone(), settings, Default::default());
                let rc = RolloutConfig {
                    sensor_range: rho,
                    ..RolloutConfig::default()
                };
                let rec = rollout(&s, s.start, None, &mut c, &rc);
                let m = &rec.metrics;
                // Hand-overs between the straight line and the network.
                let switches = rec
                    .trace
                    .windows(2)
                    .filter(|w| (w[0].mode == Mode::Straight) != (w[1].mode == Mode::Straight))
                    .count();
                println!(
                    "world {seed} {} rho {rho}: reached {} reason {:?} time {:.1} s ({:.2} x opt {:.1}) length {:.1} m check {} switches {switches}",
                    rule.name(),
                    m.reached,
                    m.reason,
                    m.time_s,
                    m.time_s / opt,
                    opt,
                    m.path_length_m,
                    m.safety_check_steps
                );
                if let Some(dir) = &trace {
                    let mut out = String::from("t,x,y,mode\n");
                    for st in &rec.trace {
                        out +=
                            &format!("{:.1},{:.3},{:.3},{:?}\n", st.t, st.p[0], st.p[1], st.mode);
                    }
                    let path = format!("{dir}/{seed}-{}-{rho}.csv", rule.name());
                    std::fs::write(&path, out).map_err(|e| e.to_string())?;
                }
            }
        }
    }
    Ok(())
}
