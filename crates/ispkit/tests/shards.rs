//! Campaigns and sweeps split into shards: `merge` names the shards that are
//! missing or did not finish, `--partial` merges what is there and marks it,
//! and sweep shards merge back into the single sweep byte for byte.

#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a failure is the test failing

mod common;
use common::*;
use std::path::{Path, PathBuf};
use std::process::Output;

/// CB-1 PA, 1 s long, each experiment with its own environment draw.
fn short_scenario(dir: &Path) -> PathBuf {
    let base = std::fs::read_to_string(scenarios().join("cb1-pa.toml")).unwrap();
    let text = base
        .replace("duration = 12.0", "duration = 1.0")
        .replace("settle = 6.0", "settle = 0.5")
        + "\n[environment]\nfriction_scale_std = 0.1\nrandom_turbulence_phase = true\n";
    let p = dir.join("short.toml");
    std::fs::write(&p, text).unwrap();
    p
}

fn ok(o: &Output) {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Runs shard `i/n` of a campaign of 10 into `dir/shard-i`.
fn shard(scenario: &Path, dir: &Path, i: u32, n: u32) -> PathBuf {
    let out = dir.join(format!("shard-{i}"));
    let spec = format!("{i}/{n}");
    ok(&ispkit(&[
        "-q",
        "run",
        s(scenario),
        "--experiments",
        "10",
        "--shard",
        &spec,
        "--out",
        s(&out),
    ]));
    out
}

#[test]
fn merge_names_missing_and_unfinished_shards_and_partial_merges_are_marked() {
    let dir = tempfile::tempdir().unwrap();
    let sc = short_scenario(dir.path());
    let whole = dir.path().join("whole");
    ok(&ispkit(&[
        "-q",
        "run",
        s(&sc),
        "--experiments",
        "10",
        "--out",
        s(&whole),
    ]));
    let parts: Vec<PathBuf> = (0..4).map(|i| shard(&sc, dir.path(), i, 4)).collect();
    // Shard 2 did not finish: its folder is there, its summary is not.
    std::fs::remove_file(parts[2].join("summary.json")).unwrap();
    let args = |extra: &[&str]| -> Vec<String> {
        let mut v = vec!["merge".to_owned()];
        v.extend(parts.iter().map(|p| s(p).to_owned()));
        v.extend(extra.iter().map(|e| (*e).to_owned()));
        v
    };
    let run = |a: Vec<String>| ispkit(&a.iter().map(String::as_str).collect::<Vec<_>>());

    let o = run(args(&[]));
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(err.contains("8 of 10 experiments present"), "{err}");
    assert!(err.contains("shard 2/4 missing: experiments 2, 6"), "{err}");
    assert!(
        err.contains(&format!("{}: no summary.json", parts[2].display())),
        "{err}"
    );
    assert!(err.contains("--partial"), "{err}");
    assert!(o.stdout.is_empty());

    // --partial merges the rest, says so, and records what is missing.
    let partial = dir.path().join("partial.json");
    let o = run(args(&["--partial", "--out", s(&partial)]));
    ok(&o);
    assert!(stderr(&o).contains("a partial result"), "{}", stderr(&o));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&partial).unwrap()).unwrap();
    assert_eq!(v["experiments"].as_array().unwrap().len(), 8);
    assert_eq!(v["partial"]["shard_count"], 4);
    assert_eq!(v["partial"]["missing_shards"], serde_json::json!([2]));
    assert_eq!(v["partial"]["experiments"], serde_json::json!([2, 6]));

    // A later merge does not take it for a whole campaign...
    let o = ispkit(&["merge", s(&partial)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("shard 2/4 missing"), "{}", stderr(&o));
    // ...nor does the report.
    let report_dir = dir.path().join("partial-report");
    std::fs::create_dir(&report_dir).unwrap();
    std::fs::copy(&partial, report_dir.join("summary.json")).unwrap();
    ok(&ispkit(&["-q", "report", s(&report_dir)]));
    let html = std::fs::read_to_string(report_dir.join("index.html")).unwrap();
    assert!(
        html.contains("A partial merge: 8 of the campaign's 10 experiments"),
        "the report does not say the summary is partial"
    );

    // Shard 2 rerun alone completes it: with the partial summary, or with
    // the other shards, the merge is the single run byte for byte.
    shard(&sc, dir.path(), 2, 4);
    let merged = dir.path().join("merged.json");
    ok(&ispkit(&[
        "merge",
        s(&partial),
        s(&parts[2]),
        "--out",
        s(&merged),
    ]));
    let single = std::fs::read(whole.join("summary.json")).unwrap();
    assert_eq!(std::fs::read(&merged).unwrap(), single);
    let o = run(args(&[]));
    ok(&o);
    let stdout = String::from_utf8(o.stdout).unwrap();
    assert_eq!(stdout.trim_end().as_bytes(), single.as_slice());
}

#[test]
fn a_shard_holding_only_some_of_its_experiments_is_named_incomplete() {
    let dir = tempfile::tempdir().unwrap();
    let sc = short_scenario(dir.path());
    let a = shard(&sc, dir.path(), 0, 2);
    let b = shard(&sc, dir.path(), 1, 2);
    // Shard 1/2 lost its experiment 5 (a summary edited or cut short).
    let file = b.join("summary.json");
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
    let exps = v["experiments"].as_array_mut().unwrap();
    exps.retain(|e| e["index"] != 5);
    std::fs::write(&file, serde_json::to_string(&v).unwrap()).unwrap();
    let o = ispkit(&["merge", s(&a), s(&b)]);
    assert_eq!(o.status.code(), Some(2));
    let err = stderr(&o);
    assert!(
        err.contains("shard 1/2 incomplete: 4 of its 5 experiments present, missing 5"),
        "{err}"
    );
    // No part finished at all.
    let empty = dir.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    let o = ispkit(&["merge", s(&empty)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("no finished part to merge"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn sweep_shards_merge_into_the_single_sweep_byte_for_byte() {
    let dir = tempfile::tempdir().unwrap();
    let sc = short_scenario(dir.path());
    let sweep = |extra: &[&str]| {
        let mut args = vec![
            "-q",
            "sweep",
            s(&sc),
            "--key",
            "carrier.yaw.frequency_hz",
            "--values",
            "0.1:1:4",
            "--key",
            "controller.pi.kp",
            "--values",
            "0.5,1",
            "--experiments",
            "2",
        ];
        args.extend_from_slice(extra);
        let o = ispkit(&args);
        ok(&o);
        o
    };
    let whole = dir.path().join("whole");
    let printed = sweep(&["--out", s(&whole)]).stdout;
    let parts: Vec<PathBuf> = (0..3)
        .map(|i| {
            let out = dir.path().join(format!("part{i}"));
            let spec = format!("{i}/3");
            sweep(&["--shard", &spec, "--out", s(&out)]);
            assert!(out.join("sweep-part.json").exists());
            out
        })
        .collect();
    let merged = dir.path().join("merged");
    let o = ispkit(&[
        "merge",
        s(&parts[2]),
        s(&parts[0]),
        s(&parts[1]),
        "--out",
        s(&merged),
    ]);
    ok(&o);
    assert_eq!(o.stdout, printed, "the merge prints the sweep's CSV");
    for f in ["sweep.csv", "sweep.json", "sweep.svg"] {
        assert_eq!(
            std::fs::read(merged.join(f)).unwrap(),
            std::fs::read(whole.join(f)).unwrap(),
            "{f}"
        );
    }
    assert!(!merged.join("sweep-part.json").exists());

    // Shard 1 missing: named, and --partial writes what is there, marked.
    let o = ispkit(&["merge", s(&parts[0]), s(&parts[2])]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("shard 1/3 missing: points 1, 4, 7"),
        "{}",
        stderr(&o)
    );
    let partial = dir.path().join("partial");
    ok(&ispkit(&[
        "merge",
        s(&parts[0]),
        s(&parts[2]),
        "--partial",
        "--out",
        s(&partial),
    ]));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(partial.join("sweep-part.json")).unwrap())
            .unwrap();
    assert_eq!(v["partial"]["missing_shards"], serde_json::json!([1]));
    assert_eq!(v["points"].as_array().unwrap().len(), 5);
    // The partial merge and the missing shard give the whole sweep.
    let completed = dir.path().join("completed");
    ok(&ispkit(&[
        "merge",
        s(&partial),
        s(&parts[1]),
        "--out",
        s(&completed),
    ]));
    for f in ["sweep.csv", "sweep.json", "sweep.svg"] {
        assert_eq!(
            std::fs::read(completed.join(f)).unwrap(),
            std::fs::read(whole.join(f)).unwrap(),
            "{f}"
        );
    }
    // A part of another sweep is refused, naming its file.
    let other = dir.path().join("other");
    let o = ispkit(&[
        "-q",
        "sweep",
        s(&sc),
        "--key",
        "carrier.yaw.frequency_hz",
        "--values",
        "0.2:1:4",
        "--key",
        "controller.pi.kp",
        "--values",
        "0.5,1",
        "--experiments",
        "2",
        "--shard",
        "1/3",
        "--out",
        s(&other),
    ]);
    ok(&o);
    let o = ispkit(&["merge", s(&parts[0]), s(&other), s(&parts[2])]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains(&format!(
            "{}: a part of another sweep",
            other.join("sweep-part.json").display()
        )),
        "{}",
        stderr(&o)
    );
    // Campaign and sweep parts do not mix.
    let c = shard(&sc, dir.path(), 0, 2);
    let o = ispkit(&["merge", s(&c), s(&parts[0])]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("merge the parts of one campaign or one sweep"));
}
