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

use ispkit_core::math::RAD_PER_DEG;
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use crate::angle::wrap_deg;
use crate::error::{SimError, in_range, non_negative, positive};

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

impl ConverterParams {
    /// Validates the settings for integration substeps of `h` (s); errors
    /// name `prefix.field`.
    pub fn try_build(&self, prefix: &str, h: f64) -> Result<ConverterConfig, SimError> {
        let key = |f: &str| join(prefix, f);
        let h = positive(&key("h"), h)?;
        let n = self.speed_ratio;
        if !(1..=128).contains(&n) {
            return Err(SimError::invalid(
                key("speed_ratio"),
                format!("{n} is outside the accepted range [1, 128]"),
            ));
        }
        let bits = self.bits;
        if !(8..=24).contains(&bits) {
            return Err(SimError::invalid(
                key("bits"),
                format!("{bits} is outside the accepted range [8, 24]"),
            ));
        }
        let bw = positive(&key("bandwidth_hz"), self.bandwidth_hz)?;
        let zeta = in_range(&key("damping"), self.damping, 0.3, 5.0)?;
        let velocity_lsb = non_negative(&key("velocity_lsb"), self.velocity_lsb)?;
        let max_rate = positive(&key("max_rate"), self.max_rate)?;
        let noise_lsb = non_negative(&key("noise_lsb"), self.noise_lsb)?;
        let update_hz = positive(&key("update_hz"), self.update_hz)?;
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

/// Small-signal `sin` for the phase detector: the Taylor series to `x^5`
/// where its error is below `|x|^7 / 5040` (< 2e-13 relative for `|x| <
/// 0.05`), `sin` elsewhere.
#[inline(always)]
fn detector(x: f64) -> f64 {
    if x.abs() < DETECTOR_SERIES_BOUND {
        let x2 = x * x;
        x * (1.0 - x2 / 6.0 * (1.0 - x2 / 20.0))
    } else {
        x.sin()
    }
}

/// Largest `|x|` (rad) at which [`detector`] uses its series.
const DETECTOR_SERIES_BOUND: f64 = 0.05;

/// `1.5 * 2^52`: `(x + ROUND_MAGIC) - ROUND_MAGIC` is `x` rounded to the
/// nearest whole number, ties to even, for `|x| < ROUND_MAGIC_BOUND`.
const ROUND_MAGIC: f64 = 6_755_399_441_055_744.0;

/// `2^51`, the bound of [`ROUND_MAGIC`]'s rounding.
const ROUND_MAGIC_BOUND: f64 = 2_251_799_813_685_248.0;

/// `1 / RAD_PER_DEG`, a multiplication in the converter's inner loop.
const DEG_PER_RAD: f64 = 1.0 / RAD_PER_DEG;

/// `x` rounded to the nearest whole number (ties to even) for `|x| < 2^51`,
/// by the magic-number addition (one add and one subtract, where `round` is a
/// library call without SSE4.1); larger `|x|` come back rounded to a coarser
/// grid, still finite.
#[inline(always)]
fn round_count(x: f64) -> f64 {
    if x.abs() < ROUND_MAGIC_BOUND {
        (x + ROUND_MAGIC) - ROUND_MAGIC
    } else {
        x.round()
    }
}

/// A resolver-to-digital converter with its state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Converter {
    config: ConverterConfig,
    /// Angle accumulator, el. deg.
    phi: f64,
    /// Angle counter, el. deg (a whole number of LSB).
    phi_q: f64,
    /// Velocity integrator, el. deg/s.
    v: f64,
    /// Last angle word, mechanical deg.
    last_angle: f64,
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

/// Most converters a [`ConverterGroup`] steps in lock-step (the IAG and OAG
/// converters of a campaign's batch of eight lanes).
pub const GROUP_CAPACITY: usize = 16;

/// Converters advanced together over one integration substep: each gets
/// exactly the arithmetic of its own [`Converter::advance`] (the same
/// operations in the same order, so bitwise the same state), but their
/// internal steps run in lock-step, the group's converters side by side in
/// the lanes of the vector unit. One converter's loop is a chain of
/// dependent operations (detector, integrator, accumulator, counter, and
/// back to the detector) that leaves the processor waiting on each result;
/// side by side the chains overlap.
///
/// [`ConverterGroup::push`] takes a converter with its substep's inputs (the
/// arguments of [`Converter::advance`]); the group runs when it holds
/// [`GROUP_CAPACITY`] converters and when it is dropped (or
/// [`ConverterGroup::run`]). A converter whose internal step count differs
/// from the group's first is advanced on its own at once.
#[derive(Debug)]
pub struct ConverterGroup<'a> {
    slots: [Option<&'a mut Converter>; GROUP_CAPACITY],
    /// `(theta_start_rad, theta_end_rad, z)` of each slot.
    inputs: [[f64; 3]; GROUP_CAPACITY],
    len: usize,
    steps: u32,
}

impl Default for ConverterGroup<'_> {
    fn default() -> Self {
        Self::new()
    }
}

impl<'a> ConverterGroup<'a> {
    /// An empty group.
    pub fn new() -> Self {
        ConverterGroup {
            slots: [const { None }; GROUP_CAPACITY],
            inputs: [[0.0; 3]; GROUP_CAPACITY],
            len: 0,
            steps: 0,
        }
    }

    /// Adds `converter` with the arguments of its [`Converter::advance`].
    #[inline]
    pub fn push(
        &mut self,
        converter: &'a mut Converter,
        theta_start_rad: f64,
        theta_end_rad: f64,
        z: f64,
    ) {
        let steps = converter.config.steps;
        if self.len > 0 && steps != self.steps {
            converter.advance(theta_start_rad, theta_end_rad, z);
            return;
        }
        self.steps = steps;
        if let (Some(slot), Some(inp)) =
            (self.slots.get_mut(self.len), self.inputs.get_mut(self.len))
        {
            *slot = Some(converter);
            *inp = [theta_start_rad, theta_end_rad, z];
            self.len += 1;
        }
        if self.len == GROUP_CAPACITY {
            self.run();
        }
    }

    /// Advances the converters held and empties the group.
    pub fn run(&mut self) {
        let len = self.len;
        self.len = 0;
        match len {
            0 => {}
            1 => {
                if let Some(c) = self.slots[0].take() {
                    let [a, b, z] = self.inputs[0];
                    c.advance(a, b, z);
                }
            }
            2 => self.run_n::<2>(len),
            3 | 4 => self.run_n::<4>(len),
            5..=8 => self.run_n::<8>(len),
            _ => self.run_n::<GROUP_CAPACITY>(len),
        }
    }

    /// Gathers the first `len` (at most `N`) converters into a
    /// [`LockStep`] of `N` chains (the rest padded with still copies of the
    /// first), runs it, and writes back the chains whose inputs and results
    /// are finite.
    // Chain `i` is element `i` of a dozen arrays at once.
    #[allow(clippy::needless_range_loop)]
    #[inline(always)]
    fn run_n<const N: usize>(&mut self, len: usize) {
        let mut g = LockStep::<N>::default();
        let mut valid = [false; N];
        let mut pad: Option<ConverterConfig> = None;
        for i in 0..N {
            let (cfg, state, inp) = match self.slots.get(i).and_then(|s| s.as_deref()) {
                Some(c) if i < len => (c.config, Some((c.phi, c.phi_q, c.v)), self.inputs[i]),
                _ => match pad {
                    Some(cfg) => (cfg, None, [0.0; 3]),
                    None => return,
                },
            };
            pad.get_or_insert(cfg);
            let e0 = cfg.n * inp[0] / RAD_PER_DEG;
            let e1 = cfg.n * inp[1] / RAD_PER_DEG;
            let noise = if cfg.held_noise > 0.0 {
                cfg.held_noise * inp[2]
            } else {
                0.0
            };
            g.ki_t[i] = cfg.ki * cfg.t * DEG_PER_RAD;
            g.kp_t[i] = cfg.kp * cfg.t * DEG_PER_RAD;
            g.t[i] = cfg.t;
            g.lsb[i] = cfg.lsb;
            g.inv_lsb[i] = cfg.inv_lsb;
            g.max_rate[i] = cfg.max_rate;
            match state {
                Some((phi, phi_q, v)) if e0.is_finite() && e1.is_finite() && noise.is_finite() => {
                    valid[i] = true;
                    g.e0[i] = e0;
                    g.d[i] = (e1 - e0) * cfg.inv_steps;
                    g.noise[i] = noise;
                    (g.phi[i], g.phi_q[i], g.v[i]) = (phi, phi_q, v);
                }
                // A padding chain, or one whose inputs are not finite (its
                // state is left unchanged): still at zero.
                _ => {}
            }
        }
        g.run(self.steps);
        for (i, slot) in self.slots.iter_mut().take(len).enumerate() {
            if let Some(c) = slot.take()
                && valid[i]
                && g.phi[i].is_finite()
                && g.phi_q[i].is_finite()
                && g.v[i].is_finite()
            {
                (c.phi, c.phi_q, c.v) = (g.phi[i], g.phi_q[i], g.v[i]);
            }
        }
    }
}

impl Drop for ConverterGroup<'_> {
    fn drop(&mut self) {
        self.run();
    }
}

/// `N` converter loops as arrays, chain `i` in element `i` of each.
#[derive(Debug, Clone, Copy)]
struct LockStep<const N: usize> {
    e0: [f64; N],
    d: [f64; N],
    noise: [f64; N],
    phi: [f64; N],
    phi_q: [f64; N],
    v: [f64; N],
    ki_t: [f64; N],
    kp_t: [f64; N],
    t: [f64; N],
    lsb: [f64; N],
    inv_lsb: [f64; N],
    max_rate: [f64; N],
}

impl<const N: usize> Default for LockStep<N> {
    fn default() -> Self {
        let z = [0.0; N];
        LockStep {
            e0: z,
            d: z,
            noise: z,
            phi: z,
            phi_q: z,
            v: z,
            ki_t: z,
            kp_t: z,
            t: z,
            lsb: [1.0; N],
            inv_lsb: [1.0; N],
            max_rate: [1.0; N],
        }
    }
}

impl<const N: usize> LockStep<N> {
    /// `steps` internal steps of every chain.
    fn run(&mut self, steps: u32) {
        lock_step(self, steps);
    }
}

/// The loop of [`Converter::advance`] on `N` chains side by side, compiled
/// for the baseline x86-64 and for AVX2 (no FMA: `a * b + c` rounds twice
/// in both, as in [`Converter::advance`]). Every element sees the scalar
/// loop's operations in its order; the detector's and the counter's rare
/// branches (a large phase error, a counter beyond `2^51` LSB) are taken
/// for the whole step when any chain needs them, each chain then choosing
/// its own result as the scalar code does.
// Chain `i` is element `i` of every array (the form the compiler
// vectorizes); a NaN must take the fallbacks, as in `detector` and
// `round_count`, hence `!(a < b)` rather than `a >= b`.
#[allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]
#[multiversion::multiversion(targets("x86_64+avx+avx2"))]
fn lock_step<const N: usize>(g: &mut LockStep<N>, steps: u32) {
    for j in 0..steps {
        let jf = f64::from(j);
        let mut x = [0.0; N];
        let mut s = [0.0; N];
        let mut large = false;
        for i in 0..N {
            let theta = g.e0[i] + g.d[i] * jf + g.noise[i];
            x[i] = (theta - g.phi_q[i]) * RAD_PER_DEG;
            large |= !(x[i].abs() < DETECTOR_SERIES_BOUND);
            let x2 = x[i] * x[i];
            s[i] = x[i] * (1.0 - x2 / 6.0 * (1.0 - x2 / 20.0));
        }
        if large {
            for i in 0..N {
                s[i] = detector(x[i]);
            }
        }
        let mut far = false;
        for i in 0..N {
            let v = g.v[i] + g.ki_t[i] * s[i];
            // `clamp` as a pair of selections (NaN passes, as with `clamp`).
            let v = if v < -g.max_rate[i] {
                -g.max_rate[i]
            } else {
                v
            };
            let v = if v > g.max_rate[i] { g.max_rate[i] } else { v };
            g.v[i] = v;
            g.phi[i] += g.t[i] * v + g.kp_t[i] * s[i];
            let q = g.phi[i] * g.inv_lsb[i];
            far |= !(q.abs() < ROUND_MAGIC_BOUND);
            x[i] = q;
            g.phi_q[i] = g.lsb[i] * ((q + ROUND_MAGIC) - ROUND_MAGIC);
        }
        if far {
            for i in 0..N {
                g.phi_q[i] = g.lsb[i] * round_count(x[i]);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    /// The paper platform's integration substep.
    const H: f64 = 1e-4;

    fn params(n: u32, bits: u32) -> ConverterParams {
        ConverterParams {
            speed_ratio: n,
            bits,
            velocity_lsb: 0.0,
            ..ConverterParams::default()
        }
    }

    fn build(p: &ConverterParams) -> Converter {
        Converter::new(p.try_build("p.converter", H).unwrap())
    }

    /// Runs `c` on the mechanical angle `theta(t)` (rad) for `substeps`
    /// substeps, calling `look(k, t_end, converter)` after each.
    fn drive(
        c: &mut Converter,
        theta: impl Fn(f64) -> f64,
        substeps: usize,
        rng: &mut ChaCha8Rng,
        mut look: impl FnMut(usize, f64, &mut Converter),
    ) {
        for k in 0..substeps {
            let (t0, t1) = (k as f64 * H, (k + 1) as f64 * H);
            c.advance_drawing(theta(t0), theta(t1), rng);
            look(k, t1, c);
        }
    }

    fn rng(seed: u64) -> ChaCha8Rng {
        ChaCha8Rng::seed_from_u64(seed)
    }

    #[test]
    fn gains_follow_the_data_sheet_form() {
        // The defaults: AD2S1210 at 16 bits, Ka = 92.7e3 s^-2 and t1 = 8 ms,
        // whose velocity word has its -3 dB point at 23.7 Hz, damping 1.22.
        let c = ConverterParams::default().try_build("p", H).unwrap();
        let (kp, ki) = c.gains();
        assert!((ki / 92.7e3 - 1.0).abs() < 0.01, "Ka {ki}");
        assert!((kp / ki / 8e-3 - 1.0).abs() < 0.01, "t1 {}", kp / ki);
        // 67 kHz on substeps of 0.1 ms: 7 steps each, 70 kHz run.
        assert_eq!(c.steps_per_substep(), 7);
        assert!((c.update_hz() - 70_000.0).abs() < 1e-6);
    }

    #[test]
    fn type_ii_velocity_error_to_a_constant_rate_is_zero() {
        for (bits, tol) in [(24, 1e-9), (16, 2e-4)] {
            let mut c = build(&params(1, bits));
            let rate = 200.0; // el. deg/s
            let (mut sum, mut n) = (0.0, 0);
            drive(
                &mut c,
                |t| rate * t * RAD_PER_DEG,
                40_000,
                &mut rng(1),
                |k, _, c| {
                    if k >= 20_000 {
                        sum += c.velocity_word();
                        n += 1;
                    }
                },
            );
            let err = sum / f64::from(n) - rate;
            assert!(err.abs() < tol * rate, "{bits} bits: velocity error {err}");
        }
    }

    #[test]
    fn angle_lag_to_a_constant_acceleration_is_acceleration_over_ka() {
        let mut c = build(&params(1, 24));
        let (_, ka) = c.config().gains();
        let a = 20_000.0; // el. deg/s^2
        let lag_expected = a / ka; // 0.216 el. deg
        let mut lag = 0.0;
        drive(
            &mut c,
            |t| 0.5 * a * t * t * RAD_PER_DEG,
            10_000,
            &mut rng(2),
            |_, t, c| lag = 0.5 * a * t * t - c.counter(),
        );
        // After 1 s (14 time constants of the slowest pole), the lag is the
        // closed form within the discrete loop's O(T) terms plus one LSB of
        // 24 bits.
        assert!(
            (lag / lag_expected - 1.0).abs() < 2e-3,
            "lag {lag} vs a / Ka = {lag_expected}"
        );
    }

    /// Amplitude of the velocity word's response to a rate of amplitude 1
    /// deg/s at `f` (Hz), relative to it: a least-squares fit over whole
    /// periods after 0.5 s of settling.
    fn velocity_gain(p: &ConverterParams, f: f64) -> f64 {
        let mut c = build(p);
        let w = 2.0 * std::f64::consts::PI * f;
        let amp = 1.0 / w; // el. deg, rate amplitude 1 deg/s
        let settle = (0.5 / H) as usize;
        let periods = (2.0 * f).ceil().max(4.0);
        let len = (periods / f / H).round() as usize;
        let (mut ss, mut sc, mut cc, mut ys, mut yc) = (0.0, 0.0, 0.0, 0.0, 0.0);
        drive(
            &mut c,
            |t| amp * (w * t).sin() * RAD_PER_DEG,
            settle + len,
            &mut rng(3),
            |k, t, c| {
                if k >= settle {
                    let (s, co) = (w * t).sin_cos();
                    let y = c.velocity_word();
                    ss += s * s;
                    sc += s * co;
                    cc += co * co;
                    ys += y * s;
                    yc += y * co;
                }
            },
        );
        let det = ss * cc - sc * sc;
        let a = (ys * cc - yc * sc) / det;
        let b = (yc * ss - ys * sc) / det;
        a.hypot(b)
    }

    #[test]
    fn velocity_word_minus_3db_at_the_configured_bandwidth() {
        for (bw, zeta) in [(23.7, 1.22), (100.0, std::f64::consts::FRAC_1_SQRT_2)] {
            let p = ConverterParams {
                bandwidth_hz: bw,
                damping: zeta,
                ..params(1, 24)
            };
            let g = velocity_gain(&p, bw);
            // The loop runs at 70 kHz, wn T < 0.01: the discrete loop is
            // the continuous design within 0.5 %.
            assert!(
                (g - std::f64::consts::FRAC_1_SQRT_2).abs() < 0.005,
                "bw {bw}: gain {g} at the bandwidth"
            );
            let wn = p.try_build("p", H).unwrap().natural_frequency();
            for f in [bw / 4.0, 2.0 * bw, 4.0 * bw] {
                let u = (2.0 * std::f64::consts::PI * f / wn).powi(2);
                let closed = 1.0 / ((1.0 - u).powi(2) + 4.0 * zeta * zeta * u).sqrt();
                let g = velocity_gain(&p, f);
                assert!((g / closed - 1.0).abs() < 0.01, "f {f}: {g} vs {closed}");
            }
        }
    }

    #[test]
    fn angle_word_resolution_is_360_over_n_2_to_the_bits() {
        for (n, bits) in [(1, 16), (64, 16), (32, 12)] {
            let mut c = build(&params(n, bits));
            let lsb = 360.0 / (f64::from(n) * f64::from(1u32 << bits));
            assert!((c.config().mechanical_lsb() - lsb).abs() < 1e-18);
            // A slow ramp over 40 LSB: every word a multiple of the LSB, each
            // change of the word one LSB (up, or back at a transition: the
            // counter's one-bit jitter).
            let rate = 40.0 * lsb; // mech deg/s, over 1 s
            let th = |t: f64| 0.01 + rate * t * RAD_PER_DEG;
            c.preset(th(0.0), rate);
            let mut words: Vec<f64> = Vec::new();
            let mut r = rng(4);
            for k in 0..10_000 {
                let t = k as f64 * H;
                c.advance_drawing(th(t), th(t + H), &mut r);
                let y = c.angle_word(th(t + H), 0.0);
                let q = y / lsb;
                assert!((q - q.round()).abs() < 1e-6, "{n}X {bits} bits: {y}");
                if words.last().is_none_or(|w| (w - y).abs() > 0.5 * lsb) {
                    words.push(y);
                }
            }
            let span = (words[words.len() - 1] - words[0]) / lsb;
            assert!(
                (span - 40.0).abs() <= 1.0,
                "{n}X {bits} bits: span {span} LSB"
            );
            for w in words.windows(2) {
                assert!(
                    ((w[1] - w[0]).abs() / lsb - 1.0).abs() < 1e-6,
                    "{n}X {bits} bits: step {}",
                    w[1] - w[0]
                );
            }
        }
    }

    #[test]
    fn multi_speed_angle_word_is_absolute() {
        // 64X: the electrical cycle is 5.625 deg; a mechanical angle of 100
        // deg reads 100 deg, not its place in the cycle.
        let mut c = build(&params(64, 16));
        let th = 100.0 * RAD_PER_DEG;
        c.preset(th, 0.0);
        c.advance(th, th, 0.0);
        let y = c.angle_word(th, 0.0);
        assert!((y - 100.0).abs() <= c.config().mechanical_lsb(), "{y}");
        // And wrapped into (-180, 180].
        let th = 200.0 * RAD_PER_DEG;
        c.preset(th, 0.0);
        let y = c.angle_word(th, 0.5);
        assert!((y + 159.5).abs() <= c.config().mechanical_lsb(), "{y}");
    }

    /// RMS of the velocity word (mech deg/s) at rest on 0.3 rad, front end
    /// of `noise_lsb`, over 2 s after 0.5 s.
    fn rest_velocity_rms(n: u32, noise_lsb: f64, seed: u64) -> f64 {
        let p = ConverterParams {
            noise_lsb,
            ..params(n, 16)
        };
        let mut c = build(&p);
        c.preset(0.3, 0.0);
        let (mut s2, mut m) = (0.0, 0);
        drive(
            &mut c,
            |_| 0.3,
            25_000,
            &mut rng(seed),
            |k, _, c| {
                if k >= 5_000 {
                    s2 += c.velocity_word().powi(2);
                    m += 1;
                }
            },
        );
        (s2 / f64::from(m)).sqrt()
    }

    #[test]
    fn velocity_noise_falls_by_the_speed_ratio() {
        // The front end's noise is in electrical LSB: an nX resolver divides
        // the velocity noise by n in mechanical deg/s. Measured on different
        // draws at 20 LSB (where the noise, not the counter's place within an
        // LSB, sets it: at 1 to 3 LSB the measured rms moves by up to a factor
        // 2 with that place, measured), 3 %.
        let one = rest_velocity_rms(1, 20.0, 5);
        assert!(one > 0.0);
        for n in [32, 64] {
            let many = rest_velocity_rms(n, 20.0, 6);
            let ratio = one / many;
            assert!(
                (ratio / f64::from(n) - 1.0).abs() < 0.03,
                "{n}X: ratio {ratio}"
            );
        }
        // Closed form at 1X: white noise of variance sigma^2 at rate fs
        // (one-sided density 2 sigma^2 / fs) through the angle-to-velocity
        // response ki s / (s^2 + kp s + ki), whose squared gain integrates to
        // ki^2 / (4 kp) Hz: variance sigma^2 ki^2 / (2 kp fs). 3 %.
        let c = ConverterParams {
            noise_lsb: 20.0,
            ..params(1, 16)
        }
        .try_build("p", H)
        .unwrap();
        let (kp, ki) = c.gains();
        let sigma = 20.0 * c.lsb();
        let closed = sigma * (ki * ki / (2.0 * kp * c.update_hz())).sqrt();
        assert!((one / closed - 1.0).abs() < 0.03, "{one} vs {closed}");
    }

    #[test]
    fn settled_angle_noise_matches_the_loop() {
        // 100 LSB at 24 bits: the word's own quantization (LSB / sqrt 12)
        // is 1 % of the filtered noise.
        let p = ConverterParams {
            noise_lsb: 100.0,
            ..params(1, 24)
        };
        let cfg = p.try_build("p", H).unwrap();
        let mut c = Converter::new(cfg);
        c.preset(0.0, 0.0);
        let (mut s2, mut m) = (0.0, 0);
        drive(
            &mut c,
            |_| 0.0,
            105_000,
            &mut rng(7),
            |k, _, c| {
                if k >= 5_000 && k % 10 == 0 {
                    s2 += c.angle_word(0.0, 0.0).powi(2);
                    m += 1;
                }
            },
        );
        let rms = (s2 / f64::from(m)).sqrt();
        let expected = cfg.settled_angle_noise();
        assert!((rms / expected - 1.0).abs() < 0.03, "{rms} vs {expected}");
    }

    #[test]
    fn validation_names_the_key() {
        let cases: [(&str, ConverterParams); 9] = [
            (
                "speed_ratio",
                ConverterParams {
                    speed_ratio: 0,
                    ..Default::default()
                },
            ),
            (
                "speed_ratio",
                ConverterParams {
                    speed_ratio: 129,
                    ..Default::default()
                },
            ),
            (
                "bits",
                ConverterParams {
                    bits: 7,
                    ..Default::default()
                },
            ),
            (
                "bandwidth_hz",
                ConverterParams {
                    bandwidth_hz: -1.0,
                    ..Default::default()
                },
            ),
            (
                "damping",
                ConverterParams {
                    damping: 0.1,
                    ..Default::default()
                },
            ),
            (
                "velocity_lsb",
                ConverterParams {
                    velocity_lsb: f64::NAN,
                    ..Default::default()
                },
            ),
            (
                "max_rate",
                ConverterParams {
                    max_rate: 0.0,
                    ..Default::default()
                },
            ),
            (
                "noise_lsb",
                ConverterParams {
                    noise_lsb: -1.0,
                    ..Default::default()
                },
            ),
            (
                "update_hz",
                ConverterParams {
                    update_hz: 1e9,
                    ..Default::default()
                },
            ),
        ];
        for (key, p) in cases {
            let e = p
                .try_build("sensors.iag_resolver.converter", H)
                .unwrap_err();
            let s = e.to_string();
            assert!(
                s.starts_with(&format!("`sensors.iag_resolver.converter.{key}`")),
                "{key}: {s}"
            );
        }
        // A 200 Hz loop stepped at 10 kHz: too coarse for the design.
        let e = ConverterParams {
            bandwidth_hz: 200.0,
            update_hz: 2000.0,
            ..Default::default()
        }
        .try_build("p", H)
        .unwrap_err();
        assert!(e.to_string().contains("use at least"), "{e}");
        let e = ConverterParams {
            bits: 30,
            ..Default::default()
        }
        .try_build("p", H)
        .unwrap_err();
        assert!(e.to_string().contains("[8, 24]"), "{e}");
    }

    #[test]
    fn non_finite_inputs_never_make_a_non_finite_reading() {
        let p = ConverterParams {
            speed_ratio: 64,
            noise_lsb: 1.0,
            ..ConverterParams::default()
        };
        let mut c = build(&p);
        c.preset(0.01, 1.0);
        c.advance(0.01, 0.0101, 0.3);
        let (a, v) = (c.angle_word(0.0101, 0.0), c.velocity_word());
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            c.advance(bad, 0.0101, 0.0);
            c.advance(0.0101, bad, 0.0);
            c.advance(0.0101, 0.0101, bad);
            c.advance(1e308, 0.0101, 0.0); // overflows at 64X
            assert!(c.angle_word(bad, 0.0).is_finite());
            assert!(c.angle_word(1e308, 0.0).is_finite());
            assert!(c.velocity_word().is_finite());
        }
        // The state held: the words are those before.
        assert_eq!(c.velocity_word().to_bits(), v.to_bits());
        assert_eq!(c.angle_word(0.0101, 0.0).to_bits(), a.to_bits());
        c.preset(f64::NAN, 1.0);
        assert_eq!(c.velocity_word().to_bits(), v.to_bits());
    }

    /// A converter's state, bit for bit.
    fn bits(c: &Converter) -> [u64; 3] {
        [c.phi.to_bits(), c.phi_q.to_bits(), c.v.to_bits()]
    }

    #[test]
    fn a_group_gives_each_converter_the_bits_of_its_own_advance() {
        // Members of every kind: noisy 64X, noise-free 1X at 24 bits, a
        // 12-bit one, one at another internal rate (a different step count:
        // advanced on its own), one far from lock (the detector's `sin`),
        // one whose counter is beyond 2^51 LSB (the counter's `round`), and
        // non-finite inputs; groups of 1 to 37 (every lock-step width, the
        // capacity's flush and its remainder).
        let kinds = [
            ConverterParams {
                speed_ratio: 64,
                noise_lsb: 6.0,
                ..ConverterParams::default()
            },
            params(1, 24),
            ConverterParams {
                noise_lsb: 1.0,
                ..params(7, 12)
            },
            ConverterParams {
                update_hz: 40_000.0,
                ..params(3, 16)
            },
        ];
        let mut r = rng(11);
        for len in 1..=37usize {
            let mut alone: Vec<Converter> = (0..len)
                .map(|i| {
                    let mut c = build(&kinds[i % kinds.len()]);
                    let th = 0.1 * i as f64;
                    match i % 5 {
                        // Far from lock: 0.2 rad of phase error at 1X.
                        3 => c.preset(th + 0.2, 0.0),
                        // Beyond 2^51 counts of 24 bits (4.8e10 el. deg).
                        4 if i % kinds.len() == 1 => c.preset(1e9, 0.0),
                        _ => c.preset(th, 30.0),
                    }
                    c
                })
                .collect();
            if len > 8 {
                // Member 8 (64X) starts 0.2 rad off its input: 12.8 el. rad of
                // phase error, far beyond the detector's series.
                let c = &alone[8];
                let err =
                    (c.config().speed_ratio() * 0.8 / RAD_PER_DEG - c.counter()) * RAD_PER_DEG;
                assert!(err.abs() > 100.0 * DETECTOR_SERIES_BOUND, "{err}");
            }
            let mut grouped = alone.clone();
            for k in 0..40 {
                let inputs: Vec<[f64; 3]> = (0..len)
                    .map(|i| {
                        let th = if i % 5 == 4 && i % kinds.len() == 1 {
                            1e9
                        } else {
                            0.1 * i as f64
                        };
                        let a = th + 1e-4 * k as f64;
                        let b = a + 1e-4;
                        let z: f64 = StandardNormal.sample(&mut r);
                        match (i + k) % 23 {
                            0 => [f64::NAN, b, z],
                            1 => [a, f64::INFINITY, z],
                            2 => [a, b, f64::NAN],
                            _ => [a, b, z],
                        }
                    })
                    .collect();
                for (c, [a, b, z]) in alone.iter_mut().zip(&inputs) {
                    c.advance(*a, *b, *z);
                }
                let mut g = ConverterGroup::new();
                for (c, [a, b, z]) in grouped.iter_mut().zip(&inputs) {
                    g.push(c, *a, *b, *z);
                }
                drop(g);
                for (i, (x, y)) in alone.iter().zip(&grouped).enumerate() {
                    assert_eq!(bits(x), bits(y), "group of {len}, member {i}, substep {k}");
                }
            }
            // The big member stayed beyond 2^51 counts: the counter's
            // fallback ran in every step.
            if len > 9 {
                assert!(alone[9].counter() * alone[9].config().inv_lsb > ROUND_MAGIC_BOUND);
            }
        }
    }

    proptest! {
        #[test]
        fn readings_stay_finite_and_bounded(
            angles in proptest::collection::vec((any::<f64>(), any::<f64>(), any::<f64>()), 1..40),
            n in 1u32..=128,
            bits in 8u32..=24,
            seed in any::<u64>(),
        ) {
            let p = ConverterParams {
                speed_ratio: n,
                bits,
                noise_lsb: 2.0,
                ..ConverterParams::default()
            };
            let mut c = Converter::new(p.try_build("p", H).unwrap());
            let mut r = rng(seed);
            let vmax = p.max_rate / f64::from(n) + p.velocity_lsb;
            for (a, b, read) in angles {
                c.advance_drawing(a, b, &mut r);
                let y = c.angle_word(read, 0.0);
                prop_assert!(y.is_finite() && y > -180.0 && y <= 180.0, "{y}");
                let v = c.velocity_word();
                prop_assert!(v.is_finite() && v.abs() <= vmax, "{v}");
            }
        }
    }
}
