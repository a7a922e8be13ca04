//! `ispkit reproduce --quick` and `ispkit calibrate`, run as a user runs them:
//! the shape of the output, and the paper's figures beside ours.

#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a failure is the test failing

use std::path::Path;
use std::process::Command;

fn root() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

#[test]
fn reproduce_quick_prints_every_table_as_json_and_writes_the_report() {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_ispkit"))
        .current_dir(root())
        .args(["reproduce", "--quick", "--json", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for row in ["pi", "pi_nffcs", "pa_mrac", "rls_mrac"] {
        let r = &j["rows"][row];
        let each: Vec<f64> = r["experiments"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        assert_eq!(each.len(), 3, "{row}: --quick runs three experiments");
        let mean = each.iter().sum::<f64>() / 3.0;
        let reported = r["isolation_percent"].as_f64().unwrap();
        assert!(
            (reported - mean).abs() < 1e-9,
            "{row}: mean {mean} vs {reported}"
        );
        assert!(reported.is_finite() && reported > 0.0, "{row}: {reported}");
        assert!(r["paper_percent"].as_f64().unwrap() > 0.0);
    }
    // The paper's Section II.B rows are the calibration targets.
    assert_eq!(j["rows"]["pi"]["paper_percent"].as_f64(), Some(23.01));
    assert_eq!(j["rows"]["pi_nffcs"]["paper_percent"].as_f64(), Some(13.40));
    let t = &j["table1"];
    for k in [
        "a_pos",
        "b_pos",
        "a_neg",
        "b_neg",
        "rmse",
        "b0",
        "s0",
        "mrac_period_ms",
    ] {
        assert!(t[k].as_f64().unwrap().is_finite(), "table1.{k}");
    }
    // b0 = sqrt(b+ b-) (Eq. 6 with Table I's split).
    let b0 = (t["b_pos"].as_f64().unwrap() * t["b_neg"].as_f64().unwrap()).sqrt();
    assert!((b0 - t["b0"].as_f64().unwrap()).abs() < 1e-12);
    // The MRAC period is where the process is a one-step delay, as in Table I.
    assert!(t["a_pooled"].as_f64().unwrap() <= 0.05);
    assert!(t["mrac_period_ms"].as_f64().unwrap() < 100.0);
    let tr = &j["tracking_simulation"];
    assert!(tr["pa_isolation_percent"].as_f64().unwrap().is_finite());
    assert!(tr["rls_isolation_percent"].as_f64().unwrap().is_finite());
    assert!(j["s0_statistics"]["pa"]["range"].as_f64().unwrap() >= 0.0);
    assert!(j["s0_statistics"]["rls"]["range"].as_f64().unwrap() >= 0.0);
    assert!(j["seconds"].as_f64().unwrap() > 0.0);
    let vl = &j["velocity_loop"];
    assert_eq!(vl["parameters"].as_array().unwrap().len(), 24);
    assert!(vl["rmse_deg_s"].as_f64().unwrap() > 0.0);
    // The report and the data behind its figures.
    let html = std::fs::read_to_string(dir.path().join("index.html")).unwrap();
    assert!(html.contains("<svg"), "figures are inline SVG");
    for f in [
        "fig4.csv",
        "fig9.csv",
        "fig10.csv",
        "friction-fit.csv",
        "identified-model.toml",
    ] {
        assert!(dir.path().join(f).is_file(), "{f}");
    }
}

#[test]
fn calibrate_rejects_bad_targets_with_exit_code_2() {
    let out = Command::new(env!("CARGO_BIN_EXE_ispkit"))
        .current_dir(root())
        .args(["calibrate", "--pi=0"])
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains("must be positive"));
}

#[test]
fn the_shipped_platform_meets_its_two_calibration_targets() {
    // `calibrate` evaluates the shipped values first: one evaluation must
    // already be within 0.25 points of both targets (the paper's 23.01 % and
    // 13.40 %), else the calibration in the file is stale.
    let out = Command::new(env!("CARGO_BIN_EXE_ispkit"))
        .current_dir(root())
        .args(["calibrate", "--max-evaluations", "1", "--json"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(j["converged"], true);
    let e = &j["evaluations"][0];
    let pi = e["pi_percent"].as_f64().unwrap();
    let nffcs = e["pi_nffcs_percent"].as_f64().unwrap();
    assert!((pi - 23.01).abs() <= 0.25, "PI {pi}");
    assert!((nffcs - 13.40).abs() <= 0.25, "PI+NFFCS {nffcs}");
    assert!((e["friction_level"].as_f64().unwrap() - 1.0).abs() < 1e-12);
}
