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
use serde::{Deserialize, Serialize};

use crate::converter::{ConverterConfig, ConverterParams};
use crate::error::{SimError, finite, in_half_open_range, in_range, non_negative, positive};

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

fn validate_timing(prefix: &str, ts: f64, substeps: u32) -> Result<f64, SimError> {
    let ts = positive(&join(prefix, "ts"), ts)?;
    if substeps == 0 || substeps > 1000 {
        return Err(SimError::invalid(
            join(prefix, "substeps"),
            format!("{substeps} is outside the accepted range [1, 1000]"),
        ));
    }
    Ok(ts)
}

// ---------------------------------------------------------------------------
// Gyro
// ---------------------------------------------------------------------------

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

/// Longest accepted `part_class` or `source`, characters.
pub const MAX_DOCUMENTATION_CHARS: usize = 1000;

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

impl GyroParams {
    /// Validates the settings for control period `ts` (s) and `substeps`
    /// integration steps per period (1 to 1000); errors name `prefix.field`.
    pub fn try_build(&self, prefix: &str, ts: f64, substeps: u32) -> Result<GyroConfig, SimError> {
        let ts = validate_timing(prefix, ts, substeps)?;
        documentation(&join(prefix, "part_class"), self.part_class.as_deref())?;
        documentation(&join(prefix, "source"), self.source.as_deref())?;
        let h = ts / f64::from(substeps);
        let filter = match self.bandwidth_hz {
            None => None,
            Some(f) => {
                let f = positive(&join(prefix, "bandwidth_hz"), f)?;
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
        let density = non_negative(&join(prefix, "noise_density"), self.noise_density)?;
        let bias = finite(&join(prefix, "bias"), self.bias)?;
        let walk = non_negative(&join(prefix, "bias_walk"), self.bias_walk)?;
        let quantization = non_negative(&join(prefix, "quantization"), self.quantization)?;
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

/// Settings of a gimbal's angle sensor: a resolver with its
/// resolver-to-digital converter, or an absolute optical encoder.
///
/// Static reading (deg), without a `converter`:
///
/// ```text
/// y = Q( W( theta / RAD_PER_DEG + offset_deg + noise_deg n ) )
/// ```
///
/// with `n` a standard normal draw, `W` the wrap into `(-180, 180]` (a
/// single-speed resolver is absolute within one turn) and `Q` rounding to the
/// nearest multiple of `360 / 2^bits` (the result stays in `(-180, 180]`).
/// The ideal resolver (the default) returns `theta / RAD_PER_DEG` exactly for
/// angles in `(-pi, pi]`.
///
/// # An absolute optical encoder
///
/// The static reading is also the model of a high-resolution absolute
/// optical ring encoder (the Renishaw RESOLUTE / Heidenhain RCN class: 26 to
/// 32 bits per turn, read serially over BiSS-C or EnDat 2.2 once per control
/// period): `bits` up to 32, no `converter`. The position word is latched at
/// the request, so the reading is the angle at the period start, quantized;
/// the encoder has no tracking loop and no velocity word (the relative rate
/// is estimated from the angle, `RateEstimatorParams`). Its interpolation
/// (sub-divisional) error, a periodic error of a few tens of nm on the
/// scale, is set as a white `noise_deg` when the gimbal moves over many
/// scale periods per control period, or as an `offset_deg` when it stays
/// within one; its installation eccentricity as `offset_deg`.
///
/// At 32 bits the step is `360 / 2^32 = 45 / 2^29` deg, a power-of-two
/// fraction of a small whole number: it, every count `k` up to `2^31` and
/// every reading `k 360 / 2^32` are exact in `f64` (`45 k < 2^37 < 2^53`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields, default)]
pub struct ResolverParams {
    /// Resolution of the static reading, bits per turn: 0 = not quantized,
    /// else 8 to 32 (a resolver's converter: 10 to 16; an absolute optical
    /// encoder: 26 to 32). 0 with a converter.
    pub bits: u32,
    /// White angle noise, deg rms, 0 or more (added before quantization).
    pub noise_deg: f64,
    /// Constant offset (mounting/electrical zero error), deg.
    pub offset_deg: f64,
    /// The resolver's tracking converter (absent: the static reading above).
    /// With a converter, `bits` must be 0 (the converter's `speed_ratio` and
    /// `bits` set the resolution) and `noise_deg` is a white noise of the
    /// resolver, mechanical deg rms per converter sample, added in quadrature
    /// to the converter's `noise_lsb`.
    /// On the IAG and OAG it runs inside the plant integration and gives the
    /// angle word (and, with `kind = "converter"` rates, the velocity word);
    /// on the IEG and OEG only its angle word is modelled, settled on the
    /// angle at the period start: quantized to `360 / (n 2^bits)` with the
    /// loop-filtered front-end noise
    /// ([`crate::converter::ConverterConfig::settled_angle_noise`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub converter: Option<ConverterParams>,
    /// The part class the figures describe (the resolver and its converter,
    /// or the encoder), e.g. `"64X multi-speed resolver on a 16-bit tracking
    /// converter"`; documentation only (the simulation does not read it).
    /// Absent: not stated. When present: 1 to 1000 characters, no control
    /// characters.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub part_class: Option<String>,
    /// Where the figures come from (a data sheet and its table, the class's
    /// usual values, a physical argument); documentation only, as
    /// `part_class`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub source: Option<String>,
}

impl Default for ResolverParams {
    /// The ideal resolver.
    fn default() -> Self {
        ResolverParams {
            bits: 0,
            noise_deg: 0.0,
            offset_deg: 0.0,
            converter: None,
            part_class: None,
            source: None,
        }
    }
}

impl ResolverParams {
    /// Validates the settings of a resolver without a converter; errors name
    /// `prefix.field` (a converter needs the integration substep:
    /// [`ResolverParams::try_build_at`]).
    pub fn try_build(&self, prefix: &str) -> Result<ResolverConfig, SimError> {
        self.check_documentation(prefix)?;
        if self.converter.is_some() {
            return Err(SimError::invalid(
                join(prefix, "converter"),
                "a converter is built for an integration substep (try_build_at)".to_owned(),
            ));
        }
        self.try_build_static(prefix)
    }

    /// Validates the settings for integration substeps of `h` (s); errors
    /// name `prefix.field`.
    pub fn try_build_at(&self, prefix: &str, h: f64) -> Result<ResolverConfig, SimError> {
        self.check_documentation(prefix)?;
        let Some(conv) = &self.converter else {
            return self.try_build_static(prefix);
        };
        if self.bits != 0 {
            return Err(SimError::invalid(
                join(prefix, "bits"),
                format!(
                    "must be 0 with a converter (its `speed_ratio` and `bits` set the \
                     resolution), not {}",
                    self.bits
                ),
            ));
        }
        let extra = non_negative(&join(prefix, "noise_deg"), self.noise_deg)?;
        let offset = in_range(&join(prefix, "offset_deg"), self.offset_deg, -180.0, 180.0)?;
        let c = if extra > 0.0 {
            // The resolver's own noise, mechanical deg, in electrical LSB.
            let lsb = 360.0 / f64::from(1u32 << conv.bits.clamp(8, 24));
            let own = f64::from(conv.speed_ratio) * extra / lsb;
            let noise_lsb = non_negative(&join(prefix, "converter.noise_lsb"), conv.noise_lsb)?;
            ConverterParams {
                noise_lsb: noise_lsb.hypot(own),
                ..conv.clone()
            }
            .try_build(&join(prefix, "converter"), h)?
        } else {
            conv.try_build(&join(prefix, "converter"), h)?
        };
        let lsb = c.mechanical_lsb();
        Ok(ResolverConfig {
            lsb: Some(lsb),
            // 180 / lsb = n 2^(bits - 1), a whole number.
            half_counts: (180.0 / lsb).round(),
            noise_std: c.settled_angle_noise(),
            offset,
            converter: Some(c),
        })
    }

    /// `part_class` and `source`: absent, or one line of 1 to
    /// [`MAX_DOCUMENTATION_CHARS`] characters.
    fn check_documentation(&self, prefix: &str) -> Result<(), SimError> {
        documentation(&join(prefix, "part_class"), self.part_class.as_deref())?;
        documentation(&join(prefix, "source"), self.source.as_deref())
    }

    fn try_build_static(&self, prefix: &str) -> Result<ResolverConfig, SimError> {
        // 2^bits as an f64, exact (a power of two) up to 2^32 and beyond.
        let steps = |b: u32| (1u64 << b) as f64;
        let lsb = match self.bits {
            0 => None,
            b @ 8..=32 => Some(360.0 / steps(b)),
            b => {
                return Err(SimError::invalid(
                    join(prefix, "bits"),
                    format!("{b} is not accepted: 0 (not quantized) or 8 to 32"),
                ));
            }
        };
        let noise_std = non_negative(&join(prefix, "noise_deg"), self.noise_deg)?;
        let offset = in_range(&join(prefix, "offset_deg"), self.offset_deg, -180.0, 180.0)?;
        Ok(ResolverConfig {
            lsb,
            half_counts: if self.bits == 0 {
                0.0
            } else {
                steps(self.bits - 1)
            },
            noise_std,
            offset,
            converter: None,
        })
    }
}

/// Validated resolver settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ResolverConfig {
    lsb: Option<f64>,
    half_counts: f64,
    noise_std: f64,
    offset: f64,
    converter: Option<ConverterConfig>,
}

impl ResolverConfig {
    /// The ideal resolver.
    pub const IDEAL: ResolverConfig = ResolverConfig {
        lsb: None,
        half_counts: 0.0,
        noise_std: 0.0,
        offset: 0.0,
        converter: None,
    };

    /// The tracking converter, if the resolver has one. [`Resolver::read`]
    /// then gives the settled angle word; the converter's dynamics are a
    /// [`crate::converter::Converter`].
    pub fn converter(&self) -> Option<&ConverterConfig> {
        self.converter.as_ref()
    }

    /// Quantization step of the angle reading, mechanical deg: `360 /
    /// 2^bits` (with a converter `360 / (n 2^bits)`); `None` when not
    /// quantized.
    pub fn lsb(&self) -> Option<f64> {
        self.lsb
    }

    /// Angle noise, deg rms.
    pub fn noise_std(&self) -> f64 {
        self.noise_std
    }

    /// Offset, deg.
    pub fn offset(&self) -> f64 {
        self.offset
    }
}

/// A resolver: settings and the last reading.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Resolver {
    config: ResolverConfig,
    last: f64,
}

impl Resolver {
    /// A resolver whose last reading is 0.
    pub fn new(config: ResolverConfig) -> Self {
        Resolver { config, last: 0.0 }
    }

    /// The reading of the true angle `angle_rad` (rad), deg in `(-180, 180]`.
    /// Draws one normal number when the noise is on.
    #[inline(always)]
    pub fn read<R: Rng + ?Sized>(&mut self, angle_rad: f64, rng: &mut R) -> f64 {
        let c = &self.config;
        let noise = if c.noise_std > 0.0 {
            c.noise_std * normal(rng)
        } else {
            0.0
        };
        let mut y = deg_from_rad(angle_rad);
        if c.offset != 0.0 {
            y += c.offset;
        }
        if c.noise_std > 0.0 {
            y += noise;
        }
        if !y.is_finite() {
            return self.last;
        }
        y = wrap_deg(y);
        if let Some(lsb) = c.lsb {
            // y / lsb is in (-half, half]; -half is the same angle as +half.
            let mut count = (y / lsb).round();
            if count <= -c.half_counts {
                count = c.half_counts;
            }
            y = count * lsb;
        }
        self.last = y;
        y
    }

    /// Forgets the last reading.
    pub fn reset(&mut self) {
        self.last = 0.0;
    }

    /// The last reading, deg.
    pub fn last(&self) -> f64 {
        self.last
    }

    /// The settings.
    pub fn config(&self) -> &ResolverConfig {
        &self.config
    }
}

// ---------------------------------------------------------------------------
// Relative-rate estimator
// ---------------------------------------------------------------------------

fn default_tracking_bandwidth() -> f64 {
    50.0
}

fn default_tracking_damping() -> f64 {
    std::f64::consts::FRAC_1_SQRT_2
}

fn default_difference_cutoff() -> f64 {
    50.0
}

/// Which signal of the tracking loop is its velocity output.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum TrackingOutput {
    /// The loop integrator `I`: the true rate through the second-order
    /// low-pass `wn^2 / (s^2 + 2 zeta wn s + wn^2)`. The angle noise
    /// (quantization) reaches it rolled off as `1/f`, at the price of a lag of
    /// `2 zeta / wn` (4.5 ms at 50 Hz and `zeta = 1/sqrt 2`).
    #[default]
    Integrator,
    /// The loop filter's output `kp e + I`, which drives the angle estimate:
    /// the true rate through `(2 zeta wn s + wn^2) / (s^2 + 2 zeta wn s +
    /// wn^2)`, without lag to first order, but the angle noise reaches it
    /// through `kp = 2 zeta wn` over the whole band up to Nyquist (at 16 bits,
    /// 50 Hz and 1 ms, 2.3 times the integrator output's noise).
    LoopFilter,
}

/// How the relative rate `w2_hat` (deg/s) is obtained from the measured
/// resolver angle, once per control period.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum RateEstimatorParams {
    /// The true relative rate (CB-1's `w2m = w1m - omega`); not what a real
    /// system can measure.
    #[default]
    Ideal,
    /// Velocity output of a type-II resolver-to-digital converter tracking
    /// loop running at the control period on the measured angle `theta`:
    ///
    /// ```text
    /// e(k)     = W(theta(k) - phi(k))                  phase detector, deg; W into (-180, 180]
    /// I(k)     = clamp(I(k-1) + ki Ts e(k), ±180/Ts)    integrator, deg/s
    /// phi(k+1) = W(phi(k) + Ts (kp e(k) + I(k)))       angle estimate (forward Euler)
    /// output   = I(k)  or  kp e(k) + I(k)              see TrackingOutput, deg/s
    /// kp = 2 zeta wn,   ki = wn^2
    /// ```
    ///
    /// Type II: a constant rate is tracked with zero steady-state velocity
    /// error. `bandwidth_hz` is the -3 dB frequency of the output's response
    /// to the true rate (as converter data sheets quote it): `wn = 2 pi
    /// bandwidth_hz / r(zeta)` with `r = sqrt(a + sqrt(a^2 + 1))`, `a = 1 - 2
    /// zeta^2` for the integrator output (`r = 1`, `wn = 2 pi bandwidth_hz` at
    /// `zeta = 1/sqrt 2`) and `a = 1 + 2 zeta^2` for the loop-filter output
    /// (`r = 2.058` at `zeta = 1/sqrt 2`).
    ///
    /// Discrete loop, with `x = wn Ts`: the characteristic polynomial is
    /// `z^2 + (2 zeta x + x^2 - 2) z + (1 - 2 zeta x)`; by Jury's test it is
    /// stable for `x < 2 / (zeta + sqrt(zeta^2 + 1))` (1.035 at `zeta = 1/sqrt
    /// 2`), which `try_build` enforces. The continuous design holds for `x <<
    /// 1`; measured, the gain departs from it by at most `0.17 x` for the
    /// integrator output (whose -3 dB point stays within 0.1 % up to `x =
    /// 0.3`) and `0.65 x` for the loop filter (whose gain at the bandwidth
    /// rises to 0.81 at 50 Hz and 1 ms).
    ///
    /// The angle quantization sets a floor: treated as white noise of
    /// variance `LSB^2 / 12`, it gives an integrator-output rms of `LSB /
    /// sqrt 12 * sqrt(wn^3 Ts / (4 zeta))`, 0.17 deg/s at 16 bits, 50 Hz and
    /// 1 ms, 0.04 deg/s at 20 Hz.
    TrackingLoop {
        /// -3 dB bandwidth of the velocity output, Hz (default 50).
        #[serde(default = "default_tracking_bandwidth")]
        bandwidth_hz: f64,
        /// Damping ratio of the loop's poles, in `[0.1, 5]` (default `1/sqrt 2`).
        #[serde(default = "default_tracking_damping")]
        damping: f64,
        /// Which loop signal is the output (default the integrator).
        #[serde(default)]
        output: TrackingOutput,
    },
    /// Backward difference of the measured angle over one period, then a
    /// first-order low-pass:
    /// `d(k) = W(theta(k) - theta(k-1)) / Ts`, `y(k) = y(k-1) + alpha (d(k) -
    /// y(k-1))`, `alpha = 1 - exp(-2 pi cutoff_hz Ts)`.
    FilteredDifference {
        /// Cut-off of the low-pass, Hz, in `(0, 1 / (2 Ts)]` (default 50).
        #[serde(default = "default_difference_cutoff")]
        cutoff_hz: f64,
    },
    /// The velocity word of the resolver's tracking converter (the
    /// resolver's `converter` table, [`crate::converter`]), read at the
    /// start of the period: the converter's loop tracks the analog angle
    /// inside the plant integration, not at the control period.
    Converter,
}

impl RateEstimatorParams {
    /// Validates the settings for control period `ts` (s); errors name
    /// `prefix.field`.
    pub fn try_build(&self, prefix: &str, ts: f64) -> Result<RateEstimatorConfig, SimError> {
        let ts = positive(&join(prefix, "ts"), ts)?;
        let form = match *self {
            RateEstimatorParams::Ideal => Form::Ideal,
            RateEstimatorParams::TrackingLoop {
                bandwidth_hz,
                damping,
                output,
            } => {
                let bw = positive(&join(prefix, "bandwidth_hz"), bandwidth_hz)?;
                let zeta = in_range(&join(prefix, "damping"), damping, 0.1, 5.0)?;
                let ratio = bandwidth_ratio(zeta, output);
                let wn = TWO_PI * bw / ratio;
                let limit = stability_limit(zeta);
                if wn * ts >= limit {
                    return Err(SimError::invalid(
                        join(prefix, "bandwidth_hz"),
                        format!(
                            "{bw} Hz makes the tracking loop unstable at Ts = {ts} s \
                             (wn Ts = {:.4} >= {limit:.4} at damping {zeta}): use less than {:.1} Hz",
                            wn * ts,
                            limit / ts * ratio / TWO_PI
                        ),
                    ));
                }
                Form::TrackingLoop {
                    kp: 2.0 * zeta * wn,
                    ki: wn * wn,
                    wn,
                    output,
                }
            }
            RateEstimatorParams::FilteredDifference { cutoff_hz } => {
                let fc = in_half_open_range(&join(prefix, "cutoff_hz"), cutoff_hz, 0.0, 0.5 / ts)?;
                let alpha = -(-TWO_PI * fc * ts).exp_m1();
                if alpha.is_nan() || alpha <= 0.0 {
                    // A cut-off so low that the pole rounds to 1.
                    return Err(SimError::invalid(
                        join(prefix, "cutoff_hz"),
                        format!(
                            "{fc} Hz is too low for a sample time of {ts} s (the filter would never move)"
                        ),
                    ));
                }
                Form::FilteredDifference { alpha }
            }
            RateEstimatorParams::Converter => Form::Converter,
        };
        Ok(RateEstimatorConfig { ts, form })
    }
}

/// `omega_3dB / omega_n` of the output's response, `wn^2 / (s^2 + 2 zeta wn
/// s + wn^2)` for the integrator, `(2 zeta wn s + wn^2) / (...)` for the loop
/// filter. Both solve `u^2 - 2 a u - 1 = 0` for `u = (omega / wn)^2`.
fn bandwidth_ratio(zeta: f64, output: TrackingOutput) -> f64 {
    let a = match output {
        TrackingOutput::Integrator => 1.0 - 2.0 * zeta * zeta,
        TrackingOutput::LoopFilter => 1.0 + 2.0 * zeta * zeta,
    };
    (a + (a * a + 1.0).sqrt()).sqrt()
}

/// Largest stable `wn Ts` of the discrete loop: the root of `1 - a1 + a0 = 4 -
/// 4 zeta x - x^2` (Jury's other conditions, `|1 - 2 zeta x| < 1` and `x^2 >
/// 0`, are looser).
fn stability_limit(zeta: f64) -> f64 {
    2.0 / (zeta + (zeta * zeta + 1.0).sqrt())
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Form {
    Ideal,
    TrackingLoop {
        kp: f64,
        ki: f64,
        wn: f64,
        output: TrackingOutput,
    },
    FilteredDifference {
        alpha: f64,
    },
    Converter,
}

/// Validated rate-estimator settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RateEstimatorConfig {
    ts: f64,
    form: Form,
}

impl RateEstimatorConfig {
    /// The ideal estimator (passes the true relative rate through).
    pub fn ideal(ts: f64) -> Self {
        RateEstimatorConfig {
            ts,
            form: Form::Ideal,
        }
    }

    /// Control period, s.
    pub fn ts(&self) -> f64 {
        self.ts
    }

    /// True for the ideal estimator.
    pub fn is_ideal(&self) -> bool {
        matches!(self.form, Form::Ideal)
    }

    /// True when the rate is the velocity word of the resolver's converter
    /// (read from the [`crate::converter::Converter`], not computed here).
    pub fn is_converter(&self) -> bool {
        matches!(self.form, Form::Converter)
    }

    /// Tracking-loop gains `(kp, ki)` in 1/s and 1/s^2, if that is the form
    /// (`e` in deg, rates in deg/s).
    pub fn tracking_gains(&self) -> Option<(f64, f64)> {
        match self.form {
            Form::TrackingLoop { kp, ki, .. } => Some((kp, ki)),
            _ => None,
        }
    }

    /// Tracking-loop natural frequency `wn`, rad/s, if that is the form.
    pub fn natural_frequency(&self) -> Option<f64> {
        match self.form {
            Form::TrackingLoop { wn, .. } => Some(wn),
            _ => None,
        }
    }

    /// Low-pass factor `alpha` of the filtered difference, if that is the form.
    pub fn alpha(&self) -> Option<f64> {
        match self.form {
            Form::FilteredDifference { alpha } => Some(alpha),
            _ => None,
        }
    }

    /// Small-signal gain of the estimate relative to the true rate for a sine
    /// of `f_hz` (Hz), sampled at `ts`: `|G(e^{j 2 pi f Ts})| / (2 pi f)`,
    /// where `G` is the transfer function from the angle to the estimate
    /// (quantization and wrapping ignored). 1 at `f = 0`.
    pub fn gain(&self, f_hz: f64) -> f64 {
        let w = TWO_PI * f_hz;
        if !(w.is_finite() && w > 0.0) {
            return 1.0;
        }
        let ts = self.ts;
        let z = (f64::cos(w * ts), f64::sin(w * ts));
        let zm1 = (z.0 - 1.0, z.1);
        let g = match self.form {
            // The converter's response is its own (ConverterConfig).
            Form::Ideal | Form::Converter => return 1.0,
            Form::TrackingLoop { kp, ki, output, .. } => {
                // E / theta = (z-1)^2 / D, D = (z-1)^2 + kp Ts (z-1) + ki Ts^2 z;
                // I = ki Ts z / (z-1) E;  kp E + I = (kp (z-1) + ki Ts z) / (z-1) E.
                let inner = match output {
                    TrackingOutput::Integrator => scale(z, ki * ts),
                    TrackingOutput::LoopFilter => add(scale(zm1, kp), scale(z, ki * ts)),
                };
                let den = add(
                    add(mul(zm1, zm1), scale(zm1, kp * ts)),
                    scale(z, ki * ts * ts),
                );
                div(mul(zm1, inner), den)
            }
            Form::FilteredDifference { alpha } => {
                // alpha (z - 1) / (Ts (z - (1 - alpha)))
                div(scale(zm1, alpha / ts), (z.0 - (1.0 - alpha), z.1))
            }
        };
        g.0.hypot(g.1) / w
    }
}

type Complex = (f64, f64);

fn add(a: Complex, b: Complex) -> Complex {
    (a.0 + b.0, a.1 + b.1)
}

fn scale(a: Complex, k: f64) -> Complex {
    (a.0 * k, a.1 * k)
}

fn mul(a: Complex, b: Complex) -> Complex {
    (a.0 * b.0 - a.1 * b.1, a.0 * b.1 + a.1 * b.0)
}

fn div(a: Complex, b: Complex) -> Complex {
    let d = b.0 * b.0 + b.1 * b.1;
    ((a.0 * b.0 + a.1 * b.1) / d, (a.1 * b.0 - a.0 * b.1) / d)
}

/// The relative-rate estimator with its state.
///
/// After [`RateEstimator::reset`] the first measured angle initializes the
/// state (tracking loop: its angle; difference: the previous angle) and the
/// output starts from 0; [`RateEstimator::preset`] starts it in steady state
/// instead.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RateEstimator {
    config: RateEstimatorConfig,
    /// Tracking loop: predicted angle; difference: previous angle (deg).
    angle: f64,
    /// Tracking loop: integrator; difference: low-pass output (deg/s).
    rate: f64,
    /// The state holds a measured angle.
    primed: bool,
    /// Last output, deg/s.
    last: f64,
}

impl RateEstimator {
    /// An estimator at rest.
    pub fn new(config: RateEstimatorConfig) -> Self {
        RateEstimator {
            config,
            angle: 0.0,
            rate: 0.0,
            primed: false,
            last: 0.0,
        }
    }

    /// One control period: the measured angle (deg, any turn; differences
    /// are unwrapped into `(-180, 180]`) and the true relative rate (deg/s,
    /// used only by the ideal form) give the estimate, deg/s. The ideal form
    /// returns `true_rate_deg_s` exactly. A non-finite input holds the last
    /// output and the state. The converter form is read from the converter:
    /// here it returns its last output (0).
    #[inline(always)]
    pub fn update(&mut self, angle_meas_deg: f64, true_rate_deg_s: f64) -> f64 {
        let ts = self.config.ts;
        match self.config.form {
            Form::Converter => {}
            Form::Ideal => {
                if true_rate_deg_s.is_finite() {
                    self.last = true_rate_deg_s;
                }
            }
            Form::TrackingLoop { kp, ki, output, .. } => {
                if !angle_meas_deg.is_finite() {
                    return self.last;
                }
                let theta = wrap_deg(angle_meas_deg);
                if !self.primed {
                    self.angle = theta;
                    self.primed = true;
                }
                let e = wrap_deg(theta - self.angle);
                let vmax = 180.0 / ts;
                self.rate = (self.rate + ki * ts * e).clamp(-vmax, vmax);
                let v = kp * e + self.rate;
                self.angle = wrap_deg(self.angle + ts * v);
                self.last = match output {
                    TrackingOutput::Integrator => self.rate,
                    TrackingOutput::LoopFilter => v,
                };
            }
            Form::FilteredDifference { alpha } => {
                if !angle_meas_deg.is_finite() {
                    return self.last;
                }
                let theta = wrap_deg(angle_meas_deg);
                if self.primed {
                    let d = wrap_deg(theta - self.angle) / ts;
                    self.rate += alpha * (d - self.rate);
                }
                self.angle = theta;
                self.primed = true;
                self.last = self.rate;
            }
        }
        self.last
    }

    /// Starts in the steady state of a constant rate `rate_deg_s` (deg/s)
    /// whose angle at the next update is `angle_deg` (deg), so a run begins
    /// without a start-up transient. Non-finite values are ignored.
    pub fn preset(&mut self, angle_deg: f64, rate_deg_s: f64) {
        if !(angle_deg.is_finite() && rate_deg_s.is_finite()) {
            return;
        }
        let ts = self.config.ts;
        let vmax = 180.0 / ts;
        let rate = rate_deg_s.clamp(-vmax, vmax);
        match self.config.form {
            Form::Ideal | Form::Converter => {}
            Form::TrackingLoop { .. } => {
                // Zero phase error, integrator at the rate.
                self.angle = wrap_deg(angle_deg);
                self.rate = rate;
                self.primed = true;
            }
            Form::FilteredDifference { .. } => {
                self.angle = wrap_deg(wrap_deg(angle_deg) - rate * ts);
                self.rate = rate;
                self.primed = true;
            }
        }
        self.last = rate;
    }

    /// Back to rest.
    pub fn reset(&mut self) {
        self.angle = 0.0;
        self.rate = 0.0;
        self.primed = false;
        self.last = 0.0;
    }

    /// The last output, deg/s.
    pub fn last(&self) -> f64 {
        self.last
    }

    /// The settings.
    pub fn config(&self) -> &RateEstimatorConfig {
        &self.config
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use std::f64::consts::PI;

    const TS: f64 = 1e-3;
    /// CB-1's conversion constant, written as CB-1 writes it.
    const D2R: f64 = PI / 180.0;

    fn rng(seed: u64) -> ChaCha8Rng {
        ChaCha8Rng::seed_from_u64(seed)
    }

    fn gyro(p: GyroParams) -> Gyro {
        Gyro::new(p.try_build("platform.gyro", TS, 10).unwrap())
    }

    fn estimator(p: RateEstimatorParams) -> RateEstimator {
        RateEstimator::new(p.try_build("platform.rate_estimator", TS).unwrap())
    }

    fn mean_std(x: &[f64]) -> (f64, f64) {
        let n = x.len() as f64;
        let m = x.iter().sum::<f64>() / n;
        let v = x.iter().map(|a| (a - m) * (a - m)).sum::<f64>() / (n - 1.0);
        (m, v.sqrt())
    }

    /// Amplitude of the component of `y` at `f` (Hz), sample `i` at time
    /// `(k0 + i) TS`: least-squares fit of `a sin + b cos`.
    fn amplitude(y: &[f64], f: f64, k0: usize) -> f64 {
        let (mut ss, mut sc, mut cc, mut ys, mut yc) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for (i, v) in y.iter().enumerate() {
            let ph = TWO_PI * f * (k0 + i) as f64 * TS;
            let (s, c) = ph.sin_cos();
            ss += s * s;
            sc += s * c;
            cc += c * c;
            ys += v * s;
            yc += v * c;
        }
        let det = ss * cc - sc * sc;
        let a = (ys * cc - yc * sc) / det;
        let b = (yc * ss - ys * sc) / det;
        a.hypot(b)
    }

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

    // ---- resolver ---------------------------------------------------------

    #[test]
    fn resolver_quantizes_to_360_over_2_to_the_bits() {
        let cfg = ResolverParams {
            bits: 16,
            ..ResolverParams::default()
        }
        .try_build("r")
        .unwrap();
        let lsb = cfg.lsb().unwrap();
        assert_eq!(lsb.to_bits(), (360.0f64 / 65536.0).to_bits());
        assert!((lsb - 0.005_493_164_062_5).abs() < 1e-18);
        let mut s = Resolver::new(cfg);
        let mut r = rng(9);
        let mut worst = 0.0f64;
        let mut min_step = f64::INFINITY;
        let mut prev = f64::NAN;
        for i in 0..20_000 {
            let deg = -3.0 + i as f64 * 3.0e-4; // 0.3e-3 deg steps, 18 per LSB
            let y = s.read(deg * D2R, &mut r);
            let k = y / lsb;
            assert!((k - k.round()).abs() < 1e-9);
            worst = worst.max((y - deg).abs());
            let step = y - prev;
            if step > 0.0 {
                min_step = min_step.min(step);
                assert!((step - lsb).abs() < 1e-12, "jumped {step}");
            }
            prev = y;
        }
        assert!(worst <= lsb / 2.0 + 1e-12, "error {worst}");
        assert!(
            worst > 0.45 * lsb,
            "error {worst} never reached about LSB/2"
        );
        assert!((min_step - lsb).abs() < 1e-12);
        // Near ±180 the count wraps onto +180.
        let y = s.read(-PI + 1e-9, &mut r);
        assert_eq!(y.to_bits(), 180.0f64.to_bits());
    }

    #[test]
    fn resolver_noise_and_offset() {
        let cfg = ResolverParams {
            bits: 0,
            noise_deg: 0.01,
            offset_deg: 0.5,
            ..ResolverParams::default()
        }
        .try_build("r")
        .unwrap();
        let mut s = Resolver::new(cfg);
        let mut r = rng(10);
        let n = 50_000;
        let x: Vec<f64> = (0..n).map(|_| s.read(0.1, &mut r) - 0.1 / D2R).collect();
        let (m, sd) = mean_std(&x);
        assert!((m - 0.5).abs() < 5.0 * 0.01 / (n as f64).sqrt(), "mean {m}");
        assert!(
            (sd / 0.01 - 1.0).abs() < 5.0 / (2.0 * n as f64).sqrt(),
            "std {sd}"
        );
        // Non-finite angle: hold.
        let last = s.last();
        assert_eq!(s.read(f64::NAN, &mut r).to_bits(), last.to_bits());
    }

    #[test]
    fn resolver_validation() {
        for bits in [1, 7, 33, 64] {
            let e = ResolverParams {
                bits,
                ..ResolverParams::default()
            }
            .try_build("platform.resolvers.iag")
            .unwrap_err();
            assert!(
                e.to_string().starts_with("`platform.resolvers.iag.bits`"),
                "{e}"
            );
        }
        assert!(
            ResolverParams {
                bits: 24,
                ..ResolverParams::default()
            }
            .try_build("r")
            .unwrap()
            .lsb()
            .is_some_and(|l| (l * 16_777_216.0 - 360.0).abs() < 1e-12)
        );
        let e = ResolverParams {
            bits: 33,
            ..ResolverParams::default()
        }
        .try_build("r")
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            "`r.bits`: 33 is not accepted: 0 (not quantized) or 8 to 32"
        );
        // With a converter `bits` stays 0, encoder resolutions included.
        for bits in [16, 26, 32] {
            let e = ResolverParams {
                bits,
                converter: Some(ConverterParams::default()),
                ..ResolverParams::default()
            }
            .try_build_at("sensors.iag_resolver", 1e-4)
            .unwrap_err();
            assert!(
                e.to_string()
                    .starts_with("`sensors.iag_resolver.bits`: must be 0 with a converter"),
                "{e}"
            );
        }
    }

    /// An absolute optical encoder of `bits` bits per turn (static reading).
    fn encoder(bits: u32) -> Resolver {
        Resolver::new(
            ResolverParams {
                bits,
                ..ResolverParams::default()
            }
            .try_build("sensors.iag_resolver")
            .unwrap(),
        )
    }

    #[test]
    fn encoder_steps_at_26_and_32_bits_by_hand() {
        // 360 / 2^26 = 45 / 2^23 deg = 5.364418029785156e-6 deg, i.e.
        // 2 pi / 2^26 rad = 93.63 nrad; 360 / 2^32 = 45 / 2^29 deg =
        // 8.381903171539307e-8 deg, i.e. 2 pi / 2^32 rad = 1.4629 nrad.
        let lsb26 = encoder(26).config().lsb().unwrap();
        assert_eq!(lsb26.to_bits(), (45.0f64 / 8_388_608.0).to_bits());
        assert!((lsb26 - 5.364_418_029_785_156e-6).abs() < 1e-21);
        assert!((lsb26 * D2R * 1e9 - 93.626_757_073_098_2).abs() < 1e-9);
        let lsb32 = encoder(32).config().lsb().unwrap();
        assert_eq!(lsb32.to_bits(), (45.0f64 / 536_870_912.0).to_bits());
        assert!((lsb32 - 8.381_903_171_539_307e-8).abs() < 1e-23);
        assert!((lsb32 * D2R * 1e9 - 1.462_918_079_267_159_7).abs() < 1e-12);
        // The ratio is 2^6 exactly.
        assert_eq!((lsb26 / lsb32).to_bits(), 64.0f64.to_bits());
    }

    #[test]
    fn encoder_quantization_is_exact_at_32_bits() {
        let mut s = encoder(32);
        let lsb = s.config().lsb().unwrap();
        let mut r = rng(12);
        // Over the whole turn: every reading is a whole count times the step,
        // exactly, and within half a step of the angle (the angle's own
        // representation in deg, an ulp of 180 = 2.8e-14 deg, is 3.4e-7 of a
        // step).
        let mut worst = 0.0f64;
        for i in 0..100_000 {
            let deg = -179.999 + i as f64 * 3.599_9e-3 + 1.234_567e-9;
            let y = s.read(deg * D2R, &mut r);
            let k = y / lsb;
            assert_eq!(k.to_bits(), k.round().to_bits(), "deg {deg}: {k} counts");
            assert!(k.abs() <= 2_147_483_648.0);
            assert_eq!((k * lsb).to_bits(), y.to_bits());
            worst = worst.max((y - deg).abs() / lsb);
        }
        assert!(worst <= 0.5 + 1e-6, "error {worst} steps");
        assert!(worst > 0.49, "error {worst} steps never reached about 1/2");
        // A slow sweep near 100 deg, a third of a step at a time: the reading
        // moves by exactly one step, never more, and never back.
        let (mut prev, mut moves) = (f64::NAN, 0);
        for i in 0..3000 {
            let deg = 100.0 + i as f64 * lsb / 3.0;
            let y = s.read(deg * D2R, &mut r);
            if i > 0 {
                let step = y - prev;
                assert!(
                    step.to_bits() == 0.0f64.to_bits() || step.to_bits() == lsb.to_bits(),
                    "step {step} at {i}"
                );
                moves += usize::from(step > 0.0);
            }
            prev = y;
        }
        assert!((999..=1000).contains(&moves), "{moves} steps in 1000 LSB");
        // The count at -180 is the one at +180: 2^31 steps, exactly 180 deg.
        let y = s.read(-PI + 1e-15, &mut r);
        assert_eq!(y.to_bits(), 180.0f64.to_bits());
        assert_eq!((2_147_483_648.0 * lsb).to_bits(), 180.0f64.to_bits());
        // No random number is drawn without noise.
        let mut fresh = rng(12);
        assert_eq!(r.next_u64(), fresh.next_u64());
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

    // ---- rate estimators ------------------------------------------------

    const ZETA: f64 = std::f64::consts::FRAC_1_SQRT_2;

    fn tracking_with(bw: f64, output: TrackingOutput) -> RateEstimatorParams {
        RateEstimatorParams::TrackingLoop {
            bandwidth_hz: bw,
            damping: ZETA,
            output,
        }
    }

    fn tracking(bw: f64) -> RateEstimatorParams {
        tracking_with(bw, TrackingOutput::Integrator)
    }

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
        let (rms_lf, _) =
            turbulence_errors(16, Some(tracking_with(50.0, TrackingOutput::LoopFilter)));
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
            toml::from_str::<RateEstimatorParams>("kind = \"tracking_loop\"\nbandwidth = 4.0")
                .is_err()
        );
        let back: RateEstimatorParams =
            toml::from_str(&toml::to_string(&tracking(33.0)).unwrap()).unwrap();
        assert_eq!(back, tracking(33.0));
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
