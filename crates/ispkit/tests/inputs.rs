//! Inputs and sizes: what would allocate without bound, block or hang is
//! refused (exit 2) or done in little memory, and the messages say what is
//! wrong once, in words.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test helpers: a failure is the test failing

mod common;
use common::*;
use std::path::{Path, PathBuf};
use std::process::Output;
use std::time::{Duration, Instant};

/// CB-1 PA, 0.2 s long.
fn short_scenario(dir: &Path) -> PathBuf {
    write_file(dir, "short.toml", &shortened("cb1-pa", "0.2", "0.1"))
}

fn refused(o: &Output, fragment: &str) {
    let err = assert_exit(o, 2);
    assert!(err.contains(fragment), "expected {fragment:?} in {err}");
}

/// Runs `ispkit args`, killed (and the test failed) if it takes longer
/// than `limit`: for inputs that used to block forever.
fn ispkit_within(args: &[&str], limit: Duration) -> Output {
    let mut child = ispkit_command(args)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let started = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if started.elapsed() > limit {
            child.kill().unwrap();
            panic!("ispkit {args:?} did not finish in {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

#[test]
fn ten_experiments_of_a_campaign_of_a_billion_run_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let sc = short_scenario(dir.path());
    let o = ispkit_within(
        &[
            "run",
            arg(&sc),
            "--experiments",
            "1000000000",
            "--shard",
            "0/100000000",
            "--json",
        ],
        Duration::from_secs(120),
    );
    assert_ok(&o);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["total_experiments"], 1_000_000_000u64);
    let indices: Vec<u64> = v["experiments"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["index"].as_u64().unwrap())
        .collect();
    let expected: Vec<u64> = (0..10).map(|k| k * 100_000_000).collect();
    assert_eq!(indices, expected);
}

#[test]
fn an_empty_shard_says_it_holds_no_experiment() {
    let dir = tempfile::tempdir().unwrap();
    let sc = short_scenario(dir.path());
    let o = ispkit_ok(&["run", arg(&sc), "--experiments", "3", "--shard", "5/10"]);
    let out = stdout_of(&o);
    assert!(
        out.contains("shard 5/10 of a campaign of 3 experiment(s) holds none of them"),
        "{out}"
    );
    assert!(!out.contains("still carrier"), "{out}");
}

#[test]
fn too_many_threads_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let sc = short_scenario(dir.path());
    let o = ispkit(&["run", arg(&sc), "--experiments", "1", "--threads", "100000"]);
    refused(&o, "`--threads`: 100000 threads: at most 1024 are accepted");
    assert!(!stderr_of(&o).contains("panicked"), "{}", stderr_of(&o));
}

#[test]
fn a_sweep_grid_too_large_is_refused_before_any_work() {
    // The scenario does not exist: the grid is counted before it is read.
    let missing = Path::new("no-such-scenario.toml");
    let o = ispkit_within(
        &sweep(
            missing,
            "controller.pi.kp",
            "0.1:1:100000",
            &["--key", "controller.pi.ki", "--values", "1:10:100000"],
        ),
        Duration::from_secs(30),
    );
    refused(
        &o,
        "the grid of 100000 values x 100000 values has 10000000000 points; a sweep runs at most 1000000",
    );
    // Three keys of 100,000 values: 10^15 points.
    let o = ispkit_within(
        &sweep(
            missing,
            "a",
            "0:1:100000",
            &[
                "--key",
                "b",
                "--values",
                "0:1:100000",
                "--key",
                "c",
                "--values",
                "0:1:100000",
            ],
        ),
        Duration::from_secs(30),
    );
    refused(&o, "has 1000000000000000 points");
}

#[test]
fn zero_experiments_per_point_are_refused_not_made_one() {
    let dir = tempfile::tempdir().unwrap();
    let sc = short_scenario(dir.path());
    let o = ispkit(&sweep(
        &sc,
        "controller.pi.kp",
        "0.5",
        &["--experiments", "0"],
    ));
    refused(&o, "--experiments 0: a point needs at least 1 experiment");
}

#[test]
fn range_values_are_exact_at_their_ends_and_read_as_decimals() {
    let dir = tempfile::tempdir().unwrap();
    let sc = short_scenario(dir.path());
    let firsts = |spec: &str| -> Vec<String> {
        let o = ispkit_ok(&sweep(
            &sc,
            "carrier.yaw.frequency_hz",
            spec,
            &["-q", "--experiments", "1"],
        ));
        stdout_of(&o)
            .lines()
            .skip(1)
            .map(|l| l.split(',').next().unwrap().to_owned())
            .collect()
    };
    // Linear: 0.1 + 2 (0.4 / 4) is 0.30000000000000004 in floats; the
    // value asked for is 0.3.
    assert_eq!(firsts("0.1:0.5:5"), ["0.1", "0.2", "0.3", "0.4", "0.5"]);
    // Logarithmic: exp(ln 0.1) is 0.10000000000000002; the ends are exact
    // and the decades between are the decades.
    assert_eq!(firsts("0.1:1000:log5"), ["0.1", "1", "10", "100", "1000"]);
    // Between the decades: 10^(1/2) = 3.16227766016838 to 15 digits.
    assert_eq!(firsts("1:10:log3"), ["1", "3.16227766016838", "10"]);
}

#[test]
fn special_files_are_refused_not_read_without_end() {
    for dev in ["/dev/zero", "/dev/urandom"] {
        if !Path::new(dev).exists() {
            continue;
        }
        let o = ispkit_within(&["scenario", "check", dev], Duration::from_secs(30));
        refused(
            &o,
            &format!("{dev}: a character device, not a regular file"),
        );
        let o = ispkit_within(&["run", dev], Duration::from_secs(30));
        refused(&o, "a character device, not a regular file");
    }
    // A FIFO with no writer blocked the reader forever.
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("pipe.toml");
    let made = std::process::Command::new("mkfifo").arg(&fifo).status();
    if made.is_ok_and(|m| m.success()) {
        let o = ispkit_within(&["scenario", "check", arg(&fifo)], Duration::from_secs(30));
        refused(&o, "a FIFO (named pipe), not a regular file");
        let o = ispkit_within(
            &plot(&fifo, "t", "w", &["--out", "x.svg"]),
            Duration::from_secs(30),
        );
        refused(&o, "a FIFO (named pipe), not a regular file");
        // A compensator's model file that is a FIFO.
        let sc = dir.path().join("s.toml");
        std::fs::write(&sc, format!("[compensator]\nfile = {:?}\n", arg(&fifo))).unwrap();
        let o = ispkit_within(&["scenario", "check", arg(&sc)], Duration::from_secs(30));
        refused(&o, "a FIFO (named pipe), not a regular file");
    }
    // A file larger than the 16 MiB a scenario may be.
    let big = dir.path().join("big.toml");
    let f = std::fs::File::create(&big).unwrap();
    f.set_len(16 * 1024 * 1024 + 1).unwrap();
    let o = ispkit_within(&["scenario", "check", arg(&big)], Duration::from_secs(30));
    refused(&o, "larger than 16 MiB");
}

#[test]
fn an_earlier_summary_that_is_a_fifo_is_not_waited_on() {
    // The folder of an earlier run is reused after reading its summary; a
    // FIFO under the summary's name blocked that read forever. It accounts
    // for no file now, so the run refuses to replace it.
    let dir = tempfile::tempdir().unwrap();
    let sc = short_scenario(dir.path());
    let out = dir.path().join("out");
    std::fs::create_dir(&out).unwrap();
    let made = std::process::Command::new("mkfifo")
        .arg(out.join("summary.json"))
        .status();
    if made.is_ok_and(|m| m.success()) {
        let o = ispkit_within(
            &["run", arg(&sc), "--experiments", "1", "--out", arg(&out)],
            Duration::from_secs(60),
        );
        let err = stderr_of(&o);
        assert_ne!(o.status.code(), Some(0), "{err}");
        assert!(
            err.contains("summary.json: exists and is not a plain file"),
            "{err}"
        );
    }
}

#[test]
fn a_file_that_is_not_a_scenario_is_not_echoed() {
    let (_dir, passwd) = temp_file(
        "passwd",
        "root:x:0:0:root:/root:/bin/bash\ndaemon:x:1:1:daemon:/usr/sbin:/usr/sbin/nologin\n",
    );
    for file in [passwd.as_path(), Path::new("/etc/passwd")] {
        if !file.is_file() {
            continue;
        }
        let o = ispkit(&["scenario", "check", arg(file)]);
        let err = assert_exit(&o, 2);
        assert!(!err.contains("root:"), "{err}");
        assert!(err.contains("line 1, column"), "{err}");
    }
}

#[test]
fn a_missing_file_says_its_cause_once() {
    let o = ispkit(&[
        "plot",
        "nothere.csv",
        "--x",
        "t",
        "--y",
        "w",
        "--out",
        "x.svg",
    ]);
    let err = assert_exit(&o, 2);
    assert_eq!(err.matches("No such file or directory").count(), 1, "{err}");
    assert!(err.contains("nothere.csv"), "{err}");
}

#[test]
fn a_report_of_a_folder_that_does_not_exist_says_so() {
    let o = ispkit(&["report", "nowhere"]);
    refused(&o, "nowhere: does not exist");
}

#[test]
fn a_hostile_total_in_a_part_is_refused_at_once() {
    let (dir, sc, part) = run_folder(short_scenario, "part");
    ispkit_ok(&campaign(&sc, "4", &part, &["-q", "--shard", "0/2"]));
    let summary = part.join("summary.json");
    let text = std::fs::read_to_string(&summary).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["total_experiments"] = serde_json::json!(1_000_000_000_000_000_000u64);
    std::fs::write(&summary, serde_json::to_string(&v).unwrap()).unwrap();
    let o = ispkit_within(&["merge", arg(&part), "--partial"], Duration::from_secs(30));
    refused(&o, "the parts hold 2 of 1000000000000000000");

    // A sweep part whose values were edited into a grid of 10^15 points.
    let sweep_dir = dir.path().join("sweep");
    ispkit_ok(&sweep(
        &sc,
        "controller.pi.kp",
        "0.5,1",
        &[
            "-q",
            "--experiments",
            "1",
            "--shard",
            "0/2",
            "--out",
            arg(&sweep_dir),
        ],
    ));
    let file = sweep_dir.join("sweep-part.json");
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
    let axis: Vec<f64> = (0..100_000).map(f64::from).collect();
    v["keys"] = serde_json::json!(["a", "b", "c"]);
    v["axes"] = serde_json::json!([axis, axis, axis]);
    v["total_points"] = serde_json::json!(1_000_000_000_000_000u64);
    std::fs::write(&file, serde_json::to_string(&v).unwrap()).unwrap();
    let o = ispkit_within(&["merge", arg(&sweep_dir)], Duration::from_secs(60));
    refused(
        &o,
        "has 1000000000000000 points; a sweep runs at most 1000000",
    );
}
