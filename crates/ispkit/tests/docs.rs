//! The generated reference in `docs/` is what the code generates.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test helpers: a failure is the test failing

mod common;
use common::*;
use std::path::Path;

#[test]
fn docs_scenario_md_is_what_the_code_generates() {
    let out = ispkit_ok(&["scenario", "keys", "--markdown"]);
    let generated = String::from_utf8(out.stdout).unwrap();
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/scenario.md");
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    if committed != generated {
        let line = committed
            .lines()
            .zip(generated.lines())
            .position(|(a, b)| a != b)
            .unwrap_or_else(|| committed.lines().count().min(generated.lines().count()));
        panic!(
            "docs/scenario.md differs from the code's reference from line {}: regenerate it with\n  \
             cargo run -p ispkit -- scenario keys --markdown > docs/scenario.md\ncommitted: {:?}\ngenerated: {:?}",
            line + 1,
            committed.lines().nth(line),
            generated.lines().nth(line)
        );
    }
}

/// Every column ispkit writes in a run's signals and a controller replay is
/// described in docs/formats.md.
#[test]
fn docs_formats_md_describes_every_column_written() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let formats = std::fs::read_to_string(root.join("docs/formats.md")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let scenario = write_file(dir.path(), "short.toml", &shortened("cb1-pa", "0.5", "0.1"));
    let out = dir.path().join("run");
    ispkit_ok(&["run", arg(&scenario), "--out", arg(&out)]);
    let csv = std::fs::read_to_string(out.join("experiment-0000.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert_eq!(
        header.split(',').count(),
        ispkit_sim::experiment::CHANNELS.len(),
        "{header}"
    );
    for column in header.split(',') {
        assert!(
            formats.contains(&format!("| `{column}` |")),
            "docs/formats.md does not describe the run column `{column}`"
        );
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    for field in summary.as_object().unwrap().keys() {
        assert!(
            formats.contains(&format!("`{field}`")),
            "summary field {field}"
        );
    }
    for field in summary["experiments"][0].as_object().unwrap().keys() {
        assert!(
            formats.contains(&format!("{field}`")),
            "experiment field {field}"
        );
    }
}
