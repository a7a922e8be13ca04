//! Linear least squares: the closed-form fits (Eq. (19) per direction of
//! motion, the linear-in-parameters friction model) and the small symmetric
//! systems of Levenberg–Marquardt and of the covariance of a fit.
//!
//! [`least_squares`] solves `min ||X c - y||²` by Householder QR on the
//! column-scaled design (never by the normal equations, which square the
//! condition number) and returns the coefficients with their covariance
//! `σ² (XᵀX)⁻¹`, `σ² = SSR / (m - n)`.

use crate::error::IdentError;

/// Result of a linear least-squares fit.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearFit {
    /// Coefficients `c`, in the order of the design columns.
    pub coefficients: Vec<f64>,
    /// Sum of squared residuals `||X c - y||²`.
    pub ssr: f64,
    /// Number of rows `m`.
    pub rows: usize,
    /// Residual variance `σ² = SSR / (m - n)` (0 when `m = n`).
    pub sigma2: f64,
    /// `(XᵀX)⁻¹`, row-major `n × n` (the covariance divided by `σ²`).
    pub unscaled_covariance: Vec<f64>,
}

impl LinearFit {
    /// Standard error of coefficient `i`: `sqrt(σ² [(XᵀX)⁻¹]_ii)`.
    pub fn standard_error(&self, i: usize) -> f64 {
        let n = self.coefficients.len();
        (self.sigma2
            * self
                .unscaled_covariance
                .get(i * n + i)
                .copied()
                .unwrap_or(f64::NAN))
        .sqrt()
    }

    /// Root-mean-square residual `sqrt(SSR / m)`.
    pub fn rmse(&self) -> f64 {
        (self.ssr / self.rows.max(1) as f64).sqrt()
    }
}

/// Solves `min ||X c - y||²` for the design given as columns (`columns[j][i]`
/// = row `i` of column `j`); `names` name the columns in errors.
///
/// Errors: columns of different lengths, fewer rows than columns, non-finite
/// entries, and (nearly) dependent columns, [`IdentError::Singular`] naming
/// the first column that is a combination of the ones before it.
pub fn least_squares(
    columns: &[Vec<f64>],
    y: &[f64],
    names: &[&str],
) -> Result<LinearFit, IdentError> {
    let n = columns.len();
    let m = y.len();
    let name = |j: usize| names.get(j).copied().unwrap_or("?").to_owned();
    for (j, c) in columns.iter().enumerate() {
        if c.len() != m {
            return Err(IdentError::LengthMismatch {
                first: name(j),
                first_len: c.len(),
                second: "target".to_owned(),
                second_len: m,
            });
        }
        crate::error::check_finite(&name(j), c)?;
    }
    crate::error::check_finite("target", y)?;
    if m < n || n == 0 {
        return Err(IdentError::TooFewSamples {
            what: "least-squares rows".to_owned(),
            found: m,
            needed: n.max(1),
        });
    }
    // Column scaling to unit norm (a zero column is dependent by definition).
    let mut scale = vec![0.0; n];
    let mut a: Vec<Vec<f64>> = Vec::with_capacity(n);
    for (j, c) in columns.iter().enumerate() {
        let norm = c.iter().map(|v| v * v).sum::<f64>().sqrt();
        if norm == 0.0 || !norm.is_finite() {
            return Err(IdentError::Singular {
                what: format!("column `{}` is zero", name(j)),
            });
        }
        scale[j] = 1.0 / norm;
        a.push(c.iter().map(|v| v * scale[j]).collect());
    }
    let mut b = y.to_vec();
    let mut r = vec![0.0; n * n];
    for j in 0..n {
        // Householder reflection of column j below the diagonal.
        let norm = a[j][j..].iter().map(|v| v * v).sum::<f64>().sqrt();
        let alpha = if a[j][j] > 0.0 { -norm } else { norm };
        // Dependent if what is left of the (unit-norm) column is tiny.
        if norm < 1e-10 {
            return Err(IdentError::Singular {
                what: format!(
                    "column `{}` is a combination of the ones before it",
                    name(j)
                ),
            });
        }
        let mut v: Vec<f64> = a[j][j..].to_vec();
        v[0] -= alpha;
        let vnorm2 = v.iter().map(|x| x * x).sum::<f64>();
        if vnorm2 > 0.0 {
            for col in a.iter_mut().skip(j) {
                let dot: f64 = v.iter().zip(&col[j..]).map(|(p, q)| p * q).sum();
                let f = 2.0 * dot / vnorm2;
                for (x, vi) in col[j..].iter_mut().zip(&v) {
                    *x -= f * vi;
                }
            }
            let dot: f64 = v.iter().zip(&b[j..]).map(|(p, q)| p * q).sum();
            let f = 2.0 * dot / vnorm2;
            for (x, vi) in b[j..].iter_mut().zip(&v) {
                *x -= f * vi;
            }
        }
        for (i, col) in a.iter().enumerate().skip(j) {
            r[j * n + i] = col[j];
        }
    }
    // Back substitution R c' = Qᵀ b.
    let mut c = vec![0.0; n];
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= r[i * n + k] * c[k];
        }
        c[i] = s / r[i * n + i];
    }
    let ssr: f64 = b[n..].iter().map(|v| v * v).sum();
    // (R^T R)^-1 = R^-1 R^-T, then unscale.
    let rinv = upper_inverse(&r, n);
    let mut cov = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..n {
            let s: f64 = (i.max(j)..n)
                .map(|k| rinv[i * n + k] * rinv[j * n + k])
                .sum();
            cov[i * n + j] = s * scale[i] * scale[j];
        }
    }
    for (ci, s) in c.iter_mut().zip(&scale) {
        *ci *= s;
    }
    let sigma2 = if m > n { ssr / (m - n) as f64 } else { 0.0 };
    Ok(LinearFit {
        coefficients: c,
        ssr,
        rows: m,
        sigma2,
        unscaled_covariance: cov,
    })
}

/// Inverse of an upper-triangular `n × n` matrix (row-major).
fn upper_inverse(r: &[f64], n: usize) -> Vec<f64> {
    let mut inv = vec![0.0; n * n];
    for j in 0..n {
        inv[j * n + j] = 1.0 / r[j * n + j];
        for i in (0..j).rev() {
            let s: f64 = (i + 1..=j).map(|k| r[i * n + k] * inv[k * n + j]).sum();
            inv[i * n + j] = -s / r[i * n + i];
        }
    }
    inv
}

/// Cholesky factor `L` (row-major, lower) of a symmetric positive definite
/// `n × n` matrix, or `None` if it is not positive definite.
pub(crate) fn cholesky(a: &[f64], n: usize) -> Option<Vec<f64>> {
    let mut l = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..=i {
            let s: f64 = (0..j).map(|k| l[i * n + k] * l[j * n + k]).sum();
            if i == j {
                let d = a[i * n + i] - s;
                if !(d > 0.0 && d.is_finite()) {
                    return None;
                }
                l[i * n + i] = d.sqrt();
            } else {
                l[i * n + j] = (a[i * n + j] - s) / l[j * n + j];
            }
        }
    }
    Some(l)
}

/// Solves `A x = b` given the Cholesky factor of `A`.
pub(crate) fn cholesky_solve(l: &[f64], n: usize, b: &[f64]) -> Vec<f64> {
    let mut y = vec![0.0; n];
    for i in 0..n {
        let s: f64 = (0..i).map(|k| l[i * n + k] * y[k]).sum();
        y[i] = (b[i] - s) / l[i * n + i];
    }
    let mut x = vec![0.0; n];
    for i in (0..n).rev() {
        let s: f64 = (i + 1..n).map(|k| l[k * n + i] * x[k]).sum();
        x[i] = (y[i] - s) / l[i * n + i];
    }
    x
}

/// Inverse of a symmetric positive definite matrix, or `None`.
pub(crate) fn spd_inverse(a: &[f64], n: usize) -> Option<Vec<f64>> {
    // Equilibrate so that a badly scaled but well-posed matrix inverts.
    let d: Vec<f64> = (0..n).map(|i| a[i * n + i]).collect();
    if d.iter().any(|x| !(*x > 0.0 && x.is_finite())) {
        return None;
    }
    let s: Vec<f64> = d.iter().map(|x| 1.0 / x.sqrt()).collect();
    let scaled: Vec<f64> = (0..n * n).map(|k| a[k] * s[k / n] * s[k % n]).collect();
    let l = cholesky(&scaled, n)?;
    let mut inv = vec![0.0; n * n];
    let mut e = vec![0.0; n];
    for j in 0..n {
        e.iter_mut().for_each(|x| *x = 0.0);
        e[j] = 1.0;
        let col = cholesky_solve(&l, n, &e);
        for i in 0..n {
            inv[i * n + j] = col[i] * s[i] * s[j];
        }
    }
    Some(inv)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn straight_line_matches_the_closed_form() {
        // y = 2 + 3 x + e, closed-form slope/intercept and their variances.
        let x: Vec<f64> = (0..7).map(f64::from).collect();
        let e = [0.1, -0.2, 0.05, 0.0, 0.15, -0.1, 0.02];
        let y: Vec<f64> = x.iter().zip(e).map(|(x, e)| 2.0 + 3.0 * x + e).collect();
        let fit = least_squares(&[vec![1.0; 7], x.clone()], &y, &["one", "x"]).unwrap();
        let n = 7.0;
        let mx = x.iter().sum::<f64>() / n;
        let my = y.iter().sum::<f64>() / n;
        let sxx: f64 = x.iter().map(|v| (v - mx) * (v - mx)).sum();
        let sxy: f64 = x.iter().zip(&y).map(|(a, b)| (a - mx) * (b - my)).sum();
        let slope = sxy / sxx;
        let intercept = my - slope * mx;
        assert!((fit.coefficients[1] - slope).abs() < 1e-13);
        assert!((fit.coefficients[0] - intercept).abs() < 1e-13);
        let ssr: f64 = x
            .iter()
            .zip(&y)
            .map(|(a, b)| (b - intercept - slope * a).powi(2))
            .sum();
        assert!((fit.ssr - ssr).abs() < 1e-13);
        let s2 = ssr / 5.0;
        assert!((fit.standard_error(1) - (s2 / sxx).sqrt()).abs() < 1e-13);
        assert!((fit.standard_error(0) - (s2 * (1.0 / n + mx * mx / sxx)).sqrt()).abs() < 1e-13);
    }

    #[test]
    fn dependent_columns_are_named() {
        let a = vec![1.0, 2.0, 3.0, 4.0];
        let b: Vec<f64> = a.iter().map(|v| 2.0 * v).collect();
        let e = least_squares(&[a, b], &[1.0, 2.0, 3.0, 4.0], &["u", "twice_u"]).unwrap_err();
        assert!(e.to_string().contains("twice_u"), "{e}");
        let e = least_squares(&[vec![0.0; 3]], &[1.0, 2.0, 3.0], &["z"]).unwrap_err();
        assert!(e.to_string().contains("`z` is zero"), "{e}");
        assert!(matches!(
            least_squares(&[vec![1.0]], &[1.0, 2.0], &["a"]),
            Err(IdentError::LengthMismatch { .. })
        ));
        assert!(matches!(
            least_squares(&[vec![1.0, f64::NAN]], &[1.0, 2.0], &["a"]),
            Err(IdentError::NonFinite { index: 1, .. })
        ));
    }

    #[test]
    fn spd_inverse_and_solve() {
        let a = [4.0, 1.0, 0.5, 1.0, 3.0, 0.2, 0.5, 0.2, 2.0];
        let inv = spd_inverse(&a, 3).unwrap();
        for i in 0..3 {
            for j in 0..3 {
                let s: f64 = (0..3).map(|k| a[i * 3 + k] * inv[k * 3 + j]).sum();
                let want = if i == j { 1.0 } else { 0.0 };
                assert!((s - want).abs() < 1e-14);
            }
        }
        let l = cholesky(&a, 3).unwrap();
        let x = cholesky_solve(&l, 3, &[1.0, 2.0, 3.0]);
        for i in 0..3 {
            let s: f64 = (0..3).map(|k| a[i * 3 + k] * x[k]).sum();
            assert!((s - [1.0, 2.0, 3.0][i]).abs() < 1e-14);
        }
        assert!(cholesky(&[1.0, 2.0, 2.0, 1.0], 2).is_none());
    }
}
