//! `ispkit identify` refuses, with exit 2 and a message that says what is
//! missing, every record that cannot identify the model it fits: too
//! short, a constant or all-zero input, a constant output; for every model
//! and method. And the report it prints is the typed report's JSON.

#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a failure is the test failing

mod common;
use common::*;
use std::path::{Path, PathBuf};

/// A CSV `t,u,w,theta` of `n` rows sampled at 1 ms from the functions.
fn log(
    dir: &Path,
    name: &str,
    n: usize,
    u: impl Fn(usize) -> f64,
    w: impl Fn(usize) -> f64,
) -> PathBuf {
    let p = dir.join(name);
    let mut text = String::from("t,u,w,theta\n");
    for k in 0..n {
        // Slower than the rates below, so that every sub-movement
        // (direction and half-plane) is visited.
        let theta = (k as f64 * 0.0037).sin();
        text.push_str(&format!("{},{},{},{theta}\n", k as f64 * 1e-3, u(k), w(k)));
    }
    std::fs::write(&p, text).unwrap();
    p
}

/// The arguments of each model and method on the columns `u`, `w`.
fn models() -> Vec<(&'static str, Vec<&'static str>)> {
    let common = ["identify", "--input", "u", "--output", "w"];
    let with = |extra: &[&'static str]| -> Vec<&'static str> {
        common.iter().chain(extra).copied().collect()
    };
    vec![
        ("first-order-pm", with(&["--model", "first-order-pm"])),
        (
            "rigid-body stribeck",
            with(&["--model", "rigid-body", "--friction", "stribeck"]),
        ),
        (
            "rigid-body coulomb one-step",
            with(&[
                "--model",
                "rigid-body",
                "--friction",
                "coulomb",
                "--objective",
                "one-step",
            ]),
        ),
        (
            "rigid-body idim-ls",
            with(&[
                "--model",
                "rigid-body",
                "--friction",
                "coulomb",
                "--method",
                "idim-ls",
            ]),
        ),
        (
            "velocity-loop",
            with(&[
                "--model",
                "velocity-loop",
                "--theta",
                "theta",
                "--ke",
                "0.6",
            ]),
        ),
        (
            "velocity-loop one-step",
            with(&[
                "--model",
                "velocity-loop",
                "--theta",
                "theta",
                "--ke",
                "0.6",
                "--objective",
                "one-step",
            ]),
        ),
    ]
}

/// Runs `args` on `file`, expects exit 2 with a message naming the file
/// and containing one of `expect` (lower case); returns the message.
fn refused(args: &[&str], file: &Path, expect: &[&str], what: &str) -> String {
    let mut a = args.to_vec();
    a.push(file.to_str().unwrap());
    let out = ispkit(&a);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(
        out.status.code(),
        Some(2),
        "{what}: {args:?}\nstdout {}\nstderr {err}",
        String::from_utf8_lossy(&out.stdout)
    );
    let lower = err.to_lowercase();
    assert!(
        expect.iter().any(|e| lower.contains(e)),
        "{what}: {args:?}: {err}"
    );
    // Readable numbers: no run of 20 digits.
    assert!(
        !err.as_bytes()
            .windows(20)
            .any(|w| w.iter().all(u8::is_ascii_digit)),
        "{what}: {err}"
    );
    err
}

/// Runs every model of `models` on `file`, each refused as `refused`
/// expects and with a message containing every one of `fragments`.
#[track_caller]
fn refused_by_every_model(file: &Path, expect: &[&str], fragments: &[&str]) {
    for (model, args) in models() {
        let err = refused(&args, file, expect, model);
        for fragment in fragments {
            assert!(err.contains(fragment), "{model}: {err}");
        }
    }
}

#[test]
fn short_records_are_refused_by_every_model() {
    let dir = tempfile::tempdir().unwrap();
    for n in [2, 3] {
        let p = log(
            dir.path(),
            &format!("rows{n}.csv"),
            n,
            |k| (k as f64).sin() + 0.5,
            |k| k as f64 - 1.0,
        );
        refused_by_every_model(&p, &["samples, but at least"], &[&format!("{n} samples")]);
    }
}

#[test]
fn an_all_zero_record_is_refused_by_every_model() {
    let dir = tempfile::tempdir().unwrap();
    let p = log(dir.path(), "zero.csv", 3000, |_| 0.0, |_| 0.0);
    refused_by_every_model(&p, &["is constant (every sample is 0)"], &[]);
}

#[test]
fn a_constant_input_is_refused_by_every_model() {
    let dir = tempfile::tempdir().unwrap();
    // The output moves in both directions; the input never changes.
    let p = log(
        dir.path(),
        "constant-u.csv",
        3000,
        |_| 0.5,
        |k| 10.0 * (k as f64 * 0.01).sin(),
    );
    refused_by_every_model(&p, &["input `"], &["is constant (every sample is 0.5)"]);
}

#[test]
fn a_constant_output_is_refused_by_every_model_with_readable_numbers() {
    let dir = tempfile::tempdir().unwrap();
    let p = log(
        dir.path(),
        "constant-w.csv",
        3000,
        |k| (k as f64 * 0.01).sin(),
        |_| 2.0,
    );
    refused_by_every_model(
        &p,
        &["output `"],
        &["is constant (every sample is 2)", "constant-w.csv"],
    );
}

#[test]
fn a_huge_input_is_named_as_too_large() {
    let dir = tempfile::tempdir().unwrap();
    let p = log(
        dir.path(),
        "huge.csv",
        400,
        |k| {
            if k == 7 {
                1e308
            } else {
                (k as f64 * 0.3).sin()
            }
        },
        |k| 10.0 * (k as f64 * 0.05).sin(),
    );
    let args = &models()[0].1;
    let err = refused(args, &p, &["too large"], "first-order-pm");
    assert!(err.contains("sample 7") && err.contains("1e308"), "{err}");
}

#[test]
fn a_gap_in_the_time_column_is_reported_at_its_sample() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("gap.csv");
    let mut text = String::from("t,u,w\n");
    for k in 0..6000 {
        let t = k as f64 * 1e-3 + if k >= 3000 { 4e-3 } else { 0.0 };
        text.push_str(&format!("{t},{},{}\n", (k as f64 * 0.3).sin(), k % 7));
    }
    std::fs::write(&p, text).unwrap();
    let args = &models()[1].1;
    let err = refused(args, &p, &["differs from the period"], "rigid-body");
    assert!(err.contains("sample 3000"), "{err}");
}

#[test]
fn the_json_report_reads_back_as_the_typed_report_byte_for_byte() {
    use ispkit_ident::identify::IdentifyReport;
    let dir = tempfile::tempdir().unwrap();
    // A first-order process driven by a multisine, both directions.
    let n = 4000;
    let u: Vec<f64> = (0..n)
        .map(|k| {
            let t = k as f64 * 1e-3;
            3.0 * (6.0 * t).sin() + (41.0 * t).cos()
        })
        .collect();
    let mut w = vec![0.0; n];
    for k in 1..n {
        let (a, b) = if w[k - 1] >= 0.0 {
            (0.9, 0.5)
        } else {
            (0.8, 0.7)
        };
        w[k] = a * w[k - 1] + b * u[k - 1] + 1e-3 * ((k * 7919 % 101) as f64 - 50.0);
    }
    let p = log(dir.path(), "fo.csv", n, |k| u[k], |k| w[k]);
    let mut args = models()[0].1.clone();
    args.push("--json");
    args.push(p.to_str().unwrap());
    let out = ispkit(&args);
    assert_ok(&out);
    let text = String::from_utf8(out.stdout).unwrap();
    let typed = IdentifyReport::from_json(&text).unwrap();
    assert!(matches!(typed, IdentifyReport::Fit(_)), "{typed:?}");
    assert_eq!(typed.to_json().unwrap() + "\n", text);
    // The fit itself: a and b of each direction near the truth.
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    for (name, truth) in [
        ("a_pos", 0.9),
        ("b_pos", 0.5),
        ("a_neg", 0.8),
        ("b_neg", 0.7),
    ] {
        let x = v["parameters"][name].as_f64().unwrap();
        assert!((x - truth).abs() < 0.01, "{name}: {x} vs {truth}");
    }
}
