//! The simulation step allocates nothing: a run's allocations (made once, at
//! its start) do not grow with its length. Run without the test harness
//! (`harness = false`): this thread is the only one, so no other allocates
//! meanwhile.

#![allow(clippy::unwrap_used)]

use std::alloc::System;
use std::path::Path;

use ispkit_sim::experiment::Experiment;
use ispkit_sim::scenario::Scenario;
use ispkit_sim::sensors::RateEstimatorParams;
use stats_alloc::{INSTRUMENTED_SYSTEM, Region, StatsAlloc};

#[global_allocator]
static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

fn main() {
    allocations_do_not_grow_with_the_run_length();
    println!("no_alloc: allocations_do_not_grow_with_the_run_length ... ok");
}

fn allocations_do_not_grow_with_the_run_length() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/cb1-rls.toml");
    // Noisy, filtered gyro and the observer on.
    let mut s = Scenario::read(&path).unwrap();
    s.sensors.ideal_observer = false;
    s.sensors.gyro.noise_density = 0.001;
    s.sensors.gyro.bandwidth_hz = Some(150.0);
    let count = |duration: f64| {
        let mut s = s.clone();
        s.timing.duration = duration;
        s.metric.settle = 0.5;
        let e = Experiment::new(&s, Path::new(".")).unwrap();
        let region = Region::new(GLOBAL);
        let r = e.run(0, false);
        assert!(r.isolation_percent.is_finite());
        region.change().allocations
    };
    let short = count(1.0);
    let long = count(4.0);
    assert_eq!(
        short, long,
        "allocations grow with the run: {short} vs {long}"
    );
    assert!(short < 50, "{short} allocations per run");

    // The paper platform's converter chain (converters stepped inside the
    // plant integration) allocates nothing per period either.
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper-platform.toml");
    let s = Scenario::read(&path).unwrap();
    // The platform as shipped carries the named chain: 64X resolvers on
    // 16-bit tracking converters, the IAG and OAG rates their velocity words.
    assert!(
        s.sensors.iag_resolver.converter.is_some()
            && s.sensors.iag_rate == RateEstimatorParams::Converter
            && s.sensors.oag_rate == RateEstimatorParams::Converter
    );
    let count = |duration: f64| {
        let mut s = s.clone();
        s.timing.duration = duration;
        s.metric.settle = 0.2;
        let e = Experiment::new(&s, path.parent().unwrap()).unwrap();
        let region = Region::new(GLOBAL);
        let r = e.run(0, false);
        assert!(r.isolation_percent.is_finite());
        region.change().allocations
    };
    let (short, long) = (count(0.5), count(1.5));
    assert_eq!(short, long, "converter chain: {short} vs {long}");
}
