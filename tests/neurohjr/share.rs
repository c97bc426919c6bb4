//! Shared state in a URL: round trips, the size limit and hostile payloads.

use neurohjr::share::{
    MAX_PAYLOAD, ShareError, SharedState, base64url_decode, base64url_encode, parse_url,
};

#[test]
fn base64url_round_trips_every_length_and_byte() {
    for n in 0..70 {
        let bytes: Vec<u8> = (0..n).map(|k| (k * 37 + 11) as u8).collect();
        let text = base64url_encode(&bytes);
        assert!(
            text.bytes()
                .all(|c| c.is_ascii_alphanumeric() || c == b'-' || c == b'_')
        );
        assert_eq!(base64url_decode(&text).unwrap(), bytes, "length {n}");
    }
    // RFC 4648 test vectors (padding dropped).
    for (plain, enc) in [
        ("f", "Zg"),
        ("fo", "Zm8"),
        ("foo", "Zm9v"),
        ("foobar", "Zm9vYmFy"),
    ] {
        assert_eq!(base64url_encode(plain.as_bytes()), enc);
        assert_eq!(
            base64url_decode(&format!("{enc}==")).unwrap(),
            plain.as_bytes()
        );
    }
    assert!(base64url_decode("Zm9v!").is_err());
    assert!(base64url_decode("Z").is_err());
}

#[test]
fn shared_state_round_trips() {
    let mut s = SharedState::default();
    s.scenario.obstacles.push([7.25, 30.5]);
    s.seed = 99;
    s.sensor_range = 7.0;
    s.preset = neurohjr::pinn::Preset::Paper;
    let back = SharedState::decode(&s.encode()).unwrap();
    assert_eq!(back, s);
    // Missing fields take the defaults.
    let minimal = base64url_encode(br#"{"scenario":{"obstacles":[[20,20]]}}"#);
    let m = SharedState::decode(&minimal).unwrap();
    assert_eq!(m.scenario.obstacles, vec![[20.0, 20.0]]);
    assert_eq!(m.sensor_range, 5.0);
}

#[test]
fn hostile_payloads_are_refused_with_a_reason() {
    let enc = |j: &str| base64url_encode(j.as_bytes());
    type Expect = fn(&ShareError) -> bool;
    let cases: Vec<(String, Expect)> = vec![
        ("a".repeat(MAX_PAYLOAD + 1), |e| {
            matches!(e, ShareError::TooLong(_))
        }),
        ("%00%00!!".into(), |e| matches!(e, ShareError::Base64(_))),
        (enc("not json"), |e| matches!(e, ShareError::Json(_))),
        (base64url_encode(&[0xff, 0xfe, 0x00]), |e| {
            matches!(e, ShareError::Json(_))
        }),
        (enc(r#"{"scenario":{"obstacles":[[99,1]]}}"#), |e| {
            matches!(e, ShareError::Scenario(_))
        }),
        (enc(r#"{"scenario":{"obstacles":[[1.5,1.5]]}}"#), |e| {
            matches!(e, ShareError::Scenario(_))
        }),
        (enc(r#"{"sensor_range":1e308}"#), |e| {
            matches!(
                e,
                ShareError::Setting {
                    field: "sensor_range",
                    ..
                }
            )
        }),
        (enc(r#"{"lr":-1}"#), |e| {
            matches!(e, ShareError::Setting { field: "lr", .. })
        }),
        (
            enc(r#"{"preset":"<script>"}"#),
            |e| matches!(e, ShareError::Json(m) if m.contains("`preset`")),
        ),
        (enc(r#"{"epochs":0}"#), |e| {
            matches!(
                e,
                ShareError::Setting {
                    field: "epochs",
                    ..
                }
            )
        }),
        (enc(r#"{"n_collocation":1000000000}"#), |e| {
            matches!(e, ShareError::Setting { .. })
        }),
        (enc(r#"{"version":2}"#), |e| {
            matches!(
                e,
                ShareError::Setting {
                    field: "version",
                    ..
                }
            )
        }),
    ];
    for (payload, expected) in cases {
        let e = SharedState::decode(&payload).unwrap_err();
        assert!(expected(&e), "{payload:.40}: unexpected error {e}");
        assert!(!e.to_string().is_empty());
    }
}

#[test]
fn url_parameters_combine_query_and_fragment() {
    let s = SharedState::default().encode();
    let r = parse_url("?autotrain=1", &format!("#s={s}"));
    assert!(r.autotrain);
    assert_eq!(r.state, Some(Ok(SharedState::default())));
    let r = parse_url(&format!("?x=2&s={s}&autotrain=true"), "");
    assert!(r.autotrain);
    assert!(matches!(r.state, Some(Ok(_))));
    let r = parse_url("?autotrain=0", "#other=1");
    assert!(!r.autotrain);
    assert_eq!(r.state, None);
    let r = parse_url("", "#s=@@@");
    assert!(matches!(r.state, Some(Err(ShareError::Base64(_)))));
    assert!(!r.selftest_panic);
    assert!(parse_url("?selftest=panic", "").selftest_panic);
    assert!(!parse_url("?selftest=1", "").selftest_panic);
}

#[test]
fn missing_training_settings_take_the_preset_defaults() {
    use neurohjr::pinn::{Preset, TrainConfig};
    let decode = |json: &str| SharedState::decode(&base64url_encode(json.as_bytes()));
    // An empty state is the default; a state naming only a preset trains with that preset.
    assert_eq!(decode("{}").unwrap(), SharedState::default());
    for p in Preset::ALL {
        let st = decode(&format!(r#"{{"preset":"{}"}}"#, p.name())).unwrap();
        let c = TrainConfig::preset(p);
        assert_eq!(st.preset, p);
        assert_eq!(
            (st.epochs, st.lr, st.n_collocation, st.n_boundary),
            (
                c.epochs,
                c.lr,
                c.sampling.n_collocation,
                c.sampling.n_boundary
            ),
            "{}",
            p.name()
        );
        assert_eq!(st, SharedState::for_preset(p));
    }
    let reach = SharedState::for_preset(Preset::Reach);
    assert_ne!(reach.epochs, SharedState::default().epochs);
    // Switching a state's preset takes the preset's training settings and keeps the rest.
    let mut st = decode(r#"{"seed":5,"sensor_range":7,"epochs":99}"#).unwrap();
    st.set_preset(Preset::Reach);
    assert_eq!((st.epochs, st.lr), (reach.epochs, reach.lr));
    assert_eq!(
        (st.seed, st.sensor_range, st.preset),
        (5, 7.0, Preset::Reach)
    );
    // Settings that are given win over the preset's.
    let st = decode(r#"{"preset":"reach","epochs":2000,"n_boundary":1000}"#).unwrap();
    assert_eq!((st.epochs, st.n_boundary), (2000, 1000));
    assert_eq!((st.lr, st.n_collocation), (reach.lr, reach.n_collocation));
    // A bad value still names its field.
    let err = decode(r#"{"preset":"reach","epochs":-1}"#).unwrap_err();
    assert!(err.to_string().contains("epochs"), "{err}");
}
