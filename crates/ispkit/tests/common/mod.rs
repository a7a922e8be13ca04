//! What the command-line tests share: running the built binary, checking
//! how it ended, and the files the tests give it.

#![allow(dead_code, clippy::expect_used)] // each test file uses a part; a failure is the test failing

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The `ispkit` binary of this build with `args`, not started yet: for a
/// test that sets its folder or its standard streams, or waits on it.
pub fn ispkit_command(args: &[&str]) -> Command {
    let mut command = Command::new(env!("CARGO_BIN_EXE_ispkit"));
    command.args(args);
    command
}

/// Runs the `ispkit` binary of this build with `args`.
pub fn ispkit(args: &[&str]) -> Output {
    ispkit_command(args)
        .output()
        .expect("the ispkit binary runs")
}

/// Runs the `ispkit` binary of this build with `args` from the folder `dir`.
pub fn ispkit_in(dir: &Path, args: &[&str]) -> Output {
    ispkit_command(args)
        .current_dir(dir)
        .output()
        .expect("the ispkit binary runs")
}

/// Runs `ispkit args` and asserts that it succeeded (the arguments and
/// its standard error shown otherwise).
#[track_caller]
pub fn ispkit_ok(args: &[&str]) -> Output {
    succeeded(args, ispkit(args))
}

/// Runs `ispkit args` from the folder `dir` and asserts that it succeeded
/// (the arguments and its standard error shown otherwise).
#[track_caller]
pub fn ispkit_ok_in(dir: &Path, args: &[&str]) -> Output {
    succeeded(args, ispkit_in(dir, args))
}

/// `out` of `ispkit args`, asserted to be a success.
fn succeeded(args: &[&str], out: Output) -> Output {
    assert!(out.status.success(), "ispkit {args:?}: {}", stderr_of(&out));
    out
}

/// Runs `ispkit args`, asserts that it exited with `code` (the arguments
/// and its standard error shown otherwise) and returns its standard error.
#[track_caller]
pub fn ispkit_fails(args: &[&str], code: i32) -> String {
    let out = ispkit(args);
    let err = stderr_of(&out);
    assert_eq!(out.status.code(), Some(code), "ispkit {args:?}: {err}");
    err
}

/// Asserts that a run succeeded, showing its standard error otherwise.
#[track_caller]
pub fn assert_ok(out: &Output) {
    assert!(out.status.success(), "{}", stderr_of(out));
}

/// Asserts that a run exited with `code` (its standard error shown
/// otherwise) and returns its standard error.
#[track_caller]
pub fn assert_exit(out: &Output, code: i32) -> String {
    let err = stderr_of(out);
    assert_eq!(out.status.code(), Some(code), "{err}");
    err
}

/// A run's standard output as text.
pub fn stdout_of(out: &Output) -> String {
    String::from_utf8(out.stdout.clone()).expect("standard output is UTF-8")
}

/// A run's standard error as text.
pub fn stderr_of(out: &Output) -> String {
    String::from_utf8(out.stderr.clone()).expect("standard error is UTF-8")
}

/// A successful run's standard output read as JSON.
#[track_caller]
pub fn json_of(out: &Output) -> serde_json::Value {
    assert_ok(out);
    serde_json::from_slice(&out.stdout).expect("the standard output is JSON")
}

/// The JSON file at `path` (a `summary.json`, a sweep part).
pub fn read_json(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).expect("the JSON file is read");
    serde_json::from_str(&text).expect("the file is JSON")
}

/// The strings of the JSON array `v` (a report's warnings, names).
pub fn strings(v: &serde_json::Value) -> Vec<&str> {
    v.as_array()
        .expect("a JSON array")
        .iter()
        .map(|s| s.as_str().expect("a JSON string"))
        .collect()
}

/// A path as a command-line argument.
pub fn arg(path: &Path) -> &str {
    path.to_str().expect("the path is UTF-8")
}

/// The repository's `scenarios/` folder.
pub fn scenarios() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios")
}

/// A file of the repository's `examples/data/` folder.
pub fn example_data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples/data")
        .join(name)
}

/// The MRAC log of `examples/data/` (columns `w2`, `u`, ...).
pub fn mrac_log() -> PathBuf {
    example_data("mrac-log.csv")
}

/// Writes `text` to `dir/name`; the file's path.
pub fn write_file(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).expect("the file is written");
    p
}

/// The scenario `text` with a noisy gyro (0.004 deg/s/sqrt(Hz), 200 Hz) in
/// its `[sensors]`.
pub fn with_noisy_gyro(text: &str) -> String {
    text.replace(
        "[sensors]",
        "[sensors]\ngyro = { noise_density = 0.004, bandwidth_hz = 200.0 }",
    )
}

/// A new temporary folder (removed when dropped) holding only the file
/// `name` with `text`; the folder and the file's path.
pub fn temp_file(name: &str, text: &str) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().expect("a temporary folder");
    let p = write_file(dir.path(), name, text);
    (dir, p)
}

/// A temporary run folder: a new temporary folder (removed when dropped),
/// the scenario that `scenario` writes into it, and the path `dir/out` for
/// a run to record in.
pub fn run_folder(
    scenario: impl FnOnce(&Path) -> PathBuf,
    out: &str,
) -> (tempfile::TempDir, PathBuf, PathBuf) {
    let dir = tempfile::tempdir().expect("a temporary folder");
    let scenario = scenario(dir.path());
    let out = dir.path().join(out);
    (dir, scenario, out)
}

/// The shipped scenario `scenarios/NAME.toml` with its duration and its
/// metric's settle time (s, as written in TOML) in place of 12 s and 6 s.
pub fn shortened(name: &str, duration: &str, settle: &str) -> String {
    std::fs::read_to_string(scenarios().join(format!("{name}.toml")))
        .expect("the shipped scenario is read")
        .replace("duration = 12.0", &format!("duration = {duration}"))
        .replace("settle = 6.0", &format!("settle = {settle}"))
}

/// Copies the paper platform's compensator model file into `dir`, where a
/// copy of `paper-platform.toml` finds it.
pub fn copy_platform_model(dir: &Path) {
    std::fs::copy(
        scenarios().join("paper-platform-model.toml"),
        dir.join("paper-platform-model.toml"),
    )
    .expect("the model file is copied");
}

/// `replay adaptive-law` with its law, the settings every law needs (the
/// forgetting factor `lambda`, the gain `b0`, the initial `s0`) and then
/// `rest` (options, the log).
pub fn adaptive_law<'a>(
    law: &'a str,
    lambda: &'a str,
    b0: &'a str,
    s0: &'a str,
    rest: &[&'a str],
) -> Vec<&'a str> {
    followed_by(
        vec![
            "replay",
            "adaptive-law",
            "--law",
            law,
            "--lambda",
            lambda,
            "--b0",
            b0,
            "--s0",
            s0,
        ],
        rest,
    )
}

/// `identify --model MODEL --input INPUT --output OUTPUT` (the columns of
/// the log), then `rest` (options, the log).
pub fn identify<'a>(
    model: &'a str,
    input: &'a str,
    output: &'a str,
    rest: &[&'a str],
) -> Vec<&'a str> {
    followed_by(
        vec![
            "identify", "--model", model, "--input", input, "--output", output,
        ],
        rest,
    )
}

/// `run SCENARIO --experiments N`, then `options`, then `--out OUT`: a
/// campaign of `experiments` recorded in the folder `out`.
pub fn campaign<'a>(
    scenario: &'a Path,
    experiments: &'a str,
    out: &'a Path,
    options: &[&'a str],
) -> Vec<&'a str> {
    let mut args = followed_by(
        vec!["run", arg(scenario), "--experiments", experiments],
        options,
    );
    args.extend(["--out", arg(out)]);
    args
}

/// `merge PARTS...` (campaign or sweep parts, folders or summaries), then
/// `rest` (options).
pub fn merge<'a>(parts: &[&'a Path], rest: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec!["merge"];
    args.extend(parts.iter().map(|p| arg(p)));
    followed_by(args, rest)
}

/// `plot LOG --x X --y Y` (the columns drawn), then `rest` (options).
pub fn plot<'a>(log: &'a Path, x: &'a str, y: &'a str, rest: &[&'a str]) -> Vec<&'a str> {
    followed_by(vec!["plot", arg(log), "--x", x, "--y", y], rest)
}

/// `sweep SCENARIO --key KEY --values VALUES` (a sweep of one key), then
/// `rest` (more keys, options).
pub fn sweep<'a>(
    scenario: &'a Path,
    key: &'a str,
    values: &'a str,
    rest: &[&'a str],
) -> Vec<&'a str> {
    followed_by(
        vec!["sweep", arg(scenario), "--key", key, "--values", values],
        rest,
    )
}

/// `ident1.csv`, the IDENT-1 record of `ispkit-ident`.
pub fn ident1_record() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../ispkit-ident/data/ident1.csv")
}

/// The arguments `args` followed by `rest`.
fn followed_by<'a>(mut args: Vec<&'a str>, rest: &[&'a str]) -> Vec<&'a str> {
    args.extend_from_slice(rest);
    args
}

/// A CSV's header and rows of numbers.
pub fn columns(csv: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut lines = csv.lines();
    let header = lines
        .next()
        .expect("the CSV has a header")
        .split(',')
        .map(str::to_owned)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(|x| x.parse().expect("a number")).collect())
        .collect();
    (header, rows)
}

/// The names in `dir`, sorted (hidden ones too).
pub fn listing(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .expect("the folder is read")
        .map(|e| {
            e.expect("the entry is read")
                .file_name()
                .to_string_lossy()
                .into_owned()
        })
        .collect();
    names.sort();
    names
}
