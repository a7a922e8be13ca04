//! Nelder–Mead simplex search (Nelder & Mead 1965) with the dimension-adapted
//! coefficients of Gao & Han (2012), in reflected coordinates.

use serde::{Deserialize, Serialize};

use super::{Bounds, IterState, Problem, Solver, Termination, sane};
use crate::error::IdentError;

/// Derivative-free local search.
///
/// The simplex lives in unbounded coordinates `z`; a point is evaluated at
/// `x_i = lo_i + w_i tri(z_i)`, where `tri` folds the real line onto `[0, 1]`
/// by reflection (identity on `[0, 1]`). Inside the box the search is the
/// plain Nelder–Mead; a move across a bound comes back mirrored, so every
/// evaluated point is inside the bounds and the simplex is never distorted
/// in the interior. Coefficients for `n` parameters: reflection 1,
/// expansion `1 + 2/n`, contraction `0.75 - 1/(2n)`, shrink `1 - 1/n`.
///
/// It needs no gradient, so it tolerates the fine-scale roughness of a
/// simulation error (stick-slip events that move by one sample).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NelderMead {
    /// Edge of the initial simplex, as a fraction of each bound's width.
    pub initial_step: f64,
    /// Converged when every vertex is within `step_tolerance` (fraction of
    /// the width) of the best and ...
    pub step_tolerance: f64,
    /// ... every vertex's cost is within `cost_tolerance` × |best cost| of it.
    pub cost_tolerance: f64,
}

/// The simplex of a Nelder–Mead run (in reflected coordinates).
#[derive(Debug, Clone)]
pub struct Simplex {
    vertices: Vec<Vec<f64>>,
    costs: Vec<f64>,
}

impl Simplex {
    fn best(&self) -> usize {
        super::argmin(&self.costs)
    }
}

impl Default for NelderMead {
    /// Initial step 5 % of the width, tolerances 1e-8 (step) and 1e-10 (cost).
    fn default() -> Self {
        NelderMead {
            initial_step: 0.05,
            step_tolerance: 1e-8,
            cost_tolerance: 1e-10,
        }
    }
}

fn tri(z: f64) -> f64 {
    let m = z.rem_euclid(2.0);
    if m <= 1.0 { m } else { 2.0 - m }
}

fn to_x(b: &Bounds, z: &[f64]) -> Vec<f64> {
    let mut x: Vec<f64> = z
        .iter()
        .enumerate()
        .map(|(i, zi)| b.lower()[i] + b.width(i) * tri(*zi))
        .collect();
    b.clamp(&mut x);
    x
}

impl NelderMead {
    fn eval_one<P: Problem + ?Sized>(problem: &P, z: &[f64]) -> f64 {
        sane(problem.cost(&to_x(problem.bounds(), z)))
    }
}

impl<P: Problem + ?Sized> Solver<P> for NelderMead {
    type State = Simplex;

    fn name(&self) -> &'static str {
        "nelder-mead"
    }

    fn init(&self, problem: &P, start: Option<&[f64]>) -> Result<(Simplex, IterState), IdentError> {
        if !(self.initial_step > 0.0 && self.initial_step <= 1.0) {
            return Err(IdentError::setting(
                "nelder_mead.initial_step",
                self.initial_step,
                "must be in (0, 1]",
            ));
        }
        let b = problem.bounds();
        let n = b.dimension();
        let x0 = start.map_or_else(|| b.center(), <[f64]>::to_vec);
        let z0: Vec<f64> = (0..n)
            .map(|i| (x0[i] - b.lower()[i]) / b.width(i))
            .collect();
        let mut simplex = vec![z0.clone()];
        for i in 0..n {
            let mut z = z0.clone();
            z[i] += if z[i] + self.initial_step <= 1.0 {
                self.initial_step
            } else {
                -self.initial_step
            };
            simplex.push(z);
        }
        let xs: Vec<Vec<f64>> = simplex.iter().map(|z| to_x(b, z)).collect();
        let st = Simplex {
            costs: problem.cost_many(&xs).into_iter().map(sane).collect(),
            vertices: simplex,
        };
        let i = st.best();
        let best = IterState {
            x: to_x(b, &st.vertices[i]),
            cost: st.costs[i],
        };
        Ok((st, best))
    }

    fn next_iter(
        &self,
        problem: &P,
        st: &mut Simplex,
        state: &mut IterState,
    ) -> Result<Option<Termination>, IdentError> {
        let b = problem.bounds();
        let n = b.dimension();
        let nf = n as f64;
        let (alpha, beta, gamma, delta) = (1.0, 1.0 + 2.0 / nf, 0.75 - 0.5 / nf, 1.0 - 1.0 / nf);
        let mut order: Vec<usize> = (0..=n).collect();
        order.sort_by(|&i, &j| st.costs[i].total_cmp(&st.costs[j]).then(i.cmp(&j)));
        let (ib, iw, isw) = (order[0], order[n], order[n - 1]);
        let mut c = vec![0.0; n];
        for &i in &order[..n] {
            for (cj, zj) in c.iter_mut().zip(&st.vertices[i]) {
                *cj += zj / nf;
            }
        }
        let worst = st.vertices[iw].clone();
        let along = |t: f64| -> Vec<f64> {
            c.iter()
                .zip(&worst)
                .map(|(cj, wj)| cj + t * (cj - wj))
                .collect()
        };
        let zr = along(alpha);
        let fr = Self::eval_one(problem, &zr);
        let (fb, fsw, fw) = (st.costs[ib], st.costs[isw], st.costs[iw]);
        let mut shrink = false;
        if fr < fb {
            let ze = along(alpha * beta);
            let fe = Self::eval_one(problem, &ze);
            if fe < fr {
                st.vertices[iw] = ze;
                st.costs[iw] = fe;
            } else {
                st.vertices[iw] = zr;
                st.costs[iw] = fr;
            }
        } else if fr < fsw {
            st.vertices[iw] = zr;
            st.costs[iw] = fr;
        } else if fr < fw {
            let zc = along(alpha * gamma);
            let fc = Self::eval_one(problem, &zc);
            if fc <= fr {
                st.vertices[iw] = zc;
                st.costs[iw] = fc;
            } else {
                shrink = true;
            }
        } else {
            let zc = along(-gamma);
            let fc = Self::eval_one(problem, &zc);
            if fc < fw {
                st.vertices[iw] = zc;
                st.costs[iw] = fc;
            } else {
                shrink = true;
            }
        }
        if shrink {
            let zb = st.vertices[ib].clone();
            let idx: Vec<usize> = (0..=n).filter(|&i| i != ib).collect();
            for &i in &idx {
                for (zj, bj) in st.vertices[i].iter_mut().zip(&zb) {
                    *zj = bj + delta * (*zj - bj);
                }
            }
            let xs: Vec<Vec<f64>> = idx.iter().map(|&i| to_x(b, &st.vertices[i])).collect();
            for (&i, cst) in idx.iter().zip(problem.cost_many(&xs)) {
                st.costs[i] = sane(cst);
            }
        }
        let i = st.best();
        if st.costs[i] < state.cost || !state.cost.is_finite() {
            state.cost = st.costs[i];
            state.x = to_x(b, &st.vertices[i]);
        }
        let zb = &st.vertices[i];
        let fbest = st.costs[i];
        let size = st
            .vertices
            .iter()
            .flat_map(|z| z.iter().zip(zb).map(|(a, q)| (a - q).abs()))
            .fold(0.0, f64::max);
        let spread = st
            .costs
            .iter()
            .map(|f| (f - fbest).abs())
            .fold(0.0, f64::max);
        if size <= self.step_tolerance
            && spread <= self.cost_tolerance * fbest.abs().max(f64::MIN_POSITIVE)
        {
            return Ok(Some(Termination::Spread));
        }
        if size <= self.step_tolerance * 1e-3 {
            return Ok(Some(Termination::StepTolerance));
        }
        Ok(None)
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_problems::*;
    use super::*;

    #[test]
    fn nelder_mead_solves_rosenbrock() {
        let p = Rosenbrock::new(2);
        let r = run_from(&p, NelderMead::default(), vec![-1.2, 1.0], 2000);
        assert!(r.cost < 1e-12, "{r:?}");
        assert!(r.termination.is_converged(), "{r:?}");
    }

    #[test]
    fn nelder_mead_finds_a_minimum_on_the_bound() {
        let p = CostFn(
            Bounds::new(&[("a", 0.0, 1.0), ("b", 0.0, 1.0)]).unwrap(),
            |x: &[f64]| x[0] + (x[1] - 0.25).powi(2),
        );
        let r = run_iterations(&p, NelderMead::default(), 500);
        assert!(r.x[0] < 1e-6 && (r.x[1] - 0.25).abs() < 1e-4, "{r:?}");
    }

    #[test]
    fn tri_folds_onto_the_unit_interval() {
        for (z, t) in [(0.3, 0.3), (1.2, 0.8), (-0.4, 0.4), (2.5, 0.5), (-1.5, 0.5)] {
            assert!((tri(z) - t).abs() < 1e-12, "{z}");
        }
    }
}
