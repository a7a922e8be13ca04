//! `--help` of every command renders, and says what the options do (issue
//! 19: the help texts a new user reads first).

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test helpers: a failure is the test failing

mod common;

fn help(args: &[&str]) -> String {
    let mut all = args.to_vec();
    all.push("--help");
    let out = common::ispkit(&all);
    assert!(
        out.status.success(),
        "ispkit {all:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.stderr.is_empty(), "ispkit {all:?} wrote to stderr");
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("Usage: ispkit"), "ispkit {all:?}: {text}");
    // Words as a reader sees them, whatever the wrapping.
    text.split_whitespace().collect::<Vec<_>>().join(" ")
}

#[test]
fn every_commands_help_renders() {
    for args in [
        &[][..],
        &["reproduce"],
        &["calibrate"],
        &["sensor-study"],
        &["identify"],
        &["run"],
        &["sweep"],
        &["merge"],
        &["plot"],
        &["report"],
        &["scenario"],
        &["scenario", "default"],
        &["scenario", "check"],
        &["scenario", "schema"],
        &["scenario", "keys"],
        &["replay"],
        &["replay", "controller"],
        &["replay", "adaptive-law"],
        &["replay", "observer"],
    ] {
        help(args);
    }
}

#[test]
fn identify_help_says_which_objective_is_for_which_model() {
    let text = help(&["identify"]);
    // The objective is not marked rigid-body alone: closed-loop is the
    // velocity loop's.
    let objective = &text[text.find("--objective <OBJECTIVE>").unwrap()..];
    let objective = &objective[..objective.find("--segment <SEGMENT>").unwrap()];
    assert!(
        objective.contains("closed-loop (velocity-loop"),
        "{objective}"
    );
    assert!(
        objective.contains("one-step or segmented (rigid-body)"),
        "{objective}"
    );
    // `--optimizer local` is a local search, not "None".
    assert!(!text.contains("None: local"), "{text}");
    assert!(text.contains("Local search only"), "{text}");
    // The example's log is the shipped one, by its path from the repository root.
    assert!(
        text.contains("--segment 50 crates/ispkit-ident/data/ident1.csv --json"),
        "{text}"
    );
    assert!(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../ispkit-ident/data/ident1.csv")
            .is_file()
    );
}

#[test]
fn scenario_help_names_every_subcommand_in_its_summary() {
    let top = help(&[]);
    let summary = &top[top.find(" scenario Scenario files:").unwrap()..];
    let summary = &summary[..summary.find(" help ").unwrap()];
    assert!(
        summary.contains("(schema)") && summary.contains("(keys)"),
        "{summary}"
    );
    let text = help(&["scenario"]);
    for sub in ["default", "check", "schema", "keys"] {
        assert!(text.contains(&format!(" {sub} ")), "{sub}: {text}");
    }
}

#[test]
fn plot_help_explains_panels_and_units() {
    let text = help(&["plot"]);
    assert!(text.contains("--y w --y w1"), "{text}");
    assert!(text.contains("--unit <COLUMN=UNIT>"), "{text}");
}
