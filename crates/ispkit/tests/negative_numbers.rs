//! Numeric options take negative numbers without `=` (issue 13, item 12).

#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a failure is the test failing

mod common;
use common::*;

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn sweep_values_may_start_with_a_negative_number() {
    let dir = tempfile::tempdir().unwrap();
    let base = std::fs::read_to_string(scenarios().join("cb1-pa.toml")).unwrap();
    let text = base
        .replace("duration = 12.0", "duration = 1.0")
        .replace("settle = 6.0", "settle = 0.5");
    let s = dir.path().join("short.toml");
    std::fs::write(&s, text).unwrap();
    for values in ["-90,0", "-90:0:2"] {
        let o = ispkit(&[
            "sweep",
            s.to_str().unwrap(),
            "--key",
            "carrier.yaw.phase_deg",
            "--values",
            values,
            "--experiments",
            "1",
            "--json",
        ]);
        assert!(o.status.success(), "--values {values}: {}", stderr(&o));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let firsts: Vec<f64> = v
            .as_array()
            .unwrap()
            .iter()
            .map(|p| p["values"][0].as_f64().unwrap())
            .collect();
        assert_eq!(firsts, [-90.0, 0.0], "--values {values}");
    }
}

#[test]
fn adaptive_law_initial_values_may_be_negative() {
    let log =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/data/mrac-log.csv");
    let with_space = ispkit(&[
        "replay",
        "adaptive-law",
        "--law",
        "rls",
        "--lambda",
        "0.95",
        "--b0",
        "-1",
        "--s0",
        "-0.5",
        log.to_str().unwrap(),
    ]);
    let with_equals = ispkit(&[
        "replay",
        "adaptive-law",
        "--law",
        "rls",
        "--lambda=0.95",
        "--b0=-1",
        "--s0=-0.5",
        log.to_str().unwrap(),
    ]);
    assert!(
        !stderr(&with_space).contains("unexpected argument"),
        "{}",
        stderr(&with_space)
    );
    assert!(with_space.status.success(), "{}", stderr(&with_space));
    assert_eq!(with_space.status.code(), with_equals.status.code());
    assert_eq!(with_space.stdout, with_equals.stdout);
    assert_eq!(stderr(&with_space), stderr(&with_equals));
}
