//! The runs shown: the newest record per controller (live or asked for), their playback, the
//! Monte Carlo and the sensor sweep, as the worker reports them.

use super::log_line;
use crate::sim::{ControllerKind, RunRecord};
use crate::worker::{McRun, SweepRow};

/// A Monte Carlo in progress or done, for the current world.
#[derive(Debug, Default)]
pub struct MonteCarlo {
    /// Runs asked for.
    pub runs: usize,
    /// Results so far.
    pub results: Vec<McRun>,
    /// Wall time so far, s.
    pub seconds: f64,
}

/// Runs and their playback.
#[derive(Debug)]
pub struct Runs {
    /// The newest run of each controller, in table order.
    pub runs: Vec<(ControllerKind, RunRecord)>,
    /// Playback time, s (∞: the whole route).
    pub playhead: f64,
    /// Whether playback runs.
    pub playing: bool,
    /// Playback speed (simulated seconds per second).
    pub speed: f64,
    /// Monte Carlo runs to ask for.
    pub mc_runs: usize,
    /// The Monte Carlo.
    pub mc: Option<MonteCarlo>,
    /// The sensor sweep's rows.
    pub sweep: Vec<SweepRow>,
}

impl Default for Runs {
    fn default() -> Self {
        Self {
            runs: Vec::new(),
            playhead: f64::INFINITY,
            playing: false,
            speed: 4.0,
            mc_runs: 20,
            mc: None,
            sweep: Vec::new(),
        }
    }
}

impl Runs {
    /// A run from the worker (`weights_epoch`: of NeuroHJR's network): replaces that
    /// controller's, logs it. An asked-for run plays from
    /// the start; a live one shows its whole route unless playback is running.
    pub fn take_run(
        &mut self,
        kind: ControllerKind,
        record: RunRecord,
        live: bool,
        weights_epoch: Option<usize>,
    ) {
        let m = &record.metrics;
        // NeuroHJR's line also names the epoch of the weights it drove with.
        let epoch = weights_epoch.map_or(String::new(), |e| format!(" epoch={e}"));
        log_line(&format!(
            "run {} reached={} time={:.2} length={:.2}{epoch}",
            kind.name(),
            m.reached,
            m.time_s,
            m.path_length_m
        ));
        match self.runs.iter_mut().find(|(k, _)| *k == kind) {
            Some(slot) => slot.1 = record,
            None => {
                self.runs.push((kind, record));
                let order = |k: &ControllerKind| ControllerKind::ALL.iter().position(|c| c == k);
                self.runs.sort_by_key(|(k, _)| order(k));
            }
        }
        if !live {
            self.playhead = 0.0;
            self.playing = true;
        } else if !self.playing {
            self.playhead = f64::INFINITY;
        }
    }

    /// The Run button was pressed: the answers will play from the start.
    pub fn run_requested(&mut self) {
        self.playhead = 0.0;
    }

    /// Forgets one controller's run.
    pub fn forget(&mut self, kind: ControllerKind) {
        self.runs.retain(|(k, _)| *k != kind);
    }

    /// The world changed: every run and table is stale.
    pub fn world_changed(&mut self) {
        self.runs.clear();
        self.mc = None;
        self.sweep.clear();
    }

    /// Monte Carlo results from the worker.
    pub fn take_monte_carlo(&mut self, runs: usize, results: Vec<McRun>, seconds: f64) {
        let mc = self.mc.get_or_insert_with(MonteCarlo::default);
        mc.runs = runs;
        mc.results.extend(results);
        mc.seconds = seconds;
        if mc.results.len() == mc.runs {
            log_line(&format!(
                "montecarlo runs={} seconds={:.1}",
                mc.runs, mc.seconds
            ));
        }
    }

    /// A Monte Carlo of `runs` was asked for.
    pub fn monte_carlo_started(&mut self, runs: usize) {
        self.mc = Some(MonteCarlo {
            runs,
            ..MonteCarlo::default()
        });
    }

    /// Whether a Monte Carlo is still running.
    pub fn monte_carlo_running(&self) -> bool {
        self.mc.as_ref().is_some_and(|m| m.results.len() < m.runs)
    }

    /// The end time of the longest run shown.
    pub fn end_time(&self) -> f64 {
        self.runs
            .iter()
            .map(|(_, r)| r.trace.last().map_or(0.0, |s| s.t))
            .fold(0.0, f64::max)
    }

    /// Play or pause (from the end, play starts again at 0).
    pub fn toggle_play(&mut self) {
        if !self.playing && self.playhead >= self.end_time() {
            self.playhead = 0.0;
        }
        self.playing = !self.playing;
    }

    /// Moves the playhead by `dt` of wall time.
    pub fn advance_playhead(&mut self, dt: f64) {
        if self.playing {
            let end = self.end_time();
            self.playhead = (self.playhead + dt * self.speed).min(end);
            if self.playhead >= end {
                self.playing = false;
            }
        }
    }
}
