//! What the command-line tests share: running the built binary.

#![allow(dead_code, clippy::expect_used)] // each test file uses a part; a failure is the test failing

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Runs the `ispkit` binary of this build with `args`.
pub fn ispkit(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ispkit"))
        .args(args)
        .output()
        .expect("the ispkit binary runs")
}

/// The repository's `scenarios/` folder.
pub fn scenarios() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios")
}
