//! A paper-platform campaign of the four rows of Tables II-III (PI, PI +
//! NFFCS, PA-MRAC, RLS-MRAC) on one thread, for each of two resolver chains
//! on `scenarios/paper-platform.toml`: its converter chain (64X resolvers on
//! 16-bit tracking converters run at 67 kHz inside the plant integration)
//! and the stand-in chain the platform had before it ([`STAND_IN`]: 18-bit
//! static readings with white noise, tracking loops at the control rate).
//! Throughput is experiment-periods per second on one core; the ratio of the
//! two chains' medians is the converter chain's cost.
//!
//! One campaign is one full batch of lanes (`BATCH_LANES` experiments, the
//! lock-step SIMD lanes a campaign runs) per row over 3 s of the platform,
//! so that the benchmark runs in about two minutes; the rows' controllers
//! are set as `ispkit_paper::plan::controller_scenarios` sets them.
//!
//! Run with `cargo bench -p ispkit-sim --bench paper_campaign`.

#![allow(clippy::unwrap_used)] // benchmark set-up: a failure is a bug to see at once

use std::path::Path;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use ispkit_core::adaptive_law::{LawParams, ProjectionParams, RlsParams, Safeguards};
use ispkit_core::controller::Mode;
use ispkit_sim::campaign::{BATCH_LANES, Shard, run_campaign};
use ispkit_sim::experiment::Experiment;
use ispkit_sim::scenario::Scenario;

/// Simulated time of one experiment, s: long enough to leave the start-up
/// (the tracking loops and converters settle in tens of ms, the MRAC's
/// `s0` in about a second) and see the turbulence's reversal at 1.5 s (the
/// carrier's 1/6 Hz sine starts at its zero crossing), short enough for a
/// benchmark of a few minutes.
const DURATION: f64 = 3.0;

/// The paper's Table I: `b0 = sqrt(b+ b-) = 0.9827` and `s0(0) = sqrt(a+
/// a-) = 7.07e-7` (Section IV.C). The MRAC rows' cost does not depend on
/// which fit sets them; these are the paper's own figures.
const B0: f64 = 0.9827;
const S0: f64 = 7.07e-7;

/// The stand-in resolver chain the paper platform ran before its converter
/// chain: the reference of the converter chain's cost.
const STAND_IN: &str = r#"
ideal_observer = false
gyro = { bandwidth_hz = 150.0, noise_density = 0.0002, quantization = 0.0001 }
iag_resolver = { bits = 18, noise_deg = 0.0002 }
oag_resolver = { bits = 18, noise_deg = 0.0002 }
ieg_resolver = { bits = 18, noise_deg = 0.0002 }
oeg_resolver = { bits = 18, noise_deg = 0.0002 }
iag_rate = { kind = "tracking_loop", bandwidth_hz = 50.0 }
oag_rate = { kind = "tracking_loop", bandwidth_hz = 50.0 }
"#;

/// The four rows' experiments on the paper platform, with the stand-in
/// chain if `stand_in`.
fn rows(stand_in: bool) -> [Experiment; 4] {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper-platform.toml");
    let mut base = Scenario::read(&path).unwrap();
    if stand_in {
        base.sensors = toml::from_str(STAND_IN).unwrap();
    }
    base.timing.duration = DURATION;
    base.metric.settle = 1.0;
    base.controller.mrac.b0 = B0;
    // The laws of Sections IV.D and IV.E, without safeguards, as the paper
    // runs them (`ispkit_paper::plan::mrac_laws`).
    let pa = LawParams::Projection(ProjectionParams {
        lambda: 0.99,
        rho0: 1.0,
        s0_init: S0,
        safeguards: Safeguards::pure(),
    });
    let rls = LawParams::Rls(RlsParams {
        lambda: 0.95,
        p0: 1000.0,
        s0_init: S0,
        safeguards: Safeguards::pure(),
    });
    let row = |mode: Mode, law: Option<LawParams>| {
        let mut s = base.clone();
        s.controller.mode = mode;
        if let Some(law) = law {
            s.controller.law = law;
        }
        Experiment::new(&s, path.parent().unwrap()).unwrap()
    };
    [
        row(Mode::Pi, None),
        row(Mode::PiNffcs, None),
        row(Mode::Mrac, Some(pa)),
        row(Mode::Mrac, Some(rls)),
    ]
}

fn paper_campaign(c: &mut Criterion) {
    let n = BATCH_LANES as u64;
    let mut g = c.benchmark_group("paper_campaign_four_rows");
    g.sample_size(10);
    for (name, stand_in) in [("stand_in_chain", true), ("converter_chain", false)] {
        let rows = rows(stand_in);
        let periods: u64 = rows.iter().map(|e| n * e.periods() as u64).sum();
        g.throughput(Throughput::Elements(periods));
        g.bench_function(name, |b| {
            b.iter(|| {
                for e in &rows {
                    std::hint::black_box(
                        run_campaign(e, n, Shard::WHOLE, Some(1), false, &|_| {}).unwrap(),
                    );
                }
            })
        });
    }
    g.finish();
}

criterion_group!(benches, paper_campaign);
criterion_main!(benches);
