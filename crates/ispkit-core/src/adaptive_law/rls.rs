//! The fading-memory recursive least squares, Eq. (13).

use super::{Resolved, Safeguards, forgetting_factor};
use crate::error::Error;
use crate::status::Status;
use macro_rules_attribute::apply;

/// Settings of the fading-memory recursive least squares, Eq. (13).
#[apply(settings!)]
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", serde(default))]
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

/// Accepted `p0`.
pub const P0_RANGE: crate::Range = crate::Range::POSITIVE;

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
        let p0 = P0_RANGE.check("p0", self.p0)?;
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
        let g = &self.guards;
        let e = match g.prediction_error(state.s0, x, y, &mut state.error) {
            Ok(e) => e,
            Err(held) => return held,
        };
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
