//! A (1+λ) evolution strategy with a given search covariance.

use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

use super::ga::reflect;
use super::{IterState, Problem, Solver, Termination, argmin, sane};
use crate::error::IdentError;
use crate::least_squares::cholesky;
use rand::RngExt as _;

/// (1+λ) evolution strategy (Rechenberg, Schwefel): each generation draws
/// `lambda` candidates `x + σ L z`, `z ~ N(0, I)`, `L Lᵀ = C`, reflected
/// into the bounds, evaluated in one batch; the best replaces `x` if it is
/// better. The step `σ` grows by `expand` after a success and shrinks by
/// `shrink` after a failure (a 1/5th-success-like rule).
///
/// With `C` the inverse of the Gauss–Newton information `JᵀJ` at a
/// least-squares optimum, scaled so that one step raises the smooth part of
/// the cost by a chosen amount, the candidates follow the valley of the
/// cost (long along weakly identified combinations, short along the others):
/// a derivative-free polish for rough objectives. Without `C` the search
/// covariance is `diag(width²)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EvolutionStrategy {
    /// Candidates per generation.
    pub lambda: usize,
    /// Initial step `σ` (a multiple of `L`).
    pub sigma: f64,
    /// Search covariance `C`, row-major `n × n`, symmetric positive definite.
    pub covariance: Option<Vec<f64>>,
    /// Step factor after a successful generation (`> 1`).
    pub expand: f64,
    /// Step factor after a failed generation (`< 1`).
    pub shrink: f64,
    /// [`Termination::StepTolerance`] when `σ` falls below this.
    pub min_sigma: f64,
    /// Seed.
    pub seed: u64,
}

/// The state of an evolution-strategy run.
#[derive(Debug, Clone)]
pub struct EsState {
    chol: Vec<f64>,
    sigma: f64,
    rng: ChaCha8Rng,
}

impl EsState {
    /// The current step `σ`.
    pub fn sigma(&self) -> f64 {
        self.sigma
    }
}

impl Default for EvolutionStrategy {
    /// λ = 8, σ = 0.05 (of the widths, without a covariance), ×1.25 / ×0.85,
    /// σ at least 1e-6 of its start.
    fn default() -> Self {
        EvolutionStrategy {
            lambda: 8,
            sigma: 0.05,
            covariance: None,
            expand: 1.25,
            shrink: 0.85,
            min_sigma: 1e-6,
            seed: 0,
        }
    }
}

impl<P: Problem + ?Sized> Solver<P> for EvolutionStrategy {
    type State = EsState;

    fn name(&self) -> &'static str {
        "es"
    }

    fn init(&self, problem: &P, start: Option<&[f64]>) -> Result<(EsState, IterState), IdentError> {
        let b = problem.bounds();
        let n = b.dimension();
        if self.lambda == 0 {
            return Err(IdentError::setting("es.lambda", 0, "must be at least 1"));
        }
        if !(self.sigma > 0.0 && self.sigma.is_finite()) {
            return Err(IdentError::setting(
                "es.sigma",
                self.sigma,
                "must be positive",
            ));
        }
        let c = match &self.covariance {
            Some(c) => {
                if c.len() != n * n {
                    return Err(IdentError::setting(
                        "es.covariance",
                        c.len(),
                        format!("needs {} entries", n * n),
                    ));
                }
                c.clone()
            }
            None => {
                let mut c = vec![0.0; n * n];
                for i in 0..n {
                    c[i * n + i] = b.width(i) * b.width(i);
                }
                c
            }
        };
        let Some(l) = cholesky(&c, n) else {
            return Err(IdentError::setting(
                "es.covariance",
                "matrix",
                "must be symmetric positive definite",
            ));
        };
        let x = start.map_or_else(|| b.center(), <[f64]>::to_vec);
        let cost = problem.cost(&x);
        Ok((
            EsState {
                chol: l,
                sigma: self.sigma,
                rng: ispkit_data::seed::rng(self.seed),
            },
            IterState { x, cost },
        ))
    }

    fn next_iter(
        &self,
        problem: &P,
        st: &mut EsState,
        state: &mut IterState,
    ) -> Result<Option<Termination>, IdentError> {
        let b = problem.bounds();
        let n = b.dimension();
        let rng = &mut st.rng;
        let mut cands = Vec::with_capacity(self.lambda);
        for _ in 0..self.lambda {
            let z: Vec<f64> = (0..n).map(|_| rng.sample(StandardNormal)).collect();
            let x: Vec<f64> = (0..n)
                .map(|i| {
                    let d: f64 = (0..=i).map(|k| st.chol[i * n + k] * z[k]).sum();
                    reflect(state.x[i] + st.sigma * d, b.lower()[i], b.upper()[i])
                })
                .collect();
            cands.push(x);
        }
        let costs = problem.cost_many(&cands);
        let i = argmin(&costs);
        if sane(costs[i]) < sane(state.cost) {
            state.cost = costs[i];
            state.x = cands.swap_remove(i);
            st.sigma *= self.expand;
        } else {
            st.sigma *= self.shrink;
        }
        if st.sigma < self.min_sigma * self.sigma {
            return Ok(Some(Termination::StepTolerance));
        }
        Ok(None)
    }
}

#[cfg(test)]
mod tests {
    use super::super::Executor;
    use super::super::test_problems::*;
    use super::*;

    /// Asserts that `e` refuses the setting `name` of value `value` by `rule`.
    #[track_caller]
    fn assert_invalid_setting(e: &IdentError, name: &str, value: &str, rule: &str) {
        match e {
            IdentError::InvalidSetting {
                name: n,
                value: v,
                rule: r,
            } => {
                assert_eq!(n, name);
                assert_eq!(v, value);
                assert_eq!(r, rule);
            }
            other => panic!("expected InvalidSetting, got {other:?}"),
        }
    }

    #[test]
    fn es_minimizes_rosenbrock_and_is_thread_independent() {
        let p = Rosenbrock::new(2);
        let es = EvolutionStrategy {
            seed: 4,
            sigma: 0.02,
            ..Default::default()
        };
        let (a, b) = on_one_and_two_threads(|| run_from(&p, es.clone(), vec![0.0, 0.0], 1500));
        assert!(a.cost < 1e-4, "{a:?}");
        assert_same_bits(&a, &b);
    }

    #[test]
    fn es_refuses_a_bad_covariance() {
        let p = Rosenbrock::new(2);
        let es = EvolutionStrategy {
            covariance: Some(vec![1.0, 2.0, 2.0, 1.0]),
            ..Default::default()
        };
        // [[1, 2], [2, 1]] has eigenvalues 3 and -1: not positive definite,
        // refused before any evaluation, naming the setting.
        let e = Executor::new(&p, es).run().unwrap_err();
        assert_invalid_setting(
            &e,
            "es.covariance",
            "matrix",
            "must be symmetric positive definite",
        );
        // A covariance of the wrong size names the size it needs.
        let es = EvolutionStrategy {
            covariance: Some(vec![1.0, 0.0, 1.0]),
            ..Default::default()
        };
        let e = Executor::new(&p, es).run().unwrap_err();
        assert_invalid_setting(&e, "es.covariance", "3", "needs 4 entries");
    }
}
