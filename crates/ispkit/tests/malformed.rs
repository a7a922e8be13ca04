//! A corpus of malformed files, each with the message it must produce: every
//! rejection is a clear message and exit code 2, never a panic.

#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a failure is the test failing

mod common;
use common::*;
use std::path::Path;

#[test]
fn every_malformed_file_is_rejected_with_its_message() {
    let corpus = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/corpus");
    let expected = std::fs::read_to_string(corpus.join("expected.txt")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let mut checked = 0;
    for line in expected
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
    {
        let parts: Vec<&str> = line.split(" | ").collect();
        let [file, kind, fragment] = parts[..] else {
            panic!("bad line in expected.txt: {line}");
        };
        let path = corpus.join(file);
        let path_s = path.to_str().unwrap();
        let out = match kind {
            "scenario" => ispkit(&["scenario", "check", path_s]),
            "log" => ispkit(&adaptive_law("pa", "0.99", "1", "0", &[path_s])),
            "model" => {
                // A scenario whose compensator is the malformed model file.
                let scenario = dir.path().join(format!("{file}.scenario.toml"));
                std::fs::write(&scenario, format!("[compensator]\nfile = {path_s:?}\n")).unwrap();
                ispkit(&["scenario", "check", scenario.to_str().unwrap()])
            }
            other => panic!("unknown kind {other}"),
        };
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{file}: {err}");
        assert!(
            err.contains(fragment),
            "{file}: expected {fragment:?} in {err}"
        );
        assert!(!err.contains("panicked"), "{file}: {err}");
        checked += 1;
    }
    assert!(checked >= 15);
}
