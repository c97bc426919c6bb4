//! Training and controller experiments behind `docs/method.md`: train networks with given
//! settings, drive them on the built-ins and print what happened.
//!
//! - `cargo run --release --example experiments -- train EPOCHS BATCH WARMUP W_PDE W_OBSTACLE
//!   W_GOAL DT [scenario-1 ...]` (env `LR`, `GAIN`): train, then one run at sensor 5 m.
//! - `cargo run --release --example experiments -- ctrl`: the interactive-preset networks
//!   (cached in /tmp/exp) at sensor 3 / 5 / 7 m.
//! - `cargo run --release --example experiments -- fit EPOCHS BATCH GAIN LR LR_FINAL WARMUP [K
//!   W_PDE W_OBSTACLE W_GOAL]` (the defaults are the interactive preset; LR_FINAL < LR: cosine
//!   decay): value accuracy, the nominal run with the network alone, and verification from K
//!   uniform safe starts with the safety check off and on.
//!
//! Controller settings from the environment in every mode: `SRC=1` (the value-head control
//! source), `BAND=b` (filter band), `NO_SAFETY_CHECK=1` (the network alone); `TRACE=1` prints the run.
use neurohjr::pinn::*;
use neurohjr::report::{ReproduceConfig, accuracy, verify};
use neurohjr::scenario::Scenario;
use neurohjr::sim::*;

const NAMES: [&str; 3] = ["scenario-1", "scenario-2", "scenario-3"];

fn arg<T: std::str::FromStr>(k: usize, d: T) -> T {
    std::env::args()
        .nth(k)
        .and_then(|s| s.parse().ok())
        .unwrap_or(d)
}

fn env<T: std::str::FromStr>(name: &str, d: T) -> T {
    std::env::var(name)
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(d)
}

fn settings() -> NeuroHjrSettings {
    let mut st = NeuroHjrSettings::default();
    if std::env::var("SRC").is_ok() {
        st.source = ControlSource::Value;
    }
    st.filter_band = env("BAND", st.filter_band);
    st.safety_check = std::env::var("NO_SAFETY_CHECK").is_err();
    st
}

/// One run from the start at sensor `rho`, printed (with the trace under `TRACE=1`).
fn drive(name: &str, s: &Scenario, w: &PinnWeights, rho: f64) -> Metrics {
    let mut ctrl = NeuroHjrController::new(w.clone(), settings(), Default::default());
    let rc = RolloutConfig {
        sensor_range: rho,
        ..Default::default()
    };
    let rec = rollout(s, s.start, None, &mut ctrl, &rc);
    if std::env::var("TRACE").is_ok() {
        for (i, t) in rec.trace.iter().enumerate() {
            if i % 10 == 0 || i + 10 > rec.trace.len() {
                let (u, v, g) = w.eval_with_grad(t.p);
                println!(
                    "   {:.1} [{:.2},{:.2}] {:?} V {v:.3} V_true {:.3} grad [{:.2},{:.2}] u [{:.2},{:.2}]",
                    t.t,
                    t.p[0],
                    t.p[1],
                    t.mode,
                    v_true(t.p, s, 10.0),
                    g[0],
                    g[1],
                    u[0],
                    u[1]
                );
            }
        }
    }
    println!("{name} rho {rho}: {} {:?}", rec.metrics, rec.metrics.reason);
    rec.metrics
}

fn train(s: &Scenario, cfg: TrainConfig, lr_final: f64) -> (PinnWeights, f64) {
    let mut t = Trainer::new(s, cfg, None).unwrap();
    let clock = web_time::Instant::now();
    while t.epoch < cfg.epochs {
        let e = t.epoch as f64 / cfg.epochs as f64;
        // Cosine from cfg.lr to lr_final (constant when they are equal).
        t.set_lr(lr_final + 0.5 * (cfg.lr - lr_final) * (1.0 + (std::f64::consts::PI * e).cos()));
        let r = t.step(50);
        if r.epoch.is_multiple_of(500) {
            let l = r.loss;
            println!(
                "  epoch {} pde {:.4} value {:.4} obstacle {:.4} goal {:.4}",
                r.epoch, l.pde, l.value, l.obstacle, l.goal
            );
        }
    }
    (t.weights().unwrap(), clock.elapsed().as_secs_f64())
}

fn main() {
    let mode = std::env::args().nth(1).unwrap_or_default();
    match mode.as_str() {
        "train" => {
            let mut cfg = TrainConfig::preset(Preset::Interactive);
            cfg.epochs = arg(2, 1500);
            cfg.batch = Some(arg(3, 512));
            cfg.value_warmup = arg(4, 500);
            cfg.weights.pde = arg(5, 10.0);
            cfg.weights.obstacle = arg(6, 1.0);
            cfg.weights.goal = arg(7, 1.0);
            cfg.dt = arg(8, 0.1);
            cfg.lr = env("LR", 1e-3);
            cfg.model.first_gain = env("GAIN", 1.0);
            let names: Vec<String> = std::env::args().skip(9).collect();
            for name in if names.is_empty() {
                vec!["scenario-1".to_string()]
            } else {
                names
            } {
                let s = Scenario::builtin(&name).unwrap();
                let (w, secs) = train(&s, cfg, cfg.lr);
                println!("{name}: trained in {secs:.1} s");
                drive(&name, &s, &w, 5.0);
            }
        }
        "ctrl" => {
            std::fs::create_dir_all("/tmp/exp").unwrap();
            for name in NAMES {
                let s = Scenario::builtin(name).unwrap();
                let path = format!("/tmp/exp/{name}.json");
                let w = match std::fs::read_to_string(&path) {
                    Ok(t) => PinnWeights::from_json(&t).unwrap(),
                    Err(_) => {
                        let cfg = TrainConfig::preset(Preset::Interactive);
                        let w = train(&s, cfg, cfg.lr).0;
                        std::fs::write(&path, w.to_json()).unwrap();
                        w
                    }
                };
                for rho in [3.0, 5.0, 7.0] {
                    drive(name, &s, &w, rho);
                }
            }
        }
        "fit" => {
            let mut cfg = TrainConfig::preset(Preset::Interactive);
            cfg.epochs = arg(2, 1500);
            cfg.batch = Some(arg(3, 512));
            cfg.model.first_gain = arg(4, 5.0);
            cfg.lr = arg(5, 3e-3);
            let lr_final = arg(6, cfg.lr);
            cfg.value_warmup = arg(7, 500);
            let k: usize = arg(8, 300);
            cfg.weights.pde = arg(9, 30.0);
            cfg.weights.obstacle = arg(10, 10.0);
            cfg.weights.goal = arg(11, 0.1);
            for name in NAMES {
                let s = Scenario::builtin(name).unwrap();
                let (w, secs) = train(&s, cfg, lr_final);
                let a = accuracy(name, &s, &w, 91, 10.0);
                println!(
                    "{name}: trained in {secs:.1} s, value MAE {:.3} max {:.2} IoU {:.3}",
                    a.mae, a.max_error, a.safe_iou
                );
                drive(name, &s, &w, 5.0);
                let rc = ReproduceConfig {
                    verify_k: k,
                    ..Default::default()
                };
                for safety_check in [false, true] {
                    let v = verify(name, &s, &w, &rc, safety_check);
                    println!(
                        "  verify (check {}): {} of {} violated, {} reached",
                        if safety_check { "on" } else { "off" },
                        v.violations,
                        v.k,
                        v.reached
                    );
                }
            }
        }
        _ => eprintln!("usage: experiments train|ctrl|fit ... (see the file's header)"),
    }
}
