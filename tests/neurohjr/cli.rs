//! The command line: exit codes, output formats.

use std::process::Command;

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
    let st = bin()
        .args(["scenario", "--builtin", "scenario-1", "--out"])
        .arg(&s)
        .status()
        .unwrap();
    assert!(st.success());
    let csv = tmp("s1.csv");
    let out = bin()
        .args(["solve", "--method", "sweep", "--nodes", "91", "--scenario"])
        .arg(&s)
        .arg("--out")
        .arg(&csv)
        .output()
        .unwrap();
    assert!(out.status.success());
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(summary["method"], "sweep");
    assert_eq!(summary["nodes"], 91);
    assert!(summary["seconds"].as_f64().unwrap() >= 0.0);
    assert!(summary["value_at_start"].as_f64().unwrap() > 38.0);
    let text = std::fs::read_to_string(&csv).unwrap();
    assert_eq!(text.lines().count(), 91);
    assert!(text.contains("inf"));
    let out = bin()
        .args([
            "simulate",
            "--controller",
            "hjr",
            "--method",
            "sweep",
            "--json",
            "--scenario",
        ])
        .arg(&s)
        .output()
        .unwrap();
    assert!(out.status.success());
    let m: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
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
    let out = bin()
        .args([
            "simulate",
            "--controller",
            "straight",
            "--json",
            "--scenario",
        ])
        .arg(&s)
        .output()
        .unwrap();
    let m: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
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
}

#[test]
fn train_value_and_simulate_with_a_model() {
    let s = tmp("train-s1.json");
    assert!(
        bin()
            .args(["scenario", "--builtin", "scenario-1", "--out"])
            .arg(&s)
            .status()
            .unwrap()
            .success()
    );
    let m = tmp("m1.json");
    let out = bin()
        .args([
            "train",
            "--preset",
            "interactive",
            "--epochs",
            "20",
            "--scenario",
        ])
        .arg(&s)
        .arg("--out")
        .arg(&m)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let w = neurohjr::pinn::PinnWeights::from_json(&std::fs::read_to_string(&m).unwrap()).unwrap();
    assert_eq!(w.epochs, 20);
    let csv = tmp("v1.csv");
    let out = bin()
        .args(["value", "--nodes", "50", "--model"])
        .arg(&m)
        .arg("--out")
        .arg(&csv)
        .output()
        .unwrap();
    assert!(out.status.success());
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
    let out = bin()
        .args(["simulate", "--controller", "neurohjr", "--json", "--model"])
        .arg(&m)
        .arg("--scenario")
        .arg(&s)
        .output()
        .unwrap();
    assert!(out.status.success());
    let r: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(r["steps"].as_u64().unwrap() > 0);
    // With the safety check (default) a barely trained network still never enters an unsafe
    // disc (the sensor is exact here); without it the check never fires.
    assert_eq!(r["violated"], false, "{r}");
    let out = bin()
        .args(["simulate", "--controller", "neurohjr", "--json"])
        .arg("--no-safety-check")
        .arg("--model")
        .arg(&m)
        .arg("--scenario")
        .arg(&s)
        .output()
        .unwrap();
    assert!(out.status.success());
    let r: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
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
