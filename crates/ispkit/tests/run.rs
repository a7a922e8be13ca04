//! `ispkit run`, `merge` and `scenario`, run as a user runs them.

#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a failure is the test failing

mod common;
use common::*;
use std::path::{Path, PathBuf};

/// CB-1 PA with noise, drift and a drawn environment, 3 s long: every
/// experiment differs, so determinism is tested for real.
fn noisy_scenario(dir: &Path) -> PathBuf {
    let text = with_noisy_gyro(&shortened("cb1-pa", "3.0", "1.0"))
        + "\n[environment]\nfriction_scale_std = 0.1\nke_scale_std = 0.05\nfriction_drift_std = 0.01\nrandom_turbulence_phase = true\n\n[experiments]\ncount = 6\nseed = 42\n";
    write_file(dir, "noisy.toml", &text)
}

#[test]
fn cb1_run_prints_the_reference_isolation() {
    let s = scenarios().join("cb1-nffcs.toml");
    let v = json_of(&ispkit(&["run", s.to_str().unwrap(), "--json"]));
    let phi = v["isolation_percent"].as_f64().unwrap();
    assert!((phi - 3.456227).abs() < 5e-7, "{phi}");
    let e = &v["experiments"][0];
    assert!(e["seed"].is_u64());
    assert!((e["isolation_percent"].as_f64().unwrap() - phi).abs() < 1e-12);
    let text = ispkit(&["run", s.to_str().unwrap()]);
    let text = String::from_utf8(text.stdout).unwrap();
    assert!(text.contains("isolation 3.4562 %"), "{text}");
}

#[test]
fn campaigns_are_bitwise_identical_for_any_thread_count_and_shards_merge_back() {
    let dir = tempfile::tempdir().unwrap();
    let s = noisy_scenario(dir.path());
    let s = s.to_str().unwrap();
    let one = ispkit(&["run", s, "--threads", "1", "--json"]);
    let two = ispkit(&["run", s, "--threads", "2", "--json"]);
    assert_eq!(one.stdout, two.stdout, "thread count changed the results");
    let whole = json_of(&one);
    let exps = whole["experiments"].as_array().unwrap();
    assert_eq!(exps.len(), 6);
    let phis: Vec<f64> = exps
        .iter()
        .map(|e| e["isolation_percent"].as_f64().unwrap())
        .collect();
    assert!(
        phis.windows(2).all(|w| (w[0] - w[1]).abs() > 1e-9),
        "experiments should differ: {phis:?}"
    );
    // Shards 0/2 and 1/2, merged, give the whole campaign's summary exactly.
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    for (shard, out) in [("0/2", &a), ("1/2", &b)] {
        ispkit_ok(&[
            "run",
            s,
            "--shard",
            shard,
            "--out",
            out.to_str().unwrap(),
            "-q",
        ]);
        assert!(out.join("summary.json").exists());
        assert!(
            out.join(format!("experiment-000{}.csv", &shard[..1]))
                .exists()
        );
    }
    let merged = ispkit(&["merge", a.to_str().unwrap(), b.to_str().unwrap()]);
    let merged = json_of(&merged);
    assert_eq!(merged["experiments"], whole["experiments"]);
    assert_eq!(
        merged["isolation_percent"].as_f64().unwrap().to_bits(),
        whole["isolation_percent"].as_f64().unwrap().to_bits()
    );
    // A missing shard is an error that names it.
    let err = ispkit_fails(&["merge", a.to_str().unwrap()], 2);
    assert!(
        err.contains("shard 1/2 missing: experiments 1, 3, 5"),
        "{err}"
    );
}

#[test]
fn recorded_signals_have_the_documented_columns() {
    let (_dir, s, out) = run_folder(noisy_scenario, "out");
    let o = ispkit(&campaign(&s, "1", &out, &[]));
    assert!(o.status.success());
    let csv = std::fs::read_to_string(out.join("experiment-0000.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert_eq!(
        header,
        "t,w,w1,w1_gyro,w2,w2_hat,w2a_hat,theta2,v,u,ff,w_obs,s0,status,fallback,gain"
    );
    assert_eq!(csv.lines().count(), 3001);
}

#[test]
fn scenario_default_is_valid_and_check_names_bad_keys() {
    let dir = tempfile::tempdir().unwrap();
    let o = ispkit(&["scenario", "default"]);
    assert!(o.status.success());
    let p = dir.path().join("default.toml");
    std::fs::write(&p, &o.stdout).unwrap();
    let o = ispkit_ok(&["scenario", "check", p.to_str().unwrap()]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("valid (12000 periods"));
    for s in ["cb1-pi", "cb1-nffcs", "cb1-pa", "cb1-rls"] {
        let f = scenarios().join(format!("{s}.toml"));
        assert!(
            ispkit(&["scenario", "check", f.to_str().unwrap()])
                .status
                .success(),
            "{s}"
        );
    }
    let cases = [
        ("[plant]\ninertia = -1.0\n", "`plant.inertia`"),
        ("[plant]\ninertial = 1.0\n", "unknown field `inertial`"),
        ("[controller.pi]\nkp = -1.0\n", "`controller.pi.kp`"),
        (
            "[controller.law.rls]\nlambda = 0.0\n",
            "`controller.law.rls.lambda`",
        ),
        ("[metric]\nsettle = 20.0\n", "`metric.settle`"),
        (
            "[carrier.yaw]\nkind = \"sine\"\nfrequency_hz = -1.0\n",
            "carrier.yaw.frequency_hz",
        ),
    ];
    for (text, message) in cases {
        std::fs::write(&p, text).unwrap();
        let o = ispkit(&["scenario", "check", p.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(2), "{text}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(message), "{text}: {err}");
    }
}

#[test]
fn a_still_carrier_run_reports_and_its_saved_scenario_runs_again() {
    // The paper platform (its compensator a model file next to it) on a
    // still turntable, 1 s: no isolation, which `report` must show as such;
    // and the `scenario.toml` that `run --out` saves names the model file
    // so that it runs from the output folder as the original did.
    let tmp = tempfile::tempdir().unwrap();
    let src = tmp.path().join("src");
    std::fs::create_dir(&src).unwrap();
    std::fs::copy(
        scenarios().join("paper-platform-model.toml"),
        src.join("paper-platform-model.toml"),
    )
    .unwrap();
    let text = std::fs::read_to_string(scenarios().join("paper-platform.toml"))
        .unwrap()
        .replace("duration = 12.0", "duration = 1.0")
        .replace("settle = 6.0", "settle = 0.5")
        .replace("count = 10", "count = 1")
        .replace(
            "kind = \"sine\"   # the turntable's",
            "kind = \"zero\"   # the turntable's",
        )
        .replace("amplitude = 3.141592653589793\n", "")
        .replace("frequency_hz = 0.16666666666666666\n", "");
    let scenario = src.join("still.toml");
    std::fs::write(&scenario, text).unwrap();
    let out_dir = tmp.path().join("out");
    let first = json_of(&ispkit(&[
        "run",
        scenario.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
        "--json",
    ]));
    assert!(first["isolation_percent"].is_null(), "{first}");
    ispkit_ok(&["report", out_dir.to_str().unwrap()]);
    let html = std::fs::read_to_string(out_dir.join("index.html")).unwrap();
    assert!(html.contains("still carrier"));
    // The saved copy, run from elsewhere, gives the same experiment.
    let again = json_of(&ispkit(&[
        "run",
        out_dir.join("scenario.toml").to_str().unwrap(),
        "--json",
    ]));
    assert_eq!(
        first["experiments"][0]["max_residual_deg_s"],
        again["experiments"][0]["max_residual_deg_s"]
    );
}

/// A still carrier (no turbulence) makes `s0`'s normalized standard
/// deviation and the isolation non-finite; the summary `run --out` writes
/// must still be read back by `merge` and `report` (issue 13, item 2).
#[test]
fn a_summary_with_non_finite_statistics_reads_back_in_merge_and_report() {
    let dir = tempfile::tempdir().unwrap();
    let text = shortened("cb1-pa", "2.0", "1.0")
        .replace("amplitude = 3.141592653589793", "amplitude = 0.0");
    assert!(text.contains("amplitude = 0.0"));
    let s = write_file(dir.path(), "still.toml", &text);
    let out = dir.path().join("o");
    ispkit_ok(&campaign(&s, "2", &out, &[]));
    let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
    assert!(summary.contains("\"normalized_std\""), "{summary}");
    for cmd in ["merge", "report"] {
        let o = ispkit(&[cmd, out.to_str().unwrap()]);
        assert!(
            o.status.success(),
            "{cmd}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    let merged = ispkit(&["merge", out.to_str().unwrap()]);
    let v: serde_json::Value = serde_json::from_slice(&merged.stdout).unwrap();
    assert_eq!(v["total_experiments"].as_u64(), Some(2));
    assert!(v["isolation_percent"].is_null(), "{v}");
}

/// `merge` refuses parts of different campaigns that share a name, seed and
/// size (another controller setting), an experiment index outside the
/// campaign and an experiment in two files, naming the file (issue 13,
/// item 3).
#[test]
fn merge_refuses_parts_of_other_campaigns_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let a = shortened("cb1-pa", "1.0", "0.5");
    let b = a.replace("u_ref = 0.0", "u_ref = 0.1");
    assert_ne!(a, b);
    let run = |text: &str, shard: &str, name: &str| {
        let s = write_file(dir.path(), &format!("{name}.toml"), text);
        let out = dir.path().join(name);
        ispkit_ok(&campaign(&s, "4", &out, &["--shard", shard]));
        out.join("summary.json")
    };
    let first = run(&a, "0/2", "a0");
    let same = run(&a, "1/2", "a1");
    let other = run(&b, "1/2", "b1");
    let merge_parts = |parts: &[&Path]| ispkit(&merge(parts, &[]));
    let v = json_of(&merge_parts(&[&first, &same]));
    assert_eq!(v["experiments"].as_array().unwrap().len(), 4);

    let err = assert_exit(&merge_parts(&[&first, &other]), 2);
    assert!(
        err.contains(&format!("{}:", other.display()))
            && err.contains("fingerprint")
            && err.contains(&first.display().to_string()),
        "{err}"
    );

    let text = std::fs::read_to_string(&first).unwrap();
    assert!(text.contains("\"index\": 2,"));
    let bad = dir.path().join("bad.json");
    std::fs::write(&bad, text.replace("\"index\": 2,", "\"index\": 999,")).unwrap();
    let err = assert_exit(&merge_parts(&[&bad, &same]), 2);
    assert!(
        err.contains(&format!("{}:", bad.display())) && err.contains("999"),
        "{err}"
    );

    let err = assert_exit(&merge_parts(&[&first, &first]), 2);
    assert!(err.contains("is also in"), "{err}");
}
