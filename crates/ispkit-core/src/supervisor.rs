//! Supervisor of the adaptive loop: falls back from MRAC to PI + NFFCS when
//! the adaptive loop misbehaves, and returns when it is healthy again, with a
//! bumpless (blended) transfer both ways.
//!
//! The supervisor watches, at each velocity-loop period:
//! - the MRAC's prediction error `e = w2(k) - b0 u(k-1) - s0 w2(k-1)`: too
//!   large (`|e| > error_threshold`) for longer than `error_time`;
//! - the adaptive parameter held at its projection bound
//!   ([`Status::PARAMETER_AT_BOUND`]) for longer than `bound_time`;
//! - fault flags of the sensors and blocks ([`Status::NON_FINITE_INPUT`],
//!   [`Status::NON_FINITE_RESULT`], [`Status::SINGULAR`]): at once.
//!
//! On a trigger it moves the velocity-loop error from the MRAC's `u - w2` to
//! the fixed loop's `u_ref - w1` over `blend_time`; after `recovery_time`
//! without faults and with a small prediction error it moves back over
//! `blend_time`. Meanwhile the MRAC adapts on the command equivalent to what
//! was applied, so it is ready when it takes over again. The output is the weight
//! `beta` of the fallback loop, `e = (1 - beta) e_mrac + beta e_fallback`.

use crate::error::{Error, Range};
use crate::status::Status;
use macro_rules_attribute::apply;

/// Settings of the supervisor, in seconds and deg/s.
#[apply(settings!)]
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", serde(default))]
pub struct SupervisorParams {
    /// Whether the supervisor acts (off: MRAC always, as the paper runs it).
    pub enabled: bool,
    /// Prediction error counted as bad, deg/s.
    pub error_threshold: f64,
    /// How long a bad prediction error is tolerated, s.
    pub error_time: f64,
    /// How long `s0` may sit at its bound, s.
    pub bound_time: f64,
    /// Fault-free time before returning to the adaptive loop, s.
    pub recovery_time: f64,
    /// Duration of the bumpless transfer, s.
    pub blend_time: f64,
}

impl Default for SupervisorParams {
    /// Off; when switched on: 1 deg/s for 50 ms, 0.5 s at the bound, 2 s to
    /// recover, 50 ms blends.
    fn default() -> Self {
        SupervisorParams {
            enabled: false,
            error_threshold: 1.0,
            error_time: 0.05,
            bound_time: 0.5,
            recovery_time: 2.0,
            blend_time: 0.05,
        }
    }
}

/// Validated supervisor settings, in periods.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SupervisorConfig {
    enabled: bool,
    threshold: f64,
    error_periods: u32,
    bound_periods: u32,
    recovery_periods: u32,
    blend_step: f64,
}

/// Accepted `error_threshold`.
pub const ERROR_THRESHOLD_RANGE: Range = Range::POSITIVE;
/// Accepted durations (`error_time`, `bound_time`, `recovery_time`,
/// `blend_time`), s; they must also count fewer than 2^32 periods.
pub const TIME_RANGE: Range = Range::NON_NEGATIVE;
/// What the durations must also satisfy.
pub const TIME_RULE: &str = "[0, 4294967295 ts] s: at most 2^32 - 1 periods";

fn periods(field: &'static str, seconds: f64, ts: f64) -> Result<u32, Error> {
    let s = TIME_RANGE.check(field, seconds)?;
    // Round to the nearest period (s >= 0; no `f64::round` without std).
    let n = s / ts + 0.5;
    if n >= f64::from(u32::MAX) {
        return Err(Error::OutOfRange {
            field,
            value: s,
            min: 0.0,
            max: f64::from(u32::MAX) * ts,
            inclusive: true,
        });
    }
    Ok(n as u32)
}

impl SupervisorParams {
    /// Validates for the velocity-loop period `ts` (s).
    pub fn try_build(&self, ts: f64) -> Result<SupervisorConfig, Error> {
        let ts = crate::error::sample_time(ts)?;
        let threshold = ERROR_THRESHOLD_RANGE.check("error_threshold", self.error_threshold)?;
        let blend = periods("blend_time", self.blend_time, ts)?;
        Ok(SupervisorConfig {
            enabled: self.enabled,
            threshold,
            error_periods: periods("error_time", self.error_time, ts)?,
            bound_periods: periods("bound_time", self.bound_time, ts)?,
            recovery_periods: periods("recovery_time", self.recovery_time, ts)?,
            blend_step: if blend == 0 {
                1.0
            } else {
                1.0 / f64::from(blend)
            },
        })
    }
}

/// Which loop the supervisor has chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Choice {
    /// The MRAC drives the velocity loop.
    #[default]
    Adaptive,
    /// PI + NFFCS alone.
    Fallback,
}

/// State of the supervisor.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SupervisorState {
    /// The chosen loop.
    pub choice: Choice,
    /// Weight of the fallback loop, in `[0, 1]`.
    pub beta: f64,
    bad_error: u32,
    at_bound: u32,
    healthy: u32,
    /// Number of switches to the fallback loop so far.
    pub fallbacks: u32,
}

/// Faults that switch to the fallback loop at once.
const FAULTS: Status = Status(0)
    .union_const(Status::NON_FINITE_INPUT)
    .union_const(Status::NON_FINITE_RESULT)
    .union_const(Status::SINGULAR);

impl SupervisorConfig {
    /// Whether the supervisor acts.
    pub fn enabled(&self) -> bool {
        self.enabled
    }

    /// One period: the MRAC's prediction error (deg/s) and the union of the
    /// flags of the sensors' blocks and the MRAC. Returns `beta`.
    #[inline]
    pub fn update(&self, state: &mut SupervisorState, error: f64, flags: Status) -> f64 {
        if !self.enabled {
            *state = SupervisorState::default();
            return 0.0;
        }
        let fault = flags.intersects(FAULTS) || !error.is_finite();
        match state.choice {
            Choice::Adaptive => {
                state.bad_error = if error.abs() > self.threshold {
                    state.bad_error.saturating_add(1)
                } else {
                    0
                };
                state.at_bound = if flags.contains(Status::PARAMETER_AT_BOUND) {
                    state.at_bound.saturating_add(1)
                } else {
                    0
                };
                if fault
                    || state.bad_error > self.error_periods
                    || state.at_bound > self.bound_periods
                {
                    state.choice = Choice::Fallback;
                    state.fallbacks = state.fallbacks.saturating_add(1);
                    state.healthy = 0;
                }
            }
            Choice::Fallback => {
                // The MRAC keeps adapting on the command actually applied
                // (see `Mrac::set_applied_command`), so its prediction error
                // still measures its health.
                let healthy = !fault && error.abs() <= self.threshold;
                state.healthy = if healthy {
                    state.healthy.saturating_add(1)
                } else {
                    0
                };
                if state.healthy > self.recovery_periods {
                    state.choice = Choice::Adaptive;
                    state.bad_error = 0;
                    state.at_bound = 0;
                }
            }
        }
        let target = match state.choice {
            Choice::Adaptive => 0.0,
            Choice::Fallback => 1.0,
        };
        if target > state.beta {
            state.beta = (state.beta + self.blend_step).min(1.0);
        } else if target < state.beta {
            state.beta = (state.beta - self.blend_step).max(0.0);
        }
        state.beta
    }
}

/// A supervisor with its state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Supervisor {
    config: SupervisorConfig,
    state: SupervisorState,
}

impl Supervisor {
    /// A supervisor with the adaptive loop chosen.
    pub fn new(config: SupervisorConfig) -> Self {
        Supervisor {
            config,
            state: SupervisorState::default(),
        }
    }

    /// See [`SupervisorConfig::update`].
    #[inline]
    pub fn update(&mut self, error: f64, flags: Status) -> f64 {
        self.config.update(&mut self.state, error, flags)
    }

    /// Back to the adaptive loop.
    pub fn reset(&mut self) {
        self.state = SupervisorState::default();
    }

    /// The state.
    pub fn state(&self) -> &SupervisorState {
        &self.state
    }

    /// The configuration.
    pub fn config(&self) -> &SupervisorConfig {
        &self.config
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn on() -> Supervisor {
        let p = SupervisorParams {
            enabled: true,
            error_threshold: 1.0,
            error_time: 0.005,
            bound_time: 0.01,
            recovery_time: 0.02,
            blend_time: 0.004,
        };
        Supervisor::new(p.try_build(1e-3).unwrap())
    }

    #[test]
    fn a_sustained_prediction_error_falls_back_and_blends_bumplessly() {
        let mut s = on();
        // 5 bad periods are tolerated (error_time = 5 periods), the 6th switches.
        for _ in 0..5 {
            assert_eq!(s.update(2.0, Status::OK).to_bits(), 0.0f64.to_bits());
        }
        let betas: Vec<f64> = (0..6).map(|_| s.update(2.0, Status::OK)).collect();
        // Blend of 4 periods: 0.25, 0.5, 0.75, 1, 1, 1.
        for (b, e) in betas.iter().zip([0.25, 0.5, 0.75, 1.0, 1.0, 1.0]) {
            assert!((b - e).abs() < 1e-15, "{betas:?}");
        }
        assert_eq!(s.state().fallbacks, 1);
        // 20 healthy periods, then back over 4 periods.
        for _ in 0..20 {
            assert!((s.update(0.1, Status::OK) - 1.0).abs() < 1e-15);
        }
        let back: Vec<f64> = (0..5).map(|_| s.update(0.1, Status::OK)).collect();
        assert!(
            (back[0] - 0.75).abs() < 1e-15 && back[4].abs() < 1e-15,
            "{back:?}"
        );
        assert_eq!(s.state().choice, Choice::Adaptive);
    }

    #[test]
    fn faults_switch_at_once_and_delay_recovery() {
        let mut s = on();
        s.update(0.0, Status::NON_FINITE_INPUT);
        assert_eq!(s.state().choice, Choice::Fallback);
        for _ in 0..15 {
            s.update(0.0, Status::OK);
        }
        s.update(0.0, Status::SINGULAR); // resets the healthy count
        assert_switch_after(&mut s, 20, Status::OK, Choice::Fallback, Choice::Adaptive);
    }

    #[test]
    fn a_parameter_held_at_its_bound_falls_back() {
        let mut s = on();
        // bound_time = 10 periods: tolerated 10 times, the 11th switches.
        assert_switch_after(
            &mut s,
            10,
            Status::PARAMETER_AT_BOUND,
            Choice::Adaptive,
            Choice::Fallback,
        );
    }

    /// Feeds `periods` updates flagged `status` (error 0), after which the
    /// choice is still `before`, then one more, which switches it to `after`.
    #[track_caller]
    fn assert_switch_after(
        s: &mut Supervisor,
        periods: usize,
        status: Status,
        before: Choice,
        after: Choice,
    ) {
        for _ in 0..periods {
            s.update(0.0, status);
        }
        assert_eq!(s.state().choice, before);
        s.update(0.0, status);
        assert_eq!(s.state().choice, after);
    }

    #[test]
    fn disabled_supervisor_never_acts() {
        let mut s = Supervisor::new(SupervisorParams::default().try_build(1e-3).unwrap());
        for _ in 0..100 {
            assert_eq!(
                s.update(f64::NAN, Status::NON_FINITE_INPUT).to_bits(),
                0.0f64.to_bits()
            );
        }
        assert!(
            SupervisorParams {
                error_threshold: 0.0,
                ..Default::default()
            }
            .try_build(1e-3)
            .is_err()
        );
    }

    proptest! {
        #[test]
        fn beta_stays_in_the_unit_interval(
            xs in proptest::collection::vec((any::<f64>(), any::<u16>()), 1..300)
        ) {
            let mut s = on();
            for (e, bits) in xs {
                let b = s.update(e, Status(bits & 0x7f));
                prop_assert!((0.0..=1.0).contains(&b));
            }
        }
    }
}
