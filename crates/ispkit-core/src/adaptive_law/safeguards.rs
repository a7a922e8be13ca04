//! The safeguards of both laws (Section III.C and the deployment settings):
//! what each prevents is documented on its field of [`Safeguards`].

use crate::error::{Error, finite};
use crate::status::Status;
use macro_rules_attribute::apply;

/// Protections against the known failure modes of the adaptive laws.
///
/// Serialized, a written-out `safeguards` table lists exactly the safeguards
/// that are on: a missing `Option` field is off. A `*Params` struct without a
/// `safeguards` table gets [`Safeguards::default`] (all deployment defaults on).
#[apply(settings!)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Safeguards {
    /// Run exactly the paper's recursion (its `P` update form included) and
    /// ignore every other field; only non-finite inputs and results are held.
    /// This is what the CB-1 benchmark requires.
    #[cfg_attr(feature = "serde", serde(default))]
    pub pure: bool,
    /// Projection of `s0` onto `[s0_min, s0_max]` after each step (flag
    /// [`Status::PARAMETER_AT_BOUND`]). `s0 = -a1` is the pole of the
    /// first-order process of Eqs. (2) and (6); a stable process has it in
    /// `(-1, 1)`, so the default `[-1, 1]` is the set of stable models. Keeps
    /// drift, bursting or a bad transient from driving `s0` to values that no
    /// stable process has. Infinite ends are allowed (one-sided projection).
    #[cfg_attr(
        feature = "serde",
        serde(default, skip_serializing_if = "Option::is_none")
    )]
    pub s0_bounds: Option<[f64; 2]>,
    /// RLS only: bound on the covariance `P`, (deg/s)^-2 (flag
    /// [`Status::GAIN_BOUNDED`]). With forgetting and no excitation (`x = 0`)
    /// `P` grows by `1 / lambda` per step: after 1500 quiet steps at
    /// `lambda = 0.95` from `P(0) = 1000` it is about 2.6e36: the gain of the
    /// first excited step is then as large as it can be (covariance wind-up,
    /// bursting), and the paper's form of the `P` update loses every digit
    /// (see `RlsConfig::update`). Whenever `pure` is off the
    /// cancellation-free `P / den` form is used; an infinite `p_max` means no
    /// bound on top of it.
    #[cfg_attr(
        feature = "serde",
        serde(default, skip_serializing_if = "Option::is_none")
    )]
    pub p_max: Option<f64>,
    /// PA only: floor on `rho`, (deg/s)^2 (flag [`Status::GAIN_BOUNDED`]).
    /// Without excitation `rho` decays by `lambda` per step, and the step gain
    /// `x / rho` tends to the `1 / x` of the unimproved PA, Eq. (9), whose
    /// "strong tremble" when the velocity changes direction is what Eq. (10)
    /// was introduced to avoid. Since `rho >= x^2` as well, the floor bounds
    /// the gain: `|x / rho| <= 1 / sqrt(rho_min)`. The default, 1, is the
    /// paper's `rho(0)`: never more aggressive than at start-up. `0` is off.
    #[cfg_attr(
        feature = "serde",
        serde(default, skip_serializing_if = "Option::is_none")
    )]
    pub rho_min: Option<f64>,
    /// Dead zone on the prediction error, deg/s (flag [`Status::DEAD_ZONE`]):
    /// while `|e| < dead_zone` adaptation is paused (`s0` and the gain held).
    /// Under measurement noise and unmodeled dynamics, errors that carry no
    /// information make `s0` drift and, with a wound-up gain, burst; size the
    /// zone to the noise level. `0` (the default) is off.
    #[cfg_attr(feature = "serde", serde(default))]
    pub dead_zone: f64,
}

impl Default for Safeguards {
    /// Deployment defaults: safe `P` form, `s0` in `[-1, 1]`, `P <= 1e4`,
    /// `rho >= 1`, no dead zone.
    fn default() -> Self {
        Safeguards {
            pure: false,
            s0_bounds: Some([-1.0, 1.0]),
            p_max: Some(1e4),
            rho_min: Some(1.0),
            dead_zone: 0.0,
        }
    }
}

impl Safeguards {
    /// The paper's recursion, exactly: every safeguard off.
    pub const fn pure() -> Self {
        Safeguards {
            pure: true,
            s0_bounds: None,
            p_max: None,
            rho_min: None,
            dead_zone: 0.0,
        }
    }

    /// Validates and resolves to the numbers the update uses (off = no-op value).
    pub(super) fn resolve(&self) -> Result<Resolved, Error> {
        let (s0_min, s0_max) = match self.s0_bounds {
            None => (f64::NEG_INFINITY, f64::INFINITY),
            Some([lo, hi]) => {
                if lo.is_nan() || hi.is_nan() {
                    return Err(Error::NonFinite("safeguards.s0_bounds"));
                }
                if lo >= hi {
                    return Err(Error::Inconsistent {
                        field: "safeguards.s0_bounds",
                        rule: "the lower bound must be below the upper bound",
                    });
                }
                (lo, hi)
            }
        };
        let p_max = match self.p_max {
            None => f64::INFINITY,
            Some(p) if p == f64::INFINITY => p,
            Some(p) => P_MAX_RANGE.check("safeguards.p_max", p)?,
        };
        let rho_min = match self.rho_min {
            None => 0.0,
            Some(r) => RHO_MIN_RANGE.check("safeguards.rho_min", r)?,
        };
        let dead_zone = DEAD_ZONE_RANGE.check("safeguards.dead_zone", self.dead_zone)?;
        Ok(Resolved {
            pure: self.pure,
            s0_min,
            s0_max,
            p_max,
            rho_min,
            dead_zone,
        })
    }
}

/// Safeguards as the update uses them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Resolved {
    pub(super) pure: bool,
    pub(super) s0_min: f64,
    pub(super) s0_max: f64,
    pub(super) p_max: f64,
    pub(super) rho_min: f64,
    pub(super) dead_zone: f64,
}

impl Resolved {
    /// Checks that `s0_init` lies in the projection set (when it is in use).
    pub(super) fn check_s0_init(&self, s0_init: f64) -> Result<f64, Error> {
        let s0_init = finite("s0_init", s0_init)?;
        if !self.pure && !(self.s0_min..=self.s0_max).contains(&s0_init) {
            return Err(Error::OutOfRange {
                field: "s0_init",
                value: s0_init,
                min: self.s0_min,
                max: self.s0_max,
                inclusive: true,
            });
        }
        Ok(s0_init)
    }

    /// The prediction error `e = y - x s0` that a step of either law
    /// (Eqs. (10)-(11), Eq. (13)) starts from, or the step's result when it
    /// ends there: `s0` held with [`Status::NON_FINITE_INPUT`] when `x` or
    /// `y` is not finite, or, outside pure mode, with [`Status::DEAD_ZONE`]
    /// when `|e|` lies inside the dead zone (`e` is then stored in `error`).
    #[inline]
    pub(super) fn prediction_error(
        &self,
        s0: f64,
        x: f64,
        y: f64,
        error: &mut f64,
    ) -> Result<f64, (f64, Status)> {
        if !(x.is_finite() && y.is_finite()) {
            return Err((s0, Status::NON_FINITE_INPUT));
        }
        let e = y - x * s0;
        if !self.pure && e.abs() < self.dead_zone {
            *error = e;
            return Err((s0, Status::DEAD_ZONE));
        }
        Ok(e)
    }

    /// Projection onto `[s0_min, s0_max]`.
    #[inline]
    pub(super) fn project(&self, s0: f64, status: &mut Status) -> f64 {
        if s0 > self.s0_max {
            *status |= Status::PARAMETER_AT_BOUND;
            self.s0_max
        } else if s0 < self.s0_min {
            *status |= Status::PARAMETER_AT_BOUND;
            self.s0_min
        } else {
            s0
        }
    }

    /// What [`AdaptiveLaw::set_s0`] stores, or `None` to ignore the value.
    pub(super) fn settable(&self, s0: f64) -> Option<f64> {
        if !s0.is_finite() {
            None
        } else if self.pure {
            Some(s0)
        } else {
            Some(s0.clamp(self.s0_min, self.s0_max))
        }
    }
}

/// Accepted forgetting factor `lambda` (projection and RLS).
pub const LAMBDA_RANGE: crate::Range = crate::Range::UNIT;
/// Accepted `safeguards.p_max` (infinity: no bound).
pub const P_MAX_RANGE: crate::Range = crate::Range::POSITIVE;
/// Accepted `safeguards.rho_min`.
pub const RHO_MIN_RANGE: crate::Range = crate::Range::NON_NEGATIVE;
/// Accepted `safeguards.dead_zone`.
pub const DEAD_ZONE_RANGE: crate::Range = crate::Range::NON_NEGATIVE;
/// What `s0_init` (finite) must satisfy.
pub const S0_INIT_RULE: &str = "finite; within safeguards.s0_bounds unless pure";

/// Checks a forgetting factor: `(0, 1]`.
pub(super) fn forgetting_factor(lambda: f64) -> Result<f64, Error> {
    finite("lambda", lambda)?;
    if LAMBDA_RANGE.contains(lambda) {
        Ok(lambda)
    } else {
        Err(Error::OutOfRange {
            field: "lambda",
            value: lambda,
            min: f64::MIN_POSITIVE,
            max: 1.0,
            inclusive: true,
        })
    }
}
