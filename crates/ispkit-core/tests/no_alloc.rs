//! A full controller step allocates nothing: checked with a counting global
//! allocator. Run without the test harness (`harness = false`): this
//! thread is the only one, so no other allocates meanwhile.

#![allow(clippy::unwrap_used)] // test set-up: a failure is the test failing

use std::alloc::System;

use ispkit_core::controller::Measurements;
use stats_alloc::{INSTRUMENTED_SYSTEM, Region, StatsAlloc};

#[global_allocator]
static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

fn main() {
    full_controller_step_allocates_nothing();
    println!("no_alloc: full_controller_step_allocates_nothing ... ok");
}

fn full_controller_step_allocates_nothing() {
    let model = ispkit_core::demo::friction().try_build().unwrap();
    let mut controller = ispkit_core::demo::full_controller()
        .try_build(1e-3, model)
        .unwrap();
    let inputs: Vec<Measurements> = (0..10_000)
        .map(|k| {
            let t = k as f64 * 1e-3;
            let w = std::f64::consts::PI * (2.0 * std::f64::consts::PI * t / 6.0).sin();
            Measurements {
                w1: if k % 997 == 0 { f64::NAN } else { 0.05 * w },
                w2: -0.95 * w,
                theta2: 0.3 * w,
                theta_e: 10.0,
                theta_big_e: 5.0,
                w2a: 0.0,
            }
        })
        .collect();
    let region = Region::new(GLOBAL);
    let mut acc = 0.0;
    for m in &inputs {
        acc += controller.update(m, None).v;
    }
    let stats = region.change();
    assert!(acc.is_finite());
    assert_eq!(stats.allocations, 0, "{stats:?}");
    assert_eq!(stats.reallocations, 0, "{stats:?}");
    assert_eq!(stats.deallocations, 0, "{stats:?}");
}
