//! Standard output full or closed: an error message and exit 1 for a write
//! error, a quiet exit 141 for a closed pipe, never a panic (issue 13, item 7).

#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a failure is the test failing

mod common;
use common::*;
use std::path::Path;
use std::process::Command;

/// The commands that write results to standard output, with what they need.
fn commands(dir: &Path) -> Vec<Vec<String>> {
    let base = std::fs::read_to_string(scenarios().join("cb1-pa.toml")).unwrap();
    let scenario = dir.join("short.toml");
    std::fs::write(
        &scenario,
        base.replace("duration = 12.0", "duration = 0.5")
            .replace("settle = 6.0", "settle = 0.25"),
    )
    .unwrap();
    let s = scenario.to_str().unwrap().to_owned();
    let out = dir.join("o");
    let o = ispkit(&[
        "run",
        &s,
        "--experiments",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let log = dir.join("first-order.csv");
    let mut text = String::from("u,w2\n");
    let mut w = 0.0;
    for k in 0..400 {
        let k = f64::from(k);
        let u = (0.1 * k).sin() + 0.3 * (0.37 * k).sin();
        text += &format!("{u},{w}\n");
        w = 0.9 * w + 0.5 * u;
    }
    std::fs::write(&log, text).unwrap();
    let mrac_log = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/data/mrac-log.csv");
    let list: Vec<Vec<&str>> = vec![
        vec!["run", &s, "--experiments", "2"],
        vec!["run", &s, "--experiments", "1", "--json"],
        vec!["merge", out.to_str().unwrap()],
        vec![
            "sweep",
            &s,
            "--key",
            "carrier.yaw.amplitude",
            "--values",
            "1,2",
            "--experiments",
            "1",
            "--json",
        ],
        vec![
            "sweep",
            &s,
            "--key",
            "carrier.yaw.amplitude",
            "--values",
            "1,2",
            "--experiments",
            "1",
        ],
        vec![
            "identify",
            "--model",
            "first-order-pm",
            "--input",
            "u",
            "--output",
            "w2",
            log.to_str().unwrap(),
        ],
        vec![
            "identify",
            "--model",
            "first-order-pm",
            "--input",
            "u",
            "--output",
            "w2",
            "--json",
            log.to_str().unwrap(),
        ],
        vec![
            "replay",
            "adaptive-law",
            "--law",
            "pa",
            "--lambda",
            "0.99",
            "--b0",
            "1",
            "--s0",
            "0",
            mrac_log.to_str().unwrap(),
        ],
        vec!["scenario", "default"],
        vec!["scenario", "keys"],
        vec!["scenario", "schema"],
        vec!["scenario", "check", &s],
    ];
    list.into_iter()
        .map(|c| c.into_iter().map(str::to_owned).collect())
        .collect()
}

#[test]
fn a_full_standard_output_is_an_error_message_not_a_panic() {
    let dir = tempfile::tempdir().unwrap();
    for args in commands(dir.path()) {
        let full = std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap();
        let o = Command::new(env!("CARGO_BIN_EXE_ispkit"))
            .args(&args)
            .stdout(full)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
        assert!(
            err.contains("error: writing to standard output: No space left on device"),
            "{args:?}: {err}"
        );
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
}

#[test]
fn a_closed_pipe_ends_quietly_with_141() {
    let dir = tempfile::tempdir().unwrap();
    for args in commands(dir.path()) {
        // The reader is gone before anything is written, as `head` is once
        // it has its lines (closed first, so that no output fits in the
        // pipe's buffer before it closes).
        let (reader, writer) = std::io::pipe().unwrap();
        drop(reader);
        let o = Command::new(env!("CARGO_BIN_EXE_ispkit"))
            .args(&args)
            .stdout(writer)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(141), "{args:?}: {err}");
        assert!(err.is_empty(), "{args:?}: {err}");
    }
}

#[test]
fn the_paper_commands_report_a_full_standard_output_too() {
    // reproduce and calibrate print long tables through the same writer.
    let dir = tempfile::tempdir().unwrap();
    let platform = scenarios().join("paper-platform.toml");
    let out = dir.path().join("r");
    let runs: [Vec<&str>; 2] = [
        vec!["reproduce", "--quick", "--out", out.to_str().unwrap()],
        vec![
            "calibrate",
            platform.to_str().unwrap(),
            "--max-evaluations",
            "1",
        ],
    ];
    for args in runs {
        let full = std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap();
        let o = Command::new(env!("CARGO_BIN_EXE_ispkit"))
            .args(&args)
            .current_dir(dir.path())
            .stdout(full)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
        assert!(
            err.contains("error: writing to standard output: No space left on device"),
            "{args:?}: {err}"
        );
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
}
