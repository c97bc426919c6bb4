//! Command-line interface (native only): parses arguments and dispatches to the library.

use clap::{Parser, Subcommand};
use neurohjr::hjr::{self, Method, SolveSettings};
use neurohjr::pinn::{
    NeuroHjrController, NeuroHjrSettings, PinnWeights, Preset, TrainConfig, Trainer,
};
use neurohjr::scenario::{Placement, Scenario};
use neurohjr::sim::{
    Controller, HjrController, HjrControllerSettings, RolloutConfig, StraightController, rollout,
};
use std::path::PathBuf;

/// Exit code for bad input (scenario files, arguments).
const EXIT_BAD_INPUT: i32 = 2;

#[derive(Parser)]
#[command(
    name = "neurohjr",
    version,
    about = "HJR obstacle avoidance: PINN and grid solvers"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Solve the minimum-time value T on a grid and write it as CSV.
    Solve {
        /// Scenario JSON file.
        #[arg(long)]
        scenario: PathBuf,
        /// Grid method.
        #[arg(long, default_value = "sweep")]
        method: Method,
        /// Nodes per axis.
        #[arg(long, default_value_t = 181)]
        nodes: usize,
        /// Output CSV file.
        #[arg(long)]
        out: PathBuf,
    },
    /// Simulate one run and print its metrics.
    Simulate {
        /// Scenario JSON file.
        #[arg(long)]
        scenario: PathBuf,
        /// Controller: straight | hjr | neurohjr.
        #[arg(long, default_value = "hjr")]
        controller: String,
        /// Model file of the `neurohjr` controller (trained with the interactive preset when
        /// absent).
        #[arg(long)]
        model: Option<PathBuf>,
        /// Sensor range ρ, metres.
        #[arg(long, default_value_t = 5.0)]
        sensor_radius: f64,
        /// Grid method of the `hjr` controller.
        #[arg(long, default_value = "levelset")]
        method: Method,
        /// Print the metrics as one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Train the NeuroHJR network on a scenario and save the weights (JSON).
    Train {
        /// Scenario JSON file.
        #[arg(long)]
        scenario: PathBuf,
        /// Training preset: paper | interactive.
        #[arg(long, default_value = "interactive")]
        preset: Preset,
        /// Override the preset's number of epochs (optimiser steps).
        #[arg(long)]
        epochs: Option<usize>,
        /// Seed of the weights, points and batches.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Output model file.
        #[arg(long)]
        out: PathBuf,
    },
    /// Write the network's V on the node grid (same layout as `solve`).
    Value {
        /// Model file from `train`.
        #[arg(long)]
        model: PathBuf,
        /// Nodes per axis.
        #[arg(long, default_value_t = 181)]
        nodes: usize,
        /// Output CSV file.
        #[arg(long)]
        out: PathBuf,
    },
    /// Write a built-in or random scenario as JSON.
    Scenario {
        /// Built-in name: scenario-1 | scenario-2 | scenario-3.
        #[arg(long, conflicts_with = "random")]
        builtin: Option<String>,
        /// Random scenario (with --seed and --obstacles).
        #[arg(long)]
        random: bool,
        /// Seed of the random scenario.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Number of random obstacles.
        #[arg(long, default_value_t = 10)]
        obstacles: usize,
        /// Output file (stdout when absent).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Run the benchmarks; one JSON object per line.
    Bench {
        /// Run only the benchmark of this name.
        #[arg(long)]
        only: Option<String>,
        /// JSON lines (the only format; accepted for clarity).
        #[arg(long)]
        json: bool,
    },
}

/// Runs the CLI and returns the process exit code.
pub fn run() -> i32 {
    let cli = Cli::parse();
    match dispatch(cli.command) {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("error: {e}");
            EXIT_BAD_INPUT
        }
    }
}

/// Reads a model file and warns when it was trained on another scenario.
fn load_model(path: &PathBuf, s: &Scenario) -> Result<PinnWeights, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read model {}: {e}", path.display()))?;
    let w = PinnWeights::from_json(&text).map_err(|e| format!("{}: {e}", path.display()))?;
    if w.scenario_hash != s.content_hash() {
        eprintln!(
            "warning: {} was trained on another scenario (hash {}, this one {})",
            path.display(),
            w.scenario_hash,
            s.content_hash()
        );
    }
    Ok(w)
}

/// Trains with a progress bar on stderr (epoch, loss components, ETA).
fn train_with_progress(s: &Scenario, cfg: TrainConfig) -> Result<PinnWeights, String> {
    let mut t = Trainer::new(s, cfg, None).map_err(|e| e.to_string())?;
    let bar = indicatif::ProgressBar::new(cfg.epochs as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} epochs  {msg}  ETA {eta}")
            .map_err(|e| e.to_string())?,
    );
    let chunk = (cfg.epochs / 200).clamp(1, 25);
    let last = t.train(chunk, &mut |r| {
        bar.set_position(r.epoch as u64);
        bar.set_message(format!(
            "loss {:.4} (pde {:.2e} value {:.4} obstacle {:.4} goal {:.4})",
            r.loss.total, r.loss.pde, r.loss.value, r.loss.obstacle, r.loss.goal
        ));
        true
    });
    bar.finish();
    if t.nan_events > 0 {
        eprintln!(
            "note: {} non-finite losses; the last good weights were restored each time",
            t.nan_events
        );
    }
    eprintln!(
        "trained {} epochs: loss {:.4} (pde {:.2e} value {:.4} obstacle {:.4} goal {:.4})",
        last.epoch,
        last.loss.total,
        last.loss.pde,
        last.loss.value,
        last.loss.obstacle,
        last.loss.goal
    );
    t.weights().map_err(|e| e.to_string())
}

/// Reads and validates a scenario file.
fn load_scenario(path: &PathBuf) -> Result<Scenario, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read scenario file {}: {e}", path.display()))?;
    Scenario::from_json(&text).map_err(|e| format!("{}: {e}", path.display()))
}

fn dispatch(cmd: Command) -> Result<(), String> {
    match cmd {
        Command::Solve {
            scenario,
            method,
            nodes,
            out,
        } => {
            let s = load_scenario(&scenario)?;
            let settings = SolveSettings::new(method, nodes);
            let clock = web_time::Instant::now();
            let v = hjr::solve(&s, &settings).map_err(|e| e.to_string())?;
            let seconds = clock.elapsed().as_secs_f64();
            std::fs::write(&out, v.to_csv())
                .map_err(|e| format!("cannot write {}: {e}", out.display()))?;
            let at_start = v.interpolate(s.start);
            let summary = serde_json::json!({
                "method": method.name(),
                "nodes": nodes,
                "seconds": seconds,
                "value_at_start": if at_start.is_finite() { serde_json::json!(at_start) } else { serde_json::json!("inf") },
            });
            println!("{summary}");
            Ok(())
        }
        Command::Simulate {
            scenario,
            controller,
            sensor_radius,
            method,
            json,
            model,
        } => {
            let s = load_scenario(&scenario)?;
            if !(sensor_radius.is_finite() && sensor_radius >= 0.0) {
                return Err(format!(
                    "--sensor-radius must be a finite, non-negative number, got {sensor_radius}"
                ));
            }
            let cfg = RolloutConfig {
                sensor_range: sensor_radius,
                ..RolloutConfig::default()
            };
            let mut ctrl: Box<dyn Controller> = match controller.as_str() {
                "straight" => Box::new(StraightController::default()),
                "hjr" => Box::new(HjrController::new(
                    HjrControllerSettings {
                        method,
                        ..HjrControllerSettings::default()
                    },
                    cfg.dynamics,
                )),
                "neurohjr" => {
                    let w = match model {
                        Some(p) => load_model(&p, &s)?,
                        None => {
                            eprintln!(
                                "no --model given: training with the interactive preset first"
                            );
                            train_with_progress(&s, TrainConfig::preset(Preset::Interactive))?
                        }
                    };
                    Box::new(NeuroHjrController::new(
                        w,
                        NeuroHjrSettings::default(),
                        cfg.dynamics,
                    ))
                }
                other => {
                    return Err(format!(
                        "unknown controller `{other}` (straight|hjr|neurohjr)"
                    ));
                }
            };
            let rec = rollout(&s, s.start, None, ctrl.as_mut(), &cfg);
            if json {
                println!(
                    "{}",
                    serde_json::to_string(&rec.metrics).map_err(|e| e.to_string())?
                );
            } else {
                let m = &rec.metrics;
                println!(
                    "{}: reached={} collided={} violated={} time={:.1} s length={:.2} m min_clearance={:.3} m compute={:.3} s",
                    ctrl.name(),
                    m.reached,
                    m.collided,
                    m.violated,
                    m.time_s,
                    m.path_length_m,
                    m.min_clearance_m,
                    m.compute_s
                );
            }
            Ok(())
        }
        Command::Train {
            scenario,
            preset,
            epochs,
            seed,
            out,
        } => {
            let s = load_scenario(&scenario)?;
            let mut cfg = TrainConfig::preset(preset);
            if let Some(e) = epochs {
                cfg.epochs = e;
            }
            cfg.seed = seed;
            let w = train_with_progress(&s, cfg)?;
            std::fs::write(&out, w.to_json())
                .map_err(|e| format!("cannot write {}: {e}", out.display()))?;
            eprintln!("saved {} ({} epochs)", out.display(), w.epochs);
            Ok(())
        }
        Command::Value { model, nodes, out } => {
            let text = std::fs::read_to_string(&model)
                .map_err(|e| format!("cannot read model {}: {e}", model.display()))?;
            let w = PinnWeights::from_json(&text).map_err(|e| e.to_string())?;
            if !(2..=4001).contains(&nodes) {
                return Err(format!("--nodes must be in 2..=4001, got {nodes}"));
            }
            let grid = hjr::Grid::new(w.config.world, nodes);
            let mut values = Vec::with_capacity(grid.len());
            for j in 0..grid.ny {
                for i in 0..grid.nx {
                    values.push(w.eval(grid.node(i, j)).1);
                }
            }
            let v = hjr::ValueGrid {
                grid,
                values,
                work: 0,
            };
            std::fs::write(&out, v.to_csv())
                .map_err(|e| format!("cannot write {}: {e}", out.display()))?;
            Ok(())
        }
        Command::Scenario {
            builtin,
            random,
            seed,
            obstacles,
            out,
        } => {
            let s = match (builtin, random) {
                (Some(name), _) => Scenario::builtin(&name).map_err(|e| e.to_string())?,
                (None, true) => Scenario::random(seed, obstacles, Placement::Uniform)
                    .map_err(|e| e.to_string())?,
                (None, false) => return Err("give --builtin NAME or --random".into()),
            };
            let text = s.to_json();
            match out {
                Some(p) => std::fs::write(&p, text + "\n")
                    .map_err(|e| format!("cannot write {}: {e}", p.display()))?,
                None => println!("{text}"),
            }
            Ok(())
        }
        Command::Bench { only, json: _ } => {
            neurohjr::bench::run(only.as_deref(), &mut |line| println!("{line}"))
                .map_err(|e| e.to_string())
        }
    }
}
