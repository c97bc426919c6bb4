//! Scratch: interactive-preset variants, judged by value accuracy, nominal runs and verification.
//! `cargo run --release --example value_fit -- EPOCHS BATCH GAIN LR LR_FINAL WARMUP [K W_PDE
//! W_OBSTACLE W_GOAL]` (the defaults are the interactive preset; LR_FINAL < LR: cosine decay).
use neurohjr::pinn::*;
use neurohjr::report::{ReproduceConfig, accuracy, verify};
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
    cfg.model.first_gain = arg(3, 5.0);
    let lr0: f64 = arg(4, 3e-3);
    let lr1: f64 = arg(5, 3e-3);
    cfg.value_warmup = arg(6, 500);
    let k: usize = arg(7, 300);
    cfg.weights.pde = arg(8, 30.0);
    cfg.weights.obstacle = arg(9, 10.0);
    cfg.weights.goal = arg(10, 0.1);
    for name in ["scenario-1", "scenario-2", "scenario-3"] {
        let s = Scenario::builtin(name).unwrap();
        let mut t = Trainer::new(&s, cfg, None).unwrap();
        let clock = web_time::Instant::now();
        while t.step(0).epoch < cfg.epochs {
            let e = t.step(0).epoch as f64 / cfg.epochs as f64;
            // Cosine from lr0 to lr1.
            t.set_lr(lr1 + 0.5 * (lr0 - lr1) * (1.0 + (std::f64::consts::PI * e).cos()));
            t.step(50);
        }
        let secs = clock.elapsed().as_secs_f64();
        let w = t.weights().unwrap();
        let a = accuracy(name, &s, &w, 91, 10.0);
        let mut c =
            NeuroHjrController::new(w.clone(), NeuroHjrSettings::default(), Default::default());
        let m = rollout(&s, s.start, None, &mut c, &RolloutConfig::default()).metrics;
        let rc = ReproduceConfig {
            verify_k: k,
            ..Default::default()
        };
        let v = verify(name, &s, &w, &rc, false);
        let vs = verify(name, &s, &w, &rc, true);
        println!(
            "{name} train {secs:.1}s mae {:.3} max {:.2} iou {:.3} | nominal reached {} viol {} t {:.1} clear {:.2} | verify network alone {}/{} viol, {} reached; with the check {} viol, {} reached",
            a.mae,
            a.max_error,
            a.safe_iou,
            m.reached,
            m.violated,
            m.time_s,
            m.min_clearance_m,
            v.violations,
            v.k,
            v.reached,
            vs.violations,
            vs.reached
        );
    }
}
