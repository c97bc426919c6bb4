//! How compute time stalls the vehicle in the evaluation: the modes and the calibrated constants.

use crate::hjr::{self, Method, SolveSettings};
use crate::pinn::PinnWeights;
use crate::scenario::Scenario;
use crate::sim::Latency;
use serde::{Deserialize, Serialize};

/// How compute time stalls the vehicle in the evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
#[cfg_attr(not(target_arch = "wasm32"), derive(clap::ValueEnum))]
#[cfg_attr(not(target_arch = "wasm32"), value(rename_all = "lower"))]
pub enum LatencyMode {
    /// Motion time only.
    None,
    /// The measured wall time of each computation on this machine.
    Measured,
    /// Work units × a fixed constant ([`LatencyCalibration`], calibrated once by `neurohjr
    /// bench --only latency_calibration`), so the same inputs give the same tables anywhere.
    #[cfg_attr(not(target_arch = "wasm32"), value(alias = "modelled"))]
    Modeled,
}

crate::names!(LatencyMode, "latency", {
    None => "none",
    Measured => "measured",
    Modeled => "modeled",
});

/// The modelled latency's constants: seconds per unit of work. The defaults are the median of
/// three runs of `neurohjr bench --only latency_calibration` (each the median of 9) on a
/// 2-core x86-64 machine, otherwise idle; pass your own with `reproduce --calibration FILE`
/// (that command's output line).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LatencyCalibration {
    /// Seconds per grid node update of a level-set solve.
    pub grid_s_per_unit: f64,
    /// Seconds per network evaluation (one forward pass with its input gradient).
    pub nn_s_per_eval: f64,
}

impl Default for LatencyCalibration {
    fn default() -> Self {
        Self {
            grid_s_per_unit: CALIBRATED_GRID_S_PER_UNIT,
            nn_s_per_eval: CALIBRATED_NN_S_PER_EVAL,
        }
    }
}

/// [`LatencyCalibration::default`]'s seconds per grid node update.
const CALIBRATED_GRID_S_PER_UNIT: f64 = 3.2e-8;
/// [`LatencyCalibration::default`]'s seconds per network evaluation.
const CALIBRATED_NN_S_PER_EVAL: f64 = 1.6e-5;

/// Why a latency calibration was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CalibrationError {
    /// A constant is not a positive number below one second.
    #[error("latency calibration `{field}` must be in (0, 1) s, got {value}")]
    OutOfRange {
        /// The field.
        field: &'static str,
        /// Its value.
        value: f64,
    },
    /// No line of the text is a JSON object with both constants.
    #[error(
        "no line is a JSON object with `grid_s_per_unit` and `nn_s_per_eval` (the output of \
         `neurohjr bench --only latency_calibration`)"
    )]
    Missing,
}

impl LatencyCalibration {
    /// Both constants finite, positive and below one second.
    pub fn validate(&self) -> Result<(), CalibrationError> {
        for (field, value) in [
            ("grid_s_per_unit", self.grid_s_per_unit),
            ("nn_s_per_eval", self.nn_s_per_eval),
        ] {
            if !(value.is_finite() && value > 0.0 && value < 1.0) {
                return Err(CalibrationError::OutOfRange { field, value });
            }
        }
        Ok(())
    }

    /// Reads the first line of `text` that is a JSON object with both constants (other fields
    /// are ignored, so the whole output of `neurohjr bench` is accepted), validated.
    pub fn parse(text: &str) -> Result<Self, CalibrationError> {
        let c = text
            .lines()
            .find_map(|l| serde_json::from_str::<Self>(l.trim()).ok())
            .ok_or(CalibrationError::Missing)?;
        c.validate()?;
        Ok(c)
    }

    /// Measures the constants on this machine once: one level-set solve of scenario-1 on 91
    /// nodes, and 2000 evaluations of `weights`.
    pub fn measure(weights: &PinnWeights) -> Self {
        let s = Scenario::builtin("scenario-1").unwrap_or_default();
        let st = SolveSettings::new(Method::Levelset, 91);
        let clock = web_time::Instant::now();
        let work = hjr::solve(&s, &st).map(|v| v.work).unwrap_or(1).max(1);
        let grid = clock.elapsed().as_secs_f64() / work as f64;
        let clock = web_time::Instant::now();
        for k in 0..2000 {
            std::hint::black_box(weights.eval_with_grad([k as f64 * 0.02, 10.0]));
        }
        let nn = clock.elapsed().as_secs_f64() / 2000.0;
        Self {
            grid_s_per_unit: grid,
            nn_s_per_eval: nn,
        }
    }
}

pub(super) fn latency(mode: LatencyMode, per_unit: f64) -> Latency {
    match mode {
        LatencyMode::None => Latency::None,
        LatencyMode::Measured => Latency::Measured,
        LatencyMode::Modeled => Latency::Modeled(per_unit),
    }
}
