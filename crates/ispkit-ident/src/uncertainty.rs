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
//! ([`CiMethod::SegmentSandwich`]): the linearized form of a bootstrap over
//! segments, at the cost of one Jacobian instead of hundreds of refits.
//!
//! Its bread `JᵀJ` is the Gauss–Newton Hessian. It is the objective's
//! Hessian only where `Σ_k r_k ∇²r_k` is small against it, and on IDENT-1 it
//! is not: the Coulomb–viscous trade-off is a flat, curved valley, and the
//! estimator spreads along it about twice as far as `JᵀJ` says (on 40
//! replicates: Coulomb sd 0.33 % against a Gauss–Newton standard error of
//! 0.18 %, viscous 15 % against 7 %). The objective is also rough at small
//! scales (a stick-slip segment breaks away one substep earlier or later),
//! so its Hessian by small steps is no better (it sees the roughness: at 1 %
//! steps Coulomb's interval shrinks further). [`CiMethod::HessianSandwich`]
//! measures the full Hessian as a secant over the Gauss–Newton interval
//! itself: second differences of `t` standard errors along the principal
//! directions of the Gauss–Newton sandwich ([`curvature`], `2p + p(p-1)/2`
//! residual vectors in one batch), then `H⁻¹ (Σ_s g_s g_sᵀ) H⁻¹`. On
//! IDENT-1's replicates that matches the estimator's spread (Coulomb
//! 0.33 %, viscous 14.7 %). [`CiMethod::BiasAware`], the default, adds the
//! estimator's bias from the noise of the segment starts (see
//! [`crate::rigid_body`]); its coverage on 40 replicates is 95 % or more for
//! every IDENT-1 parameter.
//!
//! Equation-error (least-squares) fits use the Newey–West covariance
//! ([`hac_covariance`]), because the low-pass filter correlates neighbouring
//! residuals.

use serde::{Deserialize, Serialize};

use crate::error::IdentError;
use crate::least_squares::{cholesky, spd_inverse};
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
    /// `x ± t(G-1) sqrt(diag(H⁻¹ B H⁻¹))`: the segment sandwich with the
    /// objective's full Hessian `H = JᵀJ + Σ_k r_k ∇²r_k` as its bread,
    /// measured as a secant over the Gauss–Newton interval ([`curvature`]
    /// with `t` standard errors along the Gauss–Newton sandwich's Cholesky
    /// factor). Falls back to `JᵀJ` (with a warning) where `H` is not
    /// positive definite or the steps do not fit in the bounds.
    HessianSandwich,
    /// The Hessian sandwich, shifted by the estimate's first-order bias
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
    /// The sandwich's bread: `(JᵀJ)⁻¹` or, for the Hessian methods, `H⁻¹`;
    /// row-major (NaN if singular).
    pub bread: Vec<f64>,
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
    /// replicates it is about two thirds of the estimator's actual bias
    /// on Coulomb and viscous), clipped to `bounds`. The interval always contains `x` (`q > 1`).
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

/// The 95 % intervals of a least-squares problem at `x` by any
/// [`CiMethod`] ([`CiMethod::BiasAware`] computes the Hessian sandwich; the
/// caller shifts and widens).
///
/// `clusters[i]` is the cluster (segment) of residual `i`, `usize::MAX` for
/// a residual that is not scored (always 0). The Jacobian uses forward
/// differences with `relative_step` (`1 + p` evaluations); the Hessian
/// methods then measure the curvature at the scale of that first sandwich
/// ([`curvature`], `2p + p(p-1)/2` more). If `JᵀJ` is singular, every
/// interval is the parameter's whole bound and a warning says so.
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
    let mut evaluations = 1 + p as u64;
    let a = gram(&jac);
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
            bread: vec![f64::NAN; p * p],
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
    let g = groups.len();
    let (cov, bread, q, label) = if method == CiMethod::Jacobian {
        (
            plain(&ainv),
            ainv,
            t95((n - p) as f64),
            format!(
                "jacobian: sigma^2 (J^T J)^-1, sigma^2 = SSR/(n-p), n = {n}, t({})",
                n - p
            ),
        )
    } else if g < 2 || g <= p {
        warnings.push(format!(
            "{g} segments are too few for the sandwich; the plain Jacobian covariance is used"
        ));
        (
            plain(&ainv),
            ainv,
            t95((n - p) as f64),
            "jacobian (fallback)".to_owned(),
        )
    } else {
        let gf = g as f64;
        let factor = gf / (gf - 1.0) * (n as f64 - 1.0) / (n - p) as f64;
        let q = t95(gf - 1.0);
        let max_id = groups.last().copied().unwrap_or(0);
        let meat = segment_meat(&jac, &r, clusters, max_id);
        let gauss_newton = sandwich(&ainv, &meat, p, factor);
        let hessian = matches!(method, CiMethod::HessianSandwich | CiMethod::BiasAware);
        let at_scale = if hessian {
            // The secant curvature over the Gauss-Newton interval: steps of
            // `t` standard errors along its principal directions.
            let q2 = q.powi(2);
            let scaled: Vec<f64> = gauss_newton.iter().map(|v| v * q2).collect();
            let c = cholesky(&scaled, p).and_then(|l| curvature(problem, x, &r, &columns(&l, p)));
            match &c {
                Some(c) => evaluations += c.evaluations,
                None => warnings.push("the objective's curvature could not be measured at the scale of the intervals (too close to a bound, or a degenerate covariance): the sandwich uses the Gauss-Newton J^T J".to_owned()),
            }
            c
        } else {
            None
        };
        let tail = format!("over {g} segments, CR1 factor, t({})", g - 1);
        match at_scale.map(|c| {
            let hinv = spd_inverse(&c.hessian, p);
            (c, hinv)
        }) {
            Some((c, Some(hinv))) => {
                let meat = segment_meat(&c.jacobian, &r, clusters, max_id);
                let d = &c.directions;
                (
                    from_directions(d, &sandwich(&hinv, &meat, p, factor)),
                    from_directions(d, &hinv),
                    q,
                    format!(
                        "segment sandwich: H^-1 (sum_s g_s g_s^T) H^-1, H the objective's secant Hessian over the Gauss-Newton interval (second differences of t standard errors along the Cholesky factor of the Gauss-Newton sandwich), {tail}"
                    ),
                )
            }
            Some((_, None)) => {
                warnings.push("the objective's Hessian at the scale of the intervals is not positive definite: the sandwich uses the Gauss-Newton J^T J".to_owned());
                (
                    gauss_newton,
                    ainv,
                    q,
                    format!(
                        "segment sandwich: A^-1 (sum_s g_s g_s^T) A^-1, A = J^T J (Hessian not positive definite), {tail}"
                    ),
                )
            }
            None => (
                gauss_newton,
                ainv,
                q,
                format!("segment sandwich: A^-1 (sum_s g_s g_s^T) A^-1, A = J^T J, {tail}"),
            ),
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
        bread,
        quantile: q,
        method: label,
        evaluations,
        warnings,
    })
}

/// The local quadratic model of a least-squares objective `½ Σ r_k²` in the
/// coordinates `α` of `x + Σ_i α_i d_i` (`k` directions `d_i`).
#[derive(Debug, Clone, PartialEq)]
pub struct Curvature {
    /// The directions `d_i` (after any shrink into the bounds), each of
    /// length `p`.
    pub directions: Vec<Vec<f64>>,
    /// Central-difference Jacobian columns `∂r/∂α_i`.
    pub jacobian: Vec<Vec<f64>>,
    /// `H = JᵀJ + Σ_k r_k ∇²r_k` in `α`, row-major `k × k`.
    pub hessian: Vec<f64>,
    /// Residual evaluations spent.
    pub evaluations: u64,
}

/// The Jacobian and the full Hessian of `½ Σ r_k²` at `x` (residuals `r`
/// there) in the coordinates `α` of `x + Σ_i α_i d_i`: from the residuals at
/// `x ± d_i` and `x + d_i + d_j` (`2k + k(k-1)/2` points, one batch), central
/// first differences, the three-point second difference on the diagonal and
/// the four-point mixed difference off it, all with unit steps in `α`.
///
/// With `d_i` the columns of the Cholesky factor of a covariance (or of a
/// sub-block of it, embedded), the steps are one standard
/// error along its principal directions: the curvature is measured at the
/// scale the estimate actually varies on. A rough objective (a stick-slip
/// segment breaks away one substep earlier or later) has a large curvature
/// at small steps and the trend's at these; a valley that is flat and
/// curved (IDENT-1's Coulomb–viscous trade-off, where `Σ r ∇²r` is not
/// small against `JᵀJ`) is seen as it is. The directions are shrunk by a
/// common factor (down to 1/4) so that every point lies in the bounds;
/// `None` if that is not enough.
pub fn curvature<P: LeastSquaresProblem + ?Sized>(
    problem: &P,
    x: &[f64],
    r: &[f64],
    directions: &[Vec<f64>],
) -> Option<Curvature> {
    let b = problem.bounds();
    let p = x.len();
    if directions.iter().any(|d| d.len() != p) {
        return None;
    }
    // The displacements from `x`: `±d_i`, then `d_i + d_j` for `j < i`.
    let displacements = |dirs: &[Vec<f64>]| -> Vec<Vec<f64>> {
        let mut out = Vec::with_capacity(2 * dirs.len() + dirs.len() * dirs.len() / 2);
        for d in dirs {
            out.push(d.clone());
            out.push(d.iter().map(|v| -v).collect());
        }
        for i in 0..dirs.len() {
            for j in 0..i {
                out.push(dirs[i].iter().zip(&dirs[j]).map(|(a, c)| a + c).collect());
            }
        }
        out
    };
    // The largest common shrink in (0, 1] that keeps every point in the box.
    let room = |d: &[f64]| -> f64 {
        let mut t: f64 = 1.0;
        for m in 0..p {
            if d[m] > 0.0 {
                t = t.min((b.upper()[m] - x[m]) / d[m]);
            } else if d[m] < 0.0 {
                t = t.min((b.lower()[m] - x[m]) / d[m]);
            }
        }
        t
    };
    let t = displacements(directions)
        .iter()
        .fold(1.0f64, |t, d| t.min(room(d)));
    if t.is_nan() || t < 0.25 {
        return None;
    }
    let dirs: Vec<Vec<f64>> = directions
        .iter()
        .map(|d| d.iter().map(|v| v * t).collect())
        .collect();
    let k = dirs.len();
    let pts: Vec<Vec<f64>> = displacements(&dirs)
        .iter()
        .map(|d| {
            let mut q: Vec<f64> = x.iter().zip(d).map(|(a, c)| a + c).collect();
            b.clamp(&mut q);
            q
        })
        .collect();
    let rs = problem.residuals_many(&pts);
    let up = |i: usize| &rs[2 * i];
    let down = |i: usize| &rs[2 * i + 1];
    let jac: Vec<Vec<f64>> = (0..k)
        .map(|i| {
            up(i)
                .iter()
                .zip(down(i))
                .map(|(a, c)| 0.5 * (a - c))
                .collect()
        })
        .collect();
    let mut h = gram(&jac);
    for i in 0..k {
        let s: f64 = r
            .iter()
            .zip(up(i).iter().zip(down(i)))
            .map(|(r0, (a, c))| r0 * (a - 2.0 * r0 + c))
            .sum();
        h[i * k + i] += s;
    }
    let mut at_pair = 2 * k;
    for i in 0..k {
        for j in 0..i {
            let rij = &rs[at_pair];
            at_pair += 1;
            let (ri, rj) = (up(i), up(j));
            let s: f64 = (0..r.len())
                .map(|m| r[m] * (rij[m] - ri[m] - rj[m] + r[m]))
                .sum();
            h[i * k + j] += s;
            h[j * k + i] += s;
        }
    }
    Some(Curvature {
        directions: dirs,
        jacobian: jac,
        hessian: h,
        evaluations: pts.len() as u64,
    })
}

/// `Σ_s g_s g_sᵀ`, `g_s = Σ_{k in s} J_kᵀ r_k`, over clusters `0..=max_id`
/// (cluster-id order, deterministic; `usize::MAX` or an id beyond `max_id`
/// is not scored); row-major `p × p`.
pub(crate) fn segment_meat<C: AsRef<[f64]>>(
    jac: &[C],
    r: &[f64],
    clusters: &[usize],
    max_id: usize,
) -> Vec<f64> {
    let p = jac.len();
    let mut scores = vec![vec![0.0; p]; max_id + 1];
    for (i, (c, ri)) in clusters.iter().zip(r).enumerate() {
        let Some(score) = scores.get_mut(*c) else {
            continue;
        };
        for (j, col) in jac.iter().enumerate() {
            score[j] += col.as_ref().get(i).copied().unwrap_or(0.0) * ri;
        }
    }
    let mut m = vec![0.0; p * p];
    for g in &scores {
        for i in 0..p {
            for j in 0..p {
                m[i * p + j] += g[i] * g[j];
            }
        }
    }
    m
}

/// The columns of a `p × p` row-major matrix, as directions.
pub(crate) fn columns(l: &[f64], p: usize) -> Vec<Vec<f64>> {
    (0..p)
        .map(|i| (0..p).map(|m| l[m * p + i]).collect())
        .collect()
}

/// `D M Dᵀ` for directions `D` (`k` of length `p`) and `M` `k × k`: a
/// matrix in the directions' coordinates back in `x`'s (`p × p`).
pub(crate) fn from_directions(dirs: &[Vec<f64>], m: &[f64]) -> Vec<f64> {
    let k = dirs.len();
    let p = dirs.first().map_or(0, Vec::len);
    let mut out = vec![0.0; p * p];
    for i in 0..p {
        for j in 0..p {
            let mut v = 0.0;
            for a in 0..k {
                for b in 0..k {
                    v += dirs[a][i] * m[a * k + b] * dirs[b][j];
                }
            }
            out[i * p + j] = v;
        }
    }
    out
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

/// `factor × A B A` for symmetric `p × p` matrices (`Aᵀ B A`, the rows of
/// `A` as directions).
pub(crate) fn sandwich(a: &[f64], b: &[f64], p: usize, factor: f64) -> Vec<f64> {
    if p == 0 {
        return Vec::new();
    }
    let rows: Vec<Vec<f64>> = a.chunks(p).map(<[f64]>::to_vec).collect();
    from_directions(&rows, b)
        .into_iter()
        .map(|v| factor * v)
        .collect()
}

#[cfg(test)]
mod tests;
