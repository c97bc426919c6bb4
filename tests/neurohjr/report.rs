//! The evaluation: statistics, and `reproduce --quick` end to end.

use neurohjr::report::*;

#[test]
fn clopper_pearson_matches_known_values() {
    // k = 0: 1 − β^(1/n).
    let u = clopper_pearson_upper(0, 1000, 1e-3);
    assert!((u - (1.0 - 1e-3f64.powf(1.0 / 1000.0))).abs() < 1e-12);
    assert!((u - 0.006884).abs() < 1e-5, "{u}");
    // k = 5 of 100 at 95 %: the exact one-sided upper bound, 0.10225 (Python, exact binomial
    // sums and bisection).
    let u = clopper_pearson_upper(5, 100, 0.05);
    assert!((u - 0.10225).abs() < 5e-5, "{u}");
    // The bound is where the binomial tail equals β.
    assert!((binomial_cdf(5, 100, u) - 0.05).abs() < 1e-6);
    assert_eq!(clopper_pearson_upper(10, 10, 0.01), 1.0);
    let (m, s) = mean_std(&[1.0, 2.0, 3.0]).unwrap();
    assert!((m - 2.0).abs() < 1e-12 && (s - 1.0).abs() < 1e-12);
    assert!(mean_std(&[]).is_none());
}

#[test]
fn perturbations_are_seeded_and_small() {
    let s = neurohjr::Scenario::builtin("scenario-1").unwrap();
    let cfg = ReproduceConfig::default();
    let (a, sa) = perturbation(&s, &cfg, 1, 3);
    let (b, sb) = perturbation(&s, &cfg, 1, 3);
    assert_eq!(a, b);
    assert_eq!(sa, sb);
    assert!((a[0] - 1.0).abs() <= 0.5 && (a[1] - 1.0).abs() <= 0.5);
    let (c, _) = perturbation(&s, &cfg, 1, 4);
    assert_ne!(a, c);
    for (o, p) in s.obstacles.iter().zip(&sa) {
        assert!(neurohjr::scenario::dist(*o, *p) < 0.5);
    }
}

fn parse_csv(text: &str) -> Vec<Vec<String>> {
    text.lines()
        .map(|l| {
            let mut cells = Vec::new();
            let (mut cur, mut quoted) = (String::new(), false);
            for ch in l.chars() {
                match ch {
                    '"' => quoted = !quoted,
                    ',' if !quoted => cells.push(std::mem::take(&mut cur)),
                    c => cur.push(c),
                }
            }
            cells.push(cur);
            cells
        })
        .collect()
}

/// The smoke run's training steps of both networks: the tables' structure and consistency do
/// not depend on how well the networks are trained (the criteria tests in `pinn` hold them to
/// their bounds), and the full `--quick` run is `cargo test -- --ignored`.
const SMOKE_EPOCHS: &str = "200";
/// The smoke run's Monte Carlo runs per scenario and method, and its verification rollouts.
const SMOKE_RUNS: usize = 1;
const SMOKE_VERIFY: usize = 10;

/// `neurohjr reproduce` at the smoke run's size into `dir`, with `extra` arguments; its stdout.
fn smoke_reproduce(dir: &std::path::Path, extra: &[&str]) -> Vec<u8> {
    let (runs, verify) = (SMOKE_RUNS.to_string(), SMOKE_VERIFY.to_string());
    let mut args: Vec<&dyn AsRef<std::ffi::OsStr>> = vec![
        &"reproduce",
        &"--quick",
        &"--epochs",
        &SMOKE_EPOCHS,
        &"--reach-epochs",
        &SMOKE_EPOCHS,
        &"--runs",
        &runs,
        &"--verify",
        &verify,
        &"--unseen",
        &"0",
        &"--out",
        &dir,
    ];
    for a in extra {
        args.push(a);
    }
    crate::neurohjr_ok(&args)
}

#[test]
fn reproduce_quick_writes_complete_consistent_tables() {
    let dir = std::env::temp_dir().join(format!("neurohjr-reproduce-{}", std::process::id()));
    let stdout = smoke_reproduce(&dir, &[]);
    check_quick_tables(&dir, &stdout, SMOKE_RUNS, SMOKE_VERIFY, None);
}

#[test]
fn reproduce_takes_cached_networks_and_a_calibration_file() {
    // A second run takes the networks from the cache, and the constants from a calibration file
    // (the bench's JSON lines, the latency_calibration one among them). NeuroHJR-T is left out
    // of both runs (its cache is the same code path).
    let dir = std::env::temp_dir().join(format!("neurohjr-reproduce-cache-{}", std::process::id()));
    smoke_reproduce(&dir, &["--no-reach"]);
    let cal = dir.join("calibration.jsonl");
    std::fs::write(
        &cal,
        "{\"bench\":\"solve_sweep_91\",\"median_ms\":1.0}\n\
         {\"bench\":\"latency_calibration\",\"grid_s_per_unit\":2e-7,\"nn_s_per_eval\":3e-5}\n",
    )
    .unwrap();
    let cal_arg = cal.display().to_string();
    smoke_reproduce(&dir, &["--no-reach", "--calibration", &cal_arg]);
    check_cached_run(&dir, &cal);
}

#[test]
#[ignore = "full size (the whole `reproduce --quick`): bash scripts/test.sh --long"]
fn reproduce_quick_at_full_size_writes_complete_consistent_tables() {
    let dir = std::env::temp_dir().join(format!("neurohjr-reproduce-full-{}", std::process::id()));
    let stdout = crate::neurohjr_ok(&[&"reproduce", &"--quick", &"--out", &dir]);
    let quick = ReproduceConfig::quick();
    check_quick_tables(
        &dir,
        &stdout,
        quick.runs,
        quick.verify_k,
        Some(quick.unseen),
    );
}

/// The tables of a `reproduce --quick` run of `runs` runs, `verify` verification rollouts and
/// (when `Some`) that many random unseen worlds in `dir`, whose Markdown is `stdout`: complete,
/// and consistent with the per-run records.
fn check_quick_tables(
    dir: &std::path::Path,
    stdout: &[u8],
    runs: usize,
    verify: usize,
    unseen: Option<usize>,
) {
    let md = String::from_utf8_lossy(stdout);
    for title in [
        "Table I",
        "Table II",
        "Table III",
        "Safety",
        "Value accuracy",
        "Verification",
    ] {
        assert!(md.contains(title), "missing {title}");
    }
    assert_eq!(md.contains("Unseen worlds"), unseen.is_some());
    let report: Report =
        serde_json::from_str(&std::fs::read_to_string(dir.join("report.json")).unwrap()).unwrap();
    // 3 scenarios × `runs` × 5 methods (NeuroHJR, the network alone, HJR, NeuroHJR-T with and
    // without the check), plus, for Table III on each scenario, 2 extra sensor radii × `runs` ×
    // (NeuroHJR, HJR, NeuroHJR-T alone) and NeuroHJR with the other switching rule at the 3
    // radii × `runs`.
    assert_eq!(
        report.runs.len(),
        3 * runs * 5 + 3 * (2 * runs * 3 + 3 * runs)
    );
    // NeuroHJR-T: a network, an accuracy row and two verification rows per built-in; both
    // networks on each unseen world (the random ones and the four hard worlds).
    use neurohjr::pinn::ValueKind;
    let worlds = unseen.map_or(0, |n| n + neurohjr::Scenario::HARD.len());
    assert_eq!(report.training.len(), 6 + 2 * worlds);
    assert_eq!(
        report
            .training
            .iter()
            .filter(|t| t.kind == ValueKind::Reach)
            .count(),
        3 + worlds
    );
    if unseen.is_some() {
        let t = parse_csv(&std::fs::read_to_string(dir.join("unseen.csv")).unwrap());
        check_unseen(&report.unseen, &t, worlds);
    }
    assert_eq!(report.reach_accuracy.len(), 3);
    for a in &report.reach_accuracy {
        assert!(a.compared > 1000, "{a:?}");
        assert!(
            a.median_error_s.is_finite() && a.t_start_grid.is_finite(),
            "{a:?}"
        );
        assert!(a.t_start_nn >= 0.0, "{a:?}");
    }
    assert_eq!(
        report
            .verification
            .iter()
            .filter(|v| v.kind == ValueKind::Reach)
            .count(),
        6
    );
    // Table III: every scenario, both rules, the three radii.
    let t3 = parse_csv(&std::fs::read_to_string(dir.join("table3.csv")).unwrap());
    assert_eq!(t3.len(), 1 + 3 * 2 * 3);
    for rule in ["verge", "sense"] {
        assert_eq!(t3.iter().filter(|r| r[1] == rule).count(), 9, "{rule}");
    }
    for r in &report.runs {
        let m = &r.metrics;
        assert!(m.time_s.is_finite() && m.path_length_m.is_finite() && m.compute_s.is_finite());
        assert!(!m.collided || m.violated, "a collision is a violation");
        assert_eq!(m.reached, m.reason.is_none());
    }
    // The safety table's counts agree with the per-run records.
    let safety = parse_csv(&std::fs::read_to_string(dir.join("safety.csv")).unwrap());
    assert_eq!(safety.len(), 1 + 3 * 5, "3 scenarios × 5 methods");
    for row in &safety[1..] {
        let runs: Vec<_> = report
            .runs
            .iter()
            .filter(|r| {
                r.scenario == row[0]
                    && r.method.name() == row[1]
                    && r.sensor_range == 5.0
                    && (!r.method.is_network() || r.switch == report.config.switch)
            })
            .collect();
        assert_eq!(row[2], runs.len().to_string());
        assert_eq!(
            row[3],
            runs.iter()
                .filter(|r| r.metrics.reached)
                .count()
                .to_string()
        );
        assert_eq!(
            row[4],
            runs.iter()
                .filter(|r| r.metrics.collided)
                .count()
                .to_string()
        );
        assert_eq!(
            row[5],
            runs.iter()
                .filter(|r| r.metrics.violated)
                .count()
                .to_string()
        );
        // Each early ending has its column, named as the reason, after the timeouts.
        for reason in [
            neurohjr::sim::Reason::Timeout,
            neurohjr::sim::Reason::Stalled,
            neurohjr::sim::Reason::Looping,
            neurohjr::sim::Reason::NoProgress,
        ] {
            let name = if reason == neurohjr::sim::Reason::Timeout {
                "timeouts"
            } else {
                reason.name()
            };
            assert_eq!(
                row[col(&safety[0], name)],
                runs.iter()
                    .filter(|r| r.metrics.reason == Some(reason))
                    .count()
                    .to_string(),
                "{name}"
            );
        }
        assert_eq!(
            row[col(&safety[0], "left the world")],
            runs.iter()
                .filter(|r| r.metrics.left_world)
                .count()
                .to_string()
        );
    }
    for name in [
        "table1",
        "table2",
        "table3",
        "accuracy",
        "reach_accuracy",
        "verification",
        "training",
    ] {
        let t = parse_csv(&std::fs::read_to_string(dir.join(format!("{name}.csv"))).unwrap());
        assert!(t.len() >= 4, "{name}: {} rows", t.len());
        assert!(t.iter().all(|r| r.len() == t[0].len()), "{name}: ragged");
    }
    // Numbers in the accuracy and verification tables parse and are finite.
    let acc = parse_csv(&std::fs::read_to_string(dir.join("accuracy.csv")).unwrap());
    for row in &acc[1..] {
        for c in &row[1..] {
            assert!(c.parse::<f64>().unwrap().is_finite(), "{c}");
        }
    }
    // Verification with the check off and on, per scenario and network (NeuroHJR, NeuroHJR-T);
    // the check never fires when off.
    assert_eq!(report.verification.len(), 2 * 3 * 2);
    for v in &report.verification {
        assert!(v.safety_check || v.safety_check_steps == 0);
        assert_eq!(v.k, verify);
        assert!(v.upper_bound >= v.violations as f64 / v.k as f64);
    }
    // The figures exist and are real PNG images (signature, IHDR size), not empty files.
    let mut pngs = vec!["sensor_radius.png".to_string()];
    for n in neurohjr::scenario::BUILTIN_NAMES {
        pngs.push(format!("trajectories_{n}.png"));
        pngs.push(format!("value_{n}.png"));
    }
    for f in pngs {
        let bytes = std::fs::read(dir.join(&f)).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{f}");
        let w = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
        let h = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
        assert!(w >= 600 && h >= 600, "{f}: {w}×{h}");
        assert!(bytes.len() > 20_000, "{f}: {} bytes", bytes.len());
    }
    // The modelled latency used the fixed calibration, not this machine's measurement.
    let default = LatencyCalibration::default();
    assert_eq!(report.config.calibration, default);
    assert!(report.measured_here.validate().is_ok());
}

/// The unseen-world benchmark's `runs` over `worlds` worlds and its table `t` (header first):
/// every method on every world, and counts that add up to the worlds and agree with the runs.
/// The index of the column named `name` in `header`.
fn col(header: &[String], name: &str) -> usize {
    header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column `{name}` in {header:?}"))
}

fn check_unseen(runs: &[neurohjr::report::UnseenRow], t: &[Vec<String>], worlds: usize) {
    // Per world: the grid HJR, NeuroHJR by 2 rules at 3 radii, NeuroHJR-T alone.
    assert_eq!(runs.len(), worlds * 8);
    assert!(runs.iter().all(|r| r.optimum_s > 30.0), "an optimum");
    assert_eq!(t.len(), 1 + 8, "a row per method, rule and radius");
    let n = |c: &str| c.parse::<usize>().unwrap();
    let h = &t[0];
    for row in &t[1..] {
        assert_eq!(n(&row[3]), worlds, "{row:?}");
        // Reached, or ended by one of the reasons (a collision ends a run).
        let ended: usize = [
            "reached",
            "stalled",
            "looping",
            "no progress",
            "unreachable",
            "timeouts",
            "collisions",
        ]
        .iter()
        .map(|c| n(&row[col(h, c)]))
        .sum();
        assert_eq!(ended, worlds, "{row:?}");
        assert!(
            n(&row[5]) <= n(&row[6]) && n(&row[6]) <= n(&row[4]),
            "{row:?}"
        );
        let reached = runs
            .iter()
            .filter(|r| r.method.name() == row[0] && format!("{:.0}", r.sensor_range) == row[2])
            .filter(|r| row[1] == "–" || r.switch.name() == row[1])
            .filter(|r| r.metrics.reached)
            .count();
        assert_eq!(n(&row[4]), reached, "{row:?}");
        for c in &row[col(h, "time / optimum median")..] {
            assert!(c == "–" || c.parse::<f64>().unwrap() > 0.5, "{row:?}");
        }
    }
}

#[test]
fn the_unseen_benchmark_runs_every_method_on_every_world_and_counts_each_ending() {
    // One random world and the four hard worlds with tiny untrained networks (only the
    // bookkeeping is tested): 8 runs a world, a table whose counts add up, trainings reported.
    let cfg = ReproduceConfig {
        accuracy_nodes: 61,
        unseen: 1,
        ..bookkeeping_config()
    };
    let models = untrained_model;
    let r = reproduce(&cfg, &models, &mut |_, _| {}).unwrap();
    let worlds = 1 + neurohjr::Scenario::HARD.len();
    assert_eq!(r.training.len(), 6 + 2 * worlds);
    let names: Vec<&str> = r.unseen.iter().map(|u| u.world.as_str()).collect();
    assert!(
        names.contains(&"random-2025") && names.contains(&"wall"),
        "{names:?}"
    );
    let t = tables(&r)
        .into_iter()
        .find(|t| t.name == "unseen")
        .expect("the unseen table");
    let mut rows = vec![t.header.clone()];
    rows.extend(t.rows.clone());
    check_unseen(&r.unseen, &rows, worlds);
    // Its runs are the worlds' own starts, exact sensing, no latency: the same twice.
    let again = reproduce(&cfg, &models, &mut |_, _| {}).unwrap();
    let motion = |r: &Report| {
        r.unseen
            .iter()
            .map(|u| (u.metrics.steps, u.metrics.path_length_m, u.metrics.reason))
            .collect::<Vec<_>>()
    };
    assert_eq!(motion(&r), motion(&again));
}

/// The second run in `dir`: every network from the cache, the constants from `cal`.
fn check_cached_run(dir: &std::path::Path, cal: &std::path::Path) {
    let report: Report =
        serde_json::from_str(&std::fs::read_to_string(dir.join("report.json")).unwrap()).unwrap();
    assert!(report.training.iter().all(|t| t.cached));
    let used = report.config.calibration;
    assert_eq!((used.grid_s_per_unit, used.nn_s_per_eval), (2e-7, 3e-5));
    // A refused calibration file stops the command before any work, exit 2, naming the field.
    std::fs::write(cal, "{\"grid_s_per_unit\":-1.0,\"nn_s_per_eval\":3e-5}").unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_neurohjr"))
        .args(["reproduce", "--quick", "--calibration"])
        .arg(cal)
        .arg("--out")
        .arg(dir)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("grid_s_per_unit"));
}

#[test]
fn calibration_reads_the_bench_line_and_refuses_bad_constants() {
    let c = LatencyCalibration::parse(
        "not json\n{\"bench\":\"latency_calibration\",\"median_ms\":300,\
         \"grid_s_per_unit\":3.5e-8,\"nn_s_per_eval\":1.2e-5,\"runs\":9}",
    )
    .unwrap();
    assert_eq!((c.grid_s_per_unit, c.nn_s_per_eval), (3.5e-8, 1.2e-5));
    assert_eq!(
        LatencyCalibration::parse("{\"bench\":\"solve_sweep_91\"}"),
        Err(CalibrationError::Missing)
    );
    for (g, n) in [(0.0, 1e-5), (-1e-8, 1e-5), (1e-8, 1.5), (1e-8, 0.0)] {
        let text = format!("{{\"grid_s_per_unit\":{g},\"nn_s_per_eval\":{n}}}");
        assert!(
            matches!(
                LatencyCalibration::parse(&text),
                Err(CalibrationError::OutOfRange { .. })
            ),
            "{text}"
        );
    }
    assert!(LatencyCalibration::default().validate().is_ok());
    let nan = LatencyCalibration {
        grid_s_per_unit: f64::NAN,
        nn_s_per_eval: 1e-5,
    };
    assert!(nan.validate().is_err());
}

/// A tiny untrained network (16 units), so that only the evaluation's bookkeeping is tested.
fn untrained(
    s: &neurohjr::Scenario,
    tc: &neurohjr::pinn::TrainConfig,
) -> neurohjr::pinn::PinnWeights {
    let mut tc = *tc;
    tc.model.hidden = 16;
    neurohjr::pinn::Trainer::new(s, tc, None)
        .unwrap()
        .weights()
        .unwrap()
}

/// [`untrained`] as the evaluation's model source.
fn untrained_model(
    s: &neurohjr::Scenario,
    tc: &neurohjr::pinn::TrainConfig,
) -> Result<(neurohjr::pinn::PinnWeights, f64, bool), String> {
    Ok((untrained(s, tc), 0.0, false))
}

/// A reproduction that tests bookkeeping only: one run, one verification rollout, the sweep's
/// replans, no latency, no unseen worlds.
fn bookkeeping_config() -> ReproduceConfig {
    ReproduceConfig {
        runs: 1,
        preset: neurohjr::pinn::Preset::Interactive,
        verify_k: 1,
        accuracy_nodes: 31,
        latency: LatencyMode::None,
        hjr_method: neurohjr::hjr::Method::Sweep,
        unseen: 0,
        ..ReproduceConfig::default()
    }
}

#[test]
fn modelled_latency_is_deterministic_and_linear_in_its_constants() {
    let cfg = ReproduceConfig {
        runs: 2,
        preset: neurohjr::pinn::Preset::Interactive,
        ablation_ranges: vec![5.0],
        verify_k: 2,
        accuracy_nodes: 31,
        // The sweep replans in a fraction of the level set's time; the latency model is the same.
        hjr_method: neurohjr::hjr::Method::Sweep,
        unseen: 0,
        ..ReproduceConfig::default()
    };
    let models = untrained_model;
    let run = |cfg: &ReproduceConfig| reproduce(cfg, &models, &mut |_, _| {}).unwrap();
    let a = run(&cfg);
    let b = run(&cfg);
    // Same inputs, same runs, to the bit (all but the measured wall time of the computations):
    // the model does not depend on this machine's speed.
    let modelled = |r: &Report| {
        let mut runs = r.runs.clone();
        for x in &mut runs {
            x.metrics.compute_s = 0.0;
        }
        runs
    };
    assert_eq!(modelled(&a), modelled(&b));
    // 3 scenarios × 2 runs × 5 methods (NeuroHJR with and without the check, HJR, NeuroHJR-T
    // with and without it), and NeuroHJR with the other switching rule.
    assert_eq!(a.runs.len(), 3 * 2 * 5 + 3 * 2);
    // Twice the constants: the same paths, twice the hold time of every run.
    let mut cfg2 = cfg.clone();
    cfg2.calibration.grid_s_per_unit *= 2.0;
    cfg2.calibration.nn_s_per_eval *= 2.0;
    let c = run(&cfg2);
    let mut held = 0;
    for (x, y) in a.runs.iter().zip(&c.runs) {
        assert_eq!(x.metrics.path_length_m, y.metrics.path_length_m);
        assert_eq!(x.metrics.steps, y.metrics.steps);
        let (h1, h2) = (x.metrics.hold_s, y.metrics.hold_s);
        assert!((h2 - 2.0 * h1).abs() <= 1e-9 * h2.max(1.0), "{h1} {h2}");
        held += usize::from(h1 > 0.0);
    }
    assert!(held > 0, "some run held for computation");
    // A bad constant is refused before any work.
    let mut bad = cfg.clone();
    bad.calibration.nn_s_per_eval = -1.0;
    assert!(matches!(
        reproduce(&bad, &models, &mut |_, _| {}),
        Err(neurohjr::report::ReproduceError::Calibration(_))
    ));
}

#[test]
fn table_three_covers_random_worlds_and_both_switching_rules() {
    let cfg = ReproduceConfig {
        ablation_ranges: vec![3.0, 7.0],
        ablation_random_seeds: vec![5],
        accuracy_nodes: 11,
        ..bookkeeping_config()
    };
    let models = untrained_model;
    let r = reproduce(&cfg, &models, &mut |_, _| {}).unwrap();
    // The random world is in Table III only: no accuracy or verification rows for it.
    assert!(
        r.accuracy
            .iter()
            .all(|a| a.scenario.starts_with("scenario-"))
    );
    // Three paper networks, the random world's, and NeuroHJR-T on the built-ins only.
    assert_eq!(r.training.len(), 7, "its network's training is reported");
    let random: Vec<_> = r.runs.iter().filter(|x| x.scenario == "random-5").collect();
    // 2 radii × (NeuroHJR verge, HJR, NeuroHJR sense), one run each.
    assert_eq!(random.len(), 2 * 3);
    let all = tables(&r);
    let safety = all
        .iter()
        .find(|t| t.name == "safety")
        .expect("safety table");
    assert!(
        safety
            .rows
            .iter()
            .all(|row| row[0].starts_with("scenario-")),
        "the random world is in Table III only"
    );
    let t3 = all
        .into_iter()
        .find(|t| t.name == "table3")
        .expect("table 3");
    let rows: Vec<_> = t3.rows.iter().filter(|row| row[0] == "random-5").collect();
    assert_eq!(rows.len(), 2 * 2, "both rules at both radii");
    assert!(rows.iter().any(|row| row[1] == "sense") && rows.iter().any(|row| row[1] == "verge"));
    // Too many random worlds are refused before any work.
    let mut many = cfg.clone();
    many.ablation_random_seeds = (0..101).collect();
    assert!(matches!(
        reproduce(&many, &models, &mut |_, _| {}),
        Err(neurohjr::report::ReproduceError::TooManyRandomWorlds)
    ));
    let mut zero = cfg.clone();
    zero.runs = 0;
    assert_eq!(
        reproduce(&zero, &models, &mut |_, _| {}).map(|_| ()),
        Err(neurohjr::report::ReproduceError::Runs(0))
    );
}

/// Every learned run of [`unseen_runs`] on random worlds `seeds` (NeuroHJR by both rules at
/// ρ 3 / 5 / 7 m, and NeuroHJR-T alone when `reach_epochs` is given) either reaches the goal
/// within 2 × the sweep solver's optimum or ends early with a reason (stalled, looping, no
/// progress, unreachable), also within 2 × the optimum: none wanders to the time limit, none
/// collides. The grid HJR reaches every world.
fn learned_runs_end_within_twice_the_optimum(seeds: &[u64], reach_epochs: Option<usize>) {
    use neurohjr::pinn::{Preset, TrainConfig, Trainer};
    use neurohjr::scenario::{Placement, Scenario};
    let train = |s: &Scenario, preset: Preset, epochs: Option<usize>| {
        let mut cfg = TrainConfig::preset(preset);
        if let Some(e) = epochs {
            cfg.epochs = e;
        }
        let mut tr = Trainer::new(s, cfg, None).unwrap();
        tr.train(cfg.epochs, &mut |_| true);
        tr.weights().unwrap()
    };
    let cfg = ReproduceConfig::default();
    let mut summary = Vec::new();
    for &seed in seeds {
        let s = Scenario::random(seed, 10, Placement::Corridor(7.0)).unwrap();
        let w = train(&s, Preset::Interactive, None);
        let wt = reach_epochs.map(|e| train(&s, Preset::Reach, Some(e)));
        let name = format!("random-{seed}");
        for row in unseen_runs(&name, &s, &w, wt.as_ref(), &cfg) {
            let m = &row.metrics;
            let ratio = m.time_s / row.optimum_s;
            let what = format!(
                "{name} {} {:?} ρ {}: reached {} reason {:?} at {:.1} s = {ratio:.2} × {:.1} s",
                row.method.name(),
                row.switch,
                row.sensor_range,
                m.reached,
                m.reason,
                m.time_s,
                row.optimum_s
            );
            summary.push(what.clone());
            assert!(row.optimum_s.is_finite() && row.optimum_s > 0.0, "{what}");
            assert!(!m.collided, "{what}");
            if !row.method.is_network() {
                assert!(m.reached, "the grid HJR: {what}");
                continue;
            }
            assert!(
                m.reached || row.ended_ratio().is_some(),
                "neither reached nor ended early: {what}"
            );
            assert!(ratio <= 2.0, "past 2 × the optimum: {what}");
        }
    }
    println!("{}", summary.join("\n"));
}

// One test per random world, so the harness runs them side by side.
#[test]
fn learned_routes_reach_or_end_early_within_twice_the_optimum_on_random_world_9101() {
    learned_runs_end_within_twice_the_optimum(&[9101], None);
}

#[test]
fn learned_routes_reach_or_end_early_within_twice_the_optimum_on_random_world_9102() {
    learned_runs_end_within_twice_the_optimum(&[9102], None);
}

#[test]
fn learned_routes_reach_or_end_early_within_twice_the_optimum_on_random_world_9103() {
    learned_runs_end_within_twice_the_optimum(&[9103], None);
}

#[test]
#[ignore = "long: NeuroHJR-T's 15 000 training steps on each world; scripts/test.sh --long"]
fn learned_routes_with_neurohjr_t_reach_or_end_early_within_twice_the_optimum() {
    learned_runs_end_within_twice_the_optimum(&[9101, 9102, 9103, 9104, 9105], Some(15_000));
}

/// A scaling study's CSV in `bench --scaling`'s layout: NeuroHJR reaching in `nn` of 10 runs
/// at 10, 20 and 30 discs, the grid HJR always.
fn scaling_csv(nn: [usize; 3]) -> String {
    let mut s = String::from(neurohjr::bench::scaling::CSV_HEADER);
    s.push('\n');
    for (i, n) in [10, 20, 30].into_iter().enumerate() {
        s += &format!("solve,sweep,{n},181,100,{},3,,,,,,,,\n", 5.0 + i as f64);
        s += &format!(
            "solve,levelset,{n},181,100,{},3,,,,,,,,\n",
            700.0 + i as f64
        );
        s += &format!("replan,hjr,{n},91,100,{},3,,,,,,,,\n", 100.0 + i as f64);
        s += &format!("train_epoch,neurohjr,{n},0,100,56,3,,,,,,,,\n");
        s += &format!("policy_query,neurohjr,{n},0,100,0.015,2001,,,,,,,,\n");
        s += &format!(
            "monte_carlo,neurohjr,{n},0,100,,10,{},40.0,0.01,0,0,0.2,timeout=1,39.0\n",
            nn[i] as f64 / 10.0
        );
        s += &format!(
            "monte_carlo,hjr,{n},0,100,,10,1,41.0,{},0,1,-0.05,,39.0\n",
            1.0 + i as f64
        );
    }
    s += "solve,sweep,10,91,0,1.9,3,,,,,,,,\nsolve,levelset,10,91,0,109,3,,,,,,,,\n";
    s
}

#[test]
fn the_paper_columns_print_the_papers_own_figures() {
    // Tables I and II quote the paper's reduction and efficiency as it prints them (24.3 / 26.7
    // / 22.8, average 24.6; 3.15 / 3.61 / 1.98, average 2.91), not recomputed from its times.
    let r = reproduce(&bookkeeping_config(), &untrained_model, &mut |_, _| {}).unwrap();
    let t = tables(&r);
    let col = |name: &str, h: &str| {
        let t = t.iter().find(|t| t.name == name).unwrap();
        let i = t.header.iter().position(|c| c == h).unwrap();
        t.rows.iter().map(|r| r[i].clone()).collect::<Vec<_>>()
    };
    assert_eq!(
        col("table1", "reduction % (paper)"),
        ["24.3", "26.7", "22.8", "24.6"]
    );
    assert_eq!(
        col("table2", "efficiency % (paper)"),
        ["3.15", "3.61", "1.98", "2.91"]
    );
    assert_eq!(col("table1", "HJR (paper)"), ["59.3", "105.4", "70.8", "–"]);
}

#[test]
fn the_scaling_csv_parses_and_a_ragged_line_is_refused() {
    use neurohjr::report::publish::{PublishError, Scaling};
    let s = Scaling::parse(&scaling_csv([10, 10, 10])).unwrap();
    assert_eq!(s.rows.len(), 3 * 7 + 2);
    assert_eq!(s.rows[0]["measurement"], "solve");
    let bad = format!("{}\nsolve,sweep,1\n", neurohjr::bench::scaling::CSV_HEADER);
    assert_eq!(
        Scaling::parse(&bad),
        Err(PublishError::Ragged {
            line: 2,
            found: 3,
            expected: 15
        })
    );
}

#[test]
fn a_marked_block_is_replaced_and_a_missing_one_is_an_error() {
    use neurohjr::report::publish::replace_block;
    let text = "a\n<!-- claims:begin -->\nold\n<!-- claims:end -->\nb\n";
    let out = replace_block(text, "claims", "| new |").unwrap();
    assert_eq!(
        out,
        "a\n<!-- claims:begin -->\n| new |\n<!-- claims:end -->\nb\n"
    );
    // Idempotent: the same content again gives the same text.
    assert_eq!(replace_block(&out, "claims", "| new |").unwrap(), out);
    assert!(replace_block("no block", "claims", "x").is_err());
    assert!(replace_block("<!-- claims:begin --> only", "claims", "x").is_err());
}

#[test]
fn the_claims_follow_the_runs_and_the_scaling_study() {
    use neurohjr::report::publish::{Scaling, claims, claims_table};
    let r = reproduce(&bookkeeping_config(), &untrained_model, &mut |_, _| {}).unwrap();
    let all = Scaling::parse(&scaling_csv([10, 10, 10])).unwrap();
    let c = claims(&r, &all).unwrap();
    assert_eq!(c.len(), 5);
    // Safety: the counts are the runs' own.
    let nn: Vec<_> = r
        .runs
        .iter()
        .filter(|x| x.method == McMethod::NeuroHjr && x.sensor_range == 5.0)
        .filter(|x| x.switch == r.config.switch)
        .collect();
    let collided = nn.iter().filter(|x| x.metrics.collided).count();
    assert!(
        c[0].ours.starts_with(&format!(
            "NeuroHJR: collisions in {collided} of {} runs",
            nn.len()
        )),
        "{}",
        c[0].ours
    );
    assert_eq!(c[0].verdict.starts_with("does not hold"), collided > 0);
    // The paper's figures as printed.
    assert!(c[1].paper.starts_with("24.6 %"), "{}", c[1].paper);
    assert!(c[2].paper.starts_with("2.91 %"), "{}", c[2].paper);
    assert!(
        c[3].paper.starts_with("80.6 / 77.3 / 72.2 s"),
        "{}",
        c[3].paper
    );
    // Scaling: NeuroHJR reaching at every count holds; failing beyond 20 discs holds only for
    // the cost, and says where.
    assert_eq!(c[4].verdict, "holds");
    let part = claims(&r, &Scaling::parse(&scaling_csv([10, 9, 2])).unwrap()).unwrap();
    assert!(
        part[4].verdict.contains("up to 20 discs"),
        "{}",
        part[4].verdict
    );
    assert!(part[4].ours.contains("1.00 → 3.00 s"), "{}", part[4].ours);
    let table = claims_table(&c);
    assert_eq!(table.lines().count(), 2 + 5);
    assert!(table.starts_with("| claim | paper | ours | verdict |"));
}

/// A bookkeeping reproduction with one unseen world, and a full scaling study.
fn report_with_unseen() -> (neurohjr::report::Report, neurohjr::report::publish::Scaling) {
    let cfg = ReproduceConfig {
        accuracy_nodes: 31,
        unseen: 1,
        ..bookkeeping_config()
    };
    let r = reproduce(&cfg, &untrained_model, &mut |_, _| {}).unwrap();
    let scaling = neurohjr::report::publish::Scaling::parse(&scaling_csv([10, 10, 10])).unwrap();
    (r, scaling)
}

#[test]
fn the_results_and_performance_pages_hold_every_table_figure_and_benchmark() {
    use neurohjr::report::publish::{Machine, ResultsInput, performance_page, results_page};
    let (r, scaling) = report_with_unseen();
    let machine = Machine {
        cpu: "Test CPU".into(),
        cores: 2,
    };
    let page = results_page(&ResultsInput {
        paper: Some(&r),
        interactive: &r,
        scaling: &scaling,
        machine: &machine,
        wall_s: [Some(125.0), None, Some(60.0)],
        figures: vec![("a.png".into(), "The first figure".into())],
    })
    .unwrap();
    for t in tables(&r) {
        assert!(page.contains(&t.title), "missing {}", t.title);
    }
    assert!(page.contains("![The first figure](figures/a.png)"));
    assert!(page.contains("Test CPU, 2 logical cores"));
    assert!(page.contains("| 2 min 5 s |") && page.contains("| – |"));
    assert!(page.contains("| claim | paper | ours | verdict |"));
    assert!(page.contains("Monte Carlo against the number of obstacles"));
    assert!(page.contains("## Paper preset") && !page.contains("without the paper preset"));
    // Without the paper preset's reproduction the page says so and judges the claims on the
    // interactive one.
    let partial = results_page(&ResultsInput {
        paper: None,
        interactive: &r,
        scaling: &scaling,
        machine: &machine,
        wall_s: [None, Some(125.0), Some(60.0)],
        figures: vec![],
    })
    .unwrap();
    assert!(!partial.contains("## Paper preset"), "{partial}");
    assert!(partial.contains("without the paper preset's reproduction"));
    assert!(partial.contains("(`PAPER=0 bash scripts/results.sh` runs them all"));
    assert!(
        partial.contains("The reproduction charges") && !partial.contains("Both reproductions")
    );
    assert!(partial.contains("Judged on the interactive preset's reproduction"));
    assert!(partial.contains("| claim | paper | ours | verdict |"));
    assert!(!partial.contains("--unseen 0`"));
    // Every table row of the page has as many cells as its header (escaped bars aside).
    let mut width = None;
    for line in page.lines() {
        if line.starts_with('|') {
            let n = line.replace("\\|", "").matches('|').count();
            let w = *width.get_or_insert(n);
            assert_eq!(n, w, "a ragged row: {line}");
        } else {
            width = None;
        }
    }
    let lines: Vec<serde_json::Value> = [
        r#"{"bench":"solve_sweep_181","median_ms":8.0,"min_ms":7.5,"runs":9}"#,
        r#"{"bench":"pinn_epoch_13000","median_ms":56.0,"min_ms":50.0,"runs":5}"#,
    ]
    .iter()
    .map(|l| serde_json::from_str(l).unwrap())
    .collect();
    let perf = performance_page(&lines, &[], &machine, "solve_sweep_181");
    assert!(
        perf.contains("| `solve_sweep_181` | 9 | 8.00 | 7.50 | 1.00 |"),
        "{perf}"
    );
    assert!(
        perf.contains("| `pinn_epoch_13000` | 5 | 56.0 | 50.0 | 7.00 |"),
        "{perf}"
    );
    assert!(!perf.contains("## wasm32"), "no wasm32 lines, no section");
    // `bench/wasm/run.sh`'s lines: each wasm32 step against the native one of the same run, on
    // one thread and on every core; a step without a native line gets dashes.
    let wasm: Vec<serde_json::Value> = [
        r#"{"bench":"pinn_epoch_13000","median_ms":200.0,"min_ms":190.0,"runs":5,"target":"wasm32"}"#,
        r#"{"bench":"pinn_epoch_13000_gemm","median_ms":300.0,"min_ms":280.0,"runs":5,"target":"wasm32"}"#,
        r#"{"bench":"pinn_step_512","median_ms":9.0,"min_ms":8.0,"runs":5,"target":"wasm32"}"#,
        r#"{"bench":"kernel_check","max_abs_err":1e-7,"target":"wasm32"}"#,
        r#"{"bench":"pinn_epoch_13000","median_ms":100.0,"min_ms":95.0,"runs":5,"threads":2}"#,
        r#"{"bench":"pinn_epoch_13000","median_ms":50.0,"min_ms":45.0,"runs":5,"threads":1}"#,
    ]
    .iter()
    .map(|l| serde_json::from_str(l).unwrap())
    .collect();
    let perf = performance_page(&lines, &wasm, &machine, "solve_sweep_181");
    for row in [
        "| `pinn_epoch_13000` | 200 | 190 | 50.0 | 4.00 | 100 | 2.00 |",
        "| `pinn_epoch_13000_gemm` | 300 | 280 | 50.0 | 6.00 | 100 | 3.00 |",
        "| `pinn_step_512` | 9.00 | 8.00 | – | – | – | – |",
    ] {
        assert!(perf.contains(row), "{row} in {perf}");
    }
    assert!(
        !perf.contains("kernel_check"),
        "lines without a time are left out"
    );
}

#[test]
fn the_readme_block_holds_the_claims_and_the_unseen_worlds_at_a_glance() {
    use neurohjr::report::publish::{methods_table, readme_block, replace_block};
    let (r, scaling) = report_with_unseen();
    let block = readme_block(Some(&r), &r, &scaling).unwrap();
    assert!(block.contains("(1 Monte Carlo runs per scenario and method, the interactive preset"));
    assert!(block.contains("| claim | paper | ours | verdict |"));
    // One row per method at ρ 5 m: the grid HJR, NeuroHJR by both rules, NeuroHJR-T alone, each
    // over the random world and the four hard ones.
    let m = methods_table(&r, 5.0);
    let rows: Vec<&str> = m.lines().skip(2).collect();
    assert_eq!(rows.len(), 4, "{m}");
    assert!(
        rows.iter().all(|l| l.split(" | ").nth(2) == Some("5")),
        "{m}"
    );
    assert!(block.contains(&m));
    assert!(block.contains("All three methods once from the start of 5 worlds"));
    // It lands in the README's marked block.
    let readme = "x\n<!-- results:begin -->\n<!-- results:end -->\n";
    assert!(
        replace_block(readme, "results", &block)
            .unwrap()
            .contains(&m)
    );
    // Without the benchmark the block is the claims alone.
    let quiet = reproduce(&bookkeeping_config(), &untrained_model, &mut |_, _| {}).unwrap();
    assert!(
        !readme_block(None, &quiet, &scaling)
            .unwrap()
            .contains("All three methods")
    );
}

#[test]
fn reports_written_under_the_old_sensor_radius_names_still_load() {
    // One name now, `sensor_range`: a report's settings and rows written as `sensor_radius` /
    // `ablation_radii` load as it.
    let cfg = serde_json::to_value(ReproduceConfig::default()).unwrap();
    assert_eq!(cfg["sensor_range"], 5.0, "{cfg}");
    let mut old = cfg.as_object().unwrap().clone();
    old.remove("sensor_range");
    old.remove("ablation_ranges");
    old.insert("sensor_radius".into(), 7.0.into());
    old.insert("ablation_radii".into(), serde_json::json!([3.0, 7.0]));
    let back: ReproduceConfig = serde_json::from_value(old.into()).unwrap();
    assert_eq!(back.sensor_range, 7.0);
    assert_eq!(back.ablation_ranges, vec![3.0, 7.0]);
    let (r, _) = report_with_unseen();
    let row = serde_json::to_value(&r.runs[0]).unwrap();
    let mut old = row.as_object().unwrap().clone();
    let rho = old.remove("sensor_range").unwrap();
    old.insert("sensor_radius".into(), rho.clone());
    let back: neurohjr::report::RunRow = serde_json::from_value(old.into()).unwrap();
    assert_eq!(serde_json::json!(back.sensor_range), rho);
}
