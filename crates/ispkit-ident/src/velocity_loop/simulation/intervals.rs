//! The intervals of a simulation-error fit: which coordinates the record
//! identifies, and the sandwich covariance of those.

use super::*;

/// The covariance of the identifiable coordinates at an optimum.
pub(super) struct Identified {
    /// Whether each searched coordinate is identified (kept).
    pub(super) kept: Vec<bool>,
    /// Sandwich covariance of the kept coordinates, row-major `n x n` for
    /// the `n` searched coordinates (zero rows and columns for the others).
    pub(super) covariance: Vec<f64>,
    /// The t quantile of the intervals.
    pub(super) quantile: f64,
    /// How the intervals were computed.
    pub(super) method: String,
    /// What was not identified, and why.
    pub(super) warnings: Vec<String>,
    /// Coordinates on a bound of the search box.
    pub(super) at_bounds: Vec<String>,
    /// Residual evaluations spent.
    pub(super) evaluations: u64,
}

/// Which coordinates the record identifies, and their covariance.
///
/// A coordinate on its bound (a Coulomb level or a viscous coefficient of
/// 0, an exponent at its limit) is not a stationary point of the cost, and
/// one whose Jacobian column is (nearly) a combination of the others (a
/// Stribeck velocity beyond the speeds the record reaches, the exponent of
/// a curve without a Stribeck dip) is not identified by the record: both
/// are reported with their whole search range, and the others' covariance
/// is the sandwich `A^-1 B A^-1`, `A = J'J`, `B = sum_g (J_g' r_g)(J_g' r_g)'`
/// over clusters `g` of serially correlated residuals, times `G/(G-1)`,
/// with Student's t on `G - 1` degrees of freedom. The columns are chosen by
/// a Gram-Schmidt with pivoting on the scaled Jacobian (largest remaining
/// norm first, stopping below 1e-6 of the largest).
pub(super) fn identifiable_intervals(
    problem: &SimulationProblem<'_>,
    x: &[f64],
    clusters: &[usize],
) -> Identified {
    let n = problem.residual_count();
    let mut r = vec![0.0; n];
    problem.residuals(x, &mut r);
    let jac = jacobian(
        problem,
        x,
        &r,
        JacobianMethod::Forward {
            relative_step: 1e-6,
        },
    );
    let b = problem.bounds();
    let dim = b.dimension();
    let mut warnings = Vec::new();
    let mut at_bounds = Vec::new();
    let mut kept = vec![false; dim];
    // Candidates: off their bounds, with a non-zero column.
    let mut cols: Vec<(usize, Vec<f64>)> = Vec::new();
    #[allow(clippy::needless_range_loop)] // coordinate, bound and column of one parameter
    for i in 0..dim {
        let w = b.width(i);
        let at_bound = x[i] - b.lower()[i] <= 1e-6 * w || b.upper()[i] - x[i] <= 1e-6 * w;
        let col = jac.get(i).cloned().unwrap_or_default();
        let norm = col.iter().map(|v| v * v).sum::<f64>().sqrt();
        if at_bound {
            at_bounds.push(b.names()[i].clone());
            warnings.push(format!(
                "`{}` is on its bound ({:.4e}): reported with its whole range",
                b.names()[i],
                x[i]
            ));
        } else if !(norm.is_finite() && norm > 0.0) {
            warnings.push(format!(
                "`{}` does not change the fit: reported with its whole range",
                b.names()[i]
            ));
        } else {
            cols.push((i, col.iter().map(|v| v / norm).collect()));
        }
    }
    // Gram-Schmidt with pivoting on the unit columns.
    let mut basis: Vec<Vec<f64>> = Vec::new();
    let mut resid: Vec<(usize, Vec<f64>)> = cols;
    while !resid.is_empty() {
        let norms: Vec<f64> = resid
            .iter()
            .map(|(_, c)| c.iter().map(|v| v * v).sum::<f64>().sqrt())
            .collect();
        let (k, best) = norms
            .iter()
            .enumerate()
            .fold((0, 0.0f64), |m, (k, v)| if *v > m.1 { (k, *v) } else { m });
        if best < 1e-6 {
            for (i, _) in &resid {
                warnings.push(format!(
                    "`{}` is not identified by this record (its effect is a combination of the others'): reported with its whole range",
                    b.names()[*i]
                ));
            }
            break;
        }
        let (i, c) = resid.swap_remove(k);
        let q: Vec<f64> = c.iter().map(|v| v / best).collect();
        for (_, other) in resid.iter_mut() {
            let dot: f64 = other.iter().zip(&q).map(|(a, b)| a * b).sum();
            for (o, qv) in other.iter_mut().zip(&q) {
                *o -= dot * qv;
            }
        }
        basis.push(q);
        kept[i] = true;
    }
    let idx: Vec<usize> = (0..dim).filter(|i| kept[*i]).collect();
    let m = idx.len();
    let kept_columns: Vec<&[f64]> = idx.iter().map(|&i| &jac[i][..]).collect();
    let a = gram(&kept_columns);
    let groups = clusters
        .iter()
        .filter(|g| **g != usize::MAX)
        .max()
        .map_or(0, |g| g + 1);
    let bmat = segment_meat(&kept_columns, &r, clusters, groups.saturating_sub(1));
    let g = groups.max(2) as f64;
    let mut covariance = vec![0.0; dim * dim];
    match crate::least_squares::spd_inverse(&a, m) {
        Some(ai) => {
            let cov = sandwich(&ai, &bmat, m, g / (g - 1.0));
            for (p, &i) in idx.iter().enumerate() {
                for (q, &j) in idx.iter().enumerate() {
                    covariance[i * dim + j] = cov[p * m + q];
                }
            }
        }
        None => {
            for &i in &idx {
                kept[i] = false;
            }
            warnings.push(
                "the information matrix is singular: every interval is its whole range".into(),
            );
        }
    }
    let of = if dim == DIM {
        format!("{m} of {DIM} search coordinates identified")
    } else {
        format!(
            "{m} of the {dim} searched coordinates identified ({} of {DIM} fixed at stated values, their value as their interval)",
            DIM - dim
        )
    };
    Identified {
        kept,
        covariance,
        quantile: t95(g - 1.0),
        method: format!(
            "Jacobian sandwich clustered over {groups} blocks of correlated residuals (factor G/(G-1), t({})), {of} (the others: their whole range), mapped to the 24 parameters by the delta method",
            groups.saturating_sub(1)
        ),
        warnings,
        at_bounds,
        evaluations: dim as u64 + 1,
    }
}
