//! The command line: exit codes, output formats.

use std::process::Command;

use crate::{neurohjr_json, neurohjr_ok};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_neurohjr"))
}

fn tmp(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("neurohjr-cli-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

#[test]
fn bad_scenario_file_exits_2_without_panic() {
    let cases = [
        ("garbage.json", "this is not json"),
        ("outside.json", r#"{"obstacles":[[100,100]]}"#),
        ("nan.json", r#"{"start":[1e999,1]}"#),
    ];
    for (name, text) in cases {
        let p = tmp(name);
        std::fs::write(&p, text).unwrap();
        for args in [
            vec![
                "simulate",
                "--controller",
                "straight",
                "--json",
                "--scenario",
            ],
            vec!["solve", "--out", "/dev/null", "--scenario"],
        ] {
            let out = bin().args(&args).arg(&p).output().unwrap();
            let err = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(2), "{name}: {err}");
            assert!(err.starts_with("error:"), "{err}");
            assert!(
                !err.contains("panicked") && !err.contains("RUST_BACKTRACE"),
                "{err}"
            );
        }
    }
    let out = bin()
        .args(["simulate", "--scenario", "/no/such/file.json"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn scenario_solve_simulate_round_trip() {
    let s = tmp("s1.json");
    neurohjr_ok(&[&"scenario", &"--builtin", &"scenario-1", &"--out", &s]);
    let csv = tmp("s1.csv");
    let summary = neurohjr_json(&[
        &"solve",
        &"--method",
        &"sweep",
        &"--nodes",
        &"91",
        &"--scenario",
        &s,
        &"--out",
        &csv,
    ]);
    assert_eq!(summary["method"], "sweep");
    assert_eq!(summary["nodes"], 91);
    assert_eq!(
        (summary["nx"].as_u64(), summary["ny"].as_u64()),
        (Some(91), Some(91))
    );
    assert!(summary["seconds"].as_f64().unwrap() >= 0.0);
    assert!(summary["value_at_start"].as_f64().unwrap() > 38.0);
    let text = std::fs::read_to_string(&csv).unwrap();
    assert_eq!(text.lines().count(), 91);
    assert!(text.contains("inf"));
    let m = neurohjr_json(&[
        &"simulate",
        &"--controller",
        &"hjr",
        &"--method",
        &"sweep",
        &"--json",
        &"--scenario",
        &s,
    ]);
    for k in [
        "reached",
        "collided",
        "violated",
        "time_s",
        "path_length_m",
        "min_clearance_m",
        "steps",
        "compute_s",
    ] {
        assert!(m.get(k).is_some(), "missing {k}");
    }
    assert_eq!(m["reached"], true);
    let m = neurohjr_json(&[
        &"simulate",
        &"--controller",
        &"straight",
        &"--json",
        &"--scenario",
        &s,
    ]);
    assert_eq!(m["reason"], "collided");
    let out = bin()
        .args(["scenario", "--random", "--seed", "5", "--obstacles", "12"])
        .output()
        .unwrap();
    let sc = neurohjr::Scenario::from_json(&String::from_utf8_lossy(&out.stdout)).unwrap();
    assert_eq!(sc.obstacles.len(), 12);
}

#[test]
fn bench_prints_json_lines() {
    let out = bin()
        .args(["bench", "--only", "solve_sweep_91", "--json"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    let v: serde_json::Value = serde_json::from_str(text.lines().next().unwrap()).unwrap();
    assert_eq!(v["bench"], "solve_sweep_91");
    assert!(v["median_ms"].as_f64().unwrap() >= v["min_ms"].as_f64().unwrap());
    assert!(v["runs"].as_u64().unwrap() >= 3);
    let out = bin().args(["bench", "--only", "nope"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    // The latency calibration is a line that `reproduce --calibration` accepts as it is.
    let out = bin()
        .args(["bench", "--only", "latency_calibration"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(text.lines().count(), 1);
    let c = neurohjr::report::LatencyCalibration::parse(&text).unwrap();
    // A grid node update is far cheaper than a network evaluation (tens of ns against µs).
    assert!(c.grid_s_per_unit < c.nn_s_per_eval, "{c:?}");
}

#[test]
fn train_value_and_simulate_with_a_model() {
    let s = tmp("train-s1.json");
    neurohjr_ok(&[&"scenario", &"--builtin", &"scenario-1", &"--out", &s]);
    let m = tmp("m1.json");
    neurohjr_ok(&[
        &"train",
        &"--preset",
        &"interactive",
        &"--epochs",
        &"20",
        &"--scenario",
        &s,
        &"--out",
        &m,
    ]);
    let w = neurohjr::pinn::PinnWeights::from_json(&std::fs::read_to_string(&m).unwrap()).unwrap();
    assert_eq!(w.epochs, 20);
    let csv = tmp("v1.csv");
    neurohjr_ok(&[&"value", &"--nodes", &"50", &"--model", &m, &"--out", &csv]);
    let text = std::fs::read_to_string(&csv).unwrap();
    assert_eq!(text.lines().count(), 50);
    let v: f64 = text
        .lines()
        .next()
        .unwrap()
        .split(',')
        .nth(7)
        .unwrap()
        .parse()
        .unwrap();
    let grid = neurohjr::hjr::Grid::new([45.0, 45.0], 50);
    assert!((v - w.eval(grid.node(7, 0)).1).abs() < 1e-5);
    let simulate = |extra: &[&dyn AsRef<std::ffi::OsStr>]| {
        let mut args: Vec<&dyn AsRef<std::ffi::OsStr>> = vec![
            &"simulate",
            &"--controller",
            &"neurohjr",
            &"--json",
            &"--model",
            &m,
            &"--scenario",
            &s,
        ];
        args.extend_from_slice(extra);
        neurohjr_json(&args)
    };
    let r = simulate(&[]);
    assert!(r["steps"].as_u64().unwrap() > 0);
    // With the safety check (default) a barely trained network still never enters an unsafe
    // disc (the sensor is exact here); without it the check never fires.
    assert_eq!(r["violated"], false, "{r}");
    let r = simulate(&[&"--no-safety-check"]);
    assert_eq!(r["safety_check_steps"], 0, "{r}");
    // A broken model file is refused with exit code 2.
    std::fs::write(&m, "{\"config\":1}").unwrap();
    let out = bin()
        .args(["simulate", "--controller", "neurohjr", "--model"])
        .arg(&m)
        .arg("--scenario")
        .arg(&s)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
}

/// Runs the binary with `args`; asserts exit code `code` and one `error: …` line on stderr that
/// contains `needle`, with no panic; returns stderr.
fn refused(args: &[&str], code: i32, needle: &str) -> String {
    let out = bin().args(args).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(out.status.code(), Some(code), "{args:?}: {err}");
    assert!(
        err.lines()
            .any(|l| l.starts_with("error:") && l.contains(needle)),
        "{args:?}: wanted `{needle}` in {err}"
    );
    assert!(
        !err.contains("panicked") && !err.contains("RUST_BACKTRACE"),
        "{err}"
    );
    err
}

#[test]
fn degenerate_worlds_and_hostile_files_are_refused_naming_the_field() {
    let sim = |p: &std::path::Path| {
        vec![
            "simulate".to_string(),
            "--controller".into(),
            "straight".into(),
            "--json".into(),
            "--scenario".into(),
            p.display().to_string(),
        ]
    };
    let cases = [
        (
            "tiny.json",
            r#"{"world":[1e-50,1e-50],"start":[0,0],"goal":[0,0]}"#,
            "world[0]",
        ),
        ("huge.json", r#"{"world":[1e50,1e50]}"#, "world[0]"),
        (
            "thin.json",
            r#"{"world":[45,1.5],"start":[1,0.5],"goal":[40,0.5]}"#,
            "aspect ratio",
        ),
        (
            "bigdisc.json",
            r#"{"obstacle_radius":30}"#,
            "obstacle_radius",
        ),
        ("array.json", r#"[[45,45],[1,1],[40,40]]"#, "JSON object"),
    ];
    for (name, text, needle) in cases {
        let p = tmp(name);
        std::fs::write(&p, text).unwrap();
        let args = sim(&p);
        refused(
            &args.iter().map(String::as_str).collect::<Vec<_>>(),
            2,
            needle,
        );
    }
    // A byte-order mark before a valid scenario is fine.
    let p = tmp("bom.json");
    std::fs::write(&p, "\u{feff}{\"obstacles\":[[20,20]]}").unwrap();
    let args = sim(&p);
    neurohjr_ok(
        &args
            .iter()
            .map(|a| a as &dyn AsRef<std::ffi::OsStr>)
            .collect::<Vec<_>>(),
    );
    // An endless file is refused after a bounded read, not read until memory runs out.
    refused(
        &[
            "simulate",
            "--controller",
            "straight",
            "--scenario",
            "/dev/zero",
        ],
        2,
        "larger than",
    );
}

#[test]
fn work_bounds_and_outputs_are_checked_before_long_work() {
    let s = tmp("ok.json");
    std::fs::write(&s, r#"{"obstacles":[[20,20]]}"#).unwrap();
    let s = s.display().to_string();
    // A missing output folder is found before training (the paper preset would train an hour).
    let t0 = std::time::Instant::now();
    refused(
        &[
            "train",
            "--scenario",
            &s,
            "--preset",
            "paper",
            "--out",
            "/nonexistent-neurohjr-dir/m.json",
        ],
        2,
        "cannot write",
    );
    assert!(t0.elapsed().as_secs() < 30, "refused only after training");
    refused(
        &["reproduce", "--verify", "0", "--out", "/tmp"],
        2,
        "--verify",
    );
    refused(
        &["reproduce", "--verify", "100000000", "--out", "/tmp"],
        2,
        "--verify",
    );
    let m = tmp("m.json");
    neurohjr_ok(&[&"train", &"--scenario", &s, &"--epochs", &"2", &"--out", &m]);
    let m = m.display().to_string();
    refused(
        &[
            "value",
            "--model",
            &m,
            "--nodes",
            "5000",
            "--out",
            "/dev/null",
        ],
        2,
        "--nodes",
    );
}

#[test]
fn a_full_standard_output_is_an_io_error_not_a_panic() {
    let s = tmp("full.json");
    std::fs::write(&s, "{}").unwrap();
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .unwrap();
    let out = bin()
        .args([
            "simulate",
            "--controller",
            "straight",
            "--json",
            "--scenario",
        ])
        .arg(&s)
        .stdout(full)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.starts_with("error: cannot write to standard output"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn bench_scaling_writes_the_csv_and_the_plots() {
    // The quick study (two grid sizes, 0 and 10 obstacles, one short-trained world): every row a
    // JSON line on stdout and a CSV row, with the `obstacles` and `nodes` columns; the plots are
    // PNG files. No timing is asserted, only that each is a positive, finite number.
    let dir = tmp("scaling");
    let out = bin()
        .args(["bench", "--scaling", "--quick", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let lines: Vec<serde_json::Value> = String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let csv = std::fs::read_to_string(dir.join("scaling.csv")).unwrap();
    let mut rows = csv.lines();
    let header: Vec<&str> = rows.next().unwrap().split(',').collect();
    for col in [
        "measurement",
        "method",
        "obstacles",
        "nodes",
        "median_ms",
        "reach_rate",
    ] {
        assert!(header.contains(&col), "{col} missing from {header:?}");
    }
    let rows: Vec<Vec<&str>> = rows.map(|r| r.split(',').collect()).collect();
    assert_eq!(rows.len(), lines.len());
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let count = |m: &str| rows.iter().filter(|r| r[col("measurement")] == m).count();
    // 2 sizes × 2 solvers, then per obstacle count 2 solvers + replan + epoch + query, then the
    // Monte Carlo of both methods on the one world.
    assert_eq!(count("solve"), 4 + 2 * 2);
    assert_eq!(count("replan"), 2);
    assert_eq!(count("train_epoch"), 2);
    assert_eq!(count("policy_query"), 2);
    assert_eq!(count("monte_carlo"), 2);
    for (r, v) in rows.iter().zip(&lines) {
        assert_eq!(v["measurement"], r[col("measurement")]);
        assert_eq!(
            v["bench"],
            format!("scaling_{}_{}", r[col("measurement")], r[col("method")])
        );
        if r[col("measurement")] == "monte_carlo" {
            let rate: f64 = r[col("reach_rate")].parse().unwrap();
            assert!((0.0..=1.0).contains(&rate));
            assert_eq!(r[col("obstacles")], "10");
        } else {
            let ms: f64 = r[col("median_ms")].parse().unwrap();
            assert!(ms.is_finite() && ms > 0.0, "{r:?}");
        }
    }
    for png in neurohjr::bench::scaling::PLOTS {
        let bytes = std::fs::read(dir.join(png)).unwrap();
        assert!(bytes.starts_with(b"\x89PNG"), "{png}");
    }
    // Without a folder it is refused before any work.
    let out = bin().args(["bench", "--scaling"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn a_refused_argument_is_one_error_line_naming_it() {
    // clap's refusals (a value outside an enum, an unknown flag, a missing argument, a number
    // out of range) are one `error: …` line with exit 2, like the program's own; help is exit 0.
    for args in [
        vec![
            "solve",
            "--scenario",
            "x.json",
            "--out",
            "y.csv",
            "--method",
            "bogus",
        ],
        vec!["simulate", "--scenario", "x.json", "--controller", "nope"],
        vec![
            "train",
            "--preset",
            "fast",
            "--scenario",
            "x.json",
            "--out",
            "m.json",
        ],
        vec!["bench", "--frobnicate"],
        vec!["solve", "--out", "y.csv"],
        vec!["bench", "--scaling", "--out", "d", "--runs", "0"],
    ] {
        let out = bin().args(&args).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
        assert!(err.starts_with("error: "), "{args:?}: {err}");
        assert!(!err.contains("RUST_BACKTRACE"), "{err}");
    }
    let out = bin()
        .args([
            "solve",
            "--out",
            "y",
            "--scenario",
            "x",
            "--method",
            "bogus",
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--method") && err.contains("levelset, sweep"),
        "{err}"
    );
    let out = bin().args(["solve", "--help"]).output().unwrap();
    assert_eq!(out.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&out.stdout).contains("levelset"));
}

/// Runs `args`, killing it after 120 s (a hang fails the test instead of the whole run).
fn run_bounded(args: &[&str]) -> std::process::Output {
    use std::process::Stdio;
    let mut child = bin()
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    for _ in 0..1200 {
        if child.try_wait().unwrap().is_some() {
            return child.wait_with_output().unwrap();
        }
        std::thread::sleep(std::time::Duration::from_millis(100));
    }
    let _ = child.kill();
    panic!("{args:?} did not end within 120 s");
}

/// Runs `args` (bounded in time) and asserts a refusal: exit 2, one `error: …` line containing
/// `word`, no panic or backtrace hint.
fn refused_in_one_line(args: &[&str], word: &str) {
    let out = run_bounded(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
    assert!(
        err.starts_with("error: ") && err.contains(word),
        "{args:?}: {err}"
    );
    assert!(
        !err.contains("RUST_BACKTRACE") && !err.contains("panicked"),
        "{args:?}: {err}"
    );
}

#[test]
fn hostile_numbers_are_refused_with_one_line_naming_the_argument() {
    // Every numeric argument that drives work, at 0, negative, huge, non-finite or not a number:
    // exit 2, one `error:` line that names the argument, no work started.
    let s = tmp("hostile-s1.json");
    let s = s.to_str().unwrap();
    assert!(
        bin()
            .args(["scenario", "--builtin", "scenario-1", "--out", s])
            .status()
            .unwrap()
            .success()
    );
    let o = tmp("hostile-out");
    let o = o.to_str().unwrap();
    // (the command before the argument, the argument, its hostile values)
    type Group<'a> = (Vec<&'a str>, &'a str, &'a [&'a str]);
    let groups: Vec<Group<'_>> = vec![
        (
            vec!["solve", "--scenario", s, "--out", o],
            "--nodes",
            &["0", "4002", "-1", "18446744073709551616", "1e3"],
        ),
        (
            vec!["simulate", "--scenario", s, "--controller", "straight"],
            "--sensor-range",
            &["nan", "inf", "-1"],
        ),
        (
            vec!["train", "--scenario", s, "--out", o],
            "--epochs",
            &["0", "1000000000000", "-5"],
        ),
        (
            vec!["train", "--scenario", s, "--out", o],
            "--seed",
            &["-1"],
        ),
        (
            vec!["scenario", "--random"],
            "--obstacles",
            &["100000", "-3"],
        ),
        (
            vec!["reproduce", "--out", o],
            "--runs",
            &["0", "100000000", "-1"],
        ),
        (vec!["reproduce", "--out", o], "--verify", &["0"]),
        (
            vec!["bench", "--scaling", "--out", o],
            "--runs",
            &["0", "-2"],
        ),
    ];
    for (head, arg, values) in groups {
        for v in values {
            let mut args = head.clone();
            args.extend([arg, v]);
            refused_in_one_line(&args, arg.trim_start_matches('-'));
        }
    }
    // `--sensor-radius` is the same flag, refused under its one name.
    refused_in_one_line(
        &[
            "simulate",
            "--scenario",
            s,
            "--controller",
            "straight",
            "--sensor-radius",
            "nan",
        ],
        "sensor-range",
    );
}

#[test]
fn hostile_files_are_refused_with_one_line_naming_the_file() {
    // Every argument that reads a file, given something that is not the file it wants: exit 2,
    // one `error:` line naming what it was reading, no panic, no unbounded read.
    let dir = tmp("hostile-files");
    std::fs::create_dir_all(&dir).unwrap();
    let put = |name: &str, bytes: &[u8]| {
        let p = dir.join(name);
        std::fs::write(&p, bytes).unwrap();
        p.display().to_string()
    };
    let deep = format!("{}{}", "[".repeat(100_000), "]".repeat(100_000));
    let hostile = [
        dir.join("missing.json").display().to_string(),
        dir.display().to_string(),
        "/dev/zero".into(),
        put("empty.json", b""),
        put("binary.json", &[0xff, 0xfe, 0x00, 0x9f, 0x92, 0x96]),
        put("truncated.json", br#"{"world":[45,"#),
        put("null.json", b"null"),
        put("number.json", b"42"),
        put("string.json", br#""scenario-1""#),
        put("deep.json", deep.as_bytes()),
        put("nan.json", br#"{"world":[NaN,45]}"#),
        put("bignum.json", br#"{"world":[1e999,45]}"#),
    ];
    let s = tmp("hostile-files-s1.json");
    std::fs::write(&s, r#"{"obstacles":[[20,20]]}"#).unwrap();
    let s = s.display().to_string();
    let out = dir.join("out.csv").display().to_string();
    // (the command before the argument, the argument, a word its error must contain)
    let groups: Vec<(Vec<&str>, &str, &str)> = vec![
        (vec!["solve", "--out", &out], "--scenario", "scenario"),
        (
            vec!["simulate", "--controller", "straight"],
            "--scenario",
            "scenario",
        ),
        (vec!["train", "--out", &out], "--scenario", "scenario"),
        (
            vec!["simulate", "--scenario", &s, "--controller", "neurohjr"],
            "--model",
            "model",
        ),
        (vec!["value", "--out", &out], "--model", "model"),
        (
            vec!["reproduce", "--quick", "--out", &out],
            "--calibration",
            "calibration",
        ),
    ];
    for (head, arg, word) in &groups {
        for v in &hostile {
            let mut args = head.clone();
            args.extend([*arg, v.as_str()]);
            refused_in_one_line(&args, word);
        }
    }
}

#[test]
fn solve_and_value_write_an_elongated_world_on_the_same_square_cells() {
    // 60 m × 20 m at 91 nodes: 91 columns (x) by 31 lines (y) of 0.67 m, both commands.
    let s = tmp("long.json");
    std::fs::write(
        &s,
        r#"{"world":[60,20],"start":[2,10],"goal":[55,10],"obstacles":[[30,10]]}"#,
    )
    .unwrap();
    let csv = tmp("long-t.csv");
    let summary = neurohjr_json(&[
        &"solve",
        &"--nodes",
        &"91",
        &"--scenario",
        &s,
        &"--out",
        &csv,
    ]);
    assert_eq!(
        (summary["nx"].as_u64(), summary["ny"].as_u64()),
        (Some(91), Some(31))
    );
    let shape = |path: &std::path::Path| {
        let text = std::fs::read_to_string(path).unwrap();
        let cols: Vec<usize> = text.lines().map(|l| l.split(',').count()).collect();
        (
            cols.len(),
            cols.iter().copied().max().unwrap_or(0),
            cols.iter().copied().min().unwrap_or(0),
        )
    };
    assert_eq!(shape(&csv), (31, 91, 91));
    let m = tmp("long-m.json");
    neurohjr_ok(&[
        &"train",
        &"--preset",
        &"interactive",
        &"--epochs",
        &"3",
        &"--scenario",
        &s,
        &"--out",
        &m,
    ]);
    let v = tmp("long-v.csv");
    neurohjr_ok(&[&"value", &"--nodes", &"91", &"--model", &m, &"--out", &v]);
    assert_eq!(shape(&v), (31, 91, 91));
}
