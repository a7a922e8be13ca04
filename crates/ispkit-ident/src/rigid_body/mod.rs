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
//!      ([`crate::filter::zero_phase_lowpass`]), differentiated by a central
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
//! [`CiMethod::BiasAware`] (the default): the segment sandwich with the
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
pub(crate) mod kernel;
mod surrogate;

pub use surrogate::SegmentSurrogate;

use std::time::Instant;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::{IdentError, check_finite, check_same_length, check_ts};
use crate::filter::{central_difference, zero_phase_lowpass};
use crate::least_squares::least_squares;
use crate::optimize::{
    Bounds, Budget, DifferentialEvolution, EvolutionStrategy, Executor, GeneticAlgorithm,
    JacobianMethod, LeastSquaresProblem, LevenbergMarquardt, NelderMead, OptimResult, Problem,
    Termination,
};
use crate::report::{FitReport, Stage};
use crate::uncertainty::{self, CiMethod};
use kernel::{Coefs, Kernel, Segment};

/// The parameter set of the model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Friction {
    /// `inertia, coulomb, viscous`: `Tf = Tc sgn(w) + B w`.
    Coulomb,
    /// `inertia, coulomb_pos, coulomb_neg, viscous_pos, viscous_neg`.
    AsymmetricCoulomb,
    /// `inertia, coulomb, static, stribeck_velocity, exponent, viscous`
    /// (IDENT-1's model).
    #[default]
    Stribeck,
    /// `inertia, coulomb_pos, coulomb_neg, static_pos, static_neg,
    /// stribeck_velocity, exponent, viscous_pos, viscous_neg` (one Stribeck
    /// velocity and exponent for both directions).
    AsymmetricStribeck,
}

/// A model: the friction's parameter set, and whether a constant torque
/// `offset` (imbalance, amplifier offset) is identified too.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub struct ModelForm {
    /// Friction parameters.
    pub friction: Friction,
    /// Identify a constant torque offset (appended as `offset`).
    pub offset: bool,
}

impl ModelForm {
    /// The form without offset.
    pub fn new(friction: Friction) -> Self {
        ModelForm {
            friction,
            offset: false,
        }
    }

    /// Parameter names, in the order of the parameter vector.
    pub fn names(&self) -> Vec<&'static str> {
        let mut v: Vec<&'static str> = match self.friction {
            Friction::Coulomb => vec!["inertia", "coulomb", "viscous"],
            Friction::AsymmetricCoulomb => vec![
                "inertia",
                "coulomb_pos",
                "coulomb_neg",
                "viscous_pos",
                "viscous_neg",
            ],
            Friction::Stribeck => vec![
                "inertia",
                "coulomb",
                "static",
                "stribeck_velocity",
                "exponent",
                "viscous",
            ],
            Friction::AsymmetricStribeck => vec![
                "inertia",
                "coulomb_pos",
                "coulomb_neg",
                "static_pos",
                "static_neg",
                "stribeck_velocity",
                "exponent",
                "viscous_pos",
                "viscous_neg",
            ],
        };
        if self.offset {
            v.push("offset");
        }
        v
    }

    /// Refuses the forms the data cannot determine: a torque offset with
    /// direction-dependent Coulomb levels (while moving, only `Tc+ + offset`
    /// and `Tc- - offset` act, so the offset is their unobservable split).
    pub fn check_identifiable(&self) -> Result<(), IdentError> {
        let asym = matches!(
            self.friction,
            Friction::AsymmetricCoulomb | Friction::AsymmetricStribeck
        );
        if asym && self.offset {
            return Err(IdentError::unidentifiable(
                "a torque offset cannot be told apart from direction-dependent Coulomb levels (only Tc+ + offset and Tc- - offset act while moving): fit the asymmetric model without offset, or the symmetric model with offset",
            ));
        }
        Ok(())
    }

    /// Whether the Stribeck part is identified.
    pub fn has_stribeck(&self) -> bool {
        matches!(
            self.friction,
            Friction::Stribeck | Friction::AsymmetricStribeck
        )
    }
}

/// All parameters of the rigid body, in the units of the data.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RigidBodyParams {
    /// Inertia `J`, torque unit / (rate unit / s); `> 0`.
    pub inertia: f64,
    /// Coulomb level `Tc+` in the positive direction, torque unit.
    pub coulomb_pos: f64,
    /// Coulomb level `Tc-` in the negative direction (a magnitude).
    pub coulomb_neg: f64,
    /// Static (breakaway) level `Ts+`.
    pub static_pos: f64,
    /// Static level `Ts-` (a magnitude).
    pub static_neg: f64,
    /// Stribeck velocity `ws`, rate unit; `> 0`.
    pub stribeck_velocity: f64,
    /// Stribeck exponent `δ`.
    pub exponent: f64,
    /// Viscous coefficient `B+`, torque unit / rate unit.
    pub viscous_pos: f64,
    /// Viscous coefficient `B-`.
    pub viscous_neg: f64,
    /// Constant torque offset.
    pub offset: f64,
}

impl RigidBodyParams {
    /// The parameters of `form` from its parameter vector `x`; the rest from
    /// `base` (tied pairs get the same value).
    pub fn from_vector(form: ModelForm, x: &[f64], base: &RigidBodyParams) -> RigidBodyParams {
        let mut p = *base;
        let g = |i: usize| x.get(i).copied().unwrap_or(0.0);
        match form.friction {
            Friction::Coulomb => {
                p.inertia = g(0);
                p.coulomb_pos = g(1);
                p.coulomb_neg = g(1);
                p.static_pos = g(1);
                p.static_neg = g(1);
                p.viscous_pos = g(2);
                p.viscous_neg = g(2);
            }
            Friction::AsymmetricCoulomb => {
                p.inertia = g(0);
                p.coulomb_pos = g(1);
                p.coulomb_neg = g(2);
                p.static_pos = g(1);
                p.static_neg = g(2);
                p.viscous_pos = g(3);
                p.viscous_neg = g(4);
            }
            Friction::Stribeck => {
                p.inertia = g(0);
                p.coulomb_pos = g(1);
                p.coulomb_neg = g(1);
                p.static_pos = g(2);
                p.static_neg = g(2);
                p.stribeck_velocity = g(3);
                p.exponent = g(4);
                p.viscous_pos = g(5);
                p.viscous_neg = g(5);
            }
            Friction::AsymmetricStribeck => {
                p.inertia = g(0);
                p.coulomb_pos = g(1);
                p.coulomb_neg = g(2);
                p.static_pos = g(3);
                p.static_neg = g(4);
                p.stribeck_velocity = g(5);
                p.exponent = g(6);
                p.viscous_pos = g(7);
                p.viscous_neg = g(8);
            }
        }
        if form.offset {
            p.offset = g(form.names().len() - 1);
        }
        p
    }

    /// The parameter vector of `form` (positive-direction values for tied pairs).
    pub fn to_vector(&self, form: ModelForm) -> Vec<f64> {
        let mut v = match form.friction {
            Friction::Coulomb => vec![self.inertia, self.coulomb_pos, self.viscous_pos],
            Friction::AsymmetricCoulomb => {
                vec![
                    self.inertia,
                    self.coulomb_pos,
                    self.coulomb_neg,
                    self.viscous_pos,
                    self.viscous_neg,
                ]
            }
            Friction::Stribeck => vec![
                self.inertia,
                self.coulomb_pos,
                self.static_pos,
                self.stribeck_velocity,
                self.exponent,
                self.viscous_pos,
            ],
            Friction::AsymmetricStribeck => vec![
                self.inertia,
                self.coulomb_pos,
                self.coulomb_neg,
                self.static_pos,
                self.static_neg,
                self.stribeck_velocity,
                self.exponent,
                self.viscous_pos,
                self.viscous_neg,
            ],
        };
        if form.offset {
            v.push(self.offset);
        }
        v
    }

    /// The friction torque `Tf(w)` (without the offset).
    pub fn friction(&self, w: f64) -> f64 {
        let (tc, ts, bv, s) = if w > 0.0 {
            (self.coulomb_pos, self.static_pos, self.viscous_pos, 1.0)
        } else if w < 0.0 {
            (self.coulomb_neg, self.static_neg, self.viscous_neg, -1.0)
        } else {
            return 0.0;
        };
        let phi = (-(w.abs() / self.stribeck_velocity).powf(self.exponent)).exp();
        s * (tc + (ts - tc) * phi) + bv * w
    }

    pub(crate) fn coefs(&self) -> Coefs {
        let drop_pos = self.static_pos - self.coulomb_pos;
        let drop_neg = self.static_neg - self.coulomb_neg;
        Coefs {
            inv_j: 1.0 / self.inertia,
            offset: self.offset,
            tc_pos: self.coulomb_pos,
            drop_pos,
            bv_pos: self.viscous_pos,
            tc_neg: self.coulomb_neg,
            drop_neg,
            bv_neg: self.viscous_neg,
            inv_ws: 1.0 / self.stribeck_velocity,
            exponent: self.exponent,
            stribeck: drop_pos != 0.0 || drop_neg != 0.0,
        }
    }
}

impl Default for RigidBodyParams {
    /// Unit inertia, no friction, Stribeck velocity 1, exponent 2.
    fn default() -> Self {
        RigidBodyParams {
            inertia: 1.0,
            coulomb_pos: 0.0,
            coulomb_neg: 0.0,
            static_pos: 0.0,
            static_neg: 0.0,
            stribeck_velocity: 1.0,
            exponent: 2.0,
            viscous_pos: 0.0,
            viscous_neg: 0.0,
            offset: 0.0,
        }
    }
}

/// What the output column measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum OutputKind {
    /// A rate (e.g. a gyro, deg/s).
    #[default]
    Velocity,
    /// A position (e.g. an encoder, deg): differentiated after a zero-phase
    /// low-pass.
    Position,
}

/// A record of one axis: torque per period (held), rate per sample.
#[derive(Debug, Clone, PartialEq)]
pub struct RigidBodyData {
    torque: Vec<f64>,
    velocity: Vec<f64>,
    ts: f64,
}

/// Fewest samples a fit accepts.
pub const MIN_SAMPLES: usize = 20;

impl RigidBodyData {
    /// A record from a torque (held over each period `ts`, s) and the rate
    /// at the start of each period. Errors on NaN/inf rows (naming the
    /// signal and sample), different lengths, fewer than [`MIN_SAMPLES`].
    pub fn new(torque: Vec<f64>, velocity: Vec<f64>, ts: f64) -> Result<Self, IdentError> {
        let ts = check_ts(ts)?;
        check_same_length(("torque", &torque), ("velocity", &velocity))?;
        check_finite("torque", &torque)?;
        check_finite("velocity", &velocity)?;
        if torque.len() < MIN_SAMPLES {
            return Err(IdentError::TooFewSamples {
                what: "rigid-body record".to_owned(),
                found: torque.len(),
                needed: MIN_SAMPLES,
            });
        }
        Ok(RigidBodyData {
            torque,
            velocity,
            ts,
        })
    }

    /// A record from a torque and a position: the rate is the central
    /// difference of the position low-passed at `cutoff_hz` without phase.
    pub fn from_position(
        torque: Vec<f64>,
        position: Vec<f64>,
        ts: f64,
        cutoff_hz: f64,
    ) -> Result<Self, IdentError> {
        check_finite("position", &position)?;
        let ts = check_ts(ts)?;
        let filtered = zero_phase_lowpass(&position, cutoff_hz, ts)?;
        Self::new(torque, central_difference(&filtered, ts), ts)
    }

    /// A record from table columns: `torque = gain × input`, the output a
    /// velocity or a position (low-passed at `position_cutoff_hz` before
    /// differentiating).
    pub fn from_columns(
        input: &[f64],
        input_gain: f64,
        output: &[f64],
        kind: OutputKind,
        ts: f64,
        position_cutoff_hz: f64,
    ) -> Result<Self, IdentError> {
        if !input_gain.is_finite() || input_gain == 0.0 {
            return Err(IdentError::setting(
                "input_gain",
                input_gain,
                "must be a finite, nonzero number",
            ));
        }
        check_finite("input", input)?;
        let torque: Vec<f64> = input.iter().map(|v| v * input_gain).collect();
        match kind {
            OutputKind::Velocity => Self::new(torque, output.to_vec(), ts),
            OutputKind::Position => {
                Self::from_position(torque, output.to_vec(), ts, position_cutoff_hz)
            }
        }
    }

    /// Torque per period.
    pub fn torque(&self) -> &[f64] {
        &self.torque
    }

    /// Rate per sample.
    pub fn velocity(&self) -> &[f64] {
        &self.velocity
    }

    /// Sample time, s.
    pub fn ts(&self) -> f64 {
        self.ts
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.torque.len()
    }

    /// Whether the record is empty (never, once built).
    pub fn is_empty(&self) -> bool {
        self.torque.is_empty()
    }

    /// Checks that the rate moves in both directions (for asymmetric
    /// models), naming the direction that is missing.
    pub(crate) fn check_directions(&self, deadband: f64, needed: usize) -> Result<(), IdentError> {
        let pos = self.velocity.iter().filter(|w| **w > deadband).count();
        let neg = self.velocity.iter().filter(|w| **w < -deadband).count();
        for (count, dir) in [(pos, "positive"), (neg, "negative")] {
            if count < needed {
                return Err(IdentError::Unidentifiable {
                    reason: format!(
                        "the rate exceeds the dead band {deadband} in the {dir} direction in only {count} samples (at least {needed} needed): excite motion in both directions"
                    ),
                });
            }
        }
        Ok(())
    }
}

/// How the equation error is formed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum EquationError {
    /// `u = J a + Tf(w) (+ offset)` at the middle of every period: the rate
    /// low-passed without phase, `a` its central difference about the
    /// middle of the period (where the held torque acts), the torque and
    /// every friction regressor filtered with the same filter.
    FilteredDerivative,
    /// The integral form over windows of `window` samples:
    /// `w(k) - w(s) = (1/J) Σ_{i=s}^{k-1} [u_i - Tf(w̄_i) (- offset)] Ts`,
    /// `w̄_i = (w_i + w_{i+1})/2`, for every `k` of the window starting at
    /// `s`. Nothing is differentiated or filtered, so the noise is not
    /// amplified and a stick-slip transient is not smeared; periods with
    /// `|w̄|` in the dead band count as stuck (no acceleration, no friction
    /// term), where the friction is whatever holds the axis. Linear in
    /// `1/J`, `Tc/J`, `(Ts - Tc)/J`, `B/J` (and `offset/J`).
    Integral {
        /// Samples per window, at least 2.
        window: usize,
    },
}

/// Settings of the equation-error (least-squares) fit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LinearSettings {
    /// Which equation error.
    pub method: EquationError,
    /// Cutoff of the zero-phase low-pass (filtered-derivative form), Hz;
    /// `None` is `0.04 / ts` (40 Hz at 1 kHz).
    pub cutoff_hz: Option<f64>,
    /// Periods with `|w̄|` below this (rate unit) are left out (filtered
    /// derivative) or count as stuck (integral); `None` is three times the
    /// noise level ([`crate::filter::noise_std`]).
    pub deadband: Option<f64>,
    /// Keep every `decimate`-th row.
    pub decimate: usize,
    /// Grid of the Stribeck velocity (log-spaced over its bounds) × exponent
    /// (linear), for the variable projection of a Stribeck form.
    pub grid: (usize, usize),
}

impl Default for LinearSettings {
    /// Integral form over 50-sample windows, automatic dead band, 25 × 11 grid.
    fn default() -> Self {
        LinearSettings {
            method: EquationError::Integral { window: 50 },
            cutoff_hz: None,
            deadband: None,
            decimate: 1,
            grid: (25, 11),
        }
    }
}

/// The result of the equation-error fit.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearFitResult {
    /// The parameters (for a Stribeck form, at the best grid point).
    pub params: RigidBodyParams,
    /// The report (RMSE of the equation error: torque unit for the filtered
    /// derivative, rate unit for the integral form).
    pub report: FitReport,
}

fn sign(w: f64) -> f64 {
    if w > 0.0 {
        1.0
    } else if w < 0.0 {
        -1.0
    } else {
        0.0
    }
}

fn phi(w: f64, ws: f64, delta: f64) -> f64 {
    kernel::stribeck_decay(w.abs() / ws, delta)
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn gram(a: &[Vec<f64>], b: &[Vec<f64>]) -> Vec<f64> {
    let mut g = Vec::with_capacity(a.len() * b.len());
    for x in a {
        for y in b {
            g.push(dot(x, y));
        }
    }
    g
}

/// SSR of the least-squares fit on `fixed ∪ extra` by the (equilibrated)
/// normal equations, `fixed`'s Gram matrix and `Xᵀy` given.
fn grid_ssr(
    fixed: &[Vec<f64>],
    gram0: &[f64],
    xty0: &[f64],
    yty: f64,
    extra: &[Vec<f64>],
    y: &[f64],
) -> Option<f64> {
    let p0 = fixed.len();
    let q = p0 + extra.len();
    let mut g = vec![0.0; q * q];
    for i in 0..p0 {
        for j in 0..p0 {
            g[i * q + j] = gram0[i * p0 + j];
        }
    }
    for (e, col) in extra.iter().enumerate() {
        let k = p0 + e;
        for (i, f) in fixed.iter().enumerate() {
            let v = dot(f, col);
            g[i * q + k] = v;
            g[k * q + i] = v;
        }
        for (e2, col2) in extra.iter().enumerate() {
            g[k * q + p0 + e2] = dot(col, col2);
        }
    }
    let mut xty = xty0.to_vec();
    xty.extend(extra.iter().map(|c| dot(c, y)));
    let s: Vec<f64> = (0..q).map(|i| 1.0 / g[i * q + i].sqrt()).collect();
    if s.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let gs: Vec<f64> = (0..q * q).map(|k| g[k] * s[k / q] * s[k % q]).collect();
    let l = crate::least_squares::cholesky(&gs, q)?;
    let bs: Vec<f64> = xty.iter().zip(&s).map(|(a, b)| a * b).collect();
    let beta = crate::least_squares::cholesky_solve(&l, q, &bs);
    let fitted: f64 = beta.iter().zip(&bs).map(|(a, b)| a * b).sum();
    Some((yty - fitted).max(0.0))
}

/// What a friction column stands for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Column {
    /// `sgn(w)` → Coulomb (both directions).
    Sign,
    /// `[w > 0]` → Coulomb+.
    Pos,
    /// `-[w < 0]` → Coulomb-.
    Neg,
    /// `w` → viscous.
    Rate,
    /// `w [w > 0]` → viscous+.
    RatePos,
    /// `w [w < 0]` → viscous-.
    RateNeg,
    /// `φ sgn(w)` → drop (both).
    Drop,
    /// `φ [w > 0]` → drop+.
    DropPos,
    /// `-φ [w < 0]` → drop-.
    DropNeg,
    /// `1` → offset.
    Offset,
}

impl Column {
    fn value(self, w: f64, ws: f64, delta: f64) -> f64 {
        match self {
            Column::Sign => sign(w),
            Column::Pos => f64::from(u8::from(w > 0.0)),
            Column::Neg => -f64::from(u8::from(w < 0.0)),
            Column::Rate => w,
            Column::RatePos => {
                if w > 0.0 {
                    w
                } else {
                    0.0
                }
            }
            Column::RateNeg => {
                if w < 0.0 {
                    w
                } else {
                    0.0
                }
            }
            Column::Drop => sign(w) * phi(w, ws, delta),
            Column::DropPos => {
                if w > 0.0 {
                    phi(w, ws, delta)
                } else {
                    0.0
                }
            }
            Column::DropNeg => {
                if w < 0.0 {
                    -phi(w, ws, delta)
                } else {
                    0.0
                }
            }
            Column::Offset => 1.0,
        }
    }

    fn is_stribeck(self) -> bool {
        matches!(self, Column::Drop | Column::DropPos | Column::DropNeg)
    }

    fn name(self) -> &'static str {
        match self {
            Column::Sign => "coulomb",
            Column::Pos => "coulomb_pos",
            Column::Neg => "coulomb_neg",
            Column::Rate => "viscous",
            Column::RatePos => "viscous_pos",
            Column::RateNeg => "viscous_neg",
            Column::Drop => "static - coulomb",
            Column::DropPos => "static_pos - coulomb_pos",
            Column::DropNeg => "static_neg - coulomb_neg",
            Column::Offset => "offset",
        }
    }

    fn of(form: ModelForm) -> Vec<Column> {
        let mut c = match form.friction {
            Friction::Coulomb => vec![Column::Sign, Column::Rate],
            Friction::AsymmetricCoulomb => {
                vec![Column::Pos, Column::Neg, Column::RatePos, Column::RateNeg]
            }
            Friction::Stribeck => vec![Column::Sign, Column::Rate, Column::Drop],
            Friction::AsymmetricStribeck => vec![
                Column::Pos,
                Column::Neg,
                Column::RatePos,
                Column::RateNeg,
                Column::DropPos,
                Column::DropNeg,
            ],
        };
        if form.offset {
            c.push(Column::Offset);
        }
        c
    }
}

/// The rows of an equation-error regression, ready for any (ws, δ).
struct Design {
    method: EquationError,
    ts: f64,
    /// Mid-period rate per period (filtered for the derivative form).
    rate: Vec<f64>,
    /// Whether the period counts (outside the dead band).
    moving: Vec<bool>,
    /// Derivative form: kept periods; integral form: (window start, k) rows.
    rows: Vec<(usize, usize)>,
    /// Target per row.
    y: Vec<f64>,
    /// First column per row (acceleration, or ∫u).
    lead: Vec<f64>,
    /// Cluster of each row (window), for the covariance.
    cluster: Vec<usize>,
    cutoff_hz: f64,
}

impl Design {
    fn new(data: &RigidBodyData, s: &LinearSettings) -> Result<Self, IdentError> {
        let ts = data.ts;
        let n = data.len();
        let deadband = match s.deadband {
            Some(d) if d.is_finite() && d >= 0.0 => d,
            Some(d) => {
                return Err(IdentError::setting(
                    "deadband",
                    d,
                    "must be a finite number >= 0",
                ));
            }
            None => 3.0 * crate::filter::noise_std(&data.velocity),
        };
        let step = s.decimate.max(1);
        match s.method {
            EquationError::FilteredDerivative => {
                let cutoff = s.cutoff_hz.unwrap_or(0.04 / ts);
                let wf = zero_phase_lowpass(&data.velocity, cutoff, ts)?;
                let uf = zero_phase_lowpass(&data.torque, cutoff, ts)?;
                let rate: Vec<f64> = (0..n - 1).map(|k| 0.5 * (wf[k] + wf[k + 1])).collect();
                let moving: Vec<bool> = rate.iter().map(|w| w.abs() > deadband).collect();
                let kept: Vec<usize> = (0..n - 1).filter(|&k| moving[k]).step_by(step).collect();
                Ok(Design {
                    method: s.method,
                    ts,
                    y: kept.iter().map(|&k| uf[k]).collect(),
                    lead: kept.iter().map(|&k| (wf[k + 1] - wf[k]) / ts).collect(),
                    cluster: kept.clone(),
                    rows: kept.iter().map(|&k| (k, k)).collect(),
                    rate,
                    moving,
                    cutoff_hz: cutoff,
                })
            }
            EquationError::Integral { window } => {
                if window < 2 {
                    return Err(IdentError::setting(
                        "window",
                        window,
                        "needs at least 2 samples",
                    ));
                }
                let w = &data.velocity;
                let rate: Vec<f64> = (0..n - 1).map(|k| 0.5 * (w[k] + w[k + 1])).collect();
                let moving: Vec<bool> = rate.iter().map(|v| v.abs() > deadband).collect();
                let mut rows = Vec::new();
                let mut y = Vec::new();
                let mut lead = Vec::new();
                let mut cluster = Vec::new();
                let mut s0 = 0;
                let mut win = 0;
                while s0 + 1 < n {
                    let mut acc = 0.0;
                    let mut any = false;
                    for k in s0 + 1..(s0 + window).min(n) {
                        let i = k - 1;
                        if moving[i] {
                            acc += data.torque[i] * ts;
                            any = true;
                        }
                        if any && (k - s0) % step == 0 {
                            rows.push((s0, k));
                            y.push(w[k] - w[s0]);
                            lead.push(acc);
                            cluster.push(win);
                        }
                    }
                    s0 += window;
                    win += 1;
                }
                Ok(Design {
                    method: s.method,
                    ts,
                    rate,
                    moving,
                    rows,
                    y,
                    lead,
                    cluster,
                    cutoff_hz: 0.0,
                })
            }
        }
    }

    /// A friction column for (ws, δ), row by row.
    fn column(&self, c: Column, ws: f64, delta: f64) -> Result<Vec<f64>, IdentError> {
        let per: Vec<f64> = self
            .rate
            .iter()
            .zip(&self.moving)
            .map(|(w, m)| if *m { c.value(*w, ws, delta) } else { 0.0 })
            .collect();
        match self.method {
            EquationError::FilteredDerivative => {
                let raw: Vec<f64> = self.rate.iter().map(|w| c.value(*w, ws, delta)).collect();
                let f = zero_phase_lowpass(&raw, self.cutoff_hz, self.ts)?;
                Ok(self.rows.iter().map(|&(k, _)| f[k]).collect())
            }
            EquationError::Integral { .. } => {
                // Cumulative sums from each window start, read at each row.
                let mut out = Vec::with_capacity(self.rows.len());
                let mut cur_start = usize::MAX;
                let mut acc = 0.0;
                let mut next = 0;
                for &(s0, k) in &self.rows {
                    if s0 != cur_start {
                        cur_start = s0;
                        acc = 0.0;
                        next = s0;
                    }
                    while next < k {
                        acc -= per[next] * self.ts;
                        next += 1;
                    }
                    out.push(acc);
                }
                Ok(out)
            }
        }
    }

    fn columns(&self, cols: &[Column], ws: f64, delta: f64) -> Result<Vec<Vec<f64>>, IdentError> {
        let mut out = vec![self.lead.clone()];
        for c in cols {
            out.push(self.column(*c, ws, delta)?);
        }
        Ok(out)
    }

    /// Physical coefficients `[J, c_1, ...]` from the regression's, and the
    /// Jacobian of that map (row-major) for the delta method.
    fn physical(&self, theta: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let p = theta.len();
        match self.method {
            EquationError::FilteredDerivative => {
                let mut g = vec![0.0; p * p];
                for i in 0..p {
                    g[i * p + i] = 1.0;
                }
                (theta.to_vec(), g)
            }
            EquationError::Integral { .. } => {
                // theta = [1/J, c_i/J]: J = 1/t0, c_i = t_i / t0.
                let t0 = theta[0];
                let mut v = vec![1.0 / t0];
                v.extend(theta[1..].iter().map(|t| t / t0));
                let mut g = vec![0.0; p * p];
                g[0] = -1.0 / (t0 * t0);
                for i in 1..p {
                    g[i * p] = -theta[i] / (t0 * t0);
                    g[i * p + i] = 1.0 / t0;
                }
                (v, g)
            }
        }
    }
}

/// Equation-error fit of `form` (see the module docs and [`EquationError`]),
/// closed form for the linear parameters. For a Stribeck form, `ws` and `δ`
/// are searched on a grid over `bounds` (their entries `stribeck_velocity`
/// and `exponent`; default `[1e-3, 1] × max|w|` and `[0.5, 3]`), the linear
/// parameters solved at each point (variable projection).
///
/// Intervals: cluster-robust (by window, integral form) or Newey–West
/// (filtered derivative, whose filter correlates neighbouring rows)
/// covariance of the regression, mapped to the parameters by the delta
/// method. `ws` and `δ` get no interval here (a warning says so): use
/// [`fit`] for them.
pub fn fit_linear(
    data: &RigidBodyData,
    form: ModelForm,
    settings: &LinearSettings,
    bounds: Option<&Bounds>,
) -> Result<LinearFitResult, IdentError> {
    let t0 = Instant::now();
    form.check_identifiable()?;
    let asym = matches!(
        form.friction,
        Friction::AsymmetricCoulomb | Friction::AsymmetricStribeck
    );
    if asym {
        data.check_directions(0.0, 10)?;
    }
    let design = Design::new(data, settings)?;
    let cols = Column::of(form);
    let min_rows = cols.len() + 6;
    let moving = design.moving.iter().filter(|m| **m).count();
    if moving < min_rows || design.rows.len() < min_rows {
        return Err(IdentError::TooFewSamples {
            what: "periods with the axis moving (rate outside the dead band)".to_owned(),
            found: moving.min(design.rows.len()),
            needed: min_rows,
        });
    }
    let mut names: Vec<&str> = vec!["inertia"];
    names.extend(cols.iter().map(|c| c.name()));
    let peak = data
        .velocity
        .iter()
        .fold(0.0f64, |a, v| a.max(v.abs()))
        .max(f64::MIN_POSITIVE);
    let range = |name: &str, lo: f64, hi: f64| -> (f64, f64) {
        bounds
            .and_then(|b| {
                b.names()
                    .iter()
                    .position(|n| n == name)
                    .map(|i| (b.lower()[i], b.upper()[i]))
            })
            .unwrap_or((lo, hi))
    };
    let mut warnings = Vec::new();
    let (fit, ws, delta) = if form.has_stribeck() {
        let (ws_lo, ws_hi) = range("stribeck_velocity", 1e-3 * peak, peak);
        let ws_lo = ws_lo.max(f64::MIN_POSITIVE);
        let (d_lo, d_hi) = range("exponent", 0.5, 3.0);
        let (nw, nd) = (settings.grid.0.max(2), settings.grid.1.max(2));
        let grid: Vec<(f64, f64)> = (0..nw)
            .flat_map(|i| {
                let ws = ws_lo * (ws_hi / ws_lo).powf(i as f64 / (nw - 1) as f64);
                (0..nd).map(move |j| (ws, d_lo + (d_hi - d_lo) * j as f64 / (nd - 1) as f64))
            })
            .collect();
        // The grid is ranked by the normal equations (the columns that do not
        // depend on ws, δ are formed and multiplied once); the best point is
        // then solved by QR.
        let stribeck_cols: Vec<Column> = cols.iter().copied().filter(|c| c.is_stribeck()).collect();
        let fixed_cols: Vec<Column> = cols.iter().copied().filter(|c| !c.is_stribeck()).collect();
        let fixed = design.columns(&fixed_cols, 1.0, 2.0)?;
        let gram0 = gram(&fixed, &fixed);
        let xty0: Vec<f64> = fixed.iter().map(|c| dot(c, &design.y)).collect();
        let yty = dot(&design.y, &design.y);
        let ssrs: Vec<f64> = grid
            .par_iter()
            .map(|&(ws, d)| {
                let extra: Vec<Vec<f64>> = stribeck_cols
                    .iter()
                    .filter_map(|c| design.column(*c, ws, d).ok())
                    .collect();
                grid_ssr(&fixed, &gram0, &xty0, yty, &extra, &design.y).unwrap_or(f64::INFINITY)
            })
            .collect();
        let mut best: Option<usize> = None;
        for (i, s) in ssrs.iter().enumerate() {
            if s.is_finite() && best.is_none_or(|b| *s < ssrs[b]) {
                best = Some(i);
            }
        }
        let Some(bi) = best else {
            return Err(IdentError::Singular {
                what: "at every point of the Stribeck grid the regressors are dependent: the rate does not cover the Stribeck region".to_owned(),
            });
        };
        let (ws, d) = grid[bi];
        let fit = least_squares(&design.columns(&cols, ws, d)?, &design.y, &names)?;
        warnings.push(format!(
            "stribeck_velocity and exponent come from a {nw} x {nd} grid; the equation-error fit gives them no interval"
        ));
        (fit, ws, d)
    } else {
        let c = design.columns(&cols, 1.0, 2.0)?;
        (least_squares(&c, &design.y, &names)?, 1.0, 2.0)
    };
    let (phys, g) = design.physical(&fit.coefficients);
    let q = phys.len();
    // Regression covariance, then the delta method.
    let regressors = design.columns(&cols, ws, delta)?;
    let cov_theta = match design.method {
        EquationError::FilteredDerivative => {
            let lags = ((3.0 / (design.cutoff_hz * design.ts)).ceil() as usize
                / settings.decimate.max(1))
            .max(1);
            uncertainty::hac_covariance(&regressors, &design.y, &fit.coefficients, lags)
        }
        EquationError::Integral { .. } => uncertainty::cluster_covariance(
            &regressors,
            &design.y,
            &fit.coefficients,
            &design.cluster,
        ),
    };
    // The delta method, G Σ Gᵀ: the columns of G as directions.
    let cov = uncertainty::from_directions(&uncertainty::columns(&g, q), &cov_theta);
    // Parameters.
    let mut p = RigidBodyParams {
        inertia: phys[0],
        stribeck_velocity: ws,
        exponent: delta,
        ..RigidBodyParams::default()
    };
    let idx = |c: Column| cols.iter().position(|x| *x == c).map(|i| i + 1);
    let get = |c: Column| idx(c).map_or(0.0, |i| phys[i]);
    if asym {
        p.coulomb_pos = get(Column::Pos);
        p.coulomb_neg = get(Column::Neg);
        p.viscous_pos = get(Column::RatePos);
        p.viscous_neg = get(Column::RateNeg);
        p.static_pos = p.coulomb_pos + get(Column::DropPos);
        p.static_neg = p.coulomb_neg + get(Column::DropNeg);
    } else {
        p.coulomb_pos = get(Column::Sign);
        p.coulomb_neg = p.coulomb_pos;
        p.viscous_pos = get(Column::Rate);
        p.viscous_neg = p.viscous_pos;
        p.static_pos = p.coulomb_pos + get(Column::Drop);
        p.static_neg = p.static_pos;
    }
    p.offset = get(Column::Offset);
    let z = uncertainty::t95(
        (design.cluster.iter().max().copied().unwrap_or(0) + 1).max(2) as f64 - 1.0,
    );
    let var = |i: usize| cov[i * q + i].max(0.0);
    let sum_sd = |i: Option<usize>, j: Option<usize>| -> f64 {
        match (i, j) {
            (Some(i), Some(j)) => (var(i) + var(j) + 2.0 * cov[i * q + j]).max(0.0).sqrt(),
            (Some(i), None) => var(i).sqrt(),
            _ => f64::NAN,
        }
    };
    let names_out = form.names();
    let values = p.to_vector(form);
    let mut ci95 = Vec::with_capacity(values.len());
    for (k, name) in names_out.iter().enumerate() {
        let sd = match *name {
            "inertia" => var(0).sqrt(),
            "coulomb" => sum_sd(idx(Column::Sign), None),
            "coulomb_pos" => sum_sd(idx(Column::Pos), None),
            "coulomb_neg" => sum_sd(idx(Column::Neg), None),
            "viscous" => sum_sd(idx(Column::Rate), None),
            "viscous_pos" => sum_sd(idx(Column::RatePos), None),
            "viscous_neg" => sum_sd(idx(Column::RateNeg), None),
            "offset" => sum_sd(idx(Column::Offset), None),
            "static" => sum_sd(idx(Column::Sign), idx(Column::Drop)),
            "static_pos" => sum_sd(idx(Column::Pos), idx(Column::DropPos)),
            "static_neg" => sum_sd(idx(Column::Neg), idx(Column::DropNeg)),
            _ => 0.0,
        };
        ci95.push(((*name).to_owned(), [values[k] - z * sd, values[k] + z * sd]));
    }
    let method = match design.method {
        EquationError::FilteredDerivative => "equation-error(filtered-derivative)".to_owned(),
        EquationError::Integral { window } => format!("equation-error(integral, window {window})"),
    };
    let ci_method = match design.method {
        EquationError::FilteredDerivative => "least squares, Newey-West covariance, delta method",
        EquationError::Integral { .. } => {
            "least squares, covariance clustered by window, delta method"
        }
    };
    let secs = t0.elapsed().as_secs_f64();
    let report = FitReport {
        model: "rigid-body".to_owned(),
        objective: method,
        parameters: names_out
            .iter()
            .map(|s| (*s).to_owned())
            .zip(values)
            .collect(),
        ci95,
        ci_method: ci_method.to_owned(),
        rmse: fit.rmse(),
        samples: fit.rows,
        evaluations: 1,
        seconds: secs,
        termination: Termination::ClosedForm,
        stages: vec![Stage {
            solver: "least-squares".to_owned(),
            cost: fit.rmse(),
            iterations: 0,
            evaluations: 1,
            termination: Termination::ClosedForm,
            seconds: secs,
        }],
        warnings,
    };
    Ok(LinearFitResult { params: p, report })
}

/// The simulation-error objective.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Objective {
    /// One-step prediction from each measured sample to the next.
    OneStep,
    /// Segmented simulation error, reset to the measured rate every `length`
    /// samples (at `k > 0` with `k mod length = 0`; that sample is not
    /// scored). With `start_at_rest` the first segment starts from rate 0 and
    /// its first sample is scored (IDENT-1's rule); otherwise from the
    /// measured rate, unscored.
    Segmented {
        /// Samples per segment `M`, at least 2.
        length: usize,
        /// Start the first segment at rest.
        start_at_rest: bool,
    },
    /// One open-loop simulation of the whole record. Chaotic in the
    /// parameters for friction integrators: for checking, not fitting.
    OpenLoop {
        /// Start at rest (scoring sample 0) rather than at the measured rate.
        start_at_rest: bool,
    },
}

impl Objective {
    /// A short name for reports: `one-step`, `segmented(50)`, `open-loop`.
    pub fn label(&self) -> String {
        match self {
            Objective::OneStep => "one-step".to_owned(),
            Objective::Segmented { length, .. } => format!("segmented({length})"),
            Objective::OpenLoop { .. } => "open-loop".to_owned(),
        }
    }

    /// The segments of a record of `n` samples with measured rate `y`, and
    /// the cluster (segment) of each sample, `usize::MAX` if not scored.
    fn segments(&self, y: &[f64]) -> Result<(Vec<Segment>, Vec<usize>), IdentError> {
        let n = y.len();
        let mut segs = Vec::new();
        let mut cluster = vec![usize::MAX; n];
        match *self {
            Objective::OneStep => {
                for k in 0..n - 1 {
                    segs.push(Segment {
                        start: k,
                        periods: 1,
                        w0: y[k],
                        score_start: false,
                    });
                    cluster[k + 1] = k;
                }
            }
            Objective::Segmented {
                length,
                start_at_rest,
            } => {
                if length < 2 {
                    return Err(IdentError::setting(
                        "segment",
                        length,
                        "needs at least 2 samples per segment",
                    ));
                }
                let mut start = 0;
                while start < n {
                    let periods = (length - 1).min(n - 1 - start);
                    let first = start == 0;
                    let at_rest = first && start_at_rest;
                    segs.push(Segment {
                        start,
                        periods,
                        w0: if at_rest { 0.0 } else { y[start] },
                        score_start: at_rest,
                    });
                    let j = segs.len() - 1;
                    let from = if at_rest { start } else { start + 1 };
                    for c in cluster.iter_mut().take(start + periods + 1).skip(from) {
                        *c = j;
                    }
                    start += length;
                }
            }
            Objective::OpenLoop { start_at_rest } => {
                segs.push(Segment {
                    start: 0,
                    periods: n - 1,
                    w0: if start_at_rest { 0.0 } else { y[0] },
                    score_start: start_at_rest,
                });
                let from = usize::from(!start_at_rest);
                for c in cluster.iter_mut().skip(from) {
                    *c = 0;
                }
            }
        }
        Ok((segs, cluster))
    }
}

/// The simulation error of a record as a [`LeastSquaresProblem`] over the
/// parameter vector of a [`ModelForm`]: residuals `model - measured` at
/// every sample (0 where not scored), cost the RMSE over the scored samples.
pub struct SimulationError {
    kernel: Kernel,
    form: ModelForm,
    bounds: Bounds,
    base: RigidBodyParams,
    cluster: Vec<usize>,
    objective: Objective,
    pub(crate) segments: Vec<Segment>,
    pub(crate) torque: Vec<f64>,
    pub(crate) velocity: Vec<f64>,
    pub(crate) ts: f64,
    pub(crate) substeps: usize,
}

impl SimulationError {
    /// The objective on `data` for `form` within `bounds` (named as
    /// `form.names()`, in that order), integrating with RK4 at `substeps`
    /// per period. Parameters not in the form take `base`'s values.
    pub fn new(
        data: &RigidBodyData,
        form: ModelForm,
        objective: Objective,
        bounds: Bounds,
        substeps: usize,
        base: RigidBodyParams,
    ) -> Result<Self, IdentError> {
        let names = form.names();
        if bounds.names().len() != names.len()
            || bounds.names().iter().zip(&names).any(|(a, b)| a != b)
        {
            return Err(IdentError::setting(
                "bounds",
                bounds.names().join(","),
                format!(
                    "must name the parameters {} in this order",
                    names.join(", ")
                ),
            ));
        }
        for (i, n) in names.iter().enumerate() {
            let lo = bounds.lower()[i];
            let must_be_positive = matches!(*n, "inertia" | "stribeck_velocity");
            if must_be_positive && lo <= 0.0 {
                return Err(IdentError::InvalidBounds {
                    name: (*n).to_owned(),
                    lower: lo,
                    upper: bounds.upper()[i],
                });
            }
        }
        if substeps == 0 || substeps > 1000 {
            return Err(IdentError::setting(
                "substeps",
                substeps,
                "must be in 1..=1000",
            ));
        }
        let (segments, cluster) = objective.segments(&data.velocity)?;
        let kernel = Kernel::new(&data.torque, &data.velocity, &segments, data.ts, substeps);
        Ok(SimulationError {
            kernel,
            form,
            bounds,
            base,
            cluster,
            objective,
            segments,
            torque: data.torque.clone(),
            velocity: data.velocity.clone(),
            ts: data.ts,
            substeps,
        })
    }

    /// All parameters at the vector `x`.
    pub fn params(&self, x: &[f64]) -> RigidBodyParams {
        RigidBodyParams::from_vector(self.form, x, &self.base)
    }

    /// Number of scored samples.
    pub fn scored(&self) -> usize {
        self.kernel.scored()
    }

    /// The segment of each residual (`usize::MAX` where not scored), for
    /// confidence intervals clustered by segment.
    pub fn clusters(&self) -> &[usize] {
        &self.cluster
    }

    /// The objective.
    pub fn objective(&self) -> Objective {
        self.objective
    }

    /// RMSE at the full parameter set `p`.
    pub fn rmse_at(&self, p: &RigidBodyParams) -> f64 {
        let mut r = vec![0.0; self.kernel.samples()];
        self.kernel.residuals(&p.coefs(), &mut r);
        self.cost_of_residuals(&r)
    }

    /// The same objective on another rate record `y` with other segments
    /// (the torque, form and bounds kept).
    pub(crate) fn with_data(&self, y: Vec<f64>, segments: Vec<Segment>) -> SimulationError {
        let kernel = Kernel::new(&self.torque, &y, &segments, self.ts, self.substeps);
        SimulationError {
            kernel,
            form: self.form,
            bounds: self.bounds.clone(),
            base: self.base,
            cluster: self.cluster.clone(),
            objective: self.objective,
            segments,
            torque: self.torque.clone(),
            velocity: y,
            ts: self.ts,
            substeps: self.substeps,
        }
    }

    /// Residuals at the vector `x`.
    pub(crate) fn residuals_vec(&self, x: &[f64]) -> Vec<f64> {
        let mut r = vec![0.0; self.kernel.samples()];
        self.kernel.residuals(&self.params(x).coefs(), &mut r);
        r
    }

    /// Residuals at the full parameter set `p`.
    pub fn residuals_at(&self, p: &RigidBodyParams) -> Vec<f64> {
        let mut r = vec![0.0; self.kernel.samples()];
        self.kernel.residuals(&p.coefs(), &mut r);
        r
    }
}

impl Problem for SimulationError {
    fn bounds(&self) -> &Bounds {
        &self.bounds
    }

    fn cost(&self, x: &[f64]) -> f64 {
        self.rmse_at(&self.params(x))
    }

    /// A whole population simulated in one batched pass.
    fn cost_many(&self, xs: &[Vec<f64>]) -> Vec<f64> {
        self.residuals_many(xs)
            .iter()
            .map(|r| self.cost_of_residuals(r))
            .collect()
    }
}

impl LeastSquaresProblem for SimulationError {
    fn residual_count(&self) -> usize {
        self.kernel.samples()
    }

    fn residuals(&self, x: &[f64], out: &mut [f64]) {
        self.kernel.residuals(&self.params(x).coefs(), out);
    }

    fn cost_of_residuals(&self, r: &[f64]) -> f64 {
        (r.iter().map(|v| v * v).sum::<f64>() / self.kernel.scored().max(1) as f64).sqrt()
    }

    /// A whole population simulated in one batched pass (a lane per
    /// parameter set and segment), bitwise equal to one at a time.
    fn residuals_many(&self, xs: &[Vec<f64>]) -> Vec<Vec<f64>> {
        let cs: Vec<Coefs> = xs.iter().map(|x| self.params(x).coefs()).collect();
        self.kernel.residuals_many(&cs)
    }
}

/// The global search before the local polish.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum GlobalSearch {
    /// None: start the local search from the equation-error fit.
    None,
    /// Differential evolution (its start member is the equation-error fit).
    DifferentialEvolution {
        /// Solver settings.
        solver: DifferentialEvolution,
        /// Budget.
        budget: Budget,
    },
    /// The paper's GA.
    Genetic {
        /// Solver settings.
        solver: GeneticAlgorithm,
        /// Budget.
        budget: Budget,
    },
}

/// The derivative-free finish on the objective's fine-scale roughness.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Polish {
    /// None: the result of the local search.
    None,
    /// Nelder–Mead on the full objective.
    NelderMead {
        /// Solver settings.
        solver: NelderMead,
        /// Budget.
        budget: Budget,
    },
    /// A (1+λ) evolution strategy on the [`SegmentSurrogate`] (smooth
    /// segments linearized, stick-slip segments simulated), its search
    /// covariance the inverse of the smooth segments' `JᵀJ`, its step such
    /// that one step raises the smooth part of the RMSE by `step` (relative).
    /// Run `rounds` times, the surrogate rebuilt at each round's result; every
    /// result is checked on the full objective and kept only if better.
    Surrogate {
        /// Solver settings (its `covariance` and `sigma` are set per round).
        solver: EvolutionStrategy,
        /// Surrogate evaluations per round.
        budget: Budget,
        /// Rounds.
        rounds: usize,
        /// Relative RMSE increase per step of the smooth part.
        step: f64,
        /// Rate (rate unit) under which a segment counts as rough; `None` is
        /// five times the noise level of the rate ([`crate::filter::noise_std`]).
        threshold: Option<f64>,
    },
}

/// Settings of [`fit`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FitSettings {
    /// Simulation-error objective.
    pub objective: Objective,
    /// RK4 substeps per period.
    pub substeps: usize,
    /// The equation-error start.
    pub linear: LinearSettings,
    /// Optional global search.
    pub global: GlobalSearch,
    /// Levenberg–Marquardt on the residuals (`None`: skip).
    pub local: Option<LevenbergMarquardt>,
    /// Its budget.
    pub local_budget: Budget,
    /// The finish.
    pub polish: Polish,
    /// How the 95 % intervals are computed.
    pub confidence: CiMethod,
}

impl Default for FitSettings {
    /// Segmented objective with `M = 50` started at rest, 10 substeps; the
    /// integral equation-error start; no global search; LM with 1 %
    /// central-difference steps (at most 30 iterations); the surrogate polish
    /// (λ = 16, 4 rounds of 1200 evaluations, step 3e-5); bias-aware
    /// intervals.
    fn default() -> Self {
        FitSettings {
            objective: Objective::Segmented {
                length: 50,
                start_at_rest: true,
            },
            substeps: 10,
            linear: LinearSettings::default(),
            global: GlobalSearch::None,
            local: Some(LevenbergMarquardt {
                jacobian: JacobianMethod::Central {
                    relative_step: 1e-2,
                },
                cost_tolerance: 1e-6,
                step_tolerance: 1e-7,
                ..LevenbergMarquardt::default()
            }),
            local_budget: Budget::iterations(30),
            polish: Polish::Surrogate {
                solver: EvolutionStrategy {
                    lambda: 16,
                    expand: 1.1,
                    shrink: 0.95,
                    ..EvolutionStrategy::default()
                },
                budget: Budget::evaluations(1200),
                rounds: 4,
                step: 3e-5,
                threshold: None,
            },
            confidence: CiMethod::BiasAware,
        }
    }
}

/// The result of [`fit`].
#[derive(Debug, Clone, PartialEq)]
pub struct RigidBodyFit {
    /// All parameters.
    pub params: RigidBodyParams,
    /// The report.
    pub report: FitReport,
    /// The equation-error start.
    pub start: RigidBodyParams,
    /// Standard errors of the parameter vector (before any bias widening).
    pub standard_errors: Vec<f64>,
    /// The estimated bias from reset noise ([`CiMethod::BiasAware`]).
    pub bias: Option<Vec<f64>>,
}

/// Default bounds of a form for a record: inertia, levels and viscous from
/// the scale of the data (wide), `ws` over `[1e-3, 1] × max|w|`, `δ` in
/// `[0.5, 3]`.
pub fn default_bounds(data: &RigidBodyData, form: ModelForm) -> Result<Bounds, IdentError> {
    let umax = data
        .torque
        .iter()
        .fold(0.0f64, |a, v| a.max(v.abs()))
        .max(f64::MIN_POSITIVE);
    let wmax = data
        .velocity
        .iter()
        .fold(0.0f64, |a, v| a.max(v.abs()))
        .max(f64::MIN_POSITIVE);
    let amax = central_difference(
        &zero_phase_lowpass(&data.velocity, 0.02 / data.ts, data.ts)?,
        data.ts,
    )
    .iter()
    .fold(0.0f64, |a, v| a.max(v.abs()))
    .max(f64::MIN_POSITIVE);
    let spec: Vec<(String, f64, f64)> = form
        .names()
        .iter()
        .map(|n| {
            let (lo, hi) = match *n {
                "inertia" => (1e-3 * umax / amax, 1e3 * umax / amax),
                "coulomb" | "coulomb_pos" | "coulomb_neg" | "static" | "static_pos"
                | "static_neg" => (0.0, umax),
                "stribeck_velocity" => (1e-3 * wmax, wmax),
                "exponent" => (0.5, 3.0),
                "viscous" | "viscous_pos" | "viscous_neg" => (0.0, 10.0 * umax / wmax),
                _ => (-umax, umax),
            };
            ((*n).to_owned(), lo, hi)
        })
        .collect();
    Bounds::new(&spec)
}

/// The surrogate polish (see [`Polish::Surrogate`]); returns the new point,
/// its exact cost, and the stages.
#[allow(clippy::too_many_arguments)]
fn surrogate_polish(
    problem: &SimulationError,
    x0: &[f64],
    cost0: f64,
    solver: &EvolutionStrategy,
    budget: Budget,
    rounds: usize,
    step: f64,
    threshold: f64,
) -> Result<(Vec<f64>, f64, Vec<Stage>, u64), IdentError> {
    let n = x0.len();
    let mut x = x0.to_vec();
    let mut cost = cost0;
    let mut stages = Vec::new();
    let mut full_equivalents = 0u64;
    for round in 0..rounds {
        let t = Instant::now();
        let s = SegmentSurrogate::new(problem, &x, threshold)?;
        full_equivalents += s.evaluations();
        let Some(cov) = crate::least_squares::spd_inverse(s.information(), n) else {
            break;
        };
        let dssr = 2.0 * cost * cost * problem.scored() as f64 * step;
        let es = EvolutionStrategy {
            covariance: Some(cov),
            sigma: (dssr / n as f64).sqrt(),
            seed: solver.seed.wrapping_add(round as u64),
            ..solver.clone()
        };
        let r = Executor::new(&s, es)
            .start(x.clone())
            .budget(budget)
            .run()?;
        let exact = problem.cost(&r.x);
        // A surrogate evaluation simulates the rough segments only.
        let frac = s.rough_segments() as f64 / problem.segments.len().max(1) as f64;
        let eq = (r.evaluations as f64 * frac).ceil() as u64 + 1;
        full_equivalents += eq;
        stages.push(Stage {
            solver: format!("es-surrogate({} rough segments)", s.rough_segments()),
            cost: exact,
            iterations: r.iterations,
            evaluations: r.evaluations,
            termination: r.termination,
            seconds: t.elapsed().as_secs_f64(),
        });
        // A round that finds nothing better is not the end: the next one
        // draws other candidates around the same centre.
        if exact < cost {
            x = r.x;
            cost = exact;
        }
    }
    Ok((x, cost, stages, full_equivalents))
}

fn record(stages: &mut Vec<Stage>, evaluations: &mut u64, r: &OptimResult, x: &mut Vec<f64>) {
    stages.push(Stage::from(r));
    *evaluations += r.evaluations;
    x.clone_from(&r.x);
}

/// Simulation-error fit of `form` to `data` (see the module docs): the
/// equation-error start, an optional global search, Levenberg–Marquardt on
/// the residual vector, the polish, and 95 % intervals.
///
/// `report.evaluations` counts full evaluations of the objective, a
/// surrogate evaluation as the fraction of the segments it simulates.
pub fn fit(
    data: &RigidBodyData,
    form: ModelForm,
    bounds: &Bounds,
    settings: &FitSettings,
) -> Result<RigidBodyFit, IdentError> {
    let t0 = Instant::now();
    form.check_identifiable()?;
    let base = RigidBodyParams::default();
    let problem = SimulationError::new(
        data,
        form,
        settings.objective,
        bounds.clone(),
        settings.substeps,
        base,
    )?;
    if matches!(
        form.friction,
        Friction::AsymmetricCoulomb | Friction::AsymmetricStribeck
    ) {
        data.check_directions(0.0, 10)?;
    }
    let mut stages: Vec<Stage> = Vec::new();
    let mut evaluations = 0u64;
    // 1. Equation-error start, clamped into the bounds.
    let lin = fit_linear(data, form, &settings.linear, Some(bounds))?;
    let start_params = lin.params;
    let mut x = start_params.to_vector(form);
    bounds.clamp(&mut x);
    stages.extend(lin.report.stages.iter().cloned());
    // 2. Global search.
    match &settings.global {
        GlobalSearch::None => {}
        GlobalSearch::DifferentialEvolution { solver, budget } => {
            let r = Executor::new(&problem, solver.clone())
                .start(x.clone())
                .budget(*budget)
                .run()?;
            record(&mut stages, &mut evaluations, &r, &mut x);
        }
        GlobalSearch::Genetic { solver, budget } => {
            let r = Executor::new(&problem, solver.clone())
                .start(x.clone())
                .budget(*budget)
                .run()?;
            record(&mut stages, &mut evaluations, &r, &mut x);
        }
    }
    // 3. Levenberg–Marquardt.
    let mut termination = Termination::ClosedForm;
    let mut cost = f64::NAN;
    if let Some(lm) = &settings.local {
        let r = Executor::new(&problem, lm.clone())
            .start(x.clone())
            .budget(settings.local_budget)
            .run()?;
        termination = r.termination;
        cost = r.cost;
        record(&mut stages, &mut evaluations, &r, &mut x);
    }
    if !cost.is_finite() {
        cost = problem.cost(&x);
        evaluations += 1;
    }
    // 4. Polish.
    match &settings.polish {
        Polish::None => {}
        Polish::NelderMead { solver, budget } => {
            let r = Executor::new(&problem, solver.clone())
                .start(x.clone())
                .budget(*budget)
                .run()?;
            termination = r.termination;
            cost = r.cost;
            record(&mut stages, &mut evaluations, &r, &mut x);
        }
        Polish::Surrogate {
            solver,
            budget,
            rounds,
            step,
            threshold,
        } => {
            let thr = match threshold {
                Some(t) => *t,
                None => 5.0 * crate::filter::noise_std(&data.velocity),
            };
            let (xp, cp, st, ev) = surrogate_polish(
                &problem,
                &x,
                cost,
                solver,
                *budget,
                *rounds,
                *step,
                thr.max(1e-12),
            )?;
            if let Some(last) = st.last() {
                termination = last.termination;
            }
            stages.extend(st);
            evaluations += ev;
            x = xp;
            cost = cp;
        }
    }
    // 5. Intervals.
    let rel = match &settings.local {
        Some(LevenbergMarquardt {
            jacobian:
                JacobianMethod::Forward { relative_step } | JacobianMethod::Central { relative_step },
            ..
        }) => *relative_step,
        None => 1e-2,
    };
    let mut ci = uncertainty::jacobian_intervals(
        &problem,
        &x,
        settings.confidence,
        rel,
        problem.clusters(),
    )?;
    let mut bias = None;
    if settings.confidence == CiMethod::BiasAware && ci.bread.iter().all(|v| v.is_finite()) {
        let sigma = crate::filter::noise_std(&data.velocity);
        let (b, ev) = bias::reset_noise_bias(&problem, &x, sigma, &ci.bread, rel);
        evaluations += ev;
        ci.widen_by_bias(&x, &b, bounds);
        bias = Some(b);
    }
    evaluations += ci.evaluations;
    let params = problem.params(&x);
    let names = form.names();
    let mut warnings = ci.warnings.clone();
    for (i, n) in names.iter().enumerate() {
        let (lo, hi) = (bounds.lower()[i], bounds.upper()[i]);
        let tol = 1e-9 * (hi - lo);
        if x[i] <= lo + tol || x[i] >= hi - tol {
            warnings.push(format!("`{n}` = {} is on its bound [{lo}, {hi}]", x[i]));
        }
    }
    let report = FitReport {
        model: "rigid-body".to_owned(),
        objective: settings.objective.label(),
        parameters: names
            .iter()
            .map(|s| (*s).to_owned())
            .zip(x.iter().copied())
            .collect(),
        ci95: names
            .iter()
            .map(|s| (*s).to_owned())
            .zip(ci.intervals.iter().copied())
            .collect(),
        ci_method: ci.method,
        rmse: cost,
        samples: problem.scored(),
        evaluations,
        seconds: t0.elapsed().as_secs_f64(),
        termination,
        stages,
        warnings,
    };
    Ok(RigidBodyFit {
        params,
        report,
        start: start_params,
        standard_errors: ci.standard_errors,
        bias,
    })
}

/// Cross-validation: the RMSE of fitted rigid-body parameters on held-out
/// records (same objective), one value per record.
pub fn cross_validate(
    params: &RigidBodyParams,
    form: ModelForm,
    objective: Objective,
    substeps: usize,
    held_out: &[RigidBodyData],
) -> Result<Vec<f64>, IdentError> {
    held_out
        .iter()
        .map(|d| {
            let bounds = default_bounds(d, form)?;
            let p = SimulationError::new(d, form, objective, bounds, substeps, *params)?;
            Ok(p.rmse_at(params))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A noise-free record of a known body driven by a multisine torque.
    fn synthetic(p: &RigidBodyParams, n: usize, ts: f64) -> RigidBodyData {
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

    fn truth() -> RigidBodyParams {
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

    #[test]
    fn parameter_vectors_round_trip_for_every_form() {
        let p = RigidBodyParams {
            inertia: 1.0,
            coulomb_pos: 2.0,
            coulomb_neg: 3.0,
            static_pos: 4.0,
            static_neg: 5.0,
            stribeck_velocity: 6.0,
            exponent: 7.0,
            viscous_pos: 8.0,
            viscous_neg: 9.0,
            offset: 10.0,
        };
        let form = ModelForm {
            friction: Friction::AsymmetricStribeck,
            offset: true,
        };
        let v = p.to_vector(form);
        assert!(
            v.iter()
                .zip(1..=10)
                .all(|(a, b)| a.to_bits() == f64::from(b).to_bits())
        );
        assert_eq!(
            RigidBodyParams::from_vector(form, &v, &RigidBodyParams::default()),
            p
        );
        let s = ModelForm::new(Friction::Stribeck);
        assert_eq!(
            s.names(),
            [
                "inertia",
                "coulomb",
                "static",
                "stribeck_velocity",
                "exponent",
                "viscous"
            ]
        );
        let q = RigidBodyParams::from_vector(
            s,
            &[1.0, 2.0, 4.0, 6.0, 7.0, 8.0],
            &RigidBodyParams::default(),
        );
        assert_eq!(
            (q.coulomb_neg, q.static_neg, q.viscous_neg),
            (2.0, 4.0, 8.0)
        );
        assert_eq!(q.friction(0.0).to_bits(), 0.0f64.to_bits());
        assert!(
            (q.friction(-1.0) - (-(2.0 + 2.0 * (-(1.0f64 / 6.0).powf(7.0)).exp()) - 8.0)).abs()
                < 1e-12
        );
    }

    #[test]
    fn coulomb_viscous_is_recovered_by_least_squares_from_noise_free_data() {
        let p = truth();
        let data = synthetic(&p, 4000, 1e-3);
        let r = fit_linear(
            &data,
            ModelForm::new(Friction::Coulomb),
            &LinearSettings::default(),
            None,
        )
        .unwrap();
        let est = r.params;
        assert!((est.inertia / p.inertia - 1.0).abs() < 0.01, "{est:?}");
        assert!(
            (est.coulomb_pos / p.coulomb_pos - 1.0).abs() < 0.01,
            "{est:?}"
        );
        assert!(
            (est.viscous_pos / p.viscous_pos - 1.0).abs() < 0.05,
            "{est:?}"
        );
        assert_eq!(r.report.termination, Termination::ClosedForm);
        assert_eq!(r.report.parameters.len(), 3);
    }

    #[test]
    fn asymmetric_coulomb_and_symmetric_offset_are_recovered() {
        let p = RigidBodyParams {
            coulomb_pos: 0.05,
            static_pos: 0.05,
            coulomb_neg: 0.03,
            static_neg: 0.03,
            viscous_neg: 0.03,
            ..truth()
        };
        let data = synthetic(&p, 6000, 1e-3);
        let r = fit_linear(
            &data,
            ModelForm::new(Friction::AsymmetricCoulomb),
            &LinearSettings::default(),
            None,
        )
        .unwrap();
        let e = r.params;
        assert!((e.coulomb_pos - 0.05).abs() < 1e-3, "{e:?}");
        assert!((e.coulomb_neg - 0.03).abs() < 1e-3, "{e:?}");
        assert!((e.viscous_neg - 0.03).abs() < 3e-3, "{e:?}");
        assert!((e.inertia / 0.05 - 1.0).abs() < 0.02, "{e:?}");
        // Offset with asymmetric levels: refused, with the reason.
        let both = ModelForm {
            friction: Friction::AsymmetricCoulomb,
            offset: true,
        };
        let err = fit_linear(&data, both, &LinearSettings::default(), None).unwrap_err();
        assert!(matches!(err, IdentError::Unidentifiable { .. }), "{err}");
        // Symmetric levels plus an offset: identifiable.
        let q = RigidBodyParams {
            offset: 0.004,
            ..truth()
        };
        let data = synthetic(&q, 6000, 1e-3);
        let form = ModelForm {
            friction: Friction::Coulomb,
            offset: true,
        };
        let r = fit_linear(&data, form, &LinearSettings::default(), None).unwrap();
        assert!((r.params.offset - 0.004).abs() < 3e-4, "{:?}", r.params);
        assert!((r.params.coulomb_pos - 0.04).abs() < 1e-3, "{:?}", r.params);
        assert_eq!(
            r.report.parameters.last().map(|p| p.0.as_str()),
            Some("offset")
        );
    }

    fn stribeck_bounds() -> Bounds {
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

    #[test]
    fn simulation_error_fit_recovers_a_stick_slip_stribeck_body() {
        // Noise-free with stick-slip: the truth is an exact zero of the
        // residuals, but a breakaway that moves by one substep makes the
        // objective piecewise smooth, so the fit ends in a "cell" next to
        // the truth: levels and inertia to 1 %, ws and δ to 5 %.
        let p = RigidBodyParams {
            static_pos: 0.06,
            static_neg: 0.06,
            stribeck_velocity: 0.01,
            exponent: 2.0,
            ..truth()
        };
        let data = synthetic(&p, 2000, 1e-3);
        let form = ModelForm::new(Friction::Stribeck);
        let bounds = stribeck_bounds();
        let objective = Objective::Segmented {
            length: 50,
            start_at_rest: true,
        };
        let problem = SimulationError::new(
            &data,
            form,
            objective,
            bounds.clone(),
            10,
            RigidBodyParams::default(),
        )
        .unwrap();
        let x = p.to_vector(form);
        assert!(
            problem.cost(&x) < 1e-9,
            "the truth is a zero of the residuals"
        );
        let mut settings = FitSettings {
            local_budget: Budget::iterations(12),
            confidence: CiMethod::SegmentSandwich,
            ..FitSettings::default()
        };
        if let Polish::Surrogate { budget, rounds, .. } = &mut settings.polish {
            *budget = Budget::evaluations(200);
            *rounds = 1;
        }
        let r = fit(&data, form, &bounds, &settings).unwrap();
        assert!(r.report.rmse < 1e-4, "{:?}", r.report);
        for (i, (name, v)) in r.report.parameters.iter().enumerate() {
            let tol = if name == "exponent" || name == "stribeck_velocity" {
                0.05
            } else {
                0.01
            };
            assert!(
                (v / x[i] - 1.0).abs() < tol,
                "{name}: {v} vs {} ({:?})",
                x[i],
                r.report
            );
        }
        assert_eq!(r.report.parameters.len(), 6);
        assert!(
            r.report
                .stages
                .iter()
                .any(|s| s.solver.starts_with("es-surrogate"))
        );
    }

    #[test]
    fn the_whole_fit_is_bitwise_identical_on_one_and_two_threads() {
        use rand::RngExt as _;
        let p = RigidBodyParams {
            static_pos: 0.06,
            static_neg: 0.06,
            stribeck_velocity: 0.01,
            ..truth()
        };
        let clean = synthetic(&p, 1000, 1e-3);
        let mut rng = ispkit_data::seed::rng(9);
        let w: Vec<f64> = clean
            .velocity()
            .iter()
            .map(|v| v + 2e-4 * rng.sample::<f64, _>(rand_distr::StandardNormal))
            .collect();
        let data = RigidBodyData::new(clean.torque().to_vec(), w, 1e-3).unwrap();
        let mut settings = FitSettings {
            local_budget: Budget::iterations(4),
            ..FitSettings::default()
        };
        if let Polish::Surrogate { budget, rounds, .. } = &mut settings.polish {
            *budget = Budget::evaluations(64);
            *rounds = 1;
        }
        let run = || {
            fit(
                &data,
                ModelForm::new(Friction::Stribeck),
                &stribeck_bounds(),
                &settings,
            )
            .unwrap()
        };
        let pool = |n: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .unwrap()
        };
        let a = pool(1).install(run);
        let b = pool(2).install(run);
        for (x, y) in a.report.parameters.iter().zip(&b.report.parameters) {
            assert_eq!(x.1.to_bits(), y.1.to_bits(), "{}", x.0);
        }
        for (x, y) in a.report.ci95.iter().zip(&b.report.ci95) {
            assert_eq!(
                (x.1[0].to_bits(), x.1[1].to_bits()),
                (y.1[0].to_bits(), y.1[1].to_bits()),
                "{}",
                x.0
            );
        }
        assert_eq!(a.report.rmse.to_bits(), b.report.rmse.to_bits());
        assert_eq!(a.report.evaluations, b.report.evaluations);
    }

    #[test]
    fn cross_validation_rmse_on_held_out_records() {
        // The paper verifies its model on four further records: the RMSE of
        // the fitted parameters on records they were not fitted to.
        let p = RigidBodyParams {
            static_pos: 0.06,
            static_neg: 0.06,
            stribeck_velocity: 0.01,
            ..truth()
        };
        let form = ModelForm::new(Friction::Stribeck);
        let objective = Objective::Segmented {
            length: 50,
            start_at_rest: true,
        };
        let held_out = [synthetic(&p, 1200, 1e-3), synthetic(&p, 900, 2e-3)];
        let exact = cross_validate(&p, form, objective, 10, &held_out).unwrap();
        assert_eq!(exact.len(), 2);
        assert!(exact.iter().all(|r| *r < 1e-9), "{exact:?}");
        let off = RigidBodyParams {
            coulomb_pos: 0.042,
            coulomb_neg: 0.042,
            ..p
        };
        let worse = cross_validate(&off, form, objective, 10, &held_out).unwrap();
        assert!(worse.iter().all(|r| *r > 1e-4), "{worse:?}");
    }

    #[test]
    fn simulation_error_fit_is_exact_without_stick() {
        // The axis never stops (u > Tc throughout): the objective is smooth,
        // and Levenberg-Marquardt with small central differences recovers
        // the truth of a Coulomb + viscous body to 1e-7.
        let p = truth();
        let n = 1500;
        let u: Vec<f64> = (0..n)
            .map(|k| 0.1 + 0.05 * (std::f64::consts::TAU * 2.0 * k as f64 * 1e-3).sin())
            .collect();
        let seg = [Segment {
            start: 0,
            periods: n - 1,
            w0: 0.0,
            score_start: true,
        }];
        let w = kernel::reference_residuals(&p.coefs(), &u, &vec![0.0; n], &seg, 1e-3, 10);
        let data = RigidBodyData::new(u, w, 1e-3).unwrap();
        let form = ModelForm::new(Friction::Coulomb);
        let bounds = Bounds::new(&[
            ("inertia", 0.01, 0.2),
            ("coulomb", 0.0, 0.2),
            ("viscous", 0.0, 0.1),
        ])
        .unwrap();
        let settings = FitSettings {
            local: Some(LevenbergMarquardt {
                jacobian: JacobianMethod::Central {
                    relative_step: 1e-6,
                },
                ..LevenbergMarquardt::default()
            }),
            polish: Polish::None,
            confidence: CiMethod::Jacobian,
            ..FitSettings::default()
        };
        let r = fit(&data, form, &bounds, &settings).unwrap();
        let x = p.to_vector(form);
        for (i, (name, v)) in r.report.parameters.iter().enumerate() {
            assert!((v / x[i] - 1.0).abs() < 1e-7, "{name}: {v} vs {}", x[i]);
        }
        assert!(
            r.report.termination.is_converged(),
            "{:?}",
            r.report.termination
        );
    }

    #[test]
    fn bad_records_are_refused_with_the_place() {
        let e = RigidBodyData::new(vec![0.0; 30], vec![0.0; 29], 1e-3).unwrap_err();
        assert!(matches!(e, IdentError::LengthMismatch { .. }), "{e}");
        let mut w = vec![0.1; 30];
        w[7] = f64::NAN;
        let e = RigidBodyData::new(vec![0.0; 30], w, 1e-3).unwrap_err();
        assert!(e.to_string().contains("sample 7"), "{e}");
        let e = RigidBodyData::new(vec![0.0; 5], vec![0.0; 5], 1e-3).unwrap_err();
        assert!(matches!(e, IdentError::TooFewSamples { .. }), "{e}");
        // One direction only: an asymmetric model is unidentifiable.
        let data = RigidBodyData::new(
            (0..200).map(|k| 0.1 + 1e-3 * k as f64).collect(),
            (0..200).map(|k| 0.5 + 1e-2 * k as f64).collect(),
            1e-3,
        )
        .unwrap();
        let e = fit_linear(
            &data,
            ModelForm::new(Friction::AsymmetricCoulomb),
            &LinearSettings::default(),
            None,
        )
        .unwrap_err();
        assert!(e.to_string().contains("negative direction"), "{e}");
        // Standing still: nothing to fit.
        let data = RigidBodyData::new(vec![0.01; 100], vec![0.0; 100], 1e-3).unwrap();
        let e = fit_linear(
            &data,
            ModelForm::new(Friction::Coulomb),
            &LinearSettings::default(),
            None,
        )
        .unwrap_err();
        assert!(matches!(e, IdentError::TooFewSamples { .. }), "{e}");
    }
}
