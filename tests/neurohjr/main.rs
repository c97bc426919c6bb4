//! Integration tests, one module per library module.

#[cfg(feature = "app")]
mod app;
mod cli;
mod dynamics;
mod hjr;
mod names;
mod pinn;
mod props;
mod report;
mod scenario;
mod share;
mod sim;
mod worker;

/// Runs the `neurohjr` binary with `args`, asserts that it succeeded (showing its stderr when
/// not) and returns its standard output.
pub fn neurohjr_ok(args: &[&dyn AsRef<std::ffi::OsStr>]) -> Vec<u8> {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_neurohjr"))
        .args(args.iter().map(|a| a.as_ref()))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "neurohjr {:?}: {}",
        args.iter().map(|a| a.as_ref()).collect::<Vec<_>>(),
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout
}

/// [`neurohjr_ok`], its output parsed as one JSON value.
pub fn neurohjr_json(args: &[&dyn AsRef<std::ffi::OsStr>]) -> serde_json::Value {
    serde_json::from_slice(&neurohjr_ok(args)).unwrap()
}

/// Twelve unsafe discs (radius 3) on a circle of radius 6 around the goal (25, 25): they overlap,
/// so the goal is unreachable from outside the ring.
pub fn ringed_goal() -> neurohjr::Scenario {
    let goal = [25.0, 25.0];
    let obstacles: Vec<[f64; 2]> = (0..12)
        .map(|k| {
            let a = k as f64 / 12.0 * std::f64::consts::TAU;
            [goal[0] + 6.0 * a.cos(), goal[1] + 6.0 * a.sin()]
        })
        .collect();
    neurohjr::Scenario {
        goal,
        obstacles,
        ..neurohjr::Scenario::default()
    }
}
