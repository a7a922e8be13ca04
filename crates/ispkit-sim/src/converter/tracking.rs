//! One tracking converter: the type-II loop's internal steps over a substep,
//! its angle and velocity words.

use ispkit_core::math::RAD_PER_DEG;
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

use super::ConverterConfig;
use crate::angle::wrap_deg;

/// Small-signal `sin` for the phase detector: the Taylor series to `x^5`
/// where its error is below `|x|^7 / 5040` (< 2e-13 relative for `|x| <
/// 0.05`), `sin` elsewhere.
#[inline(always)]
pub(super) fn detector(x: f64) -> f64 {
    if x.abs() < DETECTOR_SERIES_BOUND {
        let x2 = x * x;
        x * (1.0 - x2 / 6.0 * (1.0 - x2 / 20.0))
    } else {
        x.sin()
    }
}

/// Largest `|x|` (rad) at which [`detector`] uses its series.
pub(super) const DETECTOR_SERIES_BOUND: f64 = 0.05;

/// `1.5 * 2^52`: `(x + ROUND_MAGIC) - ROUND_MAGIC` is `x` rounded to the
/// nearest whole number, ties to even, for `|x| < ROUND_MAGIC_BOUND`.
pub(super) const ROUND_MAGIC: f64 = 6_755_399_441_055_744.0;

/// `2^51`, the bound of [`ROUND_MAGIC`]'s rounding.
pub(super) const ROUND_MAGIC_BOUND: f64 = 2_251_799_813_685_248.0;

/// `1 / RAD_PER_DEG`, a multiplication in the converter's inner loop.
pub(super) const DEG_PER_RAD: f64 = 1.0 / RAD_PER_DEG;

/// `x` rounded to the nearest whole number (ties to even) for `|x| < 2^51`,
/// by the magic-number addition (one add and one subtract, where `round` is a
/// library call without SSE4.1); larger `|x|` come back rounded to a coarser
/// grid, still finite.
#[inline(always)]
pub(super) fn round_count(x: f64) -> f64 {
    if x.abs() < ROUND_MAGIC_BOUND {
        (x + ROUND_MAGIC) - ROUND_MAGIC
    } else {
        x.round()
    }
}

/// A resolver-to-digital converter with its state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Converter {
    pub(super) config: ConverterConfig,
    /// Angle accumulator, el. deg.
    pub(super) phi: f64,
    /// Angle counter, el. deg (a whole number of LSB).
    pub(super) phi_q: f64,
    /// Velocity integrator, el. deg/s.
    pub(super) v: f64,
    /// Last angle word, mechanical deg.
    pub(super) last_angle: f64,
}

impl Converter {
    /// A converter at rest on angle 0.
    pub fn new(config: ConverterConfig) -> Self {
        Converter {
            config,
            phi: 0.0,
            phi_q: 0.0,
            v: 0.0,
            last_angle: 0.0,
        }
    }

    /// Starts locked on the mechanical angle `angle_rad` (rad) turning at
    /// `rate_deg_s` (mechanical deg/s). Non-finite values are ignored.
    pub fn preset(&mut self, angle_rad: f64, rate_deg_s: f64) {
        let c = &self.config;
        let phi = c.n * angle_rad / RAD_PER_DEG;
        let v = c.n * rate_deg_s;
        if phi.is_finite() && v.is_finite() {
            self.phi = phi;
            self.phi_q = c.lsb * (phi * c.inv_lsb).round();
            self.v = v.clamp(-c.max_rate, c.max_rate);
        }
    }

    /// One integration substep: the true mechanical angle at its start and
    /// end (rad) and a standard normal draw `z` for the front-end noise
    /// (ignored when noise-free). A non-finite angle or draw leaves the state
    /// unchanged.
    #[inline(always)]
    pub fn advance(&mut self, theta_start_rad: f64, theta_end_rad: f64, z: f64) {
        let c = self.config;
        let e0 = c.n * theta_start_rad / RAD_PER_DEG;
        let e1 = c.n * theta_end_rad / RAD_PER_DEG;
        let noise = if c.held_noise > 0.0 {
            c.held_noise * z
        } else {
            0.0
        };
        if !(e0.is_finite() && e1.is_finite() && noise.is_finite()) {
            return;
        }
        let d = (e1 - e0) * c.inv_steps;
        // The detector's output in el. deg, folded into the gains.
        let (ki_t, kp_t) = (c.ki * c.t * DEG_PER_RAD, c.kp * c.t * DEG_PER_RAD);
        let (mut phi, mut phi_q, mut v) = (self.phi, self.phi_q, self.v);
        for j in 0..c.steps {
            let theta = e0 + d * f64::from(j) + noise;
            let s = detector((theta - phi_q) * RAD_PER_DEG);
            v = (v + ki_t * s).clamp(-c.max_rate, c.max_rate);
            phi += c.t * v + kp_t * s;
            phi_q = c.lsb * round_count(phi * c.inv_lsb);
        }
        if phi.is_finite() && phi_q.is_finite() && v.is_finite() {
            (self.phi, self.phi_q, self.v) = (phi, phi_q, v);
        }
    }

    /// [`Converter::advance`] with the noise drawn from `rng`: exactly one
    /// standard normal number when the front end is noisy (whether or not the
    /// angles are finite), none otherwise.
    #[inline(always)]
    pub fn advance_drawing<R: Rng + ?Sized>(
        &mut self,
        theta_start_rad: f64,
        theta_end_rad: f64,
        rng: &mut R,
    ) {
        let z = self.draw_noise(rng);
        self.advance(theta_start_rad, theta_end_rad, z);
    }

    /// The standard normal draw [`Converter::advance`] takes as `z`, as
    /// [`Converter::advance_drawing`] draws it: exactly one number from `rng`
    /// when the front end is noisy, none (and 0) otherwise.
    #[inline(always)]
    pub fn draw_noise<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        if self.config.held_noise > 0.0 {
            <StandardNormal as Distribution<f64>>::sample(&StandardNormal, rng)
        } else {
            0.0
        }
    }

    /// The angle word, mechanical deg in `(-180, 180]`, plus `offset_deg`:
    /// the counter divided by `n`, in the electrical cycle of the true angle
    /// `theta_rad` (rad; the coarse channel's part). A non-finite result
    /// repeats the last word.
    #[inline]
    pub fn angle_word(&mut self, theta_rad: f64, offset_deg: f64) -> f64 {
        let c = &self.config;
        let theta_e = c.n * theta_rad / RAD_PER_DEG;
        let cycles = ((theta_e - self.phi_q) / 360.0).round();
        let mut y = (self.phi_q + 360.0 * cycles) / c.n;
        if offset_deg != 0.0 {
            y += offset_deg;
        }
        if y.is_finite() {
            self.last_angle = wrap_deg(y);
        }
        self.last_angle
    }

    /// The velocity word, mechanical deg/s: the integrator quantized to the
    /// velocity LSB (nearest), divided by `n`.
    #[inline]
    pub fn velocity_word(&self) -> f64 {
        let c = &self.config;
        let v = if c.velocity_lsb > 0.0 {
            (self.v / c.velocity_lsb).round() * c.velocity_lsb
        } else {
            self.v
        };
        v / c.n
    }

    /// The angle counter, electrical deg (unwrapped).
    pub fn counter(&self) -> f64 {
        self.phi_q
    }

    /// The velocity integrator, electrical deg/s (unquantized).
    pub fn integrator(&self) -> f64 {
        self.v
    }

    /// Back to rest on angle 0.
    pub fn reset(&mut self) {
        *self = Converter::new(self.config);
    }

    /// The settings.
    pub fn config(&self) -> &ConverterConfig {
        &self.config
    }
}
