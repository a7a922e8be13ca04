//! Carrier turbulence: the angular rate of the carrier (the turntable that
//! moves the platform) about its axes, `w_B` of Eq. (14), and the angles of
//! the two elevation gimbals.
//!
//! # The paper's turbulence
//!
//! The paper's turntable is driven by a *position* signal of 3 deg at 1/6 Hz
//! (Section II.B, IV.F). Its rate has the amplitude
//! `3 deg · 2π / 6 s = π deg/s`, so the carrier rate is a sine of π deg/s at
//! 1/6 Hz, which is how the paper states it in Section III.D ("velocity with
//! π °/s, 1/6 Hz") and how CB-1 defines it: `omega(t) = A sin(2π f t)`,
//! `A = π deg/s`, `f = 1/6 Hz`. That is [`ProfileParams::cb1`], the default yaw
//! profile of [`CarrierParams`]. (The rate of a position `3° sin` is a `cos`;
//! the phase does not change an isolation figure, which compares maxima.)
//!
//! # Evaluating at the RK4 stage times
//!
//! The simulator integrates the plant with classic RK4 at `N` substeps of
//! length `h` per control period and needs the rate at the `2N + 1` stage
//! times `t0 + j h/2`. [`Profile::fill_stages`] writes them all at once: a sine
//! is evaluated exactly at `t0` (one `sin` and one `cos`) and advanced by a
//! rotation through the angle `ω h/2` (two multiplications and an addition per
//! value and component), so errors never accumulate beyond one period; a
//! recorded profile walks a cursor through its samples. The value at `t0` is
//! bit-identical to [`Profile::rate`]; the inner values agree with it to about
//! `1e-15` of the amplitude.
//!
//! # CB-1 exactness
//!
//! For a [`ProfileParams::Sine`] with `phase_deg = 0`, [`Profile::rate`]
//! computes `(A · D2R) · sin(((2 · π) · f) · t)` in exactly that order (`A` in
//! deg/s, `D2R = π/180`), which is CB-1's `omega(t)` bit for bit when `t` is
//! computed the same way (for example `k as f64 * ts`).
//!
//! Units: scenario-facing parameters in deg/s, deg and Hz; the built profiles
//! in rad/s, rad and s.

use std::f64::consts::{FRAC_PI_2, PI, TAU};
use std::path::{Path, PathBuf};

use ispkit_core::math::{cos, deg_to_rad, sin};

use crate::error::{SimError, finite, non_negative};
use crate::table::Table;

/// Amplitude of the CB-1 (and paper) turbulence rate, deg/s: `3° · 2π/6 s = π deg/s`.
pub const CB1_AMPLITUDE: f64 = PI;
/// Frequency of the CB-1 (and paper) turbulence, Hz.
pub const CB1_FREQUENCY_HZ: f64 = 1.0 / 6.0;

fn key(prefix: &str, field: &str) -> String {
    if prefix.is_empty() {
        field.to_owned()
    } else {
        format!("{prefix}.{field}")
    }
}

fn cb1_amplitude() -> f64 {
    CB1_AMPLITUDE
}
fn cb1_frequency() -> f64 {
    CB1_FREQUENCY_HZ
}
fn one() -> f64 {
    1.0
}
fn default_time_column() -> String {
    "time".to_owned()
}
fn default_rate_column() -> String {
    "rate".to_owned()
}

/// One sine of a multisine: `amplitude · sin(2π f t + phase)`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields, default)]
pub struct SineComponent {
    /// Amplitude of the rate, deg/s (any finite value).
    pub amplitude: f64,
    /// Frequency, Hz (finite, 0 or greater; 0 gives the constant `amplitude · sin(phase)`).
    pub frequency_hz: f64,
    /// Phase at `t = 0`, deg.
    pub phase_deg: f64,
}

impl Default for SineComponent {
    /// The CB-1 sine: π deg/s at 1/6 Hz, phase 0.
    fn default() -> Self {
        SineComponent {
            amplitude: CB1_AMPLITUDE,
            frequency_hz: CB1_FREQUENCY_HZ,
            phase_deg: 0.0,
        }
    }
}

impl SineComponent {
    fn try_build(&self, prefix: &str) -> Result<Sine, SimError> {
        let amplitude = finite(&key(prefix, "amplitude"), self.amplitude)?;
        let f = non_negative(&key(prefix, "frequency_hz"), self.frequency_hz)?;
        let phase = finite(&key(prefix, "phase_deg"), self.phase_deg)?;
        // `2.0 * PI * f` first, so that `omega * t` is CB-1's `2 pi f t` bit for bit.
        Ok(Sine::new(
            deg_to_rad(amplitude),
            2.0 * PI * f,
            deg_to_rad(phase),
        ))
    }
}

/// A rate profile about one carrier axis, as set in a scenario (rates in deg/s).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ProfileParams {
    /// No motion about this axis.
    Zero,
    /// `amplitude · sin(2π f t + phase)`; every key defaults to the CB-1 sine.
    Sine {
        /// Amplitude of the rate, deg/s (any finite value). Default π.
        #[serde(default = "cb1_amplitude")]
        amplitude: f64,
        /// Frequency, Hz (finite, 0 or greater). Default 1/6.
        #[serde(default = "cb1_frequency")]
        frequency_hz: f64,
        /// Phase at `t = 0`, deg. Default 0.
        #[serde(default)]
        phase_deg: f64,
    },
    /// A sum of sines (an empty list is no motion).
    Multisine {
        /// The sines that are added.
        #[serde(default)]
        components: Vec<SineComponent>,
    },
    /// A rate recorded in a CSV file, linearly interpolated between samples.
    ///
    /// Before the first and after the last sample the end values are held,
    /// unless `repeat`: then the record repeats with period
    /// `t_last - t_first` (a record whose last rate differs from its first
    /// gives a rate step at each wrap, so close it with the first value).
    Recorded {
        /// The CSV file; a relative path is resolved against the scenario's directory.
        #[serde(default)]
        file: PathBuf,
        /// Name of the time column, s (finite, strictly increasing, at least 2 rows).
        #[serde(default = "default_time_column")]
        time_column: String,
        /// Name of the rate column, deg/s (finite).
        #[serde(default = "default_rate_column")]
        rate_column: String,
        /// Factor applied to the rate column (finite), dimensionless. Default 1.
        #[serde(default = "one")]
        scale: f64,
        /// Repeat the record periodically instead of holding its end values.
        #[serde(default)]
        repeat: bool,
    },
}

impl Default for ProfileParams {
    /// [`ProfileParams::Zero`] (the carrier's own default yaw is [`ProfileParams::cb1`]).
    fn default() -> Self {
        ProfileParams::Zero
    }
}

impl ProfileParams {
    /// The CB-1 and paper turbulence: a rate of π deg/s at 1/6 Hz, phase 0
    /// (the turntable position signal of 3 deg at 1/6 Hz).
    pub fn cb1() -> Self {
        ProfileParams::Sine {
            amplitude: CB1_AMPLITUDE,
            frequency_hz: CB1_FREQUENCY_HZ,
            phase_deg: 0.0,
        }
    }

    /// Validates the settings and builds the profile (SI units). `key_prefix`
    /// is the scenario path of this profile (for example `carrier.yaw`);
    /// a relative recorded `file` is resolved against `base_dir`.
    pub fn try_build(&self, key_prefix: &str, base_dir: &Path) -> Result<Profile, SimError> {
        let kind = match self {
            ProfileParams::Zero => Kind::Zero,
            ProfileParams::Sine {
                amplitude,
                frequency_hz,
                phase_deg,
            } => Kind::Sine(
                SineComponent {
                    amplitude: *amplitude,
                    frequency_hz: *frequency_hz,
                    phase_deg: *phase_deg,
                }
                .try_build(key_prefix)?,
            ),
            ProfileParams::Multisine { components } => {
                let sines = components
                    .iter()
                    .enumerate()
                    .map(|(i, c)| c.try_build(&key(key_prefix, &format!("components[{i}]"))))
                    .collect::<Result<Vec<_>, _>>()?;
                if sines.is_empty() {
                    Kind::Zero
                } else {
                    Kind::Multisine(sines)
                }
            }
            ProfileParams::Recorded {
                file,
                time_column,
                rate_column,
                scale,
                repeat,
            } => {
                if file.as_os_str().is_empty() {
                    return Err(SimError::invalid(
                        key(key_prefix, "file"),
                        "must name a CSV file with a time and a rate column",
                    ));
                }
                let path = if file.is_relative() {
                    base_dir.join(file)
                } else {
                    file.clone()
                };
                let table = Table::read_csv(&path)?;
                return Profile::from_table(
                    &table,
                    &path,
                    time_column,
                    rate_column,
                    *scale,
                    *repeat,
                    key_prefix,
                );
            }
        };
        Ok(Profile { kind })
    }
}

/// A sine in SI units with cached rotations for one half step.
#[derive(Debug, Clone, PartialEq)]
struct Sine {
    /// rad/s
    amplitude: f64,
    /// rad/s
    omega: f64,
    /// rad
    phase: f64,
    /// `to_bits` of the half step the rotations below are for.
    rot_bits: u64,
    rot_cos: f64,
    rot_sin: f64,
    /// `[cos(j d), sin(j d)]`, `d = omega half_step`, for the stages `j` of
    /// a period: each stage is then one rotation from the anchor, not `j`.
    stages: Vec<[f64; 2]>,
}

impl Sine {
    fn new(amplitude: f64, omega: f64, phase: f64) -> Self {
        Sine {
            amplitude,
            omega,
            phase,
            rot_bits: f64::NAN.to_bits(),
            rot_cos: f64::NAN,
            rot_sin: f64::NAN,
            stages: Vec::new(),
        }
    }

    #[inline]
    fn value(&self, t: f64) -> f64 {
        self.amplitude * sin(self.omega * t + self.phase)
    }

    /// `∫_0^t value`.
    fn integral(&self, t: f64) -> f64 {
        if self.omega == 0.0 {
            self.amplitude * sin(self.phase) * t
        } else {
            self.amplitude * (cos(self.phase) - cos(self.omega * t + self.phase)) / self.omega
        }
    }

    /// Adds `d` (rad) to the phase, kept in `[0, 2π)` so that `omega t + phase`
    /// loses no more digits than `omega t` does.
    fn advance(&mut self, d: f64) {
        self.phase = (self.phase + d).rem_euclid(TAU);
    }

    fn prepare(&mut self, half_step: f64, stages: usize) {
        let d = self.omega * half_step;
        self.rot_bits = half_step.to_bits();
        self.rot_cos = cos(d);
        self.rot_sin = sin(d);
        self.stages = (0..stages)
            .map(|j| {
                let a = j as f64 * d;
                [cos(a), sin(a)]
            })
            .collect();
    }

    /// The stage rotations for `n` stages `half_step` apart, if prepared.
    #[inline]
    fn stage_rotations(&self, half_step: f64, n: usize) -> Option<&[[f64; 2]]> {
        if half_step.to_bits() == self.rot_bits {
            self.stages.get(..n)
        } else {
            None
        }
    }

    #[inline]
    fn rotation(&self, half_step: f64) -> (f64, f64) {
        if half_step.to_bits() == self.rot_bits {
            (self.rot_cos, self.rot_sin)
        } else {
            let d = self.omega * half_step;
            (cos(d), sin(d))
        }
    }

    /// Writes (or adds, if `add`) `value(t0 + j half_step)` to `rows[j][axis]`.
    #[inline]
    fn fill<const N: usize>(
        &self,
        t0: f64,
        half_step: f64,
        rows: &mut [[f64; N]],
        axis: usize,
        add: bool,
    ) {
        let theta = self.omega * t0 + self.phase;
        let (mut s, mut c) = (sin(theta), cos(theta));
        let a = self.amplitude;
        let put = |row: &mut [f64; N], v: f64| {
            if add {
                row[axis] += v;
            } else {
                row[axis] = v;
            }
        };
        if let Some(rot) = self.stage_rotations(half_step, rows.len()) {
            for (row, [cj, sj]) in rows.iter_mut().zip(rot) {
                put(row, a * (s * cj + c * sj));
            }
            return;
        }
        let (cd, sd) = self.rotation(half_step);
        for row in rows {
            put(row, a * s);
            let s_next = s * cd + c * sd;
            c = c * cd - s * sd;
            s = s_next;
        }
    }
}

/// A recorded rate, rad/s, on strictly increasing sample times.
#[derive(Debug, Clone, PartialEq)]
struct Recorded {
    times: Vec<f64>,
    values: Vec<f64>,
    /// Slope of each interval, rad/s².
    slopes: Vec<f64>,
    /// Trapezoid integral from the first sample to each sample, rad.
    cumulative: Vec<f64>,
    repeat: bool,
    /// Time shift added to `t` before the lookup, s.
    shift: f64,
    /// Antiderivative at `shift`, rad, so that the angle is 0 at `t = 0`.
    integral_at_shift: f64,
}

impl Recorded {
    fn first(&self) -> f64 {
        self.times.first().copied().unwrap_or(0.0)
    }
    fn last(&self) -> f64 {
        self.times.last().copied().unwrap_or(0.0)
    }
    fn duration(&self) -> f64 {
        self.last() - self.first()
    }

    /// For `repeat`, `(cycles, t mapped into [first, last))`; else `(0, t)`.
    #[inline]
    fn wrap(&self, t: f64) -> (f64, f64) {
        if !self.repeat {
            return (0.0, t);
        }
        let p = self.duration();
        let x = t - self.first();
        let mut k = (x / p).floor();
        let mut r = x - k * p;
        if r < 0.0 {
            r += p;
            k -= 1.0;
        } else if r >= p {
            r -= p;
            k += 1.0;
        }
        (k, self.first() + r)
    }

    /// Interval index `i` with `times[i] <= t < times[i + 1]`, for `first <= t < last`.
    #[inline]
    fn search(&self, t: f64) -> usize {
        let n = self.times.len();
        self.times
            .partition_point(|&x| x <= t)
            .saturating_sub(1)
            .min(n.saturating_sub(2))
    }

    #[inline]
    fn in_interval(&self, i: usize, t: f64) -> f64 {
        self.values[i] + self.slopes[i] * (t - self.times[i])
    }

    /// The value at an already shifted and wrapped time, with a cursor hint.
    #[inline]
    fn value_at(&self, t: f64, cursor: &mut usize) -> f64 {
        if t < self.first() {
            return self.values.first().copied().unwrap_or(0.0);
        }
        if t >= self.last() {
            return self.values.last().copied().unwrap_or(0.0);
        }
        let mut i = *cursor;
        if i < self.times.len().saturating_sub(1) && self.times[i] <= t {
            // Here t < last, so this stops before i + 1 reaches the last sample.
            while self.times[i + 1] <= t {
                i += 1;
            }
        } else {
            i = self.search(t);
        }
        *cursor = i;
        self.in_interval(i, t)
    }

    #[inline]
    fn rate(&self, t: f64) -> f64 {
        let (_, tw) = self.wrap(t + self.shift);
        let mut cursor = usize::MAX;
        self.value_at(tw, &mut cursor)
    }

    /// Antiderivative with value 0 at the first sample.
    fn antiderivative(&self, u: f64) -> f64 {
        let (k, u) = self.wrap(u);
        let total = self.cumulative.last().copied().unwrap_or(0.0);
        let inner = if u < self.first() {
            self.values.first().copied().unwrap_or(0.0) * (u - self.first())
        } else if u >= self.last() {
            total + self.values.last().copied().unwrap_or(0.0) * (u - self.last())
        } else {
            let i = self.search(u);
            self.cumulative[i]
                + 0.5 * (u - self.times[i]) * (self.values[i] + self.in_interval(i, u))
        };
        k * total + inner
    }

    fn set_shift(&mut self, shift: f64) {
        self.shift = shift;
        self.integral_at_shift = self.antiderivative(shift);
    }
}

#[derive(Debug, Clone, PartialEq)]
enum Kind {
    Zero,
    Sine(Sine),
    Multisine(Vec<Sine>),
    Recorded(Recorded),
}

/// A built rate profile about one axis: rate in rad/s as a function of time in s.
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    kind: Kind,
}

impl Default for Profile {
    /// No motion.
    fn default() -> Self {
        Profile::zero()
    }
}

impl Profile {
    /// No motion.
    pub fn zero() -> Self {
        Profile { kind: Kind::Zero }
    }

    /// The sine `amplitude · sin(omega t + phase)` (rad/s, rad/s, rad), without
    /// validation (non-finite settings give non-finite rates).
    pub fn sine(amplitude: f64, omega: f64, phase: f64) -> Self {
        Profile {
            kind: Kind::Sine(Sine::new(amplitude, omega, phase)),
        }
    }

    /// A recorded profile from a table already read: time column in s, rate
    /// column in deg/s multiplied by `scale`. `file` is used in messages and
    /// `key_prefix` names the profile in the scenario. Rejects, naming the row
    /// (1-based, counted among the data rows), non-finite values and times
    /// that do not strictly increase; needs at least 2 rows.
    pub fn from_table(
        table: &Table,
        file: &Path,
        time_column: &str,
        rate_column: &str,
        scale: f64,
        repeat: bool,
        key_prefix: &str,
    ) -> Result<Self, SimError> {
        let scale = finite(&key(key_prefix, "scale"), scale)?;
        let times = table.column(time_column)?;
        let rates = table.column(rate_column)?;
        let file = file.display();
        if times.len() < 2 {
            return Err(SimError::invalid(
                key(key_prefix, "file"),
                format!(
                    "{file}: a recorded profile needs at least 2 rows, found {}",
                    times.len()
                ),
            ));
        }
        for (i, (&t, &r)) in times.iter().zip(rates).enumerate() {
            let row = i + 1;
            if !t.is_finite() {
                return Err(SimError::invalid(
                    key(key_prefix, "time_column"),
                    format!("{file}, row {row}: time `{time_column}` = {t} is not a finite number"),
                ));
            }
            if !r.is_finite() {
                return Err(SimError::invalid(
                    key(key_prefix, "rate_column"),
                    format!("{file}, row {row}: rate `{rate_column}` = {r} is not a finite number"),
                ));
            }
            if i > 0 && t <= times[i - 1] {
                return Err(SimError::invalid(
                    key(key_prefix, "time_column"),
                    format!(
                        "{file}, row {row}: time `{time_column}` = {t} is not greater than {} in row {i}; times must strictly increase",
                        times[i - 1]
                    ),
                ));
            }
        }
        let values: Vec<f64> = rates.iter().map(|&r| deg_to_rad(scale * r)).collect();
        let times = times.to_vec();
        let slopes: Vec<f64> = times
            .windows(2)
            .zip(values.windows(2))
            .map(|(t, v)| (v[1] - v[0]) / (t[1] - t[0]))
            .collect();
        let mut cumulative = Vec::with_capacity(times.len());
        let mut acc = 0.0;
        cumulative.push(acc);
        for (t, v) in times.windows(2).zip(values.windows(2)) {
            acc += 0.5 * (t[1] - t[0]) * (v[0] + v[1]);
            cumulative.push(acc);
        }
        let mut rec = Recorded {
            times,
            values,
            slopes,
            cumulative,
            repeat,
            shift: 0.0,
            integral_at_shift: 0.0,
        };
        rec.set_shift(0.0);
        Ok(Profile {
            kind: Kind::Recorded(rec),
        })
    }

    /// `true` for a profile without motion.
    pub fn is_zero(&self) -> bool {
        matches!(self.kind, Kind::Zero)
    }

    /// An upper bound of `|rate(t)|` over all `t`, rad/s (the sum of the sine
    /// amplitudes; the largest recorded value).
    pub fn rate_bound(&self) -> f64 {
        match &self.kind {
            Kind::Zero => 0.0,
            Kind::Sine(s) => s.amplitude.abs(),
            Kind::Multisine(v) => v.iter().map(|s| s.amplitude.abs()).sum(),
            Kind::Recorded(r) => r.values.iter().fold(0.0, |m, v| v.abs().max(m)),
        }
    }

    /// The rate at time `t` (s), rad/s, evaluated directly (`sin` for sines, a
    /// binary search for a record).
    pub fn rate(&self, t: f64) -> f64 {
        match &self.kind {
            Kind::Zero => 0.0,
            Kind::Sine(s) => s.value(t),
            Kind::Multisine(v) => {
                let mut it = v.iter();
                let first = it.next().map_or(0.0, |s| s.value(t));
                it.fold(first, |acc, s| acc + s.value(t))
            }
            Kind::Recorded(r) => r.rate(t),
        }
    }

    /// The angle about this axis, rad: the integral of the rate from 0 to `t`
    /// (closed form for sines; for a record, exact for the piecewise linear
    /// rate, from its trapezoid cumulative integral). Useful for the
    /// line-of-sight error.
    pub fn angle(&self, t: f64) -> f64 {
        match &self.kind {
            Kind::Zero => 0.0,
            Kind::Sine(s) => s.integral(t),
            Kind::Multisine(v) => v.iter().map(|s| s.integral(t)).sum(),
            Kind::Recorded(r) => r.antiderivative(t + r.shift) - r.integral_at_shift,
        }
    }

    /// Writes `out[j] = rate(t0 + j · half_step)` for every `j < out.len()`,
    /// rad/s: the carrier rate at the RK4 stage times of one control period
    /// (`t0` its start, `half_step = h/2`; `out.len() = 2N + 1` for `N`
    /// substeps).
    ///
    /// Sines are anchored exactly at `t0` and rotated from there to each
    /// stage (call [`Profile::prepare`] once to cache the rotations for your
    /// half step and stage count; otherwise the anchor is advanced by one
    /// rotation per stage, which costs one more `sin`/`cos` per call);
    /// `out[0]` is bit-identical to `rate(t0)`. A record is walked with a cursor and is
    /// bit-identical to `rate` at every stage. Never allocates.
    #[inline]
    pub fn fill_stages(&self, t0: f64, half_step: f64, out: &mut [f64]) {
        let (rows, _) = out.as_chunks_mut::<1>();
        self.fill_rows(t0, half_step, rows, 0);
    }

    /// Like [`Profile::fill_stages`], writing stage `j` to `rows[j][axis]`.
    #[inline]
    fn fill_rows<const N: usize>(
        &self,
        t0: f64,
        half_step: f64,
        rows: &mut [[f64; N]],
        axis: usize,
    ) {
        match &self.kind {
            Kind::Zero => {
                for row in rows {
                    row[axis] = 0.0;
                }
            }
            Kind::Sine(s) => s.fill(t0, half_step, rows, axis, false),
            Kind::Multisine(v) => {
                for (i, s) in v.iter().enumerate() {
                    s.fill(t0, half_step, rows, axis, i > 0);
                }
            }
            Kind::Recorded(r) => {
                let mut cursor = usize::MAX;
                for (j, row) in rows.iter_mut().enumerate() {
                    let t = t0 + j as f64 * half_step;
                    let (_, tw) = r.wrap(t + r.shift);
                    row[axis] = r.value_at(tw, &mut cursor);
                }
            }
        }
    }

    /// Caches the sine rotations for `stages` stage times `half_step` (s)
    /// apart, so that [`Profile::fill_stages`] with that half step needs only
    /// the anchor's `sin` and `cos`, and one rotation per stage. Other half
    /// steps and longer outputs still work.
    pub fn prepare(&mut self, half_step: f64, stages: usize) {
        match &mut self.kind {
            Kind::Sine(s) => s.prepare(half_step, stages),
            Kind::Multisine(v) => v.iter_mut().for_each(|s| s.prepare(half_step, stages)),
            Kind::Zero | Kind::Recorded(_) => {}
        }
    }

    /// The profile shifted in time: the new rate at `t` is the old rate at
    /// `t + tau` (s). Its angle is again measured from its own `t = 0`.
    pub fn with_time_shift(&self, tau: f64) -> Self {
        let mut p = self.clone();
        match &mut p.kind {
            Kind::Zero => {}
            Kind::Sine(s) => s.advance(s.omega * tau),
            Kind::Multisine(v) => v.iter_mut().for_each(|s| s.advance(s.omega * tau)),
            Kind::Recorded(r) => {
                let shift = r.shift + tau;
                r.set_shift(shift);
            }
        }
        p
    }

    /// The profile started `extra_phase_rad` (rad) later in its fundamental
    /// period, for an experiment's random turbulence phase.
    ///
    /// A sine's phase grows by `extra_phase_rad`. A multisine is shifted in
    /// time by `extra_phase_rad / ω_min` (its lowest non-zero angular
    /// frequency), so its waveform is kept. A record is shifted by the
    /// fraction `extra_phase_rad / 2π` of its duration.
    pub fn with_phase_offset(&self, extra_phase_rad: f64) -> Self {
        match &self.kind {
            Kind::Zero => self.clone(),
            Kind::Sine(s) => {
                let mut s = s.clone();
                s.advance(extra_phase_rad);
                Profile {
                    kind: Kind::Sine(s),
                }
            }
            Kind::Multisine(v) => {
                let w_min = v
                    .iter()
                    .map(|s| s.omega.abs())
                    .filter(|&w| w > 0.0)
                    .fold(f64::INFINITY, f64::min);
                if w_min.is_finite() {
                    self.with_time_shift(extra_phase_rad / w_min)
                } else {
                    self.clone()
                }
            }
            Kind::Recorded(r) => self.with_time_shift(extra_phase_rad / TAU * r.duration()),
        }
    }

    /// The profile with every rate multiplied by `factor` (an experiment's
    /// turbulence amplitude draw).
    pub fn scaled(&self, factor: f64) -> Self {
        let mut p = self.clone();
        match &mut p.kind {
            Kind::Zero => {}
            Kind::Sine(s) => s.amplitude *= factor,
            Kind::Multisine(v) => v.iter_mut().for_each(|s| s.amplitude *= factor),
            Kind::Recorded(r) => {
                for x in r
                    .values
                    .iter_mut()
                    .chain(r.slopes.iter_mut())
                    .chain(r.cumulative.iter_mut())
                {
                    *x *= factor;
                }
                r.integral_at_shift *= factor;
            }
        }
        p
    }
}

/// The carrier's angular rate about its own x, y and z axes (`w_B` of Eq. (14)).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields, default)]
pub struct CarrierParams {
    /// Rate about the carrier's x axis (roll), deg/s. Default: zero.
    pub roll: ProfileParams,
    /// Rate about the carrier's y axis (pitch), deg/s. Default: zero.
    pub pitch: ProfileParams,
    /// Rate about the carrier's z axis (yaw, the azimuth turbulence `omega`),
    /// deg/s. Default: the CB-1 sine, π deg/s at 1/6 Hz.
    pub yaw: ProfileParams,
}

impl Default for CarrierParams {
    /// The paper's experiment: azimuth turbulence only (Section IV.B), CB-1's sine.
    fn default() -> Self {
        CarrierParams {
            roll: ProfileParams::Zero,
            pitch: ProfileParams::Zero,
            yaw: ProfileParams::cb1(),
        }
    }
}

impl CarrierParams {
    /// Validates and builds the three profiles; `key_prefix` is the
    /// scenario path (for example `carrier`), `base_dir` resolves relative
    /// recorded files.
    pub fn try_build(&self, key_prefix: &str, base_dir: &Path) -> Result<Carrier, SimError> {
        Ok(Carrier {
            roll: self.roll.try_build(&key(key_prefix, "roll"), base_dir)?,
            pitch: self.pitch.try_build(&key(key_prefix, "pitch"), base_dir)?,
            yaw: self.yaw.try_build(&key(key_prefix, "yaw"), base_dir)?,
        })
    }
}

/// The built carrier motion: rates about x, y, z in rad/s.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Carrier {
    roll: Profile,
    pitch: Profile,
    yaw: Profile,
}

impl Carrier {
    /// A carrier from three built profiles (x, y, z).
    pub fn new(roll: Profile, pitch: Profile, yaw: Profile) -> Self {
        Carrier { roll, pitch, yaw }
    }

    /// Rate profile about x.
    pub fn roll(&self) -> &Profile {
        &self.roll
    }

    /// Rate profile about y.
    pub fn pitch(&self) -> &Profile {
        &self.pitch
    }

    /// Rate profile about z (the azimuth turbulence).
    pub fn yaw(&self) -> &Profile {
        &self.yaw
    }

    /// `w_B(t) = [x, y, z]`, rad/s.
    pub fn rates(&self, t: f64) -> [f64; 3] {
        [self.roll.rate(t), self.pitch.rate(t), self.yaw.rate(t)]
    }

    /// Per-axis integrals of the rates from 0 to `t`, rad (an attitude only
    /// while one axis moves or the angles stay small).
    pub fn angles(&self, t: f64) -> [f64; 3] {
        [self.roll.angle(t), self.pitch.angle(t), self.yaw.angle(t)]
    }

    /// Writes `out[j] = rates(t0 + j · half_step)` for every `j < out.len()`,
    /// as [`Profile::fill_stages`] does per axis (a zero axis only stores 0).
    #[inline]
    pub fn fill_stages(&self, t0: f64, half_step: f64, out: &mut [[f64; 3]]) {
        self.roll.fill_rows(t0, half_step, out, 0);
        self.pitch.fill_rows(t0, half_step, out, 1);
        self.yaw.fill_rows(t0, half_step, out, 2);
    }

    /// Caches the sine rotations for `stages` stage times `half_step` (s)
    /// apart; see [`Profile::prepare`].
    pub fn prepare(&mut self, half_step: f64, stages: usize) {
        self.roll.prepare(half_step, stages);
        self.pitch.prepare(half_step, stages);
        self.yaw.prepare(half_step, stages);
    }

    /// Every axis started `extra_phase_rad` later, see [`Profile::with_phase_offset`].
    pub fn with_phase_offset(&self, extra_phase_rad: f64) -> Self {
        Carrier {
            roll: self.roll.with_phase_offset(extra_phase_rad),
            pitch: self.pitch.with_phase_offset(extra_phase_rad),
            yaw: self.yaw.with_phase_offset(extra_phase_rad),
        }
    }

    /// Every axis shifted in time by `tau` (s), see [`Profile::with_time_shift`].
    pub fn with_time_shift(&self, tau: f64) -> Self {
        Carrier {
            roll: self.roll.with_time_shift(tau),
            pitch: self.pitch.with_time_shift(tau),
            yaw: self.yaw.with_time_shift(tau),
        }
    }

    /// Every rate multiplied by `factor`.
    pub fn scaled(&self, factor: f64) -> Self {
        Carrier {
            roll: self.roll.scaled(factor),
            pitch: self.pitch.scaled(factor),
            yaw: self.yaw.scaled(factor),
        }
    }
}

/// One sine of a profile in `L` lanes: the shared sine and, per lane, the
/// amplitude and the rotation from the shared phase to the lane's.
#[derive(Debug, Clone, PartialEq)]
struct SineLanes<const L: usize> {
    base: Sine,
    /// rad/s
    amplitude: [f64; L],
    /// `cos` and `sin` of each lane's phase minus the shared phase.
    cos_offset: [f64; L],
    sin_offset: [f64; L],
    /// Some lane's phase differs from the shared one.
    offset: bool,
}

/// One axis of [`CarrierLanes`].
#[derive(Debug, Clone, PartialEq)]
enum AxisLanes<const L: usize> {
    Zero,
    /// A sine or a multisine, per component.
    Sines(Vec<SineLanes<L>>),
    /// A record: each lane's own (shifted, scaled) profile.
    PerLane(Vec<Profile>),
}

impl<const L: usize> AxisLanes<L> {
    fn new(base: &Profile, lanes: &[&Profile; L]) -> Self {
        let sines = |b: &[Sine], lane_sines: &[&[Sine]; L]| {
            b.iter()
                .enumerate()
                .map(|(i, base)| {
                    let mut s = SineLanes {
                        base: base.clone(),
                        amplitude: [0.0; L],
                        cos_offset: [1.0; L],
                        sin_offset: [0.0; L],
                        offset: false,
                    };
                    for (l, lane) in lane_sines.iter().enumerate() {
                        let (amplitude, phase) = lane
                            .get(i)
                            .map_or((0.0, base.phase), |x| (x.amplitude, x.phase));
                        let d = phase - base.phase;
                        s.amplitude[l] = amplitude;
                        if d != 0.0 {
                            s.offset = true;
                            s.cos_offset[l] = cos(d);
                            s.sin_offset[l] = sin(d);
                        }
                    }
                    s
                })
                .collect()
        };
        fn as_sines(p: &Profile) -> Option<&[Sine]> {
            match &p.kind {
                Kind::Sine(s) => Some(core::slice::from_ref(s)),
                Kind::Multisine(v) => Some(v),
                Kind::Zero | Kind::Recorded(_) => None,
            }
        }
        match (&base.kind, as_sines(base)) {
            (Kind::Zero, _) => AxisLanes::Zero,
            (_, Some(b)) => {
                let lane_sines = lanes.map(|p| as_sines(p).unwrap_or(&[]));
                AxisLanes::Sines(sines(b, &lane_sines))
            }
            _ => AxisLanes::PerLane(lanes.iter().map(|p| (*p).clone()).collect()),
        }
    }

    /// Writes `out[j][l]` = lane `l`'s rate at `t0 + j half_step`.
    #[inline]
    fn fill(&self, t0: f64, half_step: f64, out: &mut [[f64; L]]) {
        match self {
            AxisLanes::Zero => {
                for row in out {
                    *row = [0.0; L];
                }
            }
            AxisLanes::Sines(v) => {
                for (i, s) in v.iter().enumerate() {
                    s.fill(t0, half_step, out, i > 0);
                }
            }
            AxisLanes::PerLane(p) => {
                for (l, p) in p.iter().enumerate() {
                    p.fill_rows(t0, half_step, out, l);
                }
            }
        }
    }
}

impl<const L: usize> SineLanes<L> {
    /// As [`Sine::fill`], the shared sine turned to each lane's phase:
    /// `A_l sin(x + d_l) = A_l (sin x cos d_l + cos x sin d_l)`. Without phase
    /// offsets each lane is bitwise a run of its own.
    #[inline]
    fn fill(&self, t0: f64, half_step: f64, rows: &mut [[f64; L]], add: bool) {
        let b = &self.base;
        let theta = b.omega * t0 + b.phase;
        let (s0, c0) = (sin(theta), cos(theta));
        if let Some(rot) = b.stage_rotations(half_step, rows.len()) {
            for (row, [cj, sj]) in rows.iter_mut().zip(rot) {
                let s = s0 * cj + c0 * sj;
                let c = if self.offset { c0 * cj - s0 * sj } else { 0.0 };
                self.put(row, s, c, add);
            }
            return;
        }
        let (mut s, mut c) = (s0, c0);
        let (cd, sd) = b.rotation(half_step);
        for row in rows {
            self.put(row, s, c, add);
            let s_next = s * cd + c * sd;
            c = c * cd - s * sd;
            s = s_next;
        }
    }

    /// Writes (or adds) `A_l sin(x + d_l)` given `s = sin x`, `c = cos x`.
    #[inline(always)]
    fn put(&self, row: &mut [f64; L], s: f64, c: f64, add: bool) {
        let mut v = self.amplitude;
        if self.offset {
            for ((v, cd), sd) in v.iter_mut().zip(&self.cos_offset).zip(&self.sin_offset) {
                *v *= s * cd + c * sd;
            }
        } else {
            for v in &mut v {
                *v *= s;
            }
        }
        for l in 0..L {
            if add {
                row[l] += v[l];
            } else {
                row[l] = v[l];
            }
        }
    }
}

/// The carrier motions of `L` experiments of one scenario, which differ only
/// by their environment draws (turbulence phase and amplitude), evaluated
/// together: each sine is anchored (`sin`, `cos`) once per period for all
/// lanes and turned to each lane's phase by a rotation fixed for the run.
#[derive(Debug, Clone, PartialEq)]
pub struct CarrierLanes<const L: usize> {
    axes: [AxisLanes<L>; 3],
}

impl<const L: usize> CarrierLanes<L> {
    /// `base` (prepared for the run's half step) and each lane's own carrier,
    /// `lanes[l]`: `base` with a phase offset and an amplitude factor
    /// ([`Carrier::with_phase_offset`], [`Carrier::scaled`]).
    pub fn new(base: &Carrier, lanes: &[Carrier; L]) -> Self {
        CarrierLanes {
            axes: [
                AxisLanes::new(&base.roll, &lanes.each_ref().map(|c| &c.roll)),
                AxisLanes::new(&base.pitch, &lanes.each_ref().map(|c| &c.pitch)),
                AxisLanes::new(&base.yaw, &lanes.each_ref().map(|c| &c.yaw)),
            ],
        }
    }

    /// Whether the roll and pitch rates are zero in every lane.
    pub fn azimuth_only(&self) -> bool {
        matches!(self.axes[0], AxisLanes::Zero) && matches!(self.axes[1], AxisLanes::Zero)
    }

    /// Writes the rates of each lane at the stage times `t0 + j half_step`,
    /// `[stage][lane]`, rad/s, about x (`roll`), y (`pitch`) and z (`yaw`), as
    /// [`Carrier::fill_stages`] does for one run. Never allocates.
    pub fn fill_stages(
        &self,
        t0: f64,
        half_step: f64,
        roll: &mut [[f64; L]],
        pitch: &mut [[f64; L]],
        yaw: &mut [[f64; L]],
    ) {
        let [x, y, z] = &self.axes;
        x.fill(t0, half_step, roll);
        y.fill(t0, half_step, pitch);
        z.fill(t0, half_step, yaw);
    }

    /// As [`CarrierLanes::fill_stages`], but the rows of an axis that is zero
    /// throughout are left as they are: for buffers that a first
    /// `fill_stages` (or their allocation) has zeroed, the same result
    /// without rewriting the zeros every period.
    pub fn fill_moving_stages(
        &self,
        t0: f64,
        half_step: f64,
        roll: &mut [[f64; L]],
        pitch: &mut [[f64; L]],
        yaw: &mut [[f64; L]],
    ) {
        for (axis, rows) in self.axes.iter().zip([roll, pitch, yaw]) {
            if !matches!(axis, AxisLanes::Zero) {
                axis.fill(t0, half_step, rows);
            }
        }
    }
}

/// A gimbal angle over time, as set in a scenario (deg, Hz).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum AngleProfileParams {
    /// A constant angle.
    Fixed {
        /// The angle, deg (|angle| < 90).
        #[serde(default)]
        angle_deg: f64,
    },
    /// `mean + amplitude · sin(2π f t + phase)`.
    Sine {
        /// Mean angle, deg (|mean| + |amplitude| < 90).
        #[serde(default)]
        mean_deg: f64,
        /// Amplitude, deg.
        #[serde(default)]
        amplitude_deg: f64,
        /// Frequency, Hz (finite, 0 or greater).
        #[serde(default)]
        frequency_hz: f64,
        /// Phase at `t = 0`, deg.
        #[serde(default)]
        phase_deg: f64,
    },
}

impl Default for AngleProfileParams {
    /// Fixed at 0 deg.
    fn default() -> Self {
        AngleProfileParams::Fixed { angle_deg: 0.0 }
    }
}

impl AngleProfileParams {
    /// Validates (the angle stays within ±90 deg, excluded) and builds the profile.
    pub fn try_build(&self, key_prefix: &str) -> Result<AngleProfile, SimError> {
        let within = |k: &str, bound: f64| {
            if bound < 90.0 {
                Ok(())
            } else {
                Err(SimError::invalid(
                    key(key_prefix, k),
                    format!("the angle reaches {bound} deg; it must stay within (-90, 90) deg"),
                ))
            }
        };
        match *self {
            AngleProfileParams::Fixed { angle_deg } => {
                let a = finite(&key(key_prefix, "angle_deg"), angle_deg)?;
                within("angle_deg", a.abs())?;
                Ok(AngleProfile {
                    mean: deg_to_rad(a),
                    amplitude: 0.0,
                    omega: 0.0,
                    phase: 0.0,
                })
            }
            AngleProfileParams::Sine {
                mean_deg,
                amplitude_deg,
                frequency_hz,
                phase_deg,
            } => {
                let m = finite(&key(key_prefix, "mean_deg"), mean_deg)?;
                let a = finite(&key(key_prefix, "amplitude_deg"), amplitude_deg)?;
                let f = non_negative(&key(key_prefix, "frequency_hz"), frequency_hz)?;
                let p = finite(&key(key_prefix, "phase_deg"), phase_deg)?;
                within("amplitude_deg", m.abs() + a.abs())?;
                Ok(AngleProfile {
                    mean: deg_to_rad(m),
                    amplitude: deg_to_rad(a),
                    omega: 2.0 * PI * f,
                    phase: deg_to_rad(p),
                })
            }
        }
    }
}

/// A built gimbal angle: `mean + amplitude sin(omega t + phase)`, rad.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AngleProfile {
    mean: f64,
    amplitude: f64,
    omega: f64,
    phase: f64,
}

impl AngleProfile {
    /// The angle at `t` (s), rad.
    pub fn angle(&self, t: f64) -> f64 {
        if self.amplitude == 0.0 {
            self.mean
        } else {
            self.mean + self.amplitude * sin(self.omega * t + self.phase)
        }
    }

    /// The angular rate at `t` (s), rad/s.
    pub fn rate(&self, t: f64) -> f64 {
        if self.amplitude == 0.0 {
            0.0
        } else {
            self.amplitude * self.omega * cos(self.omega * t + self.phase)
        }
    }

    /// The largest `|angle(t)|` over all `t`, rad.
    pub fn max_abs(&self) -> f64 {
        self.mean.abs() + self.amplitude.abs()
    }
}

/// Angles of the outer (OEG, `theta_E`) and inner (IEG, `theta_e`) elevation
/// gimbals (Section IV.B).
///
/// The turbulence observer, Eq. (18), divides by
/// `cos th_e cos th_E - sin th_e sin th_E = cos(th_e + th_E)`, which vanishes
/// at `|th_e + th_E| = 90 deg`. Each angle must stay within ±90 deg; their sum
/// is not restricted (the observer bounds its denominator), see
/// [`Elevation::observer_denominator_bound`].
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields, default)]
pub struct ElevationParams {
    /// Outer elevation gimbal angle `theta_E`, deg. Default fixed 0.
    pub oeg: AngleProfileParams,
    /// Inner elevation gimbal angle `theta_e`, deg. Default fixed 0.
    pub ieg: AngleProfileParams,
}

impl Default for ElevationParams {
    /// Both at 0 deg: the paper's platform on a level turntable.
    fn default() -> Self {
        ElevationParams {
            oeg: AngleProfileParams::default(),
            ieg: AngleProfileParams::default(),
        }
    }
}

impl ElevationParams {
    /// Validates and builds both angle profiles; `key_prefix` is the scenario
    /// path (for example `elevation`).
    pub fn try_build(&self, key_prefix: &str) -> Result<Elevation, SimError> {
        Ok(Elevation {
            oeg: self.oeg.try_build(&key(key_prefix, "oeg"))?,
            ieg: self.ieg.try_build(&key(key_prefix, "ieg"))?,
        })
    }
}

/// Built elevation gimbal angles.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Elevation {
    oeg: AngleProfile,
    ieg: AngleProfile,
}

impl Elevation {
    /// Outer elevation gimbal angle `theta_E`.
    pub fn oeg(&self) -> &AngleProfile {
        &self.oeg
    }

    /// Inner elevation gimbal angle `theta_e`.
    pub fn ieg(&self) -> &AngleProfile {
        &self.ieg
    }

    /// Whether both angles are constant.
    pub fn is_fixed(&self) -> bool {
        self.oeg.amplitude == 0.0 && self.ieg.amplitude == 0.0
    }

    /// `[theta_E, theta_e]` at `t` (s), rad.
    pub fn angles(&self, t: f64) -> [f64; 2] {
        [self.oeg.angle(t), self.ieg.angle(t)]
    }

    /// `[dtheta_E/dt, dtheta_e/dt]` at `t` (s), rad/s.
    pub fn rates(&self, t: f64) -> [f64; 2] {
        [self.oeg.rate(t), self.ieg.rate(t)]
    }

    /// A lower bound of the observer's denominator `cos(theta_e + theta_E)`
    /// over all `t` (1 for the paper's level platform; about 0 when the
    /// angles can sum to 90 deg or more).
    pub fn observer_denominator_bound(&self) -> f64 {
        cos((self.oeg.max_abs() + self.ieg.max_abs()).min(FRAC_PI_2))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const D2R: f64 = PI / 180.0;

    fn build(p: &ProfileParams) -> Profile {
        p.try_build("carrier.yaw", Path::new(".")).unwrap()
    }

    fn table(text: &str) -> Table {
        Table::from_reader(text.as_bytes(), Path::new("turb.csv")).unwrap()
    }

    fn recorded(text: &str, repeat: bool) -> Result<Profile, SimError> {
        Profile::from_table(
            &table(text),
            Path::new("turb.csv"),
            "time",
            "rate",
            1.0,
            repeat,
            "carrier.yaw",
        )
    }

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol
    }

    #[test]
    fn cb1_rate_is_bit_exact() {
        let p = build(&ProfileParams::cb1());
        let a = PI * D2R;
        let f = 1.0 / 6.0;
        let mut out = [0.0; 21];
        for k in 0..12_000u32 {
            let t = f64::from(k) * 1e-3;
            let cb1 = a * (2.0 * PI * f * t).sin();
            assert_eq!(p.rate(t).to_bits(), cb1.to_bits(), "k = {k}");
            p.fill_stages(t, 0.5e-4, &mut out);
            assert_eq!(out[0].to_bits(), cb1.to_bits(), "k = {k}");
        }
    }

    #[test]
    fn paper_turbulence_is_pi_deg_per_s() {
        // Position 3 deg sin(2 pi t / 6): its rate amplitude is 3 * 2 pi / 6 = pi deg/s.
        assert!(close(CB1_AMPLITUDE, 3.0 * TAU * CB1_FREQUENCY_HZ, 1e-15));
        let p = build(&ProfileParams::cb1());
        // Quarter period 1.5 s: the peak; angle over half a period 3 s: 2 * 3 deg.
        assert!(close(p.rate(1.5), PI * D2R, 1e-15));
        assert!(close(p.angle(3.0), 6.0 * D2R, 1e-14));
        assert!(close(p.angle(6.0), 0.0, 1e-14));
    }

    #[test]
    fn sine_against_closed_form() {
        let p = build(&ProfileParams::Sine {
            amplitude: 2.0,
            frequency_hz: 0.7,
            phase_deg: 30.0,
        });
        let (a, w, ph) = (2.0 * D2R, TAU * 0.7, 30.0 * D2R);
        for i in 0..200 {
            let t = f64::from(i) * 0.037 - 1.0;
            assert!(close(p.rate(t), a * (w * t + ph).sin(), 1e-15));
            let angle = a / w * (ph.cos() - (w * t + ph).cos());
            assert!(close(p.angle(t), angle, 1e-15));
        }
        // Numerical integral of the rate (Simpson) matches the angle.
        let n = 2000;
        let h = 3.0 / f64::from(n);
        let mut s = p.rate(0.0) + p.rate(3.0);
        for i in 1..n {
            s += if i % 2 == 1 { 4.0 } else { 2.0 } * p.rate(f64::from(i) * h);
        }
        assert!(close(s * h / 3.0, p.angle(3.0), 1e-12));
        // Zero frequency: a constant A sin(phase).
        let c = build(&ProfileParams::Sine {
            amplitude: 2.0,
            frequency_hz: 0.0,
            phase_deg: 30.0,
        });
        assert!(close(c.rate(5.0), a * 0.5, 1e-16));
        assert!(close(c.angle(5.0), a * 0.5 * 5.0, 1e-15));
    }

    fn max_stage_error(p: &Profile, ts: f64, n_sub: usize, periods: u32) -> f64 {
        let hs = ts / n_sub as f64 / 2.0;
        let mut out = vec![0.0; 2 * n_sub + 1];
        let mut worst: f64 = 0.0;
        for k in 0..periods {
            let t0 = f64::from(k) * ts;
            p.fill_stages(t0, hs, &mut out);
            for (j, v) in out.iter().enumerate() {
                worst = worst.max((v - p.rate(t0 + j as f64 * hs)).abs());
            }
        }
        worst
    }

    #[test]
    fn fill_stages_agrees_with_rate_over_a_long_run() {
        // `rate` itself rounds its argument `omega t + phase` to about
        // `eps theta`, so the bound is the rotation's own error (21 rotations
        // of a few ulp each, 1e-14) plus that rounding, 4 eps theta_max.
        let bound = |a: f64, theta_max: f64| a * (1e-14 + 4.0 * f64::EPSILON * theta_max);
        let mut p = build(&ProfileParams::cb1());
        let a = PI * D2R;
        // 12000 periods of CB-1 (theta up to 4 pi), without and with the cached rotation.
        let e = max_stage_error(&p, 1e-3, 10, 12_000);
        assert!(e <= bound(a, 4.0 * PI), "{e}");
        p.prepare(0.5e-4, 21);
        let e = max_stage_error(&p, 1e-3, 10, 12_000);
        assert!(e <= bound(a, 4.0 * PI), "{e}");
        // A faster sine, shifted far in time (its phase stays reduced), coarser steps.
        let q = build(&ProfileParams::Sine {
            amplitude: 5.0,
            frequency_hz: 13.0,
            phase_deg: 10.0,
        })
        .with_time_shift(1000.0);
        let e = max_stage_error(&q, 2e-3, 20, 3000);
        assert!(e <= bound(5.0 * D2R, TAU * 13.0 * 6.0 + TAU), "{e}");
    }

    #[test]
    fn multisine_is_the_sum_of_its_sines() {
        let c1 = SineComponent {
            amplitude: 90.0,
            frequency_hz: 1.0 / 6.0,
            phase_deg: 90.0,
        };
        let c2 = SineComponent {
            amplitude: 60.0,
            frequency_hz: 1.0 / 3.0,
            phase_deg: 90.0,
        };
        let both = build(&ProfileParams::Multisine {
            components: vec![c1.clone(), c2.clone()],
        });
        let one = |c: &SineComponent| {
            build(&ProfileParams::Sine {
                amplitude: c.amplitude,
                frequency_hz: c.frequency_hz,
                phase_deg: c.phase_deg,
            })
        };
        let (p1, p2) = (one(&c1), one(&c2));
        let mut out = [0.0; 21];
        for k in 0..500 {
            let t = f64::from(k) * 0.013;
            assert!(close(both.rate(t), p1.rate(t) + p2.rate(t), 1e-15));
            assert!(close(both.angle(t), p1.angle(t) + p2.angle(t), 1e-14));
            // Eq. (20)-like cosines: pi/2 cos + pi/3 cos, in rad/s.
            let direct = 90.0 * D2R * (TAU / 6.0 * t).cos() + 60.0 * D2R * (TAU / 3.0 * t).cos();
            assert!(close(both.rate(t), direct, 1e-14));
            both.fill_stages(t, 5e-5, &mut out);
            assert_eq!(out[0].to_bits(), both.rate(t).to_bits());
            for (j, v) in out.iter().enumerate() {
                assert!(close(*v, both.rate(t + j as f64 * 5e-5), 1e-14));
            }
        }
        assert!(close(both.rate_bound(), 150.0 * D2R, 1e-15));
        assert!(build(&ProfileParams::Multisine { components: vec![] }).is_zero());
    }

    #[test]
    fn multisine_phase_offset_is_a_time_shift() {
        let ms = build(&ProfileParams::Multisine {
            components: vec![
                SineComponent {
                    amplitude: 1.0,
                    frequency_hz: 0.5,
                    phase_deg: 0.0,
                },
                SineComponent {
                    amplitude: 2.0,
                    frequency_hz: 1.5,
                    phase_deg: 20.0,
                },
            ],
        });
        // Phase pi of the fundamental (0.5 Hz) = a shift of 1 s.
        let shifted = ms.with_phase_offset(PI);
        for k in 0..100 {
            let t = f64::from(k) * 0.07;
            assert!(close(shifted.rate(t), ms.rate(t + 1.0), 1e-14));
            assert!(close(
                shifted.angle(t),
                ms.angle(t + 1.0) - ms.angle(1.0),
                1e-14
            ));
        }
        let s = build(&ProfileParams::cb1()).with_phase_offset(0.5);
        assert!(close(s.rate(0.0), PI * D2R * 0.5f64.sin(), 1e-16));
    }

    const REC: &str = "time,rate\n0,0\n1,10\n3,-10\n4,0\n";

    /// The record above, by hand, in deg/s.
    fn rec_deg(t: f64) -> f64 {
        if t <= 0.0 {
            0.0
        } else if t < 1.0 {
            10.0 * t
        } else if t < 3.0 {
            10.0 - 10.0 * (t - 1.0)
        } else if t < 4.0 {
            -10.0 + 10.0 * (t - 3.0)
        } else {
            0.0
        }
    }

    #[test]
    fn recorded_interpolates_and_holds() {
        let p = recorded(REC, false).unwrap();
        for k in -20..60 {
            let t = f64::from(k) * 0.1;
            assert!(close(p.rate(t), rec_deg(t) * D2R, 1e-14), "t = {t}");
        }
        let h = recorded("time,rate\n1,5\n2,7\n", false).unwrap();
        assert!(close(h.rate(-3.0), 5.0 * D2R, 1e-16));
        assert!(close(h.rate(9.0), 7.0 * D2R, 1e-16));
        // Angle: triangles 5 (0..2) and -5 (2..4) deg; held 0 after.
        assert!(close(p.angle(1.0), 5.0 * D2R, 1e-14));
        assert!(close(p.angle(2.0), 10.0 * D2R, 1e-14));
        assert!(close(p.angle(2.5), (10.0 - 1.25) * D2R, 1e-14));
        assert!(close(p.angle(10.0), 0.0, 1e-14));
        // Held values integrate linearly, also before the record.
        assert!(close(h.angle(0.5), 5.0 * 0.5 * D2R, 1e-15));
        assert!(close(h.angle(3.0), (5.0 + 6.0 + 7.0) * D2R, 1e-14));
        // Scale.
        let s = Profile::from_table(
            &table(REC),
            Path::new("x"),
            "time",
            "rate",
            -2.0,
            false,
            "k",
        )
        .unwrap();
        assert!(close(s.rate(0.5), -10.0 * D2R, 1e-15));
        assert!(close(s.rate_bound(), 20.0 * D2R, 1e-15));
    }

    #[test]
    fn recorded_repeats() {
        let p = recorded(REC, true).unwrap();
        for k in -100..200 {
            let t = f64::from(k) * 0.1 + 0.01;
            let r = rec_deg(t.rem_euclid(4.0)) * D2R;
            assert!(close(p.rate(t), r, 1e-13), "t = {t}");
        }
        // One period integrates to 0: the angle is periodic.
        assert!(close(p.angle(41.0), p.angle(1.0), 1e-12));
        assert!(close(p.angle(-3.0), p.angle(1.0), 1e-12));
        // A record whose mean is not 0 accumulates an angle per period.
        let q = recorded("time,rate\n0,1\n2,1\n", true).unwrap();
        assert!(close(q.angle(7.0), 7.0 * D2R, 1e-13));
    }

    #[test]
    fn recorded_fill_stages_equal_rate_bit_for_bit() {
        let mut text = String::from("time,rate\n");
        for i in 0..400 {
            let t = f64::from(i) * 0.0137 + 0.2 * (f64::from(i) * 0.9).sin().abs() * 0.01;
            text.push_str(&format!("{t},{}\n", (t * 3.0).sin() * 7.0));
        }
        for repeat in [false, true] {
            let p = recorded(&text, repeat).unwrap().with_time_shift(0.3);
            let mut out = [0.0; 21];
            for k in 0..7000 {
                let t0 = f64::from(k) * 1e-3 - 0.5;
                p.fill_stages(t0, 5e-5, &mut out);
                for (j, v) in out.iter().enumerate() {
                    assert_eq!(v.to_bits(), p.rate(t0 + j as f64 * 5e-5).to_bits());
                }
            }
        }
    }

    #[test]
    fn recorded_time_shift_and_phase() {
        let p = recorded(REC, true).unwrap();
        // Phase pi = half the 4 s record = 2 s.
        let s = p.with_phase_offset(PI);
        for k in 0..50 {
            let t = f64::from(k) * 0.13;
            assert!(close(s.rate(t), p.rate(t + 2.0), 1e-14));
            assert!(close(s.angle(t), p.angle(t + 2.0) - p.angle(2.0), 1e-13));
        }
        assert!(close(s.angle(0.0), 0.0, 1e-16));
    }

    #[test]
    fn recorded_errors_name_file_row_and_key() {
        let e = recorded("time,rate\n0,0\n1,1\n1,2\n", false)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("`carrier.yaw.time_column`")
                && e.contains("turb.csv, row 3")
                && e.contains("row 2"),
            "{e}"
        );
        let e = recorded("time,rate\n0,0\n2,1\n1,2\n", false)
            .unwrap_err()
            .to_string();
        assert!(e.contains("row 3"), "{e}");
        let e = recorded("time,rate\n0,0\nNaN,1\n", false)
            .unwrap_err()
            .to_string();
        assert!(e.contains("turb.csv, row 2") && e.contains("finite"), "{e}");
        let e = recorded("time,rate\n0,0\n1,inf\n", false)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("`carrier.yaw.rate_column`") && e.contains("row 2"),
            "{e}"
        );
        let e = recorded("time,rate\n0,0\n", false).unwrap_err().to_string();
        assert!(e.contains("at least 2 rows"), "{e}");
        let e = Profile::from_table(
            &table(REC),
            Path::new("turb.csv"),
            "t",
            "rate",
            1.0,
            false,
            "c",
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("missing column `t`"), "{e}");
    }

    #[test]
    fn recorded_file_is_read_relative_to_the_base_dir() {
        let dir = std::env::temp_dir().join(format!("ispkit-carrier-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("turb.csv"), "# turntable log\ns,w\n0,0\n2,4\n").unwrap();
        let params = ProfileParams::Recorded {
            file: PathBuf::from("turb.csv"),
            time_column: "s".into(),
            rate_column: "w".into(),
            scale: 0.5,
            repeat: false,
        };
        let p = params.try_build("carrier.yaw", &dir).unwrap();
        assert!(close(p.rate(1.0), 1.0 * D2R, 1e-16));
        // A bad record in a file names the file and row.
        std::fs::write(dir.join("bad.csv"), "s,w\n0,0\n0,4\n").unwrap();
        let bad = ProfileParams::Recorded {
            file: PathBuf::from("bad.csv"),
            time_column: "s".into(),
            rate_column: "w".into(),
            scale: 1.0,
            repeat: false,
        };
        let e = bad.try_build("carrier.yaw", &dir).unwrap_err().to_string();
        assert!(e.contains("bad.csv, row 2"), "{e}");
        let missing = ProfileParams::Recorded {
            file: PathBuf::from("nope.csv"),
            time_column: "s".into(),
            rate_column: "w".into(),
            scale: 1.0,
            repeat: false,
        };
        assert!(matches!(
            missing.try_build("c", &dir),
            Err(SimError::Table(_))
        ));
        std::fs::remove_dir_all(&dir).unwrap();
        let empty = ProfileParams::Recorded {
            file: PathBuf::new(),
            time_column: "s".into(),
            rate_column: "w".into(),
            scale: 1.0,
            repeat: false,
        };
        let e = empty
            .try_build("carrier.yaw", Path::new("."))
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("`carrier.yaw.file`"), "{e}");
    }

    #[test]
    fn validation_names_the_key_path() {
        let carrier = CarrierParams {
            pitch: ProfileParams::Sine {
                amplitude: f64::NAN,
                frequency_hz: 1.0,
                phase_deg: 0.0,
            },
            ..CarrierParams::default()
        };
        let e = carrier
            .try_build("carrier", Path::new("."))
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("`carrier.pitch.amplitude`"), "{e}");
        let ms = ProfileParams::Multisine {
            components: vec![
                SineComponent::default(),
                SineComponent {
                    frequency_hz: -1.0,
                    ..SineComponent::default()
                },
            ],
        };
        let e = ms
            .try_build("carrier.roll", Path::new("."))
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("`carrier.roll.components[1].frequency_hz`"),
            "{e}"
        );
        let el = ElevationParams {
            ieg: AngleProfileParams::Sine {
                mean_deg: 60.0,
                amplitude_deg: 30.0,
                frequency_hz: 0.1,
                phase_deg: 0.0,
            },
            ..ElevationParams::default()
        };
        let e = el.try_build("elevation").unwrap_err().to_string();
        assert!(
            e.starts_with("`elevation.ieg.amplitude_deg`") && e.contains("90"),
            "{e}"
        );
        let el = ElevationParams {
            oeg: AngleProfileParams::Fixed { angle_deg: -90.0 },
            ..ElevationParams::default()
        };
        let e = el.try_build("elevation").unwrap_err().to_string();
        assert!(e.starts_with("`elevation.oeg.angle_deg`"), "{e}");
    }

    #[test]
    fn carrier_fills_all_axes() {
        let mut c = CarrierParams {
            roll: ProfileParams::Zero,
            pitch: ProfileParams::Sine {
                amplitude: 1.0,
                frequency_hz: 2.0,
                phase_deg: 45.0,
            },
            yaw: ProfileParams::cb1(),
        }
        .try_build("carrier", Path::new("."))
        .unwrap();
        c.prepare(5e-5, 21);
        let mut out = [[f64::NAN; 3]; 21];
        for k in 0..300 {
            let t0 = f64::from(k) * 1e-3;
            c.fill_stages(t0, 5e-5, &mut out);
            for (j, w) in out.iter().enumerate() {
                let r = c.rates(t0 + j as f64 * 5e-5);
                assert_eq!(w[0].to_bits(), 0.0f64.to_bits());
                for a in 1..3 {
                    assert!(close(w[a], r[a], 1e-15), "{a} {j}");
                }
            }
        }
        let a = c.angles(1.5);
        assert!(close(a[2], 3.0 * D2R, 1e-14));
        assert!(close(a[0], 0.0, 0.0));
        let s = c.scaled(2.0).with_phase_offset(PI);
        assert!(close(s.rates(1.5)[2], -2.0 * PI * D2R, 1e-15));
    }

    #[test]
    fn moving_stages_leave_zero_axes_and_equal_a_full_fill() {
        let c = CarrierParams {
            roll: ProfileParams::Zero,
            pitch: ProfileParams::Sine {
                amplitude: 1.0,
                frequency_hz: 2.0,
                phase_deg: 45.0,
            },
            yaw: ProfileParams::cb1(),
        }
        .try_build("carrier", Path::new("."))
        .unwrap();
        let lanes = [c.with_phase_offset(0.3), c.scaled(1.1)];
        let both = CarrierLanes::new(&c, &lanes);
        let full = |t0: f64| {
            let mut out = [
                vec![[f64::NAN; 2]; 21],
                vec![[f64::NAN; 2]; 21],
                vec![[f64::NAN; 2]; 21],
            ];
            let [x, y, z] = &mut out;
            both.fill_stages(t0, 5e-5, x, y, z);
            out
        };
        let mut moving = [vec![[0.0; 2]; 21], vec![[0.0; 2]; 21], vec![[0.0; 2]; 21]];
        // A marker in the zero axis: it is not rewritten.
        moving[0][3][1] = 7.0;
        for k in 0..50 {
            let t0 = f64::from(k) * 1e-3;
            let [x, y, z] = &mut moving;
            both.fill_moving_stages(t0, 5e-5, x, y, z);
            let f = full(t0);
            assert_eq!(moving[0][3][1].to_bits(), 7.0f64.to_bits());
            for axis in 1..3 {
                for (a, b) in moving[axis].iter().zip(&f[axis]) {
                    assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits), "axis {axis}");
                }
            }
            assert!(f[0].iter().flatten().all(|v| v.to_bits() == 0));
        }
    }

    #[test]
    fn defaults_and_toml() {
        let c: CarrierParams = toml::from_str("").unwrap();
        assert_eq!(c, CarrierParams::default());
        assert_eq!(c.yaw, ProfileParams::cb1());
        let c: CarrierParams =
            toml::from_str("[yaw]\nkind = \"sine\"\nphase_deg = 10.0\n").unwrap();
        assert_eq!(
            c.yaw,
            ProfileParams::Sine {
                amplitude: PI,
                frequency_hz: 1.0 / 6.0,
                phase_deg: 10.0
            }
        );
        let c: CarrierParams =
            toml::from_str("[roll]\nkind = \"recorded\"\nfile = \"a.csv\"\n").unwrap();
        assert!(
            matches!(c.roll, ProfileParams::Recorded { scale, repeat: false, .. } if close(scale, 1.0, 0.0))
        );
        assert!(
            toml::from_str::<CarrierParams>("[yaw]\nkind = \"sine\"\namplitud = 1.0\n").is_err()
        );
        assert!(toml::from_str::<CarrierParams>("[yaw]\nkind = \"saw\"\n").is_err());
        let text = toml::to_string(&CarrierParams::default()).unwrap();
        assert_eq!(
            toml::from_str::<CarrierParams>(&text).unwrap(),
            CarrierParams::default()
        );
        let e: ElevationParams = toml::from_str("").unwrap();
        let e = e.try_build("elevation").unwrap();
        assert!(close(e.observer_denominator_bound(), 1.0, 0.0));
        assert_eq!(e.angles(3.0).map(f64::to_bits), [0, 0]);
    }

    #[test]
    fn elevation_angles_and_rates() {
        let e = ElevationParams {
            oeg: AngleProfileParams::Fixed { angle_deg: 30.0 },
            ieg: AngleProfileParams::Sine {
                mean_deg: 10.0,
                amplitude_deg: 20.0,
                frequency_hz: 0.5,
                phase_deg: 0.0,
            },
        }
        .try_build("elevation")
        .unwrap();
        let w = PI;
        for k in 0..100 {
            let t = f64::from(k) * 0.05;
            let [oe, ie] = e.angles(t);
            assert!(close(oe, 30.0 * D2R, 1e-16));
            assert!(close(ie, (10.0 + 20.0 * (w * t).sin()) * D2R, 1e-15));
            let [roe, rie] = e.rates(t);
            assert!(close(roe, 0.0, 0.0));
            // Central difference of the angle.
            let d = (e.angles(t + 1e-6)[1] - e.angles(t - 1e-6)[1]) / 2e-6;
            assert!(close(rie, d, 1e-8));
        }
        // Largest sum 30 + 30 = 60 deg.
        assert!(close(e.observer_denominator_bound(), 0.5, 1e-15));
        // Sums reaching 90 deg are accepted; the bound is then (about) 0.
        let e = ElevationParams {
            oeg: AngleProfileParams::Fixed { angle_deg: 45.0 },
            ieg: AngleProfileParams::Fixed { angle_deg: 50.0 },
        }
        .try_build("elevation")
        .unwrap();
        assert!(e.observer_denominator_bound().abs() < 1e-15);
    }
}
