//! Tests of the rate estimators: the tracking loop and the filtered
//! difference against their designs and closed forms.

use std::f64::consts::PI;

use super::*;
use crate::sensors::fixtures::*;
use crate::sensors::{Resolver, ResolverParams};

// ---- rate estimators ------------------------------------------------

const OUTPUTS: [TrackingOutput; 2] = [TrackingOutput::Integrator, TrackingOutput::LoopFilter];

#[test]
fn tracking_loop_gains_from_the_bandwidth() {
    // Integrator output at zeta = 1/sqrt 2: a Butterworth low-pass, wn = 2 pi bw.
    let c = tracking(50.0).try_build("p", TS).unwrap();
    let wn = c.natural_frequency().unwrap();
    assert!((wn - TWO_PI * 50.0).abs() < 1e-9);
    let (kp, ki) = c.tracking_gains().unwrap();
    assert!((kp - 2.0f64.sqrt() * wn).abs() < 1e-9);
    assert!((ki - wn * wn).abs() < 1e-6);
    // Loop-filter output: (wn3dB / wn)^2 = 2 + sqrt 5.
    let c = tracking_with(50.0, TrackingOutput::LoopFilter)
        .try_build("p", TS)
        .unwrap();
    let wn = c.natural_frequency().unwrap();
    assert!((wn - TWO_PI * 50.0 / (2.0 + 5.0f64.sqrt()).sqrt()).abs() < 1e-9);
    // The continuous responses are 1/sqrt 2 at the bandwidth for any damping.
    for zeta in [0.1, 0.3, ZETA, 1.0, 2.0, 5.0] {
        let z2 = 4.0 * zeta * zeta;
        let u = bandwidth_ratio(zeta, TrackingOutput::Integrator).powi(2);
        let g2 = 1.0 / ((1.0 - u).powi(2) + z2 * u);
        assert!((g2 - 0.5).abs() < 1e-12, "integrator, zeta {zeta}");
        let u = bandwidth_ratio(zeta, TrackingOutput::LoopFilter).powi(2);
        let g2 = (1.0 + z2 * u) / ((1.0 - u).powi(2) + z2 * u);
        assert!((g2 - 0.5).abs() < 1e-12, "loop filter, zeta {zeta}");
    }
}

#[test]
fn tracking_loop_follows_a_ramp_with_zero_velocity_error() {
    // Type II. 1000 deg/s passes ±180 every 0.36 s: wrapping must not show.
    for output in OUTPUTS {
        for rate in [10.0, -37.5, 1000.0] {
            let mut e = estimator(tracking_with(50.0, output));
            let mut v = 0.0;
            for k in 0..2000 {
                v = e.update(12.0 + rate * k as f64 * TS, f64::NAN);
            }
            assert!(
                (v - rate).abs() < 1e-9 * rate.abs(),
                "{output:?}: {v} vs {rate}"
            );
        }
        // Preset: steady state from the first sample.
        let mut e = estimator(tracking_with(50.0, output));
        e.preset(170.0, 1000.0);
        for k in 0..100 {
            let v = e.update(170.0 + 1000.0 * k as f64 * TS, 0.0);
            assert!((v - 1000.0).abs() < 1e-9, "{output:?}, k = {k}: {v}");
        }
        // A NaN angle holds the output.
        assert!((e.update(f64::NAN, 0.0) - 1000.0).abs() < 1e-9);
    }
}

#[test]
fn tracking_loop_stability_limit_is_enforced() {
    // At zeta = 1/sqrt 2: x = wn Ts < 2 / (zeta + sqrt(zeta^2 + 1)) = 1.0353,
    // the root of 1 - a1 + a0 = 4 - 4 zeta x - x^2.
    let limit = stability_limit(ZETA);
    assert!((limit - 1.0353).abs() < 1e-4);
    assert!((4.0 - 4.0 * ZETA * limit - limit * limit).abs() < 1e-12);
    // In bandwidth at 1 ms: 164.8 Hz (integrator output), 339.1 Hz (loop filter).
    for (output, bw_max) in [
        (TrackingOutput::Integrator, 164.8),
        (TrackingOutput::LoopFilter, 339.1),
    ] {
        let b = limit / TS * bandwidth_ratio(ZETA, output) / TWO_PI;
        assert!((b - bw_max).abs() < 0.1, "{b}");
        assert!(tracking_with(b * 0.999, output).try_build("p", TS).is_ok());
        let e = tracking_with(b * 1.001, output)
            .try_build("p", TS)
            .unwrap_err();
        assert!(e.to_string().starts_with("`p.bandwidth_hz`"), "{e}");
    }
    // Just below the limit an angle step dies out, just above it grows
    // (the configuration is built by hand to pass the validation).
    let run = |x: f64| {
        let wn = x / TS;
        let cfg = RateEstimatorConfig {
            ts: TS,
            form: Form::TrackingLoop {
                kp: 2.0 * ZETA * wn,
                ki: wn * wn,
                wn,
                output: TrackingOutput::Integrator,
            },
        };
        let mut e = RateEstimator::new(cfg);
        e.preset(0.0, 0.0);
        let v: Vec<f64> = (0..3000).map(|_| e.update(1e-6, 0.0).abs()).collect();
        let early = v[..100].iter().copied().fold(0.0, f64::max);
        let late = v[2900..].iter().copied().fold(0.0, f64::max);
        late / early
    };
    assert!(run(0.98 * limit) < 1e-3);
    assert!(run(1.02 * limit) > 1e3);
    let e = RateEstimatorParams::TrackingLoop {
        bandwidth_hz: 50.0,
        damping: 0.05,
        output: TrackingOutput::Integrator,
    }
    .try_build("p", TS)
    .unwrap_err();
    assert!(e.to_string().starts_with("`p.damping`"), "{e}");
}

/// Measured gain (estimate amplitude / true rate amplitude) for a sine
/// angle at `f` Hz, after 0.5 s of settling.
fn measured_gain(p: &RateEstimatorParams, f: f64) -> f64 {
    let mut e = estimator(p.clone());
    let amp = 1.0; // deg; small signal, no quantization
    let settle = 500;
    // At least two periods and 0.5 s.
    let n = ((2.0 / f).max(0.5) / TS).round() as usize;
    let mut y = Vec::with_capacity(n);
    for k in 0..settle + n {
        let v = e.update(amp * (TWO_PI * f * k as f64 * TS).sin(), 0.0);
        if k >= settle {
            y.push(v);
        }
    }
    amplitude(&y, f, settle) / (amp * TWO_PI * f)
}

#[test]
fn tracking_loop_minus_3db_near_the_design_bandwidth() {
    for output in OUTPUTS {
        for bw in [20.0, 50.0] {
            let p = tracking_with(bw, output);
            let cfg = p.try_build("p", TS).unwrap();
            for f in [bw / 10.0, bw / 2.0, bw, 2.0 * bw, 4.0 * bw] {
                // The simulation agrees with the discrete closed form (the
                // 0.5 s of settling leave less than e^-20 of the transient).
                let g = measured_gain(&p, f);
                let c = cfg.gain(f);
                assert!(
                    (g - c).abs() < 1e-6,
                    "{output:?} bw {bw}, f {f}: {g} vs {c}"
                );
            }
            // The discrete loop departs from the continuous design by O(x),
            // x = wn Ts (0.126 and 0.314 for the integrator output, 0.061
            // and 0.153 for the loop filter). The integrator output keeps
            // its -3 dB point (0.7071 and 0.7065 at the bandwidth: within
            // x / 100); the loop filter's direct path is raised by about
            // 0.6 x (0.744 and 0.806): within 0.7 x.
            let x = cfg.natural_frequency().unwrap() * TS;
            let tol = match output {
                TrackingOutput::Integrator => 0.01 * x,
                TrackingOutput::LoopFilter => 0.7 * x,
            };
            let g = measured_gain(&p, bw);
            assert!(
                (g - std::f64::consts::FRAC_1_SQRT_2).abs() < tol,
                "{output:?} bw {bw}: gain {g} at the bandwidth (x = {x})"
            );
            // Across the band, within 0.7 x of the continuous design (the loop
            // filter peaks: 1.041 at bw / 10).
            let wn = cfg.natural_frequency().unwrap();
            for f in [bw / 10.0, bw / 2.0, 2.0 * bw, 4.0 * bw] {
                let u = (TWO_PI * f / wn).powi(2);
                let z2 = 4.0 * ZETA * ZETA;
                let num = match output {
                    TrackingOutput::Integrator => 1.0,
                    TrackingOutput::LoopFilter => 1.0 + z2 * u,
                };
                let continuous = (num / ((1.0 - u).powi(2) + z2 * u)).sqrt();
                let g = measured_gain(&p, f);
                assert!(
                    (g - continuous).abs() < 0.7 * x,
                    "{output:?} bw {bw}, f {f}: {g} vs continuous {continuous}"
                );
            }
        }
    }
}

#[test]
fn filtered_difference_dc_gain_and_response() {
    let p = RateEstimatorParams::FilteredDifference { cutoff_hz: 30.0 };
    let cfg = p.try_build("p", TS).unwrap();
    let alpha = cfg.alpha().unwrap();
    assert!((alpha - (1.0 - (-TWO_PI * 30.0 * TS).exp())).abs() < 1e-15);
    // Ramp through the wrap: DC gain 1.
    let mut e = RateEstimator::new(cfg);
    let mut v = 0.0;
    for k in 0..1000 {
        v = e.update(175.0 + 123.0 * k as f64 * TS, 0.0);
    }
    assert!((v - 123.0).abs() < 1e-6, "{v}");
    // First-order step response in the rate: 1 - (1 - alpha)^k.
    let mut e = RateEstimator::new(cfg);
    e.update(0.0, 0.0);
    for k in 1..50 {
        let v = e.update(10.0 * k as f64 * TS, 0.0);
        let expected = 10.0 * (1.0 - (1.0 - alpha).powi(k));
        assert!((v - expected).abs() < 1e-9, "k {k}: {v} vs {expected}");
    }
    // Sine response matches the closed form.
    for f in [3.0, 30.0, 100.0] {
        let g = measured_gain(&p, f);
        assert!(
            (g - cfg.gain(f)).abs() < 1e-6,
            "f {f}: {g} vs {}",
            cfg.gain(f)
        );
    }
    // Preset gives the steady state at once.
    let mut e = RateEstimator::new(cfg);
    e.preset(-179.0, -50.0);
    for k in 0..20 {
        let v = e.update(-179.0 - 50.0 * k as f64 * TS, 0.0);
        assert!((v + 50.0).abs() < 1e-9, "{v}");
    }
    for bad in [501.0, 0.0, -1.0, f64::NAN] {
        let e = RateEstimatorParams::FilteredDifference { cutoff_hz: bad }
            .try_build("p", TS)
            .unwrap_err();
        assert!(e.to_string().starts_with("`p.cutoff_hz`"), "{e}");
    }
    // 0 is refused by the range itself, which says so.
    let e = RateEstimatorParams::FilteredDifference { cutoff_hz: 0.0 }
        .try_build("p", TS)
        .unwrap_err();
    assert!(e.to_string().contains("range (0, 500]"), "{e}");
}

/// The error of `w2_hat` on CB-1's turbulence as a relative rate (pi deg/s
/// at 1/6 Hz, a 3 deg angle) through a resolver of `bits` at 1 ms: (rms,
/// max) over 1 s <= t < 12 s, deg/s. `None`: the plain backward difference.
fn turbulence_errors(bits: u32, p: Option<RateEstimatorParams>) -> (f64, f64) {
    let res = ResolverParams {
        bits,
        ..ResolverParams::default()
    }
    .try_build("r")
    .unwrap();
    let mut s = Resolver::new(res);
    let mut est = p.map(estimator);
    let mut r = rng(11);
    let (a, f) = (PI, 1.0 / 6.0);
    let amp_deg = a / (TWO_PI * f); // 3 deg
    let (mut prev, mut sum2, mut max, mut n) = (f64::NAN, 0.0, 0.0f64, 0);
    if let Some(e) = est.as_mut() {
        e.preset(1.0 - amp_deg, 0.0);
    }
    for k in 0..12_000 {
        let t = k as f64 * TS;
        let theta = 1.0 - amp_deg * (TWO_PI * f * t).cos(); // deg
        let rate = a * (TWO_PI * f * t).sin();
        let y = s.read(theta * D2R, &mut r);
        let v = match est.as_mut() {
            Some(e) => e.update(y, rate),
            None => (y - prev) / TS,
        };
        prev = y;
        if t >= 1.0 {
            let err = v - rate;
            sum2 += err * err;
            max = max.max(err.abs());
            n += 1;
        }
    }
    ((sum2 / n as f64).sqrt(), max)
}

#[test]
fn rate_must_be_designed_not_differenced() {
    let count = 360.0 / 65536.0 / TS; // one count per sample, deg/s
    assert!((count - 5.493).abs() < 1e-3);
    // Plain difference: a train of 0 and ±1 count (|rate| < 1 count per
    // sample). Expected rms from that picture, E[d^2] = count E|w|:
    // sqrt(count E|w| - E[w^2]) = sqrt(5.493 * 2 - pi^2 / 2) = 2.46 deg/s.
    let (rms, max) = turbulence_errors(16, None);
    assert!((rms - 2.46).abs() < 0.05, "difference rms {rms}");
    assert!(max > count - PI && max < count, "difference max {max}");
    // Filtered difference at 50 Hz: still about half a deg/s (0.47).
    let (rms_f, _) = turbulence_errors(
        16,
        Some(RateEstimatorParams::FilteredDifference { cutoff_hz: 50.0 }),
    );
    assert!(rms_f > 0.35 && rms_f < 0.6, "filtered rms {rms_f}");
    // Tracking loop, integrator output: 0.046 deg/s at 20 Hz (well below
    // 0.1), 0.18 at 50 Hz (the quantization floor, see below), 14 and 2.6
    // times better than the plain and the filtered difference.
    let (rms_20, max_20) = turbulence_errors(16, Some(tracking(20.0)));
    assert!(
        rms_20 < 0.06 && max_20 < 0.25,
        "tracking 20 Hz {rms_20} / {max_20}"
    );
    let (rms_50, max_50) = turbulence_errors(16, Some(tracking(50.0)));
    assert!(rms_50 > 0.14 && rms_50 < 0.22, "tracking 50 Hz {rms_50}");
    assert!(max_50 < 0.9, "tracking 50 Hz max {max_50}");
    assert!(rms / rms_50 > 12.0 && rms_f / rms_50 > 2.3);
    // Loop-filter output at 50 Hz: kp passes the quantization (0.40).
    let (rms_lf, _) = turbulence_errors(16, Some(tracking_with(50.0, TrackingOutput::LoopFilter)));
    assert!(rms_lf > 0.3 && rms_lf < 0.5, "loop filter 50 Hz {rms_lf}");
    // Ideal: no error at all.
    let (rms_i, _) = turbulence_errors(16, Some(RateEstimatorParams::Ideal));
    assert!(rms_i < 1e-15);
}

/// Sum of the squared impulse response from the angle to the estimate.
fn noise_gain(p: &RateEstimatorParams) -> f64 {
    let mut e = estimator(p.clone());
    e.preset(0.0, 0.0);
    let eps = 1e-6;
    (0..20_000)
        .map(|k| {
            let v = e.update(if k == 0 { eps } else { 0.0 }, 0.0) / eps;
            v * v
        })
        .sum()
}

#[test]
fn tracking_noise_is_the_quantization_floor() {
    // Continuous closed form of sum h^2 for the integrator output, wn^3 Ts
    // / (4 zeta), approached by the discrete loop as x = wn Ts -> 0 (the
    // excess is about 0.76 x).
    for bw in [5.0, 10.0] {
        let wn = TWO_PI * bw;
        let ratio = noise_gain(&tracking(bw)) / (wn.powi(3) * TS / (4.0 * ZETA));
        assert!(ratio > 1.0 && ratio < 1.0 + wn * TS, "bw {bw}: {ratio}");
    }
    // Quantization as white noise of variance LSB^2 / 12 through the
    // estimator: rms^2 = LSB^2 / 12 * sum h^2, plus the (uncorrelated) lag
    // error measured without quantization. The white model is a model: the
    // angle is slow at the turning points, so 15 % is allowed (measured:
    // 0.177 vs 0.191, 0.693 vs 0.695, 0.400 vs 0.397 deg/s).
    let lsb = 360.0 / 65536.0;
    for p in [
        tracking(50.0),
        tracking(100.0),
        tracking_with(50.0, TrackingOutput::LoopFilter),
    ] {
        let (lag, _) = turbulence_errors(0, Some(p.clone()));
        let predicted = (lag * lag + lsb * lsb / 12.0 * noise_gain(&p)).sqrt();
        let (rms, _) = turbulence_errors(16, Some(p.clone()));
        assert!(
            (rms / predicted - 1.0).abs() < 0.15,
            "{p:?}: {rms} vs {predicted}"
        );
    }
}

#[test]
fn rate_estimator_params_from_toml() {
    let p: RateEstimatorParams =
        toml::from_str("kind = \"tracking_loop\"\nbandwidth_hz = 40.0").unwrap();
    assert_eq!(p, tracking(40.0));
    let p: RateEstimatorParams =
        toml::from_str("kind = \"tracking_loop\"\noutput = \"loop_filter\"").unwrap();
    assert_eq!(p, tracking_with(50.0, TrackingOutput::LoopFilter));
    let p: RateEstimatorParams = toml::from_str("kind = \"filtered_difference\"").unwrap();
    assert_eq!(
        p,
        RateEstimatorParams::FilteredDifference { cutoff_hz: 50.0 }
    );
    let p: RateEstimatorParams = toml::from_str("kind = \"ideal\"").unwrap();
    assert_eq!(p, RateEstimatorParams::Ideal);
    assert!(
        toml::from_str::<RateEstimatorParams>("kind = \"tracking_loop\"\nbandwidth = 4.0").is_err()
    );
    let back: RateEstimatorParams =
        toml::from_str(&toml::to_string(&tracking(33.0)).unwrap()).unwrap();
    assert_eq!(back, tracking(33.0));
}
