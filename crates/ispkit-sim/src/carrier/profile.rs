//! A built rate profile about one axis (zero, sine, multisine or recorded),
//! evaluated at a time or at every RK4 stage time of a control period.

use std::f64::consts::{PI, TAU};
use std::path::{Path, PathBuf};

use ispkit_core::math::deg_to_rad;

use super::{
    CB1_AMPLITUDE, CB1_FREQUENCY_HZ, FREQUENCY_HZ_RANGE, Recorded, SCALE_RANGE, SINE_FINITE_RANGE,
    Sine, key,
};
use crate::error::{SimError, check};
use crate::table::Table;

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
        let amplitude = check(&key(prefix, "amplitude"), self.amplitude, SINE_FINITE_RANGE)?;
        let f = check(
            &key(prefix, "frequency_hz"),
            self.frequency_hz,
            FREQUENCY_HZ_RANGE,
        )?;
        let phase = check(&key(prefix, "phase_deg"), self.phase_deg, SINE_FINITE_RANGE)?;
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

#[derive(Debug, Clone, PartialEq)]
pub(super) enum Kind {
    Zero,
    Sine(Sine),
    Multisine(Vec<Sine>),
    Recorded(Recorded),
}

/// A built rate profile about one axis: rate in rad/s as a function of time in s.
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    pub(super) kind: Kind,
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
        let scale = check(&key(key_prefix, "scale"), scale, SCALE_RANGE)?;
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
    pub(super) fn fill_rows<const N: usize>(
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::carrier::fixtures::*;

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
}
