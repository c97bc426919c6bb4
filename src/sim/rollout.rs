//! The rollout loop: sense, control, step, check; with a time limit, an optional compute-latency
//! model, and the run's metrics.

use super::{Controller, Mode, Observation, Sensor};
use crate::dynamics::{BoxDynamics, goal_distance, segment_point_distance};
use crate::scenario::{Point, Scenario};
use serde::{Deserialize, Serialize};
use web_time::Instant;

/// How replanning time stalls the vehicle (it holds still, u = 0, while a plan is computed).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Latency {
    /// Only motion time counts.
    #[default]
    None,
    /// The wall time of each replanning step on this machine.
    Measured,
    /// A deterministic cost: the step's work units × this many seconds per unit.
    Modeled(f64),
}

/// Settings of one rollout.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RolloutConfig {
    /// Vehicle model. Default u_max 1, Δt 0.1.
    pub dynamics: BoxDynamics,
    /// Sensor range ρ, metres. Default 5.
    pub sensor_range: f64,
    /// Time limit, s, of a run in a world up to the paper's 45 m × 45 m at u_max 1 m/s; a larger
    /// world, or a slower vehicle, scales it ([`RolloutConfig::time_limit`]). Default 300.
    pub max_time: f64,
    /// Compute-latency model. Default none.
    pub latency: Latency,
}

impl Default for RolloutConfig {
    fn default() -> Self {
        Self {
            dynamics: BoxDynamics::default(),
            sensor_range: 5.0,
            max_time: 300.0,
            latency: Latency::None,
        }
    }
}

impl RolloutConfig {
    /// The time limit of a run in a world of size `world`: `max_time` × [`RolloutConfig::scale`],
    /// so a 400 m corridor gets 1400 s where 300 s could not cover its length. Never shorter
    /// than `max_time`.
    pub fn time_limit(&self, world: Point) -> f64 {
        self.max_time * self.scale(world)
    }

    /// How much longer than in the paper's world a run in a world of size `world` may take:
    /// max(1, (W + H) / (90 m · u_max)), the half-perimeter against the paper world's 90 m at
    /// 1 m/s (1 where that is not finite).
    pub fn scale(&self, world: Point) -> f64 {
        let scale = (world[0] + world[1]) / (90.0 * self.dynamics.u_max);
        if scale.is_finite() {
            scale.max(1.0)
        } else {
            1.0
        }
    }
}

/// Why a run ended without reaching the goal.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Reason {
    /// The time limit passed.
    Timeout,
    /// The controller found the goal unreachable.
    Unreachable,
    /// The vehicle entered a physical obstacle.
    Collided,
    /// The vehicle stopped making progress: it has stayed within [`STALL_RADIUS`] for
    /// [`STALL_STEPS`] steps (10 s), whatever drives it (NeuroHJR-T at a spurious minimum of its
    /// learned time, a controller that stops).
    Stalled,
    /// The vehicle came back, moving, to where it was at least [`LOOP_STEPS`] steps before, in
    /// the same mode and with nothing new sensed since ([`LOOP_CELL`]): the controllers are
    /// functions of the position, their mode and the map, so such a run goes round the same
    /// loop until the time limit.
    Looping,
    /// The vehicle has come no closer to the goal (by [`PROGRESS_M`] of its distance to
    /// the goal region) for [`PROGRESS_S`] seconds with nothing new sensed: it wanders, moving, where it is
    /// neither still ([`Reason::Stalled`]) nor on a closed loop ([`Reason::Looping`]).
    #[serde(rename = "no progress")]
    NoProgress,
}

crate::names!(Reason, "reason", {
    Timeout => "timeout",
    Unreachable => "unreachable",
    Collided => "collided",
    Stalled => "stalled",
    Looping => "looping",
    NoProgress => "no progress",
});

impl Reason {
    /// The reasons a run ends early, before its time limit, without a collision: the order of
    /// the tables' columns.
    pub const EARLY: [Reason; 4] = [
        Reason::Stalled,
        Reason::Looping,
        Reason::NoProgress,
        Reason::Unreachable,
    ];
}

/// A run ends as [`Reason::Stalled`] when its last this many positions (10 s at Δt = 0.1 s) lie
/// within [`STALL_RADIUS`] of the newest.
pub const STALL_STEPS: usize = 100;

/// See [`STALL_STEPS`], m.
pub const STALL_RADIUS: f64 = 0.5;

/// A revisit ends a run as [`Reason::Looping`] when it comes at least this many steps (10 s at
/// Δt = 0.1 s) after the first visit: consecutive steps at 1–1.4 m/s share a cell, a loop does
/// not come back sooner.
pub const LOOP_STEPS: usize = 100;

/// The size of the cells that count as "the same place" for [`Reason::Looping`], m: below a
/// step at the box speed's minimum (0.1 m at 1 m/s × 0.1 s) times two, so that a loop's
/// path, which passes within half a step of its earlier points, is caught on its second lap.
pub const LOOP_CELL: f64 = 0.2;

/// A run ends as [`Reason::NoProgress`] when it has not come [`PROGRESS_M`] closer to the goal
/// than its best for this long, s of motion (hold time not counted; in the paper's world at u_max 1 m/s; scaled like the time
/// limit, [`RolloutConfig::time_limit`]), with nothing new sensed. A route round an obstacle
/// moves away from the goal for a few seconds; 30 s is a third of the paper world's
/// half-perimeter at full speed.
pub const PROGRESS_S: f64 = 30.0;

/// See [`PROGRESS_S`]: the gain in the distance to the goal region ([`goal_distance`]) that
/// counts as progress, m.
pub const PROGRESS_M: f64 = 0.5;

/// Where a run has been since the map last changed: for each [`LOOP_CELL`] and mode, the first
/// and the last step that ended in it.
#[derive(Debug, Clone, Default)]
struct Visits {
    steps: std::collections::HashMap<(i64, i64, u8), (usize, usize)>,
}

impl Visits {
    /// Records the step `step` that moved to `q` in `mode`; true when this is a loop's revisit.
    fn revisit(&mut self, q: Point, mode: Mode, step: usize) -> bool {
        if !(q[0].is_finite() && q[1].is_finite()) {
            return false;
        }
        // The safety check's replacements are the same avoidance as the network's own steps.
        let family = match mode {
            Mode::SafetyCheck => Mode::Neural,
            m => m,
        } as u8;
        let key = (
            (q[0] / LOOP_CELL).floor() as i64,
            (q[1] / LOOP_CELL).floor() as i64,
            family,
        );
        let (first, last) = self.steps.entry(key).or_insert((step, step));
        // Still in the cell it entered (a slow vehicle crosses a cell in many steps) is no
        // revisit; coming back into it is.
        let back = *last + 1 < step && step >= *first + LOOP_STEPS;
        *last = step;
        back
    }

    /// Forgets every visit: the map changed, so the controller may rightly go back.
    fn clear(&mut self) {
        self.steps.clear();
    }
}

/// The metrics of one run (the CLI's `simulate --json` fields).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// Ended inside the goal disc.
    pub reached: bool,
    /// Entered a physical obstacle (d < R).
    pub collided: bool,
    /// Entered an unsafe disc (d < R_d).
    pub violated: bool,
    /// Travel time, s (motion plus any modelled hold time).
    pub time_s: f64,
    /// Path length, m.
    pub path_length_m: f64,
    /// Smallest distance to any unsafe-disc edge along the path, m (negative: violation); +∞
    /// without obstacles, written as JSON `null`.
    #[serde(with = "infinite_as_null")]
    pub min_clearance_m: f64,
    /// Control steps taken.
    pub steps: usize,
    /// Wall time spent in the controller, s.
    pub compute_s: f64,
    /// Time spent holding still for computation (latency model), s.
    pub hold_s: f64,
    /// Number of replans.
    pub replans: usize,
    /// Steps whose command the controller's own safety check replaced ([`Mode::SafetyCheck`]).
    #[serde(default, alias = "vetoed_steps", alias = "shielded_steps")]
    pub safety_check_steps: usize,
    /// Left the world rectangle [0, W] × [0, H] at some step (the run goes on; the networks are
    /// trained on the world only, and the grid solver knows nothing outside it).
    #[serde(default)]
    pub left_world: bool,
    /// Why the run ended, when the goal was not reached.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<Reason>,
}

impl std::fmt::Display for Metrics {
    /// One line: `reached=… collided=… violated=… time=… s length=… m min_clearance=… m
    /// compute=… s safety_check_steps=… left_world=…`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "reached={} collided={} violated={} time={:.1} s length={:.2} m min_clearance={:.3} m compute={:.3} s safety_check_steps={} left_world={}",
            self.reached,
            self.collided,
            self.violated,
            self.time_s,
            self.path_length_m,
            self.min_clearance_m,
            self.compute_s,
            self.safety_check_steps,
            self.left_world
        )
    }
}

/// One step of the trace.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TraceStep {
    /// Time at the end of the step, s.
    pub t: f64,
    /// Position at the end of the step.
    pub p: Point,
    /// The law that produced the step.
    pub mode: Mode,
}

/// Something the vehicle learned or did during a run, for the app's playback and the tables.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase", tag = "kind")]
pub enum RunEvent {
    /// The sensor revealed obstacle `obstacle` (an index into the world's obstacles) at time `t`.
    Sensed {
        /// Time, s.
        t: f64,
        /// Index of the obstacle.
        obstacle: usize,
    },
    /// The controller computed a new plan at time `t` (the grid HJR's replans).
    Replan {
        /// Time, s.
        t: f64,
        /// Where the vehicle was.
        p: Point,
    },
}

/// A run's metrics and trace.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// Metrics.
    pub metrics: Metrics,
    /// Positions from the start on.
    pub trace: Vec<TraceStep>,
    /// Sensing and replanning events, in time order.
    #[serde(default)]
    pub events: Vec<RunEvent>,
}

/// Runs `controller` in `world` (the truth) from `start`. The sensor reports the obstacles at
/// `sensed` (same length as the world's obstacles; `None`: the true positions).
///
/// ```
/// use neurohjr::sim::{RolloutConfig, StraightController, rollout};
/// use neurohjr::Scenario;
/// let s = Scenario::default();
/// let mut c = StraightController::default();
/// let run = rollout(&s, s.start, None, &mut c, &RolloutConfig::default());
/// // Diagonally at full box speed (1 m/s per axis) the goal disc of 0.5 m is entered after
/// // 39 − 0.5/√2 ≈ 38.65 s: on the 387th step of 0.1 s.
/// assert!(run.metrics.reached);
/// assert!((run.metrics.time_s - 38.7).abs() < 1e-9);
/// ```
pub fn rollout(
    world: &Scenario,
    start: Point,
    sensed: Option<&[Point]>,
    controller: &mut dyn Controller,
    cfg: &RolloutConfig,
) -> RunRecord {
    let mut run = Rollout::new(world, start, sensed, controller, cfg);
    while !run.advance(controller, usize::MAX) {}
    run.finish()
}

/// A rollout that advances a bounded number of steps at a time, so that a caller with other
/// work (the app's compute worker) can interleave it, or drop it when the world changes.
/// [`rollout`] is this run to the end.
#[derive(Debug, Clone)]
pub struct Rollout {
    world: Scenario,
    cfg: RolloutConfig,
    sensed: Vec<Point>,
    sensor: Sensor,
    map: Scenario,
    version: u64,
    p: Point,
    t: f64,
    m: Metrics,
    trace: Vec<TraceStep>,
    events: Vec<RunEvent>,
    visits: Visits,
    /// The last [`STALL_STEPS`] positions.
    recent: std::collections::VecDeque<Point>,
    /// The closest the run has come to the goal ([`goal_distance`]) and the step it did, or
    /// the step of the newest sensing when later ([`Reason::NoProgress`]).
    best: (f64, usize),
    done: bool,
}

impl Rollout {
    /// A run at its start; resets `controller`.
    pub fn new(
        world: &Scenario,
        start: Point,
        sensed: Option<&[Point]>,
        controller: &mut dyn Controller,
        cfg: &RolloutConfig,
    ) -> Self {
        controller.reset();
        let sensed: Vec<Point> = sensed
            .filter(|s| s.len() == world.obstacles.len())
            .map_or_else(|| world.obstacles.clone(), <[Point]>::to_vec);
        let rd = world.unsafe_radius();
        let p = start;
        let m = Metrics {
            reached: goal_distance(p, world) <= 0.0,
            collided: false,
            violated: false,
            time_s: 0.0,
            path_length_m: 0.0,
            min_clearance_m: clearance(p, p, &world.obstacles, rd),
            steps: 0,
            compute_s: 0.0,
            hold_s: 0.0,
            replans: 0,
            safety_check_steps: 0,
            left_world: !world.within(p),
            reason: None,
        };
        Self {
            sensor: Sensor::new(cfg.sensor_range, sensed.len()),
            map: Scenario {
                obstacles: Vec::new(),
                start,
                ..world.clone()
            },
            world: world.clone(),
            cfg: *cfg,
            sensed,
            version: 0,
            p,
            t: 0.0,
            done: m.reached,
            m,
            trace: vec![TraceStep {
                t: 0.0,
                p,
                mode: Mode::Straight,
            }],
            events: Vec::new(),
            visits: Visits::default(),
            recent: std::collections::VecDeque::with_capacity(STALL_STEPS + 1),
            best: (goal_distance(p, world), 0),
        }
    }

    /// Whether the run has ended (goal, collision, time limit, or an unreachable goal).
    pub fn is_done(&self) -> bool {
        self.done
    }

    /// Control steps taken so far.
    pub fn steps(&self) -> usize {
        self.m.steps
    }

    /// Takes up to `max_steps` control steps with `controller` (the one given to [`Rollout::new`]);
    /// returns whether the run has ended.
    pub fn advance(&mut self, controller: &mut dyn Controller, max_steps: usize) -> bool {
        let mut taken = 0;
        while !self.done && taken < max_steps {
            self.step(controller);
            taken += 1;
        }
        self.done
    }

    fn step(&mut self, controller: &mut dyn Controller) {
        let (world, cfg, m) = (&self.world, &self.cfg, &mut self.m);
        let r = world.obstacle_radius;
        let rd = world.unsafe_radius();
        if self.t >= cfg.time_limit(world.world) {
            m.reason = Some(Reason::Timeout);
            self.done = true;
            return;
        }
        let (t, events) = (self.t, &mut self.events);
        let mut new = false;
        self.sensor
            .sense_each(self.p, &self.sensed, rd, |obstacle| {
                new = true;
                events.push(RunEvent::Sensed { t, obstacle });
            });
        if new {
            self.map.obstacles = self.sensor.seen().map(|i| self.sensed[i]).collect();
            self.version += 1;
            self.visits.clear();
            self.best.1 = m.steps;
        }
        let obs = Observation {
            t: self.t,
            position: self.p,
            map: &self.map,
            map_version: self.version,
        };
        let clock = Instant::now();
        let out = controller.control(&obs);
        let spent = clock.elapsed().as_secs_f64();
        m.compute_s += spent;
        if out.unreachable {
            m.reason = Some(Reason::Unreachable);
            self.done = true;
            return;
        }
        if out.replanned {
            m.replans += 1;
            self.events.push(RunEvent::Replan {
                t: self.t,
                p: self.p,
            });
        }
        if out.mode == Mode::SafetyCheck {
            m.safety_check_steps += 1;
        }
        // Computing a plan (or a network evaluation) stalls the vehicle under a latency model.
        if out.replanned || out.work > 0 {
            let hold = match cfg.latency {
                Latency::None => 0.0,
                Latency::Measured => spent,
                Latency::Modeled(c) => c * out.work as f64,
            };
            if hold > 0.0 {
                self.t += hold;
                m.hold_s += hold;
                self.trace.push(TraceStep {
                    t: self.t,
                    p: self.p,
                    mode: Mode::Hold,
                });
            }
        }
        let q = cfg.dynamics.step(self.p, out.u);
        m.path_length_m += crate::scenario::dist(self.p, q);
        let c = clearance(self.p, q, &world.obstacles, rd);
        m.min_clearance_m = m.min_clearance_m.min(c);
        if c < 0.0 {
            m.violated = true;
        }
        m.left_world |= !world.within(q);
        let moved = q != self.p;
        self.p = q;
        m.steps += 1;
        // Counted, not summed, so that 436 steps are 43.6 s exactly.
        self.t = m.steps as f64 * cfg.dynamics.dt + m.hold_s;
        self.trace.push(TraceStep {
            t: self.t,
            p: self.p,
            mode: out.mode,
        });
        if c + rd - r < 0.0 {
            m.collided = true;
            m.reason = Some(Reason::Collided);
            self.done = true;
            return;
        }
        m.reached = goal_distance(self.p, world) <= 0.0;
        self.done = m.reached;
        if m.reached {
            return;
        }
        if moved && self.visits.revisit(q, out.mode, m.steps) {
            m.reason = Some(Reason::Looping);
            self.done = true;
            return;
        }
        self.recent.push_back(q);
        if self.recent.len() > STALL_STEPS {
            self.recent.pop_front();
        }
        let still = |a: &Point| crate::scenario::dist(*a, q) < STALL_RADIUS;
        if self.recent.len() == STALL_STEPS && self.recent.iter().all(still) {
            m.reason = Some(Reason::Stalled);
            self.done = true;
            return;
        }
        let d = goal_distance(q, world);
        // Motion time: a hold while a plan is computed is not wandering.
        let since = (m.steps - self.best.1) as f64 * cfg.dynamics.dt;
        if d <= self.best.0 - PROGRESS_M {
            self.best = (d, m.steps);
        } else if since >= PROGRESS_S * cfg.scale(world.world) {
            m.reason = Some(Reason::NoProgress);
            self.done = true;
        }
    }

    /// The record so far (the whole run once [`Rollout::is_done`]).
    pub fn finish(mut self) -> RunRecord {
        self.m.time_s = self.t;
        RunRecord {
            metrics: self.m,
            trace: self.trace,
            events: self.events,
        }
    }
}

/// Serde for an f64 that may be +∞: JSON has no infinity, so it is written as `null` (what
/// serde_json writes for it anyway) and `null` reads back as +∞.
mod infinite_as_null {
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        if v.is_finite() {
            s.serialize_f64(*v)
        } else {
            s.serialize_none()
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::INFINITY))
    }
}

/// Smallest signed distance of the segment a→b to the unsafe-disc edges (+∞ without obstacles).
fn clearance(a: Point, b: Point, obstacles: &[Point], rd: f64) -> f64 {
    obstacles
        .iter()
        .map(|o| segment_point_distance(a, b, *o) - rd)
        .fold(f64::INFINITY, f64::min)
}
