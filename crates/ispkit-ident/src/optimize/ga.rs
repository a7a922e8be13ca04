//! Real-coded genetic algorithm, the paper's identification method
//! (Section II.A: "GA ... minimizes the RMSE"; Section IV.C, Table I).

use rand::RngExt as _;
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

use super::{
    Bounds, Generation, IterState, Problem, Solver, Termination, argmin, initial_population, sane,
};
use crate::error::IdentError;

/// Crossover of two parents.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Crossover {
    /// Simulated binary crossover (Deb & Agrawal 1995), bounded form:
    /// children spread around the parents with distribution index `eta`
    /// (larger: closer to the parents), never outside the bounds.
    Sbx {
        /// Distribution index, `> 0` (typically 2 to 20).
        eta: f64,
    },
    /// Blend crossover BLX-α: each child gene uniform in the parents'
    /// interval widened by `alpha` times its length on each side, clipped to
    /// the bounds.
    Blend {
        /// Widening `alpha >= 0` (0.5 is common).
        alpha: f64,
    },
}

/// Mutation of one gene.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Mutation {
    /// Polynomial mutation (Deb 2001), bounded form, distribution index `eta`.
    Polynomial {
        /// Distribution index, `> 0` (typically 20).
        eta: f64,
    },
    /// Gaussian mutation with std `sigma` × the bounds' width, reflected at
    /// the bounds.
    Gaussian {
        /// Relative std, `> 0`.
        sigma: f64,
    },
}

/// A generational real-coded GA with elitism.
///
/// Each generation keeps the `elitism` best individuals and fills the rest
/// of the population with children: parents by tournament selection (the
/// best of `tournament` uniformly drawn individuals), crossover with
/// probability `crossover_probability`, each gene then mutated with
/// probability `mutation_probability` (default `1/n`). Every individual of
/// every generation lies inside the bounds: both operators are bounded, and
/// each child is clamped as a last guard against rounding.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GeneticAlgorithm {
    /// Population size; 0 chooses `max(20, 10 n)`.
    pub population: usize,
    /// Tournament size, at least 1 (1 is random selection).
    pub tournament: usize,
    /// Crossover operator.
    pub crossover: Crossover,
    /// Probability that a pair of parents is crossed (else copied).
    pub crossover_probability: f64,
    /// Mutation operator.
    pub mutation: Mutation,
    /// Per-gene mutation probability; `None` is `1/n`.
    pub mutation_probability: Option<f64>,
    /// Number of best individuals carried over unchanged.
    pub elitism: usize,
    /// Stop ([`Termination::Stalled`]) when the best cost has not improved
    /// for this many generations; 0 never stalls.
    pub stall_generations: u64,
    /// Seed of every random draw.
    pub seed: u64,
}

/// The state of a GA run: its current generation, and the generations
/// since the best cost last improved.
#[derive(Debug, Clone)]
pub struct GaState {
    generation: Generation,
    stall: u64,
}

impl GaState {
    /// The population and its costs.
    pub fn population(&self) -> (&[Vec<f64>], &[f64]) {
        self.generation.population()
    }
}

impl Default for GeneticAlgorithm {
    /// Tournament of 2, SBX with eta 15 at probability 0.9, polynomial
    /// mutation with eta 20 at 1/n, 2 elites, stall after 50 generations.
    fn default() -> Self {
        GeneticAlgorithm {
            population: 0,
            tournament: 2,
            crossover: Crossover::Sbx { eta: 15.0 },
            crossover_probability: 0.9,
            mutation: Mutation::Polynomial { eta: 20.0 },
            mutation_probability: None,
            elitism: 2,
            stall_generations: 50,
            seed: 0,
        }
    }
}

impl GeneticAlgorithm {
    /// The population size used for `n` parameters.
    pub fn population_for(&self, n: usize) -> usize {
        if self.population == 0 {
            (10 * n).max(20)
        } else {
            self.population.max(2)
        }
    }

    fn validate(&self, np: usize) -> Result<(), IdentError> {
        if self.tournament == 0 {
            return Err(IdentError::setting(
                "ga.tournament",
                0,
                "must be at least 1",
            ));
        }
        if self.elitism >= np {
            return Err(IdentError::setting(
                "ga.elitism",
                self.elitism,
                format!("must be below the population size {np}"),
            ));
        }
        if !(0.0..=1.0).contains(&self.crossover_probability) {
            return Err(IdentError::setting(
                "ga.crossover_probability",
                self.crossover_probability,
                "must be in [0, 1]",
            ));
        }
        if let Some(p) = self.mutation_probability
            && !(0.0..=1.0).contains(&p)
        {
            return Err(IdentError::setting(
                "ga.mutation_probability",
                p,
                "must be in [0, 1]",
            ));
        }
        match self.crossover {
            Crossover::Sbx { eta } if !(eta > 0.0 && eta.is_finite()) => {
                return Err(IdentError::setting(
                    "ga.crossover.eta",
                    eta,
                    "must be positive",
                ));
            }
            Crossover::Blend { alpha } if !(alpha >= 0.0 && alpha.is_finite()) => {
                return Err(IdentError::setting(
                    "ga.crossover.alpha",
                    alpha,
                    "must be >= 0",
                ));
            }
            _ => {}
        }
        match self.mutation {
            Mutation::Polynomial { eta } if !(eta > 0.0 && eta.is_finite()) => Err(
                IdentError::setting("ga.mutation.eta", eta, "must be positive"),
            ),
            Mutation::Gaussian { sigma } if !(sigma > 0.0 && sigma.is_finite()) => Err(
                IdentError::setting("ga.mutation.sigma", sigma, "must be positive"),
            ),
            _ => Ok(()),
        }
    }

    fn tournament_pick(&self, costs: &[f64], rng: &mut ChaCha8Rng) -> usize {
        let np = costs.len();
        let mut best = rng.random_range(0..np);
        for _ in 1..self.tournament {
            let c = rng.random_range(0..np);
            if sane(costs[c]) < sane(costs[best]) {
                best = c;
            }
        }
        best
    }
}

/// Bounded SBX of one gene pair (Deb & Agrawal 1995; the NSGA-II form).
fn sbx_gene(x1: f64, x2: f64, lo: f64, hi: f64, eta: f64, rng: &mut ChaCha8Rng) -> (f64, f64) {
    if (x1 - x2).abs() <= 1e-14 * (hi - lo) {
        return (x1, x2);
    }
    let (y1, y2) = if x1 < x2 { (x1, x2) } else { (x2, x1) };
    let u: f64 = rng.random();
    let e1 = 1.0 / (eta + 1.0);
    let betaq = |beta: f64| {
        let alpha = 2.0 - beta.powf(-(eta + 1.0));
        if u <= 1.0 / alpha {
            (u * alpha).powf(e1)
        } else {
            (1.0 / (2.0 - u * alpha)).powf(e1)
        }
    };
    let b1 = betaq(1.0 + 2.0 * (y1 - lo) / (y2 - y1));
    let c1 = 0.5 * ((y1 + y2) - b1 * (y2 - y1));
    let b2 = betaq(1.0 + 2.0 * (hi - y2) / (y2 - y1));
    let c2 = 0.5 * ((y1 + y2) + b2 * (y2 - y1));
    let (c1, c2) = (c1.max(lo).min(hi), c2.max(lo).min(hi));
    if rng.random::<f64>() < 0.5 {
        (c2, c1)
    } else {
        (c1, c2)
    }
}

/// Bounded polynomial mutation of one gene (Deb 2001).
fn polynomial_gene(y: f64, lo: f64, hi: f64, eta: f64, rng: &mut ChaCha8Rng) -> f64 {
    let w = hi - lo;
    let d1 = (y - lo) / w;
    let d2 = (hi - y) / w;
    let u: f64 = rng.random();
    let p = 1.0 / (eta + 1.0);
    let dq = if u < 0.5 {
        let v = 2.0 * u + (1.0 - 2.0 * u) * (1.0 - d1).powf(eta + 1.0);
        v.powf(p) - 1.0
    } else {
        let v = 2.0 * (1.0 - u) + 2.0 * (u - 0.5) * (1.0 - d2).powf(eta + 1.0);
        1.0 - v.powf(p)
    };
    (y + dq * w).max(lo).min(hi)
}

/// Reflects `x` into `[lo, hi]` (any distance).
pub(crate) fn reflect(x: f64, lo: f64, hi: f64) -> f64 {
    let w = hi - lo;
    let z = ((x - lo) / w).rem_euclid(2.0);
    let t = if z <= 1.0 { z } else { 2.0 - z };
    (lo + t * w).max(lo).min(hi)
}

fn clamp_all(b: &Bounds, x: &mut [f64]) {
    b.clamp(x);
}

impl<P: Problem + ?Sized> Solver<P> for GeneticAlgorithm {
    type State = GaState;

    fn name(&self) -> &'static str {
        "ga"
    }

    fn init(&self, problem: &P, start: Option<&[f64]>) -> Result<(GaState, IterState), IdentError> {
        let b = problem.bounds();
        let np = self.population_for(b.dimension());
        self.validate(np)?;
        let (generation, best) = initial_population(problem, np, self.seed, start);
        Ok((
            GaState {
                generation,
                stall: 0,
            },
            best,
        ))
    }

    fn next_iter(
        &self,
        problem: &P,
        st: &mut GaState,
        state: &mut IterState,
    ) -> Result<Option<Termination>, IdentError> {
        let g = &mut st.generation;
        let b = problem.bounds();
        let d = b.dimension();
        let np = g.pop.len();
        let mut rng = g.rng.clone();
        let pm = self.mutation_probability.unwrap_or(1.0 / d as f64);
        // Elites: the best `elitism`, ties by index.
        let mut order: Vec<usize> = (0..np).collect();
        order.sort_by(|&i, &j| {
            sane(g.costs[i])
                .total_cmp(&sane(g.costs[j]))
                .then(i.cmp(&j))
        });
        let n_children = np - self.elitism;
        let mut children: Vec<Vec<f64>> = Vec::with_capacity(n_children + 1);
        while children.len() < n_children {
            let p1 = self.tournament_pick(&g.costs, &mut rng);
            let p2 = self.tournament_pick(&g.costs, &mut rng);
            let (mut c1, mut c2) = (g.pop[p1].clone(), g.pop[p2].clone());
            if rng.random::<f64>() < self.crossover_probability {
                for j in 0..d {
                    let (lo, hi) = (b.lower()[j], b.upper()[j]);
                    match self.crossover {
                        Crossover::Sbx { eta } => {
                            if rng.random::<f64>() < 0.5 {
                                let (a, bb) = sbx_gene(c1[j], c2[j], lo, hi, eta, &mut rng);
                                c1[j] = a;
                                c2[j] = bb;
                            }
                        }
                        Crossover::Blend { alpha } => {
                            let (x1, x2) = (c1[j].min(c2[j]), c1[j].max(c2[j]));
                            let ext = alpha * (x2 - x1);
                            let (a, bb) = ((x1 - ext).max(lo), (x2 + ext).min(hi));
                            c1[j] = a + (bb - a) * rng.random::<f64>();
                            c2[j] = a + (bb - a) * rng.random::<f64>();
                        }
                    }
                }
            }
            for c in [&mut c1, &mut c2] {
                for (j, cj) in c.iter_mut().enumerate() {
                    if rng.random::<f64>() < pm {
                        let (lo, hi) = (b.lower()[j], b.upper()[j]);
                        *cj = match self.mutation {
                            Mutation::Polynomial { eta } => {
                                polynomial_gene(*cj, lo, hi, eta, &mut rng)
                            }
                            Mutation::Gaussian { sigma } => {
                                let z: f64 = rng.sample(StandardNormal);
                                reflect(*cj + sigma * (hi - lo) * z, lo, hi)
                            }
                        };
                    }
                }
                clamp_all(b, c);
            }
            children.push(c1);
            if children.len() < n_children {
                children.push(c2);
            }
        }
        let child_costs = problem.cost_many(&children);
        let mut pop = Vec::with_capacity(np);
        let mut costs = Vec::with_capacity(np);
        for &i in order.iter().take(self.elitism) {
            pop.push(g.pop[i].clone());
            costs.push(g.costs[i]);
        }
        pop.extend(children);
        costs.extend(child_costs);
        g.pop = pop;
        g.costs = costs;
        g.rng = rng;
        let i = argmin(&g.costs);
        if sane(g.costs[i]) < sane(state.cost) {
            state.x = g.pop[i].clone();
            state.cost = g.costs[i];
            st.stall = 0;
        } else {
            st.stall += 1;
        }
        if self.stall_generations > 0 && st.stall >= self.stall_generations {
            return Ok(Some(Termination::Stalled));
        }
        Ok(None)
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_problems::*;
    use super::super::{Budget, Executor};
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn ga_finds_the_rastrigin_minimum() {
        let p = Rastrigin::new(2);
        let ga = GeneticAlgorithm {
            seed: 5,
            stall_generations: 0,
            ..Default::default()
        };
        let r = run_iterations(&p, ga, 300);
        assert!(r.cost < 1e-3, "{r:?}");
    }

    #[test]
    fn ga_with_blend_and_gaussian_converges_on_a_bowl() {
        let p = CostFn(
            Bounds::new(&[("a", 0.0, 1.0), ("b", 0.0, 1.0), ("c", 0.0, 1.0)]).unwrap(),
            |x: &[f64]| x.iter().map(|v| (v - 0.3) * (v - 0.3)).sum(),
        );
        let ga = GeneticAlgorithm {
            crossover: Crossover::Blend { alpha: 0.5 },
            mutation: Mutation::Gaussian { sigma: 0.05 },
            seed: 2,
            ..Default::default()
        };
        let r = run_iterations(&p, ga, 200);
        assert!(r.cost < 1e-5, "{r:?}");
    }

    #[test]
    fn ga_is_identical_for_any_thread_count_and_elitism_never_loses_the_best() {
        let p = Rastrigin::new(3);
        let run = || {
            let mut best = Vec::new();
            let r = Executor::new(
                &p,
                GeneticAlgorithm {
                    seed: 11,
                    ..Default::default()
                },
            )
            .budget(Budget::iterations(30))
            .observe(1, |pr: &super::super::Progress<'_>| {
                best.push(pr.cost);
                super::super::Control::Continue
            })
            .run()
            .unwrap();
            (r, best)
        };
        let ((a, best), (b, _)) = on_one_and_two_threads(run);
        assert_same_bits(&a, &b);
        assert!(best.windows(2).all(|w| w[1] <= w[0]));
    }

    proptest! {
        #[test]
        fn operators_stay_in_bounds(
            x1 in -3.0..7.0f64, x2 in -3.0..7.0f64, seed in 0u64..1000,
            eta in 0.5..30.0f64, far in -100.0..100.0f64,
        ) {
            let (lo, hi) = (-3.0, 7.0);
            let mut rng = ispkit_data::seed::rng(seed);
            let (c1, c2) = sbx_gene(x1, x2, lo, hi, eta, &mut rng);
            prop_assert!((lo..=hi).contains(&c1) && (lo..=hi).contains(&c2));
            let m = polynomial_gene(x1, lo, hi, eta, &mut rng);
            prop_assert!((lo..=hi).contains(&m));
            let r = reflect(far, lo, hi);
            prop_assert!((lo..=hi).contains(&r));
        }
    }
}
