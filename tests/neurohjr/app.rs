//! The app's state handling without a window: links, storage and their refusals.

use neurohjr::app::{BackendKind, NARROW_WIDTH, NeuroHjrApp, Side};
use neurohjr::share::SharedState;
use neurohjr::sim::ControllerKind;

#[test]
fn a_link_sets_the_world_and_a_bad_link_falls_back_to_the_default() {
    let mut shared = SharedState::default();
    shared.scenario.obstacles = vec![[20.0, 20.0], [30.0, 31.0]];
    shared.seed = 5;
    let app = NeuroHjrApp::with_state(String::new(), format!("#s={}", shared.encode()), None, None);
    assert_eq!(app.state(), &shared);

    // A hostile link: the default scenario, not the stored one, and no panic.
    let stored = SharedState {
        seed: 77,
        ..SharedState::default()
    };
    let app = NeuroHjrApp::with_state(
        String::new(),
        "#s=%3Cscript%3E".into(),
        Some(stored.clone()),
        None,
    );
    assert_eq!(app.state(), &SharedState::default());

    // No link: what storage held.
    let app = NeuroHjrApp::with_state(String::new(), String::new(), Some(stored.clone()), None);
    assert_eq!(app.state(), &stored);
}

#[test]
fn the_retrain_budget_follows_the_preset_of_the_state() {
    // A NeuroHJR-T state retrains 1000 steps after each edit, the paper's kind 300.
    let idle = NeuroHjrApp::with_state(String::new(), String::new(), None, None);
    assert_eq!(idle.retrain_steps(), 300);
    let shared = SharedState {
        preset: neurohjr::pinn::Preset::Reach,
        ..SharedState::default()
    };
    let app = NeuroHjrApp::with_state(String::new(), format!("#s={}", shared.encode()), None, None);
    assert_eq!(app.state().preset, neurohjr::pinn::Preset::Reach);
    assert_eq!(app.retrain_steps(), 1000);
}

#[test]
fn autotrain_in_the_query_starts_training_with_a_shared_state() {
    let shared = SharedState {
        epochs: 3,
        ..SharedState::default()
    };
    let app = NeuroHjrApp::with_state(
        "?autotrain=1".into(),
        format!("#s={}", shared.encode()),
        None,
        None,
    );
    assert!(app.is_training());
    assert_eq!(app.state().epochs, 3);
    let idle = NeuroHjrApp::with_state(String::new(), String::new(), None, None);
    assert!(!idle.is_training());
}

/// Runs frames of the app headless (no window): egui input in, textures dropped.
struct Harness {
    ctx: egui::Context,
    app: NeuroHjrApp,
    t: f64,
    /// The window, points.
    size: egui::Vec2,
}

impl Harness {
    fn new(app: NeuroHjrApp) -> Self {
        Self::sized(app, 1400.0, 860.0)
    }

    /// A window `w` × `h` points.
    fn sized(app: NeuroHjrApp, w: f32, h: f32) -> Self {
        let ctx = egui::Context::default();
        neurohjr::app::install_fonts(&ctx);
        let mut h = Self {
            ctx,
            app,
            t: 0.0,
            size: egui::vec2(w, h),
        };
        h.frame(vec![]);
        h.frame(vec![]);
        h
    }

    fn frame(&mut self, events: Vec<egui::Event>) {
        self.t += 1.0 / 30.0;
        let input = egui::RawInput {
            screen_rect: Some(egui::Rect::from_min_size(egui::Pos2::ZERO, self.size)),
            time: Some(self.t),
            events,
            ..Default::default()
        };
        let app = &mut self.app;
        let ctx = self.ctx.clone();
        let mut out = self.ctx.run_ui(input, |ui| {
            app.tick(&ctx);
            app.show(ui);
        });
        out.textures_delta.clear();
    }

    fn screen(&self, p: [f64; 2]) -> egui::Pos2 {
        let r = self.app.world_rect().expect("world drawn");
        let w = self.app.state().scenario.world;
        egui::pos2(
            r.left() + (p[0] / w[0]) as f32 * r.width(),
            r.bottom() - (p[1] / w[1]) as f32 * r.height(),
        )
    }

    fn button(&mut self, pos: egui::Pos2, pressed: bool, button: egui::PointerButton) {
        self.frame(vec![egui::Event::PointerButton {
            pos,
            button,
            pressed,
            modifiers: egui::Modifiers::NONE,
        }]);
    }
}

fn two_obstacles() -> NeuroHjrApp {
    let mut shared = SharedState::default();
    shared.scenario.obstacles = vec![[20.0, 20.0], [30.0, 31.0]];
    NeuroHjrApp::with_state(String::new(), format!("#s={}", shared.encode()), None, None)
}

#[test]
fn dragging_an_obstacle_moves_it_and_an_invalid_drag_is_refused() {
    let mut h = Harness::new(two_obstacles());
    // Press on obstacle 0, move 4 m right in several events within one frame (a slow browser
    // batches them), release.
    let from = h.screen([20.0, 20.0]);
    let to = h.screen([24.0, 20.0]);
    h.frame(vec![egui::Event::PointerMoved(from)]);
    h.button(from, true, egui::PointerButton::Primary);
    let moves = (1..=8)
        .map(|k| egui::Event::PointerMoved(from + (to - from) * (k as f32 / 8.0)))
        .collect();
    h.frame(moves);
    h.frame(vec![]);
    h.button(to, false, egui::PointerButton::Primary);
    h.frame(vec![]);
    let o = h.app.state().scenario.obstacles[0];
    assert!(
        (o[0] - 24.0).abs() < 0.3 && (o[1] - 20.0).abs() < 0.3,
        "{o:?}"
    );
    assert_eq!(h.app.state().scenario.obstacles[1], [30.0, 31.0]);

    // Dragging obstacle 1 onto the goal is refused: it stops where the world was last valid.
    let goal = h.app.state().scenario.goal;
    let from = h.screen([30.0, 31.0]);
    h.frame(vec![egui::Event::PointerMoved(from)]);
    h.button(from, true, egui::PointerButton::Primary);
    h.frame(vec![egui::Event::PointerMoved(h.screen([31.0, 31.0]))]);
    h.frame(vec![egui::Event::PointerMoved(h.screen(goal))]);
    h.button(h.screen(goal), false, egui::PointerButton::Primary);
    h.frame(vec![]);
    let o = h.app.state().scenario.obstacles[1];
    assert!(h.app.state().scenario.validate().is_ok());
    assert!(
        ((o[0] - goal[0]).powi(2) + (o[1] - goal[1]).powi(2)).sqrt() > 3.0,
        "obstacle reached the goal: {o:?}"
    );
}

#[test]
fn clicking_adds_and_right_clicking_deletes_an_obstacle() {
    let mut h = Harness::new(two_obstacles());
    let p = h.screen([10.0, 35.0]);
    h.frame(vec![egui::Event::PointerMoved(p)]);
    h.button(p, true, egui::PointerButton::Primary);
    h.button(p, false, egui::PointerButton::Primary);
    h.frame(vec![]);
    let obs = &h.app.state().scenario.obstacles;
    assert_eq!(obs.len(), 3);
    assert!((obs[2][0] - 10.0).abs() < 0.1 && (obs[2][1] - 35.0).abs() < 0.1);
    let q = h.screen([20.0, 20.0]);
    h.frame(vec![egui::Event::PointerMoved(q)]);
    h.button(q, true, egui::PointerButton::Secondary);
    h.button(q, false, egui::PointerButton::Secondary);
    h.frame(vec![]);
    assert_eq!(h.app.state().scenario.obstacles.len(), 2);
    assert!(!h.app.state().scenario.obstacles.contains(&[20.0, 20.0]));
}

/// A link to a small, fast training setup on the two-obstacle world.
fn small_training(epochs: usize) -> NeuroHjrApp {
    let mut scenario = SharedState::default().scenario;
    scenario.obstacles = vec![[20.0, 20.0], [30.0, 31.0]];
    small_training_on(scenario, epochs)
}

/// A short training of `scenario` (300 + 200 points, 15 retrain steps), started by the link.
fn small_training_on(scenario: neurohjr::Scenario, epochs: usize) -> NeuroHjrApp {
    let mut shared = SharedState {
        scenario,
        ..SharedState::default()
    };
    shared.epochs = epochs;
    shared.n_collocation = 300;
    shared.n_boundary = 200;
    let mut app = NeuroHjrApp::with_state(
        "?autotrain=1".into(),
        format!("#s={}", shared.encode()),
        None,
        None,
    );
    app.set_retrain_steps(15);
    app
}

/// Runs frames until `done` holds (at most `frames`).
fn frames_until(h: &mut Harness, frames: usize, done: impl Fn(&NeuroHjrApp) -> bool) -> bool {
    for _ in 0..frames {
        if done(&h.app) {
            return true;
        }
        h.frame(vec![]);
    }
    done(&h.app)
}

#[test]
fn an_edit_retrains_from_the_weights_and_the_route_follows() {
    let mut h = Harness::new(small_training(20));
    assert!(frames_until(&mut h, 2000, |a| !a.is_training() && a.epoch() == 20));
    assert!(h.app.weights().is_some());
    // The live NeuroHJR run on the trained weights.
    assert!(frames_until(&mut h, 500, |a| a
        .runs()
        .iter()
        .any(|(k, _)| *k == ControllerKind::NeuroHjr)));

    // Drag obstacle 0 by 4 m: training resumes by itself for the retrain budget, and the
    // routes come back for the edited world. Screen positions are taken afresh for every
    // event: a status line appearing or expiring moves the world view between frames.
    h.frame(vec![]);
    h.frame(vec![egui::Event::PointerMoved(h.screen([20.0, 20.0]))]);
    h.button(h.screen([20.0, 20.0]), true, egui::PointerButton::Primary);
    h.frame(vec![egui::Event::PointerMoved(h.screen([24.0, 20.0]))]);
    h.button(h.screen([24.0, 20.0]), false, egui::PointerButton::Primary);
    // The release frame committed the edit: the old world's runs are gone at once.
    assert!(h.app.runs().is_empty(), "the old world's runs are gone");
    h.frame(vec![]);
    assert!((h.app.state().scenario.obstacles[0][0] - 24.0).abs() < 0.3);
    assert!(frames_until(&mut h, 2000, |a| !a.is_training() && a.epoch() == 35));
    assert!(frames_until(&mut h, 500, |a| {
        let kinds: Vec<_> = a.runs().iter().map(|(k, _)| *k).collect();
        kinds.contains(&ControllerKind::NeuroHjr) && kinds.contains(&ControllerKind::Hjr)
    }));

    // With live retraining off, an edit trains nothing.
    h.app.set_live_retrain(false);
    h.frame(vec![egui::Event::PointerMoved(h.screen([30.0, 31.0]))]);
    h.button(h.screen([30.0, 31.0]), true, egui::PointerButton::Primary);
    h.frame(vec![egui::Event::PointerMoved(h.screen([30.0, 27.0]))]);
    h.button(h.screen([30.0, 27.0]), false, egui::PointerButton::Primary);
    for _ in 0..20 {
        h.frame(vec![]);
    }
    assert!(!h.app.is_training());
    assert_eq!(h.app.epoch(), 35);

    // Reset forgets the network: no weights, no NeuroHJR route, no V_nn heatmap.
    h.app.reset_training();
    h.frame(vec![]);
    assert!(h.app.weights().is_none());
    assert!(!h.app.has_network_field());
    assert!(
        !h.app
            .runs()
            .iter()
            .any(|(k, _)| *k == ControllerKind::NeuroHjr)
    );
    assert!(frames_until(&mut h, 500, |a| a.epoch() == 0));
}

#[test]
fn the_sensor_range_reruns_the_routes() {
    let mut h = Harness::new(two_obstacles());
    let first_sensed = |a: &NeuroHjrApp| {
        a.runs()
            .iter()
            .find_map(|(k, r)| (*k == ControllerKind::Hjr).then(|| crate::sim::first_sensed(r)))
    };
    h.app.set_sensor_range(3.0);
    assert!(frames_until(&mut h, 500, |a| first_sensed(a)
        .flatten()
        .is_some()));
    let near = first_sensed(&h.app).flatten().unwrap();
    h.app.set_sensor_range(7.0);
    assert!(frames_until(&mut h, 500, |a| first_sensed(a)
        .flatten()
        .is_some_and(|t| t != near)));
    let far = first_sensed(&h.app).flatten().unwrap();
    assert!(far < near, "a longer range senses earlier: {far} vs {near}");
}

#[test]
fn a_worker_panic_is_shown_and_a_restart_recovers() {
    // The real (thread) backend, as the native app runs it.
    let mut shared = SharedState::default();
    shared.scenario.obstacles = vec![[20.0, 20.0]];
    let app = NeuroHjrApp::with_backend(
        String::new(),
        format!("#s={}", shared.encode()),
        None,
        None,
        BackendKind::Real,
        None,
    );
    let mut h = Harness::new(app);
    h.app.send_to_worker(neurohjr::worker::ToWorker::Panic);
    let t0 = std::time::Instant::now();
    while h.app.worker_stopped().is_none() && t0.elapsed().as_secs() < 20 {
        h.frame(vec![]);
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let why = h
        .app
        .worker_stopped()
        .expect("the UI knows the worker stopped");
    assert!(why.contains("deliberate panic"), "{why}");
    let (text, error) = h.app.message().expect("a message");
    assert!(error && text.contains("Restart worker"), "{text}");
    // The UI still works: an edit is taken while the worker is down.
    let p = h.screen([10.0, 35.0]);
    h.frame(vec![egui::Event::PointerMoved(p)]);
    h.button(p, true, egui::PointerButton::Primary);
    h.button(p, false, egui::PointerButton::Primary);
    h.frame(vec![]);
    assert_eq!(h.app.state().scenario.obstacles.len(), 2);
    // Restart: the new worker gets the current world and answers with its runs.
    h.app.restart_worker();
    let t0 = std::time::Instant::now();
    while h.app.runs().is_empty() && t0.elapsed().as_secs() < 30 {
        h.frame(vec![]);
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    assert!(h.app.worker_stopped().is_none());
    assert!(!h.app.runs().is_empty());
}

#[test]
fn a_selftest_link_cannot_crash_an_ordinary_build() {
    // `?selftest=panic` panics only in a build made with NEUROHJR_SELFTEST (the browser test's);
    // the test suite is built without it, so the link is ignored and frames run.
    const {
        assert!(
            !neurohjr::app::SELFTEST_BUILD,
            "build the tests without NEUROHJR_SELFTEST"
        )
    };
    let app = NeuroHjrApp::with_state("?selftest=panic".into(), String::new(), None, None);
    let mut h = Harness::new(app);
    for _ in 0..3 {
        h.frame(Vec::new());
    }
    assert_eq!(h.app.state(), &SharedState::default());
}

/// The world view's side on screen (points) after the routes of the start came in.
fn world_side(h: &mut Harness) -> f32 {
    assert!(frames_until(h, 500, |a| a
        .runs()
        .iter()
        .any(|(k, _)| *k == ControllerKind::Hjr)));
    h.frame(vec![]);
    let r = h.app.world_rect().expect("world drawn");
    assert!(
        r.left() >= 0.0 && r.right() <= h.size.x && r.top() >= 0.0 && r.bottom() <= h.size.y,
        "the whole world is on screen: {r:?} in {:?}",
        h.size
    );
    r.width()
}

/// Every shown side panel lies inside the window, and the world view (with its colour bar)
/// beside it, not under it.
fn assert_panels_beside_the_view(h: &Harness) {
    let window = egui::Rect::from_min_size(egui::Pos2::ZERO, h.size).expand(0.5);
    let view = h.app.view_area().expect("view drawn");
    assert!(window.contains_rect(view), "view {view:?} in {window:?}");
    for side in [Side::Left, Side::Right] {
        let shown = h.app.panels().shown(side);
        let r = h.app.panels().rect(side);
        assert_eq!(shown, r.is_some(), "{side:?}: shown {shown}, drawn {r:?}");
        if let Some(r) = r {
            assert!(window.contains_rect(r), "{side:?} {r:?} in {window:?}");
            let overlap = r.intersect(view);
            assert!(
                overlap.width() <= 1.0 || overlap.height() <= 0.0,
                "{side:?} {r:?} under the view {view:?}"
            );
        }
    }
}

#[test]
fn the_world_view_keeps_its_share_of_a_small_window_and_the_panels_give_way() {
    // Wide windows, a small laptop's included: both panels, and the world at least 30 % of the
    // width (or 80 % of the height where that is less), the metrics table no wider than its panel.
    for (w, h) in [
        (1024.0, 700.0),
        (1280.0, 800.0),
        (1366.0, 768.0),
        (1920.0, 1080.0),
    ] {
        let mut hs = Harness::sized(two_obstacles(), w, h);
        let side = world_side(&mut hs);
        let p = hs.app.panels();
        assert!(p.shown(Side::Left) && p.shown(Side::Right) && !p.is_narrow());
        let want = (0.3 * w).min(0.8 * h);
        assert!(side >= want, "{w} × {h}: world {side} < {want}");
        assert_panels_beside_the_view(&hs);
    }
    // Narrow windows (a phone, 800 × 600): the panels start hidden and the world takes most of
    // the smaller side.
    for (w, h) in [(390.0, 844.0), (800.0, 600.0)] {
        let mut hs = Harness::sized(two_obstacles(), w, h);
        let side = world_side(&mut hs);
        let p = hs.app.panels();
        assert!(p.is_narrow() && !p.shown(Side::Left) && !p.shown(Side::Right));
        let want = 0.6 * f32::min(w, h);
        assert!(side >= want, "{w} × {h}: world {side} < {want}");
        // One panel at a time: showing the runs hides the settings.
        hs.app.panels_mut().set(Side::Left, true);
        hs.frame(vec![]);
        hs.app.panels_mut().set(Side::Right, true);
        assert!(!hs.app.panels().shown(Side::Left) && hs.app.panels().shown(Side::Right));
        // The open panel lies beside the view, inside the window.
        for _ in 0..30 {
            hs.frame(vec![]);
        }
        assert_panels_beside_the_view(&hs);
        hs.app.panels_mut().set(Side::Left, true);
        for _ in 0..30 {
            hs.frame(vec![]);
        }
        assert_panels_beside_the_view(&hs);
    }
}

#[test]
fn a_window_resized_across_the_narrow_width_gets_that_layouts_panels() {
    let mut p = neurohjr::app::Panels::default();
    assert!(!p.fit(1300.0), "a wide first frame is no news");
    assert!(p.shown(Side::Left) && p.shown(Side::Right));
    // The user's choice stays while the layout does.
    p.set(Side::Right, false);
    p.fit(1200.0);
    assert!(p.shown(Side::Left) && !p.shown(Side::Right));
    // Across the threshold: the narrow layout's defaults, then one panel at a time.
    assert!(
        p.fit(NARROW_WIDTH - 1.0),
        "the change to narrow is reported"
    );
    assert!(!p.fit(NARROW_WIDTH - 2.0), "once");
    assert!(p.is_narrow() && !p.shown(Side::Left) && !p.shown(Side::Right));
    p.set(Side::Left, true);
    p.set(Side::Right, true);
    assert!(!p.shown(Side::Left) && p.shown(Side::Right));
    p.fit(NARROW_WIDTH);
    assert!(!p.is_narrow() && p.shown(Side::Left) && p.shown(Side::Right));
    // A hostile width is a narrow window, and a panel's limit stays finite and positive.
    p.fit(f32::NAN);
    assert!(p.is_narrow());
    for w in [
        f32::NAN,
        -5.0,
        0.0,
        390.0,
        899.0,
        900.0,
        4000.0,
        f32::INFINITY,
    ] {
        let m = neurohjr::app::Panels::max_size(w);
        assert!(m.is_finite() && m > 0.0, "{w}: {m}");
    }
    assert!(neurohjr::app::Panels::max_size(1000.0) <= 0.3 * 1000.0);
}

#[test]
fn a_pinch_zooms_the_world_around_the_fingers_and_a_hostile_factor_is_ignored() {
    let mut h = Harness::new(two_obstacles());
    let at = [30.0, 31.0];
    let p = h.screen(at);
    h.frame(vec![egui::Event::PointerMoved(p)]);
    let before = h.app.world_rect().expect("world drawn").width();
    // A pinch (or ctrl + wheel) arrives as egui's zoom event.
    h.frame(vec![egui::Event::Zoom(2.0)]);
    h.frame(vec![]);
    let after = h.app.world_rect().expect("world drawn").width();
    assert!(
        (after / before - 2.0).abs() < 1e-3,
        "zoomed ×{}",
        after / before
    );
    // The world point under the pointer stays under it.
    let q = h.screen(at);
    assert!((q - p).length() < 1.0, "{p:?} moved to {q:?}");
    // NaN, infinite or vanishing factors leave the view as it was.
    for z in [f32::NAN, f32::INFINITY, 0.0, -3.0] {
        h.frame(vec![egui::Event::Zoom(z)]);
        h.frame(vec![]);
        let r = h.app.world_rect().expect("world drawn");
        assert!((r.width() - after).abs() < 1e-3, "{z}: {r:?}");
    }
}

#[test]
fn an_elongated_world_gets_its_layers_on_square_cells() {
    // The worker's T layer comes on the solver's grid (181 × 61 nodes for 90 m × 30 m), and the
    // app takes it: a square n × n layer was all it accepted before. The network's field, after
    // a short training, is 128² nodes' worth of square cells (221 × 74) where it was 128 × 128
    // cells of 0.70 m × 0.24 m.
    let scenario = neurohjr::Scenario {
        world: [90.0, 30.0],
        start: [2.0, 15.0],
        goal: [85.0, 15.0],
        obstacles: vec![[40.0, 15.0]],
        ..neurohjr::Scenario::default()
    };
    let mut app = small_training_on(scenario, 5);
    assert_eq!(app.state().scenario.world, [90.0, 30.0]);
    app.set_layer(neurohjr::app::Layer::GridT);
    let mut h = Harness::new(app);
    assert!(
        frames_until(&mut h, 2000, |a| a.grid_t_nodes().is_some()),
        "no T layer"
    );
    assert_eq!(h.app.grid_t_nodes(), Some([181, 61]));
    assert!(frames_until(&mut h, 2000, |a| !a.is_training()
        && a.epoch() == 5
        && a.network_field_nodes().is_some()));
    let g = neurohjr::hjr::Grid::with_budget([90.0, 30.0], neurohjr::worker::FIELD_IDLE);
    assert_eq!(h.app.network_field_nodes(), Some([g.nx, g.ny]));
    assert!(
        g.nx > 2 * g.ny && (g.hx - g.hy).abs() < 0.02 * g.hx,
        "{g:?}"
    );
}
