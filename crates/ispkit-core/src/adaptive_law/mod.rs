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

use crate::error::Error;
use crate::status::Status;
use macro_rules_attribute::apply;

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
                    status: $crate::status::Status::OK,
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

        impl $crate::adaptive_law::AdaptiveLaw for $law {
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
                self.status = $crate::status::Status::OK;
            }

            #[inline]
            fn status(&self) -> $crate::status::Status {
                self.status
            }
        }
    };
}

mod projection;
mod rls;
mod safeguards;

pub use projection::{Projection, ProjectionConfig, ProjectionParams, ProjectionState, RHO0_RANGE};
pub use rls::{P0_RANGE, Rls, RlsConfig, RlsParams, RlsState};
pub use safeguards::{
    DEAD_ZONE_RANGE, LAMBDA_RANGE, P_MAX_RANGE, RHO_MIN_RANGE, S0_INIT_RULE, Safeguards,
};
use safeguards::{Resolved, forgetting_factor};

/// Settings of either law, for scenarios that choose the law at run time
/// (serialized as `{ projection = { ... } }` or `{ rls = { ... } }`).
#[apply(settings!)]
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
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
pub(crate) mod tests;
