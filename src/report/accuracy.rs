//! Value accuracy: the networks' V and T against the grid solvers' on a node grid.

use crate::dynamics::unsafe_distance;
use crate::hjr::{self, HjrPolicy, Method, PolicySettings, SolveSettings};
use crate::pinn::PinnWeights;
use crate::scenario::Scenario;
use serde::{Deserialize, Serialize};

/// Value accuracy of one network.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AccuracyRow {
    /// Scenario.
    pub scenario: String,
    /// Mean |V_nn − V_true| over the grid nodes.
    pub mae: f64,
    /// Largest |V_nn − V_true|.
    pub max_error: f64,
    /// IoU of the safe sets {V_nn ≥ 0} and {V_true ≥ 0}.
    pub safe_iou: f64,
    /// Mean angle between the network's control and the grid-optimal control on free space,
    /// degrees.
    pub control_angle_deg: f64,
}

/// NeuroHJR-T's learned time against the sweep solver's T on one world.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReachAccuracyRow {
    /// Scenario.
    pub scenario: String,
    /// Grid nodes per axis.
    pub nodes: usize,
    /// Nodes compared: at least 0.5 m from every unsafe disc, with a finite sweep T.
    pub compared: usize,
    /// Median |T_nn − T_sweep|, s.
    pub median_error_s: f64,
    /// 95th percentile of |T_nn − T_sweep|, s.
    pub p95_error_s: f64,
    /// Largest |T_nn − T_sweep|, s.
    pub max_error_s: f64,
    /// T_nn at the start, s.
    pub t_start_nn: f64,
    /// The sweep solver's T at the start, s.
    pub t_start_grid: f64,
}

/// Compares a NeuroHJR-T model's T with the sweep solver's on `nodes` per axis.
pub fn reach_accuracy(name: &str, s: &Scenario, w: &PinnWeights, nodes: usize) -> ReachAccuracyRow {
    let grid = hjr::solve(s, &SolveSettings::new(Method::Sweep, nodes)).ok();
    let mut errs = Vec::new();
    let (mut t_start_grid, mut t_start_nn) = (f64::NAN, f64::NAN);
    if let Some(g) = &grid {
        let (tn, _) = w.field(&g.grid);
        let rd = s.unsafe_radius();
        for j in 0..g.grid.ny {
            for i in 0..g.grid.nx {
                let p = g.grid.node(i, j);
                let k = g.grid.idx(i, j);
                if unsafe_distance(p, &s.obstacles, rd) >= 0.5 && g.values[k].is_finite() {
                    errs.push((tn[k] - g.values[k]).abs());
                }
            }
        }
        t_start_grid = g.interpolate(s.start);
        t_start_nn = crate::hjr::TimeField::time(w, s.start);
    }
    errs.sort_by(f64::total_cmp);
    let q = |f: f64| {
        if errs.is_empty() {
            f64::NAN
        } else {
            errs[((errs.len() - 1) as f64 * f).round() as usize]
        }
    };
    ReachAccuracyRow {
        scenario: name.to_string(),
        nodes,
        compared: errs.len(),
        median_error_s: q(0.5),
        p95_error_s: q(0.95),
        max_error_s: q(1.0),
        t_start_nn,
        t_start_grid,
    }
}

/// V_nn against V_true and the network's control against the grid-optimal control.
pub fn accuracy(name: &str, s: &Scenario, w: &PinnWeights, nodes: usize, clip: f64) -> AccuracyRow {
    let grid = hjr::Grid::uniform(s.world, nodes);
    let (mut sum, mut max, mut inter, mut union) = (0.0, 0.0f64, 0usize, 0usize);
    let t = hjr::solve(s, &SolveSettings::new(Method::Sweep, nodes)).ok();
    let policy = t.map(|value| HjrPolicy {
        value,
        settings: PolicySettings::default(),
    });
    let (mut ang, mut n_ang) = (0.0, 0usize);
    let rd = s.unsafe_radius();
    let dynamics = crate::dynamics::BoxDynamics::default();
    for j in 0..grid.ny {
        for i in 0..grid.nx {
            let p = grid.node(i, j);
            let (u, v) = w.eval(p);
            let vt = crate::pinn::v_true(p, s, clip);
            let e = (v - vt).abs();
            sum += e;
            max = max.max(e);
            let (a, b) = (v >= 0.0, vt >= 0.0);
            inter += usize::from(a && b);
            union += usize::from(a || b);
            if let Some(pol) = &policy
                && unsafe_distance(p, &s.obstacles, rd) > 0.0
                && crate::dynamics::goal_distance(p, s) > 0.0
                && let Some(us) = pol.control(p, &s.obstacles, rd, &dynamics)
            {
                let (nu, ns) = (u[0].hypot(u[1]), us[0].hypot(us[1]));
                if nu > 1e-9 && ns > 1e-9 {
                    let c = ((u[0] * us[0] + u[1] * us[1]) / (nu * ns)).clamp(-1.0, 1.0);
                    ang += c.acos().to_degrees();
                    n_ang += 1;
                }
            }
        }
    }
    AccuracyRow {
        scenario: name.to_string(),
        mae: sum / grid.len() as f64,
        max_error: max,
        safe_iou: if union > 0 {
            inter as f64 / union as f64
        } else {
            1.0
        },
        control_angle_deg: if n_ang > 0 {
            ang / n_ang as f64
        } else {
            f64::NAN
        },
    }
}
