//! Dynamics and signed distances.

use neurohjr::dynamics::*;
use neurohjr::scenario::Scenario;

#[test]
fn euler_step_clamps_to_the_box() {
    let d = BoxDynamics::default();
    assert_eq!(d.step([1.0, 1.0], [5.0, -5.0]), [1.1, 0.9]);
    assert_eq!(d.step([1.0, 1.0], [f64::NAN, 0.5]), [1.0, 1.05]);
}

#[test]
fn unsafe_distance_and_gradient_match_finite_differences() {
    let obs = [[10.0, 10.0], [20.0, 12.0]];
    let p = [14.0, 13.0];
    let (l, g) = unsafe_distance_grad(p, &obs, 3.0);
    assert!((l - (5.0 - 3.0)).abs() < 1e-12);
    let h = 1e-6;
    for k in 0..2 {
        let mut a = p;
        let mut b = p;
        a[k] -= h;
        b[k] += h;
        let fd = (unsafe_distance(b, &obs, 3.0) - unsafe_distance(a, &obs, 3.0)) / (2.0 * h);
        assert!((fd - g[k]).abs() < 1e-6, "{k}: {fd} vs {}", g[k]);
    }
    assert_eq!(unsafe_distance(p, &[], 3.0), f64::INFINITY);
    let s = Scenario::default();
    assert!((goal_distance([40.0, 43.0], &s) - 2.5).abs() < 1e-12);
}

#[test]
fn chebyshev_time_to_disc_is_exact_on_axes_and_diagonals() {
    let c = [0.0, 0.0];
    assert!((chebyshev_time_to_disc([10.0, 0.0], c, 0.5, 1.0) - 9.5).abs() < 1e-12);
    assert!((chebyshev_time_to_disc([10.0, 3.0], c, 0.5, 1.0) - 9.5).abs() < 1e-12);
    let diag = 10.0 - 0.5 / 2f64.sqrt();
    assert!((chebyshev_time_to_disc([10.0, 10.0], c, 0.5, 1.0) - diag).abs() < 1e-12);
    assert!((chebyshev_time_to_disc([10.0, 10.0], c, 0.5, 2.0) - diag / 2.0).abs() < 1e-12);
    assert_eq!(chebyshev_time_to_disc([0.1, 0.1], c, 0.5, 1.0), 0.0);
    // Brute force: min over points of the disc of the L∞ distance.
    for p in [[7.0, 2.0], [5.0, 4.9], [-3.0, 8.0], [0.4, 0.6]] {
        let mut best = f64::INFINITY;
        for k in 0..200_000 {
            let a = k as f64 / 200_000.0 * std::f64::consts::TAU;
            let q = [0.5 * a.cos(), 0.5 * a.sin()];
            best = best.min((p[0] - q[0]).abs().max((p[1] - q[1]).abs()));
        }
        let exact = chebyshev_time_to_disc(p, c, 0.5, 1.0);
        assert!(
            (best.max(0.0) - exact).abs() < 1e-4,
            "{p:?}: {best} vs {exact}"
        );
    }
}

#[test]
fn segment_distance_sees_the_closest_point() {
    assert!((segment_point_distance([0.0, 0.0], [10.0, 0.0], [5.0, 2.0]) - 2.0).abs() < 1e-12);
    assert!((segment_point_distance([0.0, 0.0], [10.0, 0.0], [12.0, 0.0]) - 2.0).abs() < 1e-12);
    assert!(segment_unsafe_distance([0.0, 0.0], [10.0, 0.0], &[[5.0, 2.0]], 3.0) < 0.0);
}
