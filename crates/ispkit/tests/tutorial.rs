//! The README's tutorial, command by command: from a log to an identified,
//! compensated and adaptive loop. The numbers it prints are checked here.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test helpers: a failure is the test failing

mod common;
use common::ispkit_ok_in;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Runs ispkit in `dir`, returns standard output.
fn ispkit(dir: &Path, args: &[&str]) -> String {
    String::from_utf8(ispkit_ok_in(dir, args).stdout).unwrap()
}

/// The number after `name` on its line of an identify table.
fn parameter(table: &str, name: &str) -> f64 {
    let line = table
        .lines()
        .find(|l| l.split_whitespace().next() == Some(name))
        .unwrap_or_else(|| panic!("no {name} in\n{table}"));
    line.split_whitespace().nth(1).unwrap().parse().unwrap()
}

/// The mean isolation a run prints.
fn isolation(out: &str) -> f64 {
    let line = out.lines().last().unwrap();
    let at = line.find("isolation ").unwrap() + "isolation ".len();
    line[at..]
        .split_whitespace()
        .next()
        .unwrap()
        .parse()
        .unwrap()
}

#[test]
fn the_tutorial_gives_an_identified_compensated_and_adaptive_loop() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("my-platform");
    std::fs::create_dir(&dir).unwrap();
    for name in [
        "tutorial-pi.toml",
        "tutorial-nffcs.toml",
        "tutorial-nffcs-ident.toml",
        "tutorial-mrac.toml",
    ] {
        std::fs::copy(root().join("scenarios").join(name), dir.join(name)).unwrap();
    }
    let log = root().join("crates/ispkit-ident/data/ident1.csv");

    // 1. The loop as it is.
    let pi = isolation(&ispkit(&dir, &["run", "tutorial-pi.toml"]));
    // 2. Friction from the log.
    let fit = ispkit(
        &dir,
        &[
            "identify",
            "--model",
            "rigid-body",
            "--input",
            "v",
            "--input-gain",
            "0.6",
            "--output",
            "w",
            log.to_str().unwrap(),
            "--out",
            "friction",
        ],
    );
    let inertia_si = parameter(&fit, "inertia").to_degrees();
    assert!((inertia_si - 0.05).abs() < 0.001, "{fit}");
    assert!((parameter(&fit, "coulomb") - 0.04).abs() < 0.002, "{fit}");
    assert!(dir.join("friction/model.toml").exists());
    // 3. The compensated loop.
    let nffcs = isolation(&ispkit(&dir, &["run", "tutorial-nffcs.toml"]));
    // 4. Eq. (19) on a log of the compensated loop.
    let run = ispkit(
        &dir,
        &["run", "tutorial-nffcs-ident.toml", "--out", "nffcs-log"],
    );
    assert!(run.contains("still carrier"), "{run}");
    let eq19 = ispkit(
        &dir,
        &[
            "identify",
            "--model",
            "first-order-pm",
            "--input",
            "u",
            "--output",
            "w2_hat",
            "nffcs-log/experiment-0000.csv",
        ],
    );
    let (b0, s0) = (parameter(&eq19, "b0"), parameter(&eq19, "s0"));
    // A first-order loop with unit gain at DC: a + b = 1, both directions alike.
    assert!((b0 + s0 - 1.0).abs() < 0.02, "{eq19}");
    assert!((parameter(&eq19, "a_pos") - parameter(&eq19, "a_neg")).abs() < 0.01);
    assert!(b0 > 0.2 && b0 < 0.5, "{eq19}");
    // 5. The adaptive loop with b0 and s0(0) from the fit.
    let mrac_file = dir.join("tutorial-mrac.toml");
    let text = std::fs::read_to_string(&mrac_file).unwrap();
    assert!(text.contains("\nb0 = 1.0 ") && text.contains("\ns0_init = 0.0 "));
    let text = text
        .replace("\nb0 = 1.0 ", &format!("\nb0 = {b0} "))
        .replace("\ns0_init = 0.0 ", &format!("\ns0_init = {s0} "));
    std::fs::write(&mrac_file, text).unwrap();
    let mrac = isolation(&ispkit(&dir, &["run", "tutorial-mrac.toml"]));

    // Each step isolates better than the one before, as in Tables II-III.
    assert!(pi > 5.0 && pi < 6.5, "PI {pi}");
    assert!(nffcs < 0.75 * pi, "PI {pi}, NFFCS {nffcs}");
    assert!(mrac < 0.6 * nffcs, "NFFCS {nffcs}, MRAC {mrac}");
}
