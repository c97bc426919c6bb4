//! The app's state handling without a window: links, storage and their refusals.

use neurohjr::app::NeuroHjrApp;
use neurohjr::share::SharedState;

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
}

impl Harness {
    fn new(app: NeuroHjrApp) -> Self {
        let ctx = egui::Context::default();
        neurohjr::app::install_fonts(&ctx);
        let mut h = Self { ctx, app, t: 0.0 };
        h.frame(vec![]);
        h.frame(vec![]);
        h
    }

    fn frame(&mut self, events: Vec<egui::Event>) {
        self.t += 1.0 / 30.0;
        let input = egui::RawInput {
            screen_rect: Some(egui::Rect::from_min_size(
                egui::Pos2::ZERO,
                egui::vec2(1400.0, 860.0),
            )),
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

#[test]
fn the_training_budget_holds_on_average_and_never_bursts() {
    use neurohjr::app::TrainBudget;
    // Steps of 24 ms (a browser step here) under budgets below, near and above one step.
    for (budget, step) in [(10.0, 24.0), (30.0, 24.0), (100.0, 24.0), (5.0, 15.0)] {
        let mut b = TrainBudget::default();
        let frames = 1000;
        let (mut steps, mut most) = (0usize, 0usize);
        for _ in 0..frames {
            b.begin_frame(budget);
            let mut here = 0;
            while b.may_step() {
                b.spent(step);
                here += 1;
            }
            steps += here;
            most = most.max(here);
        }
        let per_frame = steps as f64 * step / frames as f64;
        assert!(
            (per_frame - budget).abs() <= step / frames as f64 * 2.0 + 1e-9,
            "budget {budget}, step {step}: {per_frame} ms a frame"
        );
        // Never more than the budget allows plus the one step that may overrun it.
        assert!(most <= (budget / step).floor() as usize + 1, "{most}");
    }
}
