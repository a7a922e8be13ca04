//! A simulation whose plant state becomes NaN or infinite ends there, is
//! named with its time and state, and the run exits with code 3.

#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a failure is the test failing

mod common;
use common::*;
use std::path::{Path, PathBuf};

/// The paper platform with `key = value` in place of its value, in `dir`
/// (beside a copy of the compensator model it names).
fn platform_with(dir: &Path, key: &str, value: &str) -> PathBuf {
    let base = std::fs::read_to_string(scenarios().join("paper-platform.toml")).unwrap();
    let mut replaced = 0;
    let text: Vec<String> = base
        .lines()
        .map(|line| {
            if line.starts_with(&format!("{key} =")) {
                replaced += 1;
                format!("{key} = {value}")
            } else {
                line.to_owned()
            }
        })
        .collect();
    assert_eq!(replaced, 1, "{key} in paper-platform.toml");
    copy_platform_model(dir);
    write_file(dir, "diverging.toml", &text.join("\n"))
}

#[test]
fn a_diverged_run_exits_3_naming_the_experiment_and_the_time() {
    let dir = tempfile::tempdir().unwrap();
    for (key, value) in [("inertia", "1e-8"), ("cable_stiffness", "1e12")] {
        let s = platform_with(dir.path(), key, value);
        let o = ispkit(&["run", s.to_str().unwrap(), "--experiments", "2"]);
        let stdout = String::from_utf8_lossy(&o.stdout);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(3), "{key}: {stderr}");
        assert!(!stdout.contains("still carrier"), "{key}: {stdout}");
        assert!(stdout.contains("2 of 2 experiment(s) diverged"), "{stdout}");
        for index in [0, 1] {
            let line = stderr
                .lines()
                .find(|l| l.contains(&format!("experiment {index} (seed ")))
                .unwrap_or_else(|| panic!("{key}: experiment {index} not named: {stderr}"));
            assert!(line.contains("diverged at t = 0."), "{line}");
            assert!(line.contains(" s: ") && line.contains("NaN"), "{line}");
        }
    }
}

#[test]
fn the_summary_of_a_diverged_run_records_when_and_reads_back() {
    let dir = tempfile::tempdir().unwrap();
    let s = platform_with(dir.path(), "inertia", "1e-8");
    let out = dir.path().join("out");
    ispkit_fails(&campaign(&s, "1", &out, &[]), 3);
    let v = read_json(&out.join("summary.json"));
    let e = &v["experiments"][0];
    let t = e["diverged_at_s"].as_f64().unwrap();
    assert!(t > 0.0 && t < 0.1, "{t}");
    assert!(
        e["diverged_state"].as_str().unwrap().contains("= NaN"),
        "{e}"
    );
    // The recording stops where the state did: no row after it.
    let csv = std::fs::read_to_string(out.join("experiment-0000.csv")).unwrap();
    let last_t: f64 = csv
        .lines()
        .last()
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!(last_t < t, "{last_t} {t}");
    // ispkit reads its own summary back.
    let m = json_of(&ispkit(&["merge", arg(&out)]));
    assert_eq!(m["experiments"][0]["diverged_at_s"].as_f64(), Some(t));
}

#[test]
fn a_finite_run_exits_0_with_the_summary_of_earlier_releases() {
    let s = scenarios().join("cb1-pa.toml");
    let v = json_of(&ispkit(&["run", arg(&s), "--experiments", "2", "--json"]));
    for e in v["experiments"].as_array().unwrap() {
        assert!(e.get("diverged_at_s").is_none(), "{e}");
        assert!(e.get("diverged_state").is_none(), "{e}");
    }
}

#[test]
fn a_sweep_through_a_diverging_value_writes_its_points_and_exits_3() {
    let dir = tempfile::tempdir().unwrap();
    let s = scenarios().join("paper-platform.toml");
    let out = dir.path().join("sweep");
    let stderr = ispkit_fails(
        &sweep(
            &s,
            "plant.inertia",
            "1e-8,0.029",
            &["--experiments", "1", "--out", arg(&out)],
        ),
        3,
    );
    let line = stderr
        .lines()
        .find(|l| l.contains("at plant.inertia = 0.00000001: experiment 0 (seed "))
        .unwrap_or_else(|| panic!("the diverged point not named: {stderr}"));
    assert!(line.contains("diverged at t = 0."), "{line}");
    assert!(!stderr.contains("plant.inertia = 0.029"), "{stderr}");
    // Both points are written: the finite one with its number.
    let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    assert_eq!(csv.lines().count(), 3, "{csv}");
    assert!(csv.lines().nth(2).unwrap().starts_with("0.029,2"), "{csv}");
}
