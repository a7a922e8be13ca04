//! The sensors' `part_class` and `source` are documentation: a scenario
//! simulates bit for bit the same with and without them.

#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a failure is the test failing

use std::path::Path;

use ispkit_sim::experiment::{Experiment, SimResult};
use ispkit_sim::scenario::Scenario;

fn shipped(file: &str) -> (Scenario, std::path::PathBuf) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let mut s = Scenario::read(&dir.join(file)).unwrap();
    // Long enough for the converters, the estimators and the gyro filter to
    // settle and for the environment draw to act.
    s.timing.duration = 0.4;
    s.metric.settle = 0.1;
    (s, dir)
}

/// The scenario with every sensor's documentation removed.
fn undocumented(s: &Scenario) -> Scenario {
    let mut bare = s.clone();
    let sn = &mut bare.sensors;
    sn.gyro.part_class = None;
    sn.gyro.source = None;
    for r in [
        &mut sn.iag_resolver,
        &mut sn.oag_resolver,
        &mut sn.ieg_resolver,
        &mut sn.oeg_resolver,
    ] {
        r.part_class = None;
        r.source = None;
    }
    bare
}

fn assert_bit_identical(a: &SimResult, b: &SimResult) {
    assert_eq!(a.isolation_percent.to_bits(), b.isolation_percent.to_bits());
    assert_eq!(a.rms_percent.to_bits(), b.rms_percent.to_bits());
    let (ta, tb) = (
        a.signals.as_ref().unwrap().table(),
        b.signals.as_ref().unwrap().table(),
    );
    assert_eq!(ta.names(), tb.names());
    for name in ta.names() {
        let (x, y) = (ta.column(name).unwrap(), tb.column(name).unwrap());
        assert_eq!(x.len(), y.len(), "{name}");
        assert!(!x.is_empty(), "{name}");
        for (k, (u, v)) in x.iter().zip(y).enumerate() {
            assert_eq!(u.to_bits(), v.to_bits(), "{name}[{k}]: {u} vs {v}");
        }
    }
}

#[test]
fn documentation_changes_nothing_in_the_simulation() {
    for file in ["paper-platform.toml"] {
        let (documented, dir) = shipped(file);
        // The shipped sensors are documented (what this test guards).
        let sn = &documented.sensors;
        for (name, class, source) in [
            ("gyro", &sn.gyro.part_class, &sn.gyro.source),
            (
                "iag_resolver",
                &sn.iag_resolver.part_class,
                &sn.iag_resolver.source,
            ),
            (
                "oeg_resolver",
                &sn.oeg_resolver.part_class,
                &sn.oeg_resolver.source,
            ),
        ] {
            assert!(class.is_some() && source.is_some(), "{file}: {name}");
        }
        let bare = undocumented(&documented);
        assert_ne!(bare, documented);
        let (with, without) = (
            Experiment::new(&documented, &dir).unwrap(),
            Experiment::new(&bare, &dir).unwrap(),
        );
        // Two experiments: two seeds and environment draws.
        for index in [0, 3] {
            let (a, b) = (with.run(index, true), without.run(index, true));
            assert!(a.isolation_percent.is_finite(), "{file}");
            assert_bit_identical(&a, &b);
        }
    }
}

#[test]
fn invalid_documentation_is_refused_by_the_experiment() {
    let (mut s, dir) = shipped("paper-platform.toml");
    s.sensors.ieg_resolver.part_class = Some(" ".into());
    let e = Experiment::new(&s, &dir).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("`sensors.ieg_resolver.part_class`: must not be empty"),
        "{e}"
    );
    let (mut s, dir) = shipped("paper-platform.toml");
    s.sensors.gyro.source = Some("x".repeat(1001));
    let e = Experiment::new(&s, &dir).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("`sensors.gyro.source`: 1001 characters"),
        "{e}"
    );
}
