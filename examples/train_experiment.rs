//! Training experiments behind docs/method.md: train one network per named built-in with the
//! given settings, then drive it (sensor 5 m) and print the metrics.
//!
//! `[LR=3e-3] [GAIN=5] [SRC=1] [TRACE=1] cargo run --release --example train_experiment --
//!  EPOCHS BATCH WARMUP W_PDE W_OBSTACLE W_GOAL DT [scenario-1 ...]`
//! (`SRC=1`: the value-head control source; `TRACE=1`: the last steps of each run).
use neurohjr::pinn::*;
use neurohjr::scenario::Scenario;
use neurohjr::sim::*;
fn arg<T: std::str::FromStr>(k: usize, d: T) -> T {
    std::env::args()
        .nth(k)
        .and_then(|s| s.parse().ok())
        .unwrap_or(d)
}
fn main() {
    let mut cfg = TrainConfig::preset(Preset::Interactive);
    cfg.epochs = arg(1, 1500);
    cfg.batch = Some(arg(2, 512));
    cfg.value_warmup = arg(3, 500);
    cfg.weights.pde = arg(4, 10.0);
    cfg.weights.obstacle = arg(5, 1.0);
    cfg.weights.goal = arg(6, 1.0);
    cfg.dt = arg(7, 0.1);
    cfg.lr = std::env::var("LR")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1e-3);
    cfg.model.first_gain = std::env::var("GAIN")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1.0);
    let names: Vec<String> = std::env::args().skip(8).collect();
    let names = if names.is_empty() {
        vec!["scenario-1".to_string()]
    } else {
        names
    };
    for name in names {
        let s = Scenario::builtin(&name).unwrap();
        let mut t = Trainer::new(&s, cfg, None).unwrap();
        let c = web_time::Instant::now();
        t.train(500, &mut |r| {
            println!(
                "{name} {} {:.4} {:.4} {:.4} {:.4} {:.1}s",
                r.epoch,
                r.loss.pde,
                r.loss.value,
                r.loss.obstacle,
                r.loss.goal,
                c.elapsed().as_secs_f64()
            );
            true
        });
        let w = t.weights().unwrap();
        let mut st = NeuroHjrSettings::default();
        if std::env::var("SRC").is_ok() {
            st.source = ControlSource::Value;
        }
        let mut ctrl = NeuroHjrController::new(w, st, Default::default());
        for rho in [5.0] {
            let rec = rollout(
                &s,
                s.start,
                None,
                &mut ctrl,
                &RolloutConfig {
                    sensor_range: rho,
                    ..Default::default()
                },
            );
            let m = rec.metrics;
            let last = rec.trace.last().unwrap().p;
            if std::env::var("TRACE").is_ok() {
                for t in rec.trace.iter().rev().take(12) {
                    let (u, v, g) = ctrl.weights.eval_with_grad(t.p);
                    println!(
                        "   {:.1} {:?} {:?} V {v:.3} g {g:?} u {u:?}",
                        t.t, t.p, t.mode
                    );
                }
            }
            let (u, v, g) = ctrl.weights.eval_with_grad(last);
            println!(
                "  end {last:?} V {v:.3} vtrue {:.3} g {g:?} u {u:?}",
                v_true(last, &s, 10.0)
            );
            println!(
                "{name} rho {rho}: reached {} coll {} viol {} t {:.1} len {:.1} clear {:.3} {:?}",
                m.reached,
                m.collided,
                m.violated,
                m.time_s,
                m.path_length_m,
                m.min_clearance_m,
                m.reason
            );
        }
    }
}
