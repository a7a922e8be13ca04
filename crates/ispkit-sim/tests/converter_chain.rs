//! The paper platform's converter chain through a whole experiment: the
//! relative rates from the converters' velocity words follow the truth, the
//! angle words resolve the 64X resolver's step, and a scenario that asks for
//! a converter's words without a converter is refused, naming the key.

#![allow(clippy::unwrap_used)]

use std::path::Path;

use ispkit_sim::experiment::Experiment;
use ispkit_sim::scenario::Scenario;
use ispkit_sim::sensors::{RateEstimatorParams, ResolverParams};

/// The paper platform, 3 s, with its converter chain.
fn platform() -> (Scenario, std::path::PathBuf) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper-platform.toml");
    let mut s = Scenario::read(&path).unwrap();
    s.timing.duration = 3.0;
    s.metric.settle = 1.0;
    // The platform as shipped carries the named chain: 64X resolvers on
    // 16-bit tracking converters, the IAG and OAG rates their velocity words.
    assert!(
        s.sensors.iag_resolver.converter.is_some()
            && s.sensors.iag_rate == RateEstimatorParams::Converter
            && s.sensors.oag_rate == RateEstimatorParams::Converter
    );
    (s, path.parent().unwrap().to_path_buf())
}

#[test]
fn converter_words_follow_the_truth() {
    let (s, dir) = platform();
    let conv = s.sensors.iag_resolver.converter.clone().unwrap();
    assert_eq!((conv.speed_ratio, conv.bits), (64, 16));
    let e = Experiment::new(&s, &dir).unwrap();
    let r = e.run(0, true);
    assert!(r.isolation_percent.is_finite());
    let t = r.signals.unwrap();
    let t = t.table();
    let col = |name: &str| t.column(name).unwrap();
    let (w2, w2_hat, theta2) = (col("w2"), col("w2_hat"), col("theta2"));
    let lsb = 360.0 / (64.0 * 65536.0);
    let (mut err2, mut sig2, mut n) = (0.0, 0.0, 0.0);
    for k in 1000..w2.len() {
        assert!(w2_hat[k].is_finite() && theta2[k].is_finite());
        // The angle word is a whole number of 64X LSB.
        let q = theta2[k] / lsb;
        assert!((q - q.round()).abs() < 1e-6, "theta2 {}", theta2[k]);
        err2 += (w2_hat[k] - w2[k]).powi(2);
        sig2 += w2[k].powi(2);
        n += 1.0;
    }
    // The velocity word lags (23.7 Hz) and is quantized to 0.0215 deg/s,
    // but tracks the relative rate: error well under a tenth of the signal.
    let (err, sig) = ((err2 / n).sqrt(), (sig2 / n).sqrt());
    assert!(
        sig > 0.1 && err < 0.1 * sig,
        "w2_hat error {err} on {sig} deg/s"
    );
}

#[test]
fn converter_rate_needs_a_converter() {
    let (mut s, dir) = platform();
    s.sensors.iag_resolver = ResolverParams::default();
    let e = Experiment::new(&s, &dir).unwrap_err();
    assert!(e.to_string().starts_with("`sensors.iag_rate.kind`"), "{e}");
    let (mut s, dir) = platform();
    s.sensors.oag_resolver.bits = 16;
    let e = Experiment::new(&s, &dir).unwrap_err();
    assert!(
        e.to_string().starts_with("`sensors.oag_resolver.bits`"),
        "{e}"
    );
    let (mut s, dir) = platform();
    if let Some(c) = s.sensors.ieg_resolver.converter.as_mut() {
        c.speed_ratio = 0;
    }
    let e = Experiment::new(&s, &dir).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("`sensors.ieg_resolver.converter.speed_ratio`"),
        "{e}"
    );
    // The tracking loop on the converter's angle word is accepted.
    let (mut s, dir) = platform();
    s.sensors.iag_rate = RateEstimatorParams::TrackingLoop {
        bandwidth_hz: 50.0,
        damping: std::f64::consts::FRAC_1_SQRT_2,
        output: Default::default(),
    };
    assert!(
        Experiment::new(&s, &dir)
            .unwrap()
            .run(0, false)
            .isolation_percent
            .is_finite()
    );
}

#[test]
fn converter_lanes_are_their_runs_alone() {
    let (s, dir) = platform();
    let e = Experiment::new(&s, &dir).unwrap();
    let jobs = [0, 1, 2].map(|i| (i, e.seed_of(i)));
    let batch = e.run_batch(jobs, false);
    for (r, (i, _)) in batch.iter().zip(jobs) {
        let alone = e.run(i, false);
        assert_eq!(
            r.isolation_percent.to_bits(),
            alone.isolation_percent.to_bits()
        );
        assert_eq!(
            r.max_residual_deg_s.to_bits(),
            alone.max_residual_deg_s.to_bits()
        );
    }
    assert_ne!(
        batch[0].isolation_percent.to_bits(),
        batch[1].isolation_percent.to_bits()
    );
}
