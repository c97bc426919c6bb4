//! The world view: heatmap, obstacles, start/goal, trajectories and vehicles; drag to edit.

use super::{Layer, NeuroHjrApp, heat, kind_color, log_line};
use crate::pinn::v_true;
use crate::scenario::{Point, Scenario, dist};
use crate::sim::{ControllerKind, Mode, RunEvent, RunRecord};
use egui::{Align2, Color32, FontId, Pos2, Rect, Sense, Shape, Stroke, Ui, Vec2, pos2};

/// What a click in the world does.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Tool {
    /// Drag start, goal and obstacles; click empty space to add an obstacle; drag empty space to
    /// pan.
    Move,
    /// Click to add an obstacle.
    Add,
    /// Click an obstacle to delete it.
    Erase,
}

/// What is being dragged.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Drag {
    Start,
    Goal,
    Obstacle(usize),
    Pan,
}

/// Zoom, pan, the tool and the drag in progress.
pub struct ViewState {
    /// Zoom factor over "world fits the view".
    pub zoom: f32,
    /// World point at the view's centre; `None`: the world's centre.
    pub center: Option<Point>,
    /// The tool.
    pub tool: Tool,
    drag: Option<Drag>,
    drag_from: Point,
    pub(crate) logged_rect: Option<Rect>,
    /// The whole view (world and colour bar) at the last frame.
    pub(crate) area: Option<Rect>,
}

impl Default for ViewState {
    fn default() -> Self {
        Self {
            zoom: 1.0,
            center: None,
            tool: Tool::Move,
            drag: None,
            drag_from: [0.0, 0.0],
            logged_rect: None,
            area: None,
        }
    }
}

impl ViewState {
    /// Whether something is being dragged (the world is not committed until release).
    pub fn dragging(&self) -> bool {
        self.drag.is_some()
    }
}

/// World ↔ screen mapping for one frame.
#[derive(Clone, Copy)]
struct Xf {
    c: Pos2,
    center: Point,
    scale: f32,
}

impl Xf {
    fn to_screen(self, p: Point) -> Pos2 {
        pos2(
            self.c.x + (p[0] - self.center[0]) as f32 * self.scale,
            self.c.y - (p[1] - self.center[1]) as f32 * self.scale,
        )
    }

    fn to_world(self, q: Pos2) -> Point {
        [
            self.center[0] + f64::from((q.x - self.c.x) / self.scale),
            self.center[1] - f64::from((q.y - self.c.y) / self.scale),
        ]
    }

    fn len(self, m: f64) -> f32 {
        m as f32 * self.scale
    }
}

fn mode_color(m: Mode) -> Color32 {
    match m {
        Mode::Straight => Color32::from_rgb(60, 110, 210),
        Mode::Neural => Color32::from_rgb(200, 40, 160),
        Mode::SafetyCheck => Color32::from_rgb(20, 170, 90),
        Mode::Hjr => Color32::from_rgb(235, 130, 0),
        Mode::Hold => Color32::from_rgb(220, 30, 30),
    }
}

fn hit(s: &Scenario, p: Point, pick: f64) -> Option<Drag> {
    if dist(p, s.start) <= pick.max(0.8) {
        return Some(Drag::Start);
    }
    if dist(p, s.goal) <= pick.max(s.goal_radius).max(0.8) {
        return Some(Drag::Goal);
    }
    s.obstacles
        .iter()
        .enumerate()
        .filter(|(_, o)| dist(**o, p) <= s.obstacle_radius.max(pick))
        .min_by(|a, b| dist(*a.1, p).total_cmp(&dist(*b.1, p)))
        .map(|(i, _)| Drag::Obstacle(i))
}

fn fmt_point(p: Point) -> String {
    format!("({:.2}, {:.2})", p[0], p[1])
}

/// Draws the world and handles its mouse interaction.
pub fn world_view(app: &mut NeuroHjrApp, ui: &mut Ui, ctx: &egui::Context) {
    let avail = ui.available_rect_before_wrap();
    app.view_state_mut().area = Some(avail);
    let bar_w = 70.0;
    let area = Rect::from_min_max(avail.min, pos2(avail.max.x - bar_w, avail.max.y));
    let resp = ui.allocate_rect(area, Sense::click_and_drag());
    let s = app.settings().scenario.clone();
    let [w, h] = s.world;
    let base = (area.width() / w as f32).min(area.height() / h as f32) * 0.96;
    let center = app.view_state().center.unwrap_or([w / 2.0, h / 2.0]);
    let xf = Xf {
        c: area.center(),
        center,
        scale: base * app.view_state().zoom,
    };
    let world_rect = Rect::from_two_pos(xf.to_screen([0.0, 0.0]), xf.to_screen([w, h]));
    app.set_shot_rect(area);
    if app.view_state().logged_rect != Some(world_rect) {
        app.view_state_mut().logged_rect = Some(world_rect);
        log_line(&format!(
            "view {:.1} {:.1} {:.1} {:.1} world {} {}",
            world_rect.left(),
            world_rect.top(),
            world_rect.right(),
            world_rect.bottom(),
            w,
            h
        ));
    }

    interact(app, ui, &resp, xf);

    let painter = ui.painter_at(area);
    painter.rect_filled(area, 0.0, Color32::from_gray(40));
    painter.rect_filled(world_rect, 0.0, Color32::from_gray(245));
    if let Some(tex) = app.heat_texture(ctx) {
        painter.image(
            tex,
            world_rect,
            Rect::from_min_max(pos2(0.0, 0.0), pos2(1.0, 1.0)),
            Color32::WHITE,
        );
    }
    // Re-read: the drag may have moved things this frame.
    let s = app.settings().scenario.clone();
    if app.overlays().0 {
        let stroke = Stroke::new(1.6, Color32::BLACK);
        for seg in &app.fields().contour {
            painter.line_segment([xf.to_screen(seg[0]), xf.to_screen(seg[1])], stroke);
        }
    }
    if app.overlays().1 && !app.fields().u_net.is_empty() {
        let [nx, ny] = app.fields().n;
        let step = (nx.max(ny) / 16).max(1);
        let g = crate::hjr::Grid::sized(s.world, [nx, ny]);
        let stroke = Stroke::new(1.0, Color32::from_rgb(20, 20, 20));
        for j in (step / 2..ny).step_by(step) {
            for i in (step / 2..nx).step_by(step) {
                let Some(&u) = app.fields().u_net.get(j * nx + i) else {
                    continue;
                };
                let p = g.node(i, j);
                let v = Vec2::new(u[0] as f32, -u[1] as f32) * xf.len(1.0);
                painter.arrow(xf.to_screen(p), v, stroke);
            }
        }
    }
    let rd = s.unsafe_radius();
    // What the vehicle knows at the playhead: obstacles its sensor has revealed are solid, the
    // others faded (NeuroHJR's run when there is one, else the first shown).
    let focus = app
        .runs
        .runs
        .iter()
        .find(|(k, _)| *k == ControllerKind::NeuroHjr)
        .or(app.runs_state().runs.first());
    let known = focus.map(|(_, r)| sensed_by(r, app.runs_state().playhead, s.obstacles.len()));
    for (k, o) in s.obstacles.iter().enumerate() {
        let c = xf.to_screen(*o);
        let seen = known
            .as_ref()
            .is_none_or(|kn| kn.get(k).copied().unwrap_or(true));
        let (fill, edge, body) = if seen {
            (
                Color32::from_rgba_unmultiplied(220, 60, 60, 40),
                Color32::from_rgb(200, 50, 50),
                Color32::from_gray(70),
            )
        } else {
            (
                Color32::from_rgba_unmultiplied(220, 60, 60, 12),
                Color32::from_rgba_unmultiplied(200, 50, 50, 90),
                Color32::from_rgba_unmultiplied(70, 70, 70, 70),
            )
        };
        painter.circle(c, xf.len(rd), fill, Stroke::new(1.0, edge));
        painter.circle_filled(c, xf.len(s.obstacle_radius), body);
        if app.view_state().drag == Some(Drag::Obstacle(k)) {
            painter.circle_stroke(c, xf.len(rd) + 2.0, Stroke::new(2.0, Color32::YELLOW));
        }
    }
    marker(
        &painter,
        xf.to_screen(s.goal),
        xf.len(s.goal_radius).max(4.0),
        [
            Color32::from_rgb(40, 170, 60),
            Color32::from_rgb(10, 90, 20),
        ],
        "goal",
    );
    marker(
        &painter,
        xf.to_screen(s.start),
        5.0,
        [
            Color32::from_rgb(40, 90, 220),
            Color32::from_rgb(10, 30, 120),
        ],
        "start",
    );

    // Trajectories, coloured by the active mode; vehicles at the playhead with their sensor.
    // Grid HJR first (wider), NeuroHJR on top where the two share a path.
    let playhead = app.runs_state().playhead;
    for (c, rec) in app.runs_state().runs.iter().rev() {
        for win in rec.trace.windows(2) {
            let (a, b) = (&win[0], &win[1]);
            if b.t > playhead + 1e-9 {
                break;
            }
            let width = if *c == ControllerKind::Hjr { 3.0 } else { 2.0 };
            painter.line_segment(
                [xf.to_screen(a.p), xf.to_screen(b.p)],
                Stroke::new(width, mode_color(b.mode)),
            );
            // A switch between the straight line and the network: a ringed dot.
            if *c == ControllerKind::NeuroHjr && switched(a.mode, b.mode) {
                painter.circle(
                    xf.to_screen(a.p),
                    4.0,
                    Color32::WHITE,
                    Stroke::new(2.0, mode_color(b.mode)),
                );
            }
        }
        // The grid HJR's replans: small squares where the plan was recomputed.
        for e in &rec.events {
            if let RunEvent::Replan { t, p } = e
                && *t <= playhead + 1e-9
            {
                let q = xf.to_screen(*p);
                painter.rect_stroke(
                    Rect::from_center_size(q, Vec2::splat(7.0)),
                    0.0,
                    Stroke::new(1.5, kind_color(*c)),
                    egui::StrokeKind::Middle,
                );
            }
        }
        let at = rec
            .trace
            .iter()
            .take_while(|t| t.t <= playhead + 1e-9)
            .last()
            .or(rec.trace.first());
        if let Some(st) = at {
            let p = xf.to_screen(st.p);
            painter.circle_stroke(
                p,
                xf.len(app.settings().sensor_range),
                Stroke::new(1.0, kind_color(*c).gamma_multiply(0.7)),
            );
            painter.circle(p, 5.0, kind_color(*c), Stroke::new(1.0, Color32::BLACK));
        }
    }

    colour_bar(
        app,
        ui,
        Rect::from_min_max(pos2(area.right(), avail.top()), avail.max),
    );
    legend(ui, area);
    hover(app, ui, &resp, xf);
}

/// Which obstacles the run's sensor had revealed by time `t`.
fn sensed_by(rec: &RunRecord, t: f64, n: usize) -> Vec<bool> {
    let mut seen = vec![false; n];
    for e in &rec.events {
        if let RunEvent::Sensed { t: at, obstacle } = e
            && *at <= t + 1e-9
            && let Some(s) = seen.get_mut(*obstacle)
        {
            *s = true;
        }
    }
    seen
}

/// Whether the step from mode `a` to mode `b` hands over between the straight line and the
/// network (either way).
fn switched(a: Mode, b: Mode) -> bool {
    let net = |m: Mode| matches!(m, Mode::Neural | Mode::SafetyCheck);
    (a == Mode::Straight && net(b)) || (net(a) && b == Mode::Straight)
}

/// A labelled disc (start, goal): `colors` are the fill and the outline/label colour.
fn marker(painter: &egui::Painter, c: Pos2, radius: f32, colors: [Color32; 2], label: &str) {
    painter.circle(c, radius, colors[0], Stroke::new(1.5, colors[1]));
    painter.text(
        c + Vec2::new(8.0, -8.0),
        Align2::LEFT_BOTTOM,
        label,
        FontId::proportional(12.0),
        colors[1],
    );
}

fn interact(app: &mut NeuroHjrApp, ui: &Ui, resp: &egui::Response, xf: Xf) {
    let pointer = resp.interact_pointer_pos().or(resp.hover_pos());
    let pick = f64::from(8.0 / xf.scale);
    // Zoom with the wheel, a pinch or ctrl + wheel (egui's zoom delta) around the pointer, or
    // around the fingers' centre.
    if resp.hovered() || resp.is_pointer_button_down_on() {
        let (scroll, pinch, fingers) = ui.input(|i| {
            (
                i.smooth_scroll_delta.y,
                i.zoom_delta(),
                i.multi_touch().map(|t| t.center_pos),
            )
        });
        let factor = (scroll * 0.002).exp() * pinch;
        if factor.is_finite()
            && factor > 0.0
            && (factor - 1.0).abs() > 1e-4
            && let Some(p) = fingers.or(pointer)
        {
            let before = xf.to_world(p);
            let z = (app.view_state().zoom * factor).clamp(0.5, 20.0);
            let scale = xf.scale / app.view_state().zoom * z;
            app.view_state_mut().zoom = z;
            // Keep the world point under the pointer fixed.
            app.view_state_mut().center = Some([
                before[0] - f64::from((p.x - xf.c.x) / scale),
                before[1] + f64::from((p.y - xf.c.y) / scale),
            ]);
        }
    }
    // Hit-test where the button went down, not where the pointer is when the drag is
    // recognised (at a few frames per second that can be metres away).
    if resp.drag_started_by(egui::PointerButton::Primary)
        && let Some(p) = ui
            .input(|i| i.pointer.press_origin())
            .or(resp.interact_pointer_pos())
    {
        let wp = xf.to_world(p);
        app.view_state_mut().drag = Some(if app.view_state().tool == Tool::Move {
            hit(&app.settings().scenario, wp, pick).unwrap_or(Drag::Pan)
        } else {
            Drag::Pan
        });
        app.view_state_mut().drag_from = match app.view_state().drag {
            Some(Drag::Start) => app.settings().scenario.start,
            Some(Drag::Goal) => app.settings().scenario.goal,
            Some(Drag::Obstacle(i)) => app.settings().scenario.obstacles[i],
            _ => wp,
        };
    }
    if resp.dragged_by(egui::PointerButton::Primary)
        && let (Some(d), Some(p)) = (app.view_state().drag, resp.interact_pointer_pos())
    {
        let wp = xf.to_world(p);
        if d == Drag::Pan {
            let delta = resp.drag_delta();
            let c = app.view_state().center.unwrap_or(xf.center);
            app.view_state_mut().center = Some([
                c[0] - f64::from(delta.x / xf.scale),
                c[1] + f64::from(delta.y / xf.scale),
            ]);
        } else {
            // Live preview: move only where the world stays valid.
            let mut s = app.settings().scenario.clone();
            match d {
                Drag::Start => s.start = wp,
                Drag::Goal => s.goal = wp,
                Drag::Obstacle(i) => {
                    if let Some(o) = s.obstacles.get_mut(i) {
                        *o = wp;
                    }
                }
                Drag::Pan => {}
            }
            if !s.contains(wp) {
                app.refuse("refused: the point would leave the world");
            } else {
                match s.validate() {
                    // Heavy fields follow on release (`world_changed`).
                    Ok(()) => app.settings_mut().scenario = s,
                    Err(e) => app.refuse(format!("refused: {e}")),
                }
            }
        }
    }
    if resp.drag_stopped() {
        let d = app.view_state_mut().drag.take();
        let s = &app.settings().scenario;
        let what = match d {
            Some(Drag::Start) if s.start != app.view_state().drag_from => {
                Some(format!("move start to {}", fmt_point(s.start)))
            }
            Some(Drag::Goal) if s.goal != app.view_state().drag_from => {
                Some(format!("move goal to {}", fmt_point(s.goal)))
            }
            Some(Drag::Obstacle(i)) => s
                .obstacles
                .get(i)
                .filter(|o| **o != app.view_state().drag_from)
                .map(|o| format!("move obstacle {i} to {}", fmt_point(*o))),
            _ => None,
        };
        if let Some(what) = what {
            app.world_changed(&what);
        }
    }
    if resp.clicked()
        && let Some(p) = resp.interact_pointer_pos()
    {
        let wp = xf.to_world(p);
        match app.view_state().tool {
            Tool::Move | Tool::Add => {
                if app.view_state().tool == Tool::Move
                    && hit(&app.settings().scenario, wp, pick).is_some()
                {
                    return;
                }
                if !app.settings().scenario.contains(wp) {
                    app.refuse("refused: obstacles must lie inside the world");
                    return;
                }
                let mut s = app.settings().scenario.clone();
                s.obstacles.push(wp);
                let n = s.obstacles.len() - 1;
                app.commit_scenario(s, &format!("add obstacle {n} at {}", fmt_point(wp)));
            }
            Tool::Erase => delete_at(app, wp, pick),
        }
    }
    if resp.secondary_clicked()
        && let Some(p) = resp.interact_pointer_pos()
    {
        delete_at(app, xf.to_world(p), pick);
    }
}

fn delete_at(app: &mut NeuroHjrApp, wp: Point, pick: f64) {
    if let Some(Drag::Obstacle(i)) = hit(&app.settings().scenario, wp, pick) {
        let mut s = app.settings().scenario.clone();
        s.obstacles.remove(i);
        app.commit_scenario(s, &format!("delete obstacle {i}"));
    }
}

fn colour_bar(app: &NeuroHjrApp, ui: &Ui, rect: Rect) {
    let painter = ui.painter_at(rect);
    if app.layer() == Layer::None || app.texture_layer() != Some(app.layer()) {
        return;
    }
    let bar = Rect::from_min_max(
        pos2(rect.left() + 8.0, rect.top() + 30.0),
        pos2(rect.left() + 24.0, rect.bottom() - 30.0),
    );
    let (lo, hi) = app.fields().range;
    let steps = 64;
    for k in 0..steps {
        let t0 = k as f32 / steps as f32;
        let t1 = (k + 1) as f32 / steps as f32;
        let v = hi - (hi - lo) * f64::from(t0 + t1) / 2.0;
        let r = Rect::from_min_max(
            pos2(bar.left(), bar.top() + bar.height() * t0),
            pos2(bar.right(), bar.top() + bar.height() * t1 + 0.5),
        );
        painter.rect_filled(r, 0.0, heat::color_of(app.layer(), v, (lo, hi)));
    }
    let font = FontId::proportional(10.0);
    let col = ui.visuals().text_color();
    for (t, v) in [(0.0, hi), (0.5, (lo + hi) / 2.0), (1.0, lo)] {
        painter.text(
            pos2(bar.right() + 3.0, bar.top() + bar.height() * t),
            Align2::LEFT_CENTER,
            format!("{v:.1}"),
            font.clone(),
            col,
        );
    }
    painter.text(
        pos2(rect.left() + 4.0, rect.top() + 14.0),
        Align2::LEFT_CENTER,
        match app.layer() {
            Layer::GridT | Layer::TNet => "T (s)",
            Layer::Error => "|ΔV| (m)",
            Layer::TError => "|ΔT| (s)",
            _ => "V (m)",
        },
        font,
        col,
    );
}

fn legend(ui: &Ui, area: Rect) {
    let painter = ui.painter_at(area);
    let font = FontId::proportional(11.0);
    // A dark backing, sized to the text once it is laid out, so that the legend reads where it
    // lies over the world's light heatmap (a view about as wide as it is tall).
    let backing = painter.add(Shape::Noop);
    let mut drawn = Rect::NOTHING;
    let mut y = area.top() + 6.0;
    for (m, name) in [
        (Mode::Straight, "straight line"),
        (Mode::Neural, "NeuroHJR control"),
        (Mode::SafetyCheck, "NeuroHJR replaced by the safety check"),
        (Mode::Hjr, "grid HJR control"),
    ] {
        let p = pos2(area.left() + 8.0, y + 5.0);
        painter.line_segment(
            [p, p + Vec2::new(16.0, 0.0)],
            Stroke::new(3.0, mode_color(m)),
        );
        drawn = drawn.union(painter.text(
            p + Vec2::new(20.0, 0.0),
            Align2::LEFT_CENTER,
            name,
            font.clone(),
            Color32::from_gray(230),
        ));
        drawn = drawn.union(Rect::from_center_size(p, Vec2::splat(10.0)));
        y += 14.0;
    }
    for (k, name) in [
        (0, "○ NeuroHJR switches to / from the network"),
        (1, "□ grid HJR replans"),
        (2, "faded: obstacle not sensed yet"),
    ] {
        let p = pos2(area.left() + 8.0, y + 5.0);
        match k {
            0 => {
                painter.circle(
                    p + Vec2::new(8.0, 0.0),
                    4.0,
                    Color32::WHITE,
                    Stroke::new(2.0, mode_color(Mode::Neural)),
                );
            }
            1 => {
                painter.rect_stroke(
                    Rect::from_center_size(p + Vec2::new(8.0, 0.0), Vec2::splat(7.0)),
                    0.0,
                    Stroke::new(1.5, kind_color(ControllerKind::Hjr)),
                    egui::StrokeKind::Middle,
                );
            }
            _ => {
                painter.circle_filled(
                    p + Vec2::new(8.0, 0.0),
                    5.0,
                    Color32::from_rgba_unmultiplied(70, 70, 70, 70),
                );
            }
        }
        let text = name.trim_start_matches(['○', '□', ' ']);
        drawn = drawn.union(painter.text(
            p + Vec2::new(20.0, 0.0),
            Align2::LEFT_CENTER,
            text,
            font.clone(),
            Color32::from_gray(230),
        ));
        y += 14.0;
    }
    painter.set(
        backing,
        Shape::rect_filled(drawn.expand(4.0), 3.0, Color32::from_black_alpha(150)),
    );
}

fn hover(app: &NeuroHjrApp, ui: &Ui, resp: &egui::Response, xf: Xf) {
    let Some(p) = resp.hover_pos() else {
        return;
    };
    if app.view_state().drag.is_some() {
        return;
    }
    let wp = xf.to_world(p);
    let s = &app.settings().scenario;
    if !s.contains(wp) {
        return;
    }
    let clip = super::train_config(app.settings()).sampling.value_clip;
    let vt = v_true(wp, s, clip);
    let mut tip = format!("x {:.2} m, y {:.2} m", wp[0], wp[1]);
    tip.push_str(&format!("\nV_true {vt:.3}"));
    if let Some(w) = &app.train_view().weights {
        let (u, v) = w.eval(wp);
        tip.push_str(&format!(
            "\nV_nn {v:.3}   |ΔV| {:.3}\nu_nn ({:.2}, {:.2})",
            (v - vt).abs(),
            u[0],
            u[1]
        ));
    }
    // Only a solve of the world as it is now (the T layer refreshes it; edits make it stale).
    if let Some((_, g)) = app
        .fields
        .grid_t
        .as_ref()
        .filter(|(v, _)| *v == app.scenario_version())
    {
        let t = g.interpolate(wp);
        if t.is_finite() {
            tip.push_str(&format!("\nT {t:.2} s"));
        } else {
            tip.push_str("\nT ∞ (unsafe)");
        }
    }
    let painter = ui.painter();
    let galley = painter.layout_no_wrap(
        tip,
        FontId::monospace(11.0),
        ui.visuals().strong_text_color(),
    );
    let pos = p + Vec2::new(14.0, 14.0);
    let r = Rect::from_min_size(pos, galley.size()).expand(4.0);
    painter.add(Shape::rect_filled(
        r,
        3.0,
        ui.visuals().extreme_bg_color.gamma_multiply(0.92),
    ));
    painter.galley(pos, galley, Color32::WHITE);
}
