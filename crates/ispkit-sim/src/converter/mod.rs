//! The resolver-to-digital converter (RDC): a type-II tracking loop that
//! follows the resolver's analog electrical angle at its own internal rate,
//! inside the plant integration, and gives the controller an angle word and a
//! velocity word.
//!
//! # The loop
//!
//! With `theta_e = n theta` the electrical angle of a resolver of speed ratio
//! `n` (deg), `phi` the converter's angle accumulator, `phi_q` its angle
//! counter (the accumulator quantized to `LSB = 360 / 2^bits` electrical
//! degrees) and `T` the internal step, every internal step does
//!
//! ```text
//! e      = sin(theta_e + noise - phi_q)                 phase detector (rad, used as deg below)
//! v     <- clamp(v + ki T e, ±max_rate)                  velocity integrator, el. deg/s
//! phi   <- phi + T (v + kp e)                            angle accumulator (lead kp), el. deg
//! phi_q  = LSB round(phi / LSB)                          angle counter
//! kp = 2 zeta wn,  ki = wn^2
//! ```
//!
//! in the form of converter data sheets, `G(s) = Ka (1 + s t1) / s^2` with
//! `Ka = ki` (the acceleration constant, 1/s^2) and `t1 = kp / ki`. Type II:
//! zero velocity error to a constant rate; a constant acceleration `a`
//! (el. deg/s^2) leaves the angle lagging by `a / Ka`.
//!
//! `bandwidth_hz` is the -3 dB frequency of the velocity word's response to the
//! true rate, `wn^2 / (s^2 + 2 zeta wn s + wn^2)`: `wn = 2 pi bandwidth_hz / r`
//! with `r = sqrt(a + sqrt(a^2 + 1))`, `a = 1 - 2 zeta^2` (`r = 1` at `zeta =
//! 1/sqrt 2`).
//!
//! # Timing
//!
//! The plant calls [`Converter::advance`] once per integration substep of
//! `h` with the true angle at the substep's start and end; the converter makes
//! `m = ceil(h update_hz)` internal steps of `T = h / m` over it, the angle
//! interpolated linearly (at each internal step's start). The controller reads
//! the words at the start of each control period ([`Converter::angle_word`],
//! [`Converter::velocity_word`]).
//!
//! # Noise
//!
//! The resolver + converter front end adds a white angle noise of `noise_lsb`
//! electrical LSB rms per converter sample. Drawing one number per internal
//! step would cost `m` draws per substep; one draw per substep, held over its
//! `m` steps with the standard deviation divided by `sqrt(m)`, has the same
//! spectral density below `1 / (2 h)` (5 kHz at `h = 0.1 ms`), far above the
//! loop's bandwidth, which is all the loop passes.
//!
//! # Multi-speed resolvers
//!
//! An `n`X resolver is absolute only within one electrical cycle (`360 / n`
//! mechanical degrees). Multi-speed transducers carry a 1X (coarse) winding
//! read by a second converter, and the coarse/fine combination selects the
//! cycle. That combination is modelled as exact: the angle word is `(phi_q +
//! 360 k) / n` with `k` the whole number of electrical cycles nearest to `n
//! theta - phi_q`, the absolute mechanical angle at the fine converter's
//! resolution `360 / (n 2^bits)`.
//!
//! # Units
//!
//! Settings and state in electrical degrees (as data sheets give them);
//! words out in mechanical degrees and deg/s (divided by `n`); true angles in
//! rad.

use serde::{Deserialize, Serialize};

use ispkit_core::Range;

use crate::error::{SimError, check, positive};

const TWO_PI: f64 = 2.0 * std::f64::consts::PI;

/// Largest number of internal steps per integration substep.
const MAX_STEPS_PER_SUBSTEP: f64 = 4096.0;

/// Largest `wn T` accepted: the Euler-discretized loop then follows its
/// continuous design within 0.5 % (a converter's loop runs hundreds of times
/// faster than its bandwidth).
const MAX_WN_T: f64 = 0.05;

fn join(prefix: &str, field: &str) -> String {
    if prefix.is_empty() {
        field.to_owned()
    } else {
        format!("{prefix}.{field}")
    }
}

fn default_speed_ratio() -> u32 {
    1
}

fn default_bits() -> u32 {
    16
}

fn default_bandwidth() -> f64 {
    // AD2S1210 at 16 bits (Ka = 92.7e3 s^-2, t1 = 8 ms): the velocity word's
    // -3 dB point.
    23.7
}

fn default_damping() -> f64 {
    1.22
}

fn default_velocity_lsb() -> f64 {
    // 16-bit two's-complement velocity word over ±125 rps (AD2S1210 at 16 bits,
    // 8.192 MHz): 125 rps / 2^15 = 1.373 el. deg/s.
    125.0 * 360.0 / 32768.0
}

fn default_max_rate() -> f64 {
    // 125 rps, el. deg/s.
    125.0 * 360.0
}

fn default_update_hz() -> f64 {
    // DDC RDC-19220 class: the loop samples at 67 kHz (R_CLK = 30 kOhm).
    67_000.0
}

/// Settings of a resolver-to-digital converter (the module doc gives the
/// loop); electrical degrees unless stated. The defaults are a 16-bit
/// converter of the AD2S1210 class on a 1X resolver, noise-free.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct ConverterParams {
    /// Speed ratio `n` of the resolver, electrical cycles per turn: 1 (1X)
    /// to 128 (32 and 64 for multi-speed resolvers); the mechanical
    /// resolution is `360 / (n 2^bits)` deg.
    #[serde(default = "default_speed_ratio")]
    pub speed_ratio: u32,
    /// Converter resolution, bits per electrical cycle, 8 to 24 (10 to 16
    /// typical of converters).
    #[serde(default = "default_bits")]
    pub bits: u32,
    /// -3 dB bandwidth of the velocity word to the true rate, Hz.
    #[serde(default = "default_bandwidth")]
    pub bandwidth_hz: f64,
    /// Damping ratio of the loop's poles, in `[0.3, 5]`.
    #[serde(default = "default_damping")]
    pub damping: f64,
    /// Velocity word LSB, electrical deg/s; 0 = not quantized.
    #[serde(default = "default_velocity_lsb")]
    pub velocity_lsb: f64,
    /// Maximum tracking rate, electrical deg/s: the velocity integrator (and
    /// word) saturate there.
    #[serde(default = "default_max_rate")]
    pub max_rate: f64,
    /// White angle noise of the resolver and converter front end, electrical
    /// LSB rms per converter sample, 0 or more.
    #[serde(default)]
    pub noise_lsb: f64,
    /// The converter's internal update rate, Hz.
    #[serde(default = "default_update_hz")]
    pub update_hz: f64,
}

impl Default for ConverterParams {
    fn default() -> Self {
        ConverterParams {
            speed_ratio: default_speed_ratio(),
            bits: default_bits(),
            bandwidth_hz: default_bandwidth(),
            damping: default_damping(),
            velocity_lsb: default_velocity_lsb(),
            max_rate: default_max_rate(),
            noise_lsb: 0.0,
            update_hz: default_update_hz(),
        }
    }
}

/// `omega_3dB / omega_n` of `wn^2 / (s^2 + 2 zeta wn s + wn^2)`.
fn bandwidth_ratio(zeta: f64) -> f64 {
    let a = 1.0 - 2.0 * zeta * zeta;
    (a + (a * a + 1.0).sqrt()).sqrt()
}

/// Accepted `speed_ratio`.
pub const SPEED_RATIO_RANGE: Range = Range::integers(1.0, 128.0);
/// Accepted `bits`.
pub const BITS_RANGE: Range = Range::integers(8.0, 24.0);
/// Accepted `bandwidth_hz`.
pub const BANDWIDTH_HZ_RANGE: Range = Range::POSITIVE;
/// Accepted `damping`.
pub const DAMPING_RANGE: Range = Range::closed(0.3, 5.0);
/// Accepted `velocity_lsb`.
pub const VELOCITY_LSB_RANGE: Range = Range::NON_NEGATIVE;
/// Accepted `max_rate`.
pub const MAX_RATE_RANGE: Range = Range::POSITIVE;
/// Accepted `noise_lsb`.
pub const NOISE_LSB_RANGE: Range = Range::NON_NEGATIVE;
/// Accepted `update_hz` (it must also step the loop stably).
pub const UPDATE_HZ_RANGE: Range = Range::POSITIVE;

impl ConverterParams {
    /// Validates the settings for integration substeps of `h` (s); errors
    /// name `prefix.field`.
    pub fn try_build(&self, prefix: &str, h: f64) -> Result<ConverterConfig, SimError> {
        let key = |f: &str| join(prefix, f);
        let h = positive(&key("h"), h)?;
        let n = self.speed_ratio;
        check(&key("speed_ratio"), f64::from(n), SPEED_RATIO_RANGE)?;
        let bits = self.bits;
        check(&key("bits"), f64::from(bits), BITS_RANGE)?;
        let bw = check(&key("bandwidth_hz"), self.bandwidth_hz, BANDWIDTH_HZ_RANGE)?;
        let zeta = check(&key("damping"), self.damping, DAMPING_RANGE)?;
        let velocity_lsb = check(&key("velocity_lsb"), self.velocity_lsb, VELOCITY_LSB_RANGE)?;
        let max_rate = check(&key("max_rate"), self.max_rate, MAX_RATE_RANGE)?;
        let noise_lsb = check(&key("noise_lsb"), self.noise_lsb, NOISE_LSB_RANGE)?;
        let update_hz = check(&key("update_hz"), self.update_hz, UPDATE_HZ_RANGE)?;
        let wn = TWO_PI * bw / bandwidth_ratio(zeta);
        let steps = (h * update_hz).ceil().max(1.0);
        if steps > MAX_STEPS_PER_SUBSTEP {
            return Err(SimError::invalid(
                key("update_hz"),
                format!(
                    "{update_hz} Hz needs {steps} steps per integration substep of {h} s: \
                     at most {MAX_STEPS_PER_SUBSTEP} are accepted"
                ),
            ));
        }
        let t = h / steps;
        if wn * t > MAX_WN_T {
            return Err(SimError::invalid(
                key("update_hz"),
                format!(
                    "{update_hz} Hz is too slow for a {bw} Hz loop (wn T = {:.4} > {MAX_WN_T}): \
                     use at least {:.0} Hz",
                    wn * t,
                    wn / MAX_WN_T
                ),
            ));
        }
        let lsb = 360.0 / f64::from(1u32 << bits);
        let n = f64::from(n);
        Ok(ConverterConfig {
            n,
            lsb,
            inv_lsb: f64::from(1u32 << bits) / 360.0,
            kp: 2.0 * zeta * wn,
            ki: wn * wn,
            wn,
            zeta,
            velocity_lsb,
            max_rate,
            steps: steps as u32,
            t,
            inv_steps: 1.0 / steps,
            held_noise: noise_lsb * lsb / steps.sqrt(),
            noise_lsb,
            update_hz: steps / h,
        })
    }
}

/// Validated converter settings, shared by any number of [`Converter`]s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConverterConfig {
    n: f64,
    lsb: f64,
    inv_lsb: f64,
    kp: f64,
    ki: f64,
    wn: f64,
    zeta: f64,
    velocity_lsb: f64,
    max_rate: f64,
    steps: u32,
    t: f64,
    inv_steps: f64,
    /// Standard deviation of the noise draw held over a substep, el. deg.
    held_noise: f64,
    noise_lsb: f64,
    update_hz: f64,
}

impl ConverterConfig {
    /// Speed ratio `n`.
    pub fn speed_ratio(&self) -> f64 {
        self.n
    }

    /// Angle counter LSB, electrical deg (`360 / 2^bits`).
    pub fn lsb(&self) -> f64 {
        self.lsb
    }

    /// Angle word resolution, mechanical deg (`360 / (n 2^bits)`).
    pub fn mechanical_lsb(&self) -> f64 {
        self.lsb / self.n
    }

    /// Loop gains `(kp, ki)`, 1/s and 1/s^2; `ki` is the acceleration
    /// constant `Ka`.
    pub fn gains(&self) -> (f64, f64) {
        (self.kp, self.ki)
    }

    /// Natural frequency `wn`, rad/s.
    pub fn natural_frequency(&self) -> f64 {
        self.wn
    }

    /// Damping ratio.
    pub fn damping(&self) -> f64 {
        self.zeta
    }

    /// Internal steps per integration substep.
    pub fn steps_per_substep(&self) -> u32 {
        self.steps
    }

    /// The internal update rate actually run, `m / h`, Hz.
    pub fn update_hz(&self) -> f64 {
        self.update_hz
    }

    /// True when the front end adds noise (one normal draw per substep).
    pub fn is_noisy(&self) -> bool {
        self.held_noise > 0.0
    }

    /// Front-end noise, electrical LSB rms per sample.
    pub fn noise_lsb(&self) -> f64 {
        self.noise_lsb
    }

    /// Noise-equivalent bandwidth of the angle word, one-sided, Hz:
    /// `wn / 2 (zeta + 1 / (4 zeta))` of `(kp s + ki) / (s^2 + kp s + ki)`.
    pub fn angle_noise_bandwidth(&self) -> f64 {
        0.5 * self.wn * (self.zeta + 0.25 / self.zeta)
    }

    /// The angle word's noise, mechanical deg rms, for a converter settled on
    /// a still angle: the front end's white noise (density `2 sigma^2 /
    /// update_hz`) through the loop's noise bandwidth `B`: `sigma sqrt(2 B /
    /// update_hz) / n`.
    pub fn settled_angle_noise(&self) -> f64 {
        let sigma = self.noise_lsb * self.lsb;
        sigma * (2.0 * self.angle_noise_bandwidth() / self.update_hz).sqrt() / self.n
    }
}

mod group;
#[cfg(test)]
mod tests;
mod tracking;

pub use group::{ConverterGroup, GROUP_CAPACITY};
pub use tracking::Converter;
