//! The generated reference in `docs/` is what the code generates.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test helpers: a failure is the test failing

use std::path::Path;
use std::process::Command;

#[test]
fn docs_scenario_md_is_what_the_code_generates() {
    let out = Command::new(env!("CARGO_BIN_EXE_ispkit"))
        .args(["scenario", "keys", "--markdown"])
        .output()
        .expect("ispkit runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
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
