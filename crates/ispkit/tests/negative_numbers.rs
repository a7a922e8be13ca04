//! Numeric options take negative numbers without `=` (issue 13, item 12).

#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a failure is the test failing

mod common;
use common::*;

#[test]
fn sweep_values_may_start_with_a_negative_number() {
    let dir = tempfile::tempdir().unwrap();
    let s = write_file(dir.path(), "short.toml", &shortened("cb1-pa", "1.0", "0.5"));
    for values in ["-90,0", "-90:0:2"] {
        let o = ispkit(&sweep(
            &s,
            "carrier.yaw.phase_deg",
            values,
            &["--experiments", "1", "--json"],
        ));
        assert!(o.status.success(), "--values {values}: {}", stderr_of(&o));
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
    let log = mrac_log();
    let with_space = ispkit(&adaptive_law("rls", "0.95", "-1", "-0.5", &[arg(&log)]));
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
        !stderr_of(&with_space).contains("unexpected argument"),
        "{}",
        stderr_of(&with_space)
    );
    assert_ok(&with_space);
    assert_eq!(with_space.status.code(), with_equals.status.code());
    assert_eq!(with_space.stdout, with_equals.stdout);
    assert_eq!(stderr_of(&with_space), stderr_of(&with_equals));
}
