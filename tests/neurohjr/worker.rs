//! The compute worker: the message protocol's JSON round trip, the engine's jobs (training to a
//! target, live retraining after an edit, superseded runs, a cancelled Monte Carlo) and the
//! native thread's error path.

use neurohjr::hjr::Method;
use neurohjr::pinn::{LossComponents, Preset, TrainConfig, Trainer};
use neurohjr::scenario::Scenario;
use neurohjr::sim::{ControllerKind, RolloutConfig, StraightController, rollout};
use neurohjr::worker::*;
use std::time::{Duration, Instant};

/// A small, fast training configuration.
fn small_cfg() -> TrainConfig {
    let mut c = TrainConfig::preset(Preset::Interactive);
    c.model.hidden = 24;
    c.sampling.n_collocation = 300;
    c.sampling.n_boundary = 200;
    c.batch = Some(128);
    c.value_warmup = 5;
    c
}

fn world(version: u64, s: &Scenario) -> ToWorker {
    ToWorker::World {
        world: Box::new(WorldSpec {
            version,
            scenario: s.clone(),
            config: small_cfg(),
        }),
        retrain: None,
    }
}

/// An engine on world 1 = `s` whose runs are made only when asked for.
fn engine_without_live_runs(s: &Scenario) -> Engine {
    let mut e = Engine::new();
    e.handle(world(1, s));
    e.handle(ToWorker::Runs(Box::new(RunSettings {
        live: false,
        ..RunSettings::default()
    })));
    e
}

/// Works until the engine is idle (or `limit` passes), collecting what it says.
fn drain(e: &mut Engine, limit: Duration) -> Vec<FromWorker> {
    let t0 = Instant::now();
    let mut out = Vec::new();
    while e.busy() && t0.elapsed() < limit {
        out.extend(e.work(20.0));
    }
    out.extend(e.work(1.0));
    assert!(!e.busy(), "still busy after {limit:?}");
    out
}

#[test]
fn every_message_round_trips_through_json() {
    let s = Scenario::builtin("scenario-1").unwrap();
    let w = Trainer::new(&s, small_cfg(), None)
        .unwrap()
        .weights()
        .unwrap();
    // A run in a world without obstacles: its clearance is +∞, which JSON writes as null.
    let open = Scenario::default();
    let mut straight = StraightController {
        dynamics: Default::default(),
    };
    let rec = rollout(
        &open,
        open.start,
        None,
        &mut straight,
        &RolloutConfig::default(),
    );
    assert!(rec.metrics.min_clearance_m.is_infinite());
    let to = vec![
        world(3, &s),
        ToWorker::Config(Box::new(small_cfg())),
        ToWorker::Train { until: 10 },
        ToWorker::Pause,
        ToWorker::Step { n: 2 },
        ToWorker::Reset,
        ToWorker::Weights(Box::new(w.clone())),
        ToWorker::Runs(Box::default()),
        ToWorker::RunNow,
        ToWorker::MonteCarlo { runs: 4 },
        ToWorker::SensorSweep {
            radii: vec![3.0, 7.0],
        },
        ToWorker::Cancel,
        ToWorker::GridT { nodes: 46 },
        ToWorker::Panic,
    ];
    for m in to {
        let back = ToWorker::from_json(&m.to_json()).unwrap();
        assert_eq!(back, m);
    }
    let from = vec![
        FromWorker::Ready,
        FromWorker::Progress {
            world: 2,
            epoch: 7,
            target: 9,
            training: true,
            losses: vec![LossComponents {
                total: 1.5,
                pde: 0.25,
                value: 1.0,
                obstacle: 0.5,
                goal: -0.25,
            }],
            epochs_per_s: 12.5,
            step_ms: 8.0,
            nan_restored: false,
        },
        FromWorker::Snapshot {
            world: 2,
            weights: Box::new(w),
            field: NetField {
                nx: 2,
                ny: 2,
                v: vec![0.5, -1.0, 2.0, 3.0],
                u: vec![[1.0, 0.0]; 4],
            },
        },
        FromWorker::Trained { epochs: 9 },
        FromWorker::Run {
            world: 2,
            weights_epoch: Some(9),
            kind: ControllerKind::Straight,
            live: true,
            record: Box::new(rec.clone()),
        },
        FromWorker::GridT {
            world: 2,
            nx: 3,
            ny: 2,
            values: vec![Some(1.5), None, Some(0.0), Some(2.0), None, Some(3.0)],
        },
        FromWorker::MonteCarlo {
            world: 2,
            runs: 3,
            results: vec![McRun {
                start: [1.0, 1.5],
                neurohjr: None,
                hjr: rec.metrics.clone(),
            }],
            seconds: 0.5,
        },
        FromWorker::Sweep {
            world: 2,
            rows: vec![SweepRow {
                radius: 3.0,
                kind: ControllerKind::Hjr,
                metrics: rec.metrics.clone(),
            }],
        },
        FromWorker::Error {
            message: "x".into(),
            fatal: true,
        },
    ];
    for m in from {
        let back = FromWorker::from_json(&m.to_json()).unwrap();
        assert_eq!(back, m);
    }
    // Hostile text is an error, not a panic.
    for bad in [
        "",
        "{",
        "[]",
        "{\"world\":1}",
        "\"panic\"x",
        "{\"train\":{\"until\":-1}}",
    ] {
        assert!(ToWorker::from_json(bad).is_err(), "{bad}");
    }
}

#[test]
fn training_reaches_its_target_and_an_edit_retrains_from_the_weights() {
    let s = Scenario::builtin("scenario-1").unwrap();
    let mut e = Engine::new();
    e.handle(world(1, &s));
    e.handle(ToWorker::Train { until: 30 });
    let out = drain(&mut e, Duration::from_secs(120));
    let losses: usize = out
        .iter()
        .map(|m| match m {
            FromWorker::Progress { losses, .. } => losses.len(),
            _ => 0,
        })
        .sum();
    assert_eq!(losses, 30, "every epoch's loss reported once");
    assert!(out.contains(&FromWorker::Trained { epochs: 30 }));
    let last_field = out.iter().rev().find_map(|m| match m {
        FromWorker::Snapshot { field, weights, .. } => Some(([field.nx, field.ny], weights.epochs)),
        _ => None,
    });
    // The square world's field is FIELD_IDLE a side.
    assert_eq!(last_field, Some(([FIELD_IDLE, FIELD_IDLE], 30)));
    assert_eq!(e.epoch(), 30);

    // A committed edit: a new world with a retrain budget continues from epoch 30, and a live
    // NeuroHJR run on the retrained weights comes back for the new world only.
    let mut moved = s.clone();
    moved.obstacles[0][0] += 2.0;
    e.handle(ToWorker::World {
        world: Box::new(WorldSpec {
            version: 2,
            scenario: moved,
            config: small_cfg(),
        }),
        retrain: Some(20),
    });
    assert!(e.is_training());
    let out = drain(&mut e, Duration::from_secs(120));
    assert!(out.contains(&FromWorker::Trained { epochs: 50 }));
    let nn_runs: Vec<(u64, Option<usize>)> = out
        .iter()
        .filter_map(|m| match m {
            FromWorker::Run {
                world,
                kind: ControllerKind::NeuroHjr,
                weights_epoch,
                ..
            } => Some((*world, *weights_epoch)),
            _ => None,
        })
        .collect();
    assert!(!nn_runs.is_empty());
    assert!(nn_runs.iter().all(|(w, _)| *w == 2), "{nn_runs:?}");
    assert_eq!(
        nn_runs.last().unwrap().1,
        Some(50),
        "the last run drives the final weights"
    );
    // The grid HJR's route was recomputed for the edited world.
    assert!(out.iter().any(|m| matches!(
        m,
        FromWorker::Run {
            world: 2,
            kind: ControllerKind::Hjr,
            ..
        }
    )));
}

#[test]
fn an_edit_supersedes_the_runs_of_the_old_world() {
    let s = Scenario::builtin("scenario-2").unwrap();
    let mut e = Engine::new();
    e.handle(world(1, &s));
    // The level-set HJR replans for seconds: it is still running after the first slice.
    e.handle(ToWorker::Runs(Box::new(RunSettings {
        controllers: vec![ControllerKind::Hjr],
        hjr_method: Method::Levelset,
        live: false,
        ..RunSettings::default()
    })));
    e.handle(ToWorker::RunNow);
    let first = e.work(5.0);
    assert!(e.busy(), "the run should still be under way: {first:?}");
    let mut moved = s.clone();
    moved.obstacles.pop();
    e.handle(world(2, &moved));
    e.handle(ToWorker::RunNow);
    let out = drain(&mut e, Duration::from_secs(300));
    let worlds: Vec<u64> = out
        .iter()
        .filter_map(|m| match m {
            FromWorker::Run { world, .. } => Some(*world),
            _ => None,
        })
        .collect();
    assert_eq!(worlds, vec![2], "only the new world's run comes back");
}

#[test]
fn a_cancelled_monte_carlo_stops() {
    let s = Scenario::builtin("scenario-1").unwrap();
    let mut e = engine_without_live_runs(&s);
    e.handle(ToWorker::MonteCarlo { runs: 200 });
    let mut got = 0;
    for _ in 0..3 {
        for m in e.work(5.0) {
            if let FromWorker::MonteCarlo { results, runs, .. } = m {
                assert_eq!(runs, 200);
                got += results.len();
            }
        }
    }
    assert!(got >= 1, "some runs were made");
    e.handle(ToWorker::Cancel);
    assert!(!e.busy());
    assert!(e.work(50.0).is_empty());
    assert!(got < 200);
}

#[test]
fn the_grid_layer_follows_the_edits() {
    let s = Scenario::builtin("scenario-1").unwrap();
    let mut e = engine_without_live_runs(&s);
    e.handle(ToWorker::GridT { nodes: 46 });
    let out = drain(&mut e, Duration::from_secs(60));
    let t1 = out.iter().find_map(|m| match m {
        FromWorker::GridT {
            world: 1,
            nx,
            ny,
            values,
        } => Some((*nx, *ny, values.clone())),
        _ => None,
    });
    let (nx, ny, v1) = t1.expect("a T layer for world 1");
    // The square world's grid is square, 46 nodes a side.
    assert_eq!((nx, ny), (46, 46));
    assert_eq!(v1.len(), nx * ny);
    // Nodes inside unsafe discs are infinite (None); T ≥ 0 elsewhere.
    assert!(v1.iter().any(Option::is_none));
    assert!(v1.iter().flatten().all(|t| *t >= 0.0));
    e.handle(world(2, &Scenario::default()));
    let out = drain(&mut e, Duration::from_secs(60));
    let v2 = out.iter().find_map(|m| match m {
        FromWorker::GridT {
            world: 2, values, ..
        } => Some(values.clone()),
        _ => None,
    });
    let v2 = v2.expect("recomputed for world 2");
    assert!(
        v2.iter().all(Option::is_some),
        "no obstacles: T finite everywhere"
    );
}

#[test]
fn a_panic_in_the_thread_worker_is_reported_and_a_new_one_works() {
    let w = ThreadWorker::spawn(|| {}).unwrap();
    assert!(w.send(ToWorker::Panic));
    let t0 = Instant::now();
    let mut fatal = None;
    while fatal.is_none() && t0.elapsed() < Duration::from_secs(20) {
        let (msgs, _) = w.receive();
        fatal = msgs.into_iter().find_map(|m| match m {
            FromWorker::Error {
                message,
                fatal: true,
            } => Some(message),
            _ => None,
        });
        std::thread::sleep(Duration::from_millis(10));
    }
    let msg = fatal.expect("a fatal error message");
    assert!(msg.contains("deliberate panic"), "{msg}");
    // The channel is closed afterwards.
    std::thread::sleep(Duration::from_millis(50));
    assert!(!w.receive().1);
    assert!(!w.send(ToWorker::Pause));

    // A new worker takes a world and answers.
    let w = ThreadWorker::spawn(|| {}).unwrap();
    w.send(world(1, &Scenario::default()));
    w.send(ToWorker::GridT { nodes: 10 });
    let t0 = Instant::now();
    let mut got = false;
    while !got && t0.elapsed() < Duration::from_secs(20) {
        got = w
            .receive()
            .0
            .iter()
            .any(|m| matches!(m, FromWorker::GridT { world: 1, .. }));
        std::thread::sleep(Duration::from_millis(10));
    }
    assert!(got);
}

#[test]
fn the_monte_carlo_panel_runs_report_s_monte_carlo() {
    // The worker's Monte Carlo on a built-in makes the same runs as `report::monte_carlo_run`
    // with the built-in's name (the perturbation's salt), as `reproduce` does.
    use neurohjr::report::{McMethod, ReproduceConfig, monte_carlo_run, world_name};
    let s = Scenario::builtin("scenario-3").unwrap();
    assert_eq!(world_name(&s), "scenario-3");
    let mut e = engine_without_live_runs(&s);
    e.handle(ToWorker::MonteCarlo { runs: 2 });
    let out = drain(&mut e, Duration::from_secs(120));
    let got: Vec<McRun> = out
        .into_iter()
        .flat_map(|m| match m {
            FromWorker::MonteCarlo { results, .. } => results,
            _ => Vec::new(),
        })
        .collect();
    assert_eq!(got.len(), 2);
    let cfg = ReproduceConfig {
        hjr_method: RunSettings::default().hjr_method,
        latency: neurohjr::report::LatencyMode::None,
        ..ReproduceConfig::default()
    };
    for (k, run) in got.iter().enumerate() {
        let rows = monte_carlo_run(
            "scenario-3",
            &s,
            None,
            None,
            &cfg,
            5.0,
            Default::default(),
            &[McMethod::NeuroHjr, McMethod::Hjr],
            k,
        );
        assert_eq!(rows.len(), 1, "no network: the grid HJR only");
        assert_eq!(rows[0].start, run.start);
        assert_eq!(rows[0].metrics.path_length_m, run.hjr.path_length_m);
        assert_eq!(rows[0].metrics.time_s, run.hjr.time_s);
        assert!(run.neurohjr.is_none());
    }
}
