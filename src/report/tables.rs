//! The report's tables as Markdown and CSV, with the paper's figures beside ours.

use super::{McMethod, Report, RunRow, mean_std};
use crate::pinn::SwitchRule;
use crate::sim::Reason;

/// The early endings the safety table counts, one column each (an unreachable goal is a grid
/// HJR verdict that the built-ins never give).
const SAFETY_EARLY: [Reason; 3] = [Reason::Stalled, Reason::Looping, Reason::NoProgress];

/// The paper's Table I (travel time, s): (NeuroHJR, conventional HJR) per scenario.
pub const PAPER_TIME: [(f64, f64); 3] = [(44.9, 59.3), (77.3, 105.4), (54.7, 70.8)];
/// The paper's Table II (path length, m).
pub const PAPER_LENGTH: [(f64, f64); 3] = [(57.24, 59.10), (100.48, 104.24), (68.89, 70.28)];
/// The paper's Table I reduction column (%), per scenario and its average, as the paper
/// prints them.
pub const PAPER_TIME_REDUCTION: ([f64; 3], f64) = ([24.3, 26.7, 22.8], 24.6);
/// The paper's Table II efficiency column (%), per scenario and its average, as printed.
pub const PAPER_LENGTH_EFFICIENCY: ([f64; 3], f64) = ([3.15, 3.61, 1.98], 2.91);
/// The paper's Table III (NeuroHJR on scenario 2 at sensor radius 3, 5, 7 m): (time s, length m).
pub const PAPER_SENSOR: [(f64, f64, f64); 3] =
    [(3.0, 80.6, 103.23), (5.0, 77.3, 100.48), (7.0, 72.2, 95.36)];

/// One table in both forms.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// File stem (`table1`, …).
    pub name: String,
    /// Title.
    pub title: String,
    /// Column names.
    pub header: Vec<String>,
    /// Rows of cells.
    pub rows: Vec<Vec<String>>,
}

impl Table {
    /// Markdown with a title line (a `|` inside a cell escaped, so the columns hold).
    pub fn markdown(&self) -> String {
        let row = |cells: &[String]| {
            let cells: Vec<String> = cells.iter().map(|c| c.replace('|', "\\|")).collect();
            format!("| {} |\n", cells.join(" | "))
        };
        let mut s = format!("### {}\n\n{}|", self.title, row(&self.header));
        for _ in &self.header {
            s.push_str("---|");
        }
        s.push('\n');
        for r in &self.rows {
            s.push_str(&row(r));
        }
        s
    }

    /// CSV (cells quoted where they hold a comma).
    pub fn csv(&self) -> String {
        let q = |c: &String| {
            if c.contains(',') || c.contains('"') {
                format!("\"{}\"", c.replace('"', "\"\""))
            } else {
                c.clone()
            }
        };
        let mut s = self.header.iter().map(q).collect::<Vec<_>>().join(",");
        s.push('\n');
        for r in &self.rows {
            s.push_str(&r.iter().map(q).collect::<Vec<_>>().join(","));
            s.push('\n');
        }
        s
    }
}

/// All tables of a report.
pub type Tables = Vec<Table>;

/// The runs of one scenario, method and sensor radius, NeuroHJR's with the configured
/// switching rule.
fn select<'a>(r: &'a Report, scen: &str, method: McMethod, rho: f64) -> Vec<&'a RunRow> {
    select_rule(r, scen, method, rho, r.config.switch)
}

/// [`select`] with NeuroHJR's switching rule `rule` (the grid HJR's rows have none).
fn select_rule<'a>(
    r: &'a Report,
    scen: &str,
    method: McMethod,
    rho: f64,
    rule: SwitchRule,
) -> Vec<&'a RunRow> {
    r.runs
        .iter()
        .filter(|x| {
            x.scenario == scen
                && x.method == method
                && (x.sensor_range - rho).abs() < 1e-9
                && (!method.is_network() || x.switch == rule)
        })
        .collect()
}

fn stat(rows: &[&RunRow], f: impl Fn(&RunRow) -> f64) -> Option<(f64, f64)> {
    let xs: Vec<f64> = rows
        .iter()
        .filter(|r| r.metrics.reached)
        .map(|r| f(r))
        .collect();
    mean_std(&xs)
}

fn pm(x: Option<(f64, f64)>, digits: usize) -> String {
    x.map_or("–".into(), |(m, s)| {
        format!("{m:.digits$} ± {s:.digits$}")
    })
}

fn pct(a: Option<(f64, f64)>, b: Option<(f64, f64)>) -> String {
    match (a, b) {
        (Some((nn, _)), Some((hj, _))) => {
            super::reduction_pct(nn, hj).map_or("–".into(), |p| format!("{p:.1}"))
        }
        _ => "–".into(),
    }
}

/// "reached/runs", and how the others ended when some did not: `48/50 (1 looping, 1 timeout)`.
fn reached(rows: &[&RunRow]) -> String {
    let done = rows.iter().filter(|r| r.metrics.reached).count();
    let mut cell = format!("{done}/{}", rows.len());
    let mut reasons = std::collections::BTreeMap::<&str, usize>::new();
    for r in rows.iter().filter_map(|r| r.metrics.reason) {
        *reasons.entry(r.name()).or_default() += 1;
    }
    if !reasons.is_empty() {
        let list: Vec<String> = reasons.iter().map(|(n, k)| format!("{k} {n}")).collect();
        cell += &format!(" ({})", list.join(", "));
    }
    cell
}

/// Builds Tables I–III, safety, accuracy, verification and training from a report.
pub fn tables(r: &Report) -> Tables {
    let rho = r.config.sensor_range;
    let names = crate::scenario::BUILTIN_NAMES;
    let mut out = Vec::new();
    for (name, title, f, paper, paper_pct, unit, digits) in [
        (
            "table1",
            "Table I: travel time (s), mean ± std over reached runs",
            (|m: &RunRow| m.metrics.time_s) as fn(&RunRow) -> f64,
            PAPER_TIME,
            PAPER_TIME_REDUCTION,
            "reduction %",
            1usize,
        ),
        (
            "table2",
            "Table II: path length (m), mean ± std over reached runs",
            |m: &RunRow| m.metrics.path_length_m,
            PAPER_LENGTH,
            PAPER_LENGTH_EFFICIENCY,
            "efficiency %",
            2,
        ),
    ] {
        let mut rows = Vec::new();
        let (mut nn_means, mut hj_means) = (Vec::new(), Vec::new());
        for (i, scen) in names.iter().enumerate() {
            let nn = select(r, scen, McMethod::NeuroHjr, rho);
            let hj = select(r, scen, McMethod::Hjr, rho);
            let nt = select(r, scen, McMethod::NeuroHjrTAlone, rho);
            let (a, b) = (stat(&nn, f), stat(&hj, f));
            if let Some((m, _)) = a {
                nn_means.push(m);
            }
            if let Some((m, _)) = b {
                hj_means.push(m);
            }
            rows.push(vec![
                format!("Scenario {}", i + 1),
                pm(a, digits),
                pm(b, digits),
                pct(a, b),
                reached(&nn),
                reached(&hj),
                format!("{:.digits$}", paper[i].0),
                format!("{:.digits$}", paper[i].1),
                format!("{}", paper_pct.0[i]),
                pm(stat(&nt, f), digits),
                reached(&nt),
            ]);
        }
        let avg = |v: &Vec<f64>| (v.len() == names.len()).then(|| mean_std(v)).flatten();
        rows.push(vec![
            "Average".into(),
            pm(avg(&nn_means), digits),
            pm(avg(&hj_means), digits),
            pct(avg(&nn_means), avg(&hj_means)),
            "".into(),
            "".into(),
            // The paper's average row gives only the percentage.
            "–".into(),
            "–".into(),
            format!("{}", paper_pct.1),
            "".into(),
            "".into(),
        ]);
        out.push(Table {
            name: name.into(),
            title: title.into(),
            header: vec![
                "scenario".into(),
                "NeuroHJR (ours)".into(),
                "conventional HJR (ours)".into(),
                format!("{unit} (ours)"),
                "NeuroHJR reached".into(),
                "HJR reached".into(),
                "NeuroHJR (paper)".into(),
                "HJR (paper)".into(),
                format!("{unit} (paper)"),
                "NeuroHJR-T alone (ours)".into(),
                "NeuroHJR-T alone reached".into(),
            ],
            rows,
        });
    }
    let abl = &r.config.ablation_scenario;
    let mut rows = Vec::new();
    // Table III covers every world of the runs (the built-ins and any random ones); the other
    // tables the built-ins only.
    let mut worlds: Vec<&str> = Vec::new();
    for x in &r.runs {
        if !worlds.contains(&x.scenario.as_str()) {
            worlds.push(&x.scenario);
        }
    }
    for &scen in &worlds {
        for rule in SwitchRule::ALL {
            for rho in &r.config.ablation_ranges {
                let nn = select_rule(r, scen, McMethod::NeuroHjr, *rho, rule);
                let hj = select(r, scen, McMethod::Hjr, *rho);
                let nt = select(r, scen, McMethod::NeuroHjrTAlone, *rho);
                if nn.is_empty() && hj.is_empty() {
                    continue;
                }
                let paper = PAPER_SENSOR
                    .iter()
                    .find(|p| (p.0 - rho).abs() < 1e-9 && scen == abl.as_str());
                rows.push(vec![
                    scen.to_string(),
                    rule.name().to_string(),
                    format!("{rho:.0}"),
                    pm(stat(&nn, |m| m.metrics.time_s), 1),
                    pm(stat(&nn, |m| m.metrics.path_length_m), 2),
                    reached(&nn),
                    pm(stat(&hj, |m| m.metrics.time_s), 1),
                    pm(stat(&hj, |m| m.metrics.path_length_m), 2),
                    reached(&hj),
                    paper.map_or("–".into(), |p| format!("{:.1}", p.1)),
                    paper.map_or("–".into(), |p| format!("{:.2}", p.2)),
                    pm(stat(&nt, |m| m.metrics.time_s), 1),
                    reached(&nt),
                ]);
            }
        }
    }
    out.push(Table {
        name: "table3".into(),
        title: format!(
            "Table III: sensor radius, NeuroHJR switching on the verge of an unsafe disc or upon \
             sensing one (the paper's figures are for {abl})"
        ),
        header: [
            "scenario",
            "switch",
            "sensor radius (m)",
            "NeuroHJR time s (ours)",
            "NeuroHJR length m (ours)",
            "NeuroHJR reached",
            "HJR time s (ours)",
            "HJR length m (ours)",
            "HJR reached",
            "NeuroHJR time s (paper)",
            "NeuroHJR length m (paper)",
            "NeuroHJR-T alone time s (ours)",
            "NeuroHJR-T alone reached",
        ]
        .map(String::from)
        .to_vec(),
        rows,
    });
    let mut rows = Vec::new();
    for scen in names {
        for method in super::METHODS {
            let x = select(r, scen, method, rho);
            let count = |f: fn(&RunRow) -> bool| x.iter().filter(|r| f(r)).count().to_string();
            let minc = x
                .iter()
                .map(|r| r.metrics.min_clearance_m)
                .fold(f64::INFINITY, f64::min);
            let compute = mean_std(&x.iter().map(|r| r.metrics.compute_s).collect::<Vec<_>>());
            let hold = mean_std(&x.iter().map(|r| r.metrics.hold_s).collect::<Vec<_>>());
            let checked = mean_std(
                &x.iter()
                    .map(|r| r.metrics.safety_check_steps as f64)
                    .collect::<Vec<_>>(),
            );
            let ended = |reason| {
                x.iter()
                    .filter(|r| r.metrics.reason == Some(reason))
                    .count()
                    .to_string()
            };
            let mut row = vec![
                scen.to_string(),
                method.name().to_string(),
                x.len().to_string(),
                count(|r| r.metrics.reached),
                count(|r| r.metrics.collided),
                count(|r| r.metrics.violated),
                ended(Reason::Timeout),
            ];
            row.extend(SAFETY_EARLY.map(ended));
            row.extend([
                count(|r| r.metrics.left_world),
                format!("{minc:.3}"),
                compute.map_or("–".into(), |(m, _)| format!("{m:.4}")),
                hold.map_or("–".into(), |(m, _)| format!("{m:.3}")),
                checked.map_or("–".into(), |(m, _)| format!("{m:.1}")),
            ]);
            rows.push(row);
        }
    }
    let mut header: Vec<String> = [
        "scenario",
        "method",
        "runs",
        "reached",
        "collisions",
        "unsafe-disc violations",
        "timeouts",
    ]
    .map(String::from)
    .to_vec();
    header.extend(SAFETY_EARLY.map(|r| r.name().to_string()));
    header.extend(
        [
            "left the world",
            "min clearance m",
            "mean compute s",
            "mean hold s",
            "mean safety-check steps",
        ]
        .map(String::from),
    );
    out.push(Table {
        name: "safety".into(),
        title: format!("Safety and compute at sensor radius {rho} m"),
        header,
        rows,
    });
    out.push(Table {
        name: "accuracy".into(),
        title: format!(
            "Value accuracy on the {}-node grid",
            r.config.accuracy_nodes
        ),
        header: [
            "scenario",
            "MAE of V_nn − V_true",
            "max error",
            "safe-set IoU",
            "control angle error (deg)",
        ]
        .map(String::from)
        .to_vec(),
        rows: r
            .accuracy
            .iter()
            .map(|a| {
                vec![
                    a.scenario.clone(),
                    format!("{:.3}", a.mae),
                    format!("{:.3}", a.max_error),
                    format!("{:.3}", a.safe_iou),
                    format!("{:.1}", a.control_angle_deg),
                ]
            })
            .collect(),
    });
    out.push(Table {
        name: "reach_accuracy".into(),
        title: format!(
            "NeuroHJR-T: learned T against the sweep solver's T on the {}-node grid, nodes at least \
             0.5 m from the unsafe discs",
            r.config.accuracy_nodes
        ),
        header: [
            "scenario",
            "nodes compared",
            "median |T_nn − T_sweep| s",
            "p95 s",
            "max s",
            "T_nn(start) s",
            "T_sweep(start) s",
        ]
        .map(String::from)
        .to_vec(),
        rows: r
            .reach_accuracy
            .iter()
            .map(|a| {
                vec![
                    a.scenario.clone(),
                    a.compared.to_string(),
                    format!("{:.3}", a.median_error_s),
                    format!("{:.3}", a.p95_error_s),
                    format!("{:.3}", a.max_error_s),
                    format!("{:.2}", a.t_start_nn),
                    format!("{:.2}", a.t_start_grid),
                ]
            })
            .collect(),
    });
    out.push(Table {
        name: "verification".into(),
        title: "Verification: the networks from uniform safe starts".into(),
        header: [
            "scenario",
            "network",
            "safety check",
            "K",
            "violations",
            "reached",
            "left the world",
            "violation rate",
            "upper bound (Clopper-Pearson)",
            "confidence",
        ]
        .map(String::from)
        .to_vec(),
        rows: r
            .verification
            .iter()
            .map(|v| {
                vec![
                    v.scenario.clone(),
                    match v.kind {
                        crate::pinn::ValueKind::Safety => "NeuroHJR".to_string(),
                        crate::pinn::ValueKind::Reach => "NeuroHJR-T".to_string(),
                    },
                    if v.safety_check {
                        format!("on ({} safety-check steps)", v.safety_check_steps)
                    } else {
                        "off (network alone)".to_string()
                    },
                    v.k.to_string(),
                    v.violations.to_string(),
                    v.reached.to_string(),
                    v.left_world.to_string(),
                    format!("{:.4}", v.violations as f64 / v.k.max(1) as f64),
                    format!("{:.4}", v.upper_bound),
                    format!("{}", 1.0 - v.beta),
                ]
            })
            .collect(),
    });
    if !r.unseen.is_empty() {
        out.push(super::unseen_table(&r.unseen));
    }
    out.push(Table {
        name: "training".into(),
        title: "Offline compute: training".into(),
        header: ["scenario", "network", "epochs", "seconds", "from cache"]
            .map(String::from)
            .to_vec(),
        rows: r
            .training
            .iter()
            .map(|t| {
                vec![
                    t.scenario.clone(),
                    t.kind.name().to_string(),
                    t.epochs.to_string(),
                    format!("{:.1}", t.seconds),
                    t.cached.to_string(),
                ]
            })
            .collect(),
    });
    out
}

/// Tables I and II's reduction: (HJR − NeuroHJR) / HJR in percent; `None` without a positive
/// HJR figure.
pub fn reduction_pct(neurohjr: f64, hjr: f64) -> Option<f64> {
    (hjr > 0.0).then(|| (hjr - neurohjr) / hjr * 100.0)
}
