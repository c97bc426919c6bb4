//! The world: size, start, goal, circular obstacles; JSON I/O, validation and seeded generation.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// A point or vector in the plane, metres: `[x, y]`.
pub type Point = [f64; 2];

/// Largest number of obstacles a scenario may hold.
pub const MAX_OBSTACLES: usize = 500;
/// Smallest world side, m.
pub const MIN_WORLD_SIDE: f64 = 1.0;
/// Largest world side, m (the grids, the sampling and the network's input scaling are sized by
/// it; the paper's world is 45 m).
pub const MAX_WORLD_SIDE: f64 = 1000.0;
/// Largest ratio of the world's long side to its short side.
pub const MAX_ASPECT: f64 = 20.0;

/// How far past the world's edge a vehicle may be and still count as inside, m
/// ([`Scenario::within`]): the rounding of hundreds of 0.1 s steps. A grid HJR route along the
/// edge x = 45 of the 45 m world ended at x = 45 + 3.7e-13 and was reported as having left the
/// world.
pub const EDGE_TOLERANCE: f64 = 1e-9;

/// Smallest gap between the unsafe discs of randomly placed obstacles, metres.
pub const MIN_GAP: f64 = 1.5;

/// Names of the built-in scenarios, standing for the paper's three scenarios.
pub const BUILTIN_NAMES: [&str; 3] = ["scenario-1", "scenario-2", "scenario-3"];

/// Why a scenario was refused. Every variant names the field and the reason.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScenarioError {
    /// The text is not JSON, or a field has the wrong type.
    #[error("scenario is not valid JSON: {0}")]
    Json(String),
    /// A number is NaN or infinite.
    #[error("field `{field}` must be a finite number, got {value}")]
    NonFinite {
        /// The offending field, e.g. `obstacles[3]`.
        field: String,
        /// The value found.
        value: f64,
    },
    /// A size or radius is zero or negative.
    #[error("field `{field}` must be positive, got {value}")]
    NonPositive {
        /// The offending field.
        field: String,
        /// The value found.
        value: f64,
    },
    /// A size, radius or ratio lies outside the range that bounds the work it drives.
    #[error("field `{field}` = {value} is out of range: it must lie in [{min}, {max}]")]
    OutOfRange {
        /// The offending field.
        field: String,
        /// The value found.
        value: f64,
        /// Smallest allowed.
        min: f64,
        /// Largest allowed.
        max: f64,
    },
    /// A point lies outside the world rectangle `[0, W] × [0, H]`.
    #[error("field `{field}` = ({x}, {y}) lies outside the world [0, {w}] × [0, {h}]")]
    OutsideWorld {
        /// The offending field.
        field: String,
        /// x coordinate.
        x: f64,
        /// y coordinate.
        y: f64,
        /// World width.
        w: f64,
        /// World height.
        h: f64,
    },
    /// The start or goal lies inside an obstacle's unsafe disc.
    #[error(
        "field `{field}` lies inside the unsafe disc (radius {unsafe_radius} m) of obstacles[{obstacle}]"
    )]
    InsideUnsafe {
        /// `start` or `goal`.
        field: String,
        /// Index of the obstacle.
        obstacle: usize,
        /// R + δ.
        unsafe_radius: f64,
    },
    /// More obstacles than [`MAX_OBSTACLES`].
    #[error("field `obstacles` holds {count} obstacles, at most {max} are allowed")]
    TooManyObstacles {
        /// Number found.
        count: usize,
        /// The limit.
        max: usize,
    },
    /// No built-in scenario of that name.
    #[error(
        "unknown built-in scenario `{0}` (known: scenario-1, scenario-2, scenario-3, and the hard worlds wall, u-trap, dense-30, goal-cluster)"
    )]
    UnknownBuiltin(String),
    /// Random generation could not place the obstacles.
    #[error("could not place {0} obstacles without covering the start or goal")]
    Placement(usize),
}

fn default_world() -> Point {
    [45.0, 45.0]
}
fn default_start() -> Point {
    [1.0, 1.0]
}
fn default_goal() -> Point {
    [40.0, 40.0]
}
fn default_goal_radius() -> f64 {
    0.5
}
fn default_obstacle_radius() -> f64 {
    2.0
}
fn default_safety_margin() -> f64 {
    1.0
}

/// A static planning problem. Field names are the JSON schema; every field is optional in JSON and
/// takes the paper's value when missing. Unknown fields (`name`, `notes`, `seed`, …) are ignored.
///
/// ```
/// use neurohjr::Scenario;
/// let s = Scenario::from_json(r#"{"obstacles": [[20, 20]]}"#).unwrap();
/// assert_eq!(s.world, [45.0, 45.0]);
/// assert_eq!(s.unsafe_radius(), 3.0); // R + δ
/// // Refused with the field named: the goal inside an unsafe disc.
/// let e = Scenario::from_json(r#"{"obstacles": [[40, 41]]}"#).unwrap_err();
/// assert!(e.to_string().contains("goal"));
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Scenario {
    /// World size `[W, H]` in metres; the world is `[0, W] × [0, H]`. Default `[45, 45]`.
    #[serde(default = "default_world")]
    pub world: Point,
    /// Start position. Default `(1, 1)`.
    #[serde(default = "default_start")]
    pub start: Point,
    /// Goal position. Default `(40, 40)`.
    #[serde(default = "default_goal")]
    pub goal: Point,
    /// The goal is reached within this distance, metres. Default 0.5.
    #[serde(default = "default_goal_radius")]
    pub goal_radius: f64,
    /// Physical obstacle radius R, metres. Default 2.
    #[serde(default = "default_obstacle_radius")]
    pub obstacle_radius: f64,
    /// Safety margin δ, metres; the unsafe radius is R_d = R + δ. Default 1.
    #[serde(default = "default_safety_margin")]
    pub safety_margin: f64,
    /// Obstacle centres. Default none.
    #[serde(default)]
    pub obstacles: Vec<Point>,
}

impl Default for Scenario {
    fn default() -> Self {
        Self {
            world: default_world(),
            start: default_start(),
            goal: default_goal(),
            goal_radius: default_goal_radius(),
            obstacle_radius: default_obstacle_radius(),
            safety_margin: default_safety_margin(),
            obstacles: Vec::new(),
        }
    }
}

/// How random obstacle centres are drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Placement {
    /// Uniform over the world.
    Uniform,
    /// Uniform over a band of this half-width (metres) around the start–goal segment, so that the
    /// obstacles clutter the straight path (the paper's "cluttered environment").
    Corridor(f64),
    /// Uniform over the world with overlaps allowed (no gap kept between discs): the other
    /// placements cannot fit more than about 35 discs in the 45 m world.
    Crowded,
}

impl Scenario {
    /// The unsafe radius R_d = R + δ.
    pub fn unsafe_radius(&self) -> f64 {
        self.obstacle_radius + self.safety_margin
    }

    /// Whether `p` lies in the world rectangle [0, W] × [0, H] (false for NaN).
    pub fn contains(&self, p: Point) -> bool {
        (0.0..=self.world[0]).contains(&p[0]) && (0.0..=self.world[1]).contains(&p[1])
    }

    /// Whether `p` lies in the world up to [`EDGE_TOLERANCE`] past its edges (false for NaN):
    /// where a run counts as inside (`left_world`) and where NeuroHJR's safety check keeps it.
    pub fn within(&self, p: Point) -> bool {
        let t = EDGE_TOLERANCE;
        (-t..=self.world[0] + t).contains(&p[0]) && (-t..=self.world[1] + t).contains(&p[1])
    }

    /// Parses and validates a scenario from JSON text.
    pub fn from_json(text: &str) -> Result<Self, ScenarioError> {
        let s: Scenario = crate::json::from_json_named(
            text,
            "a scenario is a JSON object `{…}` (see the README's scenario format)",
        )
        .map_err(ScenarioError::Json)?;
        s.validate()?;
        Ok(s)
    }

    /// Serialises to pretty JSON in the documented schema.
    pub fn to_json(&self) -> String {
        // A struct of plain numbers always serialises.
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// Checks every field; the first problem found is returned.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        let finite = |field: &str, v: f64| {
            if v.is_finite() {
                Ok(())
            } else {
                Err(ScenarioError::NonFinite {
                    field: field.to_string(),
                    value: v,
                })
            }
        };
        for (i, name) in ["world[0]", "world[1]"].iter().enumerate() {
            finite(name, self.world[i])?;
        }
        for (i, name) in ["start[0]", "start[1]"].iter().enumerate() {
            finite(name, self.start[i])?;
        }
        for (i, name) in ["goal[0]", "goal[1]"].iter().enumerate() {
            finite(name, self.goal[i])?;
        }
        finite("goal_radius", self.goal_radius)?;
        finite("obstacle_radius", self.obstacle_radius)?;
        finite("safety_margin", self.safety_margin)?;
        for (i, o) in self.obstacles.iter().enumerate() {
            finite(&format!("obstacles[{i}][0]"), o[0])?;
            finite(&format!("obstacles[{i}][1]"), o[1])?;
        }
        let positive = |field: &str, v: f64| {
            if v > 0.0 {
                Ok(())
            } else {
                Err(ScenarioError::NonPositive {
                    field: field.to_string(),
                    value: v,
                })
            }
        };
        positive("world[0]", self.world[0])?;
        positive("world[1]", self.world[1])?;
        positive("goal_radius", self.goal_radius)?;
        positive("obstacle_radius", self.obstacle_radius)?;
        if self.safety_margin < 0.0 {
            return Err(ScenarioError::NonPositive {
                field: "safety_margin".into(),
                value: self.safety_margin,
            });
        }
        let range = |field: &str, value: f64, min: f64, max: f64| {
            if (min..=max).contains(&value) {
                Ok(())
            } else {
                Err(ScenarioError::OutOfRange {
                    field: field.to_string(),
                    value,
                    min,
                    max,
                })
            }
        };
        range("world[0]", self.world[0], MIN_WORLD_SIDE, MAX_WORLD_SIDE)?;
        range("world[1]", self.world[1], MIN_WORLD_SIDE, MAX_WORLD_SIDE)?;
        let short = self.world[0].min(self.world[1]);
        let aspect = self.world[0].max(self.world[1]) / short;
        range("world (aspect ratio)", aspect, 1.0, MAX_ASPECT)?;
        range("goal_radius", self.goal_radius, 0.0, short)?;
        range("obstacle_radius", self.obstacle_radius, 0.0, short / 2.0)?;
        range("safety_margin", self.safety_margin, 0.0, short / 2.0)?;
        if self.obstacles.len() > MAX_OBSTACLES {
            return Err(ScenarioError::TooManyObstacles {
                count: self.obstacles.len(),
                max: MAX_OBSTACLES,
            });
        }
        let [w, h] = self.world;
        let inside = |field: &str, p: Point| {
            if self.contains(p) {
                Ok(())
            } else {
                Err(ScenarioError::OutsideWorld {
                    field: field.to_string(),
                    x: p[0],
                    y: p[1],
                    w,
                    h,
                })
            }
        };
        inside("start", self.start)?;
        inside("goal", self.goal)?;
        for (i, o) in self.obstacles.iter().enumerate() {
            inside(&format!("obstacles[{i}]"), *o)?;
        }
        let rd = self.unsafe_radius();
        for (field, p) in [("start", self.start), ("goal", self.goal)] {
            if let Some(i) = self.obstacles.iter().position(|o| dist(*o, p) < rd) {
                return Err(ScenarioError::InsideUnsafe {
                    field: field.into(),
                    obstacle: i,
                    unsafe_radius: rd,
                });
            }
        }
        Ok(())
    }

    /// Seeded random scenario with the paper's defaults and `n` obstacles. The same seed gives the
    /// same scenario on every platform (ChaCha8 and only `f64` draws).
    pub fn random(seed: u64, n: usize, placement: Placement) -> Result<Self, ScenarioError> {
        let mut s = Scenario::default();
        s.obstacles = random_obstacles(&s, seed, n, placement)?;
        s.validate()?;
        Ok(s)
    }

    /// One of the three built-in scenarios (`scenario-1`, `scenario-2`, `scenario-3`): 10 obstacles
    /// each in a 7 m corridor around the diagonal, with fixed seeds.
    pub fn builtin(name: &str) -> Result<Self, ScenarioError> {
        let seed = match name {
            "scenario-1" => 11,
            "scenario-2" => 22,
            "scenario-3" => 33,
            other => return Err(ScenarioError::UnknownBuiltin(other.to_string())),
        };
        Scenario::random(seed, 10, Placement::Corridor(7.0))
    }

    /// Names of the hard worlds of [`Scenario::hard`].
    pub const HARD: [&'static str; 4] = ["wall", "u-trap", "dense-30", "goal-cluster"];

    /// A world built to be hard for a local avoider and for a learned value (the NeuroHJR-T
    /// checks): `wall` (overlapping discs across the world with one 2 m passage far from the
    /// diagonal), `u-trap` (a U of discs whose mouth faces the start, across the diagonal),
    /// `dense-30` (30 discs uniform over the world, seed 7) and `goal-cluster` (the goal at
    /// (30, 30) inside an arc of discs open away from the start).
    pub fn hard(name: &str) -> Result<Self, ScenarioError> {
        let base = Scenario::default();
        let obstacles: Vec<Point> = match name {
            "wall" => (0..12)
                .filter(|&k| k != 2)
                .map(|k| [4.0 * k as f64, 24.0])
                .collect(),
            "u-trap" => {
                // Frame: d along the start-goal diagonal, n across it.
                let r = std::f64::consts::FRAC_1_SQRT_2;
                let (d, n) = ([r, r], [-r, r]);
                let at = |a: f64, b: f64| [22.0 + a * d[0] + b * n[0], 22.0 + a * d[1] + b * n[1]];
                let mut v: Vec<Point> = (-3..=3).map(|k| at(4.0, 4.0 * k as f64)).collect();
                for m in 1..=3 {
                    let a = 4.0 - 4.0 * m as f64;
                    v.push(at(a, 12.0));
                    v.push(at(a, -12.0));
                }
                v
            }
            "dense-30" => return Scenario::random(7, 30, Placement::Uniform),
            "goal-cluster" => {
                let mut s = Scenario {
                    goal: [30.0, 30.0],
                    ..base
                };
                s.obstacles = (0..9)
                    .map(|k| {
                        let a = (112.5 + 28.125 * k as f64).to_radians();
                        [30.0 + 5.5 * a.cos(), 30.0 + 5.5 * a.sin()]
                    })
                    .collect();
                s.validate()?;
                return Ok(s);
            }
            other => return Err(ScenarioError::UnknownBuiltin(other.to_string())),
        };
        let s = Scenario { obstacles, ..base };
        s.validate()?;
        Ok(s)
    }

    /// A short stable hash of the scenario's content (FNV-1a over its JSON), for caches and models.
    pub fn content_hash(&self) -> String {
        fnv1a_hex(&serde_json::to_string(self).unwrap_or_default())
    }
}

/// FNV-1a (64 bit) of a string, as 16 hex digits: a short, stable, platform-independent key.
pub fn fnv1a_hex(text: &str) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// Draws `n` obstacle centres for scenario `s` whose unsafe discs cover neither the start nor the
/// goal disc and keep [`MIN_GAP`] from one another.
pub fn random_obstacles(
    s: &Scenario,
    seed: u64,
    n: usize,
    placement: Placement,
) -> Result<Vec<Point>, ScenarioError> {
    if n > MAX_OBSTACLES {
        return Err(ScenarioError::TooManyObstacles {
            count: n,
            max: MAX_OBSTACLES,
        });
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let rd = s.unsafe_radius();
    let [w, h] = s.world;
    let keep_clear = rd + s.goal_radius + 0.5;
    let mut out = Vec::with_capacity(n);
    let mut tries = 0usize;
    while out.len() < n {
        tries += 1;
        if tries > 10_000 * (n + 1) {
            return Err(ScenarioError::Placement(n));
        }
        let p = match placement {
            Placement::Uniform | Placement::Crowded => {
                [rng.random::<f64>() * w, rng.random::<f64>() * h]
            }
            Placement::Corridor(half) => {
                let d = [s.goal[0] - s.start[0], s.goal[1] - s.start[1]];
                let len = (d[0] * d[0] + d[1] * d[1]).sqrt().max(1e-9);
                let t: f64 = rng.random();
                let off = (rng.random::<f64>() * 2.0 - 1.0) * half;
                let (nx, ny) = (-d[1] / len, d[0] / len);
                [
                    s.start[0] + t * d[0] + off * nx,
                    s.start[1] + t * d[1] + off * ny,
                ]
            }
        };
        if !(0.0..=w).contains(&p[0]) || !(0.0..=h).contains(&p[1]) {
            continue;
        }
        if dist(p, s.start) < keep_clear || dist(p, s.goal) < keep_clear {
            continue;
        }
        // Clear passages: unsafe discs leave at least MIN_GAP between one another, so that no
        // passage is thinner than a coarse grid can resolve (thin features are tested apart).
        if placement != Placement::Crowded && out.iter().any(|o| dist(*o, p) < 2.0 * rd + MIN_GAP) {
            continue;
        }
        out.push(p);
    }
    Ok(out)
}

/// Euclidean distance between two points.
pub fn dist(a: Point, b: Point) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}
