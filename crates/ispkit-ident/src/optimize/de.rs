//! Differential evolution (Storn & Price 1997).

use rand::RngExt as _;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::{
    Generation, IterState, Problem, Solver, Termination, argmin, initial_population, sane,
};
use crate::error::IdentError;

/// How a mutant vector is built.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum DeStrategy {
    /// `v = x_r1 + F (x_r2 - x_r3)`, binomial crossover: robust, explores.
    #[default]
    Rand1Bin,
    /// `v = x_i + F (x_best - x_i) + F (x_r1 - x_r2)`, binomial crossover:
    /// converges faster, explores less.
    CurrentToBest1Bin,
}

/// Differential evolution with binomial crossover and greedy one-to-one
/// selection, synchronous (a whole generation of trials is evaluated in one
/// [`Problem::cost_many`] batch, then selected).
///
/// Bound handling: a trial coordinate outside the box is replaced by a
/// uniform draw between the target's coordinate and the violated bound, so
/// every trial lies inside the bounds without piling up on them.
///
/// The initial population is a Latin hypercube over the bounds; a start
/// point, if given, replaces its first member.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DifferentialEvolution {
    /// Population size; 0 chooses `max(10, 8 n)` for `n` parameters.
    pub population: usize,
    /// Differential weight `F`, in `(0, 2]`.
    pub weight: f64,
    /// Dither: when set, `F` is drawn uniformly in `[weight, dither]` per
    /// generation (a known help against stagnation).
    pub dither: Option<f64>,
    /// Crossover probability `CR`, in `[0, 1]`.
    pub crossover: f64,
    /// Mutation strategy.
    pub strategy: DeStrategy,
    /// Converged when the population's cost spread (std) is at most
    /// `tolerance` × |mean cost| (scipy's rule).
    pub tolerance: f64,
    /// Seed of every random draw.
    pub seed: u64,
}

/// The state of a differential-evolution run: its current generation.
pub type DeState = Generation;

impl Default for DifferentialEvolution {
    /// rand/1/bin, F = 0.5 dithered to 1.0, CR = 0.9, automatic population,
    /// tolerance 1e-6, seed 0.
    fn default() -> Self {
        DifferentialEvolution {
            population: 0,
            weight: 0.5,
            dither: Some(1.0),
            crossover: 0.9,
            strategy: DeStrategy::Rand1Bin,
            tolerance: 1e-6,
            seed: 0,
        }
    }
}

impl DifferentialEvolution {
    /// The population size used for `n` parameters.
    pub fn population_for(&self, n: usize) -> usize {
        if self.population == 0 {
            (8 * n).max(10)
        } else {
            self.population.max(4)
        }
    }

    fn validate(&self) -> Result<(), IdentError> {
        if !(self.weight > 0.0 && self.weight <= 2.0) {
            return Err(IdentError::setting(
                "de.weight",
                self.weight,
                "must be in (0, 2]",
            ));
        }
        if let Some(d) = self.dither
            && !(d >= self.weight && d <= 2.0)
        {
            return Err(IdentError::setting(
                "de.dither",
                d,
                "must be in [weight, 2]",
            ));
        }
        if !(0.0..=1.0).contains(&self.crossover) {
            return Err(IdentError::setting(
                "de.crossover",
                self.crossover,
                "must be in [0, 1]",
            ));
        }
        if self.tolerance.is_nan() || self.tolerance < 0.0 {
            return Err(IdentError::setting(
                "de.tolerance",
                self.tolerance,
                "must be >= 0",
            ));
        }
        Ok(())
    }
}

impl<P: Problem + ?Sized> Solver<P> for DifferentialEvolution {
    type State = DeState;

    fn name(&self) -> &'static str {
        "de"
    }

    fn init(&self, problem: &P, start: Option<&[f64]>) -> Result<(DeState, IterState), IdentError> {
        self.validate()?;
        let b = problem.bounds();
        let np = self.population_for(b.dimension());
        Ok(initial_population(problem, np, self.seed, start))
    }

    fn next_iter(
        &self,
        problem: &P,
        st: &mut DeState,
        state: &mut IterState,
    ) -> Result<Option<Termination>, IdentError> {
        let b = problem.bounds();
        let d = b.dimension();
        let np = st.pop.len();
        let rng = &mut st.rng;
        let f = match self.dither {
            Some(hi) => self.weight + (hi - self.weight) * rng.random::<f64>(),
            None => self.weight,
        };
        let best = argmin(&st.costs);
        let mut trials = Vec::with_capacity(np);
        for i in 0..np {
            let pick = |rng: &mut ChaCha8Rng, avoid: &[usize]| loop {
                let r = rng.random_range(0..np);
                if !avoid.contains(&r) {
                    break r;
                }
            };
            let r1 = pick(rng, &[i]);
            let r2 = pick(rng, &[i, r1]);
            let r3 = pick(rng, &[i, r1, r2]);
            let (x, p1, p2, p3, pb) = (
                &st.pop[i],
                &st.pop[r1],
                &st.pop[r2],
                &st.pop[r3],
                &st.pop[best],
            );
            let jrand = rng.random_range(0..d);
            let mut t = x.clone();
            for j in 0..d {
                if j == jrand || rng.random::<f64>() < self.crossover {
                    let v = match self.strategy {
                        DeStrategy::Rand1Bin => p1[j] + f * (p2[j] - p3[j]),
                        DeStrategy::CurrentToBest1Bin => {
                            x[j] + f * (pb[j] - x[j]) + f * (p1[j] - p2[j])
                        }
                    };
                    let (lo, hi) = (b.lower()[j], b.upper()[j]);
                    t[j] = if v < lo {
                        lo + (x[j] - lo) * rng.random::<f64>()
                    } else if v > hi {
                        hi - (hi - x[j]) * rng.random::<f64>()
                    } else {
                        v
                    };
                }
            }
            b.clamp(&mut t);
            trials.push(t);
        }
        let tc = problem.cost_many(&trials);
        for (i, (t, c)) in trials.into_iter().zip(tc).enumerate() {
            if sane(c) <= sane(st.costs[i]) {
                st.pop[i] = t;
                st.costs[i] = c;
            }
        }
        let i = argmin(&st.costs);
        state.x = st.pop[i].clone();
        state.cost = st.costs[i];
        // Convergence: relative spread of the (finite) costs.
        if st.costs.iter().all(|c| c.is_finite()) {
            let n = np as f64;
            let mean = st.costs.iter().sum::<f64>() / n;
            let sd = (st
                .costs
                .iter()
                .map(|c| (c - mean) * (c - mean))
                .sum::<f64>()
                / n)
                .sqrt();
            if sd <= self.tolerance * mean.abs() {
                return Ok(Some(Termination::Spread));
            }
        }
        Ok(None)
    }
}

#[cfg(test)]
mod tests {
    use super::super::Executor;
    use super::super::test_problems::*;
    use super::*;

    #[test]
    fn de_finds_the_rastrigin_minimum() {
        let p = Rastrigin::new(3);
        let de = DifferentialEvolution {
            seed: 3,
            ..Default::default()
        };
        let r = run_iterations(&p, de, 300);
        assert!(r.cost < 1e-6, "{r:?}");
        for v in &r.x {
            assert!((v - 0.5).abs() < 1e-3);
        }
    }

    #[test]
    fn de_current_to_best_on_rosenbrock() {
        let p = Rosenbrock::new(2);
        let de = DifferentialEvolution {
            strategy: DeStrategy::CurrentToBest1Bin,
            seed: 1,
            tolerance: 0.0,
            ..Default::default()
        };
        let r = run_iterations(&p, de, 400);
        assert!(r.cost < 1e-8, "{r:?}");
    }

    #[test]
    fn de_is_identical_for_any_thread_count() {
        let p = Rastrigin::new(4);
        let de = DifferentialEvolution {
            seed: 9,
            ..Default::default()
        };
        let (a, b) = on_one_and_two_threads(|| run_iterations(&p, de.clone(), 40));
        assert_same_bits(&a, &b);
        assert_eq!(a.evaluations, b.evaluations);
    }

    #[test]
    fn de_rejects_bad_settings() {
        let p = Rastrigin::new(2);
        let e = Executor::new(
            &p,
            DifferentialEvolution {
                crossover: 1.5,
                ..Default::default()
            },
        )
        .run()
        .unwrap_err();
        assert!(e.to_string().contains("de.crossover"), "{e}");
    }
}
