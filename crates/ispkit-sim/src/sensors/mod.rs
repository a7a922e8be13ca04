//! Sensors of the simulated platform: the rate gyro on the inner azimuth
//! gimbal (IAG) giving `w1`, a resolver on every gimbal, and the estimator that
//! turns the resolver angle of the IAG into the relative rate `w2_hat` the way
//! a real system does (never the true `w2`).
//!
//! # Timing
//!
//! The simulator integrates the plant in `substeps` steps of `h = Ts /
//! substeps` per control period `Ts` and samples the sensors at the start of
//! each period, before the control update:
//!
//! - [`Gyro::advance`] once per substep with the true inertial rate at the
//!   substep's start (the gyro's own dynamics run at the integration rate);
//! - [`Gyro::read`], [`Resolver::read`] and [`RateEstimator::update`] once per
//!   period, at its start.
//!
//! # Units
//!
//! The true quantities come in SI (rad, rad/s), the readings go out in the
//! paper's units (deg, deg/s); the settings are in deg, deg/s and Hz. The
//! conversion is `x / RAD_PER_DEG`, a division, not `rad_to_deg` (a
//! multiplication by `180 / pi`): CB-1 writes `w1m = w1 / D2R` with `D2R = pi /
//! 180`, and `x * (180 / pi)` can differ from it by an ulp. With the ideal
//! settings (the defaults) every reading is bit-exactly the CB-1 conversion of
//! the true value.
//!
//! # Why the relative rate must be estimated
//!
//! At 16 bits the resolver's step is `360 / 2^16 = 0.0055 deg`; over one
//! period of 1 ms a single count is `5.5 deg/s`, more than the whole 1/6 Hz,
//! `pi deg/s` turbulence rate. A backward difference of the angle is a train
//! of 0 and ±5.5 deg/s pulses, 2.5 deg/s rms error on that turbulence. The
//! velocity output of a resolver-to-digital converter's type-II tracking loop
//! ([`RateEstimatorParams::TrackingLoop`]) averages the counts over its
//! bandwidth; its quantization noise grows as `bandwidth^1.5`, so the
//! bandwidth is a design choice: on the same signal, at 16 bits and 1 ms,
//! 0.046 deg/s rms at 20 Hz, 0.18 deg/s at 50 Hz (integrator output; see the
//! tests). A loop running on the quantized angle at the control rate cannot
//! do much better: the floor is `LSB / sqrt 12 * sqrt(wn^3 Ts / (4 zeta))`.
//!
//! # Random numbers
//!
//! Each `read` draws exactly what its settings need, in a fixed order, from the
//! generator it is given (nothing when the sensor is ideal), whether or not the
//! true value is finite; a seeded generator gives the same readings on any
//! machine. A non-finite true value, or a reading that would not be finite,
//! repeats the last reading (0 after a reset).

use ispkit_core::math::RAD_PER_DEG;

pub(crate) use crate::angle::wrap_deg;
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

use ispkit_core::Range;

use crate::error::{SimError, check};

const TWO_PI: f64 = 2.0 * std::f64::consts::PI;

/// rad (rad/s) to deg (deg/s) exactly as CB-1 converts: `x / (pi / 180)`.
#[inline]
fn deg_from_rad(x: f64) -> f64 {
    x / RAD_PER_DEG
}

/// `prefix.field`, or `field` when the prefix is empty.
fn join(prefix: &str, field: &str) -> String {
    if prefix.is_empty() {
        field.to_owned()
    } else {
        format!("{prefix}.{field}")
    }
}

/// A standard normal draw.
#[inline]
fn normal<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    <StandardNormal as Distribution<f64>>::sample(&StandardNormal, rng)
}

/// Accepted gyro `bandwidth_hz` (absent: no filter).
pub const GYRO_BANDWIDTH_HZ_RANGE: Range = Range::POSITIVE;
/// Accepted gyro `noise_density`, `bias_walk` and `quantization`.
pub const GYRO_NOISE_RANGE: Range = Range::NON_NEGATIVE;
/// Accepted gyro `bias`, deg/s.
pub const GYRO_BIAS_RANGE: Range = Range::FINITE;
/// Accepted resolver `bits`.
pub const RESOLVER_BITS_RULE: &str = "0 (not quantized) or 8 to 32";
/// Accepted resolver `noise_deg`.
pub const RESOLVER_NOISE_DEG_RANGE: Range = Range::NON_NEGATIVE;
/// Accepted resolver `offset_deg`.
pub const RESOLVER_OFFSET_DEG_RANGE: Range = Range::closed(-180.0, 180.0);
/// Accepted tracking-loop rate `bandwidth_hz` (the loop must also be stable
/// at the control period).
pub const RATE_BANDWIDTH_HZ_RANGE: Range = Range::POSITIVE;
/// Accepted tracking-loop rate `damping`.
pub const RATE_DAMPING_RANGE: Range = Range::closed(0.1, 5.0);
/// Accepted filtered-difference `cutoff_hz`.
pub const RATE_CUTOFF_HZ_RULE: &str = "(0, 0.5/ts]: above 0, at most the Nyquist frequency";
/// Accepted `part_class` and `source`.
pub const DOCUMENTATION_RULE: &str = "1 to 1000 characters, not blank, one line";

fn validate_timing(prefix: &str, ts: f64, substeps: u32) -> Result<f64, SimError> {
    let ts = check(&join(prefix, "ts"), ts, crate::timing::TS_RANGE)?;
    check(
        &join(prefix, "substeps"),
        f64::from(substeps),
        crate::timing::SUBSTEPS_RANGE,
    )?;
    Ok(ts)
}

// ---------------------------------------------------------------------------
// Gyro
// ---------------------------------------------------------------------------

/// Longest accepted `part_class` or `source`, characters.
pub const MAX_DOCUMENTATION_CHARS: usize = 1000;

/// A sensor's `part_class` and `source`, each as [`documentation`]; errors
/// name `prefix.part_class` or `prefix.source`.
fn check_part_documentation(
    prefix: &str,
    part_class: Option<&str>,
    source: Option<&str>,
) -> Result<(), SimError> {
    documentation(&join(prefix, "part_class"), part_class)?;
    documentation(&join(prefix, "source"), source)
}

/// Checks a documentation string (`part_class`, `source`): absent, or 1 to
/// [`MAX_DOCUMENTATION_CHARS`] characters that are not all white space, with
/// no control characters (it is shown on one line in tables and reports).
fn documentation(key: &str, text: Option<&str>) -> Result<(), SimError> {
    let Some(text) = text else {
        return Ok(());
    };
    if text.trim().is_empty() {
        return Err(SimError::invalid(
            key,
            "must not be empty when present (leave the key out when not stated)",
        ));
    }
    let n = text.chars().count();
    if n > MAX_DOCUMENTATION_CHARS {
        return Err(SimError::invalid(
            key,
            format!("{n} characters: at most {MAX_DOCUMENTATION_CHARS} are accepted"),
        ));
    }
    if let Some(c) = text.chars().find(|c| c.is_control()) {
        return Err(SimError::invalid(
            key,
            format!("holds the control character {c:?}: one line of text is accepted"),
        ));
    }
    Ok(())
}

mod gyro;
mod rate_estimator;
mod resolver;

pub use gyro::{Gyro, GyroConfig, GyroParams};
pub use rate_estimator::{RateEstimator, RateEstimatorConfig, RateEstimatorParams, TrackingOutput};
pub use resolver::{Resolver, ResolverConfig, ResolverParams};

/// Generators, builders and estimates the tests of every sensor share.
#[cfg(test)]
pub(crate) mod fixtures {
    use super::*;
    use ispkit_core::math::NormalEquations2;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use std::f64::consts::PI;

    pub(crate) const TS: f64 = 1e-3;
    /// CB-1's conversion constant, written as CB-1 writes it.
    pub(crate) const D2R: f64 = PI / 180.0;

    pub(crate) fn rng(seed: u64) -> ChaCha8Rng {
        ChaCha8Rng::seed_from_u64(seed)
    }

    pub(crate) fn gyro(p: GyroParams) -> Gyro {
        Gyro::new(p.try_build("platform.gyro", TS, 10).unwrap())
    }

    pub(crate) fn estimator(p: RateEstimatorParams) -> RateEstimator {
        RateEstimator::new(p.try_build("platform.rate_estimator", TS).unwrap())
    }

    pub(crate) fn mean_std(x: &[f64]) -> (f64, f64) {
        let n = x.len() as f64;
        let m = x.iter().sum::<f64>() / n;
        let v = x.iter().map(|a| (a - m) * (a - m)).sum::<f64>() / (n - 1.0);
        (m, v.sqrt())
    }

    /// Amplitude of the component of `y` at `f` (Hz), sample `i` at time
    /// `(k0 + i) TS`: least-squares fit of `a sin + b cos`.
    pub(crate) fn amplitude(y: &[f64], f: f64, k0: usize) -> f64 {
        let mut fit = NormalEquations2::new();
        for (i, v) in y.iter().enumerate() {
            let ph = TWO_PI * f * (k0 + i) as f64 * TS;
            let (s, c) = ph.sin_cos();
            fit.add(s, c, *v);
        }
        sine_amplitude(&fit)
    }

    /// The amplitude `hypot(a, b)` of the least-squares sinusoid
    /// `y = a sin + b cos` whose normal equations `fit` holds (the sine the
    /// first regressor, the cosine the second).
    pub(crate) fn sine_amplitude(fit: &NormalEquations2) -> f64 {
        let (a, b) = fit.solve();
        a.hypot(b)
    }

    pub(crate) const ZETA: f64 = std::f64::consts::FRAC_1_SQRT_2;

    pub(crate) fn tracking_with(bw: f64, output: TrackingOutput) -> RateEstimatorParams {
        RateEstimatorParams::TrackingLoop {
            bandwidth_hz: bw,
            damping: ZETA,
            output,
        }
    }

    pub(crate) fn tracking(bw: f64) -> RateEstimatorParams {
        tracking_with(bw, TrackingOutput::Integrator)
    }
}

#[cfg(test)]
mod tests {
    use super::fixtures::*;
    use super::*;
    use crate::converter::ConverterParams;
    use proptest::prelude::*;
    use std::f64::consts::PI;

    // ---- conversions and ideal paths ------------------------------------

    #[test]
    fn deg_conversion_is_cb1_division() {
        assert_eq!(RAD_PER_DEG.to_bits(), D2R.to_bits());
        // The two ways to convert do differ somewhere: that is why the
        // division is used.
        let differ = (1..10_000)
            .map(|i| i as f64 * 1.0e-4)
            .filter(|w| (w / D2R).to_bits() != (w * (180.0 / PI)).to_bits())
            .count();
        assert!(differ > 0, "multiplication and division agree everywhere?");
    }

    #[test]
    fn ideal_gyro_is_bit_exact_cb1_and_draws_nothing() {
        let mut g = gyro(GyroParams::default());
        assert!(g.config().is_ideal());
        let mut r = rng(1);
        for w in [
            0.0,
            -0.0,
            1e-9,
            -0.0548,
            0.0548,
            3.0,
            -1.0e3,
            f64::MIN_POSITIVE,
        ] {
            g.advance(w);
            assert_eq!(g.read(w, &mut r).to_bits(), (w / D2R).to_bits(), "w = {w}");
        }
        // No random number was consumed.
        let mut fresh = rng(1);
        assert_eq!(r.next_u64(), fresh.next_u64());
    }

    #[test]
    fn ideal_resolver_is_bit_exact_in_one_turn() {
        let cfg = ResolverParams::default()
            .try_build("platform.resolver")
            .unwrap();
        let mut s = Resolver::new(cfg);
        let mut r = rng(2);
        for a in [0.0, -0.0, 1e-12, 0.07, -0.07, 1.0, -3.0, PI, -PI + 1e-15] {
            assert_eq!(s.read(a, &mut r).to_bits(), (a / D2R).to_bits(), "a = {a}");
        }
        // Outside one turn the reading is wrapped: 190 deg reads -170 deg.
        let y = s.read(190.0 * D2R, &mut r);
        assert!((y + 170.0).abs() < 1e-12, "{y}");
        assert_eq!(s.read(-PI, &mut r).to_bits(), 180.0f64.to_bits());
    }

    #[test]
    fn ideal_estimator_returns_the_true_rate_exactly() {
        let mut e = estimator(RateEstimatorParams::Ideal);
        for w in [0.0, -0.0, 1.234_567_890_123, -3.0, 1e-300] {
            assert_eq!(e.update(99.0, w).to_bits(), w.to_bits());
        }
        assert_eq!(e.update(0.0, f64::NAN).to_bits(), 1e-300f64.to_bits());
        assert!((e.config().gain(3.0) - 1.0).abs() < 1e-15);
    }

    // ---- documentation fields ---------------------------------------------

    #[test]
    fn documentation_fields_are_validated_and_named() {
        let long = "x".repeat(MAX_DOCUMENTATION_CHARS + 1);
        let longest = "é".repeat(MAX_DOCUMENTATION_CHARS);
        for (text, ok) in [
            ("", false),
            ("   ", false),
            ("two\nlines", false),
            ("tab\there", false),
            (long.as_str(), false),
            (longest.as_str(), true),
            (
                "64X multi-speed resolver on a 16-bit tracking converter",
                true,
            ),
        ] {
            for field in ["part_class", "source"] {
                let mut g = GyroParams::default();
                let mut r = ResolverParams::default();
                let slot = |p: &mut Option<String>| *p = Some(text.to_owned());
                if field == "part_class" {
                    slot(&mut g.part_class);
                    slot(&mut r.part_class);
                } else {
                    slot(&mut g.source);
                    slot(&mut r.source);
                }
                let results = [
                    g.try_build("sensors.gyro", TS, 10).map(|_| ()),
                    r.try_build("sensors.iag_resolver").map(|_| ()),
                    r.try_build_at("sensors.iag_resolver", 1e-4).map(|_| ()),
                ];
                for (res, key) in results.into_iter().zip([
                    "sensors.gyro",
                    "sensors.iag_resolver",
                    "sensors.iag_resolver",
                ]) {
                    match res {
                        Ok(()) => assert!(ok, "{field} = {text:?} accepted"),
                        Err(e) => {
                            assert!(!ok, "{field} = {text:?}: {e}");
                            assert!(
                                e.to_string().starts_with(&format!("`{key}.{field}`")),
                                "{e}"
                            );
                        }
                    }
                }
            }
        }
        // The resolver's fields are checked with a converter too, first.
        let r = ResolverParams {
            converter: Some(ConverterParams::default()),
            source: Some(String::new()),
            ..ResolverParams::default()
        };
        let e = r.try_build_at("sensors.oag_resolver", 1e-4).unwrap_err();
        assert!(e.to_string().starts_with("`sensors.oag_resolver.source`"));
    }

    #[test]
    fn documentation_fields_are_optional_in_toml_and_change_no_setting() {
        // Absent: not written out.
        let text = toml::to_string(&ResolverParams::default()).unwrap();
        assert!(
            !text.contains("part_class") && !text.contains("source"),
            "{text}"
        );
        let text = toml::to_string(&GyroParams::default()).unwrap();
        assert!(
            !text.contains("part_class") && !text.contains("source"),
            "{text}"
        );
        // Present: read and written back.
        let p: ResolverParams = toml::from_str(
            "bits = 32\npart_class = \"absolute optical ring encoder\"\nsource = \"data sheet\"",
        )
        .unwrap();
        assert_eq!(
            p.part_class.as_deref(),
            Some("absolute optical ring encoder")
        );
        assert_eq!(p.source.as_deref(), Some("data sheet"));
        assert_eq!(
            toml::from_str::<ResolverParams>(&toml::to_string(&p).unwrap()).unwrap(),
            p
        );
        // The built settings are those of the same figures without them.
        let bare = ResolverParams {
            part_class: None,
            source: None,
            ..p.clone()
        };
        assert_eq!(p.try_build("r").unwrap(), bare.try_build("r").unwrap());
        let g: GyroParams = toml::from_str(
            "bandwidth_hz = 150.0\nnoise_density = 0.0002\npart_class = \"DTG\"\nsource = \"usual values\"",
        )
        .unwrap();
        let g_bare = GyroParams {
            part_class: None,
            source: None,
            ..g.clone()
        };
        assert_eq!(
            g.try_build("g", TS, 10).unwrap(),
            g_bare.try_build("g", TS, 10).unwrap()
        );
    }

    #[test]
    fn wrap_deg_into_half_open_turn() {
        for (x, w) in [
            (0.0, 0.0),
            (180.0, 180.0),
            (-180.0, 180.0),
            (181.0, -179.0),
            (-181.0, 179.0),
            (540.0, 180.0),
            (720.5, 0.5),
            (-1e-300, -1e-300),
        ] {
            assert!(
                (wrap_deg(x) - w).abs() < 1e-12,
                "{x} -> {} not {w}",
                wrap_deg(x)
            );
        }
        let big = wrap_deg(1e300);
        assert!(big > -180.0 && big <= 180.0);
    }

    proptest! {
        #[test]
        fn outputs_stay_finite(
            inputs in proptest::collection::vec((any::<f64>(), any::<f64>()), 1..60),
            seed in any::<u64>(),
        ) {
            let mut r = rng(seed);
            let mut g = gyro(GyroParams {
                bandwidth_hz: Some(100.0),
                noise_density: 0.004,
                bias: 0.1,
                bias_walk: 0.01,
                quantization: 1e-3,
                ..GyroParams::default()
            });
            let mut gi = gyro(GyroParams::default());
            let mut s = Resolver::new(ResolverParams { bits: 12, noise_deg: 0.01, offset_deg: 1.0, ..ResolverParams::default() }.try_build("r").unwrap());
            let mut si = Resolver::new(ResolverConfig::IDEAL);
            let mut es = [
                estimator(RateEstimatorParams::Ideal),
                estimator(tracking(50.0)),
                estimator(tracking(150.0)),
                estimator(tracking_with(300.0, TrackingOutput::LoopFilter)),
                estimator(RateEstimatorParams::FilteredDifference { cutoff_hz: 50.0 }),
            ];
            for (a, b) in inputs {
                g.advance(a);
                prop_assert!(g.read(b, &mut r).is_finite());
                gi.advance(a);
                prop_assert!(gi.read(a, &mut r).is_finite());
                let y = s.read(a, &mut r);
                prop_assert!(y.is_finite() && y > -180.0 && y <= 180.0);
                prop_assert!(si.read(b, &mut r).is_finite());
                for e in es.iter_mut() {
                    prop_assert!(e.update(a, b).is_finite());
                    prop_assert!(e.update(y, b).is_finite());
                }
                es[1].preset(a, b);
                prop_assert!(es[1].update(a, b).is_finite());
            }
        }
    }
}
