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
    // A second run takes the networks from the cache, and the constants from a calibration file
    // (the bench's JSON lines, the latency_calibration one among them).
    let cal = dir.join("calibration.jsonl");
    std::fs::write(
        &cal,
        "{\"bench\":\"solve_sweep_91\",\"median_ms\":1.0}\n\
         {\"bench\":\"latency_calibration\",\"grid_s_per_unit\":2e-7,\"nn_s_per_eval\":3e-5}\n",
    )
    .unwrap();
    let cal_arg = cal.display().to_string();
    smoke_reproduce(&dir, &["--calibration", &cal_arg]);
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
                    && r.sensor_radius == 5.0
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
        assert_eq!(
            row[7],
            runs.iter()
                .filter(|r| r.metrics.reason == Some(neurohjr::sim::Reason::Stalled))
                .count()
                .to_string()
        );
        assert_eq!(
            row[8],
            runs.iter()
                .filter(|r| r.metrics.reason == Some(neurohjr::sim::Reason::Looping))
                .count()
                .to_string()
        );
        assert_eq!(
            row[9],
            runs.iter()
                .filter(|r| r.metrics.left_world)
                .count()
                .to_string()
        );
    }
    assert_eq!(safety[0][7], "stalled");
    assert_eq!(safety[0][8], "looping");
    assert_eq!(safety[0][9], "left the world");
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
fn check_unseen(runs: &[neurohjr::report::UnseenRow], t: &[Vec<String>], worlds: usize) {
    // Per world: the grid HJR, NeuroHJR by 2 rules at 3 radii, NeuroHJR-T alone.
    assert_eq!(runs.len(), worlds * 8);
    assert!(runs.iter().all(|r| r.optimum_s > 30.0), "an optimum");
    assert_eq!(t.len(), 1 + 8, "a row per method, rule and radius");
    let n = |c: &str| c.parse::<usize>().unwrap();
    for row in &t[1..] {
        assert_eq!(n(&row[3]), worlds, "{row:?}");
        // Reached, or ended by one of the reasons (a collision ends a run).
        let ended: usize = [4, 7, 8, 9, 10, 11].iter().map(|&i| n(&row[i])).sum();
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
        for c in &row[13..] {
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
        ablation_radii: vec![5.0],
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
    assert!(reproduce(&bad, &models, &mut |_, _| {}).is_err());
}

#[test]
fn table_three_covers_random_worlds_and_both_switching_rules() {
    let cfg = ReproduceConfig {
        ablation_radii: vec![3.0, 7.0],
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
    assert!(reproduce(&many, &models, &mut |_, _| {}).is_err());
}
