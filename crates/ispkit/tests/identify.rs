//! `ispkit identify` on IDENT-1 and on bad data, as a user runs it.

#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a failure is the test failing

mod common;
use common::*;
use std::path::{Path, PathBuf};

/// IDENT-1's bounds (SI) converted to the columns' units (N m, deg/s).
const BOUNDS: &str = "inertia=0.000174533:0.00349066,coulomb=0:0.2,static=0:0.3,\
stribeck_velocity=0.0572958:5.72958,exponent=0.5:3,viscous=0:0.00174533";

/// `identify` of a rigid body from IDENT-1's columns, with its bounds.
fn ident1_rigid_body() -> Vec<&'static str> {
    identify(
        "rigid-body",
        "v",
        "w",
        &["--input-gain", "0.6", "--bounds", BOUNDS],
    )
}

#[test]
fn ident1_from_the_command_line_meets_its_targets() {
    let data = ident1_record();
    let dir = tempfile::tempdir().unwrap();
    let mut args = ident1_rigid_body();
    args.extend([
        "--friction",
        "stribeck",
        "--output-kind",
        "velocity",
        "--ts",
        "0.001",
        "--objective",
        "segmented",
        "--segment",
        "50",
        data.to_str().unwrap(),
        "--json",
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    let out = ispkit(&args);
    let v = json_of(&out);
    let p = &v["parameters"];
    let rad = std::f64::consts::PI / 180.0;
    // Truth in the columns' units: J = 0.05 kg m^2 = 0.05 rad N m/(deg/s^2) ...
    let truth = [
        ("inertia", 0.05 * rad),
        ("coulomb", 0.04),
        ("static", 0.06),
        ("stribeck_velocity", 0.01 / rad),
    ];
    for (name, t) in truth {
        let x = p[name].as_f64().unwrap();
        assert!((x - t).abs() < 0.02 * t, "{name}: {x} vs {t}");
        let ci = v["ci95"][name].as_array().unwrap();
        assert!(ci[0].as_f64().unwrap() <= x && x <= ci[1].as_f64().unwrap());
    }
    for name in ["exponent", "viscous"] {
        assert!(
            v["ci95"][name].as_array().is_some(),
            "{name} has an interval"
        );
    }
    assert!(v["rmse"].as_f64().unwrap() < 0.0170025);
    assert!(v["evaluations"].as_u64().unwrap() > 0 && v["seconds"].as_f64().is_some());
    assert_eq!(v["model"].as_str(), Some("rigid-body"));
    for f in ["model.toml", "friction.svg", "fit.svg", "residuals.svg"] {
        let text = std::fs::read_to_string(dir.path().join(f)).unwrap();
        assert!(!text.is_empty(), "{f}");
    }
    let band = std::fs::read_to_string(dir.path().join("friction.svg")).unwrap();
    assert!(
        band.contains("95 % band") && band.contains("record, binned"),
        "the curve is drawn with its band and the record's friction"
    );
}

#[test]
fn motion_in_one_direction_cannot_be_split() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("one-way.csv");
    let mut text = String::from("u,w2\n");
    for k in 0..200 {
        text.push_str(&format!(
            "{},{}\n",
            1.0 + (k as f64 * 0.1).sin(),
            1.0 + k as f64
        ));
    }
    std::fs::write(&p, text).unwrap();
    let err = ispkit_fails(&identify("first-order-pm", "u", "w2", &[arg(&p)]), 2);
    assert!(
        err.contains("one-way.csv") && err.to_lowercase().contains("direction"),
        "{err}"
    );
    let err = ispkit_fails(&identify("first-order-pm", "x", "w2", &[arg(&p)]), 2);
    assert!(err.contains("missing column `x`"));
}

/// A velocity-loop record of the paper platform: Eq. (20) through its PI
/// loop on a still carrier with the outer gimbal held, 6 s.
fn velocity_loop_log(dir: &Path) -> (PathBuf, PathBuf) {
    let root = scenarios();
    let base = std::fs::read_to_string(root.join("paper-platform.toml")).unwrap();
    // The section headers at the start of a line (comments name sections too).
    let header = |h: &str| base.find(&format!("\n{h}\n")).unwrap() + 1;
    let start = header("[carrier.yaw]");
    let end = header("[sensors]");
    let env_start = header("[environment]");
    let env_end = header("[experiments]");
    let text = format!(
        "{}[carrier.yaw]\nkind = \"zero\"\n\n[reference]\nkind = \"multisine\"\ncomponents = [ {{ amplitude = 1.5707963267948966, frequency_hz = 0.16666666666666666, phase_deg = 90.0 }}, {{ amplitude = 1.0471975511965976, frequency_hz = 0.3333333333333333, phase_deg = 90.0 }}, {{ amplitude = 0.5235987755982988, frequency_hz = 0.5, phase_deg = 90.0 }} ]\n\n{}{}",
        &base[..start],
        &base[end..env_start],
        &base[env_end..]
    )
    .replace("follow_up_hz = 0.2", "follow_up_hz = 0.0")
    .replace("duration = 12.0", "duration = 6.0")
    .replace("settle = 6.0", "settle = 0.0")
    .replace(
        "file = \"paper-platform-model.toml\"",
        &format!(
            "file = \"{}\"",
            root.join("paper-platform-model.toml").display()
        ),
    );
    let scenario = dir.join("identification.toml");
    std::fs::write(&scenario, text).unwrap();
    let out = dir.join("run");
    ispkit_ok(&[
        "run",
        arg(&scenario),
        "--experiments",
        "1",
        "--out",
        arg(&out),
        "-q",
    ]);
    (scenario, out.join("experiment-0000.csv"))
}

/// `identify` of the velocity loop of `velocity_loop_log`'s record by a
/// closed-loop fit through the controller of `scenario`, then `rest`.
fn closed_loop_fit<'a>(scenario: &'a Path, rest: &[&'a str]) -> Vec<&'a str> {
    identify(
        "velocity-loop",
        "v",
        "w1_gyro",
        &[
            "--theta",
            "theta2",
            "--ke",
            "0.1695",
            "--objective",
            "closed-loop",
            "--reference",
            "u",
            "--controller",
            arg(scenario),
        ],
    )
    .into_iter()
    .chain(rest.iter().copied())
    .collect()
}

#[test]
fn section2a_velocity_loop_from_the_command_line() {
    let dir = tempfile::tempdir().unwrap();
    let (scenario, log) = velocity_loop_log(dir.path());
    let out = dir.path().join("fit");
    let r = ispkit(&closed_loop_fit(
        &scenario,
        &[
            "--delay",
            "0",
            "--evaluations",
            "1500",
            arg(&log),
            "--json",
            "--out",
            arg(&out),
        ],
    ));
    let j = json_of(&r);
    assert_eq!(j["model"], "velocity-loop");
    let typed = typed_round_trip(&r.stdout);
    assert!(matches!(
        typed,
        ispkit_ident::identify::IdentifyReport::VelocityLoop(_)
    ));
    let p = j["parameters"].as_object().unwrap();
    assert_eq!(p.len(), 24);
    for (name, v) in p {
        let ci = j["ci95"][name].as_array().unwrap();
        let (lo, hi) = (ci[0].as_f64().unwrap(), ci[1].as_f64().unwrap());
        let v = v.as_f64().unwrap();
        assert!(lo <= v && v <= hi, "{name}: {v} outside [{lo}, {hi}]");
    }
    // The gyro's own noise is 0.0002 deg/s/sqrt(Hz) (0.0045 deg/s per
    // sample): the replay cannot be better than that, and a model that
    // captures the loop is within a few tenths of the 3 deg/s signal.
    let rmse = j["rmse"].as_f64().unwrap();
    assert!(rmse > 0.004 && rmse < 0.1, "rmse {rmse}");
    assert!(j["evaluations"].as_u64().unwrap() > 1000);
    for f in ["model.toml", "fit.svg", "residuals.svg", "friction.svg"] {
        let path = out.join(f);
        assert!(path.is_file(), "{f}");
    }
    // The friction is drawn with its band and against the record's own
    // friction, binned, in each half-plane.
    let friction = std::fs::read_to_string(out.join("friction.svg")).unwrap();
    for side in ["left", "right"] {
        for part in ["fit", "95 % band", "record, binned"] {
            let legend = format!("{side} half-plane: {part}");
            assert!(friction.contains(&legend), "no {legend}");
        }
    }
    // The model file loads as a scenario's compensator.
    ispkit_sim::model::read_compensator(&out.join("model.toml")).unwrap();
    // Missing --theta: usage error.
    let err = ispkit_fails(
        &identify(
            "velocity-loop",
            "v",
            "w1_gyro",
            &["--ke", "0.1695", arg(&log)],
        ),
        2,
    );
    assert!(err.contains("--theta"));
    // A controller that cannot be built: exit 2, naming the file and the key.
    let text = std::fs::read_to_string(&scenario).unwrap();
    let kp = text.find("\nkp = ").unwrap() + 1;
    let line_end = kp + text[kp..].find('\n').unwrap();
    let bad = dir.path().join("bad-controller.toml");
    std::fs::write(
        &bad,
        format!("{}kp = -1.0{}", &text[..kp], &text[line_end..]),
    )
    .unwrap();
    let err = ispkit_fails(&closed_loop_fit(&bad, &[arg(&log)]), 2);
    assert!(
        err.contains("bad-controller.toml") && err.contains("controller.pi.kp"),
        "{err}"
    );
}

#[test]
fn the_interval_method_is_the_users_choice() {
    // IDENT-1 with the Gauss-Newton segment sandwich instead of the default:
    // the report names it, and its viscous interval is narrower than the
    // default (the secant Hessian's spread along the Coulomb-viscous valley).
    let data = ident1_record();
    let run = |method: &str| -> serde_json::Value {
        let mut args = ident1_rigid_body();
        args.extend(["--intervals", method, data.to_str().unwrap(), "--json"]);
        json_of(&ispkit(&args))
    };
    let width = |v: &serde_json::Value, name: &str| {
        let c = v["ci95"][name].as_array().unwrap();
        c[1].as_f64().unwrap() - c[0].as_f64().unwrap()
    };
    let gn = run("segment-sandwich");
    let default = run("bias-aware");
    let method = gn["ci_method"].as_str().unwrap();
    assert!(method.contains("A = J^T J"), "{method}");
    let method = default["ci_method"].as_str().unwrap();
    assert!(
        method.contains("secant Hessian") && method.contains("bias"),
        "{method}"
    );
    assert_eq!(gn["parameters"], default["parameters"]);
    assert!(width(&gn, "viscous") < width(&default, "viscous"));
}

#[test]
fn the_sample_period_comes_from_the_logs_time_column() {
    // IDENT-1's first 3 s with the time column stretched to 2 ms: `--ts
    // 0.001` contradicts it (exit 2, both periods named); without `--ts` the
    // column's 2 ms is used, and the inertia doubles (J w' = torque).
    let data = ident1_record();
    let text = std::fs::read_to_string(data).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let write = |name: &str, scale: f64| -> PathBuf {
        let mut out = String::from("t,v,w\n");
        for line in text.lines().skip(1).take(3000) {
            let mut f = line.split(',');
            let t: f64 = f.next().unwrap().parse().unwrap();
            out.push_str(&format!(
                "{},{},{}\n",
                t * scale,
                f.next().unwrap(),
                f.next().unwrap()
            ));
        }
        let p = dir.path().join(name);
        std::fs::write(&p, out).unwrap();
        p
    };
    let fit = |p: &Path, ts: Option<&str>| {
        let mut args = ident1_rigid_body();
        args.push("--json");
        if let Some(ts) = ts {
            args.extend(["--ts", ts]);
        }
        args.push(p.to_str().unwrap());
        ispkit(&args)
    };
    let slow = write("slow.csv", 2.0);
    let err = assert_exit(&fit(&slow, Some("0.001")), 2);
    assert!(
        err.contains("slow.csv") && err.contains("0.001") && err.contains("0.002"),
        "{err}"
    );
    let inertia = |out: std::process::Output| -> f64 {
        json_of(&out)["parameters"]["inertia"].as_f64().unwrap()
    };
    let j2 = inertia(fit(&slow, None));
    let j1 = inertia(fit(&write("plain.csv", 1.0), None));
    assert!((j2 / j1 - 2.0).abs() < 0.05, "{j2} vs {j1}");
}

/// `identify` of a rigid body from the position record `log` of
/// `demo_record`, with `options`.
fn axis_fit<'a>(log: &'a Path, options: &[&'a str]) -> Vec<&'a str> {
    let mut args = identify("rigid-body", "u", "q", &["--output-kind", "position"]);
    args.extend_from_slice(options);
    args.push(arg(log));
    args
}

/// A closed-loop record of the demonstration axis (`t`, `u` N m, `q` deg),
/// written as `dir/name`, CSV or a MAT-file (compressed or not); its path.
fn demo_record(dir: &Path, name: &str, n: usize, seed: u64, compressed: bool) -> PathBuf {
    let path = dir.join(name);
    use ispkit_ident::rigid_body::demo;
    let (u, q) = demo::pd_record(&demo::axis(), n, 2e-4, seed);
    let mut t = ispkit_sim::Table::with_columns(&["t", "u", "q"]);
    for k in 0..n {
        t.push_row(&[k as f64 * 1e-3, u[k], q[k]]);
    }
    if path.extension().is_some_and(|e| e == "mat") {
        let f = std::fs::File::create(&path).unwrap();
        ispkit_data::mat::write_mat(&t, f, compressed).unwrap();
    } else {
        t.write_csv_file(&path).unwrap();
    }
    path
}

/// A successful `identify --json`'s report, checked to read back as the
/// typed report.
fn report_of(out: &std::process::Output) -> serde_json::Value {
    let v = json_of(out);
    typed_round_trip(&out.stdout);
    v
}

/// The `--json` output read as the typed report, which prints it back
/// byte for byte.
fn typed_round_trip(stdout: &[u8]) -> ispkit_ident::identify::IdentifyReport {
    let text = std::str::from_utf8(stdout).unwrap();
    let typed = ispkit_ident::identify::IdentifyReport::from_json(text).unwrap();
    assert_eq!(typed.to_json().unwrap() + "\n", text);
    typed
}

#[test]
fn idim_ls_recovers_the_axis_and_its_offset_from_a_mat_log_and_validates_on_a_csv() {
    let dir = tempfile::tempdir().unwrap();
    let est = demo_record(dir.path(), "axis.mat", 25_000, 1, true);
    let val = demo_record(dir.path(), "second.csv", 15_000, 2, false);
    let out = dir.path().join("fit");
    let r = report_of(&ispkit(&axis_fit(
        &est,
        &[
            "--out",
            arg(&out),
            "--friction",
            "coulomb",
            "--offset",
            "--method",
            "idim-ls",
            "--validate",
            arg(&val),
            "--json",
        ],
    )));
    // Every parameter of the truth inside its 95 % interval.
    for (name, truth) in [
        ("inertia", 5e-4),
        ("coulomb", 0.1),
        ("viscous", 2e-3),
        ("offset", 0.03),
    ] {
        let ci = &r["ci95"][name];
        let (lo, hi) = (ci[0].as_f64().unwrap(), ci[1].as_f64().unwrap());
        assert!(
            lo <= truth && truth <= hi,
            "{name}: {truth} not in [{lo}, {hi}]"
        );
        assert!(
            (hi - lo) / truth < 0.02,
            "{name}: [{lo}, {hi}] is not informative"
        );
    }
    assert_eq!(r["method"], "idim-ls");
    // Standard errors by name, like the parameters, each the half-width
    // of its interval over Student's t (large dof: about 1.96).
    let se = r["standard_errors"].as_object().unwrap();
    assert_eq!(se.len(), 4);
    for (name, s) in se {
        let ci = &r["ci95"][name];
        let half = 0.5 * (ci[1].as_f64().unwrap() - ci[0].as_f64().unwrap());
        let t = half / s.as_f64().unwrap();
        assert!((t - 1.96).abs() < 0.05, "{name}: t = {t}");
    }
    let e = r["relative_error_percent"].as_f64().unwrap();
    let v = r["validation"]["relative_error_percent"].as_f64().unwrap();
    assert!(e < 2.0 && v < 2.0, "estimation {e} %, validation {v} %");
    // Defaults: nd = ceil(fs / (2 fc)).
    let fc = r["cutoff_hz"].as_f64().unwrap();
    assert_eq!(r["decimate"].as_u64().unwrap(), (500.0 / fc).ceil() as u64);
    // The compensator's model file: the fitted Coulomb level as it is (N m),
    // the viscous coefficient from per deg/s to per rad/s, no offset.
    let model = ispkit_sim::model::read_compensator(&out.join("model.toml")).unwrap();
    let p = &r["parameters"];
    let (tc, bv) = (
        p["coulomb"].as_f64().unwrap(),
        p["viscous"].as_f64().unwrap(),
    );
    for curve in [
        model.pos_left,
        model.pos_right,
        model.neg_left,
        model.neg_right,
    ] {
        assert_eq!(curve.coulomb.to_bits(), tc.to_bits());
        assert_eq!(curve.static_friction.to_bits(), tc.to_bits());
        let per_rad = bv * (180.0 / std::f64::consts::PI);
        assert!(
            (curve.viscous - per_rad).abs() <= 1e-12 * per_rad,
            "{}",
            curve.viscous
        );
    }
    assert_eq!(model.bias_left.to_bits(), 0.0f64.to_bits());
    assert!(out.join("report.json").is_file());
}

#[test]
fn a_simulation_error_fit_with_an_offset_starts_from_idim_ls_and_validates() {
    let dir = tempfile::tempdir().unwrap();
    let est = demo_record(dir.path(), "axis.csv", 6_000, 3, false);
    let val = demo_record(dir.path(), "second.mat", 4_000, 4, false);
    let r = report_of(&ispkit(&axis_fit(
        &est,
        &[
            "--friction",
            "coulomb",
            "--offset",
            "--validate",
            arg(&val),
            "--json",
        ],
    )));
    assert_eq!(r["stages"][0]["solver"], "idim-ls");
    let offset = r["parameters"]["offset"].as_f64().unwrap();
    assert!((offset / 0.03 - 1.0).abs() < 0.05, "offset {offset}");
    let v = &r["validation"];
    assert!(v["rmse"].as_f64().unwrap() > 0.0, "{v}");
    assert!(v["relative_error_percent"].as_f64().unwrap() < 5.0, "{v}");
}

#[test]
fn bad_mat_logs_exit_2_naming_the_variable_or_the_version() {
    let dir = tempfile::tempdir().unwrap();
    // `q` shorter than the other vectors: left out, and named.
    let mut a = ispkit_sim::Table::with_columns(&["u", "w"]);
    let mut b = ispkit_sim::Table::with_columns(&["q"]);
    for k in 0..100 {
        a.push_row(&[f64::from(k), 1.0]);
    }
    for k in 0..5 {
        b.push_row(&[f64::from(k)]);
    }
    let (mut bytes, mut more) = (Vec::new(), Vec::new());
    ispkit_data::mat::write_mat(&a, &mut bytes, false).unwrap();
    ispkit_data::mat::write_mat(&b, &mut more, true).unwrap();
    bytes.extend_from_slice(&more[128..]);
    let short = dir.path().join("short.mat");
    std::fs::write(&short, bytes).unwrap();
    let args = |file: &Path| -> Vec<String> {
        [
            "identify",
            "--model",
            "rigid-body",
            "--method",
            "idim-ls",
            "--friction",
            "coulomb",
            "--input",
            "u",
            "--output",
            "q",
            "--ts",
            "0.001",
            file.to_str().unwrap(),
        ]
        .iter()
        .map(|s| (*s).to_owned())
        .collect()
    };
    let run = |file: &Path| {
        let v = args(file);
        let v: Vec<&str> = v.iter().map(String::as_str).collect();
        ispkit(&v)
    };
    let err = assert_exit(&run(&short), 2);
    assert!(
        err.contains("short.mat") && err.contains("`q`") && err.contains("5 samples"),
        "{err}"
    );
    // A version 7.3 (HDF5) file: the advice to save as version 7.
    let mut h = vec![b' '; 600];
    h[..19].copy_from_slice(b"MATLAB 7.3 MAT-file");
    let v73 = dir.path().join("v73.mat");
    std::fs::write(&v73, h).unwrap();
    let err = assert_exit(&run(&v73), 2);
    assert!(err.contains("v73.mat") && err.contains("-v7"), "{err}");
}

#[test]
fn rigid_body_options_with_another_model_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let log = demo_record(dir.path(), "log.csv", 100, 1, false);
    let err = ispkit_fails(
        &identify("first-order-pm", "u", "q", &["--offset", arg(&log)]),
        2,
    );
    assert!(err.contains("--model rigid-body"), "{err}");
    // An asymmetric law with an offset: unidentifiable, said with the reason.
    let err = ispkit_fails(
        &axis_fit(
            &log,
            &[
                "--friction",
                "coulomb",
                "--asymmetric",
                "--offset",
                "--method",
                "idim-ls",
            ],
        ),
        2,
    );
    assert!(err.contains("cannot be told apart"), "{err}");
}

#[test]
fn idim_options_where_no_idim_ls_runs_are_refused_not_ignored() {
    let dir = tempfile::tempdir().unwrap();
    let log = demo_record(dir.path(), "axis.csv", 3_000, 1, false);
    let rigid = |extra: &[&str]| ispkit(&axis_fit(&log, extra));
    // A Stribeck fit starts from the equation error: no idim-ls runs.
    let err = assert_exit(&rigid(&["--friction", "stribeck", "--cutoff", "30"]), 2);
    assert!(err.contains("--cutoff and --decimate"));
    let r = rigid(&[
        "--friction",
        "coulomb",
        "--start",
        "equation-error",
        "--decimate",
        "4",
    ]);
    assert_eq!(r.status.code(), Some(2));
    // idim-ls is not a simulation-error fit: --start has nothing to start.
    let r = rigid(&[
        "--friction",
        "coulomb",
        "--method",
        "idim-ls",
        "--start",
        "idim-ls",
    ]);
    let err = assert_exit(&r, 2);
    assert!(err.contains("--start"));
    // Where idim-ls runs, the options are taken: as the method, and as the
    // start of a Coulomb-law simulation-error fit (`--start auto`).
    let r = rigid(&[
        "--friction",
        "coulomb",
        "--method",
        "idim-ls",
        "--cutoff",
        "30",
        "--json",
    ]);
    let j = json_of(&r);
    assert_eq!(j["cutoff_hz"].as_f64(), Some(30.0));
    assert_ok(&rigid(&[
        "--friction",
        "coulomb",
        "--cutoff",
        "30",
        "--json",
    ]));
}
