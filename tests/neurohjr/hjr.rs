//! Grid solvers against exact values and against each other.

use neurohjr::dynamics::BoxDynamics;
use neurohjr::dynamics::chebyshev_time_to_disc;
use neurohjr::hjr::{
    self, Grid, Method, PolicySettings, SolveSettings, Spatial, Temporal, ValueGrid,
};
use neurohjr::scenario::Scenario;

fn errors(s: &Scenario, v: &ValueGrid) -> (f64, f64) {
    let g = v.grid;
    let (mut max, mut sum, mut n) = (0.0f64, 0.0, 0usize);
    for j in 0..g.ny {
        for i in 0..g.nx {
            let exact = chebyshev_time_to_disc(g.node(i, j), s.goal, s.goal_radius, 1.0);
            let e = (v.at(i, j) - exact).abs();
            max = max.max(e);
            sum += e;
            n += 1;
        }
    }
    (max, sum / n as f64)
}

fn solve(s: &Scenario, method: Method, nodes: usize) -> ValueGrid {
    hjr::solve(s, &SolveSettings::new(method, nodes)).unwrap()
}

#[test]
fn sweep_is_exact_without_obstacles() {
    let s = Scenario::default();
    for nodes in [46, 91, 181] {
        let v = solve(&s, Method::Sweep, nodes);
        let (max, _) = errors(&s, &v);
        println!("sweep {nodes}: max error {max:.2e} s");
        assert!(max < 1e-9, "sweep {nodes}: max error {max}");
    }
}

#[test]
fn levelset_converges_to_the_chebyshev_distance() {
    // Measured (WENO5 + RK3 + Godunov, CFL 0.5): max error 0.65 s at 91 nodes (0.5 m),
    // 0.19 s at 181 (0.25 m); mean errors 0.20 / 0.043 s. The error sits on the diagonals, where
    // the exact value has a kink that numerical dissipation rounds. The tolerances hold those with
    // a margin and demand convergence.
    let s = Scenario::default();
    let v91 = solve(&s, Method::Levelset, 91);
    let v181 = solve(&s, Method::Levelset, 181);
    let (m91, a91) = errors(&s, &v91);
    let (m181, a181) = errors(&s, &v181);
    println!("levelset 91: max {m91:.3} mean {a91:.3}; 181: max {m181:.3} mean {a181:.3}");
    assert!(m91 < 0.75 && a91 < 0.25, "91: {m91} {a91}");
    assert!(m181 < 0.22 && a181 < 0.055, "181: {m181} {a181}");
    assert!(m181 < 0.7 * m91, "no convergence: {m91} -> {m181}");
    // ENO2 + RK2 is the cheaper option and clearly more dissipative on the diagonal kinks:
    // measured max 1.92 / 0.89 s and mean 0.80 / 0.30 s at 91 / 181 nodes. Hold that and its
    // convergence.
    let eno = |n| {
        let mut st = SolveSettings::new(Method::Levelset, n);
        st.spatial = Spatial::Eno2;
        st.temporal = Temporal::Rk2;
        errors(&s, &hjr::solve(&s, &st).unwrap())
    };
    let ((m1, a1), (m2, a2)) = (eno(91), eno(181));
    println!("levelset eno2/rk2 91: max {m1:.3} mean {a1:.3}; 181: max {m2:.3} mean {a2:.3}");
    assert!(m1 < 2.1 && a1 < 0.9, "eno2 91: {m1} {a1}");
    assert!(m2 < 1.0 && a2 < 0.35, "eno2 181: {m2} {a2}");
    assert!(a2 < 0.5 * a1, "eno2 does not converge: {a1} -> {a2}");
    // The default Godunov flux against Lax-Friedrichs (hj_reachability's) and against
    // hj_reachability 0.7 itself on this problem (`scripts/compare_hj_reachability.py`, 181
    // nodes: max 0.200 s, mean 0.0433 s). Lax-Friedrichs's dissipation at the local minima along
    // an axis, which the rounded corner of the front spreads into its flat sides, delays the
    // front: measured here Godunov 0.189 / 0.0431 s, Lax-Friedrichs 0.192 / 0.0456 s.
    let mut st = SolveSettings::new(Method::Levelset, 181);
    st.flux = hjr::Flux::LaxFriedrichs;
    let (m, a) = errors(&s, &hjr::solve(&s, &st).unwrap());
    println!("levelset lax-friedrichs 181: max {m:.4} mean {a:.4}");
    assert!(m < 0.22 && a < 0.055, "lax-friedrichs: {m} {a}");
    assert!(
        a181 < a,
        "godunov's mean {a181} not below lax-friedrichs's {a}"
    );
    assert!(
        m181 <= 0.200 && a181 <= 0.0433,
        "godunov 181 above hj_reachability: {m181} {a181}"
    );
}

fn compare(s: &Scenario, nodes: usize, flux: hjr::Flux) -> (f64, f64, usize, f64) {
    let a = solve(s, Method::Sweep, nodes);
    let mut st = SolveSettings::new(Method::Levelset, nodes);
    st.flux = flux;
    let b = hjr::solve(s, &st).unwrap();
    let (mut max, mut sum, mut n, mut mismatch) = (0.0f64, 0.0, 0, 0);
    for (x, y) in a.values.iter().zip(&b.values) {
        match (x.is_finite(), y.is_finite()) {
            (true, true) => {
                max = max.max((x - y).abs());
                sum += (x - y).abs();
                n += 1;
            }
            (false, false) => {}
            _ => mismatch += 1,
        }
    }
    let start = (a.interpolate(s.start) - b.interpolate(s.start)).abs();
    (max, sum / n.max(1) as f64, mismatch, start)
}

#[test]
fn methods_agree_with_obstacles() {
    // Measured at 181 nodes on the built-ins: mean |ΔT| 0.05–0.07 s, max 0.37–1.9 s (at single
    // nodes beside narrow gaps, which the level set resolves with a few cells), start 0.03–0.14 s,
    // at most 6 nodes finite in one and infinite in the other (rims of obstacles at the edge).
    for name in neurohjr::scenario::BUILTIN_NAMES {
        let s = Scenario::builtin(name).unwrap();
        for flux in [hjr::Flux::LaxFriedrichs, hjr::Flux::Godunov] {
            let (max, mean, mismatch, start) = compare(&s, 181, flux);
            println!(
                "{name} 181 {flux:?}: |sweep − levelset| max {max:.3} s, mean {mean:.3} s, start {start:.3} s, {mismatch} finite/inf mismatches"
            );
            assert!(mean < 0.1, "{name}: mean {mean}");
            assert!(max < 2.0, "{name}: max {max}");
            assert!(start < 0.5, "{name}: start {start}");
            assert!(mismatch <= 15, "{name}: {mismatch}");
        }
        let (max, mean, _, start) = compare(&s, 91, hjr::Flux::LaxFriedrichs);
        assert!(
            mean < 0.45 && max < 3.5 && start < 2.5,
            "{name} 91: {max} {mean} {start}"
        );
    }
}

#[test]
fn levelset_does_not_leak_through_a_wall_of_discs() {
    // The `wall` world: overlapping discs across the world with one 2 m passage, and a wall of
    // small discs (R 1 m, margin 0.5 m, 2 m apart: lenses 0.5 m deep). The level set keeps out
    // of the discs by walls inside them; with the clamp φ ≥ −l alone it creeps through the
    // lenses (WENO5 everywhere: mean |ΔT| 3.35 s against the sweep at 181 nodes, max 23.9 s
    // below the wall; ENO2 inside the discs: 0.42 / 6.5 s on `wall` at 121 nodes, 3.7 / 19.9 s
    // on the small wall at 241). With the walls (measured): `wall` 121 / 181 / 241 nodes mean
    // 0.14 / 0.10 / 0.01 s, max 0.9 / 0.6 / 0.4 s; the small wall ≤ 0.13 s, max ≤ 0.5 s. The
    // bounds hold that with room and fail for the leak.
    let wall = Scenario::hard("wall").unwrap();
    let small = Scenario {
        obstacle_radius: 1.0,
        safety_margin: 0.5,
        obstacles: (0..23)
            .filter(|&k| k != 4)
            .map(|k| [2.0 * k as f64, 24.0])
            .collect(),
        ..wall.clone()
    };
    small.validate().unwrap();
    for (name, s, nodes) in [
        ("wall", &wall, 121),
        ("wall", &wall, 181),
        ("wall", &wall, 241),
        ("small wall", &small, 121),
        ("small wall", &small, 241),
    ] {
        let (max, mean, mismatch, start) = compare(s, nodes, hjr::Flux::LaxFriedrichs);
        println!(
            "{name} {nodes}: max {max:.3} mean {mean:.3} start {start:.3} mismatches {mismatch}"
        );
        assert!(mean < 0.3, "{name} {nodes}: mean {mean}");
        assert!(max < 2.0, "{name} {nodes}: max {max}");
        assert!(start < 0.5, "{name} {nodes}: start {start}");
    }
}

#[test]
fn levelset_beside_obstacles_is_as_close_to_a_fine_sweep_as_hj_reachability() {
    // Mean |T − T_sweep| at 181 nodes against the sweep at 721 (every fourth node), over the
    // nodes finite in both. Against the 361-node sweep (`scripts/compare_hj_reachability.py`)
    // hj_reachability 0.7 (WENO5 / TVD-RK3, Lax-Friedrichs, the clamp after every step)
    // measured 0.047 / 0.059 / 0.066 s on scenario-1 / -2 / -3; ours with Lax-Friedrichs: ENO2
    // inside the discs 0.054 / 0.070 / 0.080, walls 0.048 / 0.051 / 0.065; walls and Godunov
    // (the default) 0.045 / 0.050 / 0.065. Against the 721-node sweep here: walls and Godunov
    // 0.049 / 0.057 / 0.063, walls with Lax-Friedrichs 0.053 / 0.060 / 0.067, ENO2 inside the
    // discs 0.059 / 0.082 / 0.090, which the bound fails on scenario-2 and -3.
    for name in neurohjr::scenario::BUILTIN_NAMES {
        let s = Scenario::builtin(name).unwrap();
        let fine = solve(&s, Method::Sweep, 721);
        let v = solve(&s, Method::Levelset, 181);
        let (mut sum, mut n) = (0.0, 0usize);
        for j in 0..181 {
            for i in 0..181 {
                let (a, b) = (v.at(i, j), fine.at(4 * i, 4 * j));
                if a.is_finite() && b.is_finite() {
                    sum += (a - b).abs();
                    n += 1;
                }
            }
        }
        let mean = sum / n as f64;
        println!("{name} 181 against the 721-node sweep: mean |ΔT| {mean:.4} s");
        assert!(mean < 0.072, "{name}: mean {mean}");
    }
}

#[test]
fn obstacles_only_increase_the_value() {
    let s = Scenario::builtin("scenario-2").unwrap();
    let free = Scenario {
        obstacles: vec![],
        ..s.clone()
    };
    for m in [Method::Sweep, Method::Levelset] {
        let a = solve(&free, m, 91);
        let b = solve(&s, m, 91);
        // The sweep is monotone exactly; the level set up to its discretisation error.
        let tol = if m == Method::Sweep { 1e-9 } else { 0.3 };
        for (x, y) in a.values.iter().zip(&b.values) {
            assert!(*y >= *x - tol, "{m:?}: {y} < {x}");
        }
    }
}

#[test]
fn value_decreases_along_the_optimal_path() {
    use neurohjr::dynamics::BoxDynamics;
    use neurohjr::hjr::{HjrPolicy, PolicySettings};
    let s = Scenario::builtin("scenario-1").unwrap();
    let v = solve(&s, Method::Sweep, 181);
    let pol = HjrPolicy {
        value: v.clone(),
        settings: PolicySettings::default(),
    };
    let d = BoxDynamics::default();
    let mut p = s.start;
    let mut last = v.interpolate(p);
    let t0 = last;
    let mut steps = 0;
    while neurohjr::dynamics::goal_distance(p, &s) > 0.0 && steps < 2000 {
        let u = pol.control(p, &s.obstacles, s.unsafe_radius(), &d).unwrap();
        p = d.step(p, u);
        let now = v.interpolate(p);
        // Each step of 0.1 s lowers T by about 0.1 s; never increases it beyond interpolation noise.
        assert!(now <= last + 0.02, "step {steps}: T rose {last} -> {now}");
        last = now;
        steps += 1;
    }
    assert!(neurohjr::dynamics::goal_distance(p, &s) <= 0.0);
    let time = steps as f64 * d.dt;
    println!("T(start) {t0:.2} s, followed in {time:.1} s");
    assert!((time - t0).abs() < 1.0, "{time} vs {t0}");
}

#[test]
fn ringed_goal_is_unreachable() {
    let s = crate::ringed_goal();
    s.validate().unwrap();
    for m in [Method::Sweep, Method::Levelset] {
        let v = solve(&s, m, 181);
        assert!(v.interpolate(s.start).is_infinite(), "{m:?}");
        // Inside the ring the goal is reachable.
        assert!(v.interpolate([25.0, 27.0]).is_finite(), "{m:?}");
    }
}

#[test]
fn narrow_passage_is_resolved_by_fine_grids() {
    // Two discs with a 0.75 m gap between their unsafe edges on the straight path.
    let s = Scenario {
        start: [10.0, 20.0],
        goal: [30.0, 20.0],
        obstacles: vec![[20.0, 16.625], [20.0, 23.375]],
        ..Scenario::default()
    };
    s.validate().unwrap();
    let exact = chebyshev_time_to_disc(s.start, s.goal, s.goal_radius, 1.0);
    let v = solve(&s, Method::Sweep, 361);
    let t = v.interpolate(s.start);
    assert!(
        (t - exact).abs() < 1e-6,
        "passage not found: {t} vs {exact}"
    );
}

#[test]
fn csv_layout_and_interpolation() {
    let s = Scenario::default();
    let v = solve(&s, Method::Sweep, 10);
    let csv = v.to_csv();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 10);
    assert!(lines.iter().all(|l| l.split(',').count() == 10));
    let g = Grid::new(s.world, 10);
    assert_eq!(g.node(9, 0), [45.0, 0.0]);
    // Row j = 0 first, column i: the value at (x_3, y_0).
    let cell: f64 = lines[0].split(',').nth(3).unwrap().parse().unwrap();
    assert!((cell - v.at(3, 0)).abs() < 1e-6);
    assert!(hjr::solve(&s, &SolveSettings::new(Method::Sweep, 2)).is_err());
}

#[test]
fn zero_contour_of_a_disc_lies_on_its_circle() {
    // Signed distance to a disc of radius 7 at (20, 22) on a 91-node grid (0.5 m): every contour
    // vertex lies on the circle within the linear-interpolation error (≪ h), and the contour's
    // length approximates the circumference within 1 %.
    let grid = Grid::new([45.0, 45.0], 91);
    let (c, r) = ([20.0, 22.0], 7.0);
    let mut values = Vec::with_capacity(grid.len());
    for j in 0..grid.ny {
        for i in 0..grid.nx {
            let p = grid.node(i, j);
            values.push(((p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2)).sqrt() - r);
        }
    }
    let v = ValueGrid {
        grid,
        values,
        work: 0,
    };
    let segs = v.contour(0.0);
    assert!(segs.len() > 50, "{} segments", segs.len());
    let mut length = 0.0;
    for s in &segs {
        for p in s {
            let d = ((p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2)).sqrt();
            assert!((d - r).abs() < 0.02, "vertex at radius {d}");
        }
        length += ((s[1][0] - s[0][0]).powi(2) + (s[1][1] - s[0][1]).powi(2)).sqrt();
    }
    let circ = std::f64::consts::TAU * r;
    assert!(
        (length - circ).abs() / circ < 0.01,
        "length {length} vs {circ}"
    );
    // A level outside the range has no contour; infinite cells are skipped.
    assert!(v.contour(1e3).is_empty());
    let mut inf = v.clone();
    inf.values.iter_mut().for_each(|x| *x = f64::INFINITY);
    assert!(inf.contour(0.0).is_empty());
}

/// NeuroHJR-T's box policy without the stall guard: 2 s lookahead, 0.5 s dip tolerance.
fn lookahead_policy() -> PolicySettings {
    PolicySettings {
        lookahead: 2.0,
        dip_tolerance: 0.5,
        ring: 0,
        ..Default::default()
    }
}

/// ∇T of a synthetic field by central differences of step `h`.
fn central_gradient(f: &dyn hjr::TimeField, p: neurohjr::Point, h: f64) -> neurohjr::Point {
    let d = |e: neurohjr::Point| {
        (f.time([p[0] + e[0], p[1] + e[1]]) - f.time([p[0] - e[0], p[1] - e[1]])) / (2.0 * h)
    };
    [d([h, 0.0]), d([0.0, h])]
}

/// Chebyshev time to (40, 40), a slight rise away from x = 33 (a learned T is never exactly
/// level) and a barrier of +50 s over 30 < x < 40, 23 < y < 27: from (33, 22) every way up
/// climbs the barrier (one step at a time up to its edge) and every other move is slightly
/// uphill, the shape that stalls NeuroHJR-T in a disc's slow margin.
struct Shelf;

impl hjr::TimeField for Shelf {
    fn time(&self, p: neurohjr::Point) -> f64 {
        let cheb = (40.0 - p[0]).abs().max((40.0 - p[1]).abs());
        let bump = if p[0] > 30.0 && p[0] < 40.0 && p[1] > 23.0 && p[1] < 27.0 {
            50.0
        } else {
            0.0
        };
        cheb + 0.01 * (p[0] - 33.0).abs() + bump
    }
    fn time_gradient(&self, p: neurohjr::Point) -> Option<neurohjr::Point> {
        Some(central_gradient(self, p, 1e-4))
    }
}

#[test]
fn a_level_walk_leaves_a_shelf_where_the_plain_policy_stops() {
    use neurohjr::hjr::{StallGuard, TimeField, box_control};
    let (dynamics, plain) = (BoxDynamics::default(), lookahead_policy());
    // The plain policy climbs one step at a time to the barrier's edge and stays there: no
    // command lowers T.
    let mut start = [33.0, 22.0];
    for _ in 0..100 {
        let u = box_control(&Shelf, start, None, &plain, &dynamics).expect("T is finite");
        start = dynamics.step(start, u);
    }
    assert_eq!(
        box_control(&Shelf, start, None, &plain, &dynamics),
        Some([0.0, 0.0]),
        "at {start:?}"
    );
    assert!(
        (start[1] - 23.0).abs() < 0.11 && Shelf.time(start) < 40.0,
        "at {start:?}"
    );
    // A tolerance of 0 is the plain policy.
    let mut off = StallGuard::default();
    assert_eq!(
        off.control(&Shelf, start, None, &plain, &dynamics, 100),
        Some([0.0, 0.0])
    );
    // With the walk: sideways along the barrier, never reversing, never onto it, then up past
    // its end to the goal.
    let walk_settings = PolicySettings {
        level_tolerance: 0.1,
        ..plain
    };
    let mut walk = StallGuard::default();
    let mut p = start;
    let mut last: Option<neurohjr::Point> = None;
    let mut reached = false;
    for _ in 0..1000 {
        let u = walk
            .control(&Shelf, p, None, &walk_settings, &dynamics, 100)
            .expect("T is finite");
        if let Some(l) = last {
            assert!(
                u[0] * l[0] + u[1] * l[1] >= 0.0 || !walk.walking(),
                "reversed {l:?} → {u:?} at {p:?}"
            );
        }
        last = walk.walking().then_some(u);
        p = dynamics.step(p, u);
        // (The plain policy's 0.25 s probes may clip the barrier's square corner; a level move
        // never climbs it.)
        assert!(
            !walk.walking() || Shelf.time(p) < 40.0,
            "a level move onto the barrier at {p:?}"
        );
        if (p[0] - 40.0).hypot(p[1] - 40.0) < 0.5 {
            reached = true;
            break;
        }
    }
    assert!(reached, "the walk did not reach the goal, ended at {p:?}");
    // The walk is bounded: with at most 20 level steps it goes 2 m along the barrier, then the
    // plain policy takes it back down to where it stopped, and it stays.
    let mut short = StallGuard::default();
    let mut p = start;
    let mut far_x = p[0];
    for _ in 0..300 {
        let u = short
            .control(&Shelf, p, None, &walk_settings, &dynamics, 20)
            .expect("T is finite");
        p = dynamics.step(p, u);
        far_x = far_x.max(p[0]);
    }
    assert!(
        (far_x - start[0] - 2.0).abs() < 1e-9,
        "the capped walk went to x = {far_x}"
    );
    assert!(
        (p[0] - start[0]).abs() < 0.11 && p[1] == start[1],
        "the capped walk ended at {p:?}"
    );
}

/// A ridge of T along the diagonal x = y, falling off on both sides at 0.3 s/m, with a narrow
/// dip 0.25 m either side of it (slope 0.8 s/m), and a fall of 0.2 s/m along the ridge: each
/// side's gradient points across the dip and each side's 2 s lookahead, across the ridge, lowers
/// T — the box policy rocks on the spot, as NeuroHJR-T did on a learned T (goal-cluster).
struct Ridge;

impl hjr::TimeField for Ridge {
    fn time(&self, p: neurohjr::Point) -> f64 {
        let v = p[1] - p[0];
        30.0 - 0.2 * (p[0] + p[1]) - 0.3 * v.abs() + 0.8 * v.abs().min(0.25)
    }
    fn time_gradient(&self, p: neurohjr::Point) -> Option<neurohjr::Point> {
        Some(central_gradient(self, p, 1e-5))
    }
}

#[test]
fn a_hold_across_a_ridge_ends_the_rocking_of_the_plain_policy() {
    use neurohjr::hjr::{StallGuard, TimeField};
    let (dynamics, plain) = (BoxDynamics::default(), lookahead_policy());
    let start = [10.0, 9.9];
    let drive = |settings: &PolicySettings| {
        let mut guard = StallGuard::default();
        let mut p = start;
        let mut held = 0;
        for _ in 0..100 {
            let u = guard
                .control(&Ridge, p, None, settings, &dynamics, 100)
                .expect("T is finite");
            held += usize::from(guard.holding());
            p = dynamics.step(p, u);
        }
        (p, held)
    };
    // Without the hold: it rocks between two points 0.14 m apart, 10 s on the spot.
    let (p, held) = drive(&plain);
    assert!(
        (p[0] - start[0]).hypot(p[1] - start[1]) < 0.2 && held == 0,
        "the plain policy ended at {p:?}"
    );
    // With it: across the ridge and down its far side.
    let (p, held) = drive(&PolicySettings {
        ridge_hold: true,
        ..plain
    });
    assert!(
        (p[0] - start[0]).hypot(p[1] - start[1]) > 3.0
            && Ridge.time(p) < Ridge.time(start) - 1.0
            && held > 0,
        "the hold ended at {p:?} (T {:.2} from {:.2}), held {held} steps",
        Ridge.time(p),
        Ridge.time(start)
    );
}

#[test]
fn an_elongated_world_gets_square_cells() {
    // `Grid::uniform`, the solvers' grid: the square world's is `Grid::new`'s; 90 m × 30 m at
    // 181 nodes is 181 × 61 of 0.5 m, and a tall world the other way round.
    assert_eq!(
        Grid::uniform([45.0, 45.0], 181),
        Grid::new([45.0, 45.0], 181)
    );
    let g = Grid::uniform([90.0, 30.0], 181);
    assert_eq!((g.nx, g.ny), (181, 61));
    assert!((g.hx - 0.5).abs() < 1e-12 && (g.hy - 0.5).abs() < 1e-12);
    let g = Grid::uniform([30.0, 90.0], 181);
    assert_eq!((g.nx, g.ny), (61, 181));
    // Any size: `nodes` along the longer side, at least 3 along the shorter, and the cells'
    // sides within 1 / (2 (m − 1)) of each other where m is not held up at 3.
    for (w, h, n) in [
        (45.0, 17.3, 91),
        (1000.0, 50.0, 46),
        (3.0, 1.0, 3),
        (37.1, 20.9, 181),
        (20.0, 400.0, 401),
        (1.0, 1.0, 21),
    ] {
        let g = Grid::uniform([w, h], n);
        let (long, short) = (g.nx.max(g.ny), g.nx.min(g.ny));
        assert_eq!(long, n, "{w} × {h}");
        assert!(short >= 3, "{w} × {h}");
        assert!(
            (g.node(g.nx - 1, g.ny - 1)[0] - w).abs() < 1e-9,
            "the grid spans the world"
        );
        assert!(
            (g.node(g.nx - 1, g.ny - 1)[1] - h).abs() < 1e-9,
            "the grid spans the world"
        );
        if (n - 1) as f64 * w.min(h) / w.max(h) >= 1.5 {
            let rel = (g.hx - g.hy).abs() / g.hx.max(g.hy);
            assert!(rel <= 0.5 / (short - 1) as f64 + 1e-12, "{w} × {h}: {g:?}");
        }
    }
}

#[test]
fn a_node_budget_spreads_over_the_world_in_square_cells() {
    // About n² nodes whatever the shape: a square world's n × n, a 400 × 20 m corridor's 569 × 29.
    assert_eq!(
        Grid::with_budget([45.0, 45.0], 128),
        Grid::new([45.0, 45.0], 128)
    );
    let g = Grid::with_budget([400.0, 20.0], 128);
    assert_eq!((g.nx, g.ny), (569, 29));
    for world in [[90.0, 30.0], [30.0, 90.0], [1000.0, 50.0], [37.0, 21.0]] {
        let g = Grid::with_budget(world, 128);
        let ratio = g.len() as f64 / (128.0 * 128.0);
        assert!((0.9..1.1).contains(&ratio), "{world:?}: {g:?}");
        assert!(
            (g.hx - g.hy).abs() <= 0.05 * g.hx.max(g.hy),
            "{world:?}: {g:?}"
        );
    }
    // `sized` is the grid of given counts.
    let g = Grid::sized([90.0, 30.0], [10, 4]);
    assert_eq!((g.nx, g.ny, g.hx, g.hy), (10, 4, 10.0, 10.0));
}

#[test]
fn both_methods_stay_exact_in_free_space_on_an_elongated_world() {
    // 120 m × 20 m, the goal near one end: the sweep is exact for box control on square cells
    // (on the square count's 0.67 m × 0.11 m cells it was not), and the level set is as close
    // as on the paper's square world at the same spacing (0.5 m: max 0.65 s, mean 0.20 s there;
    // measured here max 0.445 s, mean 0.254 s: the error grows along the front's flat sides with
    // the distance, up to 108 m here against 40 m there).
    let s = Scenario {
        world: [120.0, 20.0],
        start: [2.0, 10.0],
        goal: [110.0, 12.0],
        ..Scenario::default()
    };
    s.validate().unwrap();
    let v = solve(&s, Method::Sweep, 241);
    assert_eq!((v.grid.nx, v.grid.ny), (241, 41));
    let (max, _) = errors(&s, &v);
    assert!(max < 1e-9, "sweep: max error {max}");
    let v = solve(&s, Method::Levelset, 241);
    let (max, mean) = errors(&s, &v);
    println!("levelset 241 × 41: max {max:.3} mean {mean:.3}");
    assert!(max < 0.6 && mean < 0.3, "levelset: max {max}, mean {mean}");
}

#[test]
fn the_level_set_reaches_the_far_corner_of_a_large_slow_world() {
    // 1000 m at u_max 0.5: T reaches ≈ 2000 s, past the default horizon of 1000 s, which cut
    // the far nodes off (∞) before the horizon grew with the grid.
    let s = Scenario {
        world: [1000.0, 1000.0],
        start: [5.0, 5.0],
        goal: [990.0, 990.0],
        goal_radius: 5.0,
        ..Scenario::default()
    };
    s.validate().unwrap();
    let mut st = SolveSettings::new(Method::Levelset, 201);
    st.u_max = 0.5;
    let v = hjr::solve(&s, &st).unwrap();
    let g = v.grid;
    let mut max_rel = 0.0f64;
    for j in 0..g.ny {
        for i in 0..g.nx {
            let exact = chebyshev_time_to_disc(g.node(i, j), s.goal, s.goal_radius, 0.5);
            let t = v.at(i, j);
            assert!(t.is_finite(), "node ({i}, {j}) cut off: exact {exact:.1} s");
            if exact >= 200.0 {
                max_rel = max_rel.max((t - exact).abs() / exact);
            }
        }
    }
    // Measured at 201 nodes (5 m cells): 2.7 % at most where T ≥ 200 s, T(0, 0) 1988.4 s
    // against 1970 exact.
    println!(
        "1000 m, u_max 0.5: max relative error {max_rel:.4} where T ≥ 200 s, T(0, 0) {:.1}",
        v.interpolate([0.0, 0.0])
    );
    assert!(v.interpolate([0.0, 0.0]) > 1900.0);
    assert!(max_rel < 0.04, "{max_rel}");
}
