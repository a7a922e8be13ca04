//! Long runs: what the soak bench (`benches/soak.rs`) relies on, checked on
//! short runs. An observed run hands out exactly the rows a recorded run
//! keeps, and a run's periods do not depend on how long it is (so the first
//! hour of a day-long run is the first hour of an hour-long one).

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;

use ispkit_sim::experiment::{CHANNELS, Experiment};
use ispkit_sim::scenario::Scenario;

/// CB-1's MRAC with noisy sensors, the observer, a drifting environment.
fn scenario(duration: f64) -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/cb1-rls.toml");
    let mut s = Scenario::read(&path).unwrap();
    s.timing.duration = duration;
    s.metric.settle = 0.5;
    s.sensors.ideal_observer = false;
    s.sensors.gyro.noise_density = 0.001;
    s.sensors.iag_resolver.noise_deg = 0.001;
    s.environment.friction_scale_std = 0.1;
    s.environment.friction_drift_std = 0.01;
    s
}

fn rows(table: &ispkit_sim::Table) -> Vec<Vec<u64>> {
    let cols: Vec<&[f64]> = CHANNELS
        .iter()
        .map(|c| table.column(c.0).unwrap())
        .collect();
    (0..table.rows())
        .map(|k| cols.iter().map(|c| c[k].to_bits()).collect())
        .collect()
}

#[test]
fn an_observed_run_sees_the_rows_a_recorded_run_keeps() {
    let e = Experiment::new(&scenario(2.0), Path::new(".")).unwrap();
    let recorded = e.run(3, true);
    let mut seen = Vec::new();
    let observed = e.run_observed(3, |row| seen.push(row.map(f64::to_bits).to_vec()));
    assert_eq!(seen, rows(recorded.signals.as_ref().unwrap().table()));
    assert!(observed.signals.is_none());
    assert_eq!(
        observed.isolation_percent.to_bits(),
        recorded.isolation_percent.to_bits()
    );
}

#[test]
fn a_runs_periods_do_not_depend_on_its_length() {
    let short = Experiment::new(&scenario(1.5), Path::new("."))
        .unwrap()
        .run(1, true);
    let long = Experiment::new(&scenario(3.0), Path::new("."))
        .unwrap()
        .run(1, true);
    let (a, b) = (
        rows(short.signals.as_ref().unwrap().table()),
        rows(long.signals.as_ref().unwrap().table()),
    );
    assert_eq!(a.len(), 1500);
    assert_eq!(a[..], b[..1500]);
}
