//! Every shell command of the README runs as written from the repository
//! root: each section's `sh` blocks, in order, in one `bash -e` started in a
//! copy of the root (its `scenarios`, `crates` and `examples` linked in).
//!
//! What is not the command as written, and why:
//! - `ispkit` and `cargo run -p ispkit --` run this build's binary (a
//!   `cargo build` line is this build; `cargo test` is this suite);
//! - campaigns are cut to two experiments (`--experiments N` above 2, and
//!   `run`/`sweep` without it) and `reproduce` runs `--quick`: the commands
//!   are checked for their options, files and a clean run, not for their
//!   numbers, which tutorial.rs and reproduce.rs check;
//! - `cargo run --example` runs the example this workspace's test build made
//!   (`target/debug/examples/`);
//! - `pip` and `python` are the Python package's, which `.ci/run` builds and
//!   tests in its own step: here they only print that.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test helpers: a failure is the test failing

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .unwrap()
}

/// The README's `sh` blocks, grouped by their `## ` section: (section,
/// first line of each block, the block's text).
fn sections(readme: &str) -> Vec<(String, Vec<(usize, String)>)> {
    let mut out: Vec<(String, Vec<(usize, String)>)> = Vec::new();
    let mut section = String::from("(top)");
    let mut block: Option<(usize, String)> = None;
    for (i, line) in readme.lines().enumerate() {
        if let Some((start, text)) = &mut block {
            if line.starts_with("```") {
                let b = (*start, std::mem::take(text));
                match out.last_mut() {
                    Some((s, blocks)) if *s == section => blocks.push(b),
                    _ => out.push((section.clone(), vec![b])),
                }
                block = None;
            } else {
                text.push_str(line);
                text.push('\n');
            }
        } else if line.trim_end() == "```sh" {
            block = Some((i + 1, String::new()));
        } else if let Some(h) = line.strip_prefix("## ") {
            section = h.to_owned();
        }
    }
    assert!(block.is_none(), "README.md: an unclosed ```sh block");
    out
}

/// The shell functions that stand for `ispkit`, `cargo`, `pip` and `python`.
const PRELUDE: &str = r#"set -euo pipefail
__ispkit() {
  local out=() prev="" has_n=0 a
  for a in "$@"; do
    if [ "$prev" = "--experiments" ]; then
      has_n=1
      if [ "$a" -gt 2 ] 2>/dev/null; then a=2; fi
    fi
    out+=("$a"); prev="$a"
  done
  case "${out[0]}" in
    run|sweep) [ "$has_n" = 1 ] || out+=(--experiments 2) ;;
    reproduce) printf '%s\n' "${out[@]}" | grep -qx -- --quick || out+=(--quick) ;;
  esac
  echo "README> ispkit ${out[*]}" >&2
  "$README_ISPKIT" "${out[@]}"
}
ispkit() { __ispkit "$@"; }
cargo() {
  case "$1" in
    run)
      shift
      local pkg="" example=""
      while [ $# -gt 0 ] && [ "$1" != "--" ]; do
        case "$1" in
          -p) shift; pkg="$1" ;;
          --example) shift; example="$1" ;;
        esac
        shift
      done
      [ $# -gt 0 ] && shift
      if [ -n "$example" ]; then
        [ -x "$README_EXAMPLES/$example" ] || { echo "README: example $example is not built (cargo build -p $pkg --example $example)" >&2; return 1; }
        echo "README> example $example $*" >&2
        "$README_EXAMPLES/$example" "$@"
      elif [ "$pkg" = ispkit ]; then
        __ispkit "$@"
      else
        echo "README: cargo run of $pkg without --example" >&2; return 1
      fi ;;
    build) echo "README: cargo $*: the binary under test is this build's" >&2 ;;
    test) echo "README: cargo $*: this suite" >&2 ;;
    *) echo "README: unexpected cargo $*" >&2; return 1 ;;
  esac
}
pip() { echo "README: pip $*: .ci/run's Python step" >&2; }
python() { echo "README: python: .ci/run's Python step" >&2; }
"#;

#[test]
fn every_readme_command_runs_as_written_from_the_repository_root() {
    let repo = root();
    let readme = std::fs::read_to_string(repo.join("README.md")).unwrap();
    let sections = sections(&readme);
    let blocks: usize = sections.iter().map(|(_, b)| b.len()).sum();
    assert!(blocks >= 15, "{blocks} sh blocks");
    let bin = PathBuf::from(env!("CARGO_BIN_EXE_ispkit"));
    let examples = bin.parent().unwrap().join("examples");
    for (section, blocks) in &sections {
        let tmp = tempfile::tempdir().unwrap();
        let copy = tmp.path();
        for name in ["scenarios", "crates", "examples"] {
            std::os::unix::fs::symlink(repo.join(name), copy.join(name)).unwrap();
        }
        // `export PATH="$PWD/target/release:$PATH"` finds this build.
        std::fs::create_dir_all(copy.join("target/release")).unwrap();
        std::os::unix::fs::symlink(&bin, copy.join("target/release/ispkit")).unwrap();
        let mut script = String::from(PRELUDE);
        for (line, text) in blocks {
            script.push_str(&format!("echo 'README.md:{line}' >&2\n{text}"));
        }
        let out = Command::new("bash")
            .arg("-c")
            .arg(&script)
            .current_dir(copy)
            .env("README_ISPKIT", &bin)
            .env("README_EXAMPLES", &examples)
            .output()
            .expect("bash runs");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            out.status.success(),
            "README.md, section {section:?}: a command failed ({}):\n{err}",
            out.status
        );
        // Every block ran to its end: its marker is there and, past the
        // last, the script ended with success.
        for (line, _) in blocks {
            assert!(
                err.contains(&format!("README.md:{line}\n")),
                "{section}: {err}"
            );
        }
    }
}

#[test]
fn the_readme_names_no_file_that_is_not_shipped_or_made_before() {
    // The placeholders a new user cannot run (issue 19): the campaign's
    // `my-platform.toml` and the replay's `LOG.csv`.
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    for (_, blocks) in sections(&readme) {
        for (line, text) in blocks {
            for bad in ["my-platform.toml", "LOG.csv"] {
                assert!(!text.contains(bad), "README.md:{line}: {bad}");
            }
        }
    }
    // The prose's runnable commands name shipped files too.
    assert!(!readme.contains("tutorial-mrac.toml LOG.csv"));
}
