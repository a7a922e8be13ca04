//! The rate gyro on the payload: noise density, bias walk, bandwidth and
//! quantization, read at the control period.

use rand::Rng;
use serde::{Deserialize, Serialize};

use super::{TWO_PI, check_part_documentation, deg_from_rad, join, normal, validate_timing};
use crate::error::{SimError, check};

/// Settings of the rate gyro on the IAG, which measures its inertial rate `w1`.
///
/// Reading at the start of control period `k` (deg/s):
///
/// ```text
/// y(k) = Q( w_f(k) / RAD_PER_DEG + b(k) + sigma n(k) ),   sigma = noise_density sqrt(1 / (2 Ts))
/// b(k+1) = b(k) + bias_walk sqrt(Ts) m(k)
/// ```
///
/// with `n`, `m` independent standard normal draws, `Q` rounding to the
/// nearest multiple of `quantization` (ties away from zero), and `w_f` the
/// true rate (rad/s) through the first-order low-pass of `bandwidth_hz`,
/// advanced exactly over every integration substep for the rate held at the
/// substep's start:
/// `w_f += (1 - exp(-2 pi f h)) (w - w_f)`. Without a bandwidth `w_f` is the
/// true rate at the sampling instant.
///
/// The white noise is specified by its one-sided density `N` over the Nyquist
/// band of the control rate: a sampled white noise of density `N` has variance
/// `N^2 fs / 2 = N^2 / (2 Ts)`. A MEMS gyro of 0.004 deg/s/sqrt(Hz) gives
/// 0.089 deg/s rms at 1 kHz. (An angle random walk in deg/sqrt(h) is `60 N`.)
///
/// The default is the ideal gyro (no dynamics, no noise, bias or
/// quantization), the CB-1 sensor; scenarios choose a real one.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields, default)]
pub struct GyroParams {
    /// Bandwidth of the gyro's first-order response, Hz; `None` (key absent):
    /// no dynamics. Tens to hundreds of Hz for a dynamically tuned gyro.
    pub bandwidth_hz: Option<f64>,
    /// White-noise density, deg/s/sqrt(Hz), 0 or more.
    pub noise_density: f64,
    /// Constant bias, deg/s (the environment draw may replace it per run,
    /// [`Gyro::set_bias`]).
    pub bias: f64,
    /// Bias drift as a random walk, deg/s/sqrt(s), 0 or more: per control
    /// period the bias changes by a normal draw of variance `bias_walk^2 Ts`.
    pub bias_walk: f64,
    /// Output resolution, deg/s per LSB; 0 = not quantized.
    pub quantization: f64,
    /// The part class the figures describe, e.g. `"flexible (dynamically
    /// tuned) rate gyro"`; documentation only (the simulation does not read
    /// it). Absent: not stated. When present: 1 to 1000 characters, no
    /// control characters.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub part_class: Option<String>,
    /// Where the figures come from (a data sheet and its table, the class's
    /// usual values, a physical argument); documentation only, as
    /// `part_class`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub source: Option<String>,
}

impl Default for GyroParams {
    /// The ideal gyro.
    fn default() -> Self {
        GyroParams {
            bandwidth_hz: None,
            noise_density: 0.0,
            bias: 0.0,
            bias_walk: 0.0,
            quantization: 0.0,
            part_class: None,
            source: None,
        }
    }
}

impl GyroParams {
    /// Validates the settings for control period `ts` (s) and `substeps`
    /// integration steps per period (1 to 1000); errors name `prefix.field`.
    pub fn try_build(&self, prefix: &str, ts: f64, substeps: u32) -> Result<GyroConfig, SimError> {
        let ts = validate_timing(prefix, ts, substeps)?;
        check_part_documentation(prefix, self.part_class.as_deref(), self.source.as_deref())?;
        let h = ts / f64::from(substeps);
        let filter = match self.bandwidth_hz {
            None => None,
            Some(f) => {
                let f = check(
                    &join(prefix, "bandwidth_hz"),
                    f,
                    super::GYRO_BANDWIDTH_HZ_RANGE,
                )?;
                // Exact step response of 1 / (s / (2 pi f) + 1) over h.
                let c = -(-TWO_PI * f * h).exp_m1();
                if c.is_nan() || c <= 0.0 || c > 1.0 {
                    return Err(SimError::invalid(
                        join(prefix, "bandwidth_hz"),
                        format!("{f} Hz gives no filter step at substep {h} s"),
                    ));
                }
                Some(c)
            }
        };
        let density = check(
            &join(prefix, "noise_density"),
            self.noise_density,
            super::GYRO_NOISE_RANGE,
        )?;
        let bias = check(&join(prefix, "bias"), self.bias, super::GYRO_BIAS_RANGE)?;
        let walk = check(
            &join(prefix, "bias_walk"),
            self.bias_walk,
            super::GYRO_NOISE_RANGE,
        )?;
        let quantization = check(
            &join(prefix, "quantization"),
            self.quantization,
            super::GYRO_NOISE_RANGE,
        )?;
        let noise_std = density * (0.5 / ts).sqrt();
        let walk_std = walk * ts.sqrt();
        Ok(GyroConfig {
            ts,
            h,
            filter,
            noise_std,
            bias,
            walk_std,
            quantization,
            rate_only: filter.is_none()
                && noise_std == 0.0
                && walk_std == 0.0
                && quantization == 0.0,
        })
    }
}

/// Validated gyro settings; shared by any number of [`Gyro`]s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GyroConfig {
    ts: f64,
    h: f64,
    filter: Option<f64>,
    noise_std: f64,
    bias: f64,
    walk_std: f64,
    quantization: f64,
    /// No filter, noise, bias walk or quantization: a reading is the rate
    /// converted, plus the bias (the common case, read without the checks).
    rate_only: bool,
}

impl GyroConfig {
    /// The ideal gyro at control period `ts` (s) with `substeps` substeps
    /// (not validated: a non-positive `ts` only makes `ts()` meaningless).
    pub fn ideal(ts: f64, substeps: u32) -> Self {
        GyroConfig {
            ts,
            h: ts / f64::from(substeps.max(1)),
            filter: None,
            noise_std: 0.0,
            bias: 0.0,
            walk_std: 0.0,
            quantization: 0.0,
            rate_only: true,
        }
    }

    /// Control period, s.
    pub fn ts(&self) -> f64 {
        self.ts
    }

    /// Integration substep, s.
    pub fn h(&self) -> f64 {
        self.h
    }

    /// Low-pass step `1 - exp(-2 pi f h)` per substep, `None` without dynamics.
    pub fn filter_coefficient(&self) -> Option<f64> {
        self.filter
    }

    /// Standard deviation of the white noise per reading, deg/s.
    pub fn noise_std(&self) -> f64 {
        self.noise_std
    }

    /// Configured constant bias, deg/s.
    pub fn bias(&self) -> f64 {
        self.bias
    }

    /// Standard deviation of the bias change per period, deg/s.
    pub fn walk_std(&self) -> f64 {
        self.walk_std
    }

    /// Output LSB, deg/s (0 = not quantized).
    pub fn quantization(&self) -> f64 {
        self.quantization
    }

    /// True when every reading is exactly the CB-1 conversion of the true rate.
    pub fn is_ideal(&self) -> bool {
        self.filter.is_none()
            && self.noise_std == 0.0
            && self.bias == 0.0
            && self.walk_std == 0.0
            && self.quantization == 0.0
    }
}

/// A rate gyro: settings and state (low-pass output, current bias, last reading).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gyro {
    config: GyroConfig,
    /// Low-pass output, rad/s.
    filtered: f64,
    /// Bias now, deg/s.
    bias: f64,
    /// Bias at the start of the run, deg/s.
    initial_bias: f64,
    /// Last reading, deg/s.
    last: f64,
}

impl Gyro {
    /// A gyro at rest (filter output 0, bias as configured).
    pub fn new(config: GyroConfig) -> Self {
        Gyro {
            config,
            filtered: 0.0,
            bias: config.bias,
            initial_bias: config.bias,
            last: 0.0,
        }
    }

    /// Advances the gyro's dynamics over one integration substep, for the
    /// true inertial rate `w_rad_s` (rad/s) at the substep's start, held over
    /// it. Without a bandwidth this does nothing. A non-finite rate, or one
    /// that would make the filter non-finite, leaves the filter unchanged.
    #[inline]
    pub fn advance(&mut self, w_rad_s: f64) {
        if let Some(c) = self.config.filter {
            let y = self.filtered + c * (w_rad_s - self.filtered);
            if y.is_finite() {
                self.filtered = y;
            }
        }
    }

    /// The reading at the start of a control period, deg/s, given the true
    /// inertial rate now, `w_rad_s_now` (rad/s; used only without a
    /// bandwidth, otherwise the filter's state is the gyro's rate). Draws the
    /// noise (if any), then the bias step (if any), and advances the bias
    /// after using it. The ideal gyro returns `w_rad_s_now / RAD_PER_DEG`.
    #[inline(always)]
    pub fn read<R: Rng + ?Sized>(&mut self, w_rad_s_now: f64, rng: &mut R) -> f64 {
        let c = &self.config;
        if c.rate_only && self.bias == 0.0 {
            // The general path below with every term absent.
            if w_rad_s_now.is_finite() {
                let y = deg_from_rad(w_rad_s_now);
                if y.is_finite() {
                    self.last = y;
                }
            }
            return self.last;
        }
        let noise = if c.noise_std > 0.0 {
            c.noise_std * normal(rng)
        } else {
            0.0
        };
        let bias = self.bias;
        if c.walk_std > 0.0 {
            let b = bias + c.walk_std * normal(rng);
            if b.is_finite() {
                self.bias = b;
            }
        }
        let w = match c.filter {
            None => w_rad_s_now,
            Some(_) => self.filtered,
        };
        if !w.is_finite() {
            return self.last;
        }
        // Terms are added only when present, so the ideal path is exact (even
        // for -0.0).
        let mut y = deg_from_rad(w);
        if bias != 0.0 {
            y += bias;
        }
        if c.noise_std > 0.0 {
            y += noise;
        }
        if c.quantization > 0.0 {
            y = (y / c.quantization).round() * c.quantization;
        }
        if y.is_finite() {
            self.last = y;
        }
        self.last
    }

    /// Sets the run's bias, deg/s (the environment draw); [`Gyro::reset`]
    /// returns to it. A non-finite value is ignored.
    pub fn set_bias(&mut self, bias_deg_s: f64) {
        if bias_deg_s.is_finite() {
            self.bias = bias_deg_s;
            self.initial_bias = bias_deg_s;
        }
    }

    /// Starts the filter in steady state at the true rate `w_rad_s` (rad/s);
    /// a non-finite value is ignored.
    pub fn preset(&mut self, w_rad_s: f64) {
        if w_rad_s.is_finite() {
            self.filtered = w_rad_s;
        }
    }

    /// Back to the start of the run: filter at 0, bias at the run's bias,
    /// last reading 0.
    pub fn reset(&mut self) {
        self.filtered = 0.0;
        self.bias = self.initial_bias;
        self.last = 0.0;
    }

    /// The bias now, deg/s.
    pub fn bias(&self) -> f64 {
        self.bias
    }

    /// The low-pass output, rad/s (0 without a bandwidth).
    pub fn filtered_rad_s(&self) -> f64 {
        self.filtered
    }

    /// The last reading, deg/s.
    pub fn last(&self) -> f64 {
        self.last
    }

    /// The settings.
    pub fn config(&self) -> &GyroConfig {
        &self.config
    }
}

// ---------------------------------------------------------------------------
// Resolver
// ---------------------------------------------------------------------------

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sensors::fixtures::*;

    // ---- gyro -------------------------------------------------------------

    #[test]
    fn gyro_noise_std_is_density_over_the_nyquist_band() {
        let p = GyroParams {
            noise_density: 0.004,
            ..GyroParams::default()
        };
        let mut g = gyro(p);
        let expected = 0.004 * (1.0 / (2.0 * TS)).sqrt();
        assert!((expected - 0.0894427).abs() < 1e-6); // DESIGN: about 0.09 deg/s at 1 kHz
        assert!((g.config().noise_std() - expected).abs() < 1e-15);
        let mut r = rng(3);
        let n = 200_000;
        let w = 0.01; // rad/s
        let x: Vec<f64> = (0..n).map(|_| g.read(w, &mut r) - w / D2R).collect();
        let (m, s) = mean_std(&x);
        // Sample std of n normals: relative sd 1/sqrt(2n) = 0.16 %; 5 sigma.
        let tol = 5.0 / (2.0 * n as f64).sqrt();
        assert!((s / expected - 1.0).abs() < tol, "std {s} vs {expected}");
        // Mean: sd expected / sqrt(n); 5 sigma.
        assert!(m.abs() < 5.0 * expected / (n as f64).sqrt(), "mean {m}");
    }

    #[test]
    fn gyro_quantizes_to_the_lsb_grid() {
        let q = 0.01;
        let p = GyroParams {
            quantization: q,
            bias: 0.0123,
            ..GyroParams::default()
        };
        let mut g = gyro(p);
        let mut r = rng(4);
        let mut levels = std::collections::BTreeSet::new();
        for i in 0..2000 {
            let w = (i as f64 - 1000.0) * 1.7e-5; // rad/s, a fine sweep
            let y = g.read(w, &mut r);
            let k = y / q;
            assert!((k - k.round()).abs() < 1e-9, "{y} is not on the grid");
            let exact = w / D2R + 0.0123;
            assert!((y - exact).abs() <= q / 2.0 + 1e-12, "{y} vs {exact}");
            levels.insert(k.round() as i64);
        }
        // The sweep covers -0.9744..0.9742 deg/s + bias: every LSB in between.
        let (lo, hi) = (*levels.first().unwrap(), *levels.last().unwrap());
        assert_eq!(levels.len() as i64, hi - lo + 1);
        assert_eq!((lo, hi), (-96, 99));
    }

    #[test]
    fn gyro_bias_walk_variance_grows_linearly() {
        let walk = 0.01; // deg/s/sqrt(s)
        let p = GyroParams {
            bias_walk: walk,
            bias: 0.5,
            ..GyroParams::default()
        };
        let cfg = p.try_build("g", TS, 10).unwrap();
        assert!((cfg.walk_std() - walk * TS.sqrt()).abs() < 1e-18);
        let (reps, steps) = (4000, 50);
        let mut end = Vec::with_capacity(reps);
        for seed in 0..reps as u64 {
            let mut g = Gyro::new(cfg);
            let mut r = rng(1000 + seed);
            // The first reading uses the initial bias.
            assert!((g.read(0.0, &mut r) - 0.5).abs() < 1e-15);
            for _ in 1..steps {
                g.read(0.0, &mut r);
            }
            end.push(g.bias() - 0.5);
        }
        let (m, s) = mean_std(&end);
        let expected = walk * walk * steps as f64 * TS;
        // Sample variance of `reps` normals: relative sd sqrt(2 / reps) = 2.2 %; 5 sigma.
        let tol = 5.0 * (2.0 / reps as f64).sqrt();
        assert!(
            (s * s / expected - 1.0).abs() < tol,
            "{} vs {expected}",
            s * s
        );
        assert!(
            m.abs() < 5.0 * expected.sqrt() / (reps as f64).sqrt(),
            "mean {m}"
        );
    }

    #[test]
    fn gyro_bandwidth_step_response_is_exact_at_substeps() {
        let f = 200.0;
        let p = GyroParams {
            bandwidth_hz: Some(f),
            ..GyroParams::default()
        };
        let mut g = gyro(p);
        let h = TS / 10.0;
        let mut r = rng(5);
        let mut m = 0;
        for _period in 0..20 {
            // Sampled at the period start: the filter output there.
            let y = g.read(1.0, &mut r);
            let expected = -(-TWO_PI * f * m as f64 * h).exp_m1();
            assert!((y * D2R - expected).abs() < 1e-12, "t = {}", m as f64 * h);
            for _ in 0..10 {
                g.advance(1.0);
                m += 1;
                let expected = 1.0 - (-TWO_PI * f * m as f64 * h).exp();
                assert!((g.filtered_rad_s() - expected).abs() < 1e-12, "m = {m}");
            }
        }
        // A NaN holds the filter; preset gives the steady state; reset rests.
        let before = g.filtered_rad_s();
        g.advance(f64::NAN);
        assert_eq!(g.filtered_rad_s().to_bits(), before.to_bits());
        g.preset(0.3);
        g.advance(0.3);
        assert!((g.filtered_rad_s() - 0.3).abs() < 1e-15);
        g.reset();
        assert_eq!(g.filtered_rad_s().to_bits(), 0.0f64.to_bits());
    }

    #[test]
    fn gyro_set_bias_and_reset() {
        let p = GyroParams {
            bias: 0.2,
            bias_walk: 1.0,
            ..GyroParams::default()
        };
        let mut g = gyro(p);
        let mut r = rng(6);
        assert!((g.read(0.0, &mut r) - 0.2).abs() < 1e-15);
        g.set_bias(-0.05);
        assert!((g.read(0.0, &mut r) + 0.05).abs() < 1e-15);
        g.read(0.0, &mut r);
        assert!((g.bias() + 0.05).abs() > 1e-6); // it walked
        g.reset();
        assert!((g.bias() + 0.05).abs() < 1e-15);
        g.set_bias(f64::NAN);
        assert!((g.bias() + 0.05).abs() < 1e-15);
    }

    #[test]
    fn gyro_readings_are_deterministic() {
        let p = GyroParams {
            bandwidth_hz: Some(150.0),
            noise_density: 0.004,
            bias: 0.01,
            bias_walk: 0.001,
            quantization: 0.001,
            ..GyroParams::default()
        };
        let run = |seed| {
            let mut g = gyro(p.clone());
            let mut r = rng(seed);
            (0..1000)
                .map(|k| {
                    let w = 0.05 * (k as f64 * 0.01).sin();
                    for _ in 0..10 {
                        g.advance(w);
                    }
                    g.read(w, &mut r).to_bits()
                })
                .collect::<Vec<_>>()
        };
        assert_eq!(run(7), run(7));
        assert_ne!(run(7), run(8));
    }

    #[test]
    fn gyro_validation_names_the_key() {
        let bad = |p: GyroParams, key: &str| {
            let e = p.try_build("platform.gyro", TS, 10).unwrap_err();
            assert!(e.to_string().starts_with(&format!("`{key}`")), "{e}");
        };
        let d = GyroParams::default;
        bad(
            GyroParams {
                bandwidth_hz: Some(0.0),
                ..d()
            },
            "platform.gyro.bandwidth_hz",
        );
        bad(
            GyroParams {
                noise_density: -1.0,
                ..d()
            },
            "platform.gyro.noise_density",
        );
        bad(
            GyroParams {
                bias: f64::NAN,
                ..d()
            },
            "platform.gyro.bias",
        );
        bad(
            GyroParams {
                bias_walk: f64::INFINITY,
                ..d()
            },
            "platform.gyro.bias_walk",
        );
        bad(
            GyroParams {
                quantization: -0.1,
                ..d()
            },
            "platform.gyro.quantization",
        );
        let e = d().try_build("platform.gyro", TS, 0).unwrap_err();
        assert!(e.to_string().starts_with("`platform.gyro.substeps`"));
        let e = d().try_build("", 0.0, 1).unwrap_err();
        assert!(e.to_string().starts_with("`ts`"));
    }

    #[test]
    fn gyro_params_from_toml() {
        let p: GyroParams = toml::from_str("bandwidth_hz = 200.0\nnoise_density = 0.004").unwrap();
        assert_eq!(p.bandwidth_hz.map(f64::to_bits), Some(200.0f64.to_bits()));
        assert!((p.noise_density - 0.004).abs() < 1e-18);
        assert!(p.bias.abs() < 1e-300);
        let p: GyroParams = toml::from_str("").unwrap();
        assert_eq!(p, GyroParams::default());
        assert!(toml::from_str::<GyroParams>("bandwith_hz = 1.0").is_err());
    }
}
