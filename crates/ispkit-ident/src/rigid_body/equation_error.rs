//! Step 1 of a fit: the equation error, closed form where the model is
//! linear in its parameters (see the module docs of [`super`]).

use std::time::Instant;

use ispkit_core::math::signum0;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::kernel;
use super::model::stated_deadband;
use super::{Friction, ModelForm, RigidBodyData, RigidBodyParams};
use crate::conditioning::zero_phase_lowpass;
use crate::error::IdentError;
use crate::fit_report::{FitReport, Stage};
use crate::least_squares::least_squares;
use crate::optimize::{Bounds, Termination};
use crate::uncertainty;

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
    /// noise level ([`crate::conditioning::noise_std`]).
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
pub(super) enum Column {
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
    pub(super) fn value(self, w: f64, ws: f64, delta: f64) -> f64 {
        match self {
            Column::Sign => signum0(w),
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
            Column::Drop => signum0(w) * phi(w, ws, delta),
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

    pub(super) fn of(form: ModelForm) -> Vec<Column> {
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
        let deadband = stated_deadband(s.deadband, || {
            3.0 * crate::conditioning::noise_std(&data.velocity)
        })?;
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
/// [`fit`](super::fit) for them.
pub fn fit_linear(
    data: &RigidBodyData,
    form: ModelForm,
    settings: &LinearSettings,
    bounds: Option<&Bounds>,
) -> Result<LinearFitResult, IdentError> {
    let t0 = Instant::now();
    form.check_identifiable()?;
    let asym = form.is_asymmetric();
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
    data.check_excitation()?;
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

#[cfg(test)]
mod tests;
