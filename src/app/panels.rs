//! The side panels: world settings, layers, training, runs, Monte Carlo, import/export.

use super::layout::{Panels, Side};
use super::view::Tool;
use super::{Layer, NeuroHjrApp, kind_color, platform, plot};
use crate::hjr::Method;
use crate::pinn::{Preset, SwitchRule};
use crate::report::mean_std;
use crate::scenario::{MAX_OBSTACLES, Placement, Scenario, random_obstacles};
use crate::sim::{ControllerKind, Metrics};
use egui::{Color32, RichText, Ui};

/// Title, status line, sharing and export buttons.
pub fn top_bar(app: &mut NeuroHjrApp, ui: &mut Ui) {
    let ctx = ui.ctx().clone();
    egui::Panel::top("top").show(ui, |ui| {
        ui.horizontal_wrapped(|ui| {
            ui.heading("NeuroHJR");
            if !app.panels().is_narrow() {
                ui.label("PINN reachability vs grid HJR");
            }
            ui.separator();
            panel_toggle(
                app,
                ui,
                Side::Left,
                "Settings",
                "world, layers and training",
            );
            panel_toggle(
                app,
                ui,
                Side::Right,
                "Runs",
                "runs, Monte Carlo, scenario JSON",
            );
            ui.separator();
            if ui
                .button("Copy link")
                .on_hover_text("URL with the scenario, settings and seed")
                .clicked()
            {
                let url = app.share_url();
                ctx.copy_text(url);
                app.info("link copied: it reproduces this world and its settings");
            }
            if ui.button("Export scenario").clicked() {
                let r = platform::save_file(
                    "neurohjr-scenario.json",
                    "application/json",
                    app.settings().scenario.to_json().as_bytes(),
                );
                report(app, r);
            }
            let has_w = app.train_view().weights.is_some();
            if ui
                .add_enabled(has_w, egui::Button::new("Export weights"))
                .clicked()
                && let Some(w) = &app.train_view().weights
            {
                let r = platform::save_file(
                    "neurohjr-weights.json",
                    "application/json",
                    w.to_json().as_bytes(),
                );
                report(app, r);
            }
            if ui.button("Save PNG").clicked() {
                app.export_png(&ctx);
            }
            if ui.button("Reset view").clicked() {
                app.view_state_mut().zoom = 1.0;
                app.view_state_mut().center = None;
            }
            ui.separator();
            ui.label(format!("{:.0} fps", app.fps()));
            if !app.worker_client().is_ready() && app.worker_client().stopped().is_none() {
                ui.label(RichText::new("starting the compute worker…").weak());
            }
            if app.worker_client().stopped().is_some() {
                ui.separator();
                if ui
                    .button(RichText::new("Restart worker").color(Color32::from_rgb(240, 120, 90)))
                    .on_hover_text("the compute worker stopped: start a new one with this state")
                    .clicked()
                {
                    app.restart_worker();
                }
            }
        });
        // The status line always takes its row, so that the world view does not move when a
        // message comes or goes (under the pointer, in the middle of a drag).
        match app.message() {
            Some((text, error)) => {
                let color = if error {
                    Color32::from_rgb(230, 80, 60)
                } else {
                    ui.visuals().text_color()
                };
                ui.add(egui::Label::new(RichText::new(text).color(color)).truncate());
            }
            None => {
                ui.label(" ");
            }
        }
    });
}

/// A top-bar button that shows or hides a side panel.
fn panel_toggle(app: &mut NeuroHjrApp, ui: &mut Ui, side: Side, label: &str, what: &str) {
    let shown = app.panels().shown(side);
    let verb = if shown { "hide" } else { "show" };
    if ui
        .selectable_label(shown, label)
        .on_hover_text(format!("{verb} the panel: {what}"))
        .clicked()
    {
        app.panels_mut().set(side, !shown);
    }
}

fn report(app: &mut NeuroHjrApp, r: Result<String, String>) {
    match r {
        Ok(m) => app.info(m),
        Err(e) => app.refuse(e),
    }
}

/// World, layers and training, in a window `width` points wide.
pub fn left_panel(app: &mut NeuroHjrApp, ui: &mut Ui, width: f32) {
    side_panel(app, ui, Side::Left, width, |app, ui| {
        world_section(app, ui);
        ui.separator();
        layer_section(app, ui);
        ui.separator();
        training_section(app, ui);
    });
}

/// One side panel: resizable, at most [`Panels::max_size`] wide, shown or hidden by
/// [`Panels`], its contents scrolling; records whether it shows (its edge can drag it shut) and
/// where it was drawn.
fn side_panel(
    app: &mut NeuroHjrApp,
    ui: &mut Ui,
    side: Side,
    width: f32,
    add: impl FnOnce(&mut NeuroHjrApp, &mut Ui),
) {
    let (panel, default) = match side {
        Side::Left => (egui::Panel::left("left"), 290.0),
        Side::Right => (egui::Panel::right("right"), 330.0),
    };
    let mut shown = app.panels().shown(side);
    let drawn = panel
        .resizable(true)
        .default_size(default)
        .max_size(Panels::max_size(width))
        .show_collapsible(ui, &mut shown, |ui| {
            egui::ScrollArea::vertical().show(ui, |ui| add(app, ui));
        });
    app.panels_mut()
        .record(side, shown, drawn.map(|r| r.response.rect));
}

fn world_section(app: &mut NeuroHjrApp, ui: &mut Ui) {
    ui.strong("World");
    ui.horizontal_wrapped(|ui| {
        ui.selectable_value(&mut app.view_state_mut().tool, Tool::Move, "Move")
            .on_hover_text(
                "drag start, goal, obstacles; click empty space to add; right-click deletes",
            );
        ui.selectable_value(&mut app.view_state_mut().tool, Tool::Add, "Add");
        ui.selectable_value(&mut app.view_state_mut().tool, Tool::Erase, "Erase");
    });
    world_slider(
        app,
        ui,
        0.5..=5.0,
        "R obstacle (m)",
        "obstacle radius",
        |s| &mut s.obstacle_radius,
    );
    world_slider(app, ui, 0.0..=3.0, "δ margin (m)", "safety margin", |s| {
        &mut s.safety_margin
    });
    world_slider(app, ui, 0.1..=3.0, "goal radius (m)", "goal radius", |s| {
        &mut s.goal_radius
    });
    let mut rho = app.settings().sensor_range;
    if ui
        .add(egui::Slider::new(&mut rho, 1.0..=15.0).text("ρ sensor (m)"))
        .changed()
    {
        app.set_sensor_range(rho);
    }
    ui.horizontal_wrapped(|ui| {
        ui.label("seed");
        ui.add(egui::DragValue::new(&mut app.settings_mut().seed));
        ui.label("obstacles");
        ui.add(egui::DragValue::new(&mut app.settings_mut().obstacle_count).range(0..=60));
    });
    ui.horizontal_wrapped(|ui| {
        if ui.button("Randomise").clicked() {
            let n = app.settings().obstacle_count.min(MAX_OBSTACLES);
            match random_obstacles(
                &app.settings().scenario,
                app.settings().seed,
                n,
                Placement::Corridor(7.0),
            ) {
                Ok(obs) => {
                    let s = Scenario {
                        obstacles: obs,
                        ..app.settings().scenario.clone()
                    };
                    let seed = app.settings().seed;
                    app.commit_scenario(s, &format!("randomise seed {seed} obstacles {n}"));
                }
                Err(e) => app.refuse(format!("refused: {e}")),
            }
        }
        for name in crate::scenario::BUILTIN_NAMES {
            if ui
                .small_button(name.trim_start_matches("scenario-"))
                .on_hover_text(name)
                .clicked()
                && let Ok(s) = Scenario::builtin(name)
            {
                app.commit_scenario(s, &format!("load {name}"));
            }
        }
    });
    ui.label(
        RichText::new(format!(
            "{} obstacles, R_d = {:.1} m",
            app.settings().scenario.obstacles.len(),
            app.settings().scenario.unsafe_radius()
        ))
        .weak(),
    );
}

/// A slider on one scenario number: previews while dragging where the world stays valid (else
/// refuses with the reason), commits on release.
fn world_slider(
    app: &mut NeuroHjrApp,
    ui: &mut Ui,
    range: std::ops::RangeInclusive<f64>,
    label: &str,
    name: &str,
    field: fn(&mut Scenario) -> &mut f64,
) {
    let mut s = app.settings().scenario.clone();
    let mut v = *field(&mut s);
    let resp = ui.add(egui::Slider::new(&mut v, range).text(label));
    if resp.changed() {
        *field(&mut s) = v;
        match s.validate() {
            Ok(()) => app.settings_mut().scenario = s,
            Err(e) => app.refuse(format!("refused: {e}")),
        }
    }
    if resp.drag_stopped() || (resp.changed() && !resp.dragged()) {
        let v = *field(&mut app.settings_mut().scenario);
        app.world_changed(&format!("{name} {v:.2}"));
    }
}

fn layer_section(app: &mut NeuroHjrApp, ui: &mut Ui) {
    ui.strong("Layers");
    egui::ComboBox::from_label("heatmap")
        .selected_text(app.layer().label())
        .show_ui(ui, |ui| {
            for l in Layer::ALL {
                ui.selectable_value(app.layer_mut(), l, l.label());
            }
        });
    if app.fields().kind == crate::pinn::ValueKind::Safety {
        ui.checkbox(app.overlays_mut().0, "V_nn = 0 contour");
    }
    ui.checkbox(app.overlays_mut().1, "learned control field");
}

fn training_section(app: &mut NeuroHjrApp, ui: &mut Ui) {
    ui.strong("Training");
    let mut preset = app.settings().preset;
    let name = |p: Preset| p.name();
    egui::ComboBox::from_label("preset")
        .selected_text(name(preset))
        .show_ui(ui, |ui| {
            for p in Preset::ALL {
                ui.selectable_value(&mut preset, p, name(p));
            }
        });
    if preset != app.settings().preset {
        app.settings_mut().set_preset(preset);
        app.set_retrain_steps(preset.retrain_steps());
    }
    ui.horizontal_wrapped(|ui| {
        ui.label("epochs");
        ui.add(egui::DragValue::new(&mut app.settings_mut().epochs).range(1..=100_000));
        ui.label("lr");
        let mut lr = app.settings().lr;
        if ui
            .add(
                egui::DragValue::new(&mut lr)
                    .range(1e-5..=0.1)
                    .speed(1e-4)
                    .max_decimals(5),
            )
            .changed()
        {
            app.settings_mut().lr = lr;
        }
    });
    ui.horizontal_wrapped(|ui| {
        ui.label("N_c");
        ui.add(egui::DragValue::new(&mut app.settings_mut().n_collocation).range(100..=50_000));
        ui.label("N_b");
        ui.add(egui::DragValue::new(&mut app.settings_mut().n_boundary).range(0..=50_000));
    });
    ui.horizontal_wrapped(|ui| {
        ui.checkbox(app.live_retrain_mut().0, "live retrain")
            .on_hover_text(
                "after every edit, train on from the current weights for this many steps",
            );
        ui.add_enabled(
            app.live_retrain().0,
            egui::DragValue::new(app.live_retrain_mut().1)
                .range(1..=20_000)
                .suffix(" steps"),
        );
    });
    ui.horizontal_wrapped(|ui| {
        let label = if app.train_view().training {
            "Pause"
        } else {
            "Train"
        };
        if ui.button(label).clicked() {
            if app.train_view().training {
                app.pause_training();
            } else {
                app.start_training();
            }
        }
        if ui
            .button("Step")
            .on_hover_text("one optimiser step")
            .clicked()
        {
            app.step_training();
        }
        if ui.button("Reset").clicked() {
            app.reset_training();
        }
    });
    let epoch = app.train_view().epoch;
    let target = app.train_view().target.max(app.settings().epochs).max(1);
    let rate = app.train_view().epochs_per_s;
    let eta = if app.train_view().training && rate > 0.0 && epoch < target {
        format!(", ETA {:.0} s", (target - epoch) as f64 / rate)
    } else {
        String::new()
    };
    ui.add(
        egui::ProgressBar::new((epoch as f32 / target as f32).min(1.0))
            .text(format!("epoch {epoch} / {target}{eta}")),
    );
    if app.train_view().training {
        ui.label(
            RichText::new(format!(
                "{rate:.1} epochs/s in the worker ({:.1} ms a step)",
                app.train_view().step_ms
            ))
            .weak(),
        );
    }
    if let Some(msg) = app.worker_client().stopped() {
        ui.label(RichText::new(msg).color(Color32::from_rgb(230, 80, 60)));
    }
    if !app.train_view().history.is_empty() {
        let h = &app.train_view().history;
        let c = super::train_config(app.settings());
        if c.model.kind == crate::pinn::ValueKind::Reach {
            // NeuroHJR-T's two figures: the Bellman fit and the mean learned time.
            let series = [
                plot::Series {
                    name: "fit (s²)",
                    color: Color32::from_rgb(90, 160, 255),
                    values: h.iter().map(|l| l.pde).collect(),
                },
                plot::Series {
                    name: "mean T (s)",
                    color: Color32::from_rgb(120, 220, 120),
                    values: h.iter().map(|l| l.value).collect(),
                },
            ];
            plot::log_plot(ui, 170.0, &series);
            ui.label(
                RichText::new(format!(
                    "fit: mean (T_nn − Bellman target)²; targets refreshed every {} steps \
                     (every {} during a live retrain of {} steps)",
                    c.refresh_interval(),
                    c.retrain_refresh_interval(app.retrain_steps()),
                    app.retrain_steps()
                ))
                .weak()
                .small(),
            );
            return;
        }
        let wg = c.weights.goal;
        let umax = c.model.u_max;
        let series = [
            plot::Series {
                name: "total",
                color: Color32::from_gray(220),
                // The goal term is negative: shift by its bound so that the total plots on a
                // log axis.
                values: h
                    .iter()
                    .map(|l| l.total + wg * umax * std::f64::consts::SQRT_2)
                    .collect(),
            },
            plot::Series {
                name: "pde",
                color: Color32::from_rgb(90, 160, 255),
                values: h.iter().map(|l| l.pde).collect(),
            },
            plot::Series {
                name: "value",
                color: Color32::from_rgb(120, 220, 120),
                values: h.iter().map(|l| l.value).collect(),
            },
            plot::Series {
                name: "obstacle",
                color: Color32::from_rgb(240, 100, 90),
                values: h.iter().map(|l| l.obstacle).collect(),
            },
            plot::Series {
                name: "goal+√2",
                color: Color32::from_rgb(240, 200, 60),
                values: h
                    .iter()
                    .map(|l| l.goal + umax * std::f64::consts::SQRT_2)
                    .collect(),
            },
        ];
        plot::log_plot(ui, 170.0, &series);
        ui.label(
            RichText::new(
                "total + w_goal·√2·u_max and L_goal + √2·u_max are shifted to be positive",
            )
            .weak()
            .small(),
        );
    }
}

/// Runs, metrics, Monte Carlo, sensor sweep, scenario JSON, in a window `width` points wide.
pub fn right_panel(app: &mut NeuroHjrApp, ui: &mut Ui, width: f32) {
    side_panel(app, ui, Side::Right, width, |app, ui| {
        run_section(app, ui);
        ui.separator();
        monte_carlo_section(app, ui);
        ui.separator();
        json_section(app, ui);
    });
}

fn run_section(app: &mut NeuroHjrApp, ui: &mut Ui) {
    ui.strong("Run");
    ui.horizontal_wrapped(|ui| {
        for c in ControllerKind::ALL {
            let mut on = app.run_settings().controllers.contains(&c);
            if ui.checkbox(&mut on, c.name()).changed() {
                let was = app.run_settings().controllers.clone();
                app.run_settings_mut().controllers = ControllerKind::ALL
                    .into_iter()
                    .filter(|k| if *k == c { on } else { was.contains(k) })
                    .collect();
            }
        }
    });
    let rs = app.run_settings_mut();
    ui.horizontal_wrapped(|ui| {
        egui::ComboBox::from_label("grid method")
            .selected_text(rs.hjr_method.name())
            .show_ui(ui, |ui| {
                ui.selectable_value(&mut rs.hjr_method, Method::Sweep, "sweep (fast)");
                ui.selectable_value(&mut rs.hjr_method, Method::Levelset, "levelset (slow)");
            });
        ui.checkbox(&mut rs.latency_measured, "hold while computing")
            .on_hover_text("measured latency: the vehicle waits while a controller computes");
    });
    ui.horizontal_wrapped(|ui| {
        egui::ComboBox::from_label("NeuroHJR switch")
            .selected_text(rs.switch.name())
            .show_ui(ui, |ui| {
                ui.selectable_value(&mut rs.switch, SwitchRule::Verge, "verge")
                    .on_hover_text("switch when the next straight step would enter an unsafe disc");
                ui.selectable_value(&mut rs.switch, SwitchRule::Sense, "sense")
                    .on_hover_text(
                        "switch as soon as a sensed unsafe disc blocks the straight line to the goal",
                    );
            });
        ui.checkbox(&mut rs.live, "live runs").on_hover_text(
            "recompute the routes by themselves: NeuroHJR's on every new network, the others on \
             every edit",
        );
    });
    ui.checkbox(&mut rs.safety_check, "NeuroHJR safety check")
        .on_hover_text(
            "one-step check against the sensed obstacles, as the grid policy makes: a command that \
         would enter an unsafe disc is replaced by the nearest safe direction (green on the \
         path). Off: the network alone.",
        );
    ui.horizontal_wrapped(|ui| {
        if ui.button("Run").clicked() {
            app.run_now();
        }
        let label = if app.runs_state().playing {
            "Pause"
        } else {
            "Play"
        };
        if ui.button(label).on_hover_text("play / pause").clicked() {
            app.runs_state_mut().toggle_play();
        }
        if ui.button("Step").on_hover_text("advance 1 s").clicked() {
            let r = app.runs_state_mut();
            r.playing = false;
            r.playhead = if r.playhead.is_finite() {
                r.playhead + 1.0
            } else {
                0.0
            };
        }
        if ui.button("Rewind").on_hover_text("back to t = 0").clicked() {
            app.runs_state_mut().playhead = 0.0;
        }
    });
    // Its own row: a slider with a label is a group that overflows a wrapped row, not wraps.
    ui.add(
        egui::Slider::new(&mut app.runs_state_mut().speed, 0.5..=40.0)
            .text("playback speed")
            .logarithmic(true),
    );
    if !app.runs_state().runs.is_empty() {
        let t = app.runs_state().playhead.min(app.runs_state().end_time());
        ui.label(format!("t = {t:.1} s"));
        sideways(ui, "metrics", |ui| {
            egui::Grid::new("metrics").striped(true).show(ui, |ui| {
                // The paper's three figures first (time, length, compute), so that they show
                // in a narrow panel before the table scrolls sideways.
                for (h, tip) in [
                    ("", ""),
                    (
                        "reached",
                        "reached the goal (* : left the world at some step)",
                    ),
                    ("time s", "travel time"),
                    ("length m", "path length"),
                    (
                        "compute s",
                        "wall time spent in the controller over the run",
                    ),
                    (
                        "clear. m",
                        "smallest distance to an unsafe disc's edge (R_d; negative: entered it)",
                    ),
                    ("coll.", "1: the vehicle hit an obstacle"),
                    ("checked", "steps the safety check replaced"),
                ] {
                    let r = ui.strong(h);
                    if !tip.is_empty() {
                        r.on_hover_text(tip);
                    }
                }
                ui.end_row();
                for (c, rec) in &app.runs_state().runs {
                    let m = &rec.metrics;
                    ui.colored_label(kind_color(*c), run_label(app, *c));
                    reached_label(ui, m);
                    ui.label(format!("{:.1}", m.time_s));
                    ui.label(format!("{:.1}", m.path_length_m));
                    ui.label(format!("{:.3}", m.compute_s));
                    ui.label(format!("{:.2}", m.min_clearance_m));
                    ui.label(if m.collided { "1" } else { "0" });
                    ui.label(m.safety_check_steps.to_string())
                        .on_hover_text("steps the safety check replaced");
                    ui.end_row();
                }
            })
        });
    }
}

/// A controller's name in the tables: a NeuroHJR-T network's run (the learned reach-avoid time)
/// is `neurohjr-t`, not the controller's CLI name `neurohjr`.
fn run_label(app: &NeuroHjrApp, c: ControllerKind) -> &'static str {
    let reach = app
        .train_view()
        .weights
        .as_ref()
        .is_some_and(|w| w.config.kind == crate::pinn::ValueKind::Reach);
    if c == ControllerKind::NeuroHjr && reach {
        "neurohjr-t"
    } else {
        c.name()
    }
}

/// A table that scrolls sideways in a panel narrower than it.
fn sideways<R>(ui: &mut Ui, id: &str, add: impl FnOnce(&mut Ui) -> R) {
    egui::ScrollArea::horizontal().id_salt(id).show(ui, |ui| {
        add(ui);
    });
}

/// "yes" / "no", with a `*` (explained on hover) when the vehicle left the world.
fn reached_label(ui: &mut Ui, m: &Metrics) {
    let reached = if m.reached { "yes" } else { "no" };
    if m.left_world {
        ui.label(format!("{reached}*"))
            .on_hover_text("* the vehicle left the world at some step");
    } else {
        ui.label(reached);
    }
}

fn summary(ms: &[&Metrics]) -> (String, String, usize, usize, usize) {
    let ok: Vec<&&Metrics> = ms.iter().filter(|m| m.reached).collect();
    let t: Vec<f64> = ok.iter().map(|m| m.time_s).collect();
    let l: Vec<f64> = ok.iter().map(|m| m.path_length_m).collect();
    let f = |x: Option<(f64, f64)>| x.map_or("–".into(), |(m, s)| format!("{m:.1} ± {s:.1}"));
    (
        f(mean_std(&t)),
        f(mean_std(&l)),
        ok.len(),
        ms.iter().filter(|m| m.collided).count(),
        ms.iter().filter(|m| m.violated).count(),
    )
}

fn monte_carlo_section(app: &mut NeuroHjrApp, ui: &mut Ui) {
    ui.strong("Monte Carlo (this world)");
    ui.horizontal_wrapped(|ui| {
        ui.label("runs");
        ui.add(egui::DragValue::new(&mut app.runs_state_mut().mc_runs).range(1..=1000));
        if ui.button("Start").clicked() {
            app.start_monte_carlo();
        }
        if ui.button("Sensor 3/5/7 m").clicked() {
            app.sensor_sweep();
        }
    });
    if let Some(mc) = &app.runs_state().mc {
        let done = mc.results.len();
        ui.add(
            egui::ProgressBar::new(done as f32 / mc.runs.max(1) as f32)
                .text(format!("{done} / {} runs, {:.0} s", mc.runs, mc.seconds)),
        );
        let nn: Vec<&Metrics> = mc
            .results
            .iter()
            .filter_map(|r| r.neurohjr.as_ref())
            .collect();
        let hj: Vec<&Metrics> = mc.results.iter().map(|r| &r.hjr).collect();
        sideways(ui, "mc", |ui| {
            egui::Grid::new("mc").striped(true).show(ui, |ui| {
                for h in ["", "time s", "length m", "reached", "coll.", "viol."] {
                    ui.strong(h);
                }
                ui.end_row();
                for (name, ms) in [
                    (run_label(app, ControllerKind::NeuroHjr), &nn),
                    (ControllerKind::Hjr.name(), &hj),
                ] {
                    if ms.is_empty() {
                        continue;
                    }
                    let (t, l, ok, c, v) = summary(ms);
                    ui.label(name);
                    ui.label(t);
                    ui.label(l);
                    ui.label(format!("{ok}/{}", ms.len()));
                    ui.label(c.to_string());
                    ui.label(v.to_string());
                    ui.end_row();
                }
            })
        });
        let mean = |ms: &[&Metrics], f: fn(&Metrics) -> f64| {
            mean_std(
                &ms.iter()
                    .filter(|m| m.reached)
                    .map(|m| f(m))
                    .collect::<Vec<_>>(),
            )
        };
        if let (Some((tn, _)), Some((th, _))) = (mean(&nn, |m| m.time_s), mean(&hj, |m| m.time_s))
            && let (Some((ln, _)), Some((lh, _))) = (
                mean(&nn, |m| m.path_length_m),
                mean(&hj, |m| m.path_length_m),
            )
        {
            let pct = |a, b| {
                crate::report::reduction_pct(a, b).map_or("–".into(), |p| format!("{p:.1}"))
            };
            ui.label(format!(
                "Table I: time reduction {} %   Table II: efficiency {} %",
                pct(tn, th),
                pct(ln, lh)
            ));
        }
    }
    if !app.runs_state().sweep.is_empty() {
        sideways(ui, "sweep", |ui| {
            egui::Grid::new("sweep").striped(true).show(ui, |ui| {
                for h in ["ρ m", "method", "reached", "time s", "length m"] {
                    ui.strong(h);
                }
                ui.end_row();
                for row in &app.runs_state().sweep {
                    let m = &row.metrics;
                    ui.label(format!("{:.0}", row.radius));
                    ui.label(row.kind.name());
                    reached_label(ui, m);
                    ui.label(format!("{:.1}", m.time_s));
                    ui.label(format!("{:.1}", m.path_length_m));
                    ui.end_row();
                }
            })
        });
    }
}

fn json_section(app: &mut NeuroHjrApp, ui: &mut Ui) {
    egui::CollapsingHeader::new("Scenario JSON (import / export)")
        .default_open(false)
        .show(ui, |ui| {
            ui.label(
                RichText::new("Same schema as the CLI. Paste and apply, or drop a scenario or weights file on the window.")
                    .weak()
                    .small(),
            );
            ui.add(
                egui::TextEdit::multiline(app.json_text_mut())
                    .code_editor()
                    .desired_rows(8)
                    .desired_width(f32::INFINITY),
            );
            ui.horizontal_wrapped(|ui| {
                if ui.button("Apply").clicked() {
                    let text = app.json_text_mut().clone();
                    if text.len() > 1024 * 1024 {
                        app.refuse("refused: more than 1 MiB of text");
                    } else {
                        app.import_text(&text);
                    }
                }
                if ui.button("Revert").clicked() {
                    *app.json_text_mut() = app.settings().scenario.to_json();
                }
            });
        });
}
