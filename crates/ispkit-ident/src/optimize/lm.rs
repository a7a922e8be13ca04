//! Levenberg–Marquardt on a residual vector, projected onto the bounds.

use serde::{Deserialize, Serialize};

use super::{Bounds, IterState, LeastSquaresProblem, Solver, Termination};
use crate::error::IdentError;
use crate::least_squares::{cholesky, cholesky_solve};

/// How the Jacobian of the residuals is approximated.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum JacobianMethod {
    /// `(r(x + h e_i) - r(x)) / h`, one extra evaluation per parameter.
    Forward {
        /// `h_i = relative_step × max(|x_i|, 1e-3 × width_i)`.
        relative_step: f64,
    },
    /// `(r(x + h e_i) - r(x - h e_i)) / 2h`, two per parameter (one-sided
    /// at a bound).
    Central {
        /// As for `Forward`.
        relative_step: f64,
    },
}

impl JacobianMethod {
    fn relative_step(self) -> f64 {
        match self {
            JacobianMethod::Forward { relative_step }
            | JacobianMethod::Central { relative_step } => relative_step,
        }
    }
}

/// The finite-difference step of parameter `i` at `x`, pointing into the box.
fn fd_step(b: &Bounds, x: &[f64], i: usize, rel: f64) -> f64 {
    let h = rel * x[i].abs().max(1e-3 * b.width(i));
    if x[i] + h <= b.upper()[i] { h } else { -h }
}

/// The Jacobian's columns `∂r/∂x_i` at `x` (residuals `r` there) by finite
/// differences; every perturbed point lies inside the bounds. The perturbed
/// points are evaluated in one [`LeastSquaresProblem::residuals_many`] batch.
pub fn jacobian<P: LeastSquaresProblem + ?Sized>(
    problem: &P,
    x: &[f64],
    r: &[f64],
    method: JacobianMethod,
) -> Vec<Vec<f64>> {
    let b = problem.bounds();
    let n = x.len();
    let rel = method.relative_step();
    let mut pts = Vec::with_capacity(2 * n);
    let mut steps = Vec::with_capacity(n);
    let central = matches!(method, JacobianMethod::Central { .. });
    for i in 0..n {
        let h = fd_step(b, x, i, rel);
        let mut p = x.to_vec();
        p[i] += h;
        b.clamp(&mut p);
        let hp = p[i] - x[i];
        pts.push(p);
        let mut hm = 0.0;
        if central {
            let mut q = x.to_vec();
            q[i] -= h;
            b.clamp(&mut q);
            hm = q[i] - x[i];
            pts.push(q);
        }
        steps.push((hp, hm));
    }
    let rs = problem.residuals_many(&pts);
    let mut cols = Vec::with_capacity(n);
    for (i, (hp, hm)) in steps.into_iter().enumerate() {
        let col: Vec<f64> = if central {
            let (rp, rm) = (&rs[2 * i], &rs[2 * i + 1]);
            if hm.abs() > 0.0 && hp.abs() > 0.0 && (hp - hm).abs() > 0.0 {
                rp.iter()
                    .zip(rm)
                    .map(|(a, c)| (a - c) / (hp - hm))
                    .collect()
            } else {
                let (rr, h) = if hp.abs() > 0.0 { (rp, hp) } else { (rm, hm) };
                rr.iter().zip(r).map(|(a, c)| (a - c) / h).collect()
            }
        } else {
            rs[i].iter().zip(r).map(|(a, c)| (a - c) / hp).collect()
        };
        cols.push(col);
    }
    cols
}

/// `JᵀJ` (row-major) and `Jᵀr` of Jacobian columns `jac` and residuals `r`.
pub(crate) fn normal_equations(jac: &[Vec<f64>], r: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let n = jac.len();
    let mut a = vec![0.0; n * n];
    let mut g = vec![0.0; n];
    for i in 0..n {
        g[i] = jac[i].iter().zip(r).map(|(p, q)| p * q).sum();
        for j in 0..=i {
            let s: f64 = jac[i].iter().zip(&jac[j]).map(|(p, q)| p * q).sum();
            a[i * n + j] = s;
            a[j * n + i] = s;
        }
    }
    (a, g)
}

/// Levenberg–Marquardt with Marquardt's diagonal scaling: each iteration
/// solves `(JᵀJ + λ diag(JᵀJ)) δ = -Jᵀr`, projects `x + δ` onto the bounds,
/// and accepts it if the cost falls (then `λ /= 3`), else raises `λ` by 4
/// and tries again with the same Jacobian.
///
/// On a simulation error with stick-slip, the residuals jump wherever a
/// breakaway moves by one sample, so a finite-difference step of the order
/// of 1e-6 measures those jumps instead of the trend; a step of about 1 % of
/// each parameter (`relative_step = 1e-2`) sees the trend (see
/// [`crate::rigid_body`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LevenbergMarquardt {
    /// Jacobian approximation.
    pub jacobian: JacobianMethod,
    /// Initial damping `λ`.
    pub initial_damping: f64,
    /// Converged ([`Termination::CostTolerance`]) when an accepted step lowers
    /// the cost by less than this fraction.
    pub cost_tolerance: f64,
    /// Converged ([`Termination::StepTolerance`]) when the step is below this
    /// fraction of every bound's width.
    pub step_tolerance: f64,
    /// [`Termination::NoImprovement`] when `λ` exceeds this.
    pub max_damping: f64,
}

/// The state of a Levenberg–Marquardt run: the residuals at the current
/// point and the damping.
#[derive(Debug, Clone)]
pub struct LmState {
    r: Vec<f64>,
    lambda: f64,
}

impl LmState {
    /// The residuals at the current point.
    pub fn residuals(&self) -> &[f64] {
        &self.r
    }

    /// The current damping `λ`.
    pub fn damping(&self) -> f64 {
        self.lambda
    }
}

impl Default for LevenbergMarquardt {
    /// Forward differences with relative step 1e-7, `λ0 = 1e-3`, tolerances
    /// 1e-12 (cost) and 1e-12 (step), `λ` at most 1e8.
    fn default() -> Self {
        LevenbergMarquardt {
            jacobian: JacobianMethod::Forward {
                relative_step: 1e-7,
            },
            initial_damping: 1e-3,
            cost_tolerance: 1e-12,
            step_tolerance: 1e-12,
            max_damping: 1e8,
        }
    }
}

impl<P: LeastSquaresProblem + ?Sized> Solver<P> for LevenbergMarquardt {
    type State = LmState;

    fn name(&self) -> &'static str {
        "lm"
    }

    fn init(&self, problem: &P, start: Option<&[f64]>) -> Result<(LmState, IterState), IdentError> {
        let rel = self.jacobian.relative_step();
        if !(rel > 0.0 && rel < 1.0) {
            return Err(IdentError::setting(
                "lm.jacobian.relative_step",
                rel,
                "must be in (0, 1)",
            ));
        }
        if !(self.initial_damping > 0.0 && self.initial_damping.is_finite()) {
            return Err(IdentError::setting(
                "lm.initial_damping",
                self.initial_damping,
                "must be positive",
            ));
        }
        let b = problem.bounds();
        let x = start.map_or_else(|| b.center(), <[f64]>::to_vec);
        let mut r = vec![0.0; problem.residual_count()];
        problem.residuals(&x, &mut r);
        if r.iter().any(|v| !v.is_finite()) {
            return Err(IdentError::NonFiniteCost {
                at: "start point of Levenberg–Marquardt".to_owned(),
            });
        }
        let cost = problem.cost_of_residuals(&r);
        Ok((
            LmState {
                r,
                lambda: self.initial_damping,
            },
            IterState { x, cost },
        ))
    }

    fn next_iter(
        &self,
        problem: &P,
        st: &mut LmState,
        state: &mut IterState,
    ) -> Result<Option<Termination>, IdentError> {
        let b = problem.bounds();
        let n = b.dimension();
        let x = state.x.clone();
        let jac = jacobian(problem, &x, &st.r, self.jacobian);
        let (a, g) = normal_equations(&jac, &st.r);
        let dmax = (0..n).map(|i| a[i * n + i]).fold(0.0, f64::max);
        if !(dmax > 0.0 && dmax.is_finite()) {
            return Ok(Some(Termination::NoImprovement));
        }
        let diag: Vec<f64> = (0..n).map(|i| a[i * n + i].max(1e-12 * dmax)).collect();
        let ssr: f64 = st.r.iter().map(|v| v * v).sum();
        let neg_g: Vec<f64> = g.iter().map(|v| -v).collect();
        let mut trial_r = vec![0.0; st.r.len()];
        loop {
            if st.lambda > self.max_damping {
                return Ok(Some(Termination::NoImprovement));
            }
            let mut m = a.clone();
            for i in 0..n {
                m[i * n + i] += st.lambda * diag[i];
            }
            let Some(l) = cholesky(&m, n) else {
                st.lambda *= 4.0;
                continue;
            };
            let dx = cholesky_solve(&l, n, &neg_g);
            let mut xt: Vec<f64> = x.iter().zip(&dx).map(|(p, d)| p + d).collect();
            b.clamp(&mut xt);
            let step = (0..n)
                .map(|i| (xt[i] - x[i]).abs() / b.width(i))
                .fold(0.0, f64::max);
            if step <= self.step_tolerance {
                return Ok(Some(Termination::StepTolerance));
            }
            problem.residuals(&xt, &mut trial_r);
            let ssr_t: f64 = trial_r.iter().map(|v| v * v).sum();
            if ssr_t.is_finite() && ssr_t < ssr {
                std::mem::swap(&mut st.r, &mut trial_r);
                state.x = xt;
                state.cost = problem.cost_of_residuals(&st.r);
                st.lambda = (st.lambda / 3.0).max(1e-12);
                if ssr - ssr_t <= self.cost_tolerance * ssr {
                    return Ok(Some(Termination::CostTolerance));
                }
                return Ok(None);
            }
            st.lambda *= 4.0;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_problems::*;
    use super::super::{Executor, Problem};
    use super::*;

    #[test]
    fn lm_solves_rosenbrock_from_the_classic_start() {
        let p = Rosenbrock::new(2);
        let r = run_from(&p, LevenbergMarquardt::default(), vec![-1.2, 1.0], 200);
        assert!(r.cost < 1e-20, "{r:?}");
        assert!((r.x[0] - 1.0).abs() < 1e-10 && (r.x[1] - 1.0).abs() < 1e-10);
        assert!(r.termination.is_converged());
    }

    #[test]
    fn lm_fits_an_exponential_decay_exactly() {
        // y = 3 exp(-0.7 t): noise-free, so the fit recovers (3, 0.7).
        struct Decay(Bounds, Vec<f64>, Vec<f64>);
        impl Problem for Decay {
            fn bounds(&self) -> &Bounds {
                &self.0
            }
            fn cost(&self, x: &[f64]) -> f64 {
                let mut r = vec![0.0; self.1.len()];
                self.residuals(x, &mut r);
                self.cost_of_residuals(&r)
            }
        }
        impl LeastSquaresProblem for Decay {
            fn residual_count(&self) -> usize {
                self.1.len()
            }
            fn residuals(&self, x: &[f64], out: &mut [f64]) {
                for ((o, t), y) in out.iter_mut().zip(&self.1).zip(&self.2) {
                    *o = x[0] * (-x[1] * t).exp() - y;
                }
            }
        }
        let t: Vec<f64> = (0..30).map(|k| 0.1 * k as f64).collect();
        let y: Vec<f64> = t.iter().map(|t| 3.0 * (-0.7 * t).exp()).collect();
        let p = Decay(
            Bounds::new(&[("a", 0.0, 10.0), ("k", 0.0, 5.0)]).unwrap(),
            t,
            y,
        );
        for method in [
            JacobianMethod::Forward {
                relative_step: 1e-7,
            },
            JacobianMethod::Central {
                relative_step: 1e-5,
            },
        ] {
            let lm = LevenbergMarquardt {
                jacobian: method,
                ..Default::default()
            };
            let r = Executor::new(&p, lm).start(vec![1.0, 2.0]).run().unwrap();
            assert!(
                (r.x[0] - 3.0).abs() < 1e-8 && (r.x[1] - 0.7).abs() < 1e-8,
                "{r:?}"
            );
        }
    }

    #[test]
    fn lm_stops_on_the_bound() {
        // Minimum of (x - 3)^2 at 3, bounds [0, 2]: ends at 2.
        struct Lin(Bounds);
        impl Problem for Lin {
            fn bounds(&self) -> &Bounds {
                &self.0
            }
            fn cost(&self, x: &[f64]) -> f64 {
                (x[0] - 3.0).powi(2)
            }
        }
        impl LeastSquaresProblem for Lin {
            fn residual_count(&self) -> usize {
                1
            }
            fn residuals(&self, x: &[f64], out: &mut [f64]) {
                assert!(self.0.contains(x));
                out[0] = x[0] - 3.0;
            }
        }
        let p = Lin(Bounds::new(&[("x", 0.0, 2.0)]).unwrap());
        let r = Executor::new(&p, LevenbergMarquardt::default())
            .start(vec![0.5])
            .run()
            .unwrap();
        assert!((r.x[0] - 2.0).abs() < 1e-15, "{r:?}");
    }
}
