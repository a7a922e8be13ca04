//! IDENT-1 (`docs/benchmarks/IDENT1.md`) on the shipped record: the objective's value
//! at the truth, the record's regeneration, and (release builds) the fit's
//! accuracy targets and its independence of the thread count.

#![allow(clippy::unwrap_used, clippy::float_cmp)]

use ispkit_ident::ident1;
use ispkit_ident::rigid_body::RigidBodyFit;

fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

#[test]
fn ident1_segmented_rmse_at_the_truth_is_0_017388() {
    // IDENT1.md: "RMSE at the truth: 0.017388" (RK4, 10 substeps, resets at
    // k mod 50 = 0 unscored, k = 0 scored from rest).
    let data = ident1::record().unwrap();
    assert_eq!(data.len(), ident1::PERIODS);
    let r = ident1::rmse(&data, &ident1::from_si(&ident1::TRUTH_SI)).unwrap();
    assert!((r - ident1::RMSE_AT_TRUTH).abs() < 5e-7, "{r}");
}

#[test]
fn ident1_voltage_is_the_cb1_pi_loop_bit_for_bit() {
    // The record is the CB-1 plant under the CB-1 PI tracking Eq. (20): the
    // regenerated voltage equals the shipped one exactly (the noise, from
    // another generator, is not fed back), and the shipped rate is the true
    // rate plus noise of std 0.01 deg/s.
    let data = ident1::record().unwrap();
    let (v, w) = ident1::simulate(&ident1::TRUTH_SI, 0.0, 0);
    for (k, (a, b)) in v.iter().zip(data.torque()).enumerate() {
        assert_eq!((a * ident1::KE).to_bits(), b.to_bits(), "period {k}");
    }
    let noise: Vec<f64> = data.velocity().iter().zip(&w).map(|(a, b)| a - b).collect();
    let m = noise.iter().sum::<f64>() / noise.len() as f64;
    let sd = (noise.iter().map(|e| (e - m) * (e - m)).sum::<f64>() / noise.len() as f64).sqrt();
    assert!((sd - 0.01).abs() < 3e-4 && m.abs() < 5e-4, "{m} {sd}");
    assert!((ispkit_ident::conditioning::noise_std(data.velocity()) / 0.01 - 1.0).abs() < 0.05);
}

fn check_targets(fit: &RigidBodyFit) {
    let r = &fit.report;
    let si = ident1::to_si(&r.parameters.iter().map(|p| p.1).collect::<Vec<_>>());
    // RMSE at least as good as the best peer's (CMA-ES, 0.017002 at the six
    // decimals IDENT1.md prints); below the truth's 0.017388.
    assert!(r.rmse < ident1::BEST_PEER_RMSE + 5e-7, "rmse {}", r.rmse);
    // Inertia, Coulomb, static and Stribeck velocity within 2 % of the truth.
    for ((name, est), truth) in ident1::NAMES.iter().zip(si).zip(ident1::TRUTH_SI).take(4) {
        let e = est / truth - 1.0;
        assert!(e.abs() < 0.02, "{name}: {:+.3} %", 100.0 * e);
    }
    // Intervals for all six; the weakly identified exponent and viscous
    // coefficient get wide ones.
    assert_eq!(r.ci95.len(), 6);
    for (i, (name, [lo, hi])) in r.ci95.iter().enumerate() {
        let x = r.parameters[i].1;
        assert!(
            lo < hi && *lo <= x && x <= *hi,
            "{name}: [{lo}, {hi}] around {x}"
        );
    }
    let rel = |i: usize| (r.ci95[i].1[1] - r.ci95[i].1[0]) / 2.0 / r.parameters[i].1;
    assert!(rel(4) > 0.02, "exponent interval {:.4}", rel(4));
    assert!(rel(5) > 0.2, "viscous interval {:.4}", rel(5));
    assert!(rel(0) < 0.01, "inertia interval {:.4}", rel(0));
}

#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "a whole IDENT-1 fit: run with `cargo test --release`"
)]
fn ident1_fit_meets_its_targets_and_is_identical_on_one_and_two_threads() {
    let data = ident1::record().unwrap();
    let two = in_pool(2, || ident1::fit(&data).unwrap());
    check_targets(&two);
    let one = in_pool(1, || ident1::fit(&data).unwrap());
    assert_eq!(one.report.parameters.len(), two.report.parameters.len());
    for (a, b) in one.report.parameters.iter().zip(&two.report.parameters) {
        assert_eq!(a.1.to_bits(), b.1.to_bits(), "{}", a.0);
    }
    for (a, b) in one.report.ci95.iter().zip(&two.report.ci95) {
        assert_eq!(a.1[0].to_bits(), b.1[0].to_bits());
        assert_eq!(a.1[1].to_bits(), b.1[1].to_bits());
    }
    assert_eq!(one.report.rmse.to_bits(), two.report.rmse.to_bits());
    assert_eq!(one.report.evaluations, two.report.evaluations);
}

#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "long open-loop replays: run with `cargo test --release`"
)]
fn open_loop_replay_is_chaotic_in_the_parameters() {
    // IDENT1.md: "a relative change of 1e-12 moves the RMSE from 0.01 to
    // 1.5". On the first 3 s: 0.0101 deg/s at the truth, up to about 0.5
    // deg/s at the truth times (1 ± 1e-12); the segmented objective moves by
    // less than 1e-9 for the same change.
    use ispkit_ident::optimize::Problem;
    use ispkit_ident::rigid_body::{Objective, RigidBodyData};
    let data = ident1::record().unwrap();
    let n = 3000;
    let d = RigidBodyData::new(
        data.torque()[..n].to_vec(),
        data.velocity()[..n].to_vec(),
        ident1::TS,
    )
    .unwrap();
    let x = ident1::from_si(&ident1::TRUTH_SI);
    let open = ident1::problem(
        &d,
        Objective::OpenLoop {
            start_at_rest: true,
        },
    )
    .unwrap();
    let seg = ident1::problem(&d, ident1::objective()).unwrap();
    let (o0, s0) = (open.cost(&x), seg.cost(&x));
    assert!(o0 < 0.02, "{o0}");
    let (mut o_worst, mut s_worst) = (0.0f64, 0.0f64);
    for i in 0..6 {
        for f in [1.0 + 1e-12, 1.0 - 1e-12] {
            let mut y = x.to_vec();
            y[i] *= f;
            o_worst = o_worst.max((open.cost(&y) - o0).abs());
            s_worst = s_worst.max((seg.cost(&y) - s0).abs());
        }
    }
    assert!(o_worst > 0.1, "open loop moved by {o_worst}");
    assert!(s_worst < 1e-9, "segmented moved by {s_worst}");
}

#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "twenty IDENT-1 fits: run with `cargo test --release`"
)]
fn ident1_intervals_cover_the_truth_on_replicates() {
    // The 95 % intervals' coverage on 20 records regenerated with fresh
    // noise (seeds 1..=20, the first half of `examples/ident1_coverage.rs`'s
    // 40): each interval contains the truth in at least 18 of 20 (these
    // 20 give 20, 18, 19, 19, 18, 18; the example's 40 give 100, 95, 97.5,
    // 97.5, 95, 95 %). With the Gauss-Newton bread instead of the secant
    // Hessian, Coulomb and viscous fell to 14 and 11 of 20.
    let truth = ident1::from_si(&ident1::TRUTH_SI);
    let mut hits = [0u32; 6];
    let n = 20;
    for seed in 1..=n {
        let fit = ident1::fit(&ident1::replicate(seed).unwrap()).unwrap();
        for (i, (_, [lo, hi])) in fit.report.ci95.iter().enumerate() {
            if *lo <= truth[i] && truth[i] <= *hi {
                hits[i] += 1;
            }
        }
    }
    eprintln!("coverage of 20: {hits:?}");
    for (name, h) in ident1::NAMES.iter().zip(hits) {
        assert!(h >= 18, "{name}: {h} of {n}");
    }
}
