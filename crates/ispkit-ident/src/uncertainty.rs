//! Uncertainty of a fit: 95 % confidence intervals for every parameter, and
//! the RMSE on held-out records (the paper's verification on "another four
//! sets of data", Section II.A).
//!
//! # Which intervals, and why
//!
//! Simulation-error fits use the linearization at the optimum (the Jacobian
//! `J` of the residual vector, by finite differences with the same step as
//! the fit). The textbook covariance `σ² (JᵀJ)⁻¹`, `σ² = SSR/(n - p)`
//! ([`CiMethod::Jacobian`]) assumes independent residuals. The residuals of
//! a segmented simulation error are not: every segment starts from one noisy
//! measured rate, and that error is carried by all samples of the segment.
//! Treating the segments as the independent units gives the cluster-robust
//! ("sandwich") covariance `A⁻¹ (Σ_s g_s g_sᵀ) A⁻¹`, `A = JᵀJ`,
//! `g_s = Σ_{k in s} J_kᵀ r_k`, with the usual small-sample factor
//! ([`CiMethod::SegmentSandwich`], the default). It is the linearized form of
//! a bootstrap over segments, at the cost of one Jacobian instead of
//! hundreds of refits. Its coverage on simulated replicates of IDENT-1 is
//! reported in the crate docs.
//!
//! Equation-error (least-squares) fits use the Newey–West covariance
//! ([`hac_covariance`]), because the low-pass filter correlates neighbouring
//! residuals.

use serde::{Deserialize, Serialize};

use crate::error::IdentError;
use crate::least_squares::spd_inverse;
use crate::optimize::{JacobianMethod, LeastSquaresProblem, jacobian};

/// The two-sided 95 % quantile of the standard normal.
pub const Z95: f64 = 1.959_963_984_540_054;

/// Two-sided 95 % quantile of Student's t with `dof` degrees of freedom
/// (Cornish–Fisher expansion about the normal; within 0.2 % of the exact
/// value for `dof >= 5`, exact in the limit).
pub fn t95(dof: f64) -> f64 {
    if dof.is_nan() || dof <= 0.0 {
        return f64::INFINITY;
    }
    let z = Z95;
    let (z3, z5, z7) = (z.powi(3), z.powi(5), z.powi(7));
    z + (z3 + z) / (4.0 * dof)
        + (5.0 * z5 + 16.0 * z3 + 3.0 * z) / (96.0 * dof * dof)
        + (3.0 * z7 + 19.0 * z5 + 17.0 * z3 - 15.0 * z) / (384.0 * dof.powi(3))
}

/// How the 95 % intervals of a simulation-error fit are computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum CiMethod {
    /// `x ± t(n-p) sqrt(diag(σ² (JᵀJ)⁻¹))`, `σ² = SSR/(n - p)`.
    Jacobian,
    /// `x ± t(G-1) sqrt(diag(A⁻¹ B A⁻¹))`, clustered by segment (`G` segments).
    SegmentSandwich,
    /// The segment sandwich, shifted by the estimate's first-order bias
    /// from the noise of the segment starts and widened by it:
    /// `x - bias ± t sqrt(se² + bias²)` (always contains `x`). See
    /// [`crate::rigid_body`] for the bias.
    #[default]
    BiasAware,
}

/// Intervals at an optimum.
#[derive(Debug, Clone, PartialEq)]
pub struct Intervals {
    /// `[low, high]` per parameter, clipped to the bounds.
    pub intervals: Vec<[f64; 2]>,
    /// Standard errors (before clipping).
    pub standard_errors: Vec<f64>,
    /// Covariance, row-major `p × p`.
    pub covariance: Vec<f64>,
    /// `(JᵀJ)⁻¹`, row-major (NaN if singular).
    pub information_inverse: Vec<f64>,
    /// The quantile the half-widths use.
    pub quantile: f64,
    /// Description for the report.
    pub method: String,
    /// Residual evaluations spent on the Jacobian.
    pub evaluations: u64,
    /// Warnings (singular information, clipped or uninformative intervals).
    pub warnings: Vec<String>,
}

impl Intervals {
    /// Recomputes the intervals as `x - bias ± q sqrt(se² + bias²)`: centred
    /// on the bias-corrected estimate, and widened by the bias as by an error
    /// of its size (the first-order bias is an estimate too; on IDENT-1's
    /// replicates it is about half the estimator's actual bias), clipped to
    /// `bounds`. The interval always contains `x` (`q > 1`).
    pub fn widen_by_bias(&mut self, x: &[f64], bias: &[f64], bounds: &crate::optimize::Bounds) {
        for (i, iv) in self.intervals.iter_mut().enumerate() {
            let h = self.quantile * (self.standard_errors[i].powi(2) + bias[i].powi(2)).sqrt();
            let c = x[i] - bias[i];
            *iv = [
                (c - h).max(bounds.lower()[i]),
                (c + h).min(bounds.upper()[i]),
            ];
        }
        for (i, name) in bounds.names().iter().enumerate() {
            if bias[i].abs() > self.standard_errors[i] {
                self.warnings.push(format!(
                    "`{name}`: the estimated bias from the noise of the segment starts ({:+.3e}) exceeds the standard error ({:.3e}); the interval is widened by it",
                    bias[i], self.standard_errors[i]
                ));
            }
        }
        self.method.push_str(
            ", shifted and widened by the reset-noise bias: x - bias +/- t sqrt(se^2 + bias^2)",
        );
    }
}

/// The 95 % intervals of a least-squares problem at `x` by
/// [`CiMethod::Jacobian`] or [`CiMethod::SegmentSandwich`]
/// ([`CiMethod::BiasAware`] starts from the sandwich; the caller widens).
///
/// `clusters[i]` is the cluster (segment) of residual `i`, `usize::MAX` for
/// a residual that is not scored (always 0). The Jacobian uses forward
/// differences with `relative_step`. If `JᵀJ` is singular, every interval is
/// the parameter's whole bound and a warning says so.
pub fn jacobian_intervals<P: LeastSquaresProblem + ?Sized>(
    problem: &P,
    x: &[f64],
    method: CiMethod,
    relative_step: f64,
    clusters: &[usize],
) -> Result<Intervals, IdentError> {
    let b = problem.bounds();
    let p = x.len();
    let mut r = vec![0.0; problem.residual_count()];
    problem.residuals(x, &mut r);
    if r.iter().any(|v| !v.is_finite()) {
        return Err(IdentError::NonFiniteCost {
            at: "optimum (confidence intervals)".to_owned(),
        });
    }
    let jac = jacobian(problem, x, &r, JacobianMethod::Forward { relative_step });
    let evaluations = 1 + p as u64;
    let (a, _) = crate::optimize::lm_normal_equations(&jac, &r);
    let n = clusters
        .iter()
        .filter(|c| **c != usize::MAX)
        .count()
        .max(p + 1);
    let ssr: f64 = r.iter().map(|v| v * v).sum();
    let mut warnings = Vec::new();
    let Some(ainv) = spd_inverse(&a, p) else {
        warnings.push("the Jacobian's columns are (nearly) dependent: the intervals are the parameters' bounds".to_owned());
        return Ok(Intervals {
            intervals: (0..p).map(|i| [b.lower()[i], b.upper()[i]]).collect(),
            standard_errors: vec![f64::INFINITY; p],
            covariance: vec![f64::NAN; p * p],
            information_inverse: vec![f64::NAN; p * p],
            quantile: f64::INFINITY,
            method: "none (singular information matrix)".to_owned(),
            evaluations,
            warnings,
        });
    };
    let mut groups: Vec<usize> = clusters
        .iter()
        .copied()
        .filter(|c| *c != usize::MAX)
        .collect();
    groups.sort_unstable();
    groups.dedup();
    let plain = |ainv: &[f64]| -> Vec<f64> {
        let s2 = ssr / (n - p) as f64;
        ainv.iter().map(|v| v * s2).collect()
    };
    let (cov, q, label) = match method {
        CiMethod::Jacobian => (
            plain(&ainv),
            t95((n - p) as f64),
            format!(
                "jacobian: sigma^2 (J^T J)^-1, sigma^2 = SSR/(n-p), n = {n}, t({})",
                n - p
            ),
        ),
        CiMethod::SegmentSandwich | CiMethod::BiasAware => {
            let g = groups.len();
            if g < 2 || g <= p {
                warnings.push(format!("{g} segments are too few for the sandwich; the plain Jacobian covariance is used"));
                (
                    plain(&ainv),
                    t95((n - p) as f64),
                    "jacobian (fallback)".to_owned(),
                )
            } else {
                // Scores per cluster, in cluster-id order (deterministic).
                let max_id = groups.last().copied().unwrap_or(0);
                let mut scores = vec![vec![0.0; p]; max_id + 1];
                for (i, c) in clusters.iter().enumerate() {
                    if *c == usize::MAX {
                        continue;
                    }
                    for (j, col) in jac.iter().enumerate() {
                        scores[*c][j] += col[i] * r[i];
                    }
                }
                let mut meat = vec![0.0; p * p];
                for s in &scores {
                    for i in 0..p {
                        for j in 0..p {
                            meat[i * p + j] += s[i] * s[j];
                        }
                    }
                }
                let gf = g as f64;
                let factor = gf / (gf - 1.0) * (n as f64 - 1.0) / (n - p) as f64;
                (
                    sandwich(&ainv, &meat, p, factor),
                    t95(gf - 1.0),
                    format!(
                        "segment sandwich: A^-1 (sum_s g_s g_s^T) A^-1 over {g} segments, CR1 factor, t({})",
                        g - 1
                    ),
                )
            }
        }
    };
    let names = b.names();
    let mut intervals = Vec::with_capacity(p);
    let mut se = Vec::with_capacity(p);
    for i in 0..p {
        let s = cov[i * p + i].max(0.0).sqrt();
        se.push(s);
        let (lo, hi) = (x[i] - q * s, x[i] + q * s);
        let (blo, bhi) = (b.lower()[i], b.upper()[i]);
        if lo < blo || hi > bhi {
            warnings.push(format!(
                "the 95 % interval of `{}` [{lo:.6e}, {hi:.6e}] is clipped to its bounds",
                names[i]
            ));
        }
        if s > 0.25 * x[i].abs() {
            warnings.push(format!(
                "`{}` is weakly identified by this record: standard error {s:.3e} is {:.0} % of its value",
                names[i],
                100.0 * s / x[i].abs().max(f64::MIN_POSITIVE)
            ));
        }
        intervals.push([lo.max(blo), hi.min(bhi)]);
    }
    Ok(Intervals {
        intervals,
        standard_errors: se,
        covariance: cov,
        information_inverse: ainv,
        quantile: q,
        method: label,
        evaluations,
        warnings,
    })
}

/// Newey–West (HAC) covariance of linear least-squares coefficients `c` of
/// `min ||X c - y||` (`X` as columns), with Bartlett weights over `lags`:
/// `(XᵀX)⁻¹ S (XᵀX)⁻¹`, `S = Γ0 + Σ_l (1 - l/(L+1)) (Γl + Γlᵀ)`,
/// `Γl = Σ_t (x_t e_t)(x_{t-l} e_{t-l})ᵀ`. Row-major `p × p`; NaN if `XᵀX`
/// is singular.
pub fn hac_covariance(cols: &[Vec<f64>], y: &[f64], c: &[f64], lags: usize) -> Vec<f64> {
    let p = cols.len();
    let m = y.len();
    let e: Vec<f64> = (0..m)
        .map(|t| cols.iter().zip(c).map(|(col, ci)| col[t] * ci).sum::<f64>() - y[t])
        .collect();
    let Some(inv) = spd_inverse(&gram(cols), p) else {
        return vec![f64::NAN; p * p];
    };
    let u: Vec<Vec<f64>> = (0..m)
        .map(|t| (0..p).map(|i| cols[i][t] * e[t]).collect())
        .collect();
    let mut s = vec![0.0; p * p];
    for l in 0..=lags.min(m.saturating_sub(1)) {
        let w = if l == 0 {
            1.0
        } else {
            1.0 - l as f64 / (lags as f64 + 1.0)
        };
        for t in l..m {
            for i in 0..p {
                for j in 0..p {
                    let g = u[t][i] * u[t - l][j];
                    s[i * p + j] += w * g;
                    if l > 0 {
                        s[j * p + i] += w * g;
                    }
                }
            }
        }
    }
    sandwich(&inv, &s, p, 1.0)
}

/// Cluster-robust covariance of linear least-squares coefficients `c` of
/// `min ||X c - y||` (`X` as columns): `(XᵀX)⁻¹ (Σ_g u_g u_gᵀ) (XᵀX)⁻¹`,
/// `u_g = Σ_{t in g} x_t e_t`, times the small-sample factor
/// `G/(G-1) (n-1)/(n-p)` (CR1). `cluster[t]` is row `t`'s cluster.
pub fn cluster_covariance(cols: &[Vec<f64>], y: &[f64], c: &[f64], cluster: &[usize]) -> Vec<f64> {
    let p = cols.len();
    let m = y.len();
    let Some(inv) = spd_inverse(&gram(cols), p) else {
        return vec![f64::NAN; p * p];
    };
    let groups = cluster.iter().max().map_or(0, |g| g + 1);
    let mut u = vec![vec![0.0; p]; groups];
    for t in 0..m {
        let e = cols.iter().zip(c).map(|(col, ci)| col[t] * ci).sum::<f64>() - y[t];
        for (i, col) in cols.iter().enumerate() {
            u[cluster[t]][i] += col[t] * e;
        }
    }
    let g_used = u
        .iter()
        .filter(|v| v.iter().any(|x| *x != 0.0))
        .count()
        .max(2) as f64;
    let factor = g_used / (g_used - 1.0) * (m as f64 - 1.0) / (m.saturating_sub(p).max(1)) as f64;
    let mut meat = vec![0.0; p * p];
    for ug in &u {
        for i in 0..p {
            for j in 0..p {
                meat[i * p + j] += ug[i] * ug[j];
            }
        }
    }
    sandwich(&inv, &meat, p, factor)
}

/// `XᵀX` of the columns `X`, row-major `p × p`.
pub(crate) fn gram<C: AsRef<[f64]>>(cols: &[C]) -> Vec<f64> {
    let p = cols.len();
    let mut xtx = vec![0.0; p * p];
    for i in 0..p {
        for j in 0..=i {
            let s: f64 = cols[i]
                .as_ref()
                .iter()
                .zip(cols[j].as_ref())
                .map(|(a, b)| a * b)
                .sum();
            xtx[i * p + j] = s;
            xtx[j * p + i] = s;
        }
    }
    xtx
}

/// `factor × A B A` for symmetric `p × p` matrices.
pub(crate) fn sandwich(a: &[f64], b: &[f64], p: usize, factor: f64) -> Vec<f64> {
    let mut tmp = vec![0.0; p * p];
    for i in 0..p {
        for j in 0..p {
            tmp[i * p + j] = (0..p).map(|k| a[i * p + k] * b[k * p + j]).sum();
        }
    }
    let mut out = vec![0.0; p * p];
    for i in 0..p {
        for j in 0..p {
            out[i * p + j] = factor * (0..p).map(|k| tmp[i * p + k] * a[k * p + j]).sum::<f64>();
        }
    }
    out
}

/// Cross-validation: the RMSE of fitted rigid-body parameters on held-out
/// records (same objective), one value per record.
pub fn cross_validate(
    params: &crate::rigid_body::RigidBodyParams,
    form: crate::rigid_body::ModelForm,
    objective: crate::rigid_body::Objective,
    substeps: usize,
    held_out: &[crate::rigid_body::RigidBodyData],
) -> Result<Vec<f64>, IdentError> {
    held_out
        .iter()
        .map(|d| {
            let bounds = crate::rigid_body::default_bounds(d, form)?;
            let p = crate::rigid_body::SimulationError::new(
                d, form, objective, bounds, substeps, *params,
            )?;
            Ok(p.rmse_at(params))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn t95_matches_tables() {
        // Student t 0.975 quantiles.
        for (dof, want) in [
            (5.0, 2.570_582),
            (10.0, 2.228_139),
            (30.0, 2.042_272),
            (239.0, 1.969_939),
            (1e9, Z95),
        ] {
            let got = t95(dof);
            assert!(
                (got - want).abs() / want < 2e-3,
                "t({dof}) = {got}, want {want}"
            );
        }
    }

    #[test]
    fn hac_with_zero_lags_is_the_white_covariance() {
        // y = 1 + 2 x + e: HC0 from the closed form of a straight line.
        let x: Vec<f64> = (0..8).map(f64::from).collect();
        let e = [0.3, -0.1, 0.2, -0.4, 0.1, 0.0, -0.2, 0.1];
        let y: Vec<f64> = x.iter().zip(e).map(|(x, e)| 1.0 + 2.0 * x + e).collect();
        let cols = vec![vec![1.0; 8], x.clone()];
        let fit = crate::least_squares::least_squares(&cols, &y, &["one", "x"]).unwrap();
        let cov = hac_covariance(&cols, &y, &fit.coefficients, 0);
        // Slope variance: sum (x - mx)^2 e_t^2 / sxx^2.
        let mx = 3.5;
        let sxx: f64 = x.iter().map(|v| (v - mx) * (v - mx)).sum();
        let res: Vec<f64> = x
            .iter()
            .zip(&y)
            .map(|(a, b)| b - fit.coefficients[0] - fit.coefficients[1] * a)
            .collect();
        let want: f64 = x
            .iter()
            .zip(&res)
            .map(|(a, r)| (a - mx).powi(2) * r * r)
            .sum::<f64>()
            / (sxx * sxx);
        assert!((cov[3] - want).abs() < 1e-14, "{} vs {want}", cov[3]);
    }
}
