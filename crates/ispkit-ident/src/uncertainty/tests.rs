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

use crate::optimize::{Bounds, Problem};

/// `r_k(θ) = a_k θ0² + b_k θ0 θ1 + c_k θ1 + d_k`: quadratic in `θ`, so
/// central and second differences are exact at any step.
struct Quadratic {
    bounds: Bounds,
    rows: Vec<[f64; 4]>,
}

impl Quadratic {
    fn new(lo: f64) -> Self {
        let rows = (0..40)
            .map(|k| {
                let t = f64::from(k) / 10.0;
                [
                    0.3 * t.sin(),
                    0.2 - 0.05 * t,
                    1.0 + t,
                    (1.7 * t).cos() - 1.3,
                ]
            })
            .collect();
        Quadratic {
            bounds: Bounds::trusted(&[("a", lo, 5.0), ("b", -5.0, 5.0)]),
            rows,
        }
    }
    fn r(&self, x: &[f64]) -> Vec<f64> {
        self.rows
            .iter()
            .map(|[a, b, c, d]| a * x[0] * x[0] + b * x[0] * x[1] + c * x[1] + d)
            .collect()
    }
    /// The closed-form `JᵀJ + Σ r ∇²r` in `x`.
    fn hessian(&self, x: &[f64]) -> [f64; 4] {
        let r = self.r(x);
        let mut h = [0.0; 4];
        for (row, rk) in self.rows.iter().zip(&r) {
            let [a, b, c, _] = *row;
            let j = [2.0 * a * x[0] + b * x[1], b * x[0] + c];
            let d2 = [2.0 * a, b, b, 0.0];
            for m in 0..2 {
                for n in 0..2 {
                    h[m * 2 + n] += j[m] * j[n] + rk * d2[m * 2 + n];
                }
            }
        }
        h
    }
}

impl Problem for Quadratic {
    fn bounds(&self) -> &Bounds {
        &self.bounds
    }
    fn cost(&self, x: &[f64]) -> f64 {
        self.r(x).iter().map(|v| v * v).sum()
    }
}

impl LeastSquaresProblem for Quadratic {
    fn residual_count(&self) -> usize {
        self.rows.len()
    }
    fn residuals(&self, x: &[f64], out: &mut [f64]) {
        out.copy_from_slice(&self.r(x));
    }
}

#[test]
fn curvature_is_the_closed_form_hessian_of_a_quadratic_residual_at_any_scale() {
    let q = Quadratic::new(-5.0);
    let x = [0.7, -0.4];
    let r = q.r(&x);
    let want = q.hessian(&x);
    // A non-diagonal factor with large steps: the differences are exact.
    let l = [0.5, 0.0, -0.3, 0.8];
    let c = curvature(&q, &x, &r, &columns(&l, 2)).unwrap();
    assert_eq!(c.evaluations, 5);
    assert_eq!(c.directions, columns(&l, 2));
    // H in x from H in α = Lᵀ H_x L: compare Lᵀ want L.
    let lt_h_l = |m: usize, n: usize| -> f64 {
        (0..2)
            .map(|i| {
                (0..2)
                    .map(|k| l[i * 2 + m] * want[i * 2 + k] * l[k * 2 + n])
                    .sum::<f64>()
            })
            .sum()
    };
    for m in 0..2 {
        for n in 0..2 {
            let (got, w) = (c.hessian[m * 2 + n], lt_h_l(m, n));
            assert!(
                (got - w).abs() < 1e-12 * (1.0 + w.abs()),
                "H[{m}{n}] {got} vs {w}"
            );
        }
    }
    // The Gauss-Newton part alone would be wrong here (r is not small).
    let gn: f64 = q.hessian(&x)[0]
        - q.r(&x)
            .iter()
            .zip(&q.rows)
            .map(|(rk, row)| rk * 2.0 * row[0])
            .sum::<f64>();
    assert!((gn - want[0]).abs() > 1e-3);
}

#[test]
fn curvature_shrinks_its_steps_into_the_bounds_and_gives_up_on_a_bound() {
    let x = [0.7, -0.4];
    let l = [0.5, 0.0, -0.3, 0.8];
    // Lower bound of `a` at 0.5: room 0.2 of the step 0.5, t = 0.4.
    let q = Quadratic::new(0.5);
    let c = curvature(&q, &x, &q.r(&x), &columns(&l, 2)).unwrap();
    for (got, want) in c
        .directions
        .iter()
        .flatten()
        .zip(columns(&l, 2).iter().flatten().map(|v| 0.4 * v))
    {
        assert!((got - want).abs() < 1e-15, "{got} vs {want}");
    }
    let h = q.hessian(&x);
    let t2 = 0.4 * 0.4 * l[0] * l[0];
    // H_α[0][0] = t² (L e_0)ᵀ H (L e_0), L e_0 = (0.5, -0.3).
    let want = 0.16 * (0.25 * h[0] - 2.0 * 0.15 * h[1] + 0.09 * h[3]);
    assert!(
        (c.hessian[0] - want).abs() < 1e-12 * want.abs().max(1.0),
        "{} vs {want} ({t2})",
        c.hessian[0]
    );
    // On the bound: no room at all.
    let q = Quadratic::new(0.7);
    assert!(curvature(&q, &x, &q.r(&x), &columns(&l, 2)).is_none());
}

#[test]
fn hessian_sandwich_of_a_linear_problem_is_the_gauss_newton_sandwich() {
    // r = X θ - y: Σ r ∇²r = 0, so both breads agree.
    struct Linear(Bounds);
    impl Linear {
        fn r(x: &[f64]) -> Vec<f64> {
            (0..60)
                .map(|k| {
                    let t = f64::from(k) * 0.1;
                    x[0] + x[1] * t - (1.0 + 2.0 * t + 0.3 * (7.0 * t).sin())
                })
                .collect()
        }
    }
    impl Problem for Linear {
        fn bounds(&self) -> &Bounds {
            &self.0
        }
        fn cost(&self, x: &[f64]) -> f64 {
            Self::r(x).iter().map(|v| v * v).sum()
        }
    }
    impl LeastSquaresProblem for Linear {
        fn residual_count(&self) -> usize {
            60
        }
        fn residuals(&self, x: &[f64], out: &mut [f64]) {
            out.copy_from_slice(&Self::r(x));
        }
    }
    let p = Linear(Bounds::trusted(&[("c", -10.0, 10.0), ("s", -10.0, 10.0)]));
    let clusters: Vec<usize> = (0..60).map(|k| k / 5).collect();
    // The least-squares point.
    let t: Vec<f64> = (0..60).map(|k| f64::from(k) * 0.1).collect();
    let y: Vec<f64> = t
        .iter()
        .map(|t| 1.0 + 2.0 * t + 0.3 * (7.0 * t).sin())
        .collect();
    let fit = crate::least_squares::least_squares(&[vec![1.0; 60], t], &y, &["c", "s"]).unwrap();
    let x = fit.coefficients;
    let gn = jacobian_intervals(&p, &x, CiMethod::SegmentSandwich, 1e-2, &clusters).unwrap();
    let h = jacobian_intervals(&p, &x, CiMethod::HessianSandwich, 1e-2, &clusters).unwrap();
    assert_eq!(h.evaluations, gn.evaluations + 5);
    assert!(h.method.contains("H^-1"), "{}", h.method);
    for (a, b) in gn.covariance.iter().zip(&h.covariance) {
        assert!((a - b).abs() < 1e-9 * a.abs().max(1e-12), "{a} vs {b}");
    }
}
