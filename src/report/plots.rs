//! PNG figures like the paper's: trajectories of both methods, the sensor-radius comparison, and
//! V heatmaps (network and target) with their zero level sets. Native only.

use crate::pinn::{NeuroHjrController, NeuroHjrSettings, PinnWeights};
use crate::scenario::{Point, Scenario};
use crate::sim::{HjrController, HjrControllerSettings, Mode, RolloutConfig, TraceStep, rollout};
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// Registers the embedded font once (plotters draws no text without one).
pub(crate) fn font() -> Result<(), String> {
    static ONCE: std::sync::OnceLock<Result<(), String>> = std::sync::OnceLock::new();
    ONCE.get_or_init(|| {
        plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            epaint_default_fonts::UBUNTU_LIGHT,
        )
        .map_err(|_| "cannot load the embedded font".to_string())
    })
    .clone()
}

fn circle(c: Point, r: f64) -> Vec<(f64, f64)> {
    (0..=64)
        .map(|k| {
            let a = k as f64 / 64.0 * std::f64::consts::TAU;
            (c[0] + r * a.cos(), c[1] + r * a.sin())
        })
        .collect()
}

type Chart<'a, 'b> = ChartContext<
    'a,
    BitMapBackend<'b>,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

fn world<'a, 'b>(
    area: &'a DrawingArea<BitMapBackend<'b>, plotters::coord::Shift>,
    s: &Scenario,
    title: &str,
) -> Result<Chart<'a, 'b>, String> {
    let e = |e: DrawingAreaErrorKind<_>| e.to_string();
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(30)
        .y_label_area_size(36)
        .build_cartesian_2d(0.0..s.world[0], 0.0..s.world[1])
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc("x (m)")
        .y_desc("y (m)")
        .light_line_style(WHITE)
        .draw()
        .map_err(e)?;
    Ok(chart)
}

fn obstacles(chart: &mut Chart<'_, '_>, s: &Scenario) -> Result<(), String> {
    let e = |e: DrawingAreaErrorKind<_>| e.to_string();
    for o in &s.obstacles {
        chart
            .draw_series(std::iter::once(Polygon::new(
                circle(*o, s.unsafe_radius()),
                RGBColor(255, 200, 200).filled(),
            )))
            .map_err(e)?;
        chart
            .draw_series(std::iter::once(Polygon::new(
                circle(*o, s.obstacle_radius),
                RGBColor(90, 90, 90).filled(),
            )))
            .map_err(e)?;
    }
    chart
        .draw_series(std::iter::once(Polygon::new(
            circle(s.goal, s.goal_radius.max(0.4)),
            GREEN.filled(),
        )))
        .map_err(e)?;
    chart
        .draw_series(std::iter::once(Polygon::new(
            circle(s.start, 0.4),
            BLUE.filled(),
        )))
        .map_err(e)?;
    Ok(())
}

fn path(
    chart: &mut Chart<'_, '_>,
    trace: &[TraceStep],
    color: RGBColor,
    label: &str,
    mark_network: bool,
) -> Result<(), String> {
    let e = |e: DrawingAreaErrorKind<_>| e.to_string();
    chart
        .draw_series(LineSeries::new(
            trace.iter().map(|t| (t.p[0], t.p[1])),
            color.stroke_width(2),
        ))
        .map_err(e)?
        .label(label.to_string())
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2)));
    // Steps under the network's control, marked (NeuroHJR switches; NeuroHJR-T is the network
    // throughout and is not marked).
    chart
        .draw_series(
            trace
                .iter()
                .filter(|t| mark_network && t.mode == Mode::Neural)
                .step_by(3)
                .map(|t| Circle::new((t.p[0], t.p[1]), 2, RGBColor(200, 0, 160).filled())),
        )
        .map_err(e)?;
    // Steps where the safety check replaced the network's command, marked apart.
    chart
        .draw_series(
            trace
                .iter()
                .filter(|t| t.mode == Mode::SafetyCheck)
                .map(|t| Circle::new((t.p[0], t.p[1]), 3, RGBColor(20, 170, 90).filled())),
        )
        .map_err(e)?;
    Ok(())
}

fn legend<'a, 'b: 'a>(chart: &mut Chart<'a, 'b>) -> Result<(), String> {
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", 16))
        .draw()
        .map_err(|e| e.to_string())
}

fn neuro(w: &PinnWeights) -> NeuroHjrController {
    NeuroHjrController::new(w.clone(), NeuroHjrSettings::default(), Default::default())
}

/// Writes `trajectories_<name>.png` (NeuroHJR, the grid HJR and, where the scenario has a
/// NeuroHJR-T network, its route alone), `sensor_radius.png` (on the ablation
/// scenario) and `value_<name>.png`; returns the files written.
pub fn write_all(
    dir: &Path,
    nets: &[super::ScenarioNetworks],
    ablation: &str,
    radii: &[f64],
    clip: f64,
) -> Result<Vec<PathBuf>, String> {
    font()?;
    let mut files = Vec::new();
    let e = |e: DrawingAreaErrorKind<_>| e.to_string();
    for n in nets {
        let (name, s, w) = (&n.name, &n.scenario, &n.neurohjr);
        let file = dir.join(format!("trajectories_{name}.png"));
        {
            let area = BitMapBackend::new(&file, (720, 720)).into_drawing_area();
            area.fill(&WHITE).map_err(e)?;
            let title = if n.reach.is_some() {
                format!("{name}: NeuroHJR, conventional HJR, NeuroHJR-T")
            } else {
                format!("{name}: NeuroHJR vs conventional HJR")
            };
            let mut chart = world(&area, s, &title)?;
            obstacles(&mut chart, s)?;
            let cfg = RolloutConfig::default();
            let nn = rollout(s, s.start, None, &mut neuro(w), &cfg);
            let mut hjr = HjrController::new(HjrControllerSettings::default(), Default::default());
            let hj = rollout(s, s.start, None, &mut hjr, &cfg);
            path(
                &mut chart,
                &hj.trace,
                RGBColor(230, 120, 0),
                "conventional HJR",
                true,
            )?;
            if let Some(wt) = &n.reach {
                // NeuroHJR-T alone, built as every network controller is.
                let mut c = crate::pinn::network_controller(
                    wt,
                    NeuroHjrSettings {
                        safety_check: false,
                        ..Default::default()
                    },
                    crate::pinn::Engage::Start,
                    Default::default(),
                );
                let t = rollout(s, s.start, None, c.as_mut(), &cfg);
                path(
                    &mut chart,
                    &t.trace,
                    RGBColor(0, 150, 150),
                    "NeuroHJR-T alone",
                    false,
                )?;
            }
            path(
                &mut chart,
                &nn.trace,
                RGBColor(20, 80, 220),
                "NeuroHJR (dots: network; green: safety check)",
                true,
            )?;
            legend(&mut chart)?;
            area.present().map_err(e)?;
        }
        files.push(file);
        let file = dir.join(format!("value_{name}.png"));
        {
            let area = BitMapBackend::new(&file, (1300, 660)).into_drawing_area();
            area.fill(&WHITE).map_err(e)?;
            let halves = area.split_evenly((1, 2));
            for (k, half) in halves.iter().enumerate() {
                let title = if k == 0 { "V network" } else { "V true" };
                let mut chart = world(half, s, &format!("{name}: {title} (red < 0, blue > 0)"))?;
                let n = 90;
                let h = [s.world[0] / n as f64, s.world[1] / n as f64];
                let mut cells = Vec::with_capacity(n * n);
                for j in 0..n {
                    for i in 0..n {
                        let p = [(i as f64 + 0.5) * h[0], (j as f64 + 0.5) * h[1]];
                        let v = if k == 0 {
                            w.eval(p).1
                        } else {
                            crate::pinn::v_true(p, s, clip)
                        };
                        cells.push((i, j, v));
                    }
                }
                chart
                    .draw_series(cells.iter().map(|&(i, j, v)| {
                        let t = (v / 5.0).clamp(-1.0, 1.0);
                        let c = if t < 0.0 {
                            RGBColor(255, (255.0 * (1.0 + t)) as u8, (255.0 * (1.0 + t)) as u8)
                        } else {
                            RGBColor((255.0 * (1.0 - t)) as u8, (255.0 * (1.0 - t)) as u8, 255)
                        };
                        let (x0, y0) = (i as f64 * h[0], j as f64 * h[1]);
                        Rectangle::new([(x0, y0), (x0 + h[0], y0 + h[1])], c.filled())
                    }))
                    .map_err(e)?;
                // The zero level set, by the same marching squares as the app's contour.
                let grid = crate::hjr::Grid::new(s.world, n + 1);
                let values = (0..grid.ny)
                    .flat_map(|j| (0..grid.nx).map(move |i| (i, j)))
                    .map(|(i, j)| {
                        let p = grid.node(i, j);
                        if k == 0 {
                            w.eval(p).1
                        } else {
                            crate::pinn::v_true(p, s, clip)
                        }
                    })
                    .collect();
                let zero = crate::hjr::ValueGrid {
                    grid,
                    values,
                    work: 0,
                }
                .contour(0.0);
                chart
                    .draw_series(zero.into_iter().map(|[a, b]| {
                        PathElement::new(vec![(a[0], a[1]), (b[0], b[1])], BLACK.stroke_width(2))
                    }))
                    .map_err(e)?;
            }
            area.present().map_err(e)?;
        }
        files.push(file);
    }
    if let Some(n) = nets.iter().find(|n| n.name == ablation) {
        let (s, w) = (&n.scenario, &n.neurohjr);
        let file = dir.join("sensor_radius.png");
        {
            let area = BitMapBackend::new(&file, (720, 720)).into_drawing_area();
            area.fill(&WHITE).map_err(e)?;
            let mut chart = world(
                &area,
                s,
                &format!("{ablation}: NeuroHJR by sensor radius and switching rule"),
            )?;
            obstacles(&mut chart, s)?;
            let colors = [
                RGBColor(220, 40, 40),
                RGBColor(20, 80, 220),
                RGBColor(20, 150, 60),
            ];
            // `verge` does not depend on ρ where every disc in the way is sensed before the
            // switch; `sense` starts the avoidance when the sensor sees the disc.
            for rule in crate::pinn::SwitchRule::ALL {
                for (rho, c) in radii.iter().zip(colors.iter().cycle()) {
                    let cfg = RolloutConfig {
                        sensor_range: *rho,
                        ..Default::default()
                    };
                    let mut ctrl = neuro(w);
                    ctrl.settings.switch = rule;
                    let rec = rollout(s, s.start, None, &mut ctrl, &cfg);
                    // `verge` in a pale shade of the same colour (blended with white).
                    let pale = |v: u8| 255 - ((255 - u16::from(v)) * 2 / 5) as u8;
                    let c = match rule {
                        crate::pinn::SwitchRule::Verge => RGBColor(pale(c.0), pale(c.1), pale(c.2)),
                        crate::pinn::SwitchRule::Sense => *c,
                    };
                    path(
                        &mut chart,
                        &rec.trace,
                        c,
                        &format!("{}, ρ = {rho} m", rule.name()),
                        true,
                    )?;
                }
            }
            legend(&mut chart)?;
            area.present().map_err(e)?;
        }
        files.push(file);
    }
    Ok(files)
}
