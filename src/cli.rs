//! Command-line interface (native only): parses arguments and dispatches to the library.

use clap::{Parser, Subcommand};
use neurohjr::hjr::{self, Method, SolveSettings};
use neurohjr::pinn::{
    Engage, NeuroHjrSettings, PinnWeights, Preset, SwitchRule, TrainConfig, Trainer,
    network_controller,
};
use neurohjr::report::{LatencyMode, ReproduceConfig};
use neurohjr::scenario::{Placement, Scenario};
use neurohjr::sim::{
    Controller, ControllerKind, HjrController, HjrControllerSettings, RolloutConfig,
    StraightController, rollout,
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
    #[command(allow_negative_numbers = true)]
    Solve(SolveArgs),
    /// Simulate one run and print its metrics.
    #[command(allow_negative_numbers = true)]
    Simulate(SimulateArgs),
    /// Train the NeuroHJR network on a scenario and save the weights (JSON).
    #[command(allow_negative_numbers = true)]
    Train(TrainArgs),
    /// Write the network's V (T_nn for a reach model) on the node grid (same layout as `solve`).
    #[command(allow_negative_numbers = true)]
    Value(ValueArgs),
    /// Reproduce the paper's evaluation: Monte Carlo, Tables I–III, safety, accuracy,
    /// verification. Writes Markdown and CSV into --out and prints the Markdown.
    Reproduce(ReproduceArgs),
    /// Write docs/results.md, docs/performance.md, the figures and the README's claim table
    /// from what `reproduce`, `bench --scaling` and `bench` wrote (`scripts/results.sh`).
    Publish(PublishArgs),
    /// Write a built-in or random scenario as JSON.
    #[command(allow_negative_numbers = true)]
    Scenario(ScenarioArgs),
    /// Run the benchmarks; one JSON object per line.
    #[command(allow_negative_numbers = true)]
    Bench(BenchArgs),
}

/// The options of `solve`.
#[derive(clap::Args, Debug)]
struct SolveArgs {
    /// Scenario JSON file.
    #[arg(long)]
    scenario: PathBuf,
    /// Grid method.
    #[arg(long, default_value = "sweep")]
    method: Method,
    /// Nodes along the world's longer side (the shorter side gets as many as keep the cells
    /// square).
    #[arg(long, default_value_t = 181)]
    nodes: usize,
    /// Output CSV file.
    #[arg(long)]
    out: PathBuf,
}

/// The options of `simulate`.
#[derive(clap::Args, Debug)]
struct SimulateArgs {
    /// Scenario JSON file.
    #[arg(long)]
    scenario: PathBuf,
    /// Controller: straight | hjr | neurohjr.
    #[arg(long, default_value = "hjr")]
    controller: ControllerKind,
    /// Model file of the `neurohjr` controller (trained with the interactive preset when
    /// absent).
    #[arg(long)]
    model: Option<PathBuf>,
    /// Sensor range ρ, metres (`--sensor-radius` is the same flag).
    #[arg(long, default_value_t = 5.0, visible_alias = "sensor-radius")]
    sensor_range: f64,
    /// Grid method of the `hjr` controller.
    #[arg(long, default_value = "levelset")]
    method: Method,
    /// Print the metrics as one JSON object.
    #[arg(long)]
    json: bool,
    /// Turn off the `neurohjr` controller's one-step safety check (the network alone).
    #[arg(long)]
    no_safety_check: bool,
    /// When the `neurohjr` controller switches to the network: verge (the next straight step
    /// would enter a sensed unsafe disc) | sense (a sensed unsafe disc blocks the straight
    /// line to the goal).
    #[arg(long, default_value = "verge")]
    switch: SwitchRule,
    /// When a NeuroHJR-T model (`train --preset reach`) drives its policy: start (the whole
    /// route) | sensed (only while a sensed unsafe disc blocks the straight line).
    #[arg(long, default_value = "start")]
    engage: Engage,
}

/// The options of `train`.
#[derive(clap::Args, Debug)]
struct TrainArgs {
    /// Scenario JSON file.
    #[arg(long)]
    scenario: PathBuf,
    /// Training preset: interactive | paper | reach (NeuroHJR-T).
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
}

/// The options of `value`.
#[derive(clap::Args, Debug)]
struct ValueArgs {
    /// Model file from `train`.
    #[arg(long)]
    model: PathBuf,
    /// Nodes along the world's longer side (the shorter side gets as many as keep the cells
    /// square).
    #[arg(long, default_value_t = 181)]
    nodes: usize,
    /// Output CSV file.
    #[arg(long)]
    out: PathBuf,
}

/// The options of `scenario`.
#[derive(clap::Args, Debug)]
struct ScenarioArgs {
    /// Built-in name: scenario-1 | scenario-2 | scenario-3, or one of the hard worlds: wall |
    /// u-trap | dense-30 | goal-cluster.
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
}

/// The options of `bench`.
#[derive(clap::Args, Debug)]
struct BenchArgs {
    /// Run only the benchmark of this name.
    #[arg(long)]
    only: Option<String>,
    /// JSON lines (the only format; accepted for clarity).
    #[arg(long)]
    json: bool,
    /// The scaling study instead: solve, training and query times against grid size and
    /// obstacle count, and both methods' Monte Carlo on crowded worlds; needs `--out`.
    #[arg(long, conflicts_with = "only")]
    scaling: bool,
    /// Folder for `scaling.csv` and the plots (created if missing).
    #[arg(long, requires = "scaling")]
    out: Option<std::path::PathBuf>,
    /// Monte Carlo runs per method and world of the scaling study (default 20).
    #[arg(long, requires = "scaling", value_parser = clap::value_parser!(u64).range(1..=1000))]
    runs: Option<u64>,
    /// A seconds-long scaling study (two sizes, two counts, one short-trained world).
    #[arg(long, requires = "scaling")]
    quick: bool,
}

/// The options of `reproduce`.
#[derive(clap::Args, Debug)]
#[command(allow_negative_numbers = true)]
struct ReproduceArgs {
    /// Monte Carlo runs per scenario and method.
    #[arg(long)]
    runs: Option<usize>,
    /// Latency model: none | measured | modeled.
    #[arg(long, default_value = "modeled")]
    latency: LatencyMode,
    /// Output folder.
    #[arg(long, default_value = "out/reproduce")]
    out: PathBuf,
    /// 5 runs, the interactive preset, 200 verification rollouts.
    #[arg(long)]
    quick: bool,
    /// Verification rollouts per scenario.
    #[arg(long)]
    verify: Option<usize>,
    /// Training preset (default: paper, or interactive with --quick).
    #[arg(long)]
    preset: Option<Preset>,
    /// Constants of the modelled latency: a file holding the line of `neurohjr bench --only
    /// latency_calibration` (default: the constants calibrated on the development machine).
    #[arg(long)]
    calibration: Option<PathBuf>,
    /// NeuroHJR's switching rule in Tables I, II, safety and verification: verge | sense
    /// (Table III shows both).
    #[arg(long, default_value = "verge")]
    switch: SwitchRule,
    /// Seeds of random worlds (10 obstacles, the built-ins' corridor) that Table III also
    /// covers, each with its own network, e.g. `101,102,103`.
    #[arg(long, value_delimiter = ',')]
    ablation_random: Vec<u64>,
    /// Leave NeuroHJR-T (the `reach` preset's network and its rows) out.
    #[arg(long)]
    no_reach: bool,
    /// NeuroHJR's training steps instead of the preset's (a smoke run of the whole pipeline).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=1_000_000))]
    epochs: Option<u64>,
    /// NeuroHJR-T's training steps instead of the preset's (`--quick`: 1000).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=1_000_000))]
    reach_epochs: Option<u64>,
    /// Random worlds of the unseen-world benchmark, which the hard worlds join (default 20,
    /// `--quick` 2; 0 leaves it out).
    #[arg(long, value_parser = clap::value_parser!(u64).range(0..=1000))]
    unseen: Option<u64>,
}

/// Runs the CLI and returns the process exit code.
pub fn run() -> i32 {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if e.exit_code() == 0 => {
            // --help, --version: clap's own text on stdout.
            let _ = e.print();
            return 0;
        }
        Err(e) => {
            // A refused argument: clap's message on one line (without its usage and hint
            // lines), like every other refusal.
            let text = e.render().to_string();
            let line = text
                .lines()
                .map(str::trim)
                .filter(|l| {
                    !l.is_empty()
                        && !l.starts_with("Usage:")
                        && !l.starts_with("For more information")
                })
                .collect::<Vec<_>>()
                .join(" ");
            let line = line.strip_prefix("error: ").unwrap_or(&line).to_string();
            eprintln!("error: {line}");
            return EXIT_BAD_INPUT;
        }
    };
    match dispatch(cli.command) {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("error: {e}");
            if IO_FAILED.load(std::sync::atomic::Ordering::SeqCst) {
                EXIT_IO
            } else {
                EXIT_BAD_INPUT
            }
        }
    }
}

/// Reads a model file and warns when it was trained on another scenario.
fn load_model(path: &PathBuf, s: &Scenario) -> Result<PinnWeights, String> {
    let text = read_text(path, "model")?;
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
    if last.diverged {
        return Err(format!(
            "training diverged: {} non-finite losses in a row at epoch {} (try a smaller learning \
             rate)",
            neurohjr::pinn::MAX_NAN_STREAK,
            last.epoch
        ));
    }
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

/// The `reproduce` command: trains (or loads cached) networks, runs everything, writes tables.
fn reproduce_cmd(args: ReproduceArgs) -> Result<(), String> {
    let ReproduceArgs {
        runs,
        latency,
        out,
        quick,
        verify,
        preset,
        calibration,
        switch,
        ablation_random,
        no_reach,
        epochs,
        reach_epochs,
        unseen,
    } = args;
    let mut cfg = if quick {
        ReproduceConfig::quick()
    } else {
        ReproduceConfig::default()
    };
    cfg.switch = switch;
    cfg.ablation_random_seeds = ablation_random;
    cfg.reach = !no_reach;
    cfg.latency = latency;
    if let Some(r) = runs {
        cfg.runs = r;
    }
    if let Some(e) = epochs {
        cfg.epochs = Some(e as usize);
    }
    if let Some(e) = reach_epochs {
        cfg.reach_epochs = Some(e as usize);
    }
    if let Some(n) = unseen {
        cfg.unseen = n as usize;
    }
    if let Some(k) = verify {
        if !(1..=100_000).contains(&k) {
            return Err(format!("--verify must be in 1..=100000, got {k}"));
        }
        cfg.verify_k = k;
    }
    if let Some(p) = preset {
        cfg.preset = p;
    }
    let calibration_source = match &calibration {
        Some(path) => {
            let text = read_text(path, "calibration file")?;
            cfg.calibration = neurohjr::report::LatencyCalibration::parse(&text)
                .map_err(|e| format!("{}: {e}", path.display()))?;
            format!("from {}", path.display())
        }
        None => "the development machine's".to_string(),
    };
    let models_dir = out.join("models");
    std::fs::create_dir_all(&models_dir)
        .map_err(|e| format!("cannot create {}: {e}", models_dir.display()))?;
    let bar = indicatif::ProgressBar::new(1000);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:30} {percent:>3}%  {msg}  {elapsed}")
            .map_err(|e| e.to_string())?,
    );
    let epochs_done = std::sync::atomic::AtomicUsize::new(0);
    let models = |s: &Scenario, tc: &TrainConfig| -> Result<(PinnWeights, f64, bool), String> {
        let key = format!(
            "{}-{}",
            s.content_hash(),
            neurohjr::scenario::fnv1a_hex(&serde_json::to_string(tc).map_err(|e| e.to_string())?)
        );
        let path = models_dir.join(format!("{key}.json"));
        if let Ok(text) = std::fs::read_to_string(&path)
            && let Ok(v) = serde_json::from_str::<serde_json::Value>(&text)
            && let Some(w) = v.get("weights")
            && let Ok(w) = PinnWeights::from_json(&w.to_string())
        {
            let secs = v
                .get("seconds")
                .and_then(serde_json::Value::as_f64)
                .unwrap_or(f64::NAN);
            return Ok((w, secs, true));
        }
        let clock = web_time::Instant::now();
        let mut t = Trainer::new(s, *tc, None).map_err(|e| e.to_string())?;
        // The three networks train at once; the bar's first 30 % is their summed epochs.
        let total = 3.0 * tc.epochs.max(1) as f64;
        let mut last = 0;
        t.train(50, &mut |r| {
            let step = r.epoch.saturating_sub(last);
            last = r.epoch;
            let done = epochs_done.fetch_add(step, std::sync::atomic::Ordering::Relaxed) + step;
            bar.set_position((300.0 * (done as f64 / total).min(1.0)) as u64);
            bar.set_message(format!(
                "training networks ({} of {} epochs)",
                done, total as u64
            ));
            true
        });
        let w = t.weights().map_err(|e| e.to_string())?;
        let secs = clock.elapsed().as_secs_f64();
        let doc = serde_json::json!({"seconds": secs, "weights": w});
        std::fs::write(&path, doc.to_string())
            .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        Ok((w, secs, false))
    };
    let mut progress = |msg: &str, f: f64| {
        bar.set_position((f * 1000.0) as u64);
        bar.set_message(msg.to_string());
    };
    let report =
        neurohjr::report::reproduce(&cfg, &models, &mut progress).map_err(|e| e.to_string())?;
    bar.finish_and_clear();
    let tables = neurohjr::report::tables(&report);
    let mut md = format!(
        "## NeuroHJR reproduction\n\nruns {} per scenario and method, preset {:?}, latency {:?} \
         (grid {:.3e} s per node update, network {:.3e} s per evaluation: {calibration_source} \
         calibration; measured on this machine at the start of the run: {:.3e} and {:.3e}), \
         sensor noise σ {} m, start jitter ±{} m, seed {}.\n\n",
        cfg.runs,
        cfg.preset,
        cfg.latency,
        report.config.calibration.grid_s_per_unit,
        report.config.calibration.nn_s_per_eval,
        report.measured_here.grid_s_per_unit,
        report.measured_here.nn_s_per_eval,
        cfg.sensor_sigma,
        cfg.start_jitter,
        cfg.seed
    );
    for t in &tables {
        md.push_str(&t.markdown());
        md.push('\n');
        let p = out.join(format!("{}.csv", t.name));
        std::fs::write(&p, t.csv()).map_err(|e| format!("cannot write {}: {e}", p.display()))?;
    }
    let clip = TrainConfig::preset(cfg.preset).sampling.value_clip;
    let pngs = neurohjr::report::plots::write_all(
        &out,
        &report.networks,
        &cfg.ablation_scenario,
        &cfg.ablation_ranges,
        clip,
    )?;
    md.push_str("Figures: ");
    md.push_str(
        &pngs
            .iter()
            .filter_map(|p| p.file_name().map(|f| f.to_string_lossy().to_string()))
            .collect::<Vec<_>>()
            .join(", "),
    );
    md.push('\n');
    let p = out.join("results.md");
    std::fs::write(&p, &md).map_err(|e| format!("cannot write {}: {e}", p.display()))?;
    let p = out.join("report.json");
    std::fs::write(
        &p,
        serde_json::to_string(&report).map_err(|e| e.to_string())?,
    )
    .map_err(|e| format!("cannot write {}: {e}", p.display()))?;
    emit(md.trim_end())?;
    Ok(())
}

/// Largest input file read (scenarios, models, calibration lines), bytes.
const MAX_INPUT_BYTES: u64 = 64 * 1024 * 1024;

/// Set when writing to standard output failed: the process then exits with [`EXIT_IO`].
static IO_FAILED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Exit status of an I/O failure (standard output closed or full).
const EXIT_IO: i32 = 1;

/// Arguments of `publish`.
#[derive(clap::Args, Debug)]
struct PublishArgs {
    /// Output folder of the paper preset's `reproduce`; without it the claims are judged on
    /// the interactive preset, the pages say so, the paper preset's tables are left out and
    /// its figures come from the interactive run.
    #[arg(long)]
    paper: Option<PathBuf>,
    /// Output folder of the interactive preset's `reproduce`.
    #[arg(long)]
    interactive: PathBuf,
    /// Output folder of `bench --scaling`.
    #[arg(long)]
    scaling: PathBuf,
    /// `neurohjr bench`'s output (JSON lines).
    #[arg(long)]
    bench: PathBuf,
    /// `bash bench/wasm/run.sh`'s output (JSON lines): the wasm32 steps beside the native ones
    /// on the performance page.
    #[arg(long)]
    wasm: Option<PathBuf>,
    /// The docs folder to write into.
    #[arg(long, default_value = "docs")]
    docs: PathBuf,
    /// The README whose claim block to rewrite.
    #[arg(long, default_value = "README.md")]
    readme: PathBuf,
}

/// The figures of the results page: (source folder key, file in it, name under
/// docs/figures/, caption).
const FIGURES: [(&str, &str, &str, &str); 11] = [
    (
        "paper",
        "trajectories_scenario-1.png",
        "paper-trajectories_scenario-1.png",
        "Paper preset, scenario-1: NeuroHJR, the grid HJR and NeuroHJR-T alone from the start",
    ),
    (
        "paper",
        "trajectories_scenario-2.png",
        "paper-trajectories_scenario-2.png",
        "Paper preset, scenario-2",
    ),
    (
        "paper",
        "trajectories_scenario-3.png",
        "paper-trajectories_scenario-3.png",
        "Paper preset, scenario-3",
    ),
    (
        "paper",
        "value_scenario-2.png",
        "paper-value_scenario-2.png",
        "Paper preset, scenario-2: the learned value V_nn",
    ),
    (
        "paper",
        "sensor_radius.png",
        "paper-sensor_radius.png",
        "Paper preset: NeuroHJR's routes at sensor ranges 3, 5 and 7 m",
    ),
    (
        "interactive",
        "trajectories_scenario-2.png",
        "interactive-trajectories_scenario-2.png",
        "Interactive preset, scenario-2",
    ),
    (
        "interactive",
        "value_scenario-2.png",
        "interactive-value_scenario-2.png",
        "Interactive preset, scenario-2: the learned value V_nn",
    ),
    (
        "scaling",
        "solve_vs_nodes.png",
        "scaling-solve_vs_nodes.png",
        "Grid solve time against the grid size",
    ),
    (
        "scaling",
        "solve_vs_obstacles.png",
        "scaling-solve_vs_obstacles.png",
        "Grid solve time against the number of obstacles",
    ),
    (
        "scaling",
        "network_vs_obstacles.png",
        "scaling-network_vs_obstacles.png",
        "NeuroHJR's training epoch and policy query against the number of obstacles",
    ),
    (
        "scaling",
        "monte_carlo_vs_obstacles.png",
        "scaling-monte_carlo_vs_obstacles.png",
        "Monte Carlo outcome against the number of obstacles",
    ),
];

/// `publish`: the pages from the measuring commands' outputs.
fn publish_cmd(a: PublishArgs) -> Result<(), String> {
    use neurohjr::report::publish::{self, Machine, ResultsInput, Scaling};
    let load = |dir: &PathBuf| -> Result<neurohjr::report::Report, String> {
        let path = dir.join("report.json");
        let text = read_text(&path, "report")?;
        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))
    };
    let paper = a.paper.as_ref().map(load).transpose()?;
    let interactive = load(&a.interactive)?;
    let scaling_path = a.scaling.join("scaling.csv");
    let scaling = Scaling::parse(&read_text(&scaling_path, "scaling study")?)
        .map_err(|e| format!("{}: {e}", scaling_path.display()))?;
    let lines = read_json_lines(&a.bench, "bench output")?;
    let wasm = match &a.wasm {
        Some(p) => read_json_lines(p, "wasm bench output")?,
        None => Vec::new(),
    };
    let wall = |dir: &PathBuf| {
        std::fs::read_to_string(dir.join("wall_s.txt"))
            .ok()
            .and_then(|t| t.trim().parse::<f64>().ok())
    };
    let machine = Machine::here();
    // The figures, checked to exist and to differ from one another.
    let figures_dir = a.docs.join("figures");
    let data_dir = a.docs.join("data");
    for d in [&figures_dir, &data_dir] {
        std::fs::create_dir_all(d).map_err(|e| format!("cannot create {}: {e}", d.display()))?;
    }
    let mut seen: Vec<(Vec<u8>, String)> = Vec::new();
    let mut figures = Vec::new();
    for (key, file, name, caption) in FIGURES {
        // Without the paper preset, its figures come from the interactive run, named and
        // captioned as that run's (once each: the interactive entries repeat some of them).
        let (dir, name, caption) = match (key, &a.paper) {
            ("paper", Some(d)) => (d, name.to_string(), caption.to_string()),
            ("paper", None) => (
                &a.interactive,
                name.replacen("paper-", "interactive-", 1),
                caption.replacen("Paper preset", "Interactive preset", 1),
            ),
            ("interactive", _) => (&a.interactive, name.to_string(), caption.to_string()),
            _ => (&a.scaling, name.to_string(), caption.to_string()),
        };
        if figures.iter().any(|(n, _): &(String, String)| *n == name) {
            continue;
        }
        let src = dir.join(file);
        let bytes =
            std::fs::read(&src).map_err(|e| format!("cannot read {}: {e}", src.display()))?;
        if let Some((_, other)) = seen.iter().find(|(b, _)| *b == bytes) {
            return Err(format!("{} is the same image as {other}", src.display()));
        }
        let dst = figures_dir.join(&name);
        std::fs::write(&dst, &bytes).map_err(|e| format!("cannot write {}: {e}", dst.display()))?;
        seen.push((bytes, name.clone()));
        figures.push((name, caption));
    }
    // Figures of the folder that no longer belong to the page go.
    if let Ok(entries) = std::fs::read_dir(&figures_dir) {
        for e in entries.flatten() {
            let n = e.file_name().to_string_lossy().to_string();
            if n.ends_with(".png") && !figures.iter().any(|(f, _)| *f == n) {
                let _ = std::fs::remove_file(e.path());
            }
        }
    }
    let copy = |src: PathBuf, dst: PathBuf| -> Result<(), String> {
        std::fs::copy(&src, &dst)
            .map(|_| ())
            .map_err(|e| format!("cannot copy {} to {}: {e}", src.display(), dst.display()))
    };
    copy(scaling_path.clone(), data_dir.join("scaling.csv"))?;
    let _ = std::fs::remove_file(figures_dir.join("scaling.csv"));
    // The tables' CSVs, written from the reports by this build (the same as the pages).
    let _ = std::fs::remove_dir_all(data_dir.join("paper"));
    for (key, report) in [
        ("paper", paper.as_ref()),
        ("interactive", Some(&interactive)),
    ] {
        let Some(report) = report else { continue };
        let d = data_dir.join(key);
        std::fs::create_dir_all(&d).map_err(|e| format!("cannot create {}: {e}", d.display()))?;
        for t in neurohjr::report::tables(report) {
            let p = d.join(format!("{}.csv", t.name));
            std::fs::write(&p, t.csv())
                .map_err(|e| format!("cannot write {}: {e}", p.display()))?;
        }
    }
    copy(a.bench.clone(), data_dir.join("bench.jsonl"))?;
    if let Some(p) = &a.wasm {
        copy(p.clone(), data_dir.join("wasm.jsonl"))?;
    }
    let input = ResultsInput {
        paper: paper.as_ref(),
        interactive: &interactive,
        scaling: &scaling,
        machine: &machine,
        wall_s: [
            a.paper.as_ref().and_then(&wall),
            wall(&a.interactive),
            wall(&a.scaling),
        ],
        figures,
    };
    let page = publish::results_page(&input).map_err(|e| e.to_string())?;
    let write = |p: PathBuf, text: &str| {
        std::fs::write(&p, text).map_err(|e| format!("cannot write {}: {e}", p.display()))
    };
    write(a.docs.join("results.md"), &page)?;
    write(
        a.docs.join("performance.md"),
        &publish::performance_page(&lines, &wasm, &machine, "solve_sweep_181"),
    )?;
    let block =
        publish::readme_block(paper.as_ref(), &interactive, &scaling).map_err(|e| e.to_string())?;
    let readme = read_text(&a.readme, "README")?;
    let readme = publish::replace_block(&readme, "results", &block)
        .map_err(|e| format!("{}: {e}", a.readme.display()))?;
    write(a.readme.clone(), &readme)?;
    eprintln!(
        "wrote {}, {}, {} figures and {}",
        a.docs.join("results.md").display(),
        a.docs.join("performance.md").display(),
        input.figures.len(),
        a.readme.display()
    );
    Ok(())
}

/// Reads a text file of at most [`MAX_INPUT_BYTES`] (so that `/dev/zero` or a huge file is
/// refused instead of exhausting memory); `what` names it in the error.
/// The JSON objects of a JSON-lines file (blank lines skipped), each error naming the line.
fn read_json_lines(path: &PathBuf, what: &str) -> Result<Vec<serde_json::Value>, String> {
    let text = read_text(path, what)?;
    let mut lines = Vec::new();
    for (i, l) in text.lines().enumerate() {
        if l.trim().is_empty() {
            continue;
        }
        lines.push(
            serde_json::from_str::<serde_json::Value>(l)
                .map_err(|e| format!("{} line {}: {e}", path.display(), i + 1))?,
        );
    }
    Ok(lines)
}

fn read_text(path: &PathBuf, what: &str) -> Result<String, String> {
    use std::io::Read;
    let f = std::fs::File::open(path)
        .map_err(|e| format!("cannot read {what} {}: {e}", path.display()))?;
    let mut bytes = Vec::new();
    f.take(MAX_INPUT_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| format!("cannot read {what} {}: {e}", path.display()))?;
    if bytes.len() as u64 > MAX_INPUT_BYTES {
        return Err(format!(
            "{what} {} is larger than {} MiB",
            path.display(),
            MAX_INPUT_BYTES >> 20
        ));
    }
    String::from_utf8(bytes).map_err(|_| format!("{what} {} is not UTF-8 text", path.display()))
}

/// Writes one line to standard output; a closed or full output is an error (exit 1), never a
/// panic.
fn emit(text: &str) -> Result<(), String> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    writeln!(out, "{text}")
        .and_then(|()| out.flush())
        .map_err(|e| {
            IO_FAILED.store(true, std::sync::atomic::Ordering::SeqCst);
            format!("cannot write to standard output: {e}")
        })
}

/// Runs `job`, printing each line it hands over with [`emit`]; the job's error first, else the
/// first output error (the job goes on after one, its lines dropped).
fn emit_lines(
    job: impl FnOnce(&mut dyn FnMut(String)) -> Result<(), String>,
) -> Result<(), String> {
    let mut failed = None;
    job(&mut |line| {
        if failed.is_none() {
            failed = emit(&line).err();
        }
    })?;
    failed.map_or(Ok(()), Err)
}

/// Checks before a long job that `path` can be written (its folder exists, it is writable),
/// by creating it; the job then overwrites it.
fn check_writable(path: &PathBuf) -> Result<(), String> {
    std::fs::OpenOptions::new()
        .write(true)
        .create(true)
        .truncate(false)
        .open(path)
        .map(|_| ())
        .map_err(|e| format!("cannot write {}: {e}", path.display()))
}

/// Reads and validates a scenario file.
fn load_scenario(path: &PathBuf) -> Result<Scenario, String> {
    let text = read_text(path, "scenario file")?;
    Scenario::from_json(&text).map_err(|e| format!("{}: {e}", path.display()))
}

fn dispatch(cmd: Command) -> Result<(), String> {
    match cmd {
        Command::Solve(args) => solve_cmd(args),
        Command::Simulate(args) => simulate_cmd(args),
        Command::Train(args) => train_cmd(args),
        Command::Value(args) => value_cmd(args),
        Command::Reproduce(args) => reproduce_cmd(args),
        Command::Publish(args) => publish_cmd(args),
        Command::Scenario(args) => scenario_cmd(args),
        Command::Bench(args) => bench_cmd(args),
    }
}

/// `solve`: the grid solve of a scenario file, written as CSV, and a JSON summary line.
fn solve_cmd(args: SolveArgs) -> Result<(), String> {
    let SolveArgs {
        scenario,
        method,
        nodes,
        out,
    } = args;
    let s = load_scenario(&scenario)?;
    let settings = SolveSettings::new(method, nodes);
    let clock = web_time::Instant::now();
    let v = hjr::solve(&s, &settings).map_err(|e| e.to_string())?;
    let seconds = clock.elapsed().as_secs_f64();
    std::fs::write(&out, v.to_csv()).map_err(|e| format!("cannot write {}: {e}", out.display()))?;
    let at_start = v.interpolate(s.start);
    let summary = serde_json::json!({
        "method": method.name(),
        "nodes": nodes,
        "nx": v.grid.nx,
        "ny": v.grid.ny,
        "seconds": seconds,
        "value_at_start": if at_start.is_finite() { serde_json::json!(at_start) } else { serde_json::json!("inf") },
    });
    emit(&summary.to_string())?;
    Ok(())
}

/// `simulate`: one run of one controller from the scenario's start; its metrics printed.
fn simulate_cmd(args: SimulateArgs) -> Result<(), String> {
    let SimulateArgs {
        scenario,
        controller,
        model,
        sensor_range,
        method,
        json,
        no_safety_check,
        switch,
        engage,
    } = args;
    let s = load_scenario(&scenario)?;
    if !(sensor_range.is_finite() && sensor_range >= 0.0) {
        return Err(format!(
            "--sensor-range must be a finite, non-negative number, got {sensor_range}"
        ));
    }
    let cfg = RolloutConfig {
        sensor_range,
        ..RolloutConfig::default()
    };
    let mut ctrl: Box<dyn Controller> = match controller {
        ControllerKind::Straight => Box::new(StraightController::default()),
        ControllerKind::Hjr => Box::new(HjrController::new(
            HjrControllerSettings {
                method,
                ..HjrControllerSettings::default()
            },
            cfg.dynamics,
        )),
        ControllerKind::NeuroHjr => {
            let w = match model {
                Some(p) => load_model(&p, &s)?,
                None => {
                    eprintln!("no --model given: training with the interactive preset first");
                    train_with_progress(&s, TrainConfig::preset(Preset::Interactive))?
                }
            };
            // By the model's kind: the paper's switching controller or NeuroHJR-T.
            let settings = NeuroHjrSettings {
                safety_check: !no_safety_check,
                switch,
                ..NeuroHjrSettings::default()
            };
            network_controller(&w, settings, engage, cfg.dynamics)
        }
    };
    let rec = rollout(&s, s.start, None, ctrl.as_mut(), &cfg);
    if json {
        emit(&serde_json::to_string(&rec.metrics).map_err(|e| e.to_string())?)?;
    } else {
        emit(&format!("{}: {}", ctrl.name(), rec.metrics))?;
    }
    Ok(())
}

/// `train`: a network trained on a scenario file, saved as JSON.
fn train_cmd(args: TrainArgs) -> Result<(), String> {
    let TrainArgs {
        scenario,
        preset,
        epochs,
        seed,
        out,
    } = args;
    let s = load_scenario(&scenario)?;
    let mut cfg = TrainConfig::preset(preset);
    if let Some(e) = epochs {
        if !(1..=neurohjr::pinn::MAX_EPOCHS).contains(&e) {
            return Err(format!(
                "`--epochs` must be in 1..={}, got {e}",
                neurohjr::pinn::MAX_EPOCHS
            ));
        }
        cfg.epochs = e;
    }
    cfg.seed = seed;
    cfg.validate().map_err(|e| e.to_string())?;
    // Before an hour of training, not after it.
    check_writable(&out)?;
    let w = train_with_progress(&s, cfg)?;
    std::fs::write(&out, w.to_json())
        .map_err(|e| format!("cannot write {}: {e}", out.display()))?;
    eprintln!("saved {} ({} epochs)", out.display(), w.epochs);
    Ok(())
}

/// `value`: a saved network's V (T_nn for a reach model) on a node grid, as CSV.
fn value_cmd(args: ValueArgs) -> Result<(), String> {
    let ValueArgs { model, nodes, out } = args;
    let text = read_text(&model, "model")?;
    let w = PinnWeights::from_json(&text).map_err(|e| format!("{}: {e}", model.display()))?;
    if !(2..=4001).contains(&nodes) {
        return Err(format!("--nodes must be in 2..=4001, got {nodes}"));
    }
    check_writable(&out)?;
    let grid = hjr::Grid::uniform(w.config.world, nodes);
    let (values, _) = w.field(&grid);
    let v = hjr::ValueGrid {
        grid,
        values,
        work: 0,
    };
    std::fs::write(&out, v.to_csv()).map_err(|e| format!("cannot write {}: {e}", out.display()))?;
    Ok(())
}

/// `scenario`: a built-in, hard or random world written as JSON.
fn scenario_cmd(args: ScenarioArgs) -> Result<(), String> {
    let ScenarioArgs {
        builtin,
        random,
        seed,
        obstacles,
        out,
    } = args;
    let s = match (builtin, random) {
        (Some(name), _) => Scenario::builtin(&name)
            .or_else(|_| Scenario::hard(&name))
            .map_err(|e| e.to_string())?,
        (None, true) => {
            Scenario::random(seed, obstacles, Placement::Uniform).map_err(|e| e.to_string())?
        }
        (None, false) => return Err("give --builtin NAME or --random".into()),
    };
    let text = s.to_json();
    match out {
        Some(p) => std::fs::write(&p, text + "\n")
            .map_err(|e| format!("cannot write {}: {e}", p.display()))?,
        None => emit(&text)?,
    }
    Ok(())
}

/// `bench`: the benchmarks, or with `--scaling` the scaling study.
fn bench_cmd(args: BenchArgs) -> Result<(), String> {
    let BenchArgs {
        only,
        scaling,
        out,
        runs,
        quick,
        ..
    } = args;
    if scaling {
        let out = out.ok_or("bench --scaling needs --out DIR")?;
        let mut cfg = if quick {
            neurohjr::bench::scaling::ScalingConfig::quick()
        } else {
            neurohjr::bench::scaling::ScalingConfig::default()
        };
        if let Some(r) = runs {
            cfg.runs = r as usize;
        }
        emit_lines(|e| neurohjr::bench::scaling::run(&cfg, &out, e).map(|_| ()))
    } else {
        emit_lines(|e| neurohjr::bench::run(only.as_deref(), e).map_err(|e| e.to_string()))
    }
}
