//! MATLAB MAT-file logs wherever CSV logs are read: the same commands on the
//! same numbers give the same output.

#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a failure is the test failing

mod common;
use common::*;
use std::path::{Path, PathBuf};

/// The CSV log `csv` rewritten as a MAT-file beside it in `dir`.
fn as_mat(csv: &Path, dir: &Path, compressed: bool) -> PathBuf {
    let t = ispkit_sim::Table::read_csv(csv).unwrap();
    let p = dir.join(format!(
        "{}.mat",
        csv.file_stem().unwrap().to_string_lossy()
    ));
    ispkit_data::mat::write_mat(&t, std::fs::File::create(&p).unwrap(), compressed).unwrap();
    p
}

#[test]
fn replay_of_a_mat_log_is_the_replay_of_its_csv_to_the_byte() {
    let csv = mrac_log();
    let dir = tempfile::tempdir().unwrap();
    let run = |log: &Path| {
        ispkit_ok(&adaptive_law(
            "pa",
            "0.99",
            "0.9827",
            "7.07e-7",
            &[arg(log)],
        ))
        .stdout
    };
    let reference = run(&csv);
    assert!(reference.len() > 100);
    for compressed in [false, true] {
        let mat = as_mat(&csv, dir.path(), compressed);
        assert_eq!(run(&mat), reference, "compressed: {compressed}");
    }
}

#[test]
fn plot_reads_a_mat_log() {
    let dir = tempfile::tempdir().unwrap();
    let mut t = ispkit_sim::Table::with_columns(&["t", "w"]);
    for k in 0..500 {
        let x = f64::from(k) * 1e-3;
        t.push_row(&[x, (std::f64::consts::TAU * 2.0 * x).sin()]);
    }
    let mat = dir.path().join("log.mat");
    ispkit_data::mat::write_mat(&t, std::fs::File::create(&mat).unwrap(), true).unwrap();
    ispkit_ok(&plot(&mat, "t", "w", &[]));
    let svg = std::fs::read_to_string(dir.path().join("log.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("<polyline"));
    // A variable that is not in the file: exit 2, naming what there is.
    let err = ispkit_fails(&plot(&mat, "t", "w2", &[]), 2);
    assert!(
        err.contains("log.mat") && err.contains("`w2`") && err.contains("t, w"),
        "{err}"
    );
}
