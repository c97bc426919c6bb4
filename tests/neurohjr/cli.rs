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
    assert_eq!(r["shielded_steps"], 0, "{r}");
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
