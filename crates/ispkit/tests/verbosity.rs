//! `-v` says what is being done, `--quiet` silences all but results and
//! errors, on every command; both are global flags.

#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a failure is the test failing

mod common;
use common::*;
use std::process::Output;

/// The standard error of a run that succeeded.
fn stderr(o: &Output) -> String {
    assert_ok(o);
    stderr_of(o)
}

#[test]
fn verbose_names_files_settings_and_timings_and_quiet_silences() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = write_file(dir.path(), "short.toml", &shortened("cb1-pi", "1.0", "0.5"));
    let s = scenario.to_str().unwrap();
    let out = dir.path().join("run");
    let o = out.to_str().unwrap();

    // -v before or after the command.
    let e = stderr(&ispkit(&["-v", "run", s, "--out", o]));
    for needle in [
        "reading scenario",
        "short.toml",
        "mode Pi, ts 0.001 s, 1000 periods",
        "running 1 of 1 experiment(s), base seed",
        "simulated in",
        "experiment-0000.csv",
        "summary.json",
    ] {
        assert!(e.contains(needle), "{needle:?} not in:\n{e}");
    }
    let e = stderr(&ispkit(&["report", o, "--verbose"]));
    assert!(e.contains("report: reading") && e.contains("wrote"), "{e}");
    let csv = out.join("experiment-0000.csv");
    let png = dir.path().join("w.png");
    let e = stderr(&ispkit(&plot(
        &csv,
        "t",
        "w1",
        &["--out", png.to_str().unwrap(), "-v"],
    )));
    assert!(
        e.contains("1000 row(s)") && e.contains("900 x 500 px, 1 series"),
        "{e}"
    );

    // Without flags: status lines only; with --quiet: nothing at all.
    let e = stderr(&ispkit(&["run", s, "--out", o]));
    assert!(e.is_empty(), "{e}");
    let e = stderr(&ispkit(&["report", o]));
    assert!(e.starts_with("wrote ") && e.lines().count() == 1, "{e}");
    for args in [
        vec!["-q", "report", o],
        vec!["report", o, "--quiet"],
        vec!["-q", "-v", "run", s, "--out", o],
        plot(&csv, "t", "w1", &["--out", png.to_str().unwrap(), "-q"]),
    ] {
        let o = ispkit(&args);
        assert!(stderr(&o).is_empty(), "{args:?}: {}", stderr(&o));
        if args.contains(&"run") {
            assert!(String::from_utf8_lossy(&o.stdout).contains("mean over 1 experiment(s)"));
        }
    }
}
