//! IDIM-LS on the public EMPS benchmark (the electro-mechanical positioning
//! system of Janot, Gautier and Brunot, "Data set and reference models of
//! EMPS", Workshop on Nonlinear System Identification Benchmarks, 2019).
//!
//! The benchmark's record `DATA_EMPS.mat` (variables `t`, `qm` in m, `vir` in
//! V; 1 kHz, closed loop) is not shipped: its licence is not stated with it.
//! Point `ISPKIT_EMPS_RECORD` at a copy to run [`published_figures`]; without
//! it that test says it is skipped and passes. The published reference model
//! (`Simulation_EMPS.m` of the benchmark): drive gain `gtau` = 35.15 N/V,
//! mass `M` = 95.1089 kg, viscous `Fv` = 203.5034 N s/m, Coulomb `Fc` =
//! 20.3935 N, offset `OF` = -3.1648 N.
//!
//! [`the_same_command_recovers_a_simulated_emps`] runs the same command on a
//! simulated record of that reference model in the benchmark's loop (position
//! gain 160.18 1/s, velocity gain 243.45 V/(m/s), ±10 V drive), written as a
//! MAT-file with the benchmark's variable names, so the command, the units
//! and the variable names are checked on every run.

#![allow(clippy::unwrap_used)] // test helpers: a failure is the test failing

mod common;

use std::path::Path;

use common::ispkit_ok;

/// The published reference model: (name in the report, value).
const PUBLISHED: [(&str, f64); 4] = [
    ("inertia", 95.1089),
    ("viscous", 203.5034),
    ("coulomb", 20.3935),
    ("offset", -3.1648),
];
/// The benchmark's drive gain, N/V.
const GTAU: f64 = 35.15;

/// `ispkit identify` with IDIM-LS, Coulomb + viscous + offset, on an EMPS
/// record (`vir` times `gtau` is the force, `qm` the measured position).
fn identify_emps(record: &Path) -> serde_json::Value {
    let gain = GTAU.to_string();
    let out = ispkit_ok(&[
        "identify",
        "--model",
        "rigid-body",
        "--friction",
        "coulomb",
        "--offset",
        "--method",
        "idim-ls",
        "--input",
        "vir",
        "--input-gain",
        &gain,
        "--output",
        "qm",
        "--output-kind",
        "position",
        "--json",
        record.to_str().unwrap(),
    ]);
    serde_json::from_slice(&out.stdout).unwrap()
}

fn parameter(r: &serde_json::Value, name: &str) -> f64 {
    r["parameters"][name].as_f64().unwrap()
}

/// Asserts that each parameter of the report `r` is within `relative` of
/// its figure in `PUBLISHED` (the offset within `offset` N), the figures
/// named `against` in the message; each estimate printed if `print`.
#[track_caller]
fn assert_figures(r: &serde_json::Value, offset: f64, relative: f64, against: &str, print: bool) {
    for (name, figure) in PUBLISHED {
        let got = parameter(r, name);
        if print {
            eprintln!("{name}: {got} ({figure}), 95 % {}", r["ci95"][name]);
        }
        let ok = if name == "offset" {
            (got - figure).abs() <= offset
        } else {
            ((got - figure) / figure).abs() <= relative
        };
        assert!(ok, "{name}: {got} against the {against} {figure}");
    }
}

/// The published figures from the benchmark's own record.
///
/// The reference model was identified by IDIM-LS on this record; our filter
/// (zero-phase, cut-off from the record's bandwidth) and decimation differ
/// from its authors', which moves each estimate by about its own standard
/// error. The bounds are therefore a relative 2 % on `M`, `Fv` and `Fc`, and
/// 0.2 N on the offset (6 % of it; the offset is the least excited term), and
/// the relative torque error must stay below 10 % (the benchmark's model
/// explains the drive force to a few per cent).
#[test]
fn published_figures() {
    let Some(record) = std::env::var_os("ISPKIT_EMPS_RECORD") else {
        eprintln!("skipped: set ISPKIT_EMPS_RECORD to the benchmark's DATA_EMPS.mat");
        return;
    };
    let r = identify_emps(Path::new(&record));
    assert_figures(&r, 0.2, 0.02, "published", false);
    let e = r["relative_error_percent"].as_f64().unwrap();
    assert!(e < 10.0, "relative torque error {e} %");
}

/// A simulated record of the published reference model in the benchmark's
/// loop: `vir = kv (kp (qg - qm) - v)`, with `v` the backward difference of
/// the measured position, clipped at ±10 V, held over the 1 ms period;
/// `M q'' = gtau vir - Fv q' - Fc sgn(q') - OF` by RK4 with 10 substeps; the
/// encoder's noise 2e-7 m (a stand-in figure, not the benchmark's).
fn simulated_emps(n: usize, seed: u64) -> ispkit_data::Table {
    use rand::RngExt as _;
    let [m, fv, fc, of] = PUBLISHED.map(|(_, v)| v);
    let (kp, kv, ts) = (160.18, 243.45, 1e-3);
    let mut rng = ispkit_data::seed::rng(seed);
    // Two tones faded in over the first second, within the benchmark's
    // travel (about ±0.07 m here) and speeds (up to about 0.26 m/s).
    let qg = |t: f64| {
        let fade = (t.clamp(0.0, 1.0) * std::f64::consts::FRAC_PI_2)
            .sin()
            .powi(2);
        fade * (0.05 * (std::f64::consts::TAU * 0.4 * t).sin()
            + 0.02 * (std::f64::consts::TAU * 1.1 * t + 1.0).sin())
    };
    let sgn = |v: f64| if v == 0.0 { 0.0 } else { v.signum() };
    let accel = |v: f64, u: f64| (GTAU * u - fv * v - fc * sgn(v) - of) / m;
    let mut table = ispkit_data::Table::with_columns(&["t", "qm", "vir"]);
    let (mut q, mut v, mut prev) = (0.0f64, 0.0f64, 0.0f64);
    for k in 0..n {
        let t = k as f64 * ts;
        let qm = q + 2e-7 * rng.sample::<f64, _>(rand_distr::StandardNormal);
        let speed = if k == 0 { 0.0 } else { (qm - prev) / ts };
        prev = qm;
        let vir = (kv * (kp * (qg(t) - qm) - speed)).clamp(-10.0, 10.0);
        table.push_row(&[t, qm, vir]);
        (q, v) = ispkit_ident::rigid_body::demo::integrate_period(|v| accel(v, vir), (q, v), ts);
    }
    table
}

#[test]
fn the_same_command_recovers_a_simulated_emps() {
    let dir = tempfile::tempdir().unwrap();
    let record = dir.path().join("DATA_EMPS.mat");
    let table = simulated_emps(24_841, 3);
    let file = std::fs::File::create(&record).unwrap();
    ispkit_data::mat::write_mat(&table, std::io::BufWriter::new(file), true).unwrap();
    let r = identify_emps(&record);
    // The command, the units and the variable names are right if the
    // estimates land on the model that made the record. Not its intervals:
    // on this record IDIM-LS has a bias of its own (measured: +0.04 % on M,
    // -0.15 % on Fv, +0.28 % on Fc), larger than the intervals of so quiet an
    // encoder are wide (their coverage is checked on noisier records in
    // `identify.rs`). The drive's hold over the period is not its cause:
    // reading the force as the mean of successive drive samples moves the
    // estimates the other way. The bounds: 0.5 % relative, 0.05 N on the
    // offset.
    assert_figures(&r, 0.05, 0.005, "model's", true);
    let e = r["relative_error_percent"].as_f64().unwrap();
    assert!(e.is_finite() && e < 10.0, "relative torque error {e} %");
}
