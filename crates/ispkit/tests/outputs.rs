//! What ispkit writes, and how: recordings streamed to disk byte for byte
//! as the in-memory table writes them, decimated on request; every file
//! written whole; no file that ispkit did not write overwritten; a reused
//! folder left without the earlier run's files; a full disk named.

#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a failure is the test failing

mod common;
use common::*;
use std::path::{Path, PathBuf};

use ispkit_sim::experiment::Experiment;
use ispkit_sim::scenario::Scenario;

/// CB-1 PA, 1 s long (1000 periods), with noise and a drawn environment so
/// that every experiment differs.
fn short_scenario(dir: &Path) -> PathBuf {
    let text = with_noisy_gyro(&shortened("cb1-pa", "1.0", "0.5"))
        + "\n[environment]\nfriction_scale_std = 0.1\nrandom_turbulence_phase = true\n\n[experiments]\ncount = 3\nseed = 7\n";
    assert!(
        text.contains("duration = 1.0"),
        "the scenario's duration moved"
    );
    write_file(dir, "short.toml", &text)
}

/// The experiment's signals as the in-memory path writes them.
fn in_memory_csv(scenario: &Path, index: u64) -> Vec<u8> {
    let sc = Scenario::read(scenario).unwrap();
    let e = Experiment::new(&sc, scenario.parent().unwrap()).unwrap();
    let r = e.run(index, true);
    let mut buf = Vec::new();
    r.signals.unwrap().table().write_csv(&mut buf).unwrap();
    buf
}

#[test]
fn streamed_recordings_are_the_in_memory_tables_byte_for_byte() {
    let (_dir, sc, out) = run_folder(short_scenario, "o");
    // Three experiments: a batch of two lanes and a batch of one.
    let o = ispkit_ok(&["run", arg(&sc), "--json", "--out", arg(&out)]);
    for k in 0..3 {
        let file = std::fs::read(out.join(format!("experiment-000{k}.csv"))).unwrap();
        let memory = in_memory_csv(&sc, k);
        // 1000 periods and the header.
        assert_eq!(memory.iter().filter(|&&b| b == b'\n').count(), 1001);
        assert!(file == memory, "experiment {k}: the streamed CSV differs");
    }
    // The summary of the recording run is the summary without recording,
    // byte for byte (the statistics do not depend on the recording).
    let plain = ispkit_ok(&["run", arg(&sc), "--json"]);
    assert_eq!(o.stdout, plain.stdout);
    let summary = std::fs::read(out.join("summary.json")).unwrap();
    assert_eq!(summary, plain.stdout.trim_ascii_end());
    assert_eq!(
        listing(&out),
        [
            "experiment-0000.csv",
            "experiment-0001.csv",
            "experiment-0002.csv",
            "scenario.toml",
            "summary.json"
        ]
    );
}

#[test]
fn record_every_keeps_every_nth_period_and_says_so() {
    let (_dir, sc, out) = run_folder(short_scenario, "o");
    ispkit_ok(&campaign(&sc, "2", &out, &["--record-every", "7"]));
    for k in 0..2 {
        let memory = String::from_utf8(in_memory_csv(&sc, k)).unwrap();
        let lines: Vec<&str> = memory.lines().collect();
        // The header, then periods 0, 7, ..., 994: 143 of the 1000.
        let mut expect = vec![lines[0]];
        expect.extend(lines[1..].iter().step_by(7));
        assert_eq!(expect.len(), 1 + 143);
        let file = std::fs::read_to_string(out.join(format!("experiment-000{k}.csv"))).unwrap();
        assert_eq!(file.lines().collect::<Vec<_>>(), expect);
        // t = 7 ts on the second row (ts = 1 ms).
        assert!(file.lines().nth(2).unwrap().starts_with("0.007,"));
    }
    let summary = read_json(&out.join("summary.json"));
    assert_eq!(summary["recorded_every"], 7);
    // The statistics are those of every period.
    let plain = json_of(&ispkit(&["run", arg(&sc), "--experiments", "2", "--json"]));
    assert_eq!(summary["experiments"], plain["experiments"]);
    assert!(plain.get("recorded_every").is_none());
}

#[test]
fn record_every_zero_or_without_out_is_refused_before_any_work() {
    let (_dir, sc, out) = run_folder(short_scenario, "o");
    for args in [
        vec!["run", arg(&sc), "--record-every", "0", "--out", arg(&out)],
        vec!["run", arg(&sc), "--record-every", "3"],
    ] {
        let err = ispkit_fails(&args, 2);
        assert!(err.contains("--record-every"), "{err}");
        assert!(!out.exists());
    }
}

/// What the folder of a finished run of two experiments holds.
const RUN_OF_TWO: [&str; 4] = [
    "experiment-0000.csv",
    "experiment-0001.csv",
    "scenario.toml",
    "summary.json",
];

#[test]
fn a_reused_run_folder_keeps_no_file_of_the_earlier_run() {
    let (_dir, sc, out) = run_folder(short_scenario, "o");
    ispkit_ok(&campaign(&sc, "5", &out, &[]));
    assert_eq!(listing(&out).len(), 7);
    // A report added to the folder is of the earlier run too.
    ispkit_ok(&["report", arg(&out)]);
    assert!(out.join("index.html").exists());
    ispkit_ok(&campaign(&sc, "2", &out, &[]));
    assert_eq!(listing(&out), RUN_OF_TWO);
    let summary = read_json(&out.join("summary.json"));
    assert_eq!(summary["experiments"].as_array().unwrap().len(), 2);
}

#[test]
#[cfg(target_os = "linux")]
fn a_run_removes_the_partial_files_of_a_killed_run() {
    // A run killed mid-write (SIGKILL) leaves its temporary files; the next
    // run into the folder removes those whose writer is gone and that were
    // left a minute or more ago. Linux ids are at most 2^22, so no process
    // has the id below.
    let (_dir, sc, out) = run_folder(short_scenario, "o");
    ispkit_ok(&campaign(&sc, "1", &out, &[]));
    let left = out.join(".ispkit-partial-4294967295-experiment-0003.csv");
    let f = std::fs::File::create(&left).unwrap();
    f.set_modified(std::time::SystemTime::now() - std::time::Duration::from_secs(120))
        .unwrap();
    drop(f);
    ispkit_ok(&campaign(&sc, "1", &out, &[]));
    assert!(!left.exists());
    assert_eq!(
        listing(&out),
        ["experiment-0000.csv", "scenario.toml", "summary.json"]
    );
}

/// Starts `ispkit args` and returns once it says it is waiting for the
/// folder.
#[cfg(unix)]
struct Waiting {
    child: std::process::Child,
    stderr: std::io::BufReader<std::process::ChildStderr>,
}

#[cfg(unix)]
impl Waiting {
    /// Lets it finish (its standard error read to the end) and asserts
    /// that it succeeded.
    #[track_caller]
    fn assert_succeeds(mut self) {
        use std::io::Read;
        let mut rest = String::new();
        self.stderr.read_to_string(&mut rest).unwrap();
        let status = self.child.wait().unwrap();
        assert!(status.success(), "{rest}");
    }
}

#[cfg(unix)]
fn waiting_for_the_folder(args: &[&str]) -> Waiting {
    use std::io::BufRead;
    let mut child = ispkit_command(args)
        .stderr(std::process::Stdio::piped())
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let mut err = std::io::BufReader::new(child.stderr.take().unwrap());
    let mut line = String::new();
    err.read_line(&mut line).unwrap();
    assert!(
        line.contains("waiting for another ispkit process writing into"),
        "{line}"
    );
    Waiting { child, stderr: err }
}

#[test]
#[cfg(unix)]
fn a_command_waits_for_the_folder_another_process_writes_into() {
    let (_dir, sc, out) = run_folder(short_scenario, "o");
    ispkit_ok(&campaign(&sc, "1", &out, &[]));
    let csv = out.join("experiment-0000.csv");
    let svg = out.join("w.svg");
    // This test holds the folder as a running ispkit command does.
    let held = std::fs::File::open(&out).unwrap();
    held.lock().unwrap();
    // A second run into the folder, and a plot added to it, each wait for
    // it, say so, and touch nothing until it is free.
    let run = waiting_for_the_folder(&campaign(&sc, "2", &out, &[]));
    assert_eq!(
        listing(&out),
        ["experiment-0000.csv", "scenario.toml", "summary.json"]
    );
    held.unlock().unwrap();
    run.assert_succeeds();
    assert_eq!(listing(&out), RUN_OF_TWO);
    held.lock().unwrap();
    let plotting = waiting_for_the_folder(&plot(&csv, "t", "w", &["--out", arg(&svg)]));
    assert!(!svg.exists(), "written while the folder was held");
    held.unlock().unwrap();
    plotting.assert_succeeds();
    assert!(svg.exists());
}

#[test]
fn run_refuses_to_overwrite_the_users_scenario_in_its_out_folder() {
    let dir = tempfile::tempdir().unwrap();
    let my = dir.path().join("my");
    std::fs::create_dir(&my).unwrap();
    let text = format!(
        "# my notes\n{}",
        std::fs::read_to_string(short_scenario(dir.path())).unwrap()
    );
    let mine = my.join("scenario.toml");
    std::fs::write(&mine, &text).unwrap();
    let err = ispkit_fails(&["-v", "run", arg(&mine), "--out", arg(&my)], 2);
    assert!(err.contains(arg(&mine)), "{err}");
    assert!(err.contains("not written by ispkit"), "{err}");
    // Refused before the work, and nothing touched.
    assert!(!err.contains("simulated in"), "{err}");
    assert_eq!(std::fs::read_to_string(&mine).unwrap(), text);
    assert_eq!(listing(&my), ["scenario.toml"]);
    // Its own scenario.toml a run replaces.
    let out = dir.path().join("o");
    ispkit_ok(&campaign(&mine, "1", &out, &[]));
    let copy = out.join("scenario.toml");
    ispkit_ok(&campaign(&copy, "1", &out, &[]));
}

#[test]
fn single_file_outputs_replace_only_their_own_files() {
    let (dir, sc, out) = run_folder(short_scenario, "o");
    ispkit_ok(&campaign(&sc, "1", &out, &[]));
    let csv = out.join("experiment-0000.csv");
    let before = std::fs::read(&csv).unwrap();
    // Replay given its input as --out: refused, the log intact.
    let err = ispkit_fails(&["replay", "observer", arg(&csv), "--out", arg(&csv)], 2);
    assert!(err.contains("is the input"), "{err}");
    assert_eq!(std::fs::read(&csv).unwrap(), before);
    // A file of the user's is not replaced by a plot.
    let theirs = dir.path().join("w1.svg");
    std::fs::write(&theirs, "theirs").unwrap();
    let plot_to = |to: &Path| ispkit(&plot(&csv, "t", "w1", &["--out", arg(to)]));
    let err = assert_exit(&plot_to(&theirs), 2);
    assert!(
        err.contains(arg(&theirs)) && err.contains("not written by ispkit"),
        "{err}"
    );
    assert_eq!(std::fs::read_to_string(&theirs).unwrap(), "theirs");
    // One that ispkit wrote is, as often as asked.
    let mine = dir.path().join("mine.svg");
    assert_ok(&plot_to(&mine));
    assert_ok(&plot_to(&mine));
    assert!(std::fs::read_to_string(&mine).unwrap().contains("<svg"));
    // Another plot beside it leaves it: a single file removes nothing.
    assert_ok(&plot_to(&dir.path().join("other.png")));
    assert!(mine.exists() && dir.path().join("other.png").exists());
    let manifest = std::fs::read_to_string(dir.path().join(".ispkit-outputs")).unwrap();
    assert!(manifest.lines().any(|l| l == "plot mine.svg"), "{manifest}");
    // A path that is not a plain file (a link to /dev/full) is refused.
    let link = dir.path().join("full.svg");
    std::os::unix::fs::symlink("/dev/full", &link).unwrap();
    let err = assert_exit(&plot_to(&link), 2);
    assert!(err.contains("not a plain file"));
    // No temporary file is left anywhere.
    for d in [dir.path(), out.as_path()] {
        assert!(
            listing(d).iter().all(|n| !n.contains("partial")),
            "{:?}",
            listing(d)
        );
    }
}

/// A tmpfs of `kib` KiB mounted on a new folder, if this process may mount
/// one (root in a container that allows it); `None` otherwise.
struct SmallDisk {
    dir: tempfile::TempDir,
}

impl SmallDisk {
    fn mount(kib: u32) -> Option<SmallDisk> {
        let dir = tempfile::tempdir().ok()?;
        let st = std::process::Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={kib}k"), "tmpfs"])
            .arg(dir.path())
            .stderr(std::process::Stdio::null())
            .status()
            .ok()?;
        st.success().then_some(SmallDisk { dir })
    }

    fn path(&self) -> &Path {
        self.dir.path()
    }
}

impl Drop for SmallDisk {
    fn drop(&mut self) {
        let _ = std::process::Command::new("umount")
            .arg(self.dir.path())
            .status();
    }
}

#[test]
fn a_full_disk_names_the_file_exits_1_and_leaves_no_partial_file() {
    let Some(disk) = SmallDisk::mount(64) else {
        eprintln!("skipped: no tmpfs can be mounted here (not root?)");
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let sc = short_scenario(dir.path());
    // An experiment's CSV is about 250 kB: the 64 KiB disk fills during the first.
    let out = disk.path().join("o");
    let err = ispkit_fails(&campaign(&sc, "2", &out, &[]), 1);
    assert!(err.contains("experiment-000"), "{err}");
    assert!(err.contains("No space left on device"), "{err}");
    // Only the manifest: no CSV, partial or whole, and no summary.
    assert_eq!(listing(&out), [".ispkit-outputs"]);
    // The folder is still the run's: a run that fits reuses it.
    ispkit_ok(&campaign(&sc, "1", &out, &["--record-every", "100"]));
    assert_eq!(
        listing(&out),
        ["experiment-0000.csv", "scenario.toml", "summary.json"]
    );
    // A plot that does not fit: named, and nothing left.
    let csv = out.join("experiment-0000.csv");
    let filler = disk.path().join("filler");
    let free = 64 * 1024 - 4096 * 4;
    std::fs::write(&filler, vec![0u8; free]).unwrap_or(());
    let big = dir.path().join("big.csv");
    let mut text = String::from("t,w\n");
    for k in 0..20000 {
        text.push_str(&format!("{k},{}\n", (f64::from(k) * 0.01).sin()));
    }
    std::fs::write(&big, text).unwrap();
    let svg = out.join("w.svg");
    let err = ispkit_fails(&plot(&big, "t", "w", &["--out", arg(&svg)]), 1);
    assert!(err.contains(arg(&svg)), "{err}");
    assert!(!svg.exists());
    assert!(listing(&out).iter().all(|n| !n.contains("partial")));
    assert!(csv.exists());
}
