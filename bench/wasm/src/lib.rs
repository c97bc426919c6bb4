//! wasm32 exports that time the NeuroHJR training step and a policy query, for Node.js.

use neurohjr::pinn::{Preset, TrainConfig, Trainer};
use neurohjr::scenario::Scenario;
use wasm_bindgen::prelude::*;

fn time(runs: usize, mut f: impl FnMut()) -> (f64, f64) {
    f();
    let mut ms: Vec<f64> = (0..runs.max(1))
        .map(|_| {
            let c = web_time::Instant::now();
            f();
            c.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    ms.sort_by(f64::total_cmp);
    (ms[ms.len() / 2], ms[0])
}

/// One JSON line per benchmark, like `neurohjr bench --json`: the full-batch step on 13 000 points,
/// a mini-batch step of 512 and a policy query.
#[wasm_bindgen]
pub fn run_benches(runs: usize) -> String {
    let s = Scenario::builtin("scenario-1").unwrap_or_default();
    let mut out = Vec::new();
    for (name, batch) in [("pinn_epoch_13000", None), ("pinn_step_512", Some(512))] {
        let mut cfg = TrainConfig::preset(Preset::Paper);
        cfg.batch = batch;
        let Ok(mut t) = Trainer::new(&s, cfg, None) else {
            continue;
        };
        let (median, min) = time(runs, || {
            t.step(1);
        });
        out.push(serde_json::json!({"bench": name, "median_ms": median, "min_ms": min, "runs": runs, "target": "wasm32"}).to_string());
    }
    if let Ok(w) =
        Trainer::new(&s, TrainConfig::preset(Preset::Interactive), None).and_then(|t| t.weights())
    {
        let (median, min) = time(2001, || {
            std::hint::black_box(w.eval([12.3, 17.8]));
        });
        out.push(serde_json::json!({"bench": "policy_query", "median_ms": median, "min_ms": min, "runs": 2001, "target": "wasm32"}).to_string());
    }
    out.join("\n")
}
