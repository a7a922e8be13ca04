//! `ispkit reproduce --quick` and `ispkit calibrate`, run as a user runs them:
//! the shape of the output, and the paper's figures beside ours.

#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a failure is the test failing
#![allow(clippy::float_cmp)] // fixed values are compared as the copies they are

mod common;
use common::*;
use std::path::Path;

fn root() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

#[test]
fn reproduce_quick_prints_every_table_as_json_and_writes_the_report() {
    let dir = tempfile::tempdir().unwrap();
    let out = ispkit_ok_in(
        root(),
        &["reproduce", "--quick", "--json", "--out", arg(dir.path())],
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
    // The paper's Section II.B rows are the calibration targets: what
    // `calibrate` aims at by default is what `reproduce` prints beside them.
    let help = ispkit(&["calibrate", "--help"]);
    let help = String::from_utf8_lossy(&help.stdout);
    // The defaults are printed with the paper's digits (13.40, not 13.4).
    let defaults: Vec<&str> = help
        .split("[default: ")
        .skip(1)
        .filter_map(|s| s.split(']').next())
        .collect();
    for (row, printed) in [("pi", "23.01"), ("pi_nffcs", "13.40")] {
        let p = j["rows"][row]["paper_percent"].as_f64().unwrap();
        assert!(
            defaults.contains(&printed) && printed.parse::<f64>().unwrap() == p,
            "{row}: {p} is not a calibration target as the paper prints it in\n{help}"
        );
    }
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
    // b0 = sqrt(b+ b-) (Eq. (6) with Table I's split).
    let b0 = (t["b_pos"].as_f64().unwrap() * t["b_neg"].as_f64().unwrap()).sqrt();
    assert!((b0 - t["b0"].as_f64().unwrap()).abs() < 1e-12);
    // The MRAC runs at the velocity loop's period (n_k = 1, Section III.A):
    // the platform's `mrac_divider` is 1 and its period 1 ms.
    assert_eq!(t["mrac_period_ms"].as_f64(), Some(1.0));
    // Each estimate with its 95 % interval, which contains it.
    for k in ["a_pos", "b_pos", "a_neg", "b_neg", "b0", "s0"] {
        let ci = t["ci95"][k].as_array().unwrap();
        let (lo, hi) = (ci[0].as_f64().unwrap(), ci[1].as_f64().unwrap());
        let v = t[k].as_f64().unwrap();
        assert!(lo <= v && v <= hi, "table1.{k} = {v} outside [{lo}, {hi}]");
    }
    // The paper's bounds hold: a in [0, 1), b in (0, 2].
    for k in ["a_pos", "a_neg"] {
        let a = t[k].as_f64().unwrap();
        assert!((0.0..1.0).contains(&a), "{k} {a}");
    }
    for k in ["b_pos", "b_neg"] {
        let b = t[k].as_f64().unwrap();
        assert!(b > 0.0 && b <= 2.0, "{k} {b}");
    }
    assert_eq!(t["simulation_ga"]["objective"], "simulation");
    assert_eq!(t["one_step"]["objective"], "one-step");
    // What the MRAC does with each fit, measured.
    let by_fit = j["mrac_by_fit"].as_array().unwrap();
    assert_eq!(by_fit.len(), 2);
    assert!(
        (by_fit[0]["pa_percent"].as_f64().unwrap()
            - j["rows"]["pa_mrac"]["isolation_percent"].as_f64().unwrap())
        .abs()
            < 1e-12
    );
    // Every what-if is reported for all four rows.
    let whatifs = j["what_if"].as_array().unwrap();
    assert!(!whatifs.is_empty());
    for w in whatifs {
        for row in ["pi", "pi_nffcs", "pa_mrac", "rls_mrac"] {
            assert!(w["rows"][row].as_f64().unwrap().is_finite(), "{w}");
        }
    }
    // Rows: the start-up peak over the first second.
    for row in ["pi", "pi_nffcs", "pa_mrac", "rls_mrac"] {
        assert!(j["rows"][row]["startup_peak_deg_s"].as_f64().unwrap() > 0.0);
    }
    // The s0 statistics say their window: the isolation window (--quick:
    // settle 3 s of 9 s).
    let w = j["s0_statistics"]["window_s"].as_array().unwrap();
    assert_eq!((w[0].as_f64(), w[1].as_f64()), (Some(3.0), Some(9.0)));
    // The sensor chain: one entry per signal, in the platform's loop order
    // (the paper crate's tests pin the keys), each with its part class, its
    // named figures and their source.
    let chain = j["sensor_chain"].as_array().unwrap();
    let keys: Vec<&str> = chain
        .iter()
        .map(|e| e["scenario_key"].as_str().unwrap())
        .collect();
    let platform_chain = ispkit_paper::reproduction::sensor_chain(
        &ispkit_paper::platform::default_platform().unwrap(),
    )
    .unwrap();
    let platform_keys: Vec<&str> = platform_chain
        .iter()
        .map(|e| e.scenario_key.as_str())
        .collect();
    assert_eq!(keys, platform_keys);
    for e in chain {
        for k in ["signal", "part_class", "source"] {
            assert!(e[k].as_str().is_some_and(|t| !t.is_empty()), "{k}: {e}");
        }
        let figures = e["figures"].as_object().unwrap();
        assert!(figures["model"].as_str().is_some(), "{e}");
        // The mechanical resolution, whatever the chain: 360 / (n 2^bits)
        // deg, and the same in urad.
        if let Some(deg) = figures.get("resolution_deg").and_then(|v| v.as_f64()) {
            let bits = figures["bits"].as_f64().unwrap();
            let n = figures
                .get("speed_ratio")
                .and_then(|v| v.as_f64())
                .unwrap_or(1.0);
            assert!((deg * n * bits.exp2() - 360.0).abs() < 1e-9, "{e}");
            let urad = figures["resolution_urad"].as_f64().unwrap();
            assert!((urad - deg.to_radians() * 1e6).abs() < 1e-9 * urad, "{e}");
        }
    }
    for rate in &chain[2..5] {
        if rate["scenario_key"].as_str().unwrap().ends_with("_rate") {
            assert!(rate["figures"]["estimator"].as_str().is_some(), "{rate}");
        }
    }
    // No fitted parameter sits silently on a bound.
    let vl = &j["velocity_loop"];
    let warnings: Vec<&str> = strings(&vl["warnings"]);
    for p in vl["parameters_at_bounds"].as_array().unwrap() {
        let p = p.as_str().unwrap();
        assert!(
            warnings
                .iter()
                .any(|w| w.contains(p) && w.contains("bound")),
            "{p} is on a bound without a warning"
        );
    }
    assert!(vl["curve_error_percent"].as_f64().unwrap().is_finite());
    // What the Eq. (20) record does not identify is held at stated values,
    // with its reason, and is never reported on a bound: the Stribeck
    // velocities at the class's 0.074 rad/s, the exponents at 2 and the
    // viscous coefficients at 0, in all four sub-movements.
    let fixed = vl["fixed_parameters"].as_array().unwrap();
    assert_eq!(fixed.len(), 12, "{fixed:?}");
    let at_bounds: Vec<&str> = strings(&vl["parameters_at_bounds"]);
    let parameters = vl["parameters"].as_array().unwrap();
    for x in fixed {
        let name = x["name"].as_str().unwrap();
        let value = x["value"].as_f64().unwrap();
        let want = if name.ends_with(".exponent") {
            2.0
        } else if name.ends_with(".stribeck_velocity") {
            0.074
        } else {
            0.0
        };
        assert_eq!(value, want, "{name}");
        assert!(!x["reason"].as_str().unwrap().is_empty(), "{name}");
        assert!(
            !at_bounds.contains(&name),
            "{name} is fixed, not on a bound"
        );
        // Its value comes back exactly, with its value as its interval.
        let p = parameters
            .iter()
            .find(|p| p[0].as_str() == Some(name))
            .unwrap();
        assert_eq!(p[1].as_f64(), Some(want), "{name}");
        assert_eq!(p[2][0].as_f64(), Some(want), "{name}");
        assert_eq!(p[2][1].as_f64(), Some(want), "{name}");
    }
    let tr0 = &j["tracking_simulation"];
    assert_eq!(tr0["initial_error_deg_s"].as_array().unwrap().len(), 2);
    assert_eq!(tr0["convergence_ms"].as_array().unwrap().len(), 2);
    // The RMS companion of Eq. (1): finite, and never above the maximum's
    // ratio (an RMS of a signal is at most its peak, and the turbulence's
    // RMS is its peak over sqrt 2 over a whole period: so at most sqrt 2
    // times Eq. (1)).
    for (i, law) in ["pa", "rls"].iter().enumerate() {
        let rms = tr0["rms_percent"][i].as_f64().unwrap();
        let max = tr0[format!("{law}_isolation_percent")].as_f64().unwrap();
        assert!(
            rms.is_finite() && rms <= std::f64::consts::SQRT_2 * max + 1e-9,
            "{law}: {rms} vs {max}"
        );
    }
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
fn reproduce_runs_from_any_folder_on_the_built_in_platform() {
    // A folder without scenarios/: the built-in platform is used. The
    // platform written out by `scenario default --paper-platform` is the
    // same one.
    let dir = tempfile::tempdir().unwrap();
    ispkit_ok_in(
        dir.path(),
        &["scenario", "default", "--paper-platform", "platform"],
    );
    let written = std::fs::read_to_string(dir.path().join("platform/paper-platform.toml")).unwrap();
    let shipped = std::fs::read_to_string(root().join("scenarios/paper-platform.toml")).unwrap();
    assert_eq!(written, shipped);
    assert!(
        dir.path()
            .join("platform/paper-platform-model.toml")
            .is_file()
    );
    let bad = ispkit_in(dir.path(), &["reproduce", "--scenario", "missing.toml"]);
    assert_eq!(bad.status.code(), Some(2));
}

#[test]
fn calibrate_rejects_bad_targets_with_exit_code_2() {
    let err = assert_exit(&ispkit_in(root(), &["calibrate", "--pi=0"]), 2);
    assert!(err.contains("must be positive"));
}

#[test]
fn calibrate_hands_its_threads_to_the_campaigns() {
    // A thread count the campaigns refuse stops the first campaign, before
    // any simulation: `--threads` reaches them instead of being ignored.
    let err = assert_exit(&ispkit_in(root(), &["calibrate", "--threads", "100000"]), 2);
    assert!(
        err.contains("`--threads`: 100000 threads: at most 1024 are accepted"),
        "{err}"
    );
}

#[test]
fn the_shipped_platform_meets_its_two_calibration_targets() {
    // `calibrate` evaluates the shipped values first: one evaluation must
    // already be within 0.25 points of both targets (the paper's 23.01 % and
    // 13.40 %), else the calibration in the file is stale.
    let j = json_of(&ispkit_in(
        root(),
        &["calibrate", "--max-evaluations", "1", "--json"],
    ));
    assert_eq!(j["converged"], true);
    let e = &j["evaluations"][0];
    let pi = e["pi_percent"].as_f64().unwrap();
    let nffcs = e["pi_nffcs_percent"].as_f64().unwrap();
    assert!((pi - 23.01).abs() <= 0.25, "PI {pi}");
    assert!((nffcs - 13.40).abs() <= 0.25, "PI+NFFCS {nffcs}");
    assert!((e["friction_level"].as_f64().unwrap() - 1.0).abs() < 1e-12);
}

#[test]
fn sensor_study_of_the_platforms_own_chain_matches_the_platform() {
    // The 64X chain is the platform's own: its calibration holds at the
    // first evaluation, so the recalibrated platform is the platform and the
    // two tables agree bit for bit; the files name the chain.
    let out = std::env::temp_dir().join(format!("ispkit-study-{}", std::process::id()));
    ispkit_ok_in(
        root(),
        &[
            "sensor-study",
            "--chain",
            "scenarios/chains/resolver-64x-16bit.toml",
            "--mrac-dividers",
            "1",
            "--max-evaluations",
            "1",
            "--out",
            arg(&out),
        ],
    );
    let j = read_json(&out.join("sensor-study.json"));
    let c = &j["chains"][0];
    assert_eq!(c["name"], "64X resolver, 16-bit converter");
    assert_eq!(c["calibration"]["converged"], true);
    assert_eq!(c["periods"], c["periods_as_given"]);
    let p = &c["periods"][0];
    assert_eq!(p["mrac_period_ms"], 1.0);
    let pi = p["rows"]["pi"].as_f64().unwrap();
    assert!((pi - 23.01).abs() <= 0.25, "{pi}");
    // The crossover of the calibrated kp, as the library computes it.
    let kp = c["calibration"]["result"]["kp"].as_f64().unwrap();
    let f = c["loop_crossover_hz"].as_f64().unwrap();
    let by_hand =
        kp * 0.1695 * (180.0 / std::f64::consts::PI) / (2.0 * std::f64::consts::PI * 0.029);
    assert!((f - by_hand).abs() < 1e-9 * by_hand, "{f} vs {by_hand}");
    let md = std::fs::read_to_string(out.join("sensor-study.md")).unwrap();
    assert!(md.contains("| 64X resolver, 16-bit converter |"), "{md}");
    assert!(md.contains("scenarios/chains/resolver-64x-16bit.toml"));
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn sensor_study_refuses_a_bad_chain_file_with_exit_code_2() {
    let dir = std::env::temp_dir().join(format!("ispkit-badchain-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("bad.toml");
    std::fs::write(
        &f,
        "name = \"x\"\ndescription = \"y\"\n[sensors]\ngyro = { bandwidth = 1.0 }\n",
    )
    .unwrap();
    let run = ispkit_in(
        root(),
        &["sensor-study", "--chain", arg(&f), "--out", arg(&dir)],
    );
    assert_eq!(run.status.code(), Some(2));
    let e = String::from_utf8_lossy(&run.stderr);
    assert!(e.contains("bad.toml") && e.contains("bandwidth"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}

/// The terminal tables as a reader sees them (issue 19): the paper's
/// figures with the paper's digits, one name for the s0 column, a last
/// line that says what its number is, experiments numbered from 0 in the
/// report's CSV as on the terminal.
#[test]
fn reproduce_quick_prints_the_papers_figures_as_the_paper_gives_them() {
    let dir = tempfile::tempdir().unwrap();
    let out = ispkit_ok_in(root(), &["reproduce", "--quick", "--out", arg(dir.path())]);
    let text = String::from_utf8(out.stdout).unwrap();
    let line = |start: &str| -> Vec<String> {
        text.lines()
            .find(|l| l.trim_start().starts_with(start))
            .unwrap_or_else(|| panic!("no line {start:?} in\n{text}"))
            .split_whitespace()
            .map(str::to_owned)
            .collect()
    };
    // A table row: its first word, then a number.
    let row = |name: &str| -> Vec<String> {
        text.lines()
            .map(|l| l.split_whitespace().map(str::to_owned).collect::<Vec<_>>())
            .find(|w| w.len() > 1 && w[0] == name && w[1].parse::<f64>().is_ok())
            .unwrap_or_else(|| panic!("no row {name:?} in\n{text}"))
    };
    // Tables II-III: the paper's averages (Section II.B, Tables II, III).
    assert_eq!(row("PI")[1], "23.01");
    assert_eq!(row("PI+NFFCS")[1], "13.40");
    assert_eq!(row("PA-MRAC")[1], "9.11");
    assert_eq!(row("RLS-MRAC")[1], "9.68");
    // Table I as the paper prints it (1.3672 x 10^-6 is 1.3672e-6).
    assert_eq!(line("a+ ")[1], "1.3672e-6");
    assert_eq!(line("s0(0) ")[1], "7.07e-7");
    assert_eq!(line("b0 ")[1], "0.9827");
    // Section III.D, IV.F.
    assert_eq!(line("PA-MRAC isolation %")[3], "1.36");
    assert_eq!(
        line("RLS paper")[2..],
        ["0.0030", "-0.0061", "0.0091", "0.92"]
    );
    assert!(text.contains("std, normalized to mean 1"), "{text}");
    assert!(!text.contains("norm. std"));
    // The last number says what it is.
    let last = text
        .lines()
        .rev()
        .find(|l| !l.starts_with("report:"))
        .unwrap();
    assert!(
        last.starts_with("reproduced in ") && last.ends_with(" s"),
        "{last}"
    );
    // No nested parentheses in a what-if's description.
    for l in text.lines() {
        let mut depth = 0i32;
        for c in l.chars() {
            match c {
                '(' => depth += 1,
                ')' => depth -= 1,
                _ => {}
            }
            assert!(depth <= 1, "nested parentheses: {l}");
        }
    }
    // Experiments from 0, as `ispkit run` numbers them.
    assert!(text.contains("experiments 0-2: "), "{text}");
    let csv = std::fs::read_to_string(dir.path().join("isolation-per-experiment.csv")).unwrap();
    let first: Vec<&str> = csv.lines().map(|l| l.split(',').next().unwrap()).collect();
    assert_eq!(first, ["experiment", "0", "1", "2"]);
}
