//! `neurohjr bench --scaling --out DIR`: grid solve, training and query times against the grid
//! size and the obstacle count, and both methods' Monte Carlo on crowded random worlds (the
//! paper's claim that NeuroHJR scales with the number of obstacles), as `scaling.csv` and PNGs.

use super::median;
use crate::hjr::{self, Method, SolveSettings};
use crate::pinn::{Preset, TrainConfig, Trainer};
use crate::report::{McMethod, ReproduceConfig, mean_std, monte_carlo_run};
use crate::scenario::{Placement, Scenario};
use crate::sim::HjrControllerSettings;
use plotters::prelude::*;
use serde::Serialize;
use std::path::Path;

/// What the scaling run measures. Defaults: the full run (`--scaling`).
#[derive(Debug, Clone, PartialEq)]
pub struct ScalingConfig {
    /// Grid sizes (nodes per axis) of the solve-time sweep on scenario-1. Default 46, 91, 181, 361.
    pub nodes: Vec<usize>,
    /// Obstacle counts of the solve, training and query times (181 nodes). Default 0, 10, …, 50.
    pub obstacles: Vec<usize>,
    /// Obstacle counts of the Monte Carlo worlds. Default 10, 20, 30, 40, 50.
    pub mc_obstacles: Vec<usize>,
    /// Perturbed runs per method and world. Default 20.
    pub runs: usize,
    /// Training steps of each world's NeuroHJR network (the interactive preset); `None`: the
    /// preset's 1500.
    pub epochs: Option<usize>,
    /// Seed of the first world of each count (the first seed from here whose goal the grid
    /// reaches from the start is used). Default 100.
    pub seed: u64,
}

impl Default for ScalingConfig {
    fn default() -> Self {
        Self {
            nodes: vec![46, 91, 181, 361],
            obstacles: vec![0, 10, 20, 30, 40, 50],
            mc_obstacles: vec![10, 20, 30, 40, 50],
            runs: 20,
            epochs: None,
            seed: 100,
        }
    }
}

impl ScalingConfig {
    /// A run of a few seconds for the tests: two sizes, two counts, one run of 100 steps.
    pub fn quick() -> Self {
        Self {
            nodes: vec![46, 91],
            obstacles: vec![0, 10],
            mc_obstacles: vec![10],
            runs: 1,
            epochs: Some(100),
            seed: 100,
        }
    }
}

/// One measurement: a row of `scaling.csv` and a `neurohjr bench` JSON line.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ScalingRow {
    /// `solve`, `train_epoch`, `policy_query`, `replan` or `monte_carlo`.
    pub measurement: &'static str,
    /// `sweep`, `levelset`, `neurohjr` or `hjr`.
    pub method: String,
    /// Obstacles in the world.
    pub obstacles: usize,
    /// Grid nodes per axis (0 where no grid is involved).
    pub nodes: usize,
    /// Seed of the world (0: scenario-1).
    pub seed: u64,
    /// Median wall time of one, ms (timings; NaN for the Monte Carlo).
    pub median_ms: f64,
    /// Timed repetitions, or Monte Carlo runs.
    pub runs: usize,
    /// Share of the runs that reached the goal (Monte Carlo).
    pub reach_rate: Option<f64>,
    /// Mean travel time of the runs that reached, s (Monte Carlo).
    pub travel_time_s: Option<f64>,
    /// Mean replanning hold per run, s (Monte Carlo, modelled latency).
    pub hold_s: Option<f64>,
    /// Runs that entered a physical obstacle (Monte Carlo).
    pub collided_runs: Option<usize>,
    /// Runs that entered an unsafe disc (the safety margin or deeper; Monte Carlo).
    pub violated_runs: Option<usize>,
    /// The least clearance to an unsafe-disc edge over all runs, m (negative: that deep inside
    /// one; Monte Carlo).
    pub worst_clearance_m: Option<f64>,
    /// Why the runs that did not reach ended, `reason=count` joined by `;` (Monte Carlo).
    pub failures: Option<String>,
    /// The grid's minimum time from the nominal start, s (Monte Carlo).
    pub optimal_s: Option<f64>,
}

impl ScalingRow {
    fn timing(measurement: &'static str, method: &str, obstacles: usize, nodes: usize) -> Self {
        Self {
            measurement,
            method: method.to_string(),
            obstacles,
            nodes,
            seed: 0,
            median_ms: f64::NAN,
            runs: 0,
            reach_rate: None,
            travel_time_s: None,
            hold_s: None,
            collided_runs: None,
            violated_runs: None,
            worst_clearance_m: None,
            failures: None,
            optimal_s: None,
        }
    }

    /// The row as a `neurohjr bench` JSON line (`"bench": "scaling_<measurement>_<method>"`).
    pub fn json(&self) -> String {
        let mut v = serde_json::to_value(self).unwrap_or_default();
        if let Some(m) = v.as_object_mut() {
            m.insert(
                "bench".into(),
                format!("scaling_{}_{}", self.measurement, self.method).into(),
            );
        }
        v.to_string()
    }

    fn csv(&self) -> String {
        let opt = |v: Option<f64>| v.map_or(String::new(), |x| format!("{x}"));
        let ms = if self.median_ms.is_finite() {
            format!("{}", self.median_ms)
        } else {
            String::new()
        };
        format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            self.measurement,
            self.method,
            self.obstacles,
            self.nodes,
            self.seed,
            ms,
            self.runs,
            opt(self.reach_rate),
            opt(self.travel_time_s),
            opt(self.hold_s),
            self.collided_runs.map_or(String::new(), |u| u.to_string()),
            self.violated_runs.map_or(String::new(), |u| u.to_string()),
            opt(self.worst_clearance_m),
            self.failures.clone().unwrap_or_default(),
            opt(self.optimal_s),
        )
    }
}

/// The CSV header of [`ScalingRow`].
pub const CSV_HEADER: &str = "measurement,method,obstacles,nodes,seed,median_ms,runs,reach_rate,travel_time_s,hold_s,collided_runs,violated_runs,worst_clearance_m,failures,optimal_s";

/// Median ms of `runs` calls of `f` (after one untimed call when `warm`).
fn time_ms(runs: usize, warm: bool, mut f: impl FnMut()) -> f64 {
    median(&mut super::time_runs(runs, warm, &mut f))
}

/// A seeded world of `n` obstacles uniform over the world, overlaps allowed
/// ([`Placement::Crowded`]), none whose unsafe disc covers the start or the goal.
pub fn crowded_world(seed: u64, n: usize) -> Result<Scenario, String> {
    Scenario::random(seed, n, Placement::Crowded).map_err(|e| e.to_string())
}

/// A [`crowded_world`] whose goal the 181-node sweep reaches from the start: the first such seed
/// from `seed` (at most 200 tried), with its T(start).
fn solvable_world(n: usize, seed: u64) -> Option<(Scenario, u64, f64)> {
    (seed..seed + 200).find_map(|k| {
        let s = crowded_world(k, n).ok()?;
        let t = hjr::solve(&s, &SolveSettings::new(Method::Sweep, 181))
            .ok()?
            .interpolate(s.start);
        t.is_finite().then_some((s, k, t))
    })
}

/// Runs the measurements, handing each row's JSON line to `emit` as it is made, then writes
/// `DIR/scaling.csv` and the plots. Returns the rows.
pub fn run(
    cfg: &ScalingConfig,
    out: &Path,
    emit: &mut dyn FnMut(String),
) -> Result<Vec<ScalingRow>, String> {
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let mut rows = Vec::new();
    let mut push = |r: ScalingRow, rows: &mut Vec<ScalingRow>| {
        emit(r.json());
        rows.push(r);
    };
    let s1 = Scenario::builtin("scenario-1").map_err(|e| e.to_string())?;
    // Grid solves against the grid size.
    for &n in &cfg.nodes {
        for method in [Method::Sweep, Method::Levelset] {
            let reps = if method == Method::Levelset && n > 181 {
                1
            } else {
                3
            };
            let mut r = ScalingRow::timing("solve", method.name(), s1.obstacles.len(), n);
            r.median_ms = time_ms(reps, false, || {
                let _ = std::hint::black_box(hjr::solve(&s1, &SolveSettings::new(method, n)));
            });
            r.runs = reps;
            push(r, &mut rows);
        }
    }
    // Against the obstacle count ([`crowded_world`]s of one seed; solvable or not, the work is
    // the same).
    let replan = HjrControllerSettings::default();
    for &k in &cfg.obstacles {
        let s = crowded_world(cfg.seed, k)?;
        for method in [Method::Sweep, Method::Levelset] {
            let mut r = ScalingRow::timing("solve", method.name(), k, 181);
            r.seed = cfg.seed;
            r.runs = 3;
            r.median_ms = time_ms(3, false, || {
                let _ = std::hint::black_box(hjr::solve(&s, &SolveSettings::new(method, 181)));
            });
            push(r, &mut rows);
        }
        // One replan of the grid HJR controller (its own method and spacing, every obstacle
        // known).
        let nodes = crate::sim::replan_nodes(s.world, replan.spacing);
        let mut r = ScalingRow::timing("replan", "hjr", k, nodes);
        r.seed = cfg.seed;
        r.runs = 3;
        r.median_ms = time_ms(3, false, || {
            let _ = std::hint::black_box(hjr::solve(&s, &SolveSettings::new(replan.method, nodes)));
        });
        push(r, &mut rows);
        // One full-batch training epoch on the paper's 13 000 points, and one policy query.
        let mut t = Trainer::new(&s, TrainConfig::preset(Preset::Paper), None)
            .map_err(|e| e.to_string())?;
        let mut r = ScalingRow::timing("train_epoch", "neurohjr", k, 0);
        r.seed = cfg.seed;
        r.runs = 3;
        r.median_ms = time_ms(3, true, || {
            std::hint::black_box(t.step(1));
        });
        push(r, &mut rows);
        let w = t.weights().map_err(|e| e.to_string())?;
        let mut r = ScalingRow::timing("policy_query", "neurohjr", k, 0);
        r.seed = cfg.seed;
        r.runs = 2001;
        r.median_ms = time_ms(2001, true, || {
            std::hint::black_box(w.eval_with_grad([12.3, 17.8]));
        });
        push(r, &mut rows);
    }
    // Both methods on crowded random worlds: the Monte Carlo of `reproduce` (modelled latency).
    let mc = ReproduceConfig {
        runs: cfg.runs,
        ..ReproduceConfig::quick()
    };
    for &k in &cfg.mc_obstacles {
        let Some((s, seed, optimal)) = solvable_world(k, cfg.seed) else {
            continue;
        };
        let mut tc = TrainConfig::preset(Preset::Interactive);
        if let Some(e) = cfg.epochs {
            tc.epochs = e;
        }
        let mut t = Trainer::new(&s, tc, None).map_err(|e| e.to_string())?;
        t.train(100, &mut |_| true);
        let w = t.weights().map_err(|e| e.to_string())?;
        let name = format!("random-{k}-{seed}");
        let methods = [McMethod::NeuroHjr, McMethod::Hjr];
        let runs: Vec<_> = (0..cfg.runs)
            .flat_map(|run| {
                monte_carlo_run(
                    &name,
                    &s,
                    Some(&w),
                    None,
                    &mc,
                    mc.sensor_range,
                    mc.switch,
                    &methods,
                    run,
                )
            })
            .collect();
        for m in methods {
            let mine: Vec<_> = runs.iter().filter(|r| r.method == m).collect();
            let reached: Vec<f64> = mine
                .iter()
                .filter(|r| r.metrics.reached)
                .map(|r| r.metrics.time_s)
                .collect();
            let holds: Vec<f64> = mine.iter().map(|r| r.metrics.hold_s).collect();
            let mut r = ScalingRow::timing(
                "monte_carlo",
                if m == McMethod::Hjr {
                    "hjr"
                } else {
                    "neurohjr"
                },
                k,
                0,
            );
            r.seed = seed;
            r.runs = mine.len();
            r.reach_rate = Some(reached.len() as f64 / mine.len().max(1) as f64);
            r.travel_time_s = mean_std(&reached).map(|(m, _)| m);
            r.hold_s = mean_std(&holds).map(|(m, _)| m);
            r.collided_runs = Some(mine.iter().filter(|r| r.metrics.collided).count());
            r.violated_runs = Some(mine.iter().filter(|r| r.metrics.violated).count());
            r.worst_clearance_m = mine
                .iter()
                .map(|r| r.metrics.min_clearance_m)
                .filter(|c| c.is_finite())
                .reduce(f64::min);
            let mut why: Vec<(String, usize)> = Vec::new();
            for run in mine.iter().filter(|r| !r.metrics.reached) {
                let name = run.metrics.reason.map_or("none".to_string(), |x| {
                    serde_json::to_value(x)
                        .ok()
                        .and_then(|v| v.as_str().map(str::to_string))
                        .unwrap_or_default()
                });
                match why.iter_mut().find(|(n, _)| *n == name) {
                    Some((_, c)) => *c += 1,
                    None => why.push((name, 1)),
                }
            }
            r.failures = Some(
                why.iter()
                    .map(|(n, c)| format!("{n}={c}"))
                    .collect::<Vec<_>>()
                    .join(";"),
            );
            r.optimal_s = Some(optimal);
            push(r, &mut rows);
        }
    }
    let mut csv = String::from(CSV_HEADER);
    csv.push('\n');
    for r in &rows {
        csv.push_str(&r.csv());
        csv.push('\n');
    }
    let path = out.join("scaling.csv");
    std::fs::write(&path, csv).map_err(|e| format!("{}: {e}", path.display()))?;
    plots(&rows, out)?;
    Ok(rows)
}

/// The PNG files `run` writes.
pub const PLOTS: [&str; 4] = [
    "solve_vs_nodes.png",
    "solve_vs_obstacles.png",
    "network_vs_obstacles.png",
    "monte_carlo_vs_obstacles.png",
];

type Series = (String, Vec<(f64, f64)>);

fn series(
    rows: &[ScalingRow],
    pick: impl Fn(&ScalingRow) -> Option<(String, f64, f64)>,
) -> Vec<Series> {
    let mut out: Vec<Series> = Vec::new();
    for r in rows {
        let Some((name, x, y)) = pick(r) else {
            continue;
        };
        if !(x.is_finite() && y.is_finite()) {
            continue;
        }
        match out.iter_mut().find(|(n, _)| *n == name) {
            Some((_, pts)) => pts.push((x, y)),
            None => out.push((name, vec![(x, y)])),
        }
    }
    out
}

/// One line chart into `area`: points joined per series, y on a log axis when `log_y`.
fn chart(
    area: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    title: &str,
    x_desc: &str,
    y_desc: &str,
    log_y: bool,
    data: &[Series],
    legend_at: SeriesLabelPosition,
) -> Result<(), String> {
    let e = |e: DrawingAreaErrorKind<_>| e.to_string();
    let xs = data.iter().flat_map(|(_, p)| p.iter().map(|q| q.0));
    let ys = data.iter().flat_map(|(_, p)| p.iter().map(|q| q.1));
    let (x0, x1) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
        (a.min(x), b.max(x))
    });
    let (y0, y1) = ys.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), y| {
        (a.min(y), b.max(y))
    });
    if !(x0.is_finite() && y0.is_finite()) {
        return Ok(());
    }
    let pad = |a: f64, b: f64| if b > a { (b - a) * 0.05 } else { 1.0 };
    let (x0, x1) = (x0 - pad(x0, x1), x1 + pad(x0, x1));
    let colours = [BLUE, RED, RGBColor(0, 140, 0), RGBColor(200, 120, 0)];
    let mut builder = ChartBuilder::on(area);
    builder
        .caption(title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(64);
    macro_rules! draw {
        ($chart:expr) => {{
            let mut c = $chart;
            c.configure_mesh()
                .x_desc(x_desc)
                .y_desc(y_desc)
                .light_line_style(WHITE.mix(0.0))
                .draw()
                .map_err(e)?;
            for (k, (name, pts)) in data.iter().enumerate() {
                let col = colours[k % colours.len()];
                c.draw_series(LineSeries::new(pts.iter().copied(), col.stroke_width(2)))
                    .map_err(e)?
                    .label(name.as_str())
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 18, y)], col.stroke_width(2))
                    });
                c.draw_series(pts.iter().map(|&p| Circle::new(p, 3, col.filled())))
                    .map_err(e)?;
            }
            c.configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .position(legend_at.clone())
                .draw()
                .map_err(e)?;
        }};
    }
    if log_y {
        let (lo, hi) = (y0.max(1e-6) / 1.5, y1.max(1e-6) * 1.5);
        draw!(
            builder
                .build_cartesian_2d(x0..x1, (lo..hi).log_scale())
                .map_err(e)?
        );
    } else {
        let (lo, hi) = (y0.min(0.0), y1 + pad(y0, y1));
        draw!(builder.build_cartesian_2d(x0..x1, lo..hi).map_err(e)?);
    }
    Ok(())
}

/// The plots' name of a method.
fn label(method: &str) -> String {
    match method {
        "neurohjr" => "NeuroHJR (interactive, safety check)".into(),
        "hjr" => "grid HJR (replanning, modelled latency)".into(),
        o => o.into(),
    }
}

/// Writes the [`PLOTS`].
fn plots(rows: &[ScalingRow], out: &Path) -> Result<(), String> {
    crate::report::plots::font()?;
    let e = |e: DrawingAreaErrorKind<_>| e.to_string();
    let s1 = |r: &ScalingRow| r.measurement == "solve" && r.seed == 0;
    let s1_solve = series(rows, |r| {
        s1(r).then(|| (r.method.clone(), r.nodes as f64, r.median_ms))
    });
    let by_count = series(rows, |r| {
        (r.measurement == "solve" && r.seed != 0)
            .then(|| (r.method.clone(), r.obstacles as f64, r.median_ms))
    });
    let network = series(rows, |r| {
        let name = match r.measurement {
            "train_epoch" => "NeuroHJR training epoch (13000 points)".to_string(),
            "policy_query" => "NeuroHJR policy query (u, V, grad V)".to_string(),
            "replan" => format!("grid HJR replan ({} nodes)", r.nodes),
            _ => return None,
        };
        Some((name, r.obstacles as f64, r.median_ms))
    });
    for (name, title, x_desc, data) in [
        (
            PLOTS[0],
            "Grid solve time against grid size (scenario-1, 10 obstacles)",
            "nodes per axis",
            &s1_solve,
        ),
        (
            PLOTS[1],
            "Grid solve time against obstacles (181 nodes)",
            "obstacles",
            &by_count,
        ),
        (
            PLOTS[2],
            "Network and replanning cost against obstacles",
            "obstacles",
            &network,
        ),
    ] {
        let path = out.join(name);
        let root = BitMapBackend::new(&path, (900, 600)).into_drawing_area();
        root.fill(&WHITE).map_err(e)?;
        chart(
            &root,
            title,
            x_desc,
            "ms (log)",
            true,
            data,
            SeriesLabelPosition::UpperLeft,
        )?;
        root.present().map_err(e)?;
    }
    {
        let path = out.join(PLOTS[3]);
        let root = BitMapBackend::new(&path, (1500, 500)).into_drawing_area();
        root.fill(&WHITE).map_err(e)?;
        let panels = root.split_evenly((1, 3));
        let mc = |f: fn(&ScalingRow) -> Option<f64>| {
            series(rows, move |r| {
                (r.measurement == "monte_carlo")
                    .then(|| f(r).map(|y| (label(&r.method), r.obstacles as f64, y)))
                    .flatten()
            })
        };
        chart(
            &panels[0],
            "Reach rate (%)",
            "obstacles",
            "% of runs",
            false,
            &mc(|r| r.reach_rate.map(|v| 100.0 * v)),
            SeriesLabelPosition::MiddleLeft,
        )?;
        chart(
            &panels[1],
            "Travel time of the runs that reached (s)",
            "obstacles",
            "s",
            false,
            &mc(|r| r.travel_time_s),
            SeriesLabelPosition::LowerRight,
        )?;
        chart(
            &panels[2],
            "Replanning hold per run (s)",
            "obstacles",
            "s",
            false,
            &mc(|r| r.hold_s),
            SeriesLabelPosition::UpperLeft,
        )?;
        root.present().map_err(e)?;
    }
    Ok(())
}
