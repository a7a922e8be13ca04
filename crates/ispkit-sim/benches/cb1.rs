//! CB-1, the canonical closed-loop benchmark: one run in each mode, and a
//! campaign of 100 runs (lock-step batches of lanes) on one and on two
//! threads. Throughput is reported as control periods (or
//! experiment-periods) per second.

#![allow(clippy::unwrap_used)] // benchmark set-up: a failure is a bug to see at once

use std::path::Path;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use ispkit_sim::campaign::{Shard, run_campaign};
use ispkit_sim::experiment::Experiment;
use ispkit_sim::scenario::Scenario;
use ispkit_sim::sensors::{RateEstimatorParams, ResolverParams, TrackingOutput};

const MODES: [&str; 4] = ["pi", "nffcs", "pa", "rls"];

fn experiment(mode: &str) -> Experiment {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(format!("cb1-{mode}.toml"));
    Experiment::new(&Scenario::read(&path).unwrap(), path.parent().unwrap()).unwrap()
}

fn cb1(c: &mut Criterion) {
    let mut g = c.benchmark_group("cb1_single_run");
    g.sample_size(20);
    for mode in MODES {
        let e = experiment(mode);
        g.throughput(Throughput::Elements(e.periods() as u64));
        g.bench_function(mode, |b| b.iter(|| std::hint::black_box(e.run(0, false))));
    }
    g.finish();

    let campaign = |e: &Experiment, threads: usize| {
        run_campaign(e, 100, Shard::WHOLE, Some(threads), false, &|_| {}).unwrap()
    };
    let mut g = c.benchmark_group("cb1_campaign_100");
    g.sample_size(10);
    let e = experiment("pa");
    g.throughput(Throughput::Elements(100 * e.periods() as u64));
    for threads in [1usize, 2] {
        g.bench_function(format!("threads_{threads}"), |b| {
            b.iter(|| campaign(&e, threads))
        });
    }
    g.finish();

    // The other modes' campaigns on one thread (their controllers differ in cost).
    let mut g = c.benchmark_group("cb1_campaign_100_modes");
    g.sample_size(10);
    for mode in ["pi", "nffcs", "rls"] {
        let e = experiment(mode);
        g.throughput(Throughput::Elements(100 * e.periods() as u64));
        g.bench_function(format!("{mode}_threads_1"), |b| b.iter(|| campaign(&e, 1)));
    }
    g.finish();
}

/// The paper platform with the stand-in chain (static 18-bit resolvers,
/// control-rate tracking loops) or with the converter chain (64X resolvers on
/// 16-bit tracking converters, their velocity words as the rates).
fn paper_platform(old_chain: bool) -> Experiment {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper-platform.toml");
    let mut s = Scenario::read(&path).unwrap();
    // The platform carries the converter chain; the stand-in replaces it.
    if old_chain {
        let resolver = ResolverParams {
            bits: 18,
            noise_deg: 0.0002,
            ..ResolverParams::default()
        };
        let rate = RateEstimatorParams::TrackingLoop {
            bandwidth_hz: 50.0,
            damping: std::f64::consts::FRAC_1_SQRT_2,
            output: TrackingOutput::Integrator,
        };
        s.sensors.iag_resolver = resolver.clone();
        s.sensors.oag_resolver = resolver.clone();
        s.sensors.ieg_resolver = resolver.clone();
        s.sensors.oeg_resolver = resolver;
        s.sensors.iag_rate = rate.clone();
        s.sensors.oag_rate = rate;
    }
    Experiment::new(&s, path.parent().unwrap()).unwrap()
}

/// Periods per second of the paper platform, old chain against the converter
/// chain: a single run and a campaign of 16 (lanes of 8) on one thread.
fn converter_chain(c: &mut Criterion) {
    let mut g = c.benchmark_group("paper_platform_single_run");
    g.sample_size(10);
    for (name, old) in [("old_chain", true), ("converter_chain", false)] {
        let e = paper_platform(old);
        g.throughput(Throughput::Elements(e.periods() as u64));
        g.bench_function(name, |b| b.iter(|| std::hint::black_box(e.run(0, false))));
    }
    g.finish();
    let mut g = c.benchmark_group("paper_platform_campaign_16");
    g.sample_size(10);
    for (name, old) in [("old_chain", true), ("converter_chain", false)] {
        let e = paper_platform(old);
        g.throughput(Throughput::Elements(16 * e.periods() as u64));
        g.bench_function(name, |b| {
            b.iter(|| run_campaign(&e, 16, Shard::WHOLE, Some(1), false, &|_| {}).unwrap())
        });
    }
    g.finish();
}

criterion_group!(benches, cb1, converter_chain);
criterion_main!(benches);
