//! Friction model of a rigid axis, fitted from a torque column and a rate
//! (or position) column:
//!
//! ```text
//! J dw/dt = u - offset - Tf(w)
//! Tf(w)   = [Tc± + (Ts± - Tc±) exp(-(|w|/ws)^δ)] sgn(w) + B± w,   sgn(0) = 0
//! ```
//!
//! (the classic Stribeck curve of Section II.A, exactly CB-1's friction;
//! `±` is the direction of motion). `u` is the drive torque, held over each
//! sample period (ZOH): the input column times a gain, e.g. volts × 0.6 N m/V.
//! Parameters are in the units of the columns: with `u` in N m and `w` in
//! deg/s, `inertia` is N m s²/deg, `stribeck_velocity` deg/s and `viscous`
//! N m s/deg.
//!
//! # Two steps
//!
//! 1. **Equation error** ([`fit_linear`]), closed form where the model is
//!    linear in its parameters (inertia, viscous, Coulomb, offset; and the
//!    Stribeck drop `Ts - Tc` once `ws` and `δ` are fixed; those two are
//!    searched on a grid over their bounds with the linear parameters solved
//!    at each point, variable projection). Two forms ([`EquationError`]):
//!    - *filtered derivative*: the rate low-passed without phase
//!      ([`crate::conditioning::zero_phase_lowpass`]), differentiated by a central
//!      difference about the middle of each period (where the held torque
//!      acts), the torque and every regressor filtered alike; samples near
//!      rest (`|w|` in a dead band) left out, since there the friction is
//!      whatever holds the axis.
//!    - *integral* (the default start): `w(k) - w(s) = (1/J) Σ (u - Tf) Ts`
//!      over windows, nothing differentiated or filtered, stuck periods
//!      counted as stuck. On IDENT-1 it starts the fit within 0.2 % of the
//!      truth on `J`, `Tc`, `Ts`, where the filtered derivative, which smears
//!      the stick-slip transients, is 59 % off on `J`.
//! 2. **Simulation error** ([`fit`]): the model integrated from the torque
//!    with classic RK4, `substeps` per period, against the measured rate.
//!    Objectives ([`Objective`]):
//!    - *one-step prediction*: from each measured sample to the next. Well
//!      posed and cheap, but with a noisy rate it inherits the
//!      errors-in-variables bias of an equation error.
//!    - *segmented* (multiple shooting): the model is reset to the measured
//!      rate every `M` samples (the reset sample is not scored). Errors
//!      cannot grow for longer than `M` samples: the recommended objective.
//!    - *open-loop replay*: one simulation of the whole record. **Ill posed
//!      for friction integrators**: stick-slip makes the trajectory chaotic in
//!      the parameters — on IDENT-1 a relative change of 1e-12 in a parameter
//!      moves the replay RMSE from 0.01 to 1.5 deg/s (IDENT1.md; here, over
//!      the first 3 s, from 0.0101 to 0.51 deg/s, while the segmented RMSE
//!      moves by less than 1e-9) — and no optimizer gets anywhere on it.
//!      Offered for checking a fit, not for fitting.
//!
//! The inverse-model least squares ([`fit_idim`], IDIM-LS: derivatives of
//! the position from a zero-phase filter, parallel decimation, least
//! squares with standard errors) fits the laws linear in their parameters
//! in milliseconds, and can start step 2 ([`Start::Idim`]).
//!
//! # Why the polish
//!
//! Even the segmented objective is rough at a fine scale: a breakaway from
//! stick happens in one substep or the next, and the residuals of its
//! segment jump when it moves. Levenberg–Marquardt therefore differentiates
//! with steps of 1 % of each parameter, which see the trend through the
//! jumps, and converges to the minimum of that trend. The last part of the
//! RMSE lies in the jumps: on IDENT-1, 9 of the 240 segments stick. The
//! [`Polish::Surrogate`] finish runs a (1+λ) evolution strategy on a
//! [`SegmentSurrogate`] (smooth segments linearized, the sticking ones
//! simulated, all candidates in one batched pass), about 25 times cheaper
//! than the objective, and keeps what the full objective confirms.
//!
//! # Intervals
//!
//! [`CiMethod::BiasAware`](crate::uncertainty::CiMethod::BiasAware) (the default): the segment sandwich with the
//! objective's secant Hessian over the Gauss–Newton interval as its bread
//! (see [`crate::uncertainty`]: the Coulomb–viscous valley is flat and
//! curved, and `JᵀJ` understates the spread along it by about half), shifted
//! and widened by the first-order bias that the noise of the segment starts
//! puts into the estimate (two-point rule over that noise in the fitted
//! model). On 40 simulated replicates of IDENT-1 its coverage is 100 %
//! (inertia), 95 % (Coulomb), 97.5 % (static), 97.5 % (Stribeck velocity),
//! 95 % (exponent) and 95 % (viscous), against 75 % and 65 % for Coulomb and
//! viscous with the Gauss–Newton bread. The bias estimate is about two
//! thirds of the estimator's actual bias (Coulomb +0.23 % of +0.33 %,
//! viscous -9.5 % of -15 %), which is why the interval is widened by it as
//! well as shifted.
mod bias;
pub mod demo;
mod driver;
mod equation_error;
mod idim;
pub(crate) mod kernel;
mod model;
mod simulation_error;
mod surrogate;

pub use driver::{
    FitSettings, GlobalSearch, Polish, RigidBodyFit, Start, cross_validate, default_bounds, fit,
};
pub use equation_error::{EquationError, LinearFitResult, LinearSettings, fit_linear};
pub use idim::{IdimFit, IdimSettings, fit_idim, idim_relative_error};
pub use model::{Friction, MIN_SAMPLES, ModelForm, OutputKind, RigidBodyData, RigidBodyParams};
pub use simulation_error::{Objective, SimulationError};
pub use surrogate::SegmentSurrogate;

/// Records and bounds shared by the tests of the submodules.
#[cfg(test)]
pub(crate) mod testing {
    use super::kernel::{self, Segment};
    use super::{RigidBodyData, RigidBodyParams};
    use crate::optimize::Bounds;

    /// A noise-free record of a known body driven by a multisine torque.
    pub(crate) fn synthetic(p: &RigidBodyParams, n: usize, ts: f64) -> RigidBodyData {
        let u: Vec<f64> = (0..n)
            .map(|k| {
                let t = k as f64 * ts;
                0.12 * (std::f64::consts::TAU * 0.5 * t).sin()
                    + 0.05 * (std::f64::consts::TAU * 1.3 * t).cos()
                    + 0.01
            })
            .collect();
        let mut w = vec![0.0; n];
        let c = p.coefs();
        let seg = [Segment {
            start: 0,
            periods: n - 1,
            w0: 0.0,
            score_start: true,
        }];
        // Residuals against y = 0 are the model rate itself.
        let r = kernel::reference_residuals(&c, &u, &w, &seg, ts, 10);
        w.copy_from_slice(&r);
        RigidBodyData::new(u, w, ts).unwrap()
    }

    pub(crate) fn truth() -> RigidBodyParams {
        RigidBodyParams {
            inertia: 0.05,
            coulomb_pos: 0.04,
            coulomb_neg: 0.04,
            static_pos: 0.04,
            static_neg: 0.04,
            viscous_pos: 0.02,
            viscous_neg: 0.02,
            ..RigidBodyParams::default()
        }
    }

    /// [`truth`] with a torque offset of 0.004, and its noise-free record of
    /// 6000 periods at 1 ms (with stick-slip).
    pub(crate) fn offset_record() -> (RigidBodyParams, RigidBodyData) {
        let p = RigidBodyParams {
            offset: 0.004,
            ..truth()
        };
        (p, synthetic(&p, 6000, 1e-3))
    }

    pub(crate) fn stribeck_bounds() -> Bounds {
        Bounds::new(&[
            ("inertia", 0.01, 0.2),
            ("coulomb", 0.0, 0.2),
            ("static", 0.0, 0.3),
            ("stribeck_velocity", 0.001, 0.1),
            ("exponent", 0.5, 3.0),
            ("viscous", 0.0, 0.1),
        ])
        .unwrap()
    }
}
