//! The NeuroHJR switching controller: straight line, network control near sensed obstacles.

use super::PinnWeights;
use crate::dynamics::{BoxDynamics, segment_unsafe_distance, step_keeps_out, unsafe_distance};
use crate::scenario::{Point, Scenario};
use crate::sim::controllers::straight_control;
use crate::sim::{ControlOutput, Controller, Mode, Observation};
use serde::{Deserialize, Serialize};

/// Where the avoidance command comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ControlSource {
    /// The network's control head (the paper).
    Head,
    /// The network's value head: the straight-line command through the learned-value filter
    /// (goal alignment subject to ∇V·u ≥ 0 near V = 0, the condition L_PDE and L_goal encode).
    Value,
}

/// When NeuroHJR hands the straight line over to the network. The paper says both: "upon
/// sensing an obstacle, it switches to NeuroHJR-generated control" (its method) and "triggers …
/// when it is on the verge of entering any unsafe region" (its simulations).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
#[cfg_attr(not(target_arch = "wasm32"), derive(clap::ValueEnum))]
#[cfg_attr(not(target_arch = "wasm32"), value(rename_all = "lower"))]
pub enum SwitchRule {
    /// On the verge: when the next straight step would come within `switch_margin` of a sensed
    /// unsafe disc.
    #[default]
    Verge,
    /// Upon sensing: as soon as a sensed unsafe disc comes within `switch_margin` of the straight
    /// segment to the goal, so the sensor range decides when the avoidance starts.
    Sense,
}

crate::names!(SwitchRule, "switch rule", {
    Verge => "verge",
    Sense => "sense",
});

/// When to switch. Defaults: switch when the next straight step would come within 0.3 m of a
/// sensed unsafe disc; resume when the whole segment to the goal clears them by 0.3 m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NeuroHjrSettings {
    /// When to switch to the network. Default [`SwitchRule::Verge`].
    pub switch: SwitchRule,
    /// Switch to the network when the clearance the rule watches (the next straight step's, or
    /// the whole segment to the goal's) drops below this, m.
    pub switch_margin: f64,
    /// Resume the straight line when the segment to the goal clears every sensed unsafe disc
    /// by this much, m (≥ `switch_margin`, so the modes do not chatter).
    pub resume_margin: f64,
    /// Scale the network's control to the full box speed along its direction. Default true.
    pub full_speed: bool,
    /// Where the avoidance command comes from. Default the control head.
    pub source: ControlSource,
    /// Width of the learned-value safety filter, m of V (0 turns it off). Default 1.0.
    pub filter_band: f64,
    /// One-step safety check against the sensed obstacles, the same check the grid policy makes:
    /// where the network's command would step into a sensed unsafe disc (or deeper into one),
    /// or out of the world, the safe direction of [`CHECK_DIRECTIONS`] closest to it is driven
    /// instead, and the step is recorded as [`Mode::SafetyCheck`]. Default true; false shows the
    /// network alone.
    pub safety_check: bool,
}

/// Directions the safety check chooses from (evenly spaced, at the full box speed).
pub const CHECK_DIRECTIONS: usize = 32;

impl Default for NeuroHjrSettings {
    fn default() -> Self {
        Self {
            switch: SwitchRule::Verge,
            switch_margin: 0.3,
            resume_margin: 0.3,
            full_speed: true,
            filter_band: 1.0,
            source: ControlSource::Head,
            safety_check: true,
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
    /// Which way round the current avoidance slides (+1 or −1), chosen once per avoidance.
    side: Option<f64>,
}

impl NeuroHjrController {
    /// A controller driving with `weights`.
    pub fn new(weights: PinnWeights, settings: NeuroHjrSettings, dynamics: BoxDynamics) -> Self {
        Self {
            weights,
            settings,
            dynamics,
            neural: false,
            side: None,
        }
    }
}

impl NeuroHjrController {
    /// `u` at the full box speed along its direction, when `full_speed` is set.
    fn full_speed(&self, u: [f64; 2]) -> [f64; 2] {
        if self.settings.full_speed {
            box_speed(u, self.dynamics.u_max)
        } else {
            u
        }
    }

    /// The learned-value safety filter. Within `filter_band` of the learned boundary V = 0 the
    /// command is replaced by the tangent of the learned level set (u ⟂ ∇V, the condition L_PDE
    /// trains the control head towards), at the command's speed and always the same way round for
    /// the whole avoidance: the way that pointed to the goal at the first contact. Below half the
    /// band it is also pushed out along ∇V (why a tangent and not a projection: `docs/method.md`).
    fn filter(
        &mut self,
        u: [f64; 2],
        v: f64,
        g: [f64; 2],
        p: [f64; 2],
        goal: [f64; 2],
    ) -> [f64; 2] {
        let band = self.settings.filter_band;
        let gn = (g[0] * g[0] + g[1] * g[1]).sqrt();
        if band <= 0.0 || v >= band || gn < 1e-9 {
            return u;
        }
        let n = [g[0] / gn, g[1] / gn];
        let t = [-n[1], n[0]];
        let side = *self.side.get_or_insert_with(|| {
            let r = [goal[0] - p[0], goal[1] - p[1]];
            if t[0] * r[0] + t[1] * r[1] >= 0.0 {
                1.0
            } else {
                -1.0
            }
        });
        let speed = u[0].hypot(u[1]);
        let mut w = [side * t[0] * speed, side * t[1] * speed];
        if v < 0.5 * band {
            let k = (0.5 * band - v) / (0.5 * band);
            w = [w[0] + k * n[0], w[1] + k * n[1]];
        }
        w
    }
}

/// The one-step safety check both networks' controllers share: `u` if its step from `p` keeps
/// out of the sensed unsafe discs of `map` (or, from inside one, gets no deeper) and inside the
/// world (when it starts there), else the closest safe direction of [`CHECK_DIRECTIONS`] at the
/// full box speed, else a stop. The flag says whether `u` was replaced.
pub fn safety_check(p: Point, u: Point, map: &Scenario, dynamics: &BoxDynamics) -> (Point, bool) {
    let known = &map.obstacles;
    let rd = map.unsafe_radius();
    let here = unsafe_distance(p, known, rd);
    let inside = map.within(p);
    let safe = |u: Point| {
        let q = dynamics.step(p, u);
        (!inside || map.within(q)) && step_keeps_out(p, q, known, rd, here, 0.0)
    };
    if safe(u) {
        return (u, false);
    }
    // Closest in direction: the largest cosine with `u` (|u| is the same for every candidate,
    // so it is left out).
    let mut best: Option<(f64, Point)> = None;
    for c in crate::hjr::box_ring(CHECK_DIRECTIONS, dynamics.u_max) {
        let score = (c[0] * u[0] + c[1] * u[1]) / c[0].hypot(c[1]);
        if safe(c) && best.is_none_or(|(b, _)| score > b) {
            best = Some((score, c));
        }
    }
    (best.map_or([0.0, 0.0], |(_, c)| c), true)
}

/// `u` scaled along its direction to |u|∞ = `u_max` (unchanged when it is nearly zero).
fn box_speed(u: Point, u_max: f64) -> Point {
    let linf = u[0].abs().max(u[1].abs());
    if linf > 1e-6 {
        let k = u_max / linf;
        [u[0] * k, u[1] * k]
    } else {
        u
    }
}

impl Controller for NeuroHjrController {
    fn name(&self) -> &str {
        crate::sim::ControllerKind::NeuroHjr.name()
    }
    fn reset(&mut self) {
        self.neural = false;
        self.side = None;
    }
    fn control(&mut self, obs: &Observation<'_>) -> ControlOutput {
        let p = obs.position;
        let rd = obs.map.unsafe_radius();
        let known = &obs.map.obstacles;
        let straight = straight_control(p, obs.map.goal, &self.dynamics);
        if self.neural {
            if segment_unsafe_distance(p, obs.map.goal, known, rd) >= self.settings.resume_margin {
                self.neural = false;
                self.side = None;
            }
        } else {
            let watched = match self.settings.switch {
                SwitchRule::Verge => self.dynamics.step(p, straight),
                SwitchRule::Sense => obs.map.goal,
            };
            if segment_unsafe_distance(p, watched, known, rd) < self.settings.switch_margin {
                self.neural = true;
            }
        }
        if self.neural {
            let (u, v, g) = self.weights.eval_with_grad(p);
            // The network gives the direction; drive it at the full box speed (the control head
            // learns small magnitudes where L_PDE and L_goal disagree, and the vehicle would
            // crawl). The filter acts on the full-speed command.
            let base = match self.settings.source {
                ControlSource::Head => u,
                ControlSource::Value => straight,
            };
            let u = self.full_speed(base);
            let filtered = self.filter(u, v, g, p, obs.map.goal);
            let u = self.full_speed(filtered);
            let (u, replaced) = if self.settings.safety_check {
                safety_check(p, u, obs.map, &self.dynamics)
            } else {
                (u, false)
            };
            ControlOutput {
                u,
                mode: if replaced {
                    Mode::SafetyCheck
                } else {
                    Mode::Neural
                },
                replanned: false,
                work: 1,
                unreachable: false,
            }
        } else {
            ControlOutput::simple(straight, Mode::Straight)
        }
    }
}

/// When NeuroHJR-T drives its learned policy.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
#[cfg_attr(not(target_arch = "wasm32"), derive(clap::ValueEnum))]
#[cfg_attr(not(target_arch = "wasm32"), value(rename_all = "lower"))]
pub enum Engage {
    /// From the start: the network knows the world it was trained on, so it plans the whole
    /// route (chosen by measurement, docs/results.md).
    #[default]
    Start,
    /// Only while a sensed unsafe disc is within the margin of the straight segment to the goal
    /// (the paper's switching, upon sensing); the straight line otherwise.
    Sensed,
}

crate::names!(Engage, "engage rule", {
    Start => "start",
    Sensed => "sensed",
});

/// Settings of the NeuroHJR-T controller. Defaults: from the start, the grid policy's dead band,
/// a 2 s lookahead, the safety check on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReachControllerSettings {
    /// When the learned policy drives. Default [`Engage::Start`].
    pub engage: Engage,
    /// The box policy: dead band 0.05 (the grid's), lookahead 2 s with a dip tolerance of
    /// 0.5 s (a learned T has shallow dips that a one-step judgement takes for minima; its
    /// barrier climbs far faster than the tolerance); a level walk where nothing lowers T
    /// (level within 0.1 s) and a hold across ridges where it rocks
    /// ([`crate::hjr::StallGuard`]). Chosen by measurement, docs/method.md.
    pub policy: crate::hjr::PolicySettings,
    /// With [`Engage::Sensed`]: engage within this clearance of the straight segment, m.
    /// Default 0.3 (NeuroHJR's margin).
    pub switch_margin: f64,
    /// The one-step safety check against the sensed obstacles ([`safety_check`]). Default true;
    /// false is the network alone.
    pub safety_check: bool,
}

impl Default for ReachControllerSettings {
    fn default() -> Self {
        Self {
            engage: Engage::Start,
            policy: crate::hjr::PolicySettings {
                lookahead: 2.0,
                dip_tolerance: 0.5,
                level_tolerance: 0.1,
                ridge_hold: true,
                ring: 0,
                ..Default::default()
            },
            switch_margin: 0.3,
            safety_check: true,
        }
    }
}

/// NeuroHJR-T: u = −u_max·sign(∇T_nn) through the grid policy's code ([`crate::hjr::box_control`])
/// on the learned time, no replanning.
#[derive(Debug, Clone)]
pub struct ReachController {
    /// A reach model ([`super::ValueKind::Reach`]).
    pub weights: PinnWeights,
    /// Settings.
    pub settings: ReachControllerSettings,
    /// Vehicle model.
    pub dynamics: BoxDynamics,
    /// Where nothing lowers T_nn or the policy rocks: the level walk and the hold.
    guard: crate::hjr::StallGuard,
}

impl ReachController {
    /// A controller driving by `weights` (a reach model).
    pub fn new(
        weights: PinnWeights,
        settings: ReachControllerSettings,
        dynamics: BoxDynamics,
    ) -> Self {
        Self {
            weights,
            settings,
            dynamics,
            guard: Default::default(),
        }
    }
}

impl Controller for ReachController {
    fn name(&self) -> &str {
        "neurohjr-t"
    }
    fn reset(&mut self) {
        self.guard.reset();
    }
    fn control(&mut self, obs: &Observation<'_>) -> ControlOutput {
        let p = obs.position;
        let known = &obs.map.obstacles;
        let rd = obs.map.unsafe_radius();
        let engaged = match self.settings.engage {
            Engage::Start => true,
            Engage::Sensed => {
                segment_unsafe_distance(p, obs.map.goal, known, rd) < self.settings.switch_margin
            }
        };
        if !engaged {
            self.guard.reset();
            return ControlOutput::simple(
                straight_control(p, obs.map.goal, &self.dynamics),
                Mode::Straight,
            );
        }
        // Where nothing lowers T_nn (a level walk, for at most the stall check's span) or the
        // policy rocks (a hold across the ridge): the stall guard; elsewhere the plain policy.
        let u = self.guard.control(
            &self.weights,
            p,
            None,
            &self.settings.policy,
            &self.dynamics,
            crate::sim::STALL_STEPS,
        );
        let (u, replaced) = match u {
            Some(u) if self.settings.safety_check => safety_check(p, u, obs.map, &self.dynamics),
            Some(u) => (u, false),
            None => ([0.0, 0.0], false),
        };
        ControlOutput {
            u,
            mode: if replaced {
                Mode::SafetyCheck
            } else {
                Mode::Neural
            },
            replanned: false,
            work: 1,
            unreachable: false,
        }
    }
}

/// The controller a network drives, by its kind: [`NeuroHjrController`] with `settings` for the
/// safety value, [`ReachController`] (engaged by `engage`, with the safety check of `settings`)
/// for NeuroHJR-T. The CLI, the worker, the Monte Carlo and the verification build network
/// controllers here.
pub fn network_controller(
    w: &PinnWeights,
    settings: NeuroHjrSettings,
    engage: Engage,
    dynamics: BoxDynamics,
) -> Box<dyn Controller + Send> {
    match w.config.kind {
        super::ValueKind::Safety => {
            Box::new(NeuroHjrController::new(w.clone(), settings, dynamics))
        }
        super::ValueKind::Reach => Box::new(ReachController::new(
            w.clone(),
            ReachControllerSettings {
                safety_check: settings.safety_check,
                engage,
                ..ReachControllerSettings::default()
            },
            dynamics,
        )),
    }
}
