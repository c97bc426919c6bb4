//! Benchmarks behind `neurohjr bench`: each prints one JSON line with median and min wall time.

use crate::hjr::{self, Method, SolveSettings};
use crate::scenario::Scenario;
use web_time::Instant;

/// One benchmark: a name, how many timed runs, and the work.
pub struct Bench {
    /// Stable name (`solve_sweep_181`, …).
    pub name: String,
    /// Timed runs after one warm-up.
    pub runs: usize,
    /// The work to time.
    pub work: Box<dyn FnMut()>,
}

/// Times `b`: one warm-up, then `b.runs` runs; returns the JSON line.
pub fn time_bench(b: &mut Bench) -> String {
    (b.work)();
    let mut ms: Vec<f64> = (0..b.runs.max(1))
        .map(|_| {
            let c = Instant::now();
            (b.work)();
            c.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    ms.sort_by(f64::total_cmp);
    let median = if ms.len() % 2 == 1 {
        ms[ms.len() / 2]
    } else {
        0.5 * (ms[ms.len() / 2 - 1] + ms[ms.len() / 2])
    };
    serde_json::json!({
        "bench": b.name,
        "median_ms": median,
        "min_ms": ms[0],
        "runs": ms.len(),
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
            work: Box::new(move || {
                let v = hjr::solve(&s, &settings);
                std::hint::black_box(v.ok());
            }),
        });
    }
    out
}

/// Error of an unknown `--only` name.
#[derive(Debug, thiserror::Error)]
#[error("no benchmark named `{0}`")]
pub struct UnknownBench(pub String);

/// Runs all benchmarks (or only `only`), handing each JSON line to `emit`.
pub fn run(only: Option<&str>, emit: &mut dyn FnMut(String)) -> Result<(), UnknownBench> {
    let mut all = grid_benches();
    all.extend(extra_benches());
    let mut any = false;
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

/// Benchmarks of later layers (the PINN).
fn extra_benches() -> Vec<Bench> {
    Vec::new()
}
