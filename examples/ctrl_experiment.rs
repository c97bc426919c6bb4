//! Scratch: the NeuroHJR controller on the three built-ins (sensor 3/5/7 m) with interactive-preset
//! networks cached in /tmp/exp. `[SRC=1] [BAND=b] [TRACE=1] cargo run --release --example
//! ctrl_experiment` (`SRC=1`: the value-head control source; `TRACE=1`: scenario traces).
use neurohjr::pinn::*;
use neurohjr::scenario::Scenario;
use neurohjr::sim::*;
fn main() {
    let names = ["scenario-1", "scenario-2", "scenario-3"];
    for name in names {
        let s = Scenario::builtin(name).unwrap();
        let path = format!("/tmp/exp/{name}.json");
        let w = match std::fs::read_to_string(&path) {
            Ok(t) => PinnWeights::from_json(&t).unwrap(),
            Err(_) => {
                let cfg = TrainConfig::preset(Preset::Interactive);
                let mut t = Trainer::new(&s, cfg, None).unwrap();
                t.train(500, &mut |_| true);
                let w = t.weights().unwrap();
                std::fs::write(&path, w.to_json()).unwrap();
                w
            }
        };
        for rho in [3.0, 5.0, 7.0] {
            let mut st = NeuroHjrSettings::default();
            if std::env::var("SRC").is_ok() {
                st.source = ControlSource::Value;
            }
            if let Ok(b) = std::env::var("BAND") {
                st.filter_band = b.parse().unwrap();
            }
            let mut ctrl = NeuroHjrController::new(w.clone(), st, Default::default());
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
            if std::env::var("TRACE").is_ok() && rho == 5.0 {
                println!("obstacles {:?}", s.obstacles);
                let n = rec.trace.len();
                for (i, t) in rec.trace.iter().enumerate() {
                    if i % 20 == 0 && i < 1200 || i + 10 > n {
                        let (u, v, g) = ctrl.weights.eval_with_grad(t.p);
                        println!(
                            "   {:.1} [{:.2},{:.2}] {:?} V {v:.3} vt {:.3} g [{:.2},{:.2}] u [{:.2},{:.2}]",
                            t.t,
                            t.p[0],
                            t.p[1],
                            t.mode,
                            v_true(t.p, &s, 10.0),
                            g[0],
                            g[1],
                            u[0],
                            u[1]
                        );
                    }
                }
            }
            println!(
                "{name} rho {rho}: reached {} coll {} viol {} t {:.1} len {:.1} clear {:.3} end {:?} {:?}",
                m.reached,
                m.collided,
                m.violated,
                m.time_s,
                m.path_length_m,
                m.min_clearance_m,
                last,
                m.reason
            );
        }
    }
}
