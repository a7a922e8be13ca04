//! The relative rate estimated from a resolver's angle: a tracking loop or a
//! filtered difference, designed by bandwidth.

use serde::{Deserialize, Serialize};

use super::{TWO_PI, join, wrap_deg};
use crate::error::{SimError, check, in_half_open_range};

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
        let ts = check(&join(prefix, "ts"), ts, crate::timing::TS_RANGE)?;
        let form = match *self {
            RateEstimatorParams::Ideal => Form::Ideal,
            RateEstimatorParams::TrackingLoop {
                bandwidth_hz,
                damping,
                output,
            } => {
                let bw = check(
                    &join(prefix, "bandwidth_hz"),
                    bandwidth_hz,
                    super::RATE_BANDWIDTH_HZ_RANGE,
                )?;
                let zeta = check(&join(prefix, "damping"), damping, super::RATE_DAMPING_RANGE)?;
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
mod tests;
