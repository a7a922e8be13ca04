//! PI controller of the velocity-stabilized loop, with the bound of control
//! quantity and integrator anti-windup (Section II.B, Fig. 1).
//!
//! Difference equation, at each control period `k` (error `e` in deg/s,
//! output `v` in V):
//!
//! ```text
//! I(k)  = I(k-1) + Ts e(k)                       (integrator, deg)
//! v(k)  = clamp(kp e(k) + ki I(k) + ff(k), v_min, v_max)
//! ```
//!
//! `ff` is an additive feed-forward (the NFFCS voltage) that is summed before
//! the bound, so the bound limits the total voltage applied to the amplifier.
//! With [`AntiWindup::None`] this is exactly the PI of the CB-1 benchmark.

use crate::error::{Error, Range, finite, sample_time};
use crate::math::clamp;
use crate::status::Status;
use macro_rules_attribute::apply;

/// How the integrator is kept from winding up while the output is bounded.
#[apply(settings!)]
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum AntiWindup {
    /// The integrator always integrates (the paper's and CB-1's plain PI).
    None,
    /// Conditional integration: the step is skipped when the output is at its
    /// bound and the error would drive it further out.
    #[default]
    Conditional,
    /// Back-calculation: the integrator is driven by `(v_bounded - v_unbounded) / (ki tt)`.
    BackCalculation {
        /// Tracking time constant `tt`, s.
        tracking_time: f64,
    },
}

/// Physical settings of the PI controller.
#[apply(settings!)]
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", serde(default))]
pub struct PiParams {
    /// Proportional gain, V/(deg/s).
    pub kp: f64,
    /// Integral gain, V/deg.
    pub ki: f64,
    /// Lower bound of the control voltage, V.
    pub v_min: f64,
    /// Upper bound of the control voltage, V.
    pub v_max: f64,
    /// Anti-windup scheme.
    #[cfg_attr(feature = "serde", serde(default))]
    pub anti_windup: AntiWindup,
}

impl Default for PiParams {
    /// The CB-1 controller: kp = 0.5 V/(deg/s), ki = 20 V/deg, bound ±10 V.
    fn default() -> Self {
        PiParams {
            kp: 0.5,
            ki: 20.0,
            v_min: -10.0,
            v_max: 10.0,
            anti_windup: AntiWindup::Conditional,
        }
    }
}

/// Accepted `kp` (proportional gain).
pub const KP_RANGE: Range = Range::NON_NEGATIVE;
/// Accepted `ki` (integral gain).
pub const KI_RANGE: Range = Range::NON_NEGATIVE;
/// What `v_min` and `v_max` (each finite) must satisfy.
pub const V_MAX_RULE: &str = "must be greater than v_min";
/// Accepted back-calculation `tracking_time`, s.
pub const TRACKING_TIME_RANGE: Range = Range::POSITIVE;
/// What the back-calculation `tracking_time` must also satisfy.
pub const TRACKING_TIME_RULE: &str = "must be at least one sample time";

impl PiParams {
    /// Validates the settings and builds the configuration for sample time `ts` (s).
    pub fn try_build(&self, ts: f64) -> Result<PiConfig, Error> {
        let ts = sample_time(ts)?;
        let kp = KP_RANGE.check("kp", self.kp)?;
        let ki = KI_RANGE.check("ki", self.ki)?;
        let v_min = finite("v_min", self.v_min)?;
        let v_max = finite("v_max", self.v_max)?;
        if v_min >= v_max {
            return Err(Error::Inconsistent {
                field: "v_max",
                rule: V_MAX_RULE,
            });
        }
        let back_gain = match self.anti_windup {
            AntiWindup::BackCalculation { tracking_time } => {
                let tt = TRACKING_TIME_RANGE.check("anti_windup.tracking_time", tracking_time)?;
                if tt < ts {
                    return Err(Error::Inconsistent {
                        field: "anti_windup.tracking_time",
                        rule: TRACKING_TIME_RULE,
                    });
                }
                if ki > 0.0 { 1.0 / (ki * tt) } else { 0.0 }
            }
            _ => 0.0,
        };
        Ok(PiConfig {
            ts,
            kp,
            ki,
            v_min,
            v_max,
            anti_windup: self.anti_windup,
            back_gain,
        })
    }
}

/// Validated PI coefficients; shared by any number of [`PiState`]s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PiConfig {
    ts: f64,
    kp: f64,
    ki: f64,
    v_min: f64,
    v_max: f64,
    anti_windup: AntiWindup,
    back_gain: f64,
}

/// Mutable state of a PI controller.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PiState {
    /// Integral of the error, deg.
    pub integral: f64,
    /// Last output, V.
    pub output: f64,
}

impl PiConfig {
    /// Sample time, s.
    pub fn ts(&self) -> f64 {
        self.ts
    }

    /// Proportional gain, V/(deg/s).
    pub fn kp(&self) -> f64 {
        self.kp
    }

    /// Integral gain, V/deg.
    pub fn ki(&self) -> f64 {
        self.ki
    }

    /// The bound of control quantity `(v_min, v_max)`, V.
    pub fn bound(&self) -> (f64, f64) {
        (self.v_min, self.v_max)
    }

    /// One control period: error `e` (deg/s) and feed-forward `ff` (V) to the
    /// bounded voltage (V).
    ///
    /// A non-finite `e` or `ff` leaves the state untouched and repeats the last
    /// output, flagged [`Status::NON_FINITE_INPUT`].
    #[inline]
    pub fn update(&self, state: &mut PiState, e: f64, ff: f64) -> (f64, Status) {
        if !(e.is_finite() && ff.is_finite()) {
            return (state.output, Status::NON_FINITE_INPUT);
        }
        let mut status = Status::OK;
        let mut integral = state.integral + self.ts * e;
        let unbounded = self.kp * e + self.ki * integral + ff;
        if !unbounded.is_finite() {
            return (state.output, Status::NON_FINITE_RESULT);
        }
        let v = clamp(unbounded, self.v_min, self.v_max);
        if unbounded > self.v_max || unbounded < self.v_min {
            status |= Status::SATURATED;
            match self.anti_windup {
                AntiWindup::None => {}
                AntiWindup::Conditional => {
                    // Skip the step that would push further into the bound.
                    if (unbounded > self.v_max && e > 0.0) || (unbounded < self.v_min && e < 0.0) {
                        integral = state.integral;
                    }
                }
                AntiWindup::BackCalculation { .. } => {
                    integral += self.ts * self.back_gain * (v - unbounded);
                }
            }
        }
        if !integral.is_finite() {
            return (state.output, status | Status::NON_FINITE_RESULT);
        }
        state.integral = integral;
        state.output = v;
        (v, status)
    }
}

/// A PI controller: configuration and state together.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pi {
    config: PiConfig,
    state: PiState,
    status: Status,
}

impl Pi {
    /// A controller at rest (zero integral).
    pub fn new(config: PiConfig) -> Self {
        Pi {
            config,
            state: PiState::default(),
            status: Status::OK,
        }
    }

    /// See [`PiConfig::update`].
    #[inline]
    pub fn update(&mut self, e: f64, ff: f64) -> f64 {
        let (v, status) = self.config.update(&mut self.state, e, ff);
        self.status = status;
        v
    }

    /// Back to rest.
    pub fn reset(&mut self) {
        self.state = PiState::default();
        self.status = Status::OK;
    }

    /// Replaces the gains mid-run without a jump of the output: the integral is
    /// rescaled so that `ki I` is unchanged.
    pub fn set_config(&mut self, config: PiConfig) {
        if config.ki > 0.0 {
            self.state.integral *= self.config.ki / config.ki;
        }
        self.config = config;
    }

    /// The configuration.
    pub fn config(&self) -> &PiConfig {
        &self.config
    }

    /// The state.
    pub fn state(&self) -> &PiState {
        &self.state
    }

    /// Flags of the last update.
    pub fn status(&self) -> Status {
        self.status
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn cb1(anti_windup: AntiWindup) -> Pi {
        Pi::new(
            PiParams {
                anti_windup,
                ..PiParams::default()
            }
            .try_build(1e-3)
            .unwrap(),
        )
    }

    #[test]
    fn hand_computed_steps() {
        // e = 1, 2: I = 0.001, 0.003; v = 0.5 + 20*0.001 = 0.52, 1.0 + 0.06 = 1.06.
        let mut pi = cb1(AntiWindup::None);
        assert!((pi.update(1.0, 0.0) - 0.52).abs() < 1e-15);
        assert!((pi.update(2.0, 0.1) - 1.16).abs() < 1e-15);
        assert!((pi.state().integral - 0.003).abs() < 1e-18);
    }

    #[test]
    fn bound_holds_and_is_flagged() {
        let mut pi = cb1(AntiWindup::None);
        assert_eq!(pi.update(100.0, 0.0).to_bits(), 10.0f64.to_bits());
        assert!(pi.status().contains(Status::SATURATED));
        assert_eq!(pi.update(-100.0, -5.0).to_bits(), (-10.0f64).to_bits());
    }

    #[test]
    fn conditional_integration_stops_windup() {
        let mut plain = cb1(AntiWindup::None);
        let mut guarded = cb1(AntiWindup::Conditional);
        for _ in 0..1000 {
            plain.update(30.0, 0.0);
            guarded.update(30.0, 0.0);
        }
        // Plain: 1 s of e = 30 integrated, I = 30 deg. Guarded: only until the
        // bound is reached (at 15 + 20 I >= 10 it already is: I stays 0).
        assert!((plain.state().integral - 30.0).abs() < 1e-9);
        assert!(guarded.state().integral.abs() < 1e-12);
        // Reversal recovers at once with the guard.
        assert!(guarded.update(-1.0, 0.0) < 0.0);
        assert!(plain.update(-1.0, 0.0) >= 10.0 - 1e-12);
    }

    #[test]
    fn back_calculation_bleeds_the_integrator() {
        let mut pi = cb1(AntiWindup::BackCalculation {
            tracking_time: 0.01,
        });
        for _ in 0..1000 {
            pi.update(1.0, 0.0);
        }
        // Discrete equilibrium: with I' = I + ts e the step adds
        // ts (10 - 0.5 - 20 I') / (20 * 0.01), so ts e + that = 0 gives
        // I' = 9.7 / 20 and the stored I = I' - ts e.
        let expected = 9.7 / 20.0 - 1e-3;
        assert!((pi.state().integral - expected).abs() < 1e-6);
    }

    #[test]
    fn try_build_names_the_field() {
        let bad = PiParams {
            kp: f64::NAN,
            ..PiParams::default()
        };
        assert_eq!(bad.try_build(1e-3), Err(Error::NonFinite("kp")));
        let bad = PiParams {
            v_min: 1.0,
            v_max: 1.0,
            ..PiParams::default()
        };
        crate::error::assert_inconsistent(bad.try_build(1e-3), "v_max");
        assert!(PiParams::default().try_build(0.0).is_err());
    }

    #[test]
    fn gain_change_is_bumpless() {
        let mut pi = cb1(AntiWindup::None);
        for _ in 0..10 {
            pi.update(1.0, 0.0);
        }
        let before = pi.config().ki() * pi.state().integral;
        let new = PiParams {
            ki: 40.0,
            ..PiParams::default()
        }
        .try_build(1e-3)
        .unwrap();
        pi.set_config(new);
        assert!((pi.config().ki() * pi.state().integral - before).abs() < 1e-15);
        pi.reset();
        assert_eq!(pi.state(), &PiState::default());
    }

    proptest! {
        #[test]
        fn any_input_gives_a_bounded_finite_output(
            inputs in proptest::collection::vec(
                (crate::demo::any_rate(), prop_oneof![any::<f64>(), -1.0..1.0f64]), 1..200),
            mode in 0..3usize,
        ) {
            let aw = [AntiWindup::None, AntiWindup::Conditional,
                      AntiWindup::BackCalculation { tracking_time: 0.05 }][mode];
            let mut pi = cb1(aw);
            for (e, ff) in inputs {
                let v = pi.update(e, ff);
                prop_assert!(v.is_finite() && (-10.0..=10.0).contains(&v));
                prop_assert!(pi.state().integral.is_finite());
            }
        }
    }
}
