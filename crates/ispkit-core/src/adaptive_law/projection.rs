//! The improved projection algorithm, Eqs. (10)-(11).

use super::{Resolved, Safeguards, forgetting_factor};
use crate::error::Error;
use crate::status::Status;
use macro_rules_attribute::apply;

/// Settings of the improved projection algorithm, Eqs. (10)-(11).
#[apply(settings!)]
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", serde(default))]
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

/// Accepted `rho0`.
pub const RHO0_RANGE: crate::Range = crate::Range::POSITIVE;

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
        let rho0 = RHO0_RANGE.check("rho0", self.rho0)?;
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
        let g = &self.guards;
        let e = match g.prediction_error(state.s0, x, y, &mut state.error) {
            Ok(e) => e,
            Err(held) => return held,
        };
        let mut status = Status::OK;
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
