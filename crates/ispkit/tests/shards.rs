//! Campaigns and sweeps split into shards: `merge` names the shards that are
//! missing or did not finish, `--partial` merges what is there and marks it,
//! and sweep shards merge back into the single sweep byte for byte.

#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a failure is the test failing

mod common;
use common::*;
use std::path::{Path, PathBuf};

/// CB-1 PA, 1 s long, each experiment with its own environment draw.
fn short_scenario(dir: &Path) -> PathBuf {
    let text = shortened("cb1-pa", "1.0", "0.5")
        + "\n[environment]\nfriction_scale_std = 0.1\nrandom_turbulence_phase = true\n";
    write_file(dir, "short.toml", &text)
}

/// Runs shard `i/n` of a campaign of 10 into `dir/shard-i`.
fn shard(scenario: &Path, dir: &Path, i: u32, n: u32) -> PathBuf {
    let out = dir.join(format!("shard-{i}"));
    let spec = format!("{i}/{n}");
    ispkit_ok(&campaign(scenario, "10", &out, &["-q", "--shard", &spec]));
    out
}

#[test]
fn merge_names_missing_and_unfinished_shards_and_partial_merges_are_marked() {
    let (dir, sc, whole) = run_folder(short_scenario, "whole");
    ispkit_ok(&campaign(&sc, "10", &whole, &["-q"]));
    let parts: Vec<PathBuf> = (0..4).map(|i| shard(&sc, dir.path(), i, 4)).collect();
    // Shard 2 did not finish: its folder is there, its summary is not.
    std::fs::remove_file(parts[2].join("summary.json")).unwrap();
    let args = |extra: &[&str]| -> Vec<String> {
        let mut v = vec!["merge".to_owned()];
        v.extend(parts.iter().map(|p| arg(p).to_owned()));
        v.extend(extra.iter().map(|e| (*e).to_owned()));
        v
    };
    let run = |a: Vec<String>| ispkit(&a.iter().map(String::as_str).collect::<Vec<_>>());

    let o = run(args(&[]));
    let err = assert_exit(&o, 2);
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
    let o = run(args(&["--partial", "--out", arg(&partial)]));
    assert_ok(&o);
    assert!(
        stderr_of(&o).contains("a partial result"),
        "{}",
        stderr_of(&o)
    );
    let v = read_json(&partial);
    assert_eq!(v["experiments"].as_array().unwrap().len(), 8);
    assert_eq!(v["partial"]["shard_count"], 4);
    assert_eq!(v["partial"]["missing_shards"], serde_json::json!([2]));
    assert_eq!(v["partial"]["experiments"], serde_json::json!([2, 6]));

    // A later merge does not take it for a whole campaign...
    let err = ispkit_fails(&["merge", arg(&partial)], 2);
    assert!(err.contains("shard 2/4 missing"), "{err}");
    // ...nor does the report.
    let report_dir = dir.path().join("partial-report");
    std::fs::create_dir(&report_dir).unwrap();
    std::fs::copy(&partial, report_dir.join("summary.json")).unwrap();
    ispkit_ok(&["-q", "report", arg(&report_dir)]);
    let html = std::fs::read_to_string(report_dir.join("index.html")).unwrap();
    assert!(
        html.contains("A partial merge: 8 of the campaign's 10 experiments"),
        "the report does not say the summary is partial"
    );

    // Shard 2 rerun alone completes it: with the partial summary, or with
    // the other shards, the merge is the single run byte for byte.
    shard(&sc, dir.path(), 2, 4);
    let merged = dir.path().join("merged.json");
    ispkit_ok(&merge(&[&partial, &parts[2]], &["--out", arg(&merged)]));
    let single = std::fs::read(whole.join("summary.json")).unwrap();
    assert_eq!(std::fs::read(&merged).unwrap(), single);
    let o = run(args(&[]));
    assert_ok(&o);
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
    let mut v = read_json(&file);
    let exps = v["experiments"].as_array_mut().unwrap();
    exps.retain(|e| e["index"] != 5);
    std::fs::write(&file, serde_json::to_string(&v).unwrap()).unwrap();
    let err = ispkit_fails(&["merge", arg(&a), arg(&b)], 2);
    assert!(
        err.contains("shard 1/2 incomplete: 4 of its 5 experiments present, missing 5"),
        "{err}"
    );
    // No part finished at all.
    let empty = dir.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    let err = ispkit_fails(&["merge", arg(&empty)], 2);
    assert!(err.contains("no finished part to merge"), "{err}");
}

#[test]
fn sweep_shards_merge_into_the_single_sweep_byte_for_byte() {
    let dir = tempfile::tempdir().unwrap();
    let sc = short_scenario(dir.path());
    // The sweep over the frequencies `frequencies_hz` and two gains.
    let run_sweep = |frequencies_hz: &str, extra: &[&str]| {
        let mut args = sweep(
            &sc,
            "carrier.yaw.frequency_hz",
            frequencies_hz,
            &["-q", "--key", "controller.pi.kp", "--values", "0.5,1"],
        );
        args.extend(["--experiments", "2"]);
        args.extend_from_slice(extra);
        ispkit_ok(&args)
    };
    let whole = dir.path().join("whole");
    let printed = run_sweep("0.1:1:4", &["--out", arg(&whole)]).stdout;
    let parts: Vec<PathBuf> = (0..3)
        .map(|i| {
            let out = dir.path().join(format!("part{i}"));
            let spec = format!("{i}/3");
            run_sweep("0.1:1:4", &["--shard", &spec, "--out", arg(&out)]);
            assert!(out.join("sweep-part.json").exists());
            out
        })
        .collect();
    let merged = dir.path().join("merged");
    let o = ispkit_ok(&merge(
        &[&parts[2], &parts[0], &parts[1]],
        &["--out", arg(&merged)],
    ));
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
    let err = ispkit_fails(&["merge", arg(&parts[0]), arg(&parts[2])], 2);
    assert!(err.contains("shard 1/3 missing: points 1, 4, 7"), "{err}");
    let partial = dir.path().join("partial");
    ispkit_ok(&merge(
        &[&parts[0], &parts[2]],
        &["--partial", "--out", arg(&partial)],
    ));
    let v = read_json(&partial.join("sweep-part.json"));
    assert_eq!(v["partial"]["missing_shards"], serde_json::json!([1]));
    assert_eq!(v["points"].as_array().unwrap().len(), 5);
    // The partial merge and the missing shard give the whole sweep.
    let completed = dir.path().join("completed");
    ispkit_ok(&merge(&[&partial, &parts[1]], &["--out", arg(&completed)]));
    for f in ["sweep.csv", "sweep.json", "sweep.svg"] {
        assert_eq!(
            std::fs::read(completed.join(f)).unwrap(),
            std::fs::read(whole.join(f)).unwrap(),
            "{f}"
        );
    }
    // A part of another sweep is refused, naming its file.
    let other = dir.path().join("other");
    run_sweep("0.2:1:4", &["--shard", "1/3", "--out", arg(&other)]);
    let err = ispkit_fails(&["merge", arg(&parts[0]), arg(&other), arg(&parts[2])], 2);
    assert!(
        err.contains(&format!(
            "{}: a part of another sweep",
            other.join("sweep-part.json").display()
        )),
        "{err}"
    );
    // Campaign and sweep parts do not mix.
    let c = shard(&sc, dir.path(), 0, 2);
    let err = ispkit_fails(&["merge", arg(&c), arg(&parts[0])], 2);
    assert!(err.contains("merge the parts of one campaign or one sweep"));
}
