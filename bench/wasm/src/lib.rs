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
    // Each step timed with the packed block (the build's default) and with gemm's kernels,
    // alternating run by run so the host's drift falls on both.
    for (name, batch) in [("pinn_epoch_13000", None), ("pinn_step_512", Some(512))] {
        let mut cfg = TrainConfig::preset(Preset::Paper);
        cfg.batch = batch;
        let Ok(mut t) = Trainer::new(&s, cfg, None) else {
            continue;
        };
        let mut ms = [Vec::new(), Vec::new()];
        t.step(1);
        for _ in 0..runs.max(1) {
            for (blocked, v) in [true, false].into_iter().zip(ms.iter_mut()) {
                neurohjr::pinn::kernel::set_blocked(blocked);
                let c = web_time::Instant::now();
                t.step(1);
                v.push(c.elapsed().as_secs_f64() * 1e3);
            }
        }
        neurohjr::pinn::kernel::set_blocked(true);
        for (suffix, mut v) in ["", "_gemm"].into_iter().zip(ms) {
            v.sort_by(f64::total_cmp);
            out.push(serde_json::json!({"bench": format!("{name}{suffix}"), "median_ms": v[v.len() / 2], "min_ms": v[0], "runs": v.len(), "target": "wasm32"}).to_string());
        }
    }
    if let Ok(w) =
        Trainer::new(&s, TrainConfig::preset(Preset::Interactive), None).and_then(|t| t.weights())
    {
        let (median, min) = time(2001, || {
            std::hint::black_box(w.eval([12.3, 17.8]));
        });
        out.push(serde_json::json!({"bench": "policy_query", "median_ms": median, "min_ms": min, "runs": 2001, "target": "wasm32"}).to_string());
    }
    out.extend(kernel_lines());
    out.join("\n")
}

/// Two lines on `pinn::kernel`: `kernel_check`, its wasm32 lanes against its scalar stand-in
/// (which `cargo test` checks against a triple loop) on the training step's shapes (the largest
/// relative difference), and `kernel_768x128x128`, the forward's product alone.
fn kernel_lines() -> [String; 2] {
    use neurohjr::pinn::kernel::{Packs, Strided, WasmLanes, matmul};
    let mut seed = 7u32;
    let mut next = move || {
        seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
        (seed >> 8) as f32 / (1u32 << 24) as f32 - 0.5
    };
    let mut worst = 0.0f32;
    let mut packs = Packs::default();
    for (m, n, k, ta, tb) in [
        (768, 128, 128, false, false),
        (128, 128, 768, true, false),
        (768, 128, 128, false, true),
        (37, 19, 11, false, false),
    ] {
        let a: Vec<f32> = (0..m * k).map(|_| next()).collect();
        let b: Vec<f32> = (0..k * n).map(|_| next()).collect();
        let sa = if ta { Strided::matrix(&a, k, m, true) } else { Strided::matrix(&a, m, k, false) };
        let sb = if tb { Strided::matrix(&b, n, k, true) } else { Strided::matrix(&b, k, n, false) };
        let (mut x, mut y) = (vec![0.0f32; m * n], vec![0.0f32; m * n]);
        matmul::<WasmLanes>(&mut packs, &mut x, (m, n, k), sa, sb);
        matmul::<[f32; 4]>(&mut packs, &mut y, (m, n, k), sa, sb);
        for (p, q) in x.iter().zip(&y) {
            worst = worst.max((p - q).abs() / (1.0 + q.abs()));
        }
    }
    // The forward's product alone (768 × 128 · 128 × 128), in GFLOP/s.
    let (m, n, k) = (768, 128, 128);
    let a: Vec<f32> = (0..m * k).map(|_| next()).collect();
    let b: Vec<f32> = (0..k * n).map(|_| next()).collect();
    let mut x = vec![0.0f32; m * n];
    let (median, min) = time(50, || {
        matmul::<WasmLanes>(&mut packs, &mut x, (m, n, k), Strided::matrix(&a, m, k, false), Strided::matrix(&b, k, n, false));
    });
    let gflops = 2.0 * (m * n * k) as f64 / (min * 1e6);
    [
        serde_json::json!({"bench": "kernel_check", "max_rel_diff": worst, "target": "wasm32"}).to_string(),
        serde_json::json!({"bench": "kernel_768x128x128", "median_ms": median, "min_ms": min, "gflops_at_min": gflops, "runs": 50, "target": "wasm32"}).to_string(),
    ]
}
