//! Sensor, controllers and rollout metrics.

use neurohjr::hjr::Method;
use neurohjr::scenario::Scenario;
use neurohjr::sim::*;

#[test]
fn sensor_reveals_within_range_and_remembers() {
    let obs = [[10.0, 0.0], [30.0, 0.0]];
    let mut s = Sensor::new(5.0, 2);
    assert!(!s.sense([0.0, 0.0], &obs, 3.0)); // 10 − 3 = 7 > 5
    assert!(s.sense([2.5, 0.0], &obs, 3.0)); // 7.5 − 3 = 4.5
    assert_eq!(s.seen().collect::<Vec<_>>(), vec![0]);
    assert!(!s.sense([0.0, 0.0], &obs, 3.0));
    assert_eq!(s.seen().count(), 1);
}

/// The straight-line controller from the start with the default settings.
fn straight_run(s: &Scenario) -> neurohjr::sim::RunRecord {
    rollout(
        s,
        s.start,
        None,
        &mut StraightController::default(),
        &RolloutConfig::default(),
    )
}

#[test]
fn straight_line_is_exact_without_obstacles() {
    let s = Scenario::default();
    let rec = straight_run(&s);
    let m = &rec.metrics;
    assert!(m.reached && !m.collided && !m.violated);
    // Diagonal at |u| = √2: 39 m each way less the goal radius 0.5 m along the diagonal.
    let len = (39.0f64 * 2f64.sqrt()) - 0.5;
    assert!((m.path_length_m - len).abs() < 0.2, "{}", m.path_length_m);
    assert!((m.time_s - len / 2f64.sqrt()).abs() < 0.15, "{}", m.time_s);
}

#[test]
fn straight_line_collides_on_the_builtins_and_says_so() {
    let s = Scenario::builtin("scenario-1").unwrap();
    let rec = straight_run(&s);
    let m = &rec.metrics;
    assert!(m.collided && m.violated && !m.reached);
    assert_eq!(m.reason, Some(Reason::Collided));
    assert!(m.min_clearance_m < -1.0);
}

#[test]
fn hjr_controller_reaches_every_builtin_safely() {
    for name in neurohjr::scenario::BUILTIN_NAMES {
        let s = Scenario::builtin(name).unwrap();
        for method in [Method::Sweep, Method::Levelset] {
            let mut c = HjrController::new(
                HjrControllerSettings {
                    method,
                    ..Default::default()
                },
                Default::default(),
            );
            let rec = rollout(&s, s.start, None, &mut c, &RolloutConfig::default());
            let m = &rec.metrics;
            println!("{name} {method:?}: {m:?}");
            assert!(m.reached, "{name} {method:?}: {m:?}");
            assert!(!m.collided && !m.violated, "{name} {method:?}: {m:?}");
            assert!(m.min_clearance_m >= 0.0);
            assert!(m.replans >= 2, "it must replan as it senses obstacles");
            // Never faster than the obstacle-free optimum.
            let free =
                neurohjr::dynamics::chebyshev_time_to_disc(s.start, s.goal, s.goal_radius, 1.0);
            assert!(m.time_s >= free - 0.1);
            // The trace is continuous: no step longer than √2 · u_max · Δt.
            for w in rec.trace.windows(2) {
                let d = neurohjr::scenario::dist(w[0].p, w[1].p);
                assert!(d <= 2f64.sqrt() * 0.1 + 1e-9);
            }
            assert!((rec.trace.len() - 1) == m.steps);
        }
    }
}

#[test]
fn the_grid_policy_slides_along_a_rim_it_would_cut_instead_of_staying() {
    // `reproduce`'s Monte Carlo, scenario-3, run 23 (its perturbed start and sensed discs): the
    // grid HJR's descent at (30.93, 32.31) cuts the rim of the disc at (33.25, 34.11), the safe
    // ones of the nine box candidates all climb, and the plain fallback stayed there until the
    // 300 s timeout. With the ring of directions it slides along the rim and reaches the goal.
    use neurohjr::hjr::PolicySettings;
    use neurohjr::report::{ReproduceConfig, perturbation, salt};
    let name = "scenario-3";
    let s = Scenario::builtin(name).unwrap();
    let cfg = ReproduceConfig::default();
    let (start, sensed) = perturbation(&s, &cfg, salt(name), 23);
    let run = |ring: usize| {
        let settings = HjrControllerSettings {
            policy: PolicySettings {
                ring,
                ..Default::default()
            },
            ..Default::default()
        };
        let mut c = HjrController::new(settings, Default::default());
        let rc = RolloutConfig {
            sensor_range: 5.0,
            latency: Latency::Modeled(cfg.calibration.grid_s_per_unit),
            ..Default::default()
        };
        rollout(&s, start, Some(&sensed), &mut c, &rc)
    };
    let plain = run(0).metrics;
    println!("nine candidates: {plain:?}");
    assert!(
        !plain.reached,
        "the replay no longer stalls the plain policy: {plain:?}"
    );
    let rec = run(PolicySettings::default().ring);
    let m = &rec.metrics;
    println!("with the ring: {m:?}");
    assert!(m.reached && !m.collided, "{m:?}");
    // As fast as the other runs of the table (48.4 ± 0.4 s), and never deeper into the rim
    // than the plain policy went.
    assert!(m.time_s < 50.0, "{m:?}");
    assert!(m.min_clearance_m >= plain.min_clearance_m - 1e-9, "{m:?}");
    // Runs the ring must leave alone: taking a ring direction wherever none of the nine
    // candidates lowers T (not only where the fallback would stay) made these rock until the
    // timeout (305 m driven in 300 s).
    use neurohjr::pinn::SwitchRule;
    use neurohjr::report::{McMethod, monte_carlo_run};
    for (name, k) in [("scenario-1", 38), ("scenario-2", 25), ("scenario-3", 4)] {
        let s = Scenario::builtin(name).unwrap();
        let rows = monte_carlo_run(
            name,
            &s,
            None,
            None,
            &cfg,
            5.0,
            SwitchRule::Verge,
            &[McMethod::Hjr],
            k,
        );
        let m = &rows[0].metrics;
        assert!(m.reached && m.time_s < 50.0, "{name} run {k}: {m:?}");
    }
}

#[test]
fn unreachable_goal_ends_the_run_with_a_reason() {
    let s = crate::ringed_goal();
    let mut c = HjrController::new(
        HjrControllerSettings {
            method: Method::Sweep,
            ..Default::default()
        },
        Default::default(),
    );
    let cfg = RolloutConfig {
        sensor_range: 100.0,
        ..Default::default()
    };
    let rec = rollout(&s, s.start, None, &mut c, &cfg);
    assert!(!rec.metrics.reached);
    assert_eq!(rec.metrics.reason, Some(Reason::Unreachable));
}

#[test]
fn modelled_latency_adds_hold_time() {
    let s = Scenario::builtin("scenario-2").unwrap();
    let mk = || {
        HjrController::new(
            HjrControllerSettings {
                method: Method::Sweep,
                ..Default::default()
            },
            Default::default(),
        )
    };
    let base = rollout(&s, s.start, None, &mut mk(), &RolloutConfig::default());
    let cfg = RolloutConfig {
        latency: Latency::Modeled(1e-5),
        ..Default::default()
    };
    let slow = rollout(&s, s.start, None, &mut mk(), &cfg);
    assert!(slow.metrics.hold_s > 0.0);
    assert!(slow.metrics.reached);
    let motion = slow.metrics.steps as f64 * 0.1;
    assert!((slow.metrics.time_s - motion - slow.metrics.hold_s).abs() < 1e-9);
    assert!(slow.trace.iter().any(|t| t.mode == Mode::Hold));
    assert!(base.metrics.hold_s == 0.0);
}

#[test]
fn a_rollout_in_slices_is_the_rollout_in_one_go() {
    use neurohjr::sim::{HjrController, HjrControllerSettings, Rollout, RunEvent};
    let s = Scenario::builtin("scenario-1").unwrap();
    let cfg = RolloutConfig::default();
    let settings = HjrControllerSettings {
        method: neurohjr::hjr::Method::Sweep,
        ..Default::default()
    };
    let mut c = HjrController::new(settings, Default::default());
    let whole = rollout(&s, s.start, None, &mut c, &cfg);
    let mut c = HjrController::new(settings, Default::default());
    let mut r = Rollout::new(&s, s.start, None, &mut c, &cfg);
    let mut slices = 0;
    while !r.advance(&mut c, 7) {
        slices += 1;
    }
    assert!(slices > 10);
    let sliced = r.finish();
    // Everything but the measured compute time is the same.
    assert_eq!(sliced.trace, whole.trace);
    assert_eq!(sliced.events, whole.events);
    assert_eq!(sliced.metrics.time_s, whole.metrics.time_s);
    assert_eq!(sliced.metrics.replans, whole.metrics.replans);
    // Each obstacle is sensed at most once, when its unsafe disc is within range of the vehicle,
    // and each sensing that revealed something new is followed by a replan at that time.
    let rd = s.unsafe_radius();
    let mut seen = vec![false; s.obstacles.len()];
    for e in &whole.events {
        if let RunEvent::Sensed { t, obstacle } = e {
            assert!(!seen[*obstacle]);
            seen[*obstacle] = true;
            let at = whole
                .trace
                .iter()
                .find(|st| (st.t - t).abs() < 1e-9)
                .expect("a trace step at the sensing time");
            let d = neurohjr::scenario::dist(at.p, s.obstacles[*obstacle]) - rd;
            assert!(d <= cfg.sensor_range + 1e-9, "sensed at {d} m");
            assert!(
                whole
                    .events
                    .iter()
                    .any(|r| matches!(r, RunEvent::Replan { t: tr, .. } if (tr - t).abs() < 1e-9)),
                "no replan after sensing at {t}"
            );
        }
    }
    assert_eq!(
        whole
            .events
            .iter()
            .filter(|e| matches!(e, RunEvent::Replan { .. }))
            .count(),
        whole.metrics.replans
    );
}

#[test]
fn a_large_world_replans_on_a_bounded_grid() {
    // 1000 m × 1000 m (the largest world allowed) at 0.5 m would be 2001² nodes a replan; the
    // controller coarsens to MAX_REPLAN_NODES² nodes and still reaches the goal.
    use neurohjr::sim::{HjrController, HjrControllerSettings, MAX_REPLAN_NODES};
    let s = Scenario {
        world: [1000.0, 1000.0],
        start: [10.0, 10.0],
        goal: [60.0, 40.0],
        obstacles: vec![[35.0, 25.0]],
        ..Scenario::default()
    };
    s.validate().unwrap();
    let settings = HjrControllerSettings {
        method: neurohjr::hjr::Method::Sweep,
        ..Default::default()
    };
    let mut c = HjrController::new(settings, Default::default());
    // The modelled latency at 1 s per work unit makes the hold time the work done.
    let cfg = RolloutConfig {
        latency: neurohjr::sim::Latency::Modeled(1.0),
        max_time: 1e12,
        ..RolloutConfig::default()
    };
    let rec = rollout(&s, s.start, None, &mut c, &cfg);
    assert!(
        rec.metrics.reached && !rec.metrics.collided,
        "{:?}",
        rec.metrics
    );
    assert!(rec.metrics.replans >= 1);
    // Node updates per replan: a few dozen sweeps over MAX² nodes at most (a 2001² grid would
    // need more than that in its first four sweeps).
    let per_replan = rec.metrics.hold_s / rec.metrics.replans as f64;
    let bound = 50.0 * (MAX_REPLAN_NODES * MAX_REPLAN_NODES) as f64;
    assert!(per_replan <= bound, "{per_replan} node updates a replan");
}

#[test]
fn records_written_under_the_old_safety_check_names_still_load() {
    // One name now: the safety check, its mode `safety_check`, its count `safety_check_steps`.
    let metrics = straight_run(&Scenario::default()).metrics;
    let json = serde_json::to_value(&metrics).expect("metrics serialise");
    assert_eq!(json["safety_check_steps"], 0, "{json}");
    for old in ["vetoed_steps", "shielded_steps"] {
        let mut obj = json.as_object().expect("an object").clone();
        obj.remove("safety_check_steps");
        obj.insert(old.into(), 7.into());
        let m: Metrics = serde_json::from_value(obj.into()).expect("the old name loads");
        assert_eq!(m.safety_check_steps, 7, "{old}");
    }
    let mode = serde_json::to_string(&Mode::SafetyCheck).expect("mode serialises");
    assert_eq!(mode, "\"safety_check\"");
    for name in ["\"safety_check\"", "\"vetoed\"", "\"shield\""] {
        let m: Mode = serde_json::from_str(name).expect("the mode loads");
        assert_eq!(m, Mode::SafetyCheck, "{name}");
    }
}

#[test]
fn a_replan_grid_has_square_cells_within_a_node_budget() {
    use neurohjr::hjr::Grid;
    // The paper's world at 0.5 m: 91 a side, as always.
    assert_eq!(replan_nodes([45.0, 45.0], 0.5), 91);
    // A corridor keeps its 0.5 m cells along both sides (801 × 41), a 1 m world gets 21 nodes
    // (the square count gave 3, and the goal was unreachable from the start), and no world
    // needs more than MAX_REPLAN_NODES² nodes.
    let g = Grid::uniform([400.0, 20.0], replan_nodes([400.0, 20.0], 0.5));
    assert_eq!((g.nx, g.ny), (801, 41));
    assert_eq!(replan_nodes([1.0, 1.0], 0.5), 21);
    let budget = MAX_REPLAN_NODES * MAX_REPLAN_NODES;
    for world in [
        [1000.0, 1000.0],
        [1000.0, 50.0],
        [50.0, 1000.0],
        [700.0, 300.0],
    ] {
        let g = Grid::uniform(world, replan_nodes(world, 0.5));
        assert!(g.len() <= budget, "{world:?}: {g:?}");
        assert!(
            g.len() >= budget * 9 / 10,
            "{world:?}: coarser than it needs, {g:?}"
        );
        assert!(
            (g.hx - g.hy).abs() <= 0.05 * g.hx.max(g.hy),
            "{world:?}: {g:?}"
        );
    }
}

#[test]
fn the_time_limit_grows_with_the_world_and_a_corridor_run_reaches() {
    // 300 s in the paper's world (and in any smaller one), × (W + H) / 90 m beyond.
    let cfg = RolloutConfig::default();
    assert_eq!(cfg.time_limit([45.0, 45.0]), 300.0);
    assert_eq!(cfg.time_limit([5.0, 5.0]), 300.0);
    assert!((cfg.time_limit([400.0, 20.0]) - 1400.0).abs() < 1e-9);
    // A 400 m corridor takes ≈ 400 s: past the paper's 300 s, inside its own limit. The grid
    // HJR drives it round three discs (its replans on 801 × 41 nodes; on the square count's
    // 401 × 401 thin cells a level-set replan took ≈ 70 s).
    let s = Scenario {
        world: [400.0, 20.0],
        start: [2.0, 10.0],
        goal: [398.0, 10.0],
        obstacles: vec![[100.0, 10.0], [200.0, 8.0], [300.0, 12.0]],
        ..Scenario::default()
    };
    s.validate().unwrap();
    let settings = HjrControllerSettings {
        method: Method::Sweep,
        ..Default::default()
    };
    let mut c = HjrController::new(settings, Default::default());
    let rec = rollout(&s, s.start, None, &mut c, &cfg);
    assert!(
        rec.metrics.reached && !rec.metrics.violated,
        "{:?}",
        rec.metrics
    );
    assert!(rec.metrics.time_s > 300.0, "{:?}", rec.metrics);
    let c = c.value().expect("a plan").grid;
    assert_eq!((c.nx, c.ny), (801, 41));
}

#[test]
fn the_grid_hjr_reaches_the_goal_of_a_one_metre_world() {
    // R 0.1 m, δ 0.05 m, one disc on the diagonal: the 3 × 3 replan grid of a square count at
    // 0.5 m called the goal unreachable at the start; 21 × 21 nodes drive round the disc.
    let s = Scenario {
        world: [1.0, 1.0],
        start: [0.1, 0.1],
        goal: [0.9, 0.9],
        goal_radius: 0.05,
        obstacle_radius: 0.1,
        safety_margin: 0.05,
        obstacles: vec![[0.5, 0.5]],
    };
    s.validate().unwrap();
    for method in [Method::Sweep, Method::Levelset] {
        let settings = HjrControllerSettings {
            method,
            ..Default::default()
        };
        let mut c = HjrController::new(settings, Default::default());
        let rec = rollout(&s, s.start, None, &mut c, &RolloutConfig::default());
        assert!(
            rec.metrics.reached && !rec.metrics.violated,
            "{method:?}: {:?}",
            rec.metrics
        );
    }
}

#[test]
fn a_route_along_the_world_s_edge_stays_in_the_world() {
    // Corner to corner round a central disc: the grid HJR drives the last metres along the edge
    // x = 45, where hundreds of 0.1 s steps leave x = 45 + 3.7e-13. That is the world's edge,
    // not outside it (`left_world` said it had left before `Scenario::within`).
    let s = Scenario {
        start: [0.0, 0.0],
        goal: [45.0, 45.0],
        obstacles: vec![[22.5, 22.5]],
        ..Scenario::default()
    };
    s.validate().unwrap();
    let mut c = HjrController::new(HjrControllerSettings::default(), Default::default());
    let rec = rollout(&s, s.start, None, &mut c, &RolloutConfig::default());
    assert!(
        rec.metrics.reached && !rec.metrics.violated,
        "{:?}",
        rec.metrics
    );
    assert!(!rec.metrics.left_world, "{:?}", rec.metrics);
    assert!(rec.trace.iter().all(|t| s.within(t.p)));
    // The tolerance is rounding's, no more.
    let edge = neurohjr::scenario::EDGE_TOLERANCE;
    assert!(s.within([45.0 + 0.5 * edge, 0.0]) && s.within([-0.5 * edge, 45.0]));
    assert!(!s.within([45.0 + 1e-6, 10.0]) && !s.within([10.0, -1e-6]));
    assert!(!s.within([f64::NAN, 1.0]));
}

#[test]
fn a_disc_sensed_from_inside_is_left_rather_than_held_in() {
    // A sensor range under a step (ρ 0 or 0.1 m, a step 0.14 m on the diagonal) senses a disc
    // only once the vehicle is in its safety margin. Every step from there was refused (no step
    // from inside keeps out) and the grid HJR held still until the limit (ρ 0.1 m: 285 s on one
    // spot), or, deeper in, where T is ∞ all round, called the goal unreachable (ρ 0, level set).
    // Now it steps out, no deeper, and goes on: scenario-2 is reached by both methods, inside
    // the margin but never in a body.
    let s = Scenario::builtin("scenario-2").unwrap();
    for method in [Method::Levelset, Method::Sweep] {
        for rho in [0.0, 0.1] {
            let settings = HjrControllerSettings {
                method,
                ..Default::default()
            };
            let mut c = HjrController::new(settings, Default::default());
            let cfg = RolloutConfig {
                sensor_range: rho,
                ..RolloutConfig::default()
            };
            let rec = rollout(&s, s.start, None, &mut c, &cfg);
            let m = &rec.metrics;
            assert!(m.reached && !m.collided, "{method:?} ρ {rho}: {m:?}");
            assert!(m.time_s < 50.0, "{method:?} ρ {rho}: {m:?}");
        }
    }
}

/// A test controller: a fixed function of the position (and the map), like the real ones.
struct FieldController<F: FnMut(neurohjr::scenario::Point) -> neurohjr::scenario::Point>(F);

impl<F: FnMut(neurohjr::scenario::Point) -> neurohjr::scenario::Point> Controller
    for FieldController<F>
{
    fn name(&self) -> &str {
        "field"
    }
    fn reset(&mut self) {}
    fn control(&mut self, obs: &Observation<'_>) -> ControlOutput {
        ControlOutput::simple((self.0)(obs.position), Mode::Neural)
    }
}

/// The time of a run's first "sensed" event.
pub(crate) fn first_sensed(rec: &neurohjr::sim::RunRecord) -> Option<f64> {
    rec.events.iter().find_map(|e| match e {
        RunEvent::Sensed { t, .. } => Some(*t),
        _ => None,
    })
}

#[test]
fn a_run_that_goes_round_a_loop_ends_early_as_looping() {
    // Round a circle of radius 4 m about (20, 20) at 1 m/s: a lap is 25 s, so the run comes
    // back to its first cells after one lap and ends there, not at the 300 s limit.
    let s = Scenario::default();
    let c = [20.0, 20.0];
    let mut ctrl = FieldController(|p: [f64; 2]| {
        let (dx, dy) = (p[0] - c[0], p[1] - c[1]);
        let r = dx.hypot(dy).max(1e-9);
        // The tangent, and a pull back onto the circle.
        let k = (4.0 - r) / r;
        [-dy / r + k * dx, dx / r + k * dy]
    });
    let rec = rollout(&s, [24.0, 20.0], None, &mut ctrl, &RolloutConfig::default());
    let m = &rec.metrics;
    assert_eq!(m.reason, Some(Reason::Looping), "{m:?}");
    assert!(!m.reached);
    assert!(m.time_s > 20.0 && m.time_s < 40.0, "{m:?}");
    // A new obstacle sensed on the way forgets the visits: the same loop beside a disc that
    // the sensor reveals during the first lap still ends, one lap after the sensing.
    let t = Scenario {
        obstacles: vec![[20.0, 29.0]],
        ..Scenario::default()
    };
    let rc = RolloutConfig {
        sensor_range: 3.0,
        ..RolloutConfig::default()
    };
    let rec = rollout(&t, [24.0, 20.0], None, &mut ctrl, &rc);
    let sensed_at = first_sensed(&rec).expect("the disc is sensed on the lap");
    assert_eq!(rec.metrics.reason, Some(Reason::Looping));
    assert!(rec.metrics.time_s > sensed_at + 20.0, "{:?}", rec.metrics);
}

#[test]
fn a_vehicle_that_stops_ends_early_as_stalled_and_a_slow_one_does_not() {
    let s = Scenario::default();
    let rec = rollout(
        &s,
        s.start,
        None,
        &mut FieldController(|_| [0.0, 0.0]),
        &RolloutConfig::default(),
    );
    assert_eq!(rec.metrics.reason, Some(Reason::Stalled));
    assert!((rec.metrics.time_s - STALL_STEPS as f64 * 0.1).abs() < 1e-9);
    // At 0.1 m/s towards the goal (1 cm a step, many steps in each cell) it neither stalls nor
    // loops: it is still on its way at the limit.
    let rc = RolloutConfig {
        max_time: 60.0,
        ..RolloutConfig::default()
    };
    let mut slow = FieldController(|_| [0.1, 0.1]);
    let rec = rollout(&s, s.start, None, &mut slow, &rc);
    assert_eq!(
        rec.metrics.reason,
        Some(Reason::Timeout),
        "{:?}",
        rec.metrics
    );
}

#[test]
fn a_vehicle_that_wanders_without_coming_closer_ends_early_as_no_progress() {
    // Round the goal at 1 m/s, 30 m from it: a lap (188 s) is far longer than the progress
    // window, so the run neither stalls nor loops, and never comes 0.5 m closer than its best.
    let s = Scenario::default();
    let g = s.goal;
    let mut ctrl = FieldController(move |p: [f64; 2]| {
        let r = [p[0] - g[0], p[1] - g[1]];
        let n = r[0].hypot(r[1]).max(1e-9);
        [-r[1] / n, r[0] / n]
    });
    let start = [g[0] - 30.0, g[1]];
    // The run ends as "no progress" one progress window after `t0`.
    let ends_a_window_after = |rec: &neurohjr::sim::RunRecord, t0: f64| {
        assert_eq!(
            rec.metrics.reason,
            Some(Reason::NoProgress),
            "{:?}",
            rec.metrics
        );
        assert!(
            (rec.metrics.time_s - t0 - PROGRESS_S).abs() < 0.15,
            "from {t0}: {:?}",
            rec.metrics
        );
    };
    let rec = rollout(&s, start, None, &mut ctrl, &RolloutConfig::default());
    ends_a_window_after(&rec, 0.0);
    // Each newly sensed obstacle restarts the window: one disc on the circle, sensed partway
    // round, ends the run a whole window after its sensing.
    let at = [g[0] - 30.0 * (0.5f64).cos(), g[1] - 30.0 * (0.5f64).sin()];
    let t = Scenario {
        obstacles: vec![[at[0] - 4.0, at[1] - 4.0]],
        ..Scenario::default()
    };
    let rec = rollout(&t, start, None, &mut ctrl, &RolloutConfig::default());
    let sensed_at = first_sensed(&rec).expect("the disc is sensed on the way round");
    ends_a_window_after(&rec, sensed_at);
}
