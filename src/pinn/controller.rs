//! The NeuroHJR switching controller: straight line, network control near sensed obstacles.

use super::PinnWeights;
use crate::dynamics::{BoxDynamics, segment_unsafe_distance};
use crate::sim::controllers::straight_control;
use crate::sim::{ControlOutput, Controller, Mode, Observation};

/// When to switch. Defaults: switch when the next straight step would come within 0.3 m of a
/// sensed unsafe disc; resume when the whole segment to the goal clears them by 0.3 m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NeuroHjrSettings {
    /// Switch to the network when the next straight step's clearance drops below this, m.
    pub switch_margin: f64,
    /// Resume the straight line when the segment to the goal clears every sensed unsafe disc
    /// by this much, m (≥ `switch_margin`, so the modes do not chatter).
    pub resume_margin: f64,
    /// Scale the network's control to the full box speed along its direction. Default true.
    pub full_speed: bool,
}

impl Default for NeuroHjrSettings {
    fn default() -> Self {
        Self {
            switch_margin: 0.3,
            resume_margin: 0.3,
            full_speed: true,
        }
    }
}

/// Straight line to the goal; the network's control while a sensed obstacle is in the way.
#[derive(Debug, Clone)]
pub struct NeuroHjrController {
    /// The trained network.
    pub weights: PinnWeights,
    /// Switching settings.
    pub settings: NeuroHjrSettings,
    /// Vehicle model.
    pub dynamics: BoxDynamics,
    neural: bool,
}

impl NeuroHjrController {
    /// A controller driving with `weights`.
    pub fn new(weights: PinnWeights, settings: NeuroHjrSettings, dynamics: BoxDynamics) -> Self {
        Self {
            weights,
            settings,
            dynamics,
            neural: false,
        }
    }
}

impl Controller for NeuroHjrController {
    fn name(&self) -> &str {
        "neurohjr"
    }
    fn reset(&mut self) {
        self.neural = false;
    }
    fn control(&mut self, obs: &Observation<'_>) -> ControlOutput {
        let p = obs.position;
        let rd = obs.map.unsafe_radius();
        let known = &obs.map.obstacles;
        let straight = straight_control(p, obs.map.goal, &self.dynamics);
        if self.neural {
            if segment_unsafe_distance(p, obs.map.goal, known, rd) >= self.settings.resume_margin {
                self.neural = false;
            }
        } else {
            let next = self.dynamics.step(p, straight);
            if segment_unsafe_distance(p, next, known, rd) < self.settings.switch_margin {
                self.neural = true;
            }
        }
        if self.neural {
            let (u, _) = self.weights.eval(p);
            // The network gives the direction; drive it at the full box speed (the control head
            // learns small magnitudes where L_PDE and L_goal disagree, and the vehicle would
            // crawl).
            let linf = u[0].abs().max(u[1].abs());
            let u = if self.settings.full_speed && linf > 1e-6 {
                let k = self.dynamics.u_max / linf;
                [u[0] * k, u[1] * k]
            } else {
                u
            };
            ControlOutput {
                u,
                mode: Mode::Neural,
                replanned: false,
                work: 1,
                unreachable: false,
            }
        } else {
            ControlOutput::simple(straight, Mode::Straight)
        }
    }
}
