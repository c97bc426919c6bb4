//! The grid-based controllers: straight line, and conventional HJR that replans on new obstacles.

use super::{ControlOutput, Controller, ControllerKind, Mode, Observation};
use crate::dynamics::BoxDynamics;
use crate::hjr::{self, HjrPolicy, Method, PolicySettings, SolveSettings};
use crate::scenario::Point;

/// Straight line to the goal at the full box speed along that line.
#[derive(Debug, Clone, Default)]
pub struct StraightController {
    /// Vehicle model (u_max, Δt).
    pub dynamics: BoxDynamics,
}

/// The straight-line command from `p` to `goal`: the direction scaled so its larger component is
/// u_max, shortened so one step does not overshoot the goal.
pub fn straight_control(p: Point, goal: Point, dynamics: &BoxDynamics) -> Point {
    let d = [goal[0] - p[0], goal[1] - p[1]];
    let linf = d[0].abs().max(d[1].abs());
    if linf <= 1e-12 {
        return [0.0, 0.0];
    }
    let full = dynamics.u_max / linf;
    let reach = 1.0 / dynamics.dt;
    let s = full.min(reach);
    [d[0] * s, d[1] * s]
}

impl Controller for StraightController {
    fn name(&self) -> &str {
        ControllerKind::Straight.name()
    }
    fn control(&mut self, obs: &Observation<'_>) -> ControlOutput {
        ControlOutput::simple(
            straight_control(obs.position, obs.map.goal, &self.dynamics),
            Mode::Straight,
        )
    }
}

/// Settings of the conventional HJR controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HjrControllerSettings {
    /// Grid method. Default level set (the paper's conventional solver).
    pub method: Method,
    /// Grid spacing, metres, of square cells: finer in a world under 20 cells long, coarser
    /// where the world would need more than [`MAX_REPLAN_NODES`]² nodes ([`replan_nodes`]).
    /// Default 0.5 (the paper's 45 m world: 91 nodes a side).
    pub spacing: f64,
    /// Policy dead band. Default 0.05.
    pub policy: PolicySettings,
}

impl Default for HjrControllerSettings {
    fn default() -> Self {
        Self {
            method: Method::Levelset,
            spacing: 0.5,
            policy: PolicySettings::default(),
        }
    }
}

/// Largest grid of one replan of [`HjrController`]: at most this squared, nodes in all.
pub const MAX_REPLAN_NODES: usize = 401;

/// Nodes along the longer side of a replan's grid ([`crate::hjr::Grid::uniform`], square cells)
/// for a world of size `world`: cells of `spacing`, finer in a world too small for 20 of them
/// along its longer side, coarser where that would be more than [`MAX_REPLAN_NODES`]² nodes in
/// all. The paper's 45 m world at 0.5 m: 91 × 91 nodes; a 400 m × 20 m corridor: 801 × 41
/// (a square count would give 1 m × 0.05 m cells and a level-set time step 20 × too small); a
/// 1000 m square world: 401 × 401; a 1 m world: 21 × 21 (3 × 3 would find the goal unreachable
/// from the start). Finer cells where the discs are small give the same runs within 0.3 s at
/// many times the compute (docs/method.md, "Alternatives considered").
pub fn replan_nodes(world: Point, spacing: f64) -> usize {
    let long = world[0].max(world[1]);
    let short = world[0].min(world[1]);
    let mut h = spacing.min(long / 20.0);
    if !(h > 0.0 && h.is_finite()) {
        h = long / 20.0;
    }
    let budget = (MAX_REPLAN_NODES * MAX_REPLAN_NODES) as f64;
    let cells = (long / h + 1.0) * (short / h + 1.0);
    if cells > budget {
        // Both counts shrink by the same factor; 1 % more keeps the +1 nodes under the budget.
        h *= (cells / budget).sqrt() * 1.01;
    }
    (((long / h).round() as usize).saturating_add(1)).clamp(3, 4001)
}

/// Conventional HJR: re-solves T on a coarse grid with the known obstacles whenever the map
/// changes, then follows u*.
#[derive(Debug, Clone)]
pub struct HjrController {
    /// Settings.
    pub settings: HjrControllerSettings,
    /// Vehicle model.
    pub dynamics: BoxDynamics,
    policy: Option<HjrPolicy>,
    version: u64,
    /// Number of solves so far.
    pub solves: usize,
}

impl HjrController {
    /// A controller with these settings.
    pub fn new(settings: HjrControllerSettings, dynamics: BoxDynamics) -> Self {
        Self {
            settings,
            dynamics,
            policy: None,
            version: 0,
            solves: 0,
        }
    }

    /// The current plan's value grid, if any.
    pub fn value(&self) -> Option<&hjr::ValueGrid> {
        self.policy.as_ref().map(|p| &p.value)
    }
}

impl Controller for HjrController {
    fn name(&self) -> &str {
        ControllerKind::Hjr.name()
    }
    fn reset(&mut self) {
        self.policy = None;
        self.version = 0;
        self.solves = 0;
    }
    fn control(&mut self, obs: &Observation<'_>) -> ControlOutput {
        let mut replanned = false;
        let mut work = 0;
        if self.policy.is_none() || obs.map_version != self.version {
            let nodes = replan_nodes(obs.map.world, self.settings.spacing);
            let mut st = SolveSettings::new(self.settings.method, nodes);
            st.u_max = self.dynamics.u_max;
            // Settings built here are always valid; fall back to holding still if not.
            match hjr::solve(obs.map, &st) {
                Ok(v) => {
                    work = v.work;
                    self.policy = Some(HjrPolicy {
                        value: v,
                        settings: self.settings.policy,
                    });
                }
                Err(_) => return ControlOutput::simple([0.0, 0.0], Mode::Hold),
            }
            self.version = obs.map_version;
            self.solves += 1;
            replanned = true;
        }
        let rd = obs.map.unsafe_radius();
        let u = self
            .policy
            .as_ref()
            .and_then(|p| p.control(obs.position, &obs.map.obstacles, rd, &self.dynamics));
        ControlOutput {
            u: u.unwrap_or([0.0, 0.0]),
            mode: Mode::Hjr,
            replanned,
            work,
            unreachable: u.is_none(),
        }
    }
}
