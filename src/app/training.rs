//! The UI's picture of training: progress, the loss history and the newest weights, as the
//! compute worker reports them, and the documented `epoch` / `trained` log lines.

use super::log_line;
use crate::pinn::{LossComponents, PinnWeights};

/// Epochs between `neurohjr: epoch` log lines.
pub const LOG_EVERY: usize = 50;
/// Loss entries kept for the curves.
const HISTORY_CAP: usize = 200_000;

/// Training as last reported.
#[derive(Debug, Default)]
pub struct TrainView {
    /// Steps taken.
    pub epoch: usize,
    /// The epoch training runs to.
    pub target: usize,
    /// Whether the worker trains (set at once when asked, corrected by its reports).
    pub training: bool,
    /// Losses of the epochs `hist_start + 1 ..= hist_start + history.len()`.
    pub history: Vec<LossComponents>,
    hist_start: usize,
    /// Steps per second.
    pub epochs_per_s: f64,
    /// Milliseconds per step in the worker.
    pub step_ms: f64,
    /// The newest weights.
    pub weights: Option<PinnWeights>,
    /// Bumped with every new set of weights.
    pub weights_version: u64,
    log_from: usize,
}

impl TrainView {
    /// Takes a progress report: the losses of the epochs up to `epoch` not reported before.
    pub fn progress(
        &mut self,
        epoch: usize,
        target: usize,
        training: bool,
        losses: Vec<LossComponents>,
    ) {
        let first = epoch.saturating_sub(losses.len());
        let gap = !losses.is_empty() && first != self.hist_start + self.history.len();
        if epoch < self.epoch || gap {
            // A reset, new weights or a gap: the history starts again here.
            self.history.clear();
            self.hist_start = first;
            self.log_from = first;
        }
        self.history.extend(losses);
        if self.history.len() > HISTORY_CAP {
            let drop = self.history.len() - HISTORY_CAP;
            self.history.drain(..drop);
            self.hist_start += drop;
        }
        self.epoch = epoch;
        self.target = target;
        self.training = training;
        self.log_epochs();
    }

    /// One log line per [`LOG_EVERY`] epochs: the mean total loss of those epochs.
    fn log_epochs(&mut self) {
        let end = self.hist_start + self.history.len();
        while self.log_from + LOG_EVERY <= end {
            let a = self.log_from.max(self.hist_start) - self.hist_start;
            let b = self.log_from + LOG_EVERY - self.hist_start;
            let chunk = &self.history[a..b];
            if !chunk.is_empty() {
                let mean = chunk.iter().map(|l| l.total).sum::<f64>() / chunk.len() as f64;
                log_line(&format!(
                    "epoch {} loss {mean:.6}",
                    self.log_from + LOG_EVERY
                ));
            }
            self.log_from += LOG_EVERY;
        }
    }

    /// New weights from the worker.
    pub fn set_weights(&mut self, w: PinnWeights) {
        self.epoch = self.epoch.max(w.epochs);
        self.weights = Some(w);
        self.weights_version += 1;
    }

    /// Forgets the weights and the history (a reset).
    pub fn clear(&mut self) {
        *self = Self {
            weights_version: self.weights_version + 1,
            ..Self::default()
        };
    }
}
