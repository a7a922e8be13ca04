//! Bounded optimization in the shape of argmin: a [`Problem`] (bounded
//! parameter vector → cost), solvers as structs of settings implementing
//! [`Solver`], and an [`Executor`] that runs a solver within a [`Budget`],
//! counts evaluations, calls [`Observer`]s and returns an [`OptimResult`]
//! with its [`Termination`] reason.
//!
//! Solvers:
//! - [`GeneticAlgorithm`]: real-coded GA, the paper's method (Section II.A,
//!   Section IV.C): tournament selection, SBX crossover, polynomial mutation,
//!   elitism.
//! - [`DifferentialEvolution`]: rand/1/bin or current-to-best/1/bin.
//! - [`NelderMead`]: derivative-free local search in reflected coordinates.
//! - [`EvolutionStrategy`]: (1+λ)-ES with a given search covariance, a
//!   derivative-free polish that follows a least-squares valley.
//! - [`LevenbergMarquardt`]: damped Gauss–Newton on a residual vector
//!   ([`LeastSquaresProblem`]), with projection onto the bounds.
//!
//! And root finders without derivatives: [`broyden`] (Broyden's method) for
//! square systems, and [`brent`] (Brent's bracketed method, with the
//! outward search [`bracket_and_solve`]) for one equation, which `ispkit
//! calibrate` uses.
//!
//! # Determinism
//!
//! Every solver is seeded and draws its random numbers in a fixed order on
//! one thread; only the cost evaluations run in parallel
//! ([`Problem::cost_many`] collects the results in input order). The result
//! is therefore bitwise identical for any number of rayon threads, provided
//! the problem's own cost is (the problems of this crate sum their parallel
//! parts in a fixed order).
//!
//! # Bounds
//!
//! Every point a solver evaluates lies inside the bounds: the population
//! solvers construct their trial vectors inside them, Nelder–Mead maps its
//! unbounded coordinates into the box by reflection, Levenberg–Marquardt
//! projects its steps.

mod brent;
mod broyden;
mod de;
mod es;
mod ga;
mod lm;
mod nelder_mead;

use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::IdentError;

pub use brent::{BrentResult, BrentSettings, BrentTermination, bracket_and_solve, brent};
pub use broyden::{BroydenSettings, RootResult, RootTermination, broyden, newton_step};
pub use de::{DeState, DeStrategy, DifferentialEvolution};
pub use es::{EsState, EvolutionStrategy};
pub use ga::{Crossover, GaState, GeneticAlgorithm, Mutation};
pub(crate) use lm::normal_equations as lm_normal_equations;
pub use lm::{JacobianMethod, LevenbergMarquardt, LmState, jacobian};
pub use nelder_mead::NelderMead;
pub use nelder_mead::Simplex;

/// Named box bounds `lower[i] <= x[i] <= upper[i]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Bounds {
    names: Vec<String>,
    lower: Vec<f64>,
    upper: Vec<f64>,
}

impl Bounds {
    /// Bounds from `(name, lower, upper)` triples. Errors unless every
    /// interval is finite with `lower < upper`.
    pub fn new<S: AsRef<str>>(spec: &[(S, f64, f64)]) -> Result<Self, IdentError> {
        let mut b = Bounds {
            names: Vec::with_capacity(spec.len()),
            lower: Vec::with_capacity(spec.len()),
            upper: Vec::with_capacity(spec.len()),
        };
        for (name, lo, hi) in spec {
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(IdentError::InvalidBounds {
                    name: name.as_ref().to_owned(),
                    lower: *lo,
                    upper: *hi,
                });
            }
            b.names.push(name.as_ref().to_owned());
            b.lower.push(*lo);
            b.upper.push(*hi);
        }
        if b.names.is_empty() {
            return Err(IdentError::setting(
                "bounds",
                "[]",
                "at least one parameter is needed",
            ));
        }
        Ok(b)
    }

    /// Bounds known to be valid (crate constants).
    pub(crate) fn trusted(spec: &[(&str, f64, f64)]) -> Self {
        Bounds {
            names: spec.iter().map(|s| s.0.to_owned()).collect(),
            lower: spec.iter().map(|s| s.1).collect(),
            upper: spec.iter().map(|s| s.2).collect(),
        }
    }

    /// Number of parameters.
    pub fn dimension(&self) -> usize {
        self.names.len()
    }

    /// Parameter names.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Lower bounds.
    pub fn lower(&self) -> &[f64] {
        &self.lower
    }

    /// Upper bounds.
    pub fn upper(&self) -> &[f64] {
        &self.upper
    }

    /// `upper[i] - lower[i]`.
    pub fn width(&self, i: usize) -> f64 {
        self.upper[i] - self.lower[i]
    }

    /// Clamps `x` into the box (NaN goes to the lower bound).
    pub fn clamp(&self, x: &mut [f64]) {
        for ((v, lo), hi) in x.iter_mut().zip(&self.lower).zip(&self.upper) {
            *v = if v.is_nan() { *lo } else { v.max(*lo).min(*hi) };
        }
    }

    /// Whether `x` has the right dimension and lies in the box.
    pub fn contains(&self, x: &[f64]) -> bool {
        x.len() == self.dimension()
            && x.iter()
                .zip(&self.lower)
                .zip(&self.upper)
                .all(|((v, lo), hi)| *v >= *lo && *v <= *hi)
    }

    /// Checks a start point: dimension and bounds, naming the parameter.
    pub fn check(&self, x: &[f64]) -> Result<(), IdentError> {
        if x.len() != self.dimension() {
            return Err(IdentError::setting(
                "start",
                format!("{} values", x.len()),
                format!(
                    "needs {} values ({})",
                    self.dimension(),
                    self.names.join(", ")
                ),
            ));
        }
        for (i, v) in x.iter().enumerate() {
            if !(*v >= self.lower[i] && *v <= self.upper[i]) {
                return Err(IdentError::OutOfBounds {
                    name: self.names[i].clone(),
                    value: *v,
                    lower: self.lower[i],
                    upper: self.upper[i],
                });
            }
        }
        Ok(())
    }

    /// The center of the box.
    pub fn center(&self) -> Vec<f64> {
        self.lower
            .iter()
            .zip(&self.upper)
            .map(|(l, u)| 0.5 * (l + u))
            .collect()
    }
}

/// A bounded minimization problem.
///
/// `cost` must be a pure function of `x` (the same bits for the same `x`),
/// which is what makes the solvers' results independent of the thread count.
/// A non-finite cost counts as worse than any finite one.
pub trait Problem: Sync {
    /// The parameter box; solvers evaluate only points inside it.
    fn bounds(&self) -> &Bounds;

    /// The cost at `x` (lower is better).
    fn cost(&self, x: &[f64]) -> f64;

    /// The costs of several points, in order. The default evaluates them in
    /// parallel with rayon; a problem that can simulate a whole population in
    /// one batched pass overrides it.
    fn cost_many(&self, xs: &[Vec<f64>]) -> Vec<f64> {
        xs.par_iter().map(|x| self.cost(x)).collect()
    }
}

/// A problem whose cost is a function of a residual vector, for
/// [`LevenbergMarquardt`] and for Jacobian-based confidence intervals.
pub trait LeastSquaresProblem: Problem {
    /// Length of the residual vector.
    fn residual_count(&self) -> usize;

    /// Writes the residuals at `x` into `out` (length [`residual_count`](Self::residual_count)).
    fn residuals(&self, x: &[f64], out: &mut [f64]);

    /// The cost of a residual vector; must agree with [`Problem::cost`].
    /// The default is the sum of squares.
    fn cost_of_residuals(&self, r: &[f64]) -> f64 {
        r.iter().map(|v| v * v).sum()
    }

    /// Residual vectors of several points, in order (parallel by default).
    fn residuals_many(&self, xs: &[Vec<f64>]) -> Vec<Vec<f64>> {
        xs.par_iter()
            .map(|x| {
                let mut r = vec![0.0; self.residual_count()];
                self.residuals(x, &mut r);
                r
            })
            .collect()
    }
}

/// Counts the evaluations a solver makes of the problem it wraps.
pub struct Counting<'a, P: ?Sized> {
    inner: &'a P,
    evaluations: AtomicU64,
}

impl<'a, P: ?Sized> Counting<'a, P> {
    /// Wraps `inner` with a zero count.
    pub fn new(inner: &'a P) -> Self {
        Counting {
            inner,
            evaluations: AtomicU64::new(0),
        }
    }

    /// Evaluations so far (a residual vector counts as one evaluation).
    pub fn evaluations(&self) -> u64 {
        self.evaluations.load(Ordering::Relaxed)
    }

    fn add(&self, n: usize) {
        self.evaluations.fetch_add(n as u64, Ordering::Relaxed);
    }
}

impl<P: Problem + ?Sized> Problem for Counting<'_, P> {
    fn bounds(&self) -> &Bounds {
        self.inner.bounds()
    }
    fn cost(&self, x: &[f64]) -> f64 {
        self.add(1);
        self.inner.cost(x)
    }
    fn cost_many(&self, xs: &[Vec<f64>]) -> Vec<f64> {
        self.add(xs.len());
        self.inner.cost_many(xs)
    }
}

impl<P: LeastSquaresProblem + ?Sized> LeastSquaresProblem for Counting<'_, P> {
    fn residual_count(&self) -> usize {
        self.inner.residual_count()
    }
    fn residuals(&self, x: &[f64], out: &mut [f64]) {
        self.add(1);
        self.inner.residuals(x, out);
    }
    fn cost_of_residuals(&self, r: &[f64]) -> f64 {
        self.inner.cost_of_residuals(r)
    }
    fn residuals_many(&self, xs: &[Vec<f64>]) -> Vec<Vec<f64>> {
        self.add(xs.len());
        self.inner.residuals_many(xs)
    }
}

/// Why a solver stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Termination {
    /// A closed-form solution (linear least squares): no iterations.
    ClosedForm,
    /// The relative cost decrease of an accepted step fell below the tolerance.
    CostTolerance,
    /// The step (relative to the bounds' width) fell below the tolerance.
    StepTolerance,
    /// No damping found a step that lowers the cost: a (local) minimum to the
    /// resolution of the Jacobian.
    NoImprovement,
    /// The population's (or simplex's) spread of costs fell below the tolerance.
    Spread,
    /// The best cost did not improve over the configured number of iterations.
    Stalled,
    /// The cost reached [`Budget::target_cost`].
    TargetCost,
    /// [`Budget::max_iterations`] reached.
    MaxIterations,
    /// [`Budget::max_evaluations`] reached.
    MaxEvaluations,
    /// An observer asked to stop.
    StoppedByObserver,
}

impl Termination {
    /// Whether the solver stopped because it converged (rather than on a budget).
    pub fn is_converged(self) -> bool {
        matches!(
            self,
            Termination::ClosedForm
                | Termination::CostTolerance
                | Termination::StepTolerance
                | Termination::NoImprovement
                | Termination::Spread
                | Termination::TargetCost
        )
    }
}

/// The limits of a run. Checked after each iteration, so a population solver
/// may exceed `max_evaluations` by at most one generation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Budget {
    /// Most iterations (generations, LM steps, simplex moves).
    pub max_iterations: Option<u64>,
    /// Most cost (or residual-vector) evaluations.
    pub max_evaluations: Option<u64>,
    /// Stop as soon as the best cost is at or below this.
    pub target_cost: Option<f64>,
}

impl Default for Budget {
    /// 1000 iterations, no evaluation limit, no target.
    fn default() -> Self {
        Budget {
            max_iterations: Some(1000),
            max_evaluations: None,
            target_cost: None,
        }
    }
}

impl Budget {
    /// At most `n` evaluations (no iteration limit).
    pub fn evaluations(n: u64) -> Self {
        Budget {
            max_iterations: None,
            max_evaluations: Some(n),
            target_cost: None,
        }
    }

    /// At most `n` iterations.
    pub fn iterations(n: u64) -> Self {
        Budget {
            max_iterations: Some(n),
            max_evaluations: None,
            target_cost: None,
        }
    }
}

/// The state a solver shares with the executor: the best point so far.
#[derive(Debug, Clone, PartialEq)]
pub struct IterState {
    /// Best point found.
    pub x: Vec<f64>,
    /// Its cost.
    pub cost: f64,
}

/// A solver: `init` once, then `next_iter` until it reports a termination or
/// the executor's budget runs out.
///
/// The solver struct holds only settings; what changes during a run lives in
/// its [`State`](Solver::State), so one settings value can drive many runs.
pub trait Solver<P: Problem + ?Sized> {
    /// The solver's own state during a run (population, simplex, damping, ...).
    type State;

    /// A short name for reports (`"de"`, `"ga"`, `"nelder-mead"`, `"lm"`, `"es"`).
    fn name(&self) -> &'static str;

    /// Validates the settings and sets up a run, evaluating the first points;
    /// `start` is an optional start point (inside the bounds).
    fn init(
        &self,
        problem: &P,
        start: Option<&[f64]>,
    ) -> Result<(Self::State, IterState), IdentError>;

    /// One iteration; updates the states and returns `Some(reason)` to stop.
    fn next_iter(
        &self,
        problem: &P,
        solver: &mut Self::State,
        best: &mut IterState,
    ) -> Result<Option<Termination>, IdentError>;
}

/// What an observer sees.
#[derive(Debug, Clone, Copy)]
pub struct Progress<'a> {
    /// Solver name.
    pub solver: &'static str,
    /// Iterations completed.
    pub iteration: u64,
    /// Evaluations so far.
    pub evaluations: u64,
    /// Best cost.
    pub cost: f64,
    /// Best point.
    pub x: &'a [f64],
    /// Wall time since the run started.
    pub elapsed: Duration,
}

/// What an observer asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Control {
    /// Go on.
    Continue,
    /// Stop now ([`Termination::StoppedByObserver`]).
    Stop,
}

/// Called by the executor every `n` iterations (progress bars, logs).
pub trait Observer {
    /// Sees the progress; may stop the run.
    fn observe(&mut self, progress: &Progress<'_>) -> Control;
}

impl<F: FnMut(&Progress<'_>) -> Control> Observer for F {
    fn observe(&mut self, progress: &Progress<'_>) -> Control {
        self(progress)
    }
}

/// The outcome of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OptimResult {
    /// Solver name.
    pub solver: String,
    /// Best point.
    pub x: Vec<f64>,
    /// Its cost.
    pub cost: f64,
    /// Iterations done.
    pub iterations: u64,
    /// Evaluations made.
    pub evaluations: u64,
    /// Why the run stopped.
    pub termination: Termination,
    /// Wall time, s.
    pub seconds: f64,
}

type BoxedObserver<'o> = (u64, Box<dyn Observer + 'o>);

/// Runs a solver on a problem within a budget.
pub struct Executor<'a, 'o, P: ?Sized, S> {
    problem: &'a P,
    solver: S,
    budget: Budget,
    start: Option<Vec<f64>>,
    observers: Vec<BoxedObserver<'o>>,
}

impl<'a, 'o, P: Problem + ?Sized, S> Executor<'a, 'o, P, S>
where
    S: Solver<Counting<'a, P>>,
{
    /// A run of `solver` on `problem` with the default [`Budget`].
    pub fn new(problem: &'a P, solver: S) -> Self {
        Executor {
            problem,
            solver,
            budget: Budget::default(),
            start: None,
            observers: Vec::new(),
        }
    }

    /// Sets the budget.
    pub fn budget(mut self, budget: Budget) -> Self {
        self.budget = budget;
        self
    }

    /// Sets the start point (checked against the bounds by [`run`](Self::run)).
    pub fn start(mut self, x: Vec<f64>) -> Self {
        self.start = Some(x);
        self
    }

    /// Adds an observer called every `every` iterations (and once at the end).
    pub fn observe(mut self, every: u64, observer: impl Observer + 'o) -> Self {
        self.observers.push((every.max(1), Box::new(observer)));
        self
    }

    /// Runs to termination.
    pub fn run(self) -> Result<OptimResult, IdentError> {
        self.run_with_state().map(|(r, _)| r)
    }

    /// Runs to termination and also returns the solver's final state (for
    /// example a population to inspect).
    pub fn run_with_state(mut self) -> Result<(OptimResult, S::State), IdentError> {
        let t0 = Instant::now();
        let counted = Counting::new(self.problem);
        if let Some(s) = &self.start {
            self.problem.bounds().check(s)?;
        }
        let name = self.solver.name();
        let (mut solver_state, mut state) = self.solver.init(&counted, self.start.as_deref())?;
        let mut iteration = 0u64;
        let termination = loop {
            if let Some(t) = self.budget.target_cost
                && state.cost <= t
            {
                break Termination::TargetCost;
            }
            if self.budget.max_iterations.is_some_and(|m| iteration >= m) {
                break Termination::MaxIterations;
            }
            if self
                .budget
                .max_evaluations
                .is_some_and(|m| counted.evaluations() >= m)
            {
                break Termination::MaxEvaluations;
            }
            let done = self
                .solver
                .next_iter(&counted, &mut solver_state, &mut state)?;
            iteration += 1;
            let mut stop = false;
            for (every, obs) in &mut self.observers {
                if iteration.is_multiple_of(*every) {
                    let p = Progress {
                        solver: name,
                        iteration,
                        evaluations: counted.evaluations(),
                        cost: state.cost,
                        x: &state.x,
                        elapsed: t0.elapsed(),
                    };
                    stop |= obs.observe(&p) == Control::Stop;
                }
            }
            if let Some(t) = done {
                break t;
            }
            if stop {
                break Termination::StoppedByObserver;
            }
        };
        let result = OptimResult {
            solver: name.to_owned(),
            x: state.x,
            cost: state.cost,
            iterations: iteration,
            evaluations: counted.evaluations(),
            termination,
            seconds: t0.elapsed().as_secs_f64(),
        };
        Ok((result, solver_state))
    }
}

/// A cost for comparisons: NaN counts as +inf.
#[inline]
pub(crate) fn sane(c: f64) -> f64 {
    if c.is_nan() { f64::INFINITY } else { c }
}

/// Index of the smallest cost (NaN as +inf; the first on ties).
pub(crate) fn argmin(costs: &[f64]) -> usize {
    let mut best = 0;
    for (i, c) in costs.iter().enumerate() {
        if sane(*c) < sane(costs[best]) {
            best = i;
        }
    }
    best
}

/// A seeded Latin hypercube of `n` points in the box.
pub(crate) fn latin_hypercube(
    bounds: &Bounds,
    n: usize,
    rng: &mut impl rand::Rng,
) -> Vec<Vec<f64>> {
    use rand::RngExt as _;
    let d = bounds.dimension();
    let mut pts = vec![vec![0.0; d]; n];
    for j in 0..d {
        let mut perm: Vec<usize> = (0..n).collect();
        for i in (1..n).rev() {
            let k = rng.random_range(0..=i);
            perm.swap(i, k);
        }
        for (i, p) in pts.iter_mut().enumerate() {
            let u = (perm[i] as f64 + rng.random::<f64>()) / n as f64;
            p[j] = bounds.lower()[j] + u * bounds.width(j);
        }
        // Rounding may land on the upper bound plus an ulp.
    }
    for p in &mut pts {
        bounds.clamp(p);
    }
    pts
}

/// A generation of a population method (GA, DE): its members, their costs,
/// and the generator the next generation is drawn from.
#[derive(Debug, Clone)]
pub struct Generation {
    /// The members.
    pub(crate) pop: Vec<Vec<f64>>,
    /// Their costs.
    pub(crate) costs: Vec<f64>,
    /// The generator, to draw the next generations from.
    pub(crate) rng: rand_chacha::ChaCha8Rng,
}

impl Generation {
    /// The members and their costs.
    pub fn population(&self) -> (&[Vec<f64>], &[f64]) {
        (&self.pop, &self.costs)
    }
}

/// A seeded Latin hypercube of `np` members over the problem's bounds, the
/// start (if any) in place of the first, evaluated in one batch: the first
/// generation and its best member.
pub(crate) fn initial_population<P: Problem + ?Sized>(
    problem: &P,
    np: usize,
    seed: u64,
    start: Option<&[f64]>,
) -> (Generation, IterState) {
    let mut rng = ispkit_data::seed::rng(seed);
    let mut pop = latin_hypercube(problem.bounds(), np, &mut rng);
    if let Some(s) = start {
        pop[0] = s.to_vec();
    }
    let costs = problem.cost_many(&pop);
    let i = argmin(&costs);
    let best = IterState {
        x: pop[i].clone(),
        cost: costs[i],
    };
    (Generation { pop, costs, rng }, best)
}

#[cfg(test)]
pub(crate) mod test_problems;

#[cfg(test)]
mod tests;
