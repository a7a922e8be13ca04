//! An output path (`--out`) that cannot be written is refused before any
//! work: exit 2, the path named, nothing simulated, nothing written.

#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a failure is the test failing

mod common;
use common::*;
use std::process::Output;

/// Asserts the refusal: exit 2, the message names `path`, nothing on
/// standard output.
fn assert_refused(out: &Output, path: &str) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains(path), "{path} not named in: {stderr}");
    assert!(
        out.stdout.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
}

#[test]
fn run_refuses_an_out_below_a_file_before_simulating() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("file"), "mine").unwrap();
    let s = scenarios().join("cb1-pa.toml");
    for out in ["file/sub", "file"] {
        let target = dir.path().join(out);
        let target = target.to_str().unwrap();
        let o = ispkit(&[
            "-v",
            "run",
            s.to_str().unwrap(),
            "--experiments",
            "300",
            "--out",
            target,
        ]);
        assert_refused(&o, target);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(stderr.contains("not a folder"), "{stderr}");
        // The verbose trace stops before the campaign starts.
        assert!(!stderr.contains("running 300"), "{stderr}");
        assert!(!stderr.contains("simulated in"), "{stderr}");
        assert_eq!(listing(dir.path()), ["file"]);
        assert_eq!(
            std::fs::read_to_string(dir.path().join("file")).unwrap(),
            "mine"
        );
    }
}

#[test]
fn run_creates_a_missing_out_folder_and_its_parents() {
    let dir = tempfile::tempdir().unwrap();
    let s = scenarios().join("cb1-pa.toml");
    let target = dir.path().join("a/b/c");
    ispkit_ok(&campaign(&s, "1", &target, &[]));
    assert_eq!(
        listing(&target),
        ["experiment-0000.csv", "scenario.toml", "summary.json"]
    );
}

#[test]
fn every_command_with_out_refuses_an_unwritable_path_first() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("file"), "mine").unwrap();
    let s = scenarios().join("cb1-pa.toml");
    let s = s.to_str().unwrap();
    // Valid inputs, so that only the output path can be refused.
    let good = d.join("good");
    ispkit_ok(&["run", s, "--experiments", "1", "--out", arg(&good)]);
    let csv = good.join("experiment-0000.csv");
    let csv = csv.to_str().unwrap();
    let good = good.to_str().unwrap();
    let bad = |name: &str| d.join("file").join(name).to_str().unwrap().to_owned();
    let cases: Vec<(Vec<String>, String)> = vec![
        (
            vec![
                "sweep",
                s,
                "--key",
                "controller.mrac.gamma",
                "--values",
                "1,2",
                "--out",
            ]
            .into_iter()
            .map(String::from)
            .collect(),
            bad("sweep"),
        ),
        (
            ["reproduce", "--quick", "--out"].map(String::from).to_vec(),
            bad("reproduce"),
        ),
        (
            ["sensor-study", "--out"].map(String::from).to_vec(),
            bad("study"),
        ),
        (
            ["merge", good, "--out"].map(String::from).to_vec(),
            bad("summary.json"),
        ),
        (
            // The folder itself where a file is wanted.
            ["merge", good, "--out"].map(String::from).to_vec(),
            good.to_owned(),
        ),
        (
            ["plot", csv, "--x", "t", "--y", "w1", "--out"]
                .map(String::from)
                .to_vec(),
            bad("w1.svg"),
        ),
        (
            [
                "identify",
                "--model",
                "velocity-loop",
                "--input",
                "v",
                "--output",
                "w",
                csv,
                "--out",
            ]
            .map(String::from)
            .to_vec(),
            bad("fit"),
        ),
        (
            ["replay", "observer", csv, "--out"]
                .map(String::from)
                .to_vec(),
            bad("w_obs.csv"),
        ),
    ];
    for (mut args, target) in cases {
        args.push(target.clone());
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = ispkit(&args);
        assert_refused(&o, &target);
        assert_eq!(listing(d), ["file", "good"], "{args:?}");
    }
}
