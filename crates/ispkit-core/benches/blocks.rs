//! Benchmarks of the real-time blocks (criterion).
//!
//! Per-step cost of each real-time block and of the whole controller step.

#![allow(clippy::unwrap_used)] // benchmark set-up: a failure is a bug to see at once

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use ispkit_core::adaptive_law::{AdaptiveLaw, Projection, ProjectionParams, Rls, RlsParams};
use ispkit_core::controller::Measurements;
use ispkit_core::feedforward::{Nffcs, NffcsParams};
use ispkit_core::filter::{Notch, NotchParams};
use ispkit_core::observer::{Observer, ObserverInput, ObserverParams};
use ispkit_core::pi::{Pi, PiParams};

const TS: f64 = 1e-3;

/// A slowly varying, sign-changing test signal (deg/s), as the turbulence is.
fn signal(k: u64) -> f64 {
    let t = k as f64 * TS;
    std::f64::consts::PI * (2.0 * std::f64::consts::PI * t / 6.0).sin() + 0.01 * ((k % 7) as f64)
}

/// One step of an adaptive law, regressor from `next`, `y = 0.3`.
fn bench_law(
    c: &mut Criterion,
    name: &str,
    mut law: impl AdaptiveLaw,
    next: &mut impl FnMut() -> f64,
) {
    c.bench_function(name, |b| {
        b.iter(|| black_box(law.update(black_box(next()), black_box(0.3))))
    });
}

fn blocks(c: &mut Criterion) {
    let inputs: Vec<f64> = (0..4096).map(signal).collect();
    let mut i = 0usize;
    let mut next = move || {
        i = (i + 1) & 4095;
        inputs[i]
    };

    let mut pi = Pi::new(PiParams::default().try_build(TS).unwrap());
    c.bench_function("pi_update", |b| {
        b.iter(|| black_box(pi.update(black_box(next()), 0.1)))
    });

    let notch = NotchParams {
        center_hz: 150.0,
        width_hz: 40.0,
        depth_db: 20.0,
    };
    let mut n = Notch::new(notch.try_build(TS).unwrap());
    c.bench_function("notch_update", |b| {
        b.iter(|| black_box(n.update(black_box(next()))))
    });

    let model = ispkit_core::demo::friction().try_build().unwrap();
    let mut ff = Nffcs::new(NffcsParams::default().try_build(TS).unwrap(), model);
    c.bench_function("nffcs_update", |b| {
        b.iter(|| black_box(ff.update(black_box(next()), 1.0)))
    });

    let pa = Projection::new(ProjectionParams::default().try_build().unwrap());
    bench_law(c, "adaptive_law_pa_update", pa, &mut next);
    let rls = Rls::new(RlsParams::default().try_build().unwrap());
    bench_law(c, "adaptive_law_rls_update", rls, &mut next);
    let pa_pure = Projection::new(ProjectionParams::cb1().try_build().unwrap());
    bench_law(c, "adaptive_law_pa_pure_update", pa_pure, &mut next);
    let rls_pure = Rls::new(RlsParams::cb1().try_build().unwrap());
    bench_law(c, "adaptive_law_rls_pure_update", rls_pure, &mut next);

    let obs_params = ObserverParams::uniform(ispkit_core::filter::SmoothingParams::CutoffHz(100.0));
    let mut obs = Observer::new(obs_params.try_build(TS).unwrap());
    c.bench_function("observer_update_filtered", |b| {
        b.iter(|| {
            let w = next();
            black_box(obs.update(black_box(&ObserverInput {
                w1: 0.01 * w,
                w2: -w,
                theta_e: 10.0,
                theta_big_e: 5.0,
                w2a: 0.0,
            })))
        })
    });

    let mut controller = ispkit_core::demo::full_controller()
        .try_build(TS, model)
        .unwrap();
    c.bench_function("controller_step_full", |b| {
        b.iter(|| {
            let w = next();
            let m = Measurements {
                w1: 0.05 * w,
                w2: -0.95 * w,
                theta2: 0.3 * w,
                theta_e: 10.0,
                theta_big_e: 5.0,
                w2a: 0.01,
            };
            black_box(controller.update(black_box(&m), None))
        })
    });
}

criterion_group!(benches, blocks);
criterion_main!(benches);
