//! Tests of `names`: each enum's names, as `name()`, `FromStr`, serde and clap spell them, are one.

use clap::ValueEnum;
use neurohjr::hjr::Method;
use neurohjr::names::UnknownName;
use neurohjr::pinn::{Engage, Preset, SwitchRule, ValueKind};
use neurohjr::report::{LatencyMode, McMethod};
use neurohjr::sim::{ControllerKind, Reason};
use serde::Serialize;
use serde::de::DeserializeOwned;
use std::fmt::Debug;
use std::str::FromStr;

/// Every value of `all` goes by `name` in `FromStr` and in serde, both ways; the names are
/// distinct; an unknown name is refused naming `what` and every known name.
fn one_name_each<T>(all: &[T], name: fn(T) -> &'static str, what: &str)
where
    T: Copy + PartialEq + Debug + Serialize + DeserializeOwned + FromStr<Err = UnknownName>,
{
    let mut seen = std::collections::BTreeSet::new();
    for &v in all {
        let n = name(v);
        assert!(seen.insert(n), "{n} twice");
        assert_eq!(n.parse::<T>(), Ok(v));
        assert_eq!(
            serde_json::to_value(v).unwrap(),
            serde_json::json!(n),
            "{v:?}"
        );
        assert_eq!(
            serde_json::from_value::<T>(serde_json::json!(n)).unwrap(),
            v
        );
    }
    let e = "no-such-name".parse::<T>().unwrap_err();
    assert_eq!(e.what, what);
    let known: Vec<&str> = all.iter().map(|&v| name(v)).collect();
    assert_eq!(
        e.to_string(),
        format!("unknown {what} `no-such-name` ({})", known.join("|"))
    );
}

/// The CLI's values (clap's `ValueEnum`) are the same names, every value listed.
fn clap_agrees<T: ValueEnum + Copy + PartialEq + Debug>(all: &[T], name: fn(T) -> &'static str) {
    assert_eq!(T::value_variants().len(), all.len());
    for &v in all {
        let pv = v.to_possible_value().unwrap();
        assert_eq!(pv.get_name(), name(v), "{v:?}");
        assert_eq!(T::from_str(name(v), false), Ok(v));
    }
}

#[test]
fn every_enum_has_one_name_per_value_everywhere() {
    one_name_each(&Preset::ALL, Preset::name, "preset");
    one_name_each(&SwitchRule::ALL, SwitchRule::name, "switch rule");
    one_name_each(&Engage::ALL, Engage::name, "engage rule");
    one_name_each(&Method::ALL, Method::name, "method");
    one_name_each(&ControllerKind::ALL, ControllerKind::name, "controller");
    one_name_each(&LatencyMode::ALL, LatencyMode::name, "latency");
    one_name_each(&McMethod::ALL, McMethod::name, "method");
    one_name_each(&Reason::ALL, Reason::name, "reason");
    one_name_each(&ValueKind::ALL, ValueKind::name, "value kind");
    clap_agrees(&Preset::ALL, Preset::name);
    clap_agrees(&SwitchRule::ALL, SwitchRule::name);
    clap_agrees(&Engage::ALL, Engage::name);
    clap_agrees(&Method::ALL, Method::name);
    clap_agrees(&ControllerKind::ALL, ControllerKind::name);
    clap_agrees(&LatencyMode::ALL, LatencyMode::name);
}
