//! Benchmarks behind `neurohjr bench`: each prints one JSON line with median and min wall time.

use crate::hjr::{self, Method, SolveSettings};
use crate::scenario::Scenario;
use web_time::Instant;

#[cfg(not(target_arch = "wasm32"))]
pub mod scaling;

/// One benchmark: a name, how many timed runs, and the work.
pub struct Bench {
    /// Stable name (`solve_sweep_181`, …).
    pub name: String,
    /// Timed runs after one warm-up.
    pub runs: usize,
    /// Whether to run the work once untimed first. True but for long, self-contained work.
    pub warmup: bool,
    /// The work to time.
    pub work: Box<dyn FnMut()>,
}

/// The median of `v` (sorted in place; NaN for an empty slice).
fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    match n {
        0 => f64::NAN,
        _ if n % 2 == 1 => v[n / 2],
        _ => 0.5 * (v[n / 2 - 1] + v[n / 2]),
    }
}

/// Wall times in ms of `runs` (at least one) calls of `work`, after one untimed call when
/// `warmup`, sorted.
fn time_runs(runs: usize, warmup: bool, work: &mut dyn FnMut()) -> Vec<f64> {
    if warmup {
        work();
    }
    let mut ms: Vec<f64> = (0..runs.max(1))
        .map(|_| {
            let c = Instant::now();
            work();
            c.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    ms.sort_by(f64::total_cmp);
    ms
}

/// Times `b`: one warm-up, then `b.runs` runs; returns the JSON line (with the threads the
/// work could spread over, so that a one-core run is told apart).
pub fn time_bench(b: &mut Bench) -> String {
    let mut ms = time_runs(b.runs, b.warmup, &mut b.work);
    let median = median(&mut ms);
    serde_json::json!({
        "bench": b.name,
        "median_ms": median,
        "min_ms": ms[0],
        "runs": ms.len(),
        "threads": crate::par::threads(),
    })
    .to_string()
}

/// The grid-solver benchmarks on scenario-1.
pub fn grid_benches() -> Vec<Bench> {
    let s = Scenario::builtin("scenario-1").unwrap_or_default();
    let mut out = Vec::new();
    for (method, nodes, runs) in [
        (Method::Sweep, 91, 15),
        (Method::Sweep, 181, 9),
        (Method::Levelset, 91, 5),
        (Method::Levelset, 181, 3),
    ] {
        let s = s.clone();
        let settings = SolveSettings::new(method, nodes);
        out.push(Bench {
            name: format!("solve_{}_{nodes}", method.name()),
            runs,
            warmup: true,
            work: Box::new(move || {
                let v = hjr::solve(&s, &settings);
                std::hint::black_box(v.ok());
            }),
        });
    }
    out
}

/// Name of the calibration of `reproduce --latency modeled`.
pub const LATENCY_CALIBRATION: &str = "latency_calibration";

/// The modelled latency's constants measured `runs` times on this machine
/// ([`crate::report::LatencyCalibration::measure`] with an untrained network of the paper's
/// size): a JSON line with the usual fields (the time of one calibration) and the median of each
/// constant, `grid_s_per_unit` and `nn_s_per_eval`, which `reproduce --calibration FILE` reads.
pub fn latency_calibration(runs: usize) -> String {
    use crate::pinn::{Preset, TrainConfig, Trainer};
    use crate::report::LatencyCalibration;
    let s = Scenario::builtin("scenario-1").unwrap_or_default();
    let weights = Trainer::new(&s, TrainConfig::preset(Preset::Paper), None)
        .and_then(|t| t.weights())
        .ok();
    let Some(weights) = weights else {
        return serde_json::json!({"bench": LATENCY_CALIBRATION, "error": "no network"})
            .to_string();
    };
    let (mut ms, mut grid, mut nn) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..runs.max(1) {
        let c = Instant::now();
        let m = LatencyCalibration::measure(&weights);
        ms.push(c.elapsed().as_secs_f64() * 1e3);
        grid.push(m.grid_s_per_unit);
        nn.push(m.nn_s_per_eval);
    }
    let median_ms = median(&mut ms);
    serde_json::json!({
        "bench": LATENCY_CALIBRATION,
        "median_ms": median_ms,
        "min_ms": ms[0],
        "runs": ms.len(),
        "grid_s_per_unit": median(&mut grid),
        "nn_s_per_eval": median(&mut nn),
    })
    .to_string()
}

/// Error of an unknown `--only` name.
#[derive(Debug, thiserror::Error)]
#[error("no benchmark named `{0}`")]
pub struct UnknownBench(pub String);

/// Runs all benchmarks (or only `only`), handing each JSON line to `emit`.
pub fn run(only: Option<&str>, emit: &mut dyn FnMut(String)) -> Result<(), UnknownBench> {
    let mut all = grid_benches();
    if only.is_none_or(|o| !o.starts_with("solve_") && o != LATENCY_CALIBRATION) {
        all.extend(pinn_benches());
    }
    if only.is_none_or(|o| o.starts_with("reach_")) {
        all.extend(reach_benches());
    }
    let mut any = false;
    if only.is_none_or(|o| o == LATENCY_CALIBRATION) {
        any = true;
        emit(latency_calibration(9));
    }
    for b in all.iter_mut() {
        if only.is_some_and(|o| o != b.name) {
            continue;
        }
        any = true;
        emit(time_bench(b));
    }
    match (any, only) {
        (false, Some(o)) => Err(UnknownBench(o.to_string())),
        _ => Ok(()),
    }
}

/// The PINN benchmarks on scenario-1: one full-batch training step on the paper's 13 000 points
/// (forward with tangents, backward, Adam), one control query, and V on a 128 × 128 grid (the
/// batched evaluation behind the heatmap, `neurohjr value` and the reach refresh).
pub fn pinn_benches() -> Vec<Bench> {
    use crate::pinn::{Preset, TrainConfig, Trainer};
    use burn::tensor::Device;
    let s = Scenario::builtin("scenario-1").unwrap_or_default();
    let mut cfg = TrainConfig::preset(Preset::Paper);
    cfg.batch = None;
    let Ok(mut trainer) = Trainer::new(&s, cfg, None) else {
        return Vec::new();
    };
    let Ok(weights) = trainer.weights() else {
        return Vec::new();
    };
    let w2 = weights.clone();
    let device = Device::flex();
    let model = weights.to_model(&device);
    let n = 128;
    let grid: Vec<[f32; 2]> = (0..n * n)
        .map(|k| {
            let (i, j) = (k % n, k / n);
            [
                (i as f64 * s.world[0] / (n - 1) as f64) as f32,
                (j as f64 * s.world[1] / (n - 1) as f64) as f32,
            ]
        })
        .collect();
    vec![
        Bench {
            name: "pinn_epoch_13000".into(),
            runs: 5,
            warmup: true,
            work: Box::new(move || {
                std::hint::black_box(trainer.step(1));
            }),
        },
        Bench {
            name: "policy_query".into(),
            runs: 2001,
            warmup: true,
            work: Box::new(move || {
                std::hint::black_box(w2.eval([12.3, 17.8]));
            }),
        },
        Bench {
            name: "value_grid_128".into(),
            runs: 9,
            warmup: true,
            work: Box::new(move || {
                std::hint::black_box(model.values_at(&grid));
            }),
        },
    ]
}

/// NeuroHJR-T's benchmarks on scenario-1 with the `reach` preset: one Adam step (a mini-batch of
/// 1024, no tangents), one refresh of the Bellman targets (every point's candidate moves on a
/// frozen copy) and a whole training (`reach_train`, one untimed-warm-up-free run).
pub fn reach_benches() -> Vec<Bench> {
    use crate::pinn::{Preset, TrainConfig, Trainer};
    let s = Scenario::builtin("scenario-1").unwrap_or_default();
    let cfg = TrainConfig::preset(Preset::Reach);
    // Each trainer is built by its bench's untimed warm-up (so `--only` one builds one), and
    // taken past the first refresh, so that the step bench times steps only.
    let world = s.clone();
    let ready = move || {
        Trainer::new(&world, cfg, None).ok().map(|mut t| {
            t.step(1);
            t
        })
    };
    let ready_too = ready.clone();
    let mut stepper: Option<Trainer> = None;
    let mut refresher: Option<Trainer> = None;
    let points = cfg.sampling.n_collocation + cfg.sampling.n_boundary;
    vec![
        Bench {
            name: "reach_step_1024".into(),
            runs: 21,
            warmup: true,
            work: Box::new(move || match &mut stepper {
                Some(t) => {
                    std::hint::black_box(t.step(1));
                }
                None => stepper = ready(),
            }),
        },
        Bench {
            name: format!("reach_refresh_{points}"),
            runs: 5,
            warmup: true,
            work: Box::new(move || match &mut refresher {
                Some(t) => t.refresh_now(),
                None => refresher = ready_too(),
            }),
        },
        Bench {
            name: "reach_train".into(),
            runs: 1,
            warmup: false,
            work: Box::new(move || {
                if let Ok(mut t) = Trainer::new(&s, cfg, None) {
                    std::hint::black_box(t.train(100, &mut |_| true));
                }
            }),
        },
    ]
}
