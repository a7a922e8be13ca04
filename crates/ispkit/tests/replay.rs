//! The `ispkit replay` commands, run as a user runs them.

#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a failure is the test failing

mod common;
use common::*;
use std::path::{Path, PathBuf};

#[test]
fn eq10_eq11_pure_pa_replay_is_the_papers_recursion_to_the_bit() {
    let log = mrac_log();
    let out = ispkit_ok(&adaptive_law(
        "pa",
        "0.99",
        "0.9827",
        "7.07e-7",
        &["--pure", arg(&log)],
    ));
    let (header, rows) = columns(&String::from_utf8(out.stdout).unwrap());
    assert_eq!(header, ["k", "s0", "rho"]);
    let (_, input) = columns(&std::fs::read_to_string(&log).unwrap());
    assert_eq!(rows.len(), input.len());
    // Eqs. (10)-(11), literally.
    let (mut s0, mut rho) = (7.07e-7f64, 1.0f64);
    assert_eq!(rows[0][1].to_bits(), s0.to_bits());
    assert_eq!(rows[0][2].to_bits(), rho.to_bits());
    for k in 1..input.len() {
        let (x, w2, u_prev) = (input[k - 1][0], input[k][0], input[k - 1][1]);
        rho = 0.99 * rho + x * x;
        s0 += (x / rho) * (w2 - 0.9827 * u_prev - x * s0);
        assert_eq!(rows[k][0] as usize, k);
        assert_eq!(rows[k][1].to_bits(), s0.to_bits(), "s0 at k = {k}");
        assert_eq!(rows[k][2].to_bits(), rho.to_bits(), "rho at k = {k}");
    }
}

#[test]
fn eq13_pure_rls_replay_is_the_papers_recursion_to_the_bit() {
    let dir = tempfile::tempdir().unwrap();
    let log = mrac_log();
    let out_path = dir.path().join("s0.csv");
    ispkit_ok(&adaptive_law(
        "rls",
        "0.95",
        "0.9827",
        "7.07e-7",
        &["--p0", "1000", "--pure", arg(&log), "--out", arg(&out_path)],
    ));
    let (header, rows) = columns(&std::fs::read_to_string(&out_path).unwrap());
    assert_eq!(header, ["k", "s0", "p"]);
    let (_, input) = columns(&std::fs::read_to_string(&log).unwrap());
    let (mut s0, mut p) = (7.07e-7f64, 1000.0f64);
    for k in 1..input.len() {
        let (x, w2, u_prev) = (input[k - 1][0], input[k][0], input[k - 1][1]);
        let err = w2 - 0.9827 * u_prev - x * s0;
        // Powers first, as CB-1 writes P w2_prev^2 and P^2 w2_prev^2.
        let den = 0.95 + p * (x * x);
        s0 += p * x / den * err;
        p = (p - p * p * (x * x) / den) / 0.95;
        assert_eq!(rows[k][1].to_bits(), s0.to_bits(), "s0 at k = {k}");
        assert_eq!(rows[k][2].to_bits(), p.to_bits(), "P at k = {k}");
    }
}

#[test]
fn safeguarded_replay_keeps_s0_in_its_set_and_p_bounded() {
    let dir = tempfile::tempdir().unwrap();
    // A log with a long quiet stretch (w2 = 0): P would wind up without the bound.
    let mut text = String::from("w2,u\n");
    for k in 0..3000 {
        let w2 = if (1000..2500).contains(&k) {
            0.0
        } else {
            ((k as f64) * 0.01).sin()
        };
        text.push_str(&format!("{w2},{}\n", 0.5 * w2));
    }
    let log = write_file(dir.path(), "quiet.csv", &text);
    let out = ispkit_ok(&adaptive_law("rls", "0.95", "1", "0", &[arg(&log)]));
    let (_, rows) = columns(&String::from_utf8(out.stdout).unwrap());
    for r in &rows {
        assert!((-1.0..=1.0).contains(&r[1]));
        assert!(r[2] > 0.0 && r[2] <= 1e4);
    }
    // The process y = w2(k) - u(k-1) = w2(k) - 0.5 w2(k-1) ~ 0.5 w2(k-1): s0 -> 0.5.
    let last = rows.last().unwrap();
    assert!((last[1] - 0.5).abs() < 0.02, "s0 = {}", last[1]);
}

#[test]
fn eq18_observer_replay_recovers_the_carrier_rate() {
    let log = example_data("observer-log.csv");
    let out = ispkit_ok(&["replay", "observer", "--raw", arg(&log)]);
    let (header, rows) = columns(&String::from_utf8(out.stdout).unwrap());
    assert_eq!(header, ["k", "w_obs"]);
    let (_, input) = columns(&std::fs::read_to_string(&log).unwrap());
    for (r, i) in rows.iter().zip(&input) {
        assert!((r[1] - i[5]).abs() < 1e-9, "{} vs {}", r[1], i[5]);
    }
    // With filters the estimate lags but stays close at 1/6 Hz.
    let out = ispkit(&[
        "replay",
        "observer",
        "--cutoff-hz",
        "50",
        log.to_str().unwrap(),
    ]);
    let (_, rows) = columns(&String::from_utf8(out.stdout).unwrap());
    let worst = rows
        .iter()
        .zip(&input)
        .map(|(r, i)| (r[1] - i[5]).abs())
        .fold(0.0, f64::max);
    assert!(worst < 0.01 && worst > 0.0, "worst {worst}");
}

#[test]
fn bad_input_exits_2_and_names_file_line_and_column() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        ("missing.csv", "w2,v\n1,2\n", "missing column `u`"),
        (
            "garbled.csv",
            "w2,u\n1,2\n3,abc\n",
            "line 3, column 2 (`u`)",
        ),
        ("empty.csv", "", "the file is empty"),
        ("header-only.csv", "w2,u\n", "no data rows"),
    ];
    for (name, text, message) in cases {
        let p = write_file(dir.path(), name, text);
        let err = ispkit_fails(&adaptive_law("pa", "0.99", "1", "0", &[arg(&p)]), 2);
        assert!(err.contains(name) && err.contains(message), "{name}: {err}");
    }
    let p = write_file(dir.path(), "obs.csv", "w1,w2,theta_e,theta_E\n1,2,3,4\n");
    let err = ispkit_fails(&["replay", "observer", arg(&p)], 2);
    assert!(err.contains("missing column `w2A`"));
    ispkit_fails(
        &["replay", "observer", arg(&dir.path().join("absent.csv"))],
        2,
    );
}

#[test]
fn bad_settings_exit_2_and_name_the_setting() {
    let log = mrac_log();
    let err = ispkit_fails(&adaptive_law("pa", "1.5", "1", "0", &[arg(&log)]), 2);
    assert!(err.contains("`lambda` = 1.5"));
    ispkit_fails(&adaptive_law("rls", "0.95", "0", "0", &[arg(&log)]), 2);
    ispkit_fails(&["replay", "adaptive-law", "--law", "nope"], 2);
}

#[test]
fn a_log_with_sensor_faults_replays_to_finite_values() {
    let (_dir, log) = temp_file(
        "faults.csv",
        "w2,u\n1,0.5\nNaN,0.4\ninf,0.3\n0.5,-inf\n0.4,0.2\n",
    );
    let out = ispkit_ok(&adaptive_law("rls", "0.95", "1", "0", &[arg(&log)]));
    let (_, rows) = columns(&String::from_utf8(out.stdout).unwrap());
    assert_eq!(rows.len(), 5);
    assert!(rows.iter().all(|r| r.iter().all(|v| v.is_finite())));
}

/// Runs `scenario` with `--out dir/run`; the first experiment's CSV path,
/// header and rows.
fn recorded_run(scenario: &Path, dir: &Path) -> (PathBuf, Vec<String>, Vec<Vec<f64>>) {
    let out = dir.join("run");
    ispkit_ok(&["run", arg(scenario), "--out", arg(&out), "-q"]);
    let log = out.join("experiment-0000.csv");
    let (h, rows) = columns(&std::fs::read_to_string(&log).unwrap());
    (log, h, rows)
}

/// `replay controller scenario log`: the output's header and rows.
fn replay_controller(scenario: &Path, log: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let o = ispkit_ok(&["replay", "controller", arg(scenario), arg(log)]);
    columns(&String::from_utf8(o.stdout).unwrap())
}

#[test]
fn controller_replay_of_a_simulated_run_gives_back_its_commands() {
    // Record a CB-1 PA run, then replay its sensor signals through the same
    // scenario's controller: the voltages must be the recorded ones, bit for bit.
    let dir = tempfile::tempdir().unwrap();
    let scenario = scenarios().join("cb1-pa.toml");
    let (_, h, rows) = recorded_run(&scenario, dir.path());
    let col = |n: &str| h.iter().position(|x| x == n).unwrap();
    let mut log = String::from("w1,w2,theta2,theta_e,theta_E,w2A,w_obs\n");
    for r in &rows {
        log.push_str(&format!(
            "{},{},{},0,0,0,{}\n",
            r[col("w1_gyro")],
            r[col("w2_hat")],
            r[col("theta2")],
            r[col("w")]
        ));
    }
    let log_path = write_file(dir.path(), "log.csv", &log);
    let (h2, replayed) = replay_controller(&scenario, &log_path);
    assert_eq!(
        h2,
        ["k", "v", "u", "ff", "w_obs", "s0", "fallback", "status"]
    );
    assert_eq!(replayed.len(), rows.len());
    for (a, b) in replayed.iter().zip(&rows) {
        assert_eq!(a[1].to_bits(), b[col("v")].to_bits());
        assert_eq!(a[5].to_bits(), b[col("s0")].to_bits());
    }
}

#[test]
fn a_runs_own_log_replays_as_it_is_through_an_mrac_controller() {
    // The paper platform with PA-MRAC (noisy gyro and resolvers, the real
    // observer, the loop closed on w2_hat + w2a_hat), 2 s: `replay
    // controller` reads the run's CSV directly and gives back its voltages
    // and s0, bit for bit.
    let dir = tempfile::tempdir().unwrap();
    copy_platform_model(dir.path());
    let text = std::fs::read_to_string(scenarios().join("paper-platform.toml"))
        .unwrap()
        .replace("duration = 12.0", "duration = 2.0")
        .replace("settle = 6.0", "settle = 1.0")
        .replace("count = 10", "count = 1");
    assert!(text.contains("\nmode = \"pi\""));
    let text = text.replacen("\nmode = \"pi\"", "\nmode = \"mrac\"", 1);
    let scenario = write_file(dir.path(), "mrac.toml", &text);
    let (log, h, rows) = recorded_run(&scenario, dir.path());
    let col = |n: &str| h.iter().position(|x| x == n).unwrap();
    let (_, replayed) = replay_controller(&scenario, &log);
    assert_eq!(replayed.len(), rows.len());
    let s0_moves = rows
        .iter()
        .any(|r| r[col("s0")].to_bits() != rows[0][col("s0")].to_bits());
    assert!(s0_moves, "the MRAC adapts in this run");
    for (k, (a, b)) in replayed.iter().zip(&rows).enumerate() {
        assert_eq!(a[1].to_bits(), b[col("v")].to_bits(), "v at k = {k}");
        assert_eq!(a[5].to_bits(), b[col("s0")].to_bits(), "s0 at k = {k}");
    }
}
