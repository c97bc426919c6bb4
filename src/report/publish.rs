//! The results page, the performance page and the README's claim table, written from what
//! the measuring commands wrote (`reproduce`'s `report.json`, `bench --scaling`'s
//! `scaling.csv`, `bench`'s JSON lines), so that no figure in the docs is typed by hand.

use super::{McMethod, Report, RunRow, Table, mean_std, tables};
use crate::pinn::SwitchRule;
use std::collections::BTreeMap;

/// Why a page could not be written.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum PublishError {
    /// A CSV line with another number of cells than its header.
    #[error("scaling.csv line {line}: {found} cells where the header has {expected}")]
    Ragged {
        /// 1-based line number.
        line: usize,
        /// Cells found.
        found: usize,
        /// Cells of the header.
        expected: usize,
    },
    /// A file that has no marked block of that name.
    #[error("no `<!-- {0}:begin -->` … `<!-- {0}:end -->` block")]
    NoBlock(String),
    /// A report without the runs a page needs.
    #[error("the {0} report has no runs of the built-in scenarios")]
    NoRuns(&'static str),
}

/// The rows of `scaling.csv`, each a map from column name to cell.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Scaling {
    /// One map per measurement.
    pub rows: Vec<BTreeMap<String, String>>,
}

impl Scaling {
    /// Parses `scaling.csv` (no quoted cells: the failures column joins with `;`).
    pub fn parse(text: &str) -> Result<Self, PublishError> {
        let mut lines = text.lines().filter(|l| !l.trim().is_empty());
        let header: Vec<&str> = lines.next().map_or(Vec::new(), |h| h.split(',').collect());
        let mut rows = Vec::new();
        for (i, line) in lines.enumerate() {
            let cells: Vec<&str> = line.split(',').collect();
            if cells.len() != header.len() {
                return Err(PublishError::Ragged {
                    line: i + 2,
                    found: cells.len(),
                    expected: header.len(),
                });
            }
            rows.push(
                header
                    .iter()
                    .zip(cells)
                    .map(|(h, c)| (h.to_string(), c.to_string()))
                    .collect(),
            );
        }
        Ok(Self { rows })
    }

    /// The rows of one measurement and method, by obstacle count then grid size.
    fn select(&self, measurement: &str, method: &str) -> Vec<&BTreeMap<String, String>> {
        let mut v: Vec<_> = self
            .rows
            .iter()
            .filter(|r| {
                r.get("measurement").is_some_and(|m| m == measurement)
                    && r.get("method").is_some_and(|m| m == method)
            })
            .collect();
        v.sort_by_key(|r| (num(r, "obstacles") as i64, num(r, "nodes") as i64));
        v
    }
}

/// The cell `key` of a scaling row as a number (NaN when empty or missing).
fn num(r: &BTreeMap<String, String>, key: &str) -> f64 {
    r.get(key)
        .and_then(|c| c.parse::<f64>().ok())
        .unwrap_or(f64::NAN)
}

/// The machine that ran the commands.
#[derive(Debug, Clone, PartialEq)]
pub struct Machine {
    /// CPU model.
    pub cpu: String,
    /// Logical cores.
    pub cores: usize,
}

impl Machine {
    /// This machine: the CPU model from `/proc/cpuinfo` where there is one.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn here() -> Self {
        let cpu = std::fs::read_to_string("/proc/cpuinfo")
            .ok()
            .and_then(|t| {
                t.lines()
                    .find(|l| l.starts_with("model name"))
                    .and_then(|l| l.split(':').nth(1))
                    .map(|s| s.trim().to_string())
            })
            .unwrap_or_else(|| std::env::consts::ARCH.to_string());
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        Self { cpu, cores }
    }

    /// "CPU, N cores".
    pub fn describe(&self) -> String {
        format!("{}, {} logical cores", self.cpu, self.cores)
    }
}

/// One of the paper's claims, what the paper reports, what we measure, and the verdict the
/// measurement gives.
#[derive(Debug, Clone, PartialEq)]
pub struct Claim {
    /// The claim, in a few words.
    pub claim: String,
    /// The paper's figures, as it prints them.
    pub paper: String,
    /// Ours.
    pub ours: String,
    /// Holds, holds in part, or does not hold, and why in a few words.
    pub verdict: String,
}

/// The runs of `method` at sensor range `rho` on the built-ins (NeuroHJR's with the report's
/// switching rule, or `rule`).
fn runs_of(r: &Report, method: McMethod, rho: f64, rule: Option<SwitchRule>) -> Vec<&RunRow> {
    let rule = rule.unwrap_or(r.config.switch);
    r.runs
        .iter()
        .filter(|x| {
            crate::scenario::BUILTIN_NAMES.contains(&x.scenario.as_str())
                && x.method == method
                && (x.sensor_range - rho).abs() < 1e-9
                && (!method.is_network() || x.switch == rule)
        })
        .collect()
}

/// Mean of `f` over the runs of `rows` that reached.
fn reached_mean(rows: &[&RunRow], f: impl Fn(&RunRow) -> f64) -> Option<f64> {
    let xs: Vec<f64> = rows
        .iter()
        .filter(|r| r.metrics.reached)
        .map(|r| f(r))
        .collect();
    mean_std(&xs).map(|m| m.0)
}

/// The mean over the built-ins of (HJR − NeuroHJR) / HJR of `f`'s reached means, %, and
/// the scenarios it covers (those where both methods reached at least once).
fn mean_reduction(r: &Report, f: fn(&RunRow) -> f64) -> (Option<f64>, Vec<String>) {
    let rho = r.config.sensor_range;
    let mut pcts = Vec::new();
    let mut covered = Vec::new();
    for scen in crate::scenario::BUILTIN_NAMES {
        let pick = |m| {
            runs_of(r, m, rho, None)
                .into_iter()
                .filter(|x| x.scenario == scen)
                .collect::<Vec<_>>()
        };
        let (nn, hj) = (pick(McMethod::NeuroHjr), pick(McMethod::Hjr));
        if let (Some(a), Some(b)) = (reached_mean(&nn, f), reached_mean(&hj, f))
            && let Some(p) = super::reduction_pct(a, b)
        {
            pcts.push(p);
            covered.push(scen.to_string());
        }
    }
    (mean_std(&pcts).map(|m| m.0), covered)
}

/// "x % shorter" or "x % longer".
fn shorter(p: f64) -> String {
    if p >= 0.0 {
        format!("{p:.1} % shorter")
    } else {
        format!("{:.1} % longer", -p)
    }
}

/// Verdict of a reduction `ours` against the paper's `paper`, %.
fn reduction_verdict(ours: Option<f64>, paper: f64) -> String {
    match ours {
        None => "not measurable: NeuroHJR reached no built-in".into(),
        Some(o) if o >= 0.5 * paper => "holds".into(),
        Some(o) if o > 0.0 => format!(
            "holds in sign, not in size ({:.0} % of the paper's)",
            100.0 * o / paper
        ),
        Some(_) => "does not hold".into(),
    }
}

/// Counts over `rows`: (runs, reached, collided, violated).
fn counts(rows: &[&RunRow]) -> (usize, usize, usize, usize) {
    let c = |f: fn(&RunRow) -> bool| rows.iter().filter(|r| f(r)).count();
    (
        rows.len(),
        c(|r| r.metrics.reached),
        c(|r| r.metrics.collided),
        c(|r| r.metrics.violated),
    )
}

/// The paper's five claims against a paper-preset report, with the scaling study.
pub fn claims(paper: &Report, scaling: &Scaling) -> Result<Vec<Claim>, PublishError> {
    use super::tables::{PAPER_LENGTH_EFFICIENCY, PAPER_SENSOR, PAPER_TIME_REDUCTION};
    let rho = paper.config.sensor_range;
    let nn = runs_of(paper, McMethod::NeuroHjr, rho, None);
    let hj = runs_of(paper, McMethod::Hjr, rho, None);
    if nn.is_empty() || hj.is_empty() {
        return Err(PublishError::NoRuns("judged"));
    }
    let mut out = Vec::new();
    // 1. Safety.
    let (n, nr, nc, nv) = counts(&nn);
    let (h, hr, hc, hv) = counts(&hj);
    let verdict = if nc > 0 {
        "does not hold: collisions".to_string()
    } else if nr * h < hr * n {
        format!(
            "no collision, but NeuroHJR reaches the goal in fewer runs ({nr} of {n} against {hr} of {h})"
        )
    } else if nv > hv {
        "no collision; more unsafe-disc entries than the grid HJR".into()
    } else {
        "holds".into()
    };
    out.push(Claim {
        claim: "Safety comparable to the grid HJR".into(),
        paper: "no counts; trajectory figures that avoid the obstacles".into(),
        ours: format!(
            "NeuroHJR: collisions in {nc} of {n} runs, unsafe-disc entries in {nv}, reached \
             in {nr}; grid HJR: {hc}, {hv}, {hr} of {h}"
        ),
        verdict,
    });
    // 2.-3. Travel time and path length: the mean reduction against the paper's.
    let reduction_claim = |claim: &str, printed: &([f64; 3], f64), metric: fn(&RunRow) -> f64| {
        let (ours, covered) = mean_reduction(paper, metric);
        Claim {
            claim: claim.into(),
            paper: format!(
                "{} % shorter on average ({} %)",
                printed.1,
                printed.0.map(|p| p.to_string()).join(" / ")
            ),
            ours: ours.map_or("–".into(), |p| {
                format!("{} on average ({})", shorter(p), covered.join(", "))
            }),
            verdict: reduction_verdict(ours, printed.1),
        }
    };
    out.push(reduction_claim(
        "Shorter travel time than the grid HJR",
        &PAPER_TIME_REDUCTION,
        |r| r.metrics.time_s,
    ));
    out.push(reduction_claim(
        "Shorter paths than the grid HJR",
        &PAPER_LENGTH_EFFICIENCY,
        |r| r.metrics.path_length_m,
    ));
    // 4. Sensor radius, on the ablation scenario, both switching rules.
    let abl = paper.config.ablation_scenario.as_str();
    let times = |rule| {
        PAPER_SENSOR
            .iter()
            .map(|p| {
                let rows: Vec<&RunRow> = runs_of(paper, McMethod::NeuroHjr, p.0, Some(rule))
                    .into_iter()
                    .filter(|x| x.scenario == abl)
                    .collect();
                reached_mean(&rows, |r| r.metrics.time_s)
            })
            .collect::<Vec<_>>()
    };
    let fmt_times = |v: &[Option<f64>]| {
        v.iter()
            .map(|t| t.map_or("–".into(), |t| format!("{t:.1}")))
            .collect::<Vec<_>>()
            .join(" / ")
    };
    let (verge, sense) = (times(SwitchRule::Verge), times(SwitchRule::Sense));
    let trend = |v: &[Option<f64>]| -> &'static str {
        let t: Vec<f64> = v.iter().flatten().copied().collect();
        if t.len() < v.len() {
            "not reached at every range"
        } else if t.windows(2).all(|w| (w[0] - w[1]).abs() < 0.05) {
            "no effect"
        } else if t.windows(2).all(|w| w[1] < w[0]) {
            "decreases"
        } else {
            "does not decrease"
        }
    };
    let (tv, ts) = (trend(&verge), trend(&sense));
    out.push(Claim {
        claim: "A longer sensor range shortens the route".into(),
        paper: format!(
            "{} s at ρ 3 / 5 / 7 m ({abl})",
            PAPER_SENSOR.map(|p| p.1.to_string()).join(" / ")
        ),
        ours: format!(
            "{} s switching on the verge ({tv}), {} s upon sensing ({ts})",
            fmt_times(&verge),
            fmt_times(&sense)
        ),
        verdict: match (tv == "decreases", ts == "decreases") {
            (true, true) => "holds".into(),
            (false, true) => format!("holds upon sensing only (on the verge: {tv})"),
            (true, false) => format!("holds on the verge only (upon sensing: {ts})"),
            (false, false) => format!("does not hold: on the verge {tv}, upon sensing {ts}"),
        },
    });
    // 5. Scalability.
    let mc_nn = scaling.select("monte_carlo", "neurohjr");
    let mc_hj = scaling.select("monte_carlo", "hjr");
    let query = scaling.select("policy_query", "neurohjr");
    let span = |rows: &[&BTreeMap<String, String>], key: &str, digits: usize| match (
        rows.first(),
        rows.last(),
    ) {
        (Some(a), Some(b)) => format!("{:.digits$} → {:.digits$}", num(a, key), num(b, key)),
        _ => "–".into(),
    };
    let counts_of = |rows: &[&BTreeMap<String, String>]| match (rows.first(), rows.last()) {
        (Some(a), Some(b)) => format!("{:.0}–{:.0}", num(a, "obstacles"), num(b, "obstacles")),
        _ => "–".into(),
    };
    let competent = mc_nn
        .iter()
        .filter(|r| num(r, "reach_rate") >= 0.9)
        .map(|r| num(r, "obstacles"))
        .fold(f64::NAN, f64::max);
    let largest = mc_nn
        .iter()
        .map(|r| num(r, "obstacles"))
        .fold(f64::NAN, f64::max);
    let scaling_verdict = if mc_nn.is_empty() {
        "not measured".to_string()
    } else if competent >= largest {
        "holds".to_string()
    } else if competent.is_finite() {
        format!(
            "holds for the cost, not for the outcome: NeuroHJR reaches in ≥ 90 % of runs up to \
             {competent:.0} discs, not beyond"
        )
    } else {
        "holds for the cost, not for the outcome: NeuroHJR reaches in under 90 % of runs at \
         every count"
            .to_string()
    };
    out.push(Claim {
        claim: "Scales with the number of obstacles".into(),
        paper: "\"handles multiple obstacles efficiently, overcoming the scalability \
                limitations of classical HJR solvers\" (no figures)"
            .into(),
        ours: format!(
            "{} discs: grid HJR hold per run {} s; NeuroHJR policy query {} ms; NeuroHJR \
             reached {} of runs, grid HJR {}",
            counts_of(&mc_nn),
            span(&mc_hj, "hold_s", 2),
            span(&query, "median_ms", 3),
            span(&mc_nn, "reach_rate", 2),
            span(&mc_hj, "reach_rate", 2),
        ),
        verdict: scaling_verdict,
    });
    Ok(out)
}

/// The claims as a Markdown table: claim | paper | ours | verdict.
pub fn claims_table(claims: &[Claim]) -> String {
    let mut s = String::from("| claim | paper | ours | verdict |\n|---|---|---|---|\n");
    let esc = |t: &str| t.replace('|', "\\|");
    for c in claims {
        s.push_str(&format!(
            "| {} | {} | {} | {} |\n",
            esc(&c.claim),
            esc(&c.paper),
            esc(&c.ours),
            esc(&c.verdict)
        ));
    }
    s
}

/// The unseen-world benchmark at a glance: one row per method at `rho` (the grid HJR, NeuroHJR
/// by each rule, NeuroHJR-T alone), from [`super::unseen_table`].
pub fn methods_table(r: &Report, rho: f64) -> String {
    let t = super::unseen_table(&r.unseen);
    let col = |name: &str| t.header.iter().position(|h| h == name);
    let keep = [
        "method",
        "switch",
        "worlds",
        "reached",
        "reached ≤ 1.10 × optimum",
        "reached ≤ 1.25 × optimum",
        "collisions",
        "time / optimum median",
        "worst",
    ];
    let idx: Vec<usize> = keep.iter().filter_map(|k| col(k)).collect();
    let Some(rc) = col("sensor radius (m)") else {
        return String::new();
    };
    let rows: Vec<Vec<String>> = t
        .rows
        .iter()
        .filter(|row| row[rc] == format!("{rho:.0}"))
        .map(|row| idx.iter().map(|&i| row[i].clone()).collect())
        .collect();
    if rows.is_empty() {
        return String::new();
    }
    let mut s = format!("| {} |\n|", keep.join(" | "));
    for _ in keep {
        s.push_str("---|");
    }
    s.push('\n');
    for row in rows {
        s.push_str(&format!("| {} |\n", row.join(" | ")));
    }
    s
}

/// The README's results block: the claim table and the unseen worlds at a glance, each with a
/// sentence saying where its figures come from.
///
/// The claims are judged on `paper`, the paper preset's reproduction, where there is one, and
/// otherwise on `interactive`, which the block then names.
pub fn readme_block(
    paper: Option<&Report>,
    interactive: &Report,
    scaling: &Scaling,
) -> Result<String, PublishError> {
    let paper = paper.unwrap_or(interactive);
    let claims = claims(paper, scaling)?;
    let worlds = {
        let mut w: Vec<&str> = interactive
            .unseen
            .iter()
            .map(|u| u.world.as_str())
            .collect();
        w.dedup();
        w.len()
    };
    let mut s = format!(
        "The paper's five claims against `neurohjr reproduce` ({} Monte Carlo runs per \
         scenario and method, the {} preset, sensor range {} m) and `neurohjr bench \
         --scaling`:\n\n",
        paper.config.runs,
        paper.config.preset.name(),
        paper.config.sensor_range
    );
    s.push_str(&claims_table(&claims));
    let methods = methods_table(interactive, interactive.config.sensor_range);
    if !methods.is_empty() {
        s.push_str(&format!(
            "\nAll three methods once from the start of {worlds} worlds no setting was tuned on \
             ({} seeded random worlds and the four hard ones, each with its own networks, the \
             {} preset for NeuroHJR; time over the sweep solver's optimum with every obstacle \
             known):\n\n",
            interactive.config.unseen,
            interactive.config.preset.name()
        ));
        s.push_str(&methods);
    }
    Ok(s)
}

/// `text` with the block between `<!-- name:begin -->` and `<!-- name:end -->` replaced by
/// `content`.
pub fn replace_block(text: &str, name: &str, content: &str) -> Result<String, PublishError> {
    let (b, e) = (
        format!("<!-- {name}:begin -->"),
        format!("<!-- {name}:end -->"),
    );
    let start = text
        .find(&b)
        .ok_or_else(|| PublishError::NoBlock(name.into()))?;
    let end = text[start..]
        .find(&e)
        .map(|i| i + start)
        .ok_or_else(|| PublishError::NoBlock(name.into()))?;
    Ok(format!(
        "{}{b}\n{}{}",
        &text[..start],
        content.trim_end_matches('\n').to_string() + "\n",
        &text[end..]
    ))
}

/// What the results page is written from.
#[derive(Debug, Clone)]
pub struct ResultsInput<'a> {
    /// The paper preset's reproduction, where it was run; without it the claims are judged
    /// on the interactive preset and the page says so.
    pub paper: Option<&'a Report>,
    /// The interactive preset's reproduction (with NeuroHJR-T and the unseen worlds).
    pub interactive: &'a Report,
    /// The scaling study.
    pub scaling: &'a Scaling,
    /// The machine that ran them.
    pub machine: &'a Machine,
    /// Wall time of each command, s, where the script measured it: (paper, interactive,
    /// scaling).
    pub wall_s: [Option<f64>; 3],
    /// The figures, as (file name under `figures/`, caption), in page order.
    pub figures: Vec<(String, String)>,
}

/// "12 min 5 s", or "–".
fn minutes(s: Option<f64>) -> String {
    s.map_or("–".into(), |s| {
        let s = s.round() as u64;
        format!("{} min {} s", s / 60, s % 60)
    })
}

/// The report's tables that `names` lists, in that order, as Markdown.
fn tables_md(r: &Report, names: &[&str]) -> String {
    let all: Vec<Table> = tables(r);
    let mut s = String::new();
    for n in names {
        if let Some(t) = all.iter().find(|t| t.name == *n) {
            s.push_str(&t.markdown());
            s.push('\n');
        }
    }
    s
}

/// The scaling study's tables.
fn scaling_md(sc: &Scaling) -> String {
    let mut s = String::new();
    let ms = |rows: &[&BTreeMap<String, String>], obstacles: f64, nodes: Option<f64>| {
        rows.iter()
            .find(|r| {
                num(r, "obstacles") == obstacles && nodes.is_none_or(|n| num(r, "nodes") == n)
            })
            .map_or("–".into(), |r| fmt_sig(num(r, "median_ms")))
    };
    let sweep = sc.select("solve", "sweep");
    let level = sc.select("solve", "levelset");
    let replan = sc.select("replan", "hjr");
    let epoch = sc.select("train_epoch", "neurohjr");
    let query = sc.select("policy_query", "neurohjr");
    // Against the obstacle count, at the largest grid of the obstacle sweep.
    let mut counts: Vec<f64> = epoch.iter().map(|r| num(r, "obstacles")).collect();
    counts.dedup();
    let big = sweep
        .iter()
        .filter(|r| num(r, "seed") != 0.0)
        .map(|r| num(r, "nodes"))
        .fold(f64::NAN, f64::max);
    s.push_str(&format!(
        "### Compute against the number of obstacles (median ms)\n\n| obstacles | sweep solve \
         {big:.0} nodes | level-set solve {big:.0} nodes | grid HJR replan | NeuroHJR training \
         epoch | NeuroHJR policy query |\n|---|---|---|---|---|---|\n"
    ));
    let crowded = |rows: &[&BTreeMap<String, String>]| -> Vec<BTreeMap<String, String>> {
        rows.iter()
            .filter(|r| num(r, "seed") != 0.0)
            .map(|r| (*r).clone())
            .collect()
    };
    let (cs, cl) = (crowded(&sweep), crowded(&level));
    let (cs, cl): (Vec<_>, Vec<_>) = (cs.iter().collect(), cl.iter().collect());
    for c in &counts {
        s.push_str(&format!(
            "| {c:.0} | {} | {} | {} | {} | {} |\n",
            ms(&cs, *c, Some(big)),
            ms(&cl, *c, Some(big)),
            ms(&replan, *c, None),
            ms(&epoch, *c, None),
            ms(&query, *c, None),
        ));
    }
    // Against the grid size, on scenario-1 (seed 0).
    let sizes: Vec<f64> = sweep
        .iter()
        .filter(|r| num(r, "seed") == 0.0)
        .map(|r| num(r, "nodes"))
        .collect();
    if !sizes.is_empty() {
        s.push_str(
            "\n### Grid solve against the grid size, scenario-1 (median ms)\n\n| nodes per \
             axis | sweep | level set |\n|---|---|---|\n",
        );
        let on_s1 = |rows: &[&BTreeMap<String, String>], n: f64| {
            rows.iter()
                .find(|r| num(r, "seed") == 0.0 && num(r, "nodes") == n)
                .map_or("–".into(), |r| fmt_sig(num(r, "median_ms")))
        };
        for n in sizes {
            s.push_str(&format!(
                "| {n:.0} | {} | {} |\n",
                on_s1(&sweep, n),
                on_s1(&level, n)
            ));
        }
    }
    let nn = sc.select("monte_carlo", "neurohjr");
    let hj = sc.select("monte_carlo", "hjr");
    if !nn.is_empty() || !hj.is_empty() {
        s.push_str(
            "\n### Monte Carlo against the number of obstacles\n\n| obstacles | runs | grid \
             optimum s | NeuroHJR reached | NeuroHJR time s | NeuroHJR collisions / \
             violations | grid HJR reached | grid HJR time s | grid HJR hold s | grid HJR \
             collisions / violations | NeuroHJR failures |\n|---|---|---|---|---|---|---|---|\
             ---|---|---|\n",
        );
        for a in &nn {
            let c = num(a, "obstacles");
            let b = hj.iter().find(|r| num(r, "obstacles") == c);
            let cell = |r: Option<&&BTreeMap<String, String>>, k: &str, d: usize| {
                r.map_or("–".into(), |r| {
                    let v = num(r, k);
                    if v.is_finite() {
                        format!("{v:.d$}")
                    } else {
                        "–".into()
                    }
                })
            };
            let cv = |r: Option<&&BTreeMap<String, String>>| {
                format!(
                    "{} / {}",
                    cell(r, "collided_runs", 0),
                    cell(r, "violated_runs", 0)
                )
            };
            let failures = a
                .get("failures")
                .filter(|f| !f.is_empty())
                .map_or("–".to_string(), |f| f.replace(';', ", "));
            s.push_str(&format!(
                "| {c:.0} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {failures} |\n",
                cell(Some(a), "runs", 0),
                cell(Some(a), "optimal_s", 1),
                cell(Some(a), "reach_rate", 2),
                cell(Some(a), "travel_time_s", 1),
                cv(Some(a)),
                cell(b, "reach_rate", 2),
                cell(b, "travel_time_s", 1),
                cell(b, "hold_s", 2),
                cv(b),
            ));
        }
    }
    s
}

/// A timing with three significant figures.
fn fmt_sig(v: f64) -> String {
    if !v.is_finite() {
        return "–".into();
    }
    let digits = if v >= 100.0 {
        0
    } else if v >= 10.0 {
        1
    } else if v >= 1.0 {
        2
    } else {
        (2.0 - v.abs().log10().floor()).clamp(2.0, 6.0) as usize
    };
    format!("{v:.digits$}")
}

/// A preset's section of the results page: its heading, how its methods ran, then `names`'
/// tables.
fn preset_section(r: &Report, heading: &str, training: &str, names: &[&str]) -> String {
    let c = &r.config;
    let mut s = format!(
        "## {heading}\n\n{training}; the grid HJR replans with the {} solver; NeuroHJR-T \
         trained with the `reach` preset. {} runs per scenario and method, sensor range {} m, \
         NeuroHJR switching `{}` (Table III: both rules).\n\n",
        c.hjr_method.name(),
        c.runs,
        c.sensor_range,
        c.switch.name()
    );
    s.push_str(&tables_md(r, names));
    s
}

/// The results page: how it was made, the claim table, the figures, then every table of
/// both reproductions and the scaling study.
pub fn results_page(inp: &ResultsInput<'_>) -> Result<String, PublishError> {
    let judged = inp.paper.unwrap_or(inp.interactive);
    let claims = claims(judged, inp.scaling)?;
    let i = &inp.interactive.config;
    let mut s = String::new();
    s.push_str(
        "# Results\n\n<!-- Written by `bash scripts/results.sh` (`neurohjr publish`); edit the \
         generator in src/report/publish.rs, not this file. -->\n\n",
    );
    s.push_str(&format!(
        "Every figure on this page comes from the commands below, run on {} (`{}bash \
         scripts/results.sh` runs them all and writes this page). The paper's own figures are \
         quoted as it prints them, in columns marked *paper*.\n\n",
        inp.machine.describe(),
        if inp.paper.is_some() { "" } else { "PAPER=0 " }
    ));
    s.push_str("| command | what | wall time |\n|---|---|---|\n");
    if let Some(paper) = inp.paper {
        let p = &paper.config;
        s.push_str(&format!(
            "| `neurohjr reproduce --runs {} --verify {} --unseen 0` | the paper preset ({} \
             training epochs a network) | {} |\n",
            p.runs,
            p.verify_k,
            crate::pinn::TrainConfig::preset(p.preset).epochs,
            minutes(inp.wall_s[0]),
        ));
    }
    s.push_str(&format!(
        "| `neurohjr reproduce --preset interactive --runs {} --verify {} --unseen {}` | the \
         interactive preset, NeuroHJR-T and the unseen worlds | {} |\n| `neurohjr bench \
         --scaling` | compute and outcome against the obstacle count | {} |\n\n",
        i.runs,
        i.verify_k,
        i.unseen,
        minutes(inp.wall_s[1]),
        minutes(inp.wall_s[2]),
    ));
    if inp.paper.is_none() {
        s.push_str(
            "This page was written without the paper preset's reproduction (`neurohjr publish` \
             without `--paper`): the claims below are judged on the interactive preset's \
             networks, trained in seconds rather than the paper's 10 000 epochs, and the paper \
             preset's section is absent. `bash scripts/results.sh` runs both.\n\n",
        );
    }
    s.push_str(&format!(
        "{} the grid HJR's replans and NeuroHJR's network evaluations \
         as hold time with the modelled latency ({:.2e} s per grid node update, {:.2e} s per \
         network evaluation, the built-in calibration), so the tables are the same on any \
         machine except the wall-time column \"mean compute s\". Statistics cover the runs that \
         reached the goal; the \"reached\" cells say how many did and how the others ended \
         (`docs/method.md`, \"How a run ends\").\n\n",
        if inp.paper.is_some() {
            "Both reproductions charge"
        } else {
            "The reproduction charges"
        },
        judged.config.calibration.grid_s_per_unit,
        judged.config.calibration.nn_s_per_eval
    ));
    s.push_str(&format!(
        "## The paper's claims\n\nJudged on the {} preset's reproduction.\n\n",
        judged.config.preset.name()
    ));
    s.push_str(&claims_table(&claims));
    s.push_str(
        "\nThe verdicts are computed from the tables below (`report::publish::claims`): a \
         reduction \"holds\" at half the paper's size or more.\n\n",
    );
    s.push_str("## Figures\n\n");
    for (file, caption) in &inp.figures {
        s.push_str(&format!("![{caption}](figures/{file})\n\n*{caption}.*\n\n"));
    }
    const TABLES: [&str; 7] = [
        "table1",
        "table2",
        "table3",
        "safety",
        "accuracy",
        "reach_accuracy",
        "verification",
    ];
    if let Some(paper) = inp.paper {
        let mut names = TABLES.to_vec();
        names.push("training");
        s.push_str(&preset_section(
            paper,
            "Paper preset",
            "NeuroHJR trained with the paper's settings",
            &names,
        ));
    }
    s.push_str(&preset_section(
        inp.interactive,
        "Interactive preset",
        "The app's default training (minutes natively, the browser's budget)",
        &TABLES,
    ));
    s.push_str(
        "## Unseen worlds\n\nEach method once from the start of seeded random worlds that no \
         setting was tuned on, and the four hard worlds, each with its own networks (interactive \
         preset for NeuroHJR, `reach` for NeuroHJR-T). The optimum is the sweep solver's minimum \
         time with every obstacle known; the sensing methods know less, so even the grid HJR \
         is above it where a late-seen disc costs a detour.\n\n",
    );
    s.push_str(&tables_md(inp.interactive, &["unseen"]));
    s.push_str("## Scaling with the number of obstacles\n\n");
    s.push_str(&scaling_md(inp.scaling));
    Ok(s)
}

/// The performance page from `neurohjr bench`'s JSON lines: one row per benchmark with its
/// median, its fastest run and its ratio to `anchor`'s median in the same run; then, when
/// `wasm` holds `bash bench/wasm/run.sh`'s lines, the wasm32 steps against the native ones of
/// that same run ([`wasm_section`]).
pub fn performance_page(
    lines: &[serde_json::Value],
    wasm: &[serde_json::Value],
    machine: &Machine,
    anchor: &str,
) -> String {
    let median = |v: &serde_json::Value| v.get("median_ms").and_then(serde_json::Value::as_f64);
    let base = lines
        .iter()
        .find(|v| v.get("bench").and_then(|b| b.as_str()) == Some(anchor))
        .and_then(median);
    let mut s = String::from(
        "# Performance\n\n<!-- Written by `bash scripts/results.sh` (`neurohjr publish`) from \
         `neurohjr bench`; edit the generator in src/report/publish.rs, not this file. -->\n\n",
    );
    s.push_str(&format!(
        "One run of `neurohjr bench` on {}. Each benchmark runs once untimed, then several \
         times; the table gives the median and the fastest run, in ms, and the median over \
         the median of `{anchor}` in the same run, the figure to compare across machines. \
         The machine is shared, so the range between the fastest and the median is the \
         run's own noise.\n\n| benchmark | runs | median ms | fastest ms | median / \
         `{anchor}` |\n|---|---|---|---|---|\n",
        machine.describe()
    ));
    for v in lines {
        let Some(name) = v.get("bench").and_then(|b| b.as_str()) else {
            continue;
        };
        let runs = v
            .get("runs")
            .and_then(serde_json::Value::as_u64)
            .unwrap_or(0);
        let m = median(v).unwrap_or(f64::NAN);
        let min = v
            .get("min_ms")
            .and_then(serde_json::Value::as_f64)
            .unwrap_or(f64::NAN);
        let ratio = base.map_or("–".into(), |b| fmt_sig(m / b));
        s.push_str(&format!(
            "| `{name}` | {runs} | {} | {} | {ratio} |\n",
            fmt_sig(m),
            fmt_sig(min)
        ));
    }
    s.push_str("\nWhat each benchmark times is in `docs/cli.md` (\"bench\").\n");
    s.push_str(&wasm_section(wasm));
    s
}

/// The wasm32 section of the performance page from `bash bench/wasm/run.sh`'s lines: each
/// wasm32 step (`"target": "wasm32"`, one thread: wasm32 here has none) beside the native
/// step of the same name from the same run, on one thread where the run has that line (the
/// like-for-like figure) and on every core. Without wasm32 lines it says how to measure them.
pub fn wasm_section(lines: &[serde_json::Value]) -> String {
    let field = |v: &serde_json::Value, k: &str| v.get(k).and_then(serde_json::Value::as_f64);
    let name = |v: &serde_json::Value| v.get("bench").and_then(|b| b.as_str()).map(String::from);
    let is_wasm =
        |v: &serde_json::Value| v.get("target").and_then(|t| t.as_str()) == Some("wasm32");
    let native = |bench: &str, one_thread: bool| {
        lines
            .iter()
            .filter(|v| !is_wasm(v) && name(v).as_deref() == Some(bench))
            .find(|v| (field(v, "threads") == Some(1.0)) == one_thread)
            .and_then(|v| field(v, "median_ms"))
    };
    let rows: Vec<String> = lines
        .iter()
        .filter(|v| is_wasm(v))
        .filter_map(|v| Some((name(v)?, field(v, "median_ms")?, field(v, "min_ms"))))
        .map(|(bench, median, min)| {
            let base = bench.strip_suffix("_gemm").unwrap_or(&bench);
            let (one, all) = (native(base, true), native(base, false));
            let cell = |x: Option<f64>| x.map_or("–".into(), fmt_sig);
            let ratio = |x: Option<f64>| x.map_or("–".into(), |n| fmt_sig(median / n));
            format!(
                "| `{bench}` | {} | {} | {} | {} | {} | {} |\n",
                fmt_sig(median),
                cell(min),
                cell(one),
                ratio(one),
                cell(all),
                ratio(all),
            )
        })
        .collect();
    if rows.is_empty() {
        return "\nThe same steps compiled to wasm32 are timed under Node.js by `bash \
                bench/wasm/run.sh`; `neurohjr publish --wasm` adds its lines here.\n"
            .into();
    }
    let mut s = String::from(
        "\n## wasm32 under Node.js\n\n`bash bench/wasm/run.sh`: the training step and the \
         policy query compiled to wasm32 with simd128 (one thread: the browser's worker), \
         beside the native figures of the same steps from the same run. `_gemm` is the same \
         step with gemm's kernels in place of the 4 × 8 block (`src/pinn/kernel.rs`). \
         Medians in ms.\n\n| benchmark | wasm32 | wasm32 fastest | native, one thread | \
         wasm32 / native one thread | native, every core | wasm32 / native every core \
         |\n|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        s.push_str(&r);
    }
    s
}
