//! Property tests over every text a user can hand the program: scenario JSON, the share payload
//! and weights JSON — random and mutated inputs, tiny and huge numbers in every field. Each must
//! give a typed error or a valid value, never a panic; a refused import leaves the app as it
//! was. `PROPTEST_CASES=20000 cargo test --release props` runs them longer.

use neurohjr::Scenario;
use neurohjr::pinn::{PinnWeights, Preset, TrainConfig, Trainer};
use neurohjr::share::{SharedState, parse_url};
use proptest::prelude::*;

/// Numbers of every kind a field might get: ordinary, tiny, huge, negative, zero, and JSON
/// spellings that are not finite numbers.
fn number() -> impl Strategy<Value = String> {
    prop_oneof![
        (-100.0f64..100.0).prop_map(|v| format!("{v}")),
        any::<f64>().prop_map(|v| if v.is_finite() {
            format!("{v:e}")
        } else {
            "1e999".into()
        }),
        Just("0".to_string()),
        Just("-0".to_string()),
        Just("1e-300".to_string()),
        Just("1e308".to_string()),
        Just("1e999".to_string()),
        Just("null".to_string()),
        Just("\"5\"".to_string()),
        Just("[]".to_string()),
    ]
}

/// A scenario object with every field drawn from [`number`].
fn scenario_text() -> impl Strategy<Value = String> {
    (
        proptest::collection::vec(number(), 9),
        proptest::collection::vec((number(), number()), 0..6),
    )
        .prop_map(|(n, obs)| {
            let obs: Vec<String> = obs.iter().map(|(a, b)| format!("[{a},{b}]")).collect();
            format!(
                r#"{{"world":[{},{}],"start":[{},{}],"goal":[{},{}],"goal_radius":{},"obstacle_radius":{},"safety_margin":{},"obstacles":[{}]}}"#,
                n[0],
                n[1],
                n[2],
                n[3],
                n[4],
                n[5],
                n[6],
                n[7],
                n[8],
                obs.join(",")
            )
        })
}

/// `text` with a few bytes replaced, inserted or removed.
fn mutated(text: String) -> impl Strategy<Value = String> {
    let len = text.len().max(1);
    proptest::collection::vec((0..len, any::<u8>(), 0u8..3), 1..6).prop_map(move |edits| {
        let mut b = text.clone().into_bytes();
        for (at, byte, kind) in edits {
            let at = at.min(b.len());
            match kind {
                0 if at < b.len() => b[at] = byte,
                1 => b.insert(at, byte),
                _ if at < b.len() => {
                    b.remove(at);
                }
                _ => {}
            }
        }
        String::from_utf8_lossy(&b).into_owned()
    })
}

fn check_scenario(text: &str) {
    match Scenario::from_json(text) {
        Ok(s) => {
            assert!(s.validate().is_ok());
            assert_eq!(Scenario::from_json(&s.to_json()).unwrap(), s);
        }
        Err(e) => assert!(!e.to_string().is_empty()),
    }
}

proptest! {
    #[test]
    fn scenario_fields_of_any_value(text in scenario_text()) {
        check_scenario(&text);
    }

    #[test]
    fn mutated_scenarios(text in mutated(Scenario::builtin("scenario-2").unwrap().to_json())) {
        check_scenario(&text);
    }

    #[test]
    fn arbitrary_text_as_a_scenario(text in "\\PC{0,200}") {
        check_scenario(&text);
    }

    #[test]
    fn share_payloads(payload in "[A-Za-z0-9_\\-=%!]{0,300}", flag in "[a-z=&]{0,20}") {
        let req = parse_url(&format!("?{flag}"), &format!("#s={payload}"));
        if let Some(Ok(st)) = req.state {
            prop_assert!(st.validate().is_ok());
        }
    }

    #[test]
    fn mutated_shared_states(text in mutated(serde_json::to_string(&SharedState::default()).unwrap())) {
        // Any JSON the payload may carry, encoded as a link would be.
        use base64_like::encode;
        let req = parse_url("", &format!("#s={}", encode(text.as_bytes())));
        match req.state {
            Some(Ok(st)) => prop_assert!(st.validate().is_ok()),
            Some(Err(e)) => prop_assert!(!e.to_string().is_empty()),
            None => {}
        }
    }

    #[test]
    fn mutated_weights(text in mutated(small_weights_json())) {
        match PinnWeights::from_json(&text) {
            Ok(w) => prop_assert!(w.validate().is_ok()),
            Err(e) => prop_assert!(!e.to_string().is_empty()),
        }
    }
}

/// A small network's weights JSON (16 wide, so that mutations hit its structure often).
fn small_weights_json() -> String {
    let s = Scenario::builtin("scenario-1").unwrap();
    let mut c = TrainConfig::preset(Preset::Interactive);
    c.model.hidden = 4;
    c.model.depth = 1;
    c.sampling.n_collocation = 10;
    c.sampling.n_boundary = 10;
    Trainer::new(&s, c, None)
        .unwrap()
        .weights()
        .unwrap()
        .to_json()
}

/// Base64url without padding, as links carry it (the test's own encoder, independent of the
/// one under test).
mod base64_like {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789-_";

    pub fn encode(b: &[u8]) -> String {
        let mut out = String::new();
        for c in b.chunks(3) {
            let n = (u32::from(c[0]) << 16)
                | (u32::from(*c.get(1).unwrap_or(&0)) << 8)
                | u32::from(*c.get(2).unwrap_or(&0));
            for k in 0..=c.len() {
                out.push(A[(n >> (18 - 6 * k) & 63) as usize] as char);
            }
        }
        out
    }
}

#[cfg(feature = "app")]
mod app_state {
    use super::*;
    use neurohjr::app::NeuroHjrApp;

    proptest! {
        #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]
        #[test]
        fn a_refused_import_leaves_the_app_unchanged(
            text in prop_oneof![
                mutated(Scenario::builtin("scenario-3").unwrap().to_json()),
                scenario_text(),
                mutated(small_weights_json()),
            ]
        ) {
            let mut app = NeuroHjrApp::with_state(String::new(), String::new(), None, None);
            let before = app.state().clone();
            let weights_before = app.weights().cloned();
            let applied = app.import_json(&text);
            if applied {
                // Weights when the text is valid weights (a weights file is also a valid, empty
                // scenario: the app takes it as weights), else the scenario it holds.
                match PinnWeights::from_json(&text) {
                    Ok(w) => prop_assert_eq!(app.weights(), Some(&w)),
                    Err(_) => prop_assert_eq!(&app.state().scenario, &Scenario::from_json(&text).unwrap()),
                }
            } else {
                prop_assert_eq!(app.state(), &before);
                prop_assert_eq!(app.weights().cloned(), weights_before);
                prop_assert!(app.message().is_some_and(|(_, error)| error));
            }
        }
    }
}
