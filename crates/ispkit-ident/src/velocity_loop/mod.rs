//! The nonlinear model of the velocity-stabilized loop (Section II.A): a
//! first-order linear part plus the improved Stribeck friction of four
//! sub-movements, 24 parameters ([`VelocityLoopModel`]):
//!
//! ```text
//! w(k) = a w(k-1) + b [v(k-1) - Tf(w(k-1), theta(k-1)) / Ke]
//! Tf_i(w) = [Tc_i + (Ts_i - Tc_i) exp(-(|w|/ws_i)^delta_i)] sgn(w) + B_i w + bias_h
//! ```
//!
//! # Objectives, and when each is well posed
//!
//! - **One-step prediction** (the fit): `w(k)` predicted from the measured
//!   `w(k-1)`, `theta(k-1)`, `v(k-1)`. Well posed whenever the record crosses
//!   zero velocity in both half-planes: for fixed Stribeck velocities and
//!   exponents the model is *linear* in the other parameters, which are then
//!   solved exactly by least squares (variable projection); only the eight
//!   `ws_i`, `delta_i` are searched (a shared shape on a grid, then each
//!   sub-movement's own by a bounded simplex). Noise on `w(k-1)` biases it slightly (errors in variables).
//! - **Closed-loop replay** (the check, the paper's "model output against
//!   measured output"): the fitted model in closed loop with the known PI
//!   controller, driven by the recorded reference. Well posed because the loop
//!   is stable; reported as the model's RMSE. Open-loop replay of the voltage
//!   through a friction integrator, by contrast, is chaotic in the
//!   parameters (a relative change of 1e-12 can move the RMSE from 0.01 to
//!   1.5 deg/s on IDENT-1) and is not offered as an objective.
//!
//! # Identifiability
//!
//! A half-plane bias and the Coulomb levels of the two directions in that
//! half-plane enter only as `Tc_+ + bias` and `Tc_- - bias`: their split is
//! not identifiable from any record. ispkit attributes a half-plane's
//! direction asymmetry to its bias (a position-dependent torque, such as the
//! cable restraint, is direction independent) and fits one Coulomb level per
//! half-plane, shared by both directions; the two Coulomb parameters of a
//! half-plane then carry the same value and interval. Likewise the pole `a`
//! of the linear part and the viscous coefficients enter only as
//! `a - (b / Ke) B_i`: ispkit fixes `a = 1` (a torque-driven gimbal is an
//! integrator) and attributes every rate-proportional torque to viscous
//! friction. `Ke` is known (with it, only the ratios `Tf / Ke` are
//! identifiable) and is not one of the 24.

use ispkit_core::friction::{
    ImprovedStribeckParams, StribeckParams, SubMovement, VelocityLoopModel, VelocityLoopParams,
};
use ispkit_core::math::RAD_PER_DEG;
use serde::{Deserialize, Serialize};

use crate::error::IdentError;
use crate::least_squares::{LinearFit, least_squares};
use crate::optimize::{Bounds, Budget, Executor, NelderMead, Problem};

mod simulation;
pub use simulation::{
    FixedCoordinates, InputDelay, KnownLoop, SimulationFit, SimulationObjective,
    SimulationSettings, closed_loop_response, closed_loop_rmse, fit_simulation,
    fit_simulation_observed,
};

/// A record of the velocity loop: voltage, rate and angle, one sample per period.
#[derive(Debug, Clone, PartialEq)]
pub struct VelocityLoopData {
    /// Applied voltage during period `k`, V.
    pub v: Vec<f64>,
    /// Rate at the start of period `k`, deg/s.
    pub w: Vec<f64>,
    /// Gimbal angle at the start of period `k`, deg.
    pub theta: Vec<f64>,
    /// The known gain `Ke`, N m/V.
    pub ke: f64,
    /// Sample period, s.
    pub ts: f64,
}

/// Settings of the fit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct VelocityLoopSettings {
    /// Seed of the global search.
    pub seed: u64,
    /// Objective evaluations of the global search.
    pub evaluations: u64,
    /// Bounds of the Stribeck velocities, rad/s.
    pub stribeck_velocity: [f64; 2],
    /// Bounds of the exponents.
    pub exponent: [f64; 2],
    /// Samples with `|w(k-1)|` below this are left out of the one-step fit,
    /// deg/s: where the speed is within the noise the measured direction of
    /// motion is a coin toss and misassigns the friction's sign. Set it to a
    /// few noise standard deviations (0: use every sample).
    pub min_speed: f64,
    /// Zero-phase low-pass applied to both sides of the one-step equation
    /// (every regressor column and the rate difference), Hz: at 1 kHz a step
    /// of the rate is far smaller than the gyro noise, so the one-step
    /// differences are noise dominated unless smoothed. Filtering every term
    /// of the equation with the same linear filter keeps it exact in the
    /// linear coefficients (unlike smoothing the rate before the nonlinear
    /// friction terms are formed).
    pub prefilter_hz: Option<f64>,
}

impl Default for VelocityLoopSettings {
    fn default() -> Self {
        VelocityLoopSettings {
            seed: 1,
            evaluations: 1500,
            stribeck_velocity: [1e-3, 0.2],
            exponent: [0.5, 3.0],
            min_speed: 0.0,
            prefilter_hz: None,
        }
    }
}

/// The fitted model with its uncertainty.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VelocityLoopFit {
    /// The 24 parameters, by [`VelocityLoopModel::PARAMETER_NAMES`].
    pub parameters: Vec<(String, f64)>,
    /// 95 % intervals, same order: linear parameters from the least-squares
    /// covariance at the optimum (`sigma^2 (X'X)^-1`, delta method for the
    /// products with `b`), Stribeck velocities and exponents from the
    /// Jacobian of the one-step residuals (`sigma^2 (J'J)^-1`).
    pub ci95: Vec<[f64; 2]>,
    /// One-step prediction RMSE, deg/s.
    pub one_step_rmse: f64,
    /// Objective evaluations.
    pub evaluations: u64,
    /// Parameters moved onto their physical range (a negative viscous
    /// coefficient, say), with the fitted value.
    pub clamped: Vec<String>,
    /// The model, ready to use.
    #[serde(skip)]
    pub model: Option<VelocityLoopModel>,
}

/// Sub-movement order of the columns: as [`SubMovement::ALL`].
const SUBS: [SubMovement; 4] = [
    SubMovement::PosLeft,
    SubMovement::PosRight,
    SubMovement::NegLeft,
    SubMovement::NegRight,
];

fn sub_of(w: f64, theta: f64) -> usize {
    let s = SubMovement::of(w, theta);
    SUBS.iter().position(|x| *x == s).unwrap_or(0)
}

struct Prepared<'a> {
    data: &'a VelocityLoopData,
    /// Zero-phase filter applied to every column (and the target) of the
    /// equation, which keeps it exact for the linear coefficients.
    filter: Option<crate::conditioning::Butterworth2>,
    /// The samples `k - 1` used as regressors.
    rows: Vec<usize>,
    target: Vec<f64>,
    bounds: Bounds,
}

impl Prepared<'_> {
    /// The design for Stribeck velocities and exponents `x = [ws_0..3, d_0..3]`.
    #[allow(clippy::needless_range_loop)] // one row of several columns at a time
    fn design(&self, x: &[f64]) -> Vec<Vec<f64>> {
        let d = self.data;
        let n = d.w.len().saturating_sub(1);
        let mut cols = vec![vec![0.0; n]; 13];
        for k in 0..n {
            let (w, th, v) = (d.w[k], d.theta[k], d.v[k]);
            let i = sub_of(w, th);
            let right = usize::from(th > 0.0);
            let wr = w * RAD_PER_DEG;
            let s = ispkit_core::math::signum0(w);
            let ws = x.get(i).copied().unwrap_or(1.0);
            let delta = x.get(4 + i).copied().unwrap_or(2.0);
            let e = (-(wr.abs() / ws).powf(delta)).exp();
            cols[0][k] = v;
            cols[1 + right][k] = s; // Coulomb per half-plane
            cols[3 + right][k] = 1.0; // bias per half-plane
            cols[5 + i][k] = s * e; // Ts_i - Tc
            cols[9 + i][k] = wr; // viscous B_i
        }
        cols.into_iter()
            .map(|c| {
                let c = match &self.filter {
                    Some(f) => f.filtfilt(&c, 200),
                    None => c,
                };
                self.rows
                    .iter()
                    .map(|&k| c.get(k).copied().unwrap_or(0.0))
                    .collect()
            })
            .collect()
    }

    fn solve(&self, x: &[f64]) -> Option<LinearFit> {
        least_squares(&self.design(x), &self.target, &[]).ok()
    }
}

impl Problem for Prepared<'_> {
    fn bounds(&self) -> &Bounds {
        &self.bounds
    }

    fn cost(&self, x: &[f64]) -> f64 {
        match self.solve(x) {
            // Only physical friction: non-negative levels and viscous terms
            // (collinear columns otherwise trade huge opposite coefficients).
            // A penalty in the cost's own unit: the rate change per period that
            // the negative part of each level would cause.
            Some(f) => {
                let p = assemble(x, &f.coefficients, self.data.ke);
                if p[1].is_nan() || p[1] <= 0.0 {
                    return f64::INFINITY;
                }
                let per_torque = p[1] / self.data.ke;
                let penalty: f64 = VelocityLoopModel::PARAMETER_NAMES
                    .iter()
                    .zip(p)
                    .filter(|(n, _)| {
                        n.ends_with(".coulomb") || n.ends_with(".static") || n.ends_with(".viscous")
                    })
                    .map(|(_, v)| (-v).max(0.0) * per_torque)
                    .sum();
                f.rmse() + penalty
            }
            None => f64::INFINITY,
        }
    }
}

/// Two coordinates of a [`Prepared`] problem, the others held.
struct Block<'a, 'b> {
    inner: &'a Prepared<'b>,
    x: Vec<f64>,
    index: [usize; 2],
    bounds: Bounds,
}

impl Problem for Block<'_, '_> {
    fn bounds(&self) -> &Bounds {
        &self.bounds
    }

    fn cost(&self, y: &[f64]) -> f64 {
        let mut x = self.x.clone();
        for (k, i) in self.index.iter().enumerate() {
            if let (Some(xi), Some(yk)) = (x.get_mut(*i), y.get(k)) {
                *xi = *yk;
            }
        }
        self.inner.cost(&x)
    }
}

/// The 24 parameters from the nonlinear `x` and the linear coefficients `c`.
fn assemble(x: &[f64], c: &[f64], ke: f64) -> [f64; 24] {
    let get = |v: &[f64], i: usize| v.get(i).copied().unwrap_or(f64::NAN);
    let (a, b) = (1.0, get(c, 0));
    // Coefficients are -(b / Ke) times the torque parameters.
    let k = -ke / b;
    let tc = [get(c, 1) * k, get(c, 2) * k];
    let bias = [get(c, 3) * k, get(c, 4) * k];
    let mut p = [0.0; 24];
    p[0] = a;
    p[1] = b;
    for (i, sub) in SUBS.iter().enumerate() {
        let h = usize::from(sub.half_plane() == ispkit_core::friction::HalfPlane::Right);
        let base = 2 + 5 * i;
        p[base] = tc[h];
        p[base + 1] = tc[h] + get(c, 5 + i) * k;
        p[base + 2] = get(x, i);
        p[base + 3] = get(x, 4 + i);
        p[base + 4] = get(c, 9 + i) * k;
    }
    p[22] = bias[0];
    p[23] = bias[1];
    p
}

/// Checks a record: equal lengths, finite samples, a positive `Ke`, and
/// that it can identify the model ([`MIN_RECORD`] samples, `w` varying).
pub(crate) fn check_data(data: &VelocityLoopData) -> Result<(), IdentError> {
    let n = data.w.len();
    if data.v.len() != n || data.theta.len() != n {
        return Err(IdentError::LengthMismatch {
            first: "w".into(),
            first_len: n,
            second: if data.v.len() != n {
                "v".into()
            } else {
                "theta".into()
            },
            second_len: if data.v.len() != n {
                data.v.len()
            } else {
                data.theta.len()
            },
        });
    }
    crate::error::check_finite("v", &data.v)?;
    crate::error::check_finite("w", &data.w)?;
    crate::error::check_finite("theta", &data.theta)?;
    if !(data.ke.is_finite() && data.ke > 0.0) {
        return Err(IdentError::setting(
            "ke",
            data.ke,
            "must be a positive finite N m/V",
        ));
    }
    // What the record must hold to identify the model: two samples per
    // parameter at least, a rate that varies (and, checked by each fit
    // after what it needs of the rate, [`check_input`]).
    crate::excitation::check_length("velocity-loop record", n, MIN_RECORD)?;
    crate::excitation::check_varies("w", crate::excitation::Role::Output, &data.w)
}

/// Checks that the record's voltage varies (it excites the model).
pub(crate) fn check_input(data: &VelocityLoopData) -> Result<(), IdentError> {
    crate::excitation::check_varies("v", crate::excitation::Role::Input, &data.v)
}

/// Fewest samples of a velocity-loop record: two per parameter.
pub const MIN_RECORD: usize = 2 * 24;

/// Fits the 24-parameter model to a record by one-step prediction error.
pub fn fit(
    data: &VelocityLoopData,
    settings: &VelocityLoopSettings,
) -> Result<VelocityLoopFit, IdentError> {
    check_data(data)?;
    let n = data.w.len();
    let filter = match settings.prefilter_hz {
        Some(fc) => Some(crate::conditioning::Butterworth2::new(fc, data.ts)?),
        None => None,
    };
    let mut counts = [0usize; 4];
    let rows: Vec<usize> = (0..n.saturating_sub(1))
        .filter(|&k| data.w[k].abs() >= settings.min_speed)
        .collect();
    for &k in &rows {
        counts[sub_of(data.w[k], data.theta[k])] += 1;
    }
    for (i, c) in counts.iter().enumerate() {
        if *c < 50 {
            return Err(IdentError::TooFewSamples {
                what: format!("samples in the sub-movement {}", SUBS[i].name()),
                found: *c,
                needed: 50,
            });
        }
    }
    check_input(data)?;
    let names: Vec<(String, f64, f64)> = (0..4)
        .map(|i| {
            (
                format!("{}.stribeck_velocity", SUBS[i].name()),
                settings.stribeck_velocity[0],
                settings.stribeck_velocity[1],
            )
        })
        .chain((0..4).map(|i| {
            (
                format!("{}.exponent", SUBS[i].name()),
                settings.exponent[0],
                settings.exponent[1],
            )
        }))
        .collect();
    let bounds = Bounds::new(&names)?;
    let dw: Vec<f64> = data.w.windows(2).map(|p| p[1] - p[0]).collect();
    let dw = match &filter {
        Some(f) => f.filtfilt(&dw, 200),
        None => dw,
    };
    let target = rows
        .iter()
        .map(|&k| dw.get(k).copied().unwrap_or(0.0))
        .collect();
    let prepared = Prepared {
        data,
        filter,
        rows,
        target,
        bounds,
    };
    // A shared (ws, delta) on a grid first: with every sub-movement on the same
    // sane curve shape the friction columns stay well conditioned (a free
    // global search wanders to shapes whose exponential column is nearly
    // constant and trades huge opposite coefficients to fit the noise).
    let [ws_lo, ws_hi] = settings.stribeck_velocity;
    // A Stribeck velocity beyond the speeds the record reaches is not identifiable.
    let fastest = data.w.iter().fold(0.0f64, |m, w| m.max(w.abs())) * RAD_PER_DEG;
    let ws_hi = ws_hi.min(0.5 * fastest).max(ws_lo * 1.01);
    let (mut best_x, mut best_cost) = (
        vec![ws_lo, ws_lo, ws_lo, ws_lo, 2.0, 2.0, 2.0, 2.0],
        f64::INFINITY,
    );
    let mut evaluations = 0u64;
    let steps = 14;
    for a in 0..steps {
        let ws = (ws_lo.ln() + (ws_hi.ln() - ws_lo.ln()) * a as f64 / (steps - 1) as f64).exp();
        for d in [1.0, 1.5, 2.0, 2.5] {
            if d < settings.exponent[0] || d > settings.exponent[1] {
                continue;
            }
            let x = vec![ws, ws, ws, ws, d, d, d, d];
            let c = prepared.cost(&x);
            evaluations += 1;
            if c < best_cost {
                best_cost = c;
                best_x = x;
            }
        }
    }
    // Then each sub-movement's own shape, near the shared one: block
    // coordinate descent, a bounded 2-D simplex per block.
    let mut x = best_x;
    let budget = (settings.evaluations / 12).max(40);
    for _sweep in 0..3 {
        for i in 0..4 {
            let (ws0, d0) = (x[i], x[4 + i]);
            let block = Block {
                inner: &prepared,
                x: x.clone(),
                index: [i, 4 + i],
                bounds: Bounds::new(&[
                    (
                        "stribeck_velocity",
                        (ws0 / 2.0).max(ws_lo),
                        (ws0 * 2.0).min(ws_hi),
                    ),
                    (
                        "exponent",
                        (d0 - 0.7).max(settings.exponent[0]),
                        (d0 + 0.7).min(settings.exponent[1]),
                    ),
                ])?,
            };
            let r = Executor::new(&block, NelderMead::default())
                .start(vec![ws0, d0])
                .budget(Budget::evaluations(budget))
                .run()?;
            evaluations += r.evaluations;
            if r.cost <= prepared.cost(&x) {
                x[i] = r.x[0];
                x[4 + i] = r.x[1];
            }
        }
    }
    let best = &crate::optimize::OptimResult {
        solver: "grid + block Nelder-Mead".into(),
        cost: prepared.cost(&x),
        x,
        iterations: 0,
        evaluations,
        termination: crate::optimize::Termination::CostTolerance,
        seconds: 0.0,
    };
    let lin = prepared.solve(&best.x).ok_or_else(|| {
        IdentError::unidentifiable("the friction columns are dependent at the optimum")
    })?;
    let mut p = assemble(&best.x, &lin.coefficients, data.ke);
    let mut clamped = Vec::new();
    for (i, name) in VelocityLoopModel::PARAMETER_NAMES.iter().enumerate() {
        let physical =
            name.ends_with(".coulomb") || name.ends_with(".static") || name.ends_with(".viscous");
        if physical && p[i] < 0.0 {
            clamped.push(format!("{name} = {:.4e} set to 0", p[i]));
            p[i] = 0.0;
        }
    }
    // Intervals: linear coefficients by the delta method (torques = -Ke c / b),
    // nonlinear ones by a finite-difference Jacobian of the residuals.
    let se = |i: usize| 1.96 * lin.standard_error(i);
    let b = p[1];
    let scale = (data.ke / b).abs();
    let mut ci = vec![[f64::NAN; 2]; 24];
    ci[0] = [1.0, 1.0]; // fixed: see the module docs
    ci[1] = [p[1] - se(0), p[1] + se(0)];
    let nl = nonlinear_se(&prepared, &best.x, lin.sigma2);
    for (i, sub) in SUBS.iter().enumerate() {
        let h = usize::from(sub.half_plane() == ispkit_core::friction::HalfPlane::Right);
        let base = 2 + 5 * i;
        let tc_se = se(1 + h) * scale;
        ci[base] = [p[base] - tc_se, p[base] + tc_se];
        let ts_se = (se(1 + h).powi(2) + se(5 + i).powi(2)).sqrt() * scale;
        ci[base + 1] = [p[base + 1] - ts_se, p[base + 1] + ts_se];
        ci[base + 2] = [p[base + 2] - nl[i], p[base + 2] + nl[i]];
        ci[base + 3] = [p[base + 3] - nl[4 + i], p[base + 3] + nl[4 + i]];
        let v_se = se(9 + i) * scale;
        ci[base + 4] = [p[base + 4] - v_se, p[base + 4] + v_se];
    }
    for h in 0..2 {
        let s = se(3 + h) * scale;
        ci[22 + h] = [p[22 + h] - s, p[22 + h] + s];
    }
    let model = Some(VelocityLoopModel::from_array(&p, data.ke)?);
    Ok(VelocityLoopFit {
        parameters: VelocityLoopModel::PARAMETER_NAMES
            .iter()
            .zip(p)
            .map(|(n, v)| ((*n).to_owned(), v))
            .collect(),
        ci95: ci,
        one_step_rmse: lin.rmse(),
        evaluations,
        clamped,
        model,
    })
}

/// 1.96 standard errors of the nonlinear parameters from the Jacobian of the
/// variable-projection residuals (`sigma^2 (J'J)^-1`).
fn nonlinear_se(p: &Prepared<'_>, x: &[f64], sigma2: f64) -> Vec<f64> {
    let m = p.target.len();
    let residuals = |x: &[f64]| -> Option<Vec<f64>> {
        let cols = p.design(x);
        let fit = least_squares(&cols, &p.target, &[]).ok()?;
        Some(
            (0..m)
                .map(|r| {
                    p.target[r]
                        - cols
                            .iter()
                            .zip(&fit.coefficients)
                            .map(|(c, k)| c[r] * k)
                            .sum::<f64>()
                })
                .collect(),
        )
    };
    let Some(r0) = residuals(x) else {
        return vec![f64::INFINITY; x.len()];
    };
    let mut jac = Vec::with_capacity(x.len());
    for j in 0..x.len() {
        let h = 1e-6 * x[j].abs().max(1e-6);
        let mut xp = x.to_vec();
        xp[j] += h;
        match residuals(&xp) {
            Some(r) => jac.push(
                r.iter()
                    .zip(&r0)
                    .map(|(a, b)| (a - b) / h)
                    .collect::<Vec<f64>>(),
            ),
            None => return vec![f64::INFINITY; x.len()],
        }
    }
    let n = x.len();
    let mut jtj = vec![0.0; n * n];
    for a in 0..n {
        for b in 0..n {
            jtj[a * n + b] = jac[a].iter().zip(&jac[b]).map(|(u, v)| u * v).sum();
        }
    }
    match crate::least_squares::spd_inverse(&jtj, n) {
        Some(inv) => (0..n)
            .map(|i| 1.96 * (sigma2 * inv[i * n + i]).max(0.0).sqrt())
            .collect(),
        None => vec![f64::INFINITY; n],
    }
}

/// The fitted friction as a compensator model.
pub fn friction_params(model: &VelocityLoopModel) -> ImprovedStribeckParams {
    model.friction().params()
}

/// A model from parameters, for tests and demonstrations.
pub fn model_from(
    a: f64,
    b: f64,
    ke: f64,
    friction: ImprovedStribeckParams,
) -> Result<VelocityLoopModel, IdentError> {
    Ok(VelocityLoopParams { a, b, ke, friction }.try_build()?)
}

/// A CB-1-like curve, for tests.
pub fn curve(
    coulomb: f64,
    static_friction: f64,
    ws: f64,
    exponent: f64,
    viscous: f64,
) -> StribeckParams {
    StribeckParams {
        coulomb,
        static_friction,
        stribeck_velocity: ws,
        exponent,
        viscous,
    }
}

#[cfg(test)]
mod tests;
