//! Standard output full or closed: an error message and exit 1 for a write
//! error, a quiet exit 141 for a closed pipe, never a panic (issue 13, item 7).

#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a failure is the test failing

mod common;
use common::*;
use std::ffi::OsStr;
use std::fmt::Debug;
use std::path::Path;
use std::process::Command;

/// The commands that write results to standard output, with what they need.
fn commands(dir: &Path) -> Vec<Vec<String>> {
    let scenario = write_file(dir, "short.toml", &shortened("cb1-pa", "0.5", "0.25"));
    let s = scenario.to_str().unwrap().to_owned();
    let out = dir.join("o");
    ispkit_ok(&["run", &s, "--experiments", "2", "--out", arg(&out)]);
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
    let mrac_log = mrac_log();
    let list: Vec<Vec<&str>> = vec![
        vec!["run", &s, "--experiments", "2"],
        vec!["run", &s, "--experiments", "1", "--json"],
        vec!["merge", out.to_str().unwrap()],
        sweep(
            &scenario,
            "carrier.yaw.amplitude",
            "1,2",
            &["--experiments", "1", "--json"],
        ),
        sweep(
            &scenario,
            "carrier.yaw.amplitude",
            "1,2",
            &["--experiments", "1"],
        ),
        identify("first-order-pm", "u", "w2", &[arg(&log)]),
        identify("first-order-pm", "u", "w2", &["--json", arg(&log)]),
        adaptive_law("pa", "0.99", "1", "0", &[arg(&mrac_log)]),
        vec!["scenario", "default"],
        vec!["scenario", "keys"],
        vec!["scenario", "schema"],
        vec!["scenario", "check", &s],
    ];
    list.into_iter()
        .map(|c| c.into_iter().map(str::to_owned).collect())
        .collect()
}

/// Runs `ispkit args` (from `dir`, if given) with its standard output on
/// `/dev/full`, and asserts that it said so and exited 1, without a panic.
fn assert_full_stdout_reported<S: AsRef<OsStr> + Debug>(args: &[S], dir: Option<&Path>) {
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .unwrap();
    let mut command = Command::new(env!("CARGO_BIN_EXE_ispkit"));
    if let Some(dir) = dir {
        command.current_dir(dir);
    }
    let o = command.args(args).stdout(full).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
    assert!(
        err.contains("error: writing to standard output: No space left on device"),
        "{args:?}: {err}"
    );
    assert!(!err.contains("panicked"), "{args:?}: {err}");
}

#[test]
fn a_full_standard_output_is_an_error_message_not_a_panic() {
    let dir = tempfile::tempdir().unwrap();
    for args in commands(dir.path()) {
        assert_full_stdout_reported(&args, None);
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
        assert_full_stdout_reported(&args, Some(dir.path()));
    }
}
