//! CB-1: the shipped scenarios reproduce the benchmark's reference isolation
//! to 0.1 % relative (in fact to the printed digits).

#![allow(clippy::unwrap_used)]

use std::path::Path;

use ispkit_sim::experiment::Experiment;
use ispkit_sim::scenario::Scenario;

fn run(name: &str) -> f64 {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(format!("cb1-{name}.toml"));
    let scenario = Scenario::read(&path).unwrap();
    let experiment = Experiment::new(&scenario, path.parent().unwrap()).unwrap();
    experiment.run(0, false).isolation_percent
}

fn check(name: &str, reference: f64) {
    let phi = run(name);
    let rel = (phi - reference).abs() / reference;
    assert!(rel < 1e-3, "cb1-{name}: {phi} vs {reference}");
    // The reference is printed to 6 decimals; ispkit agrees to all of them.
    assert!(
        (phi - reference).abs() < 5e-7,
        "cb1-{name}: {phi:.9} vs {reference}"
    );
}

#[test]
fn cb1_pi_matches_the_reference_isolation() {
    check("pi", 5.854899);
}

#[test]
fn cb1_nffcs_matches_the_reference_isolation() {
    check("nffcs", 3.456227);
}

#[test]
fn cb1_pa_matches_the_reference_isolation() {
    check("pa", 3.243631);
}

#[test]
fn cb1_rls_matches_the_reference_isolation() {
    check("rls", 3.334488);
}

/// Every experiment of a 21-run campaign of each mode, with each run's own
/// environment (so the lanes of a batch differ): the isolation and RMS
/// figures, bit for bit as recorded. Guards the simulator's optimizations,
/// which must not change one operation of the arithmetic. The bits depend on
/// the platform's `exp` and `sin`; they were recorded with x86-64 glibc.
#[test]
#[cfg_attr(
    not(all(target_arch = "x86_64", target_os = "linux", target_env = "gnu")),
    ignore = "figures recorded with x86-64 glibc's libm"
)]
fn cb1_campaigns_are_bitwise_the_recorded_figures() {
    use ispkit_sim::campaign::{Shard, run_campaign};
    let expected: [(&str, u64); 4] = [
        ("pi", 0x487c_2ad2_f981_f4a4),
        ("nffcs", 0x683a_f145_5591_81ce),
        ("pa", 0xa195_2805_979c_8a9a),
        ("rls", 0x6260_0f7c_c9bb_ffe6),
    ];
    for (name, want) in expected {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../scenarios")
            .join(format!("cb1-{name}.toml"));
        let mut s = Scenario::read(&path).unwrap();
        s.timing.duration = 2.0;
        s.metric.settle = 1.0;
        s.environment.friction_scale_std = 0.1;
        s.environment.ke_scale_std = 0.05;
        s.environment.inertia_scale_std = 0.05;
        s.environment.turbulence_amplitude_std = 0.05;
        s.environment.random_turbulence_phase = true;
        let e = Experiment::new(&s, path.parent().unwrap()).unwrap();
        let r = run_campaign(&e, 21, Shard::WHOLE, Some(1), false, &|_| {}).unwrap();
        // An order-dependent digest of every figure's bits.
        let digest = r.experiments.iter().fold(0u64, |h, x| {
            [x.isolation_percent, x.rms_percent, x.max_residual_deg_s]
                .iter()
                .fold(h, |h, v| h.rotate_left(7) ^ v.to_bits())
        });
        assert_eq!(digest, want, "cb1-{name}: digest {digest:#018x}");
    }
}
