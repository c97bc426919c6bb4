//! The PINN: tangent gradients against finite differences, losses, training, save/load.
use rayon::prelude::*;

use burn::tensor::{Device, Tensor, TensorData};
use neurohjr::pinn::*;
use neurohjr::scenario::Scenario;

fn small_cfg() -> TrainConfig {
    let mut cfg = TrainConfig::preset(Preset::Interactive);
    cfg.model.hidden = 32;
    cfg.sampling.n_collocation = 400;
    cfg.sampling.n_boundary = 300;
    cfg.batch = None;
    cfg.seed = 3;
    cfg
}

fn points(p: &[[f32; 2]], device: &Device) -> Tensor<2> {
    let flat: Vec<f32> = p.iter().flatten().copied().collect();
    Tensor::<2>::from_data(TensorData::new(flat, [p.len(), 2]), device)
}

fn col(t: Tensor<2>) -> Vec<f32> {
    t.into_data().try_into_vec::<f32>().unwrap()
}

#[test]
fn tangent_gradient_matches_finite_differences() {
    let device = Device::flex();
    let cfg = ModelConfig::default();
    let m = PinnModel::init(&cfg, 7, &device);
    let ps = [[3.0f32, 4.0], [20.0, 30.0], [44.0, 1.0], [22.5, 22.5]];
    let f = m.forward(points(&ps, &device), true);
    let vx = col(f.v_x.unwrap());
    let vy = col(f.v_y.unwrap());
    // Central differences in f64 of the plain-Rust forward (same weights, same recursion is not
    // used: only V).
    let w = PinnWeights::from_model(&m, cfg, String::new(), 0).unwrap();
    let h = 1e-2;
    for (k, p) in ps.iter().enumerate() {
        let p = [f64::from(p[0]), f64::from(p[1])];
        let fd_x = (w.eval([p[0] + h, p[1]]).1 - w.eval([p[0] - h, p[1]]).1) / (2.0 * h);
        let fd_y = (w.eval([p[0], p[1] + h]).1 - w.eval([p[0], p[1] - h]).1) / (2.0 * h);
        let scale = fd_x.abs().max(fd_y.abs()).max(1e-3);
        assert!(
            (f64::from(vx[k]) - fd_x).abs() / scale < 2e-2,
            "{k}: {} vs {fd_x}",
            vx[k]
        );
        assert!(
            (f64::from(vy[k]) - fd_y).abs() / scale < 2e-2,
            "{k}: {} vs {fd_y}",
            vy[k]
        );
        // The plain-Rust tangent recursion gives the same gradient as the graph.
        let (_, _, g) = w.eval_with_grad(p);
        assert!((g[0] - f64::from(vx[k])).abs() < 1e-4 * scale.max(1.0));
        assert!((g[1] - f64::from(vy[k])).abs() < 1e-4 * scale.max(1.0));
    }
}

#[test]
fn plain_forward_matches_burn() {
    let device = Device::flex();
    let cfg = ModelConfig::default();
    let m = PinnModel::init(&cfg, 1, &device);
    let w = PinnWeights::from_model(&m, cfg, String::new(), 0).unwrap();
    let ps = [[1.0f32, 1.0], [40.0, 40.0], [10.0, 33.0]];
    let f = m.forward(points(&ps, &device), false);
    let u = col(f.u);
    let v = col(f.v);
    for (k, p) in ps.iter().enumerate() {
        let (pu, pv) = w.eval([f64::from(p[0]), f64::from(p[1])]);
        assert!((pv - f64::from(v[k])).abs() < 1e-4, "{pv} vs {}", v[k]);
        assert!((pu[0] - f64::from(u[2 * k])).abs() < 1e-4);
        assert!((pu[1] - f64::from(u[2 * k + 1])).abs() < 1e-4);
        assert!(pu[0].abs() <= 1.0 && pu[1].abs() <= 1.0);
    }
}

#[test]
fn pde_loss_weight_gradient_matches_finite_differences() {
    // d L_PDE / d w for a few weights of the first and last hidden layers, by the one backward
    // through the tangent graph, against central differences of the loss (f32, so a loose 5 %).
    let s = Scenario::builtin("scenario-1").unwrap();
    let mut cfg = small_cfg();
    cfg.model.hidden = 16;
    cfg.weights = LossWeights {
        pde: 1.0,
        value: 0.0,
        obstacle: 0.0,
        goal: 0.0,
    };
    let t = Trainer::new(&s, cfg, None).unwrap();
    let w0 = t.weights().unwrap();
    let smp = sample(&s, &cfg.sampling, 9);
    let pde_of = |w: &PinnWeights| -> f64 {
        // Recompute L_PDE = mean((∇V·u)²) in f64 from the plain forward.
        let mut acc = 0.0;
        for p in smp.points.iter().take(64) {
            let (u, _, g) = w.eval_with_grad([f64::from(p[0]), f64::from(p[1])]);
            acc += (g[0] * u[0] + g[1] * u[1]).powi(2);
        }
        acc / 64.0
    };
    let device = Device::flex().autodiff();
    let model = w0.to_model(&device);
    let sub: Vec<[f32; 2]> = smp.points.iter().take(64).copied().collect();
    let f = model.forward(points(&sub, &device), true);
    let ux = f.u.clone().narrow(1, 0, 1);
    let uy = f.u.narrow(1, 1, 1);
    let loss = f
        .v_x
        .unwrap()
        .mul(ux)
        .add(f.v_y.unwrap().mul(uy))
        .square()
        .mean();
    let grads = loss.backward();
    for (layer, idx) in [(0usize, 3usize), (0, 20), (2, 5), (2, 100)] {
        let g = model.hidden[layer].w.val().grad(&grads).unwrap();
        let g = col(g)[idx];
        let h = 1e-2f32;
        let mut wp = w0.clone();
        wp.hidden[layer].w[idx] += h;
        let mut wm = w0.clone();
        wm.hidden[layer].w[idx] -= h;
        let fd = (pde_of(&wp) - pde_of(&wm)) / (2.0 * f64::from(h));
        let scale = fd.abs().max(1e-6);
        assert!(
            (f64::from(g) - fd).abs() / scale < 0.05,
            "layer {layer} w[{idx}]: backward {g} vs fd {fd}"
        );
    }
}

#[test]
fn training_lowers_the_losses_and_is_deterministic() {
    let s = Scenario::builtin("scenario-2").unwrap();
    let cfg = small_cfg();
    let mut a = Trainer::new(&s, cfg, None).unwrap();
    let first = a.step(1).loss;
    let last = a.step(150).loss;
    println!("first {first:?}\nlast {last:?}");
    assert!(last.total < first.total, "{first:?} -> {last:?}");
    assert!(last.value < first.value);
    assert!(last.goal < first.goal);
    let mut b = Trainer::new(&s, cfg, None).unwrap();
    b.step(151);
    assert_eq!(
        a.weights().unwrap(),
        b.weights().unwrap(),
        "same seed, same weights"
    );
    assert_eq!(a.history.len(), 151);
}

#[test]
fn weights_round_trip_through_json_and_warm_start() {
    let s = Scenario::builtin("scenario-3").unwrap();
    let cfg = small_cfg();
    let mut t = Trainer::new(&s, cfg, None).unwrap();
    t.step(20);
    let w = t.weights().unwrap();
    assert_eq!(w.scenario_hash, s.content_hash());
    assert_eq!(w.epochs, 20);
    let back = PinnWeights::from_json(&w.to_json()).unwrap();
    assert_eq!(w, back);
    for p in [[5.0, 5.0], [30.0, 12.0]] {
        assert_eq!(w.eval(p), back.eval(p));
    }
    // Warm start continues from the same weights.
    let t2 = Trainer::new(&s, cfg, Some(&back)).unwrap();
    assert_eq!(t2.weights().unwrap().hidden, w.hidden);
    assert_eq!(t2.epoch, 20);
    // Bad files are refused with a reason.
    assert!(PinnWeights::from_json("{").is_err());
    let mut broken = w.clone();
    broken.hidden[0].w.pop();
    assert!(PinnWeights::from_json(&broken.to_json()).is_err());
    let mut nan = w;
    nan.value.b[0] = f32::NAN;
    assert!(nan.validate().is_err());
}

#[test]
fn settings_are_validated() {
    let mut cfg = small_cfg();
    cfg.lr = 0.0;
    assert!(cfg.validate().is_err());
    let mut cfg = small_cfg();
    cfg.batch = Some(0);
    assert!(cfg.validate().is_err());
    let mut cfg = small_cfg();
    cfg.weights.goal = f64::NAN;
    assert!(cfg.validate().is_err());
    let mut cfg = small_cfg();
    cfg.model.depth = 0;
    assert!(Trainer::new(&Scenario::default(), cfg, None).is_err());
}

#[test]
fn sampling_follows_its_distribution() {
    let s = Scenario::builtin("scenario-1").unwrap();
    let cfg = SamplingConfig::default();
    let a = sample(&s, &cfg, 1);
    assert_eq!(a, sample(&s, &cfg, 1));
    assert_eq!(a.len(), 13_000);
    let rd = s.unsafe_radius();
    // The first N_c are in the safe region; the N_b boundary points sit near R_d.
    for p in &a.points[..8000] {
        let l = neurohjr::dynamics::unsafe_distance(
            [f64::from(p[0]), f64::from(p[1])],
            &s.obstacles,
            rd,
        );
        assert!(l >= 0.0);
    }
    let near: usize = a.points[8000..]
        .iter()
        .filter(|p| {
            let l = neurohjr::dynamics::unsafe_distance(
                [f64::from(p[0]), f64::from(p[1])],
                &s.obstacles,
                rd,
            );
            l.abs() < 1.0
        })
        .count();
    // |N(0, 0.5)| < 1 holds for 95 % of draws.
    assert!(near as f64 > 0.9 * 5000.0, "{near}");
    // V_true = max(l, −g): positive far from obstacles, negative inside unsafe discs.
    assert!(v_true(s.obstacles[0], &s, 10.0) < 0.0);
    assert!(v_true(s.goal, &s, 10.0) > 0.0);
}

#[test]
fn interactive_policy_reaches_scenario_1() {
    interactive_policy_reaches("scenario-1");
}

#[test]
fn interactive_policy_reaches_scenario_2() {
    interactive_policy_reaches("scenario-2");
}

#[test]
fn interactive_policy_reaches_scenario_3() {
    interactive_policy_reaches("scenario-3");
}

/// The interactive preset's policy, trained on the built-in `name`, reaches the goal with no
/// collision and no unsafe-disc violation, both with the one-step safety check (the default)
/// and with the network alone (measured 41.2 / 65.7 / 46.2 s on scenario-1 / 2 / 3, clearance
/// 0.24 / 0.10 / 0.25 m, the check never firing on these runs). One test per built-in, so the
/// harness runs them side by side.
fn interactive_policy_reaches(name: &str) {
    use neurohjr::sim::{Mode, RolloutConfig, rollout};
    let s = Scenario::builtin(name).unwrap();
    let mut t = Trainer::new(&s, TrainConfig::preset(Preset::Interactive), None).unwrap();
    t.step(1500);
    let w = t.weights().unwrap();
    for safety_check in [true, false] {
        let settings = NeuroHjrSettings {
            safety_check,
            ..NeuroHjrSettings::default()
        };
        let mut c = NeuroHjrController::new(w.clone(), settings, Default::default());
        let rec = rollout(&s, s.start, None, &mut c, &RolloutConfig::default());
        let m = &rec.metrics;
        println!("{name} safety_check {safety_check}: {m:?}");
        assert!(
            m.reached && !m.collided && !m.violated,
            "{name} safety_check {safety_check}: {m:?}"
        );
        let modes = |mode| rec.trace.iter().any(|t| t.mode == mode);
        assert!(modes(Mode::Neural), "{name}: never switched");
        assert!(modes(Mode::Straight), "{name}");
        assert!(safety_check || m.safety_check_steps == 0);
    }
}

#[test]
fn safety_check_keeps_an_untrained_network_out_of_the_sensed_discs() {
    // An untrained network cannot avoid anything; the one-step check must still keep every step
    // out of the (exactly sensed) unsafe discs, and count the steps it replaced.
    use neurohjr::sim::{Mode, RolloutConfig, rollout};
    let s = Scenario::builtin("scenario-1").unwrap();
    let t = Trainer::new(&s, TrainConfig::preset(Preset::Interactive), None).unwrap();
    let w = t.weights().unwrap();
    let mut c = NeuroHjrController::new(w, NeuroHjrSettings::default(), Default::default());
    let rc = RolloutConfig {
        max_time: 120.0,
        ..Default::default()
    };
    let rec = rollout(&s, s.start, None, &mut c, &rc);
    let m = &rec.metrics;
    println!("{m:?}");
    assert!(!m.violated && !m.collided, "{m:?}");
    let replaced = rec
        .trace
        .iter()
        .filter(|t| t.mode == Mode::SafetyCheck)
        .count();
    assert!(replaced > 0, "the check never fired: {m:?}");
    assert_eq!(replaced, m.safety_check_steps);
}

#[test]
fn safety_check_keeps_the_vehicle_in_the_world() {
    // Untrained networks near the bottom-left corner, where an obstacle makes the controller
    // switch to the network at once: the network alone drives some of them out of the world,
    // which the rollout records; with the check every step stays inside.
    use neurohjr::sim::{RolloutConfig, rollout};
    let s = Scenario {
        obstacles: vec![[5.0, 3.5]],
        ..Scenario::builtin("scenario-1").unwrap()
    };
    s.validate().unwrap();
    let rc = RolloutConfig {
        max_time: 60.0,
        ..Default::default()
    };
    let mut left_alone = 0;
    for seed in 0..8 {
        let w = PinnWeights::from_model(
            &PinnModel::init(&ModelConfig::default(), seed, &Device::flex()),
            ModelConfig::default(),
            String::new(),
            0,
        )
        .unwrap();
        for safety_check in [true, false] {
            let settings = NeuroHjrSettings {
                safety_check,
                ..NeuroHjrSettings::default()
            };
            let mut c = NeuroHjrController::new(w.clone(), settings, Default::default());
            let rec = rollout(&s, s.start, None, &mut c, &rc);
            let outside = rec.trace.iter().any(|t| !s.within(t.p));
            assert_eq!(outside, rec.metrics.left_world, "seed {seed}");
            if safety_check {
                assert!(!outside, "seed {seed}: left the world with the check on");
            } else {
                left_alone += usize::from(outside);
            }
        }
    }
    assert!(
        left_alone > 0,
        "no untrained network left the world: the test shows nothing"
    );
}

#[test]
fn batched_field_matches_single_queries() {
    let device = Device::flex();
    let cfg = ModelConfig::default();
    let m = PinnModel::init(&cfg, 3, &device);
    let w = PinnWeights::from_model(&m, cfg, String::new(), 0).unwrap();
    // 130² nodes: more than one evaluation chunk (16 384 points), so the chunks' seams are
    // checked too (every 7th node).
    let grid = neurohjr::hjr::Grid::new([45.0, 45.0], 130);
    let (v, u) = w.field(&grid);
    assert_eq!(v.len(), grid.len());
    assert_eq!(u.len(), grid.len());
    for j in 0..grid.ny {
        for i in (0..grid.nx).filter(|i| (i + j * grid.nx).is_multiple_of(7) || j == grid.ny - 1) {
            let (uq, vq) = w.eval(grid.node(i, j));
            let k = grid.idx(i, j);
            assert!(
                (v[k] - vq).abs() < 1e-4,
                "V at ({i}, {j}): {} vs {vq}",
                v[k]
            );
            assert!((u[k][0] - uq[0]).abs() < 1e-4 && (u[k][1] - uq[1]).abs() < 1e-4);
        }
    }
}

#[test]
fn the_sense_rule_switches_when_the_sensor_sees_and_the_verge_rule_does_not_care() {
    // One obstacle on the straight line to the goal. Under `sense` the network takes over as
    // soon as the sensor reveals the obstacle, so ρ = 7 switches earlier than ρ = 3; under
    // `verge` it takes over 0.3 m before the unsafe disc whatever the range.
    use neurohjr::sim::{Mode, RolloutConfig, rollout};
    let s = Scenario {
        obstacles: vec![[20.0, 20.0]],
        ..Scenario::default()
    };
    let w = Trainer::new(&s, small_cfg(), None)
        .unwrap()
        .weights()
        .unwrap();
    let first_switch = |switch: SwitchRule, rho: f64| {
        let settings = NeuroHjrSettings {
            switch,
            ..NeuroHjrSettings::default()
        };
        let mut c = NeuroHjrController::new(w.clone(), settings, Default::default());
        let cfg = RolloutConfig {
            sensor_range: rho,
            max_time: 60.0,
            ..RolloutConfig::default()
        };
        let rec = rollout(&s, s.start, None, &mut c, &cfg);
        let k = rec
            .trace
            .iter()
            .position(|t| t.mode != Mode::Straight && t.t > 0.0)
            .expect("the network took over");
        rec.trace[k - 1].p
    };
    let rd = s.unsafe_radius();
    let gap = |p: [f64; 2]| neurohjr::scenario::dist(p, s.obstacles[0]) - rd;
    let (v3, v7) = (
        first_switch(SwitchRule::Verge, 3.0),
        first_switch(SwitchRule::Verge, 7.0),
    );
    assert_eq!(v3, v7, "verge: the range does not matter");
    assert!(
        gap(v3) < 0.3 + 1.5,
        "verge switches near the disc: {}",
        gap(v3)
    );
    let (s3, s7) = (
        first_switch(SwitchRule::Sense, 3.0),
        first_switch(SwitchRule::Sense, 7.0),
    );
    // The switch comes on the step that senses the disc: within one step (≤ 0.15 m) of the range.
    assert!((gap(s3) - 3.0).abs() < 0.15, "sense, ρ 3: {}", gap(s3));
    assert!((gap(s7) - 7.0).abs() < 0.15, "sense, ρ 7: {}", gap(s7));
    assert_ne!(s3, s7);
}

#[test]
fn a_streak_of_non_finite_losses_ends_training() {
    // Weights so large that every loss overflows: each step restores the same weights, so after
    // MAX_NAN_STREAK non-finite losses in a row training says it diverged and takes no steps.
    let s = Scenario::builtin("scenario-1").unwrap();
    let cfg = small_cfg();
    let mut w = Trainer::new(&s, cfg, None).unwrap().weights().unwrap();
    for l in &mut w.hidden {
        l.w.iter_mut().for_each(|x| *x = 1e30);
    }
    w.value.w.iter_mut().for_each(|x| *x = 1e30);
    let mut t = Trainer::new(&s, cfg, Some(&w)).unwrap();
    let r = t.step(1000);
    assert!(r.diverged);
    assert_eq!(t.epoch, 0);
    assert_eq!(t.nan_events, MAX_NAN_STREAK);
    // train() returns at once instead of looping for ever.
    let r = t.train(10, &mut |_| true);
    assert!(r.diverged);
    assert_eq!(t.nan_events, MAX_NAN_STREAK);
}

fn small_reach_cfg() -> TrainConfig {
    let mut cfg = TrainConfig::preset(Preset::Reach);
    cfg.model.hidden = 16;
    cfg.sampling.n_collocation = 300;
    cfg.sampling.n_boundary = 200;
    cfg.batch = Some(128);
    cfg.reach.refresh = 5;
    cfg.seed = 5;
    cfg
}

#[test]
fn reach_weights_record_their_kind_and_old_files_load_as_the_papers() {
    let s = Scenario::builtin("scenario-1").unwrap();
    let mut t = Trainer::new(&s, small_reach_cfg(), None).unwrap();
    t.step(12);
    assert_eq!(t.refreshes, 3, "a refresh at steps 0, 5 and 10");
    let w = t.weights().unwrap();
    assert_eq!(w.config.kind, ValueKind::Reach);
    assert!(w.barrier.is_some());
    let back = PinnWeights::from_json(&w.to_json()).unwrap();
    assert_eq!(back, w);
    // A file from before the reach kind (no `kind`, no goal, no barrier) is the paper's kind.
    let mut safety = small_cfg();
    safety.model.hidden = 16;
    let mut t = Trainer::new(&s, safety, None).unwrap();
    t.step(2);
    let mut v: serde_json::Value = serde_json::from_str(&t.weights().unwrap().to_json()).unwrap();
    let cfg = v["config"].as_object_mut().unwrap();
    for k in ["kind", "goal", "goal_radius"] {
        assert!(cfg.remove(k).is_some(), "{k}");
    }
    let old = PinnWeights::from_json(&v.to_string()).unwrap();
    assert_eq!(old.config.kind, ValueKind::Safety);
    assert!(old.barrier.is_none());
    // A reach trainer refuses safety weights as its warm start (and the reverse).
    let e = Trainer::new(&s, small_reach_cfg(), Some(&old))
        .err()
        .unwrap();
    assert!(e.to_string().contains("safety"), "{e}");
}

#[test]
fn reach_time_is_t0_factored_and_its_gradient_matches_finite_differences() {
    use neurohjr::dynamics::chebyshev_time_to_disc;
    use neurohjr::hjr::TimeField;
    let s = Scenario::builtin("scenario-2").unwrap();
    let mut t = Trainer::new(&s, small_reach_cfg(), None).unwrap();
    t.step(20);
    let w = t.weights().unwrap();
    let b = w.barrier.clone().unwrap();
    // T ≥ T₀ everywhere, 0 on the goal; ∇T (tangents, the factor, the barrier) against central
    // differences of T (f32 network: tolerance 2e-3 s/m relative to |∇T|₁ ≈ 1). The step is 1 cm:
    // T's f32 rounding (≈ 6e-8 · T, T up to ~110 s inside a slow disc) over 2h stays below 4e-4
    // s/m, where h = 1 mm let it reach 0.01 at a point where h = 1 cm agrees to 7e-4.
    let h = 1e-2;
    let mut compared = 0;
    for k in 0..60 {
        let p = [1.0 + 0.71 * k as f64 % 43.0, 2.0 + 1.37 * k as f64 % 42.0];
        let (tv, g) = w.time_with_grad(p);
        let t0 = chebyshev_time_to_disc(p, s.goal, s.goal_radius, 1.0);
        assert!(tv >= t0 - 1e-6, "{p:?}: {tv} < T₀ {t0}");
        // Away from the kinks of T₀ (its diagonals) and of the barrier (the slow-disc edges).
        let d = [p[0] - s.goal[0], p[1] - s.goal[1]];
        let l = neurohjr::dynamics::unsafe_distance(p, &b.obstacles, b.slow_radius);
        if (d[0].abs() - d[1].abs()).abs() < 0.05 || l.abs() < 0.05 {
            continue;
        }
        let fx = (w.time([p[0] + h, p[1]]) - w.time([p[0] - h, p[1]])) / (2.0 * h);
        let fy = (w.time([p[0], p[1] + h]) - w.time([p[0], p[1] - h])) / (2.0 * h);
        let tol = 2e-3 * (1.0 + g[0].abs() + g[1].abs());
        assert!(
            (fx - g[0]).abs() < tol && (fy - g[1]).abs() < tol,
            "{p:?}: {g:?} vs {fx} {fy}"
        );
        compared += 1;
    }
    assert!(compared > 40, "{compared}");
    assert_eq!(w.time(s.goal), 0.0);
    // The batched field holds the same T as single queries.
    let grid = neurohjr::hjr::Grid::new(s.world, 9);
    let (v, _) = w.field(&grid);
    for j in 0..9 {
        for i in 0..9 {
            let p = grid.node(i, j);
            let single = w.time(p);
            assert!(
                (v[grid.idx(i, j)] - single).abs() < 1e-3 * (1.0 + single),
                "{p:?}"
            );
        }
    }
}

#[test]
fn reach_settings_are_validated() {
    let mut c = TrainConfig::preset(Preset::Reach);
    c.reach.floor = 0.0;
    assert!(c.validate().is_err());
    let mut c = TrainConfig::preset(Preset::Reach);
    c.reach.refresh = 0;
    assert!(c.validate().is_err());
    let mut c = TrainConfig::preset(Preset::Reach);
    c.reach.margin = f64::NAN;
    assert!(c.validate().is_err());
    for chain in [0, 65] {
        let mut c = TrainConfig::preset(Preset::Reach);
        c.reach.chain = chain;
        assert!(c.validate().is_err(), "chain {chain}");
    }
    // Settings written before chains existed were trained with one move a target.
    let old: ReachSettings =
        serde_json::from_str(r#"{"refresh":600,"floor":0.05,"margin":0.2}"#).unwrap();
    assert_eq!(old.chain, 1);
    assert_eq!(ReachSettings::default().chain, 3);
    let mut c = TrainConfig::preset(Preset::Reach);
    c.lr_end = Some(1.0);
    assert!(c.validate().is_err());
    assert!(TrainConfig::preset(Preset::Reach).validate().is_ok());
    assert_eq!("reach".parse::<Preset>(), Ok(Preset::Reach));
}

#[test]
fn reach_network_alone_meets_the_criteria_on_a_builtin() {
    // The default run's share of the criteria below, on the smallest network and step count
    // that meet them: scenario-1 trained with the `reach` preset at hidden width 64 for 6 000
    // steps (the preset: width 128, 15 000 steps). The edited world's retrain needs the
    // preset's converged network (from 6 000 steps, at width 64 or 128, its route stalls after
    // 27.4 s), so it runs, with the preset's network on six more worlds, with `--ignored`.
    reach_criteria(
        &["scenario-1"],
        |cfg| {
            cfg.model.hidden = 64;
            cfg.epochs = 6_000;
        },
        false,
    );
}

#[test]
#[ignore = "full size (7 trainings of 15 000 steps): bash scripts/test.sh --long"]
fn reach_network_alone_meets_the_criteria_on_the_builtins_and_the_hard_worlds() {
    reach_criteria(
        &[
            "scenario-1",
            "scenario-2",
            "scenario-3",
            "wall",
            "u-trap",
            "dense-30",
            "goal-cluster",
        ],
        |_| {},
        true,
    );
}

/// NeuroHJR-T with the `reach` preset on each named world (a built-in or a hard world: a wall
/// with one 2 m passage, a U-trap facing the start, 30 dense discs, a goal inside an arc of
/// discs). For each, the network alone (no safety check) reaches the goal with no collision and
/// no unsafe-disc violation within 1.10 × the sweep solver's T(start) (measured 1.006 to 1.018,
/// docs/results.md), and its median |T_nn − T_sweep| on nodes 0.5 m clear of the discs is
/// ≤ 0.5 s (measured 0.05 to 0.32 s). The trainings are seeded and deterministic; the bounds
/// leave the margins above. With `edit`, scenario-1, when named, is also edited (an obstacle onto
/// its route) and retrained as the app does after a drag, and held to the same criteria on the
/// edited world (measured 1.008 ×, median 0.05 s). `tweak` changes the preset (a smaller
/// network, fewer steps).
fn reach_criteria(names: &[&str], tweak: fn(&mut TrainConfig), edit: bool) {
    use neurohjr::report::reach_accuracy;
    use neurohjr::sim::{RolloutConfig, rollout};
    let worlds: Vec<Scenario> = names
        .iter()
        .map(|n| Scenario::builtin(n).or_else(|_| Scenario::hard(n)).unwrap())
        .collect();
    let alone = || ReachControllerSettings {
        safety_check: false,
        ..Default::default()
    };
    let trained: Vec<(PinnWeights, Option<(Scenario, PinnWeights)>)> = worlds
        .par_iter()
        .zip(names)
        .map(|(s, name)| {
            let mut cfg = TrainConfig::preset(Preset::Reach);
            tweak(&mut cfg);
            let mut t = Trainer::new(s, cfg, None).unwrap();
            t.train(1000, &mut |_| true);
            let w = t.weights().unwrap();
            // The app's live retrain on scenario-1: obstacle 1 moved onto the network's own
            // route half-way along it, the same trainer (weights and Adam state) retrained for
            // the reach preset's budget, as the worker does after a drag.
            let edited = (edit && *name == "scenario-1").then(|| {
                let mut c = ReachController::new(w.clone(), alone(), Default::default());
                let r = rollout(s, s.start, None, &mut c, &RolloutConfig::default());
                let mut e = s.clone();
                e.obstacles[1] = r.trace[r.trace.len() / 2].p;
                t.set_scenario(&e);
                let n = Preset::Reach.retrain_steps();
                t.begin_retrain(n);
                t.step(n);
                (e, t.weights().unwrap())
            });
            (w, edited)
        })
        .collect();
    let mut failures = Vec::new();
    let mut checks: Vec<(String, &Scenario, &PinnWeights)> = Vec::new();
    for ((name, s), (w, edited)) in names.iter().zip(&worlds).zip(&trained) {
        checks.push((name.to_string(), s, w));
        if let Some((e, ew)) = edited {
            checks.push((format!("{name} edited and retrained"), e, ew));
        }
    }
    for (name, s, w) in checks {
        let acc = reach_accuracy(&name, s, w, 181);
        let mut c = ReachController::new(w.clone(), alone(), Default::default());
        let m = rollout(s, s.start, None, &mut c, &RolloutConfig::default()).metrics;
        println!(
            "{name}: median {:.3} s, T(start) {:.2} / {:.2} s, reached {} in {:.1} s ({:.3} ×), violated {}",
            acc.median_error_s,
            acc.t_start_nn,
            acc.t_start_grid,
            m.reached,
            m.time_s,
            m.time_s / acc.t_start_grid,
            m.violated
        );
        let safe_and_fast =
            m.reached && !m.collided && !m.violated && m.time_s <= 1.10 * acc.t_start_grid;
        if !safe_and_fast {
            failures.push(format!(
                "{name}: route {m:?} against T(start) {}",
                acc.t_start_grid
            ));
        }
        if acc.median_error_s > 0.5 {
            failures.push(format!("{name}: accuracy {acc:?}"));
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

#[test]
fn a_short_reach_training_still_gets_its_target_refreshes() {
    // The refresh interval shrinks with the epoch target so that every training sees at least
    // MIN_REFRESHES refreshes (each carries the goal's value one move further out).
    let s = Scenario::builtin("scenario-1").unwrap();
    let mut cfg = small_reach_cfg();
    cfg.epochs = 50;
    let mut t = Trainer::new(&s, cfg, None).unwrap();
    assert_eq!(t.refresh_interval(), 2);
    assert_eq!(
        cfg.refresh_interval(),
        2,
        "the config says what the trainer does"
    );
    t.train(50, &mut |_| true);
    assert_eq!(t.refreshes, MIN_REFRESHES);
    let full = Trainer::new(&s, TrainConfig::preset(Preset::Reach), None).unwrap();
    assert_eq!(full.refresh_interval(), 600);
    assert_eq!(TrainConfig::preset(Preset::Reach).refresh_interval(), 600);
}

#[test]
fn a_retrain_after_an_edit_gets_its_own_refreshes_and_learning_rate() {
    // After an edit the worker calls `begin_retrain(n)`: during those n steps NeuroHJR-T's targets
    // are refreshed at least RETRAIN_REFRESHES times (the first at once, for the new world), and
    // a decaying schedule restarts from RETRAIN_LR_FRACTION × lr towards lr_end; afterwards the
    // trainer is back on its own schedule. The paper's kind (constant rate) is unaffected.
    let s = Scenario::builtin("scenario-1").unwrap();
    let mut cfg = small_reach_cfg();
    cfg.epochs = 2500;
    cfg.reach.refresh = 600;
    let mut t = Trainer::new(&s, cfg, None).unwrap();
    t.train(2500, &mut |_| true);
    let end = cfg.lr_end.unwrap();
    assert!((t.lr_now() - end).abs() < 1e-12, "{}", t.lr_now());
    let (interval, refreshes) = (t.refresh_interval(), t.refreshes);
    assert_eq!(interval, 2500usize.div_ceil(MIN_REFRESHES));
    let mut moved = s.clone();
    moved.obstacles[0][0] += 3.0;
    t.set_scenario(&moved);
    t.begin_retrain(120);
    assert_eq!(t.refresh_interval(), 120usize.div_ceil(RETRAIN_REFRESHES));
    let start = t.lr_now();
    assert!(
        (start - cfg.lr * RETRAIN_LR_FRACTION).abs() < 1e-12,
        "{start}"
    );
    t.step(60);
    let mid = t.lr_now();
    assert!(mid < start && mid > end, "{mid}");
    t.step(60);
    assert_eq!(t.refreshes - refreshes, RETRAIN_REFRESHES);
    assert!((t.lr_now() - end).abs() < 1e-12);
    assert_eq!(t.refresh_interval(), interval);
    // The interactive preset's constant rate stays constant through a retrain.
    let mut c = TrainConfig::preset(Preset::Interactive);
    c.model.hidden = 16;
    c.sampling.n_collocation = 200;
    c.sampling.n_boundary = 100;
    let mut t = Trainer::new(&s, c, None).unwrap();
    t.step(3);
    t.begin_retrain(50);
    assert_eq!(t.lr_now(), c.lr);
    // The app's default budgets.
    assert_eq!(Preset::Interactive.retrain_steps(), 300);
    assert_eq!(Preset::Reach.retrain_steps(), 1000);
}

#[test]
fn fast_tanh_is_within_eight_ulp_of_tanh() {
    // Every 1e-4 over [−12, 12]: the fused pass's tanh against f64's, absolute (it saturates to ±1)
    // and relative near 0, where tanh x ≈ x.
    let (mut worst_abs, mut worst_rel) = (0.0f64, 0.0f64);
    for k in -120_000..=120_000 {
        let x = k as f32 * 1e-4;
        let exact = f64::from(x).tanh();
        let got = f64::from(tanh_fast(x));
        worst_abs = worst_abs.max((got - exact).abs());
        if x.abs() > 1e-6 {
            worst_rel = worst_rel.max(((got - exact) / exact).abs());
        }
        assert!(got.abs() <= 1.0, "{x}: {got}");
    }
    // 5e-7 is 8 ulp of f32 just below 1 (where the error is largest), 2.5 % of the 2e-5 the fused
    // outputs are held to against burn's tanh.
    assert!(worst_abs < 5e-7, "max abs error {worst_abs}");
    assert!(worst_rel < 1e-6, "max rel error {worst_rel}");
    assert_eq!(tanh_fast(f32::INFINITY), 1.0);
    assert_eq!(tanh_fast(f32::NEG_INFINITY), -1.0);
}

/// Max |a − b| over max |b| (or 1e-12).
fn rel_gap(a: &[f32], b: &[f32]) -> f64 {
    assert_eq!(a.len(), b.len());
    let scale = b.iter().fold(1e-12f64, |m, v| m.max(f64::from(v.abs())));
    a.iter()
        .zip(b)
        .map(|(x, y)| f64::from((x - y).abs()))
        .fold(0.0, f64::max)
        / scale
}

#[test]
fn fused_pass_matches_burns_autodiff() {
    // The trainer's fused network (forward with tangents, hand-written backward) against burn's
    // graph on the same weights: outputs and every weight gradient of the four safety losses and
    // of the reach fit, over 3000 points (several chunks). f32 sums in another order and a tanh
    // within a few ulp: outputs to 1e-5, gradients to 1e-3 of each tensor's largest entry.
    let s = Scenario::builtin("scenario-1").unwrap();
    let mut cfg = TrainConfig::preset(Preset::Interactive);
    cfg.sampling.n_collocation = 2000;
    cfg.sampling.n_boundary = 1000;
    let device = Device::flex().autodiff();
    let model = PinnModel::init(&cfg.model, 11, &device);
    let smp = sample(&s, &cfg.sampling, 5);
    let batch = Batch::from_samples(&smp, 1.0, &device);
    let net = FusedNet::from_model(&model).unwrap();
    for tangents in [true, false] {
        let (out, mut tape) = net.forward(&smp.points, tangents);
        let f = model.forward(batch.p.clone(), tangents);
        assert!(rel_gap(&out.u, &col(f.u.clone())) < 1e-5);
        assert!(rel_gap(&out.v, &col(f.v.clone())) < 1e-5);
        let leaf = |v: &[f32], c: usize| {
            Tensor::<2>::from_data(TensorData::new(v.to_vec(), [v.len() / c, c]), &device)
                .require_grad()
        };
        let (u, v) = (leaf(&out.u, 2), leaf(&out.v, 1));
        let (burn_total, fused_total, vx, vy) = if tangents {
            assert!(rel_gap(&out.v_x, &col(f.v_x.clone().unwrap())) < 1e-5);
            assert!(rel_gap(&out.v_y, &col(f.v_y.clone().unwrap())) < 1e-5);
            let (vx, vy) = (leaf(&out.v_x, 1), leaf(&out.v_y, 1));
            let w = LossWeights::default();
            let burn = losses_of(f, &batch, &w, s.unsafe_radius(), 0.1).0;
            let fused = Forward {
                u: u.clone(),
                v: v.clone(),
                v_x: Some(vx.clone()),
                v_y: Some(vy.clone()),
            };
            let fused = losses_of(fused, &batch, &w, s.unsafe_radius(), 0.1).0;
            (burn, fused, Some(vx), Some(vy))
        } else {
            let burn = reach_loss_of(f.v, &batch.reach, 30.0).0;
            let fused = reach_loss_of(v.clone(), &batch.reach, 30.0).0;
            (burn, fused, None, None)
        };
        let gb = burn_total.backward();
        let gf = fused_total.backward();
        let read = |t: Option<&Tensor<2>>| t.and_then(|t| t.grad(&gf)).map(col).unwrap_or_default();
        let g = OutputGrads {
            u: read(Some(&u)),
            v: read(Some(&v)),
            v_x: read(vx.as_ref()),
            v_y: read(vy.as_ref()),
        };
        let ng = net.backward(&mut tape, &g);
        type Pair<'a> = (&'a str, &'a (Vec<f32>, Vec<f32>), &'a Dense);
        let mut pairs: Vec<Pair<'_>> = model
            .hidden
            .iter()
            .zip(&ng.hidden)
            .map(|(d, g)| ("hidden", g, d))
            .collect();
        pairs.push(("control", &ng.control, &model.control));
        pairs.push(("value", &ng.value, &model.value));
        for (name, (dw, db), dense) in pairs {
            // A head the loss does not use has no gradient in burn's graph: zeros.
            let bw = dense.w.val().grad(&gb).map_or(vec![0.0; dw.len()], col);
            let bb = dense.b.val().grad(&gb).map_or(vec![0.0; db.len()], col);
            let (ew, eb) = (rel_gap(dw, &bw), rel_gap(db, &bb));
            assert!(
                ew < 1e-3 && eb < 1e-3,
                "{name} (tangents {tangents}): {ew} {eb}"
            );
        }
    }
}

/// A frozen network's raw output for a wanted time: the inverse of T = T₀·(1 + softplus(v)) + B.
fn raw_for_time(t0: f64, barrier: f64, want: f64) -> f32 {
    let r = ((want - barrier) / t0 - 1.0).max(1e-12);
    // softplus⁻¹(r) = ln(eʳ − 1), written to stay finite for small r.
    (r + (-(-r).exp()).ln_1p()) as f32
}

#[test]
fn a_chained_bellman_target_is_t0_in_free_space_and_compounds_a_noisy_min_less() {
    // Fitted value iteration takes, at every point, the min over candidate moves of [cost +
    // T_frozen(end)]. Where T_frozen is noisy the min picks the lowest noise, so each refresh
    // sets T below the truth by about the noise, and the next refresh builds on that: the bias
    // compounds with the number of moves to the goal. A chained (n-step) target follows the
    // choice for `chain` moves at their exact costs and takes the min over noisy ends once per
    // chain. Checked by value iteration on a 0.5 m lattice of the wall world (the "network" is
    // the lattice's bilinear interpolant, with a fresh deterministic noise of ±σ at every
    // evaluation) against the sweep solver's T: noise-free, both converge to the same fixed
    // point; with σ = 0.3 s the one-move iteration ends 1.4 s below that, the chained one 0.3 s
    // (measured; the bounds: below by more than 0.5 s, and by less than half as much).
    use neurohjr::dynamics::{chebyshev_time_to_disc, unsafe_distance};
    use neurohjr::hjr;
    use neurohjr::pinn::bellman::{Geometry, targets};
    // Free space, frozen T = T₀: a fixed point for one move and for a chain of three.
    let open = Scenario {
        obstacles: vec![],
        ..Scenario::builtin("scenario-1").unwrap()
    };
    let g = Geometry::new(&open, &ReachSettings::default(), 1.0);
    let exact = |pts: &[[f32; 2]]| vec![-40.0f32; pts.len()];
    let pts: Vec<[f32; 2]> = vec![[1.0, 1.0], [10.0, 30.0], [44.0, 2.0], [30.0, 41.0]];
    for chain in [1, 3] {
        for (p, t) in pts.iter().zip(targets(&g, &pts, Some(&exact), chain)) {
            let x = [f64::from(p[0]), f64::from(p[1])];
            let t0 = chebyshev_time_to_disc(x, open.goal, open.goal_radius, 1.0);
            assert!(
                (f64::from(t) - t0).abs() < 1e-4,
                "chain {chain} at {p:?}: {t} vs {t0}"
            );
        }
    }
    // Value iteration on the wall world.
    let s = Scenario::hard("wall").unwrap();
    let g = Geometry::new(&s, &ReachSettings::default(), 1.0);
    let grid = hjr::solve(&s, &hjr::SolveSettings::new(hjr::Method::Sweep, 181)).unwrap();
    let t0 = |x: [f64; 2]| chebyshev_time_to_disc(x, s.goal, s.goal_radius, 1.0);
    let (n, h) = (91usize, 0.5f64);
    let nodes: Vec<[f32; 2]> = (0..n * n)
        .map(|k| [((k % n) as f64 * h) as f32, ((k / n) as f64 * h) as f32])
        .collect();
    let interp = |l: &[f32], x: [f64; 2]| {
        let fx = (x[0] / h).clamp(0.0, (n - 1) as f64 - 1e-9);
        let fy = (x[1] / h).clamp(0.0, (n - 1) as f64 - 1e-9);
        let (i, j) = (fx as usize, fy as usize);
        let (a, b) = (fx - i as f64, fy - j as f64);
        let v = |i: usize, j: usize| f64::from(l[j * n + i]);
        (1.0 - a) * (1.0 - b) * v(i, j)
            + a * (1.0 - b) * v(i + 1, j)
            + (1.0 - a) * b * v(i, j + 1)
            + a * b * v(i + 1, j + 1)
    };
    let noise = |p: &[f32; 2], k: usize| {
        let z = f64::from(p[0]) * 12.9898 + f64::from(p[1]) * 78.233 + k as f64 * 37.719;
        2.0 * (z.sin() * 43758.5453).fract().abs() - 1.0
    };
    let mean_error = |sigma: f64, chain: usize| {
        let mut l = targets(&g, &nodes, None, chain);
        for k in 0..20 {
            let frozen = |ends: &[[f32; 2]]| -> Vec<f32> {
                ends.iter()
                    .map(|p| {
                        let x = [f64::from(p[0]), f64::from(p[1])];
                        raw_for_time(t0(x), 0.0, interp(&l, x) + sigma * noise(p, k))
                    })
                    .collect()
            };
            l = targets(&g, &nodes, Some(&frozen), chain);
        }
        let (mut e, mut m) = (0.0, 0);
        for (p, t) in nodes.iter().zip(&l) {
            let x = [f64::from(p[0]), f64::from(p[1])];
            let truth = grid.interpolate(x);
            if unsafe_distance(x, &s.obstacles, s.unsafe_radius()) >= 0.5 && truth.is_finite() {
                e += f64::from(*t) - truth;
                m += 1;
            }
        }
        e / f64::from(m)
    };
    let (clean1, clean3) = (mean_error(0.0, 1), mean_error(0.0, 3));
    let (noisy1, noisy3) = (mean_error(0.3, 1), mean_error(0.3, 3));
    println!(
        "mean T − T_sweep after 20 refreshes, σ 0: {clean1:.3} / {clean3:.3} s, σ 0.3: {noisy1:.3} / {noisy3:.3} s (one move / chain of 3)"
    );
    // Noise-free, both reach the same fixed point (measured 0.83 s above the sweep's T on
    // average: the lattice's interpolation across the discs' edges and the finite move set).
    assert!(
        (clean1 - clean3).abs() < 0.05 && clean1.abs() < 1.0,
        "{clean1} {clean3}"
    );
    let (drop1, drop3) = (clean1 - noisy1, clean3 - noisy3);
    assert!(drop1 > 0.5, "the one-move iteration is biased low: {drop1}");
    assert!(
        drop3.abs() < 0.5 * drop1,
        "the chain is biased less: {drop3} vs {drop1}"
    );
}

#[test]
fn a_reach_retrain_samples_the_ground_an_edit_vacated() {
    // NeuroHJR-T's network still holds the barrier of a disc that an edit moved away, so the
    // retrain adds VACATED_POINTS uniform points within R_d + 1 m of the old centre (in the new
    // safe set and the world); with nothing vacated the samples are `sample`'s. The paper's kind
    // resamples as `sample` does.
    use neurohjr::dynamics::unsafe_distance;
    let s = Scenario::builtin("scenario-1").unwrap();
    let cfg = SamplingConfig::default();
    assert_eq!(
        sample_after_edit(&s, &cfg, 4, &[], 800),
        sample(&s, &cfg, 4)
    );
    let mut moved = s.clone();
    let old = s.obstacles[1];
    moved.obstacles[1] = [30.0, 10.0];
    let a = sample_after_edit(&moved, &cfg, 4, &[old], 800);
    assert_eq!(a, sample_after_edit(&moved, &cfg, 4, &[old], 800), "seeded");
    let base = sample(&moved, &cfg, 4).len();
    assert_eq!(a.len(), base + 800);
    let rd = moved.unsafe_radius();
    for p in &a.points[base..] {
        let x = [f64::from(p[0]), f64::from(p[1])];
        assert!(neurohjr::scenario::dist(x, old) <= rd + 1.0 + 1e-6, "{x:?}");
        assert!(
            moved.contains(x) && unsafe_distance(x, &moved.obstacles, rd) >= 0.0,
            "{x:?}"
        );
    }
    // The trainers: a reach trainer gains the vacated points, a safety one does not.
    let mut rc = TrainConfig::preset(Preset::Reach);
    rc.sampling.n_collocation = 400;
    rc.sampling.n_boundary = 200;
    let mut t = Trainer::new(&s, rc, None).unwrap();
    let before = t.points();
    t.set_scenario(&moved);
    assert_eq!(t.points(), before + VACATED_POINTS);
    let mut p = Trainer::new(&s, small_cfg(), None).unwrap();
    let before = p.points();
    p.set_scenario(&moved);
    assert_eq!(p.points(), before);
    // A randomised world vacates every disc: at most VACATED_POINTS_TOTAL in all.
    let other = Scenario::random(5, 10, neurohjr::scenario::Placement::Corridor(7.0)).unwrap();
    let mut t = Trainer::new(&s, rc, None).unwrap();
    t.set_scenario(&other);
    assert!(t.points() <= 600 + VACATED_POINTS_TOTAL, "{}", t.points());
}

#[test]
fn the_same_seed_gives_the_same_bytes_with_busy_processes_beside_it() {
    // Training (both kinds, full-size networks and batches, the fused pass on every core, the
    // targets of NeuroHJR-T refreshed every few steps) and the runs of both controllers on a
    // seeded random world, twice: once on an idle machine and once with two spinning threads
    // beside it. Weights and runs (all but the measured compute time) are the same to the byte:
    // nothing depends on timing or thread scheduling. A quarter of the presets' points keeps
    // the batches full-size and the refreshes cheap.
    use neurohjr::sim::{RolloutConfig, rollout};
    let s = Scenario::random(41, 10, neurohjr::scenario::Placement::Corridor(7.0)).unwrap();
    let once = || {
        let mut out = String::new();
        for preset in [Preset::Interactive, Preset::Reach] {
            let mut cfg = TrainConfig::preset(preset);
            cfg.epochs = 40;
            cfg.seed = 1;
            cfg.sampling.n_collocation /= 4;
            cfg.sampling.n_boundary /= 4;
            let mut t = Trainer::new(&s, cfg, None).unwrap();
            t.train(40, &mut |_| true);
            let w = t.weights().unwrap();
            out += &w.to_json();
            for switch in SwitchRule::ALL {
                let settings = NeuroHjrSettings {
                    switch,
                    ..NeuroHjrSettings::default()
                };
                let mut c = network_controller(&w, settings, Engage::Start, Default::default());
                let rc = RolloutConfig {
                    sensor_range: 3.0,
                    max_time: 60.0,
                    ..RolloutConfig::default()
                };
                let mut rec = rollout(&s, s.start, None, c.as_mut(), &rc);
                rec.metrics.compute_s = 0.0;
                out += &serde_json::to_string(&rec).unwrap();
            }
        }
        out
    };
    let idle = once();
    let stop = std::sync::atomic::AtomicBool::new(false);
    let busy = std::thread::scope(|scope| {
        for _ in 0..2 {
            scope.spawn(|| {
                let mut x = 0u64;
                while !stop.load(std::sync::atomic::Ordering::Relaxed) {
                    x = std::hint::black_box(x.wrapping_mul(6364136223846793005).wrapping_add(1));
                }
            });
        }
        let out = once();
        stop.store(true, std::sync::atomic::Ordering::Relaxed);
        out
    });
    assert!(idle.len() > 10_000);
    assert!(idle == busy, "the runs differ under load");
}
