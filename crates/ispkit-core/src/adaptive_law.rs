//! Adaptive laws of the discrete-time direct MRAC (Section III.B-C): the
//! improved projection algorithm, Eqs. (10)-(11), and the fading-memory
//! recursive least squares, Eq. (13), each with optional safeguards.
//!
//! Both estimate the single parameter `s0` of the model-matching controller
//! (see [`crate::mrac`]) from the regression, at each step `k >= 1`,
//!
//! ```text
//! y(k) = w2(k) - b0 u(k-1) = s0 w2(k-1) = s0 x(k)      (deg/s)
//! e(k) = y(k) - x(k) s0(k-1)                           (prediction error, deg/s)
//! ```
//!
//! with the regressor `x(k) = w2(k-1)` and a law-specific gain on `e(k)`:
//!
//! ```text
//! PA,  Eqs. (10)-(11):  rho(k) = lambda rho(k-1) + x^2
//!                       s0(k)  = s0(k-1) + (x / rho(k)) e(k)
//! RLS, Eq. (13):        den    = lambda + P(k-1) x^2
//!                       s0(k)  = s0(k-1) + (P(k-1) x / den) e(k)
//!                       P(k)   = (P(k-1) - P(k-1)^2 x^2 / den) / lambda   (paper)
//!                              =  P(k-1) / den                            (safe form)
//! ```
//!
//! # Pure mode and safeguards
//!
//! With [`Safeguards::pure`] the laws run exactly the paper's recursion, in
//! the operation order of the CB-1 benchmark (`docs/benchmarks/CB1.md`), so a CB-1 run
//! is reproduced bit for bit. With the [`Safeguards::default`] deployment
//! settings the RLS covariance uses the cancellation-free `P / den` form and
//! is bounded, the PA's `rho` has a floor, and `s0` is projected onto the set
//! of stable first-order poles. What each safeguard prevents is documented on
//! its field of [`Safeguards`] (Goodwin & Sin 1984; Astrom & Wittenmark 1995;
//! Ioannou & Sun 1996).
//!
//! In every mode, a non-finite `x` or `y` leaves the state untouched
//! ([`Status::NON_FINITE_INPUT`]), and a step whose result would not be finite
//! is discarded as a whole ([`Status::NON_FINITE_RESULT`]): `s0` and the gain
//! that come out are always finite.

use crate::error::{Error, finite, non_negative, positive};
use crate::status::Status;

/// An estimator of the MRAC parameter `s0` from the regression `y = s0 x`.
///
/// At each step `k >= 1` the caller passes the regressor `x = w2(k-1)` and
/// `y = w2(k) - b0 u(k-1)` (both deg/s); the law forms the prediction error
/// `e = y - x s0(k-1)` and returns the new estimate `s0(k)`.
pub trait AdaptiveLaw {
    /// One step of the law; returns `s0(k)`. Never fails, always finite.
    fn update(&mut self, x: f64, y: f64) -> f64;
    /// The current estimate `s0`.
    fn s0(&self) -> f64;
    /// The current gain: `rho` of the PA, (deg/s)^2, or `P` of the RLS, (deg/s)^-2.
    fn gain(&self) -> f64;
    /// The prediction error `e = y - x s0(k-1)` of the last step that computed one, deg/s.
    fn prediction_error(&self) -> f64;
    /// Sets the estimate without touching the gain (bumpless start from a
    /// known value); non-finite values are ignored, and with safeguards the
    /// value is projected onto the configured bounds.
    fn set_s0(&mut self, s0: f64);
    /// Back to the initial estimate and gain.
    fn reset(&mut self);
    /// Flags of the last update.
    fn status(&self) -> Status;
}

/// Protections against the known failure modes of the adaptive laws.
///
/// Serialized, a written-out `safeguards` table lists exactly the safeguards
/// that are on: a missing `Option` field is off. A `*Params` struct without a
/// `safeguards` table gets [`Safeguards::default`] (all deployment defaults on).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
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
    /// (see [`RlsConfig::update`]). Whenever `pure` is off the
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
    fn resolve(&self) -> Result<Resolved, Error> {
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
            Some(p) => positive("safeguards.p_max", p)?,
        };
        let rho_min = match self.rho_min {
            None => 0.0,
            Some(r) => non_negative("safeguards.rho_min", r)?,
        };
        let dead_zone = non_negative("safeguards.dead_zone", self.dead_zone)?;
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
struct Resolved {
    pure: bool,
    s0_min: f64,
    s0_max: f64,
    p_max: f64,
    rho_min: f64,
    dead_zone: f64,
}

impl Resolved {
    /// Checks that `s0_init` lies in the projection set (when it is in use).
    fn check_s0_init(&self, s0_init: f64) -> Result<f64, Error> {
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

    /// Projection onto `[s0_min, s0_max]`.
    #[inline]
    fn project(&self, s0: f64, status: &mut Status) -> f64 {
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
    fn settable(&self, s0: f64) -> Option<f64> {
        if !s0.is_finite() {
            None
        } else if self.pure {
            Some(s0)
        } else {
            Some(s0.clamp(self.s0_min, self.s0_max))
        }
    }
}

/// Checks a forgetting factor: `(0, 1]`.
fn forgetting_factor(lambda: f64) -> Result<f64, Error> {
    finite("lambda", lambda)?;
    if lambda > 0.0 && lambda <= 1.0 {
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

/// The wrapper of a law's configuration and state: construction, accessors
/// and the [`AdaptiveLaw`] impl, which differ between the laws only in
/// their types and the gain field.
macro_rules! law_wrapper {
    ($law:ident, $config:ident, $state:ident, $gain:ident, $gain_doc:literal) => {
        impl $law {
            /// A law at `k = 0`.
            pub fn new(config: $config) -> Self {
                $law {
                    config,
                    state: config.initial_state(),
                    status: Status::OK,
                }
            }

            /// The configuration.
            pub fn config(&self) -> &$config {
                &self.config
            }

            /// The state.
            pub fn state(&self) -> &$state {
                &self.state
            }
        }

        impl AdaptiveLaw for $law {
            #[inline]
            fn update(&mut self, x: f64, y: f64) -> f64 {
                let (s0, status) = self.config.update(&mut self.state, x, y);
                self.status = status;
                s0
            }

            #[inline]
            fn s0(&self) -> f64 {
                self.state.s0
            }

            #[doc = $gain_doc]
            #[inline]
            fn gain(&self) -> f64 {
                self.state.$gain
            }

            #[inline]
            fn prediction_error(&self) -> f64 {
                self.state.error
            }

            fn set_s0(&mut self, s0: f64) {
                if let Some(s0) = self.config.guards.settable(s0) {
                    self.state.s0 = s0;
                }
            }

            fn reset(&mut self) {
                self.state = self.config.initial_state();
                self.status = Status::OK;
            }

            #[inline]
            fn status(&self) -> Status {
                self.status
            }
        }
    };
}

// ---------------------------------------------------------------------------
// Improved projection algorithm

/// Settings of the improved projection algorithm, Eqs. (10)-(11).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
pub struct ProjectionParams {
    /// Forgetting factor `lambda_PA`, in `(0, 1]`; the paper recommends
    /// `[0.9, 0.999]` and uses 0.99.
    pub lambda: f64,
    /// Initial `rho(0)`, (deg/s)^2, positive; the paper uses 1.
    pub rho0: f64,
    /// Initial estimate `s0(0)`, dimensionless (the paper's experiments: the
    /// identified `sqrt(a+ a-)`, 7.07e-7).
    pub s0_init: f64,
    /// Safeguards; see [`Safeguards`].
    pub safeguards: Safeguards,
}

impl Default for ProjectionParams {
    /// The paper's settings (`lambda = 0.99`, `rho(0) = 1`, `s0(0) = 0`) with
    /// the deployment safeguards.
    fn default() -> Self {
        ProjectionParams {
            lambda: 0.99,
            rho0: 1.0,
            s0_init: 0.0,
            safeguards: Safeguards::default(),
        }
    }
}

impl ProjectionParams {
    /// The CB-1 law: the paper's settings in pure mode.
    pub const fn cb1() -> Self {
        ProjectionParams {
            lambda: 0.99,
            rho0: 1.0,
            s0_init: 0.0,
            safeguards: Safeguards::pure(),
        }
    }

    /// Validates the settings.
    pub fn try_build(&self) -> Result<ProjectionConfig, Error> {
        let lambda = forgetting_factor(self.lambda)?;
        let rho0 = positive("rho0", self.rho0)?;
        let guards = self.safeguards.resolve()?;
        let s0_init = guards.check_s0_init(self.s0_init)?;
        if !guards.pure && rho0 < guards.rho_min {
            return Err(Error::Inconsistent {
                field: "rho0",
                rule: "must not be below safeguards.rho_min",
            });
        }
        Ok(ProjectionConfig {
            lambda,
            rho0,
            s0_init,
            guards,
        })
    }
}

/// Validated settings of the projection algorithm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProjectionConfig {
    lambda: f64,
    rho0: f64,
    s0_init: f64,
    guards: Resolved,
}

/// State of the projection algorithm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProjectionState {
    /// Estimate `s0(k)`.
    pub s0: f64,
    /// `rho(k)`, (deg/s)^2.
    pub rho: f64,
    /// Last prediction error `e(k)`, deg/s.
    pub error: f64,
}

impl ProjectionConfig {
    /// Forgetting factor `lambda_PA`.
    pub fn lambda(&self) -> f64 {
        self.lambda
    }

    /// Whether the law runs the paper's recursion exactly.
    pub fn is_pure(&self) -> bool {
        self.guards.pure
    }

    /// The state at `k = 0`: `s0(0)`, `rho(0)`.
    pub fn initial_state(&self) -> ProjectionState {
        ProjectionState {
            s0: self.s0_init,
            rho: self.rho0,
            error: 0.0,
        }
    }

    /// Eqs. (10)-(11): one step with regressor `x = w2(k-1)` and
    /// `y = w2(k) - b0 u(k-1)` (deg/s); returns `s0(k)`.
    ///
    /// Pure mode evaluates, in this order, `e = y - x s0`,
    /// `rho = lambda rho + x x`, `s0 = s0 + (x / rho) e`.
    #[inline]
    pub fn update(&self, state: &mut ProjectionState, x: f64, y: f64) -> (f64, Status) {
        if !(x.is_finite() && y.is_finite()) {
            return (state.s0, Status::NON_FINITE_INPUT);
        }
        let e = y - x * state.s0;
        let g = &self.guards;
        let mut status = Status::OK;
        if !g.pure && e.abs() < g.dead_zone {
            state.error = e;
            return (state.s0, Status::DEAD_ZONE);
        }
        let mut rho = self.lambda * state.rho + x * x;
        if !g.pure && rho < g.rho_min {
            rho = g.rho_min;
            status |= Status::GAIN_BOUNDED;
        }
        let mut s0 = state.s0 + (x / rho) * e;
        if !(s0.is_finite() && rho.is_finite() && e.is_finite()) {
            return (state.s0, status | Status::NON_FINITE_RESULT);
        }
        if !g.pure {
            s0 = g.project(s0, &mut status);
        }
        *state = ProjectionState { s0, rho, error: e };
        (s0, status)
    }
}

/// The improved projection algorithm (PA): configuration and state together.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Projection {
    config: ProjectionConfig,
    state: ProjectionState,
    status: Status,
}

law_wrapper!(
    Projection,
    ProjectionConfig,
    ProjectionState,
    rho,
    "`rho`, (deg/s)^2."
);

// ---------------------------------------------------------------------------
// Fading-memory RLS

/// Settings of the fading-memory recursive least squares, Eq. (13).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
pub struct RlsParams {
    /// Forgetting factor `lambda_RLS`, in `(0, 1]`; the paper recommends
    /// `[0.9, 0.999]` and uses 0.95.
    pub lambda: f64,
    /// Initial covariance `P(0)`, (deg/s)^-2, positive; "large" in the paper, which uses 1000.
    pub p0: f64,
    /// Initial estimate `s0(0)`, dimensionless.
    pub s0_init: f64,
    /// Safeguards; see [`Safeguards`].
    pub safeguards: Safeguards,
}

impl Default for RlsParams {
    /// The paper's settings (`lambda = 0.95`, `P(0) = 1000`, `s0(0) = 0`) with
    /// the deployment safeguards.
    fn default() -> Self {
        RlsParams {
            lambda: 0.95,
            p0: 1000.0,
            s0_init: 0.0,
            safeguards: Safeguards::default(),
        }
    }
}

impl RlsParams {
    /// The CB-1 law: the paper's settings in pure mode.
    pub const fn cb1() -> Self {
        RlsParams {
            lambda: 0.95,
            p0: 1000.0,
            s0_init: 0.0,
            safeguards: Safeguards::pure(),
        }
    }

    /// Validates the settings.
    pub fn try_build(&self) -> Result<RlsConfig, Error> {
        let lambda = forgetting_factor(self.lambda)?;
        let p0 = positive("p0", self.p0)?;
        let guards = self.safeguards.resolve()?;
        let s0_init = guards.check_s0_init(self.s0_init)?;
        if !guards.pure && p0 > guards.p_max {
            return Err(Error::Inconsistent {
                field: "p0",
                rule: "must not exceed safeguards.p_max",
            });
        }
        Ok(RlsConfig {
            lambda,
            p0,
            s0_init,
            guards,
        })
    }
}

/// Validated settings of the RLS.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RlsConfig {
    lambda: f64,
    p0: f64,
    s0_init: f64,
    guards: Resolved,
}

/// State of the RLS.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RlsState {
    /// Estimate `s0(k)`.
    pub s0: f64,
    /// Covariance `P(k)`, (deg/s)^-2.
    pub p: f64,
    /// Last prediction error `e(k)`, deg/s.
    pub error: f64,
}

impl RlsConfig {
    /// Forgetting factor `lambda_RLS`.
    pub fn lambda(&self) -> f64 {
        self.lambda
    }

    /// Whether the law runs the paper's recursion exactly.
    pub fn is_pure(&self) -> bool {
        self.guards.pure
    }

    /// The state at `k = 0`: `s0(0)`, `P(0)`.
    pub fn initial_state(&self) -> RlsState {
        RlsState {
            s0: self.s0_init,
            p: self.p0,
            error: 0.0,
        }
    }

    /// Eq. (13): one step with regressor `x = w2(k-1)` and
    /// `y = w2(k) - b0 u(k-1)` (deg/s); returns `s0(k)`.
    ///
    /// Pure mode evaluates, in this order, `e = y - x s0`,
    /// `den = lambda + P (x x)`, `s0 = s0 + ((P x) / den) e`,
    /// `P = (P - (P P) (x x) / den) / lambda` (powers first, then left to
    /// right, as CB-1 writes `P^2 w2_prev^2 / den`). Otherwise `P = P / den`,
    /// the same number in exact arithmetic:
    ///
    /// ```text
    /// (P - P^2 x^2 / den) / lambda = P (den - P x^2) / (den lambda)
    ///                              = P lambda / (den lambda)     (den - P x^2 = lambda)
    ///                              = P / den
    /// ```
    ///
    /// In floating point the paper's form subtracts two numbers that agree in
    /// all but the last `log10(P x^2 / lambda)` digits: once `P` has wound up
    /// (`P x^2 / lambda > 2^53`), `P - P^2 x^2 / den` is 0 or an ulp of `P` of
    /// either sign, i.e. `P(k)` is 0 (and stays 0: adaptation stops for good)
    /// or, say, -3e20 where the exact value is 1 (see the test
    /// `eq13_covariance_windup_destroys_the_papers_form_not_the_safe_one`).
    /// `P / den` has no cancellation: it is within two roundings of the exact
    /// value of the inverse-form recursion `1 / P(k) = lambda / P(k-1) + x^2`.
    #[inline]
    pub fn update(&self, state: &mut RlsState, x: f64, y: f64) -> (f64, Status) {
        if !(x.is_finite() && y.is_finite()) {
            return (state.s0, Status::NON_FINITE_INPUT);
        }
        let e = y - x * state.s0;
        let g = &self.guards;
        let p = state.p;
        let xx = x * x;
        let den = self.lambda + p * xx;
        if g.pure {
            let s0 = state.s0 + p * x / den * e;
            let p_new = (p - p * p * xx / den) / self.lambda;
            if !(s0.is_finite() && p_new.is_finite() && e.is_finite()) {
                return (state.s0, Status::NON_FINITE_RESULT);
            }
            *state = RlsState {
                s0,
                p: p_new,
                error: e,
            };
            return (s0, Status::OK);
        }
        if e.abs() < g.dead_zone {
            state.error = e;
            return (state.s0, Status::DEAD_ZONE);
        }
        let mut status = Status::OK;
        let mut s0 = state.s0 + p * x / den * e;
        let mut p_new = p / den;
        // `p_new > 0` also rejects an underflow to zero, which would end adaptation.
        if !(s0.is_finite() && p_new.is_finite() && p_new > 0.0 && e.is_finite()) {
            return (state.s0, Status::NON_FINITE_RESULT);
        }
        if p_new > g.p_max {
            p_new = g.p_max;
            status |= Status::GAIN_BOUNDED;
        }
        s0 = g.project(s0, &mut status);
        *state = RlsState {
            s0,
            p: p_new,
            error: e,
        };
        (s0, status)
    }
}

/// The fading-memory RLS: configuration and state together.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rls {
    config: RlsConfig,
    state: RlsState,
    status: Status,
}

law_wrapper!(Rls, RlsConfig, RlsState, p, "`P`, (deg/s)^-2.");

// ---------------------------------------------------------------------------
// Choice at run time

/// Settings of either law, for scenarios that choose the law at run time
/// (serialized as `{ projection = { ... } }` or `{ rls = { ... } }`).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "snake_case", deny_unknown_fields)
)]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
pub enum LawParams {
    /// The improved projection algorithm, Eqs. (10)-(11).
    Projection(ProjectionParams),
    /// The fading-memory RLS, Eq. (13).
    Rls(RlsParams),
}

impl LawParams {
    /// Validates the settings and builds the law at `k = 0`.
    pub fn try_build(&self) -> Result<Law, Error> {
        Ok(match self {
            LawParams::Projection(p) => Law::Projection(Projection::new(p.try_build()?)),
            LawParams::Rls(p) => Law::Rls(Rls::new(p.try_build()?)),
        })
    }
}

/// Either law, chosen at run time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Law {
    /// The improved projection algorithm.
    Projection(Projection),
    /// The fading-memory RLS.
    Rls(Rls),
}

macro_rules! dispatch {
    ($self:ident, $l:ident => $e:expr) => {
        match $self {
            Law::Projection($l) => $e,
            Law::Rls($l) => $e,
        }
    };
}

impl AdaptiveLaw for Law {
    #[inline]
    fn update(&mut self, x: f64, y: f64) -> f64 {
        dispatch!(self, l => l.update(x, y))
    }

    #[inline]
    fn s0(&self) -> f64 {
        dispatch!(self, l => l.s0())
    }

    #[inline]
    fn gain(&self) -> f64 {
        dispatch!(self, l => l.gain())
    }

    #[inline]
    fn prediction_error(&self) -> f64 {
        dispatch!(self, l => l.prediction_error())
    }

    fn set_s0(&mut self, s0: f64) {
        dispatch!(self, l => l.set_s0(s0))
    }

    fn reset(&mut self) {
        dispatch!(self, l => l.reset())
    }

    #[inline]
    fn status(&self) -> Status {
        dispatch!(self, l => l.status())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol * b.abs()
    }

    /// A deterministic generator for test data (xorshift64*), uniform in `[-1, 1)`.
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> f64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            let r = self.0.wrapping_mul(0x2545_f491_4f6c_dd1d);
            (r >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        }
    }

    fn pa(params: ProjectionParams) -> Projection {
        Projection::new(params.try_build().unwrap())
    }

    fn rls(params: RlsParams) -> Rls {
        Rls::new(params.try_build().unwrap())
    }

    /// Safe P form, nothing else on.
    fn safe_form_only() -> Safeguards {
        Safeguards {
            pure: false,
            s0_bounds: None,
            p_max: None,
            rho_min: None,
            dead_zone: 0.0,
        }
    }

    const STEPS: [(f64, f64); 3] = [(2.0, 1.0), (1.0, 0.5), (-1.5, -0.25)];

    #[test]
    fn eq10_eq11_projection_hand_computed_steps() {
        // Exact rationals: rho = 499/100, 59401/10000, 8130699/1000000;
        // s0 = 200/499, 24800/59401, 943400/2710233.
        let expected = [
            (4.99, 200.0 / 499.0, 1.0),
            (5.9401, 24800.0 / 59401.0, 0.099_198_396_793_587_18),
            (8.130699, 943400.0 / 2710233.0, 0.376_252_083_298_261),
        ];
        for guards in [Safeguards::pure(), safe_form_only()] {
            let mut law = pa(ProjectionParams {
                safeguards: guards,
                ..ProjectionParams::cb1()
            });
            for (&(x, y), &(rho, s0, e)) in STEPS.iter().zip(&expected) {
                let out = law.update(x, y);
                assert!(close(law.prediction_error(), e, 1e-14));
                assert!(close(law.gain(), rho, 1e-15));
                assert!(close(out, s0, 1e-15));
                assert_eq!(out.to_bits(), law.s0().to_bits());
                assert!(law.status().is_ok());
            }
        }
    }

    #[test]
    fn eq13_rls_hand_computed_steps() {
        // Exact rationals: s0 = 40000/80019, 960000/1920361, 21240000/54486859;
        // P = 20000/80019, 400000/1920361, 8000000/54486859.
        let expected = [
            (20000.0 / 80019.0, 40000.0 / 80019.0),
            (400000.0 / 1920361.0, 960000.0 / 1920361.0),
            (8000000.0 / 54486859.0, 21240000.0 / 54486859.0),
        ];
        for guards in [Safeguards::pure(), safe_form_only(), Safeguards::default()] {
            let mut law = rls(RlsParams {
                safeguards: guards,
                ..RlsParams::cb1()
            });
            for (&(x, y), &(p, s0)) in STEPS.iter().zip(&expected) {
                let out = law.update(x, y);
                // The paper's form loses log10(P x^2 / lambda) ~ 3.6 digits at step 1.
                let tol = if guards.pure { 1e-12 } else { 1e-15 };
                assert!(close(law.gain(), p, tol), "{} {p}", law.gain());
                assert!(close(out, s0, 1e-14), "{out} {s0}");
            }
        }
    }

    #[test]
    fn eq9_unimproved_projection_is_the_limit_of_small_lambda() {
        // With lambda rho << x^2, rho(k) = x^2 and Eq. (11) becomes Eq. (9):
        // s0(k) = s0(k-1) + (1 / x) e, i.e. the exact one-step fit y / x.
        let mut law = pa(ProjectionParams {
            lambda: 1e-12,
            ..ProjectionParams::cb1()
        });
        let mut rng = Rng(7);
        for _ in 0..50 {
            let x = 0.5 + rng.next().abs();
            let y = 0.3 * x + 0.1 * rng.next();
            let s_prev = law.s0();
            let eq9 = s_prev + (1.0 / x) * (y - x * s_prev);
            assert!(close(law.update(x, y), eq9, 1e-11));
        }
    }

    #[test]
    fn eq11_eq13_pure_mode_is_the_literal_cb1_recursion_bit_for_bit() {
        let mut rng = Rng(0x1234_5678);
        let mut pa_law = pa(ProjectionParams::cb1());
        let mut rls_law = rls(RlsParams::cb1());
        let (lam, mut rho, mut s_pa) = (0.99f64, 1.0f64, 0.0f64);
        let (lamr, mut p, mut s_rls) = (0.95f64, 1000.0f64, 0.0f64);
        let b0 = 1.0;
        let mut w2_prev = 0.0;
        let mut u_prev = 0.0;
        for k in 0..5000 {
            let w2m = 3.0 * rng.next() + if k % 500 < 50 { 0.0 } else { 1.0 };
            let u = 2.0 * rng.next();
            if k > 0 {
                // CB-1, PA.
                let err = w2m - b0 * u_prev - w2_prev * s_pa;
                rho = lam * rho + w2_prev * w2_prev;
                s_pa += (w2_prev / rho) * err;
                // CB-1, RLS.
                let err = w2m - b0 * u_prev - w2_prev * s_rls;
                let den = lamr + p * (w2_prev * w2_prev);
                s_rls += p * w2_prev / den * err;
                p = (p - (p * p) * (w2_prev * w2_prev) / den) / lamr;

                let y = w2m - b0 * u_prev;
                assert_eq!(pa_law.update(w2_prev, y).to_bits(), s_pa.to_bits());
                assert_eq!(pa_law.gain().to_bits(), rho.to_bits());
                assert_eq!(rls_law.update(w2_prev, y).to_bits(), s_rls.to_bits());
                assert_eq!(rls_law.gain().to_bits(), p.to_bits());
            }
            w2_prev = w2m;
            u_prev = u;
        }
    }

    #[test]
    fn eq13_both_covariance_forms_agree_under_excitation() {
        let mut paper = rls(RlsParams::cb1());
        let mut safe = rls(RlsParams {
            safeguards: safe_form_only(),
            ..RlsParams::cb1()
        });
        let mut rng = Rng(99);
        let mut worst = 0.0f64;
        for _ in 0..10_000 {
            let x = 1.0 + rng.next();
            let y = 0.4 * x + 0.01 * rng.next();
            paper.update(x, y);
            safe.update(x, y);
            worst = worst.max((paper.gain() - safe.gain()).abs() / safe.gain());
            assert!(close(paper.s0(), safe.s0(), 1e-12));
        }
        assert!(worst < 1e-12, "worst relative difference {worst}");
    }

    #[test]
    fn eq13_covariance_windup_destroys_the_papers_form_not_the_safe_one() {
        let mut paper = rls(RlsParams::cb1());
        let mut safe = rls(RlsParams {
            safeguards: safe_form_only(),
            ..RlsParams::cb1()
        });
        let mut bounded = rls(RlsParams {
            lambda: 0.95,
            ..RlsParams::default()
        });
        // 1500 quiet steps (x = 0, y = 0): P grows by 1/lambda per step.
        for _ in 0..1500 {
            paper.update(0.0, 0.0);
            safe.update(0.0, 0.0);
            bounded.update(0.0, 0.0);
        }
        let wound_up = 1000.0 / crate::math::powf(0.95, 1500.0);
        assert!(close(paper.gain(), wound_up, 1e-10) && wound_up > 2.5e36);
        assert!(close(safe.gain(), wound_up, 1e-10));
        assert_eq!(bounded.gain().to_bits(), 1e4f64.to_bits());
        assert!(bounded.status().contains(Status::GAIN_BOUNDED));

        // Excitation returns: y = 0.3 x for 20 steps, then the plant changes
        // to y = -0.2 x (1000 steps: the old data's weight decays as 0.95^n).
        // `paper_one` sees x = 1 first, `paper` the same sequence as the others.
        let mut paper_one = paper;
        let mut rng = Rng(5);
        let mut inv_exact = 1.0 / wound_up;
        for i in 0..1020 {
            let x = 0.5 + rng.next().abs();
            let s_true = if i < 20 { 0.3 } else { -0.2 };
            paper.update(x, s_true * x);
            safe.update(x, s_true * x);
            bounded.update(x, s_true * x);
            let x_one = if i == 0 { 1.0 } else { x };
            paper_one.update(x_one, s_true * x_one);
            // Exact covariance, by the inverse form 1/P(k) = lambda/P(k-1) + x^2
            // (a sum of positive terms: no cancellation).
            inv_exact = 0.95 * inv_exact + x * x;
            let exact = 1.0 / inv_exact;
            // The safe form is accurate to a few roundings at every step.
            assert!(close(safe.gain(), exact, 1e-13), "{} {exact}", safe.gain());
            assert!(bounded.gain() > 0.0 && bounded.gain() <= 1e4);
            // With x = 1, P - P^2 x^2 / den cancels to exactly 0, and P stays
            // 0: the gain is gone for good.
            assert_eq!(paper_one.gain().to_bits(), 0.0f64.to_bits());
            match i {
                // Otherwise the difference is an ulp of P (~1e20) of either
                // sign: here a negative covariance, 20 orders of magnitude off
                // (exact: about 1.04), still negative at the next step.
                0 => assert!(paper.gain() < -1e20 && close(exact, 1.035, 1e-3)),
                1 => assert!(paper.gain() < 0.0),
                _ => {}
            }
            if i == 0 {
                // The first excited step fits s0 = y / x (gain P x / den = 1 / x).
                assert!(close(paper.s0(), 0.3, 1e-14));
                assert!(close(paper_one.s0(), 0.3, 1e-14));
            }
        }
        // The paper's RLS that met x = 1 cannot follow the change; the safe ones do.
        assert!(close(paper_one.s0(), 0.3, 1e-14));
        assert!(close(safe.s0(), -0.2, 1e-12), "{}", safe.s0());
        assert!(close(bounded.s0(), -0.2, 1e-12), "{}", bounded.s0());
    }

    #[test]
    fn eq13_pure_mode_holds_a_finite_covariance_when_p_squared_overflows() {
        // In the paper's form P^2 overflows once P > 1.3e154 (after ~6800
        // quiet steps at 0.95), and inf * 0 = NaN: the step is discarded.
        let mut paper = rls(RlsParams::cb1());
        let mut held_from = None;
        for k in 0..20_000 {
            paper.update(0.0, 1.0);
            assert!(paper.gain().is_finite() && paper.s0().is_finite());
            if held_from.is_none() && paper.status().contains(Status::NON_FINITE_RESULT) {
                held_from = Some(k);
            }
        }
        let k = held_from.unwrap();
        assert!((6000..7500).contains(&k), "held from step {k}");
        assert!(paper.gain() > 1e154 && paper.gain() < 1.4e154);
        // The safe form without a bound overflows P / lambda itself, later.
        let mut safe = rls(RlsParams {
            safeguards: safe_form_only(),
            ..RlsParams::cb1()
        });
        let mut held_from = None;
        for k in 0..20_000 {
            safe.update(0.0, 1.0);
            if held_from.is_none() && safe.status().contains(Status::NON_FINITE_RESULT) {
                held_from = Some(k);
            }
        }
        let k = held_from.unwrap();
        assert!((13_000..14_500).contains(&k), "held from step {k}");
        assert!(safe.gain().is_finite());
    }

    #[test]
    fn eq10_rho_decay_restores_the_eq9_tremble_unless_floored() {
        let mut paper = pa(ProjectionParams::cb1());
        let mut floored = pa(ProjectionParams {
            safeguards: Safeguards {
                s0_bounds: None,
                ..Safeguards::default()
            },
            ..ProjectionParams::default()
        });
        for _ in 0..1000 {
            paper.update(0.0, 0.0);
            floored.update(0.0, 0.0);
        }
        assert!(paper.gain() < 1e-4);
        assert_eq!(floored.gain().to_bits(), 1.0f64.to_bits());
        assert!(floored.status().contains(Status::GAIN_BOUNDED));
        // A slow crossing (x = 0.01 deg/s) with 0.01 deg/s of noise on y:
        // the decayed rho turns the noise into a jump of s0.
        let jump_paper = paper.update(0.01, 0.01);
        let jump_floored = floored.update(0.01, 0.01);
        assert!(jump_paper > 0.5, "{jump_paper}");
        assert!(jump_floored < 1.1e-4, "{jump_floored}");
    }

    #[test]
    fn projection_dead_zone_and_non_finite_handling() {
        let mut law = rls(RlsParams {
            safeguards: Safeguards {
                s0_bounds: Some([-0.5, 0.5]),
                ..Safeguards::default()
            },
            ..RlsParams::default()
        });
        assert!(close(law.update(1.0, 3.0), 0.5, 0.0));
        assert!(law.status().contains(Status::PARAMETER_AT_BOUND));
        let p = law.gain();
        assert_eq!(law.update(f64::NAN, 1.0).to_bits(), 0.5f64.to_bits());
        assert_eq!(law.status(), Status::NON_FINITE_INPUT);
        assert_eq!(law.gain().to_bits(), p.to_bits());
        law.update(1.0, f64::INFINITY);
        assert_eq!(law.status(), Status::NON_FINITE_INPUT);
        // Huge finite inputs: x^2 overflows, the step is discarded.
        law.update(1e200, 1e200);
        assert_eq!(law.status(), Status::NON_FINITE_RESULT);
        assert_eq!(law.s0().to_bits(), 0.5f64.to_bits());

        let mut law = pa(ProjectionParams {
            safeguards: Safeguards {
                dead_zone: 0.1,
                ..Safeguards::default()
            },
            ..ProjectionParams::default()
        });
        law.update(1.0, 0.05);
        assert_eq!(law.status(), Status::DEAD_ZONE);
        assert_eq!(law.s0().to_bits(), 0.0f64.to_bits());
        assert_eq!(law.gain().to_bits(), 1.0f64.to_bits());
        assert!(close(law.prediction_error(), 0.05, 0.0));
        law.update(1.0, 0.5);
        assert!(law.status().is_ok() && law.s0() > 0.0);
        law.set_s0(7.0);
        assert_eq!(law.s0().to_bits(), 1.0f64.to_bits());
        law.set_s0(f64::NAN);
        assert_eq!(law.s0().to_bits(), 1.0f64.to_bits());
        law.reset();
        assert_eq!(law.state(), &law.config().initial_state());
    }

    #[test]
    fn both_laws_converge_under_persistent_excitation_and_noise() {
        let s_true = -0.35;
        let mut laws = [
            Law::Projection(pa(ProjectionParams::default())),
            Law::Projection(pa(ProjectionParams::cb1())),
            Law::Rls(rls(RlsParams::default())),
            Law::Rls(rls(RlsParams::cb1())),
        ];
        let mut rng = Rng(42);
        for k in 0..20_000 {
            let x = 2.0 * crate::math::sin(k as f64 * 0.01) + 0.5 * rng.next();
            let y = s_true * x + 1e-3 * rng.next();
            for law in &mut laws {
                law.update(x, y);
            }
        }
        for law in &laws {
            assert!((law.s0() - s_true).abs() < 1e-3, "{}", law.s0());
        }
    }

    #[test]
    fn try_build_names_the_field() {
        let bad = ProjectionParams {
            lambda: 0.0,
            ..ProjectionParams::default()
        };
        assert!(matches!(
            bad.try_build(),
            Err(Error::OutOfRange {
                field: "lambda",
                ..
            })
        ));
        let bad = RlsParams {
            lambda: 1.01,
            ..RlsParams::default()
        };
        assert!(matches!(
            bad.try_build(),
            Err(Error::OutOfRange {
                field: "lambda",
                ..
            })
        ));
        assert!(
            RlsParams {
                lambda: 1.0,
                ..RlsParams::default()
            }
            .try_build()
            .is_ok()
        );
        let bad = RlsParams {
            p0: 1e5,
            ..RlsParams::default()
        };
        assert!(matches!(
            bad.try_build(),
            Err(Error::Inconsistent { field: "p0", .. })
        ));
        assert!(
            RlsParams {
                p0: 1e5,
                ..RlsParams::cb1()
            }
            .try_build()
            .is_ok()
        );
        let bad = ProjectionParams {
            rho0: 0.5,
            ..ProjectionParams::default()
        };
        assert!(matches!(
            bad.try_build(),
            Err(Error::Inconsistent { field: "rho0", .. })
        ));
        let bad = ProjectionParams {
            s0_init: 2.0,
            ..ProjectionParams::default()
        };
        assert!(matches!(
            bad.try_build(),
            Err(Error::OutOfRange {
                field: "s0_init",
                ..
            })
        ));
        let bad = ProjectionParams {
            safeguards: Safeguards {
                s0_bounds: Some([1.0, -1.0]),
                ..Safeguards::default()
            },
            ..ProjectionParams::default()
        };
        assert!(matches!(
            bad.try_build(),
            Err(Error::Inconsistent {
                field: "safeguards.s0_bounds",
                ..
            })
        ));
        let bad = RlsParams {
            safeguards: Safeguards {
                dead_zone: -1.0,
                ..Safeguards::default()
            },
            ..RlsParams::default()
        };
        assert!(matches!(
            bad.try_build(),
            Err(Error::OutOfRange {
                field: "safeguards.dead_zone",
                ..
            })
        ));
        let off = Safeguards {
            p_max: Some(f64::INFINITY),
            s0_bounds: Some([f64::NEG_INFINITY, 1.0]),
            ..Safeguards::default()
        };
        assert!(
            RlsParams {
                safeguards: off,
                ..RlsParams::default()
            }
            .try_build()
            .is_ok()
        );
        let law = LawParams::Rls(RlsParams::cb1()).try_build().unwrap();
        assert!(matches!(law, Law::Rls(_)));
    }

    fn any_input() -> impl Strategy<Value = f64> {
        prop_oneof![
            4 => -10.0..10.0f64,
            1 => Just(0.0),
            1 => any::<f64>(),
            1 => Just(f64::NAN),
            1 => Just(f64::INFINITY),
            1 => Just(f64::NEG_INFINITY),
            1 => -1e160..1e160f64,
        ]
    }

    proptest! {
        #[test]
        fn safeguards_hold_for_any_input(
            inputs in proptest::collection::vec((any_input(), any_input()), 1..300),
            dead_zone in prop_oneof![Just(0.0), 0.0..1.0f64],
        ) {
            let guards = Safeguards { dead_zone, ..Safeguards::default() };
            let mut p = pa(ProjectionParams { safeguards: guards, ..ProjectionParams::default() });
            let mut r = rls(RlsParams { safeguards: guards, ..RlsParams::default() });
            for (x, y) in inputs {
                let s = p.update(x, y);
                prop_assert!(s.is_finite() && (-1.0..=1.0).contains(&s));
                prop_assert!(p.gain().is_finite() && p.gain() >= 1.0);
                prop_assert!(p.prediction_error().is_finite());
                let s = r.update(x, y);
                prop_assert!(s.is_finite() && (-1.0..=1.0).contains(&s));
                prop_assert!(r.gain().is_finite() && r.gain() > 0.0 && r.gain() <= 1e4);
                prop_assert!(r.prediction_error().is_finite());
            }
        }

        #[test]
        fn pure_mode_outputs_stay_finite_for_any_input(
            inputs in proptest::collection::vec((any_input(), any_input()), 1..300),
        ) {
            let mut p = pa(ProjectionParams::cb1());
            let mut r = rls(RlsParams::cb1());
            for (x, y) in inputs {
                prop_assert!(p.update(x, y).is_finite());
                prop_assert!(p.gain().is_finite() && p.gain() >= 0.0);
                prop_assert!(r.update(x, y).is_finite());
                prop_assert!(r.gain().is_finite());
            }
        }
    }
}
