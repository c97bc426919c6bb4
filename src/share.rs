//! Shareable app state: the scenario, settings and seed, encoded for a URL and decoded safely.
//!
//! The state travels as `#s=<base64url(JSON)>` (or `?s=…`). Decoding is defensive: a size limit,
//! strict base64url, the scenario's own validation and ranges on every setting. A refused payload
//! gives a [`ShareError`] and the caller keeps (or falls back to) its current state.

use crate::pinn::Preset;
use crate::scenario::{Scenario, ScenarioError};
use serde::{Deserialize, Serialize};

/// Largest encoded payload accepted, in bytes (a scenario with the maximum number of obstacles
/// fits comfortably).
pub const MAX_PAYLOAD: usize = 48 * 1024;

/// Why a shared-state payload was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ShareError {
    /// The payload is longer than [`MAX_PAYLOAD`].
    #[error("shared state is {0} bytes long, at most {MAX_PAYLOAD} are accepted")]
    TooLong(usize),
    /// The payload is not base64url.
    #[error("shared state is not base64url: {0}")]
    Base64(String),
    /// The decoded bytes are not UTF-8 JSON of the expected shape.
    #[error("shared state is not valid JSON: {0}")]
    Json(String),
    /// The scenario inside was refused.
    #[error("shared scenario refused: {0}")]
    Scenario(#[from] ScenarioError),
    /// A setting is out of range.
    #[error("shared setting `{field}` out of range: {why}")]
    Setting {
        /// The field.
        field: &'static str,
        /// What is wrong.
        why: String,
    },
}

fn default_version() -> u32 {
    1
}
fn default_seed() -> u64 {
    11
}
fn default_count() -> usize {
    10
}
fn default_sensor() -> f64 {
    5.0
}
/// The app's default world, built-in scenario-1.
fn default_scenario() -> Scenario {
    Scenario::builtin("scenario-1").unwrap_or_default()
}
fn default_preset() -> Preset {
    Preset::Interactive
}
/// Everything a link reproduces: the world, the randomiser and training seed, and the settings
/// a user can change. Every field is optional in JSON and takes the app's default when missing;
/// a missing training setting (epochs, lr, N_c, N_b) takes the default of the state's preset, so
/// `{"preset":"reach"}` opens with the reach preset's 15 000 steps and 4000 + 2000 points.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(from = "SharedStateJson")]
pub struct SharedState {
    /// Format version, 1.
    pub version: u32,
    /// The world (same schema as the CLI's scenario files). Default: built-in scenario-1.
    pub scenario: Scenario,
    /// Seed of the obstacle randomiser and of training. Default 11 (built-in scenario-1).
    pub seed: u64,
    /// Obstacle count for "randomise". Default 10.
    pub obstacle_count: usize,
    /// Sensor range ρ, metres. Default 5.
    pub sensor_range: f64,
    /// Training preset, `interactive`, `paper` or `reach`. Default `interactive`.
    pub preset: Preset,
    /// Training epochs. Default: the preset's (1500 for `interactive`).
    pub epochs: usize,
    /// Learning rate. Default: the preset's (3e-3 for `interactive`).
    pub lr: f64,
    /// Free-space collocation points N_c. Default: the preset's (8000 for `interactive`).
    pub n_collocation: usize,
    /// Boundary points N_b. Default: the preset's (5000 for `interactive`).
    pub n_boundary: usize,
}

/// [`SharedState`] as read from JSON: the training settings stay unset when missing, so that
/// they can take the preset's defaults.
#[derive(Deserialize)]
struct SharedStateJson {
    #[serde(default = "default_version")]
    version: u32,
    #[serde(default = "default_scenario")]
    scenario: Scenario,
    #[serde(default = "default_seed")]
    seed: u64,
    #[serde(default = "default_count")]
    obstacle_count: usize,
    #[serde(default = "default_sensor")]
    sensor_range: f64,
    #[serde(default = "default_preset")]
    preset: Preset,
    epochs: Option<usize>,
    lr: Option<f64>,
    n_collocation: Option<usize>,
    n_boundary: Option<usize>,
}

impl From<SharedStateJson> for SharedState {
    fn from(j: SharedStateJson) -> Self {
        let d = SharedState::for_preset(j.preset);
        Self {
            version: j.version,
            scenario: j.scenario,
            seed: j.seed,
            obstacle_count: j.obstacle_count,
            sensor_range: j.sensor_range,
            preset: j.preset,
            epochs: j.epochs.unwrap_or(d.epochs),
            lr: j.lr.unwrap_or(d.lr),
            n_collocation: j.n_collocation.unwrap_or(d.n_collocation),
            n_boundary: j.n_boundary.unwrap_or(d.n_boundary),
        }
    }
}

impl Default for SharedState {
    fn default() -> Self {
        Self::for_preset(default_preset())
    }
}

impl SharedState {
    /// The default state with `preset`'s training settings (epochs, lr, N_c, N_b).
    pub fn for_preset(preset: Preset) -> Self {
        let mut s = Self {
            version: 1,
            scenario: default_scenario(),
            seed: default_seed(),
            obstacle_count: default_count(),
            sensor_range: default_sensor(),
            preset,
            // Set just below, from the preset.
            epochs: 0,
            lr: 0.0,
            n_collocation: 0,
            n_boundary: 0,
        };
        s.set_preset(preset);
        s
    }

    /// Switches to `preset` with its training settings (epochs, lr, N_c, N_b); the world, seeds
    /// and sensor stay.
    pub fn set_preset(&mut self, preset: Preset) {
        let c = crate::pinn::TrainConfig::preset(preset);
        self.preset = preset;
        self.epochs = c.epochs;
        self.lr = c.lr;
        self.n_collocation = c.sampling.n_collocation;
        self.n_boundary = c.sampling.n_boundary;
    }
}

fn setting(field: &'static str, why: impl Into<String>) -> ShareError {
    ShareError::Setting {
        field,
        why: why.into(),
    }
}

impl SharedState {
    /// Checks the scenario and every setting's range.
    pub fn validate(&self) -> Result<(), ShareError> {
        if self.version != 1 {
            return Err(setting(
                "version",
                format!("unknown version {}", self.version),
            ));
        }
        self.scenario.validate()?;
        if self.obstacle_count > crate::scenario::MAX_OBSTACLES {
            return Err(setting("obstacle_count", "more than the maximum"));
        }
        if !(self.sensor_range.is_finite() && (0.5..=45.0).contains(&self.sensor_range)) {
            return Err(setting("sensor_range", "must be in [0.5, 45] m"));
        }
        if !(1..=100_000).contains(&self.epochs) {
            return Err(setting("epochs", "must be in 1..=100000"));
        }
        if !(self.lr.is_finite() && self.lr > 0.0 && self.lr < 1.0) {
            return Err(setting("lr", "must be in (0, 1)"));
        }
        if !(1..=100_000).contains(&self.n_collocation) {
            return Err(setting("n_collocation", "must be in 1..=100000"));
        }
        if self.n_boundary > 100_000 {
            return Err(setting("n_boundary", "must be at most 100000"));
        }
        Ok(())
    }

    /// The URL-safe encoding (base64url of compact JSON, no padding).
    pub fn encode(&self) -> String {
        base64url_encode(serde_json::to_string(self).unwrap_or_default().as_bytes())
    }

    /// Decodes and validates an encoded state.
    pub fn decode(text: &str) -> Result<Self, ShareError> {
        if text.len() > MAX_PAYLOAD {
            return Err(ShareError::TooLong(text.len()));
        }
        let bytes = base64url_decode(text)?;
        let json = std::str::from_utf8(&bytes).map_err(|e| ShareError::Json(e.to_string()))?;
        let state: Self =
            crate::json::from_json_named(json, "a shared state is a JSON object `{…}`")
                .map_err(ShareError::Json)?;
        state.validate()?;
        Ok(state)
    }
}

/// What the page's URL asks for: a shared state (or why it was refused) and the flags.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct UrlRequest {
    /// `s=…` was present: the decoded state or the reason it was refused.
    pub state: Option<Result<SharedState, ShareError>>,
    /// `autotrain=1` (or `true`): start training at once.
    pub autotrain: bool,
    /// `selftest=panic`: panic on the first frame, deliberately, so that a test can see the
    /// error overlay that the panic hook shows (the browser test does).
    pub selftest_panic: bool,
    /// `stats=1`: repaint continuously and log the frame meter every 5 s even when idle, so
    /// that a test can compare the idle frame rate with the training one.
    pub stats: bool,
}

/// Reads the `s`, `autotrain` and `selftest` parameters from a URL's query (`?a=1&b=2`) and fragment
/// (`#s=…`), either of which may be empty; other parameters are ignored, the fragment wins.
pub fn parse_url(query: &str, fragment: &str) -> UrlRequest {
    let mut req = UrlRequest::default();
    let mut payload: Option<String> = None;
    for part in [query, fragment] {
        let part = part.trim_start_matches(['?', '#']);
        for pair in part.split('&').filter(|p| !p.is_empty()) {
            let (k, v) = pair.split_once('=').unwrap_or((pair, ""));
            match k {
                "s" => payload = Some(v.to_string()),
                "autotrain" => req.autotrain = matches!(v, "1" | "true" | "yes" | ""),
                "selftest" => req.selftest_panic = v == "panic",
                "stats" => req.stats = matches!(v, "1" | "true" | "yes" | ""),
                _ => {}
            }
        }
    }
    req.state = payload.map(|p| SharedState::decode(&p));
    req
}

/// Encodes bytes as base64url without padding (RFC 4648 §5, the `base64` crate's
/// `URL_SAFE_NO_PAD`).
pub fn base64url_encode(bytes: &[u8]) -> String {
    use base64::Engine;
    base64::engine::general_purpose::URL_SAFE_NO_PAD.encode(bytes)
}

/// Decodes base64url, strictly: the URL-safe alphabet only, canonical trailing bits; trailing
/// `=` padding (which some copies of a link gain) is tolerated.
pub fn base64url_decode(text: &str) -> Result<Vec<u8>, ShareError> {
    use base64::Engine;
    base64::engine::general_purpose::URL_SAFE_NO_PAD
        .decode(text.trim_end_matches('='))
        .map_err(|e| ShareError::Base64(e.to_string()))
}
