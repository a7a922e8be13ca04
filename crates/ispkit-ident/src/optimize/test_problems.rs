use super::*;

/// `d` parameters `x0, x1, ...`, each on `[lo, hi]`.
pub fn cube(d: usize, lo: f64, hi: f64) -> Bounds {
    let spec: Vec<(String, f64, f64)> = (0..d).map(|i| (format!("x{i}"), lo, hi)).collect();
    Bounds::new(&spec).unwrap()
}

/// A problem whose cost is a function of the point; every point it is
/// asked about must lie in its bounds.
pub struct CostFn<F>(pub Bounds, pub F);

impl<F: Fn(&[f64]) -> f64 + Sync> Problem for CostFn<F> {
    fn bounds(&self) -> &Bounds {
        &self.0
    }
    fn cost(&self, x: &[f64]) -> f64 {
        assert!(self.0.contains(x), "outside the bounds: {x:?}");
        (self.1)(x)
    }
}

/// Rosenbrock in `d` dimensions on [-2, 2]^d, minimum 0 at (1, ..., 1).
pub struct Rosenbrock(pub Bounds);

impl Rosenbrock {
    pub fn new(d: usize) -> Self {
        Rosenbrock(cube(d, -2.0, 2.0))
    }
}

impl Problem for Rosenbrock {
    fn bounds(&self) -> &Bounds {
        &self.0
    }
    fn cost(&self, x: &[f64]) -> f64 {
        assert!(self.0.contains(x), "outside the bounds: {x:?}");
        x.windows(2)
            .map(|w| 100.0 * (w[1] - w[0] * w[0]).powi(2) + (1.0 - w[0]).powi(2))
            .sum()
    }
}

impl LeastSquaresProblem for Rosenbrock {
    fn residual_count(&self) -> usize {
        2 * (self.0.dimension() - 1)
    }
    fn residuals(&self, x: &[f64], out: &mut [f64]) {
        for (i, w) in x.windows(2).enumerate() {
            out[2 * i] = 10.0 * (w[1] - w[0] * w[0]);
            out[2 * i + 1] = 1.0 - w[0];
        }
    }
}

/// Rastrigin on [-5.12, 5.12]^d shifted to have its minimum 0 at (0.5, ...).
pub type Rastrigin = CostFn<fn(&[f64]) -> f64>;

impl Rastrigin {
    pub fn new(d: usize) -> Self {
        CostFn(cube(d, -5.12, 5.12), rastrigin)
    }
}

fn rastrigin(x: &[f64]) -> f64 {
    x.iter()
        .map(|v| {
            let z = v - 0.5;
            z * z - 10.0 * (std::f64::consts::TAU * z).cos() + 10.0
        })
        .sum()
}

pub fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

/// Runs `run` on a pool of one thread and on one of two: both results.
pub fn on_one_and_two_threads<T: Send>(run: impl Fn() -> T + Sync) -> (T, T) {
    (in_pool(1, &run), in_pool(2, &run))
}

/// Asserts that two runs found the same point and cost, to the bit.
#[track_caller]
pub fn assert_same_bits(a: &OptimResult, b: &OptimResult) {
    assert_eq!(a.cost.to_bits(), b.cost.to_bits());
    assert_eq!(a.x, b.x);
}

/// Runs `solver` on `problem` for `iterations` from the solver's own start.
pub fn run_iterations<'a, P, S>(problem: &'a P, solver: S, iterations: u64) -> OptimResult
where
    P: Problem + ?Sized,
    S: Solver<Counting<'a, P>>,
{
    Executor::new(problem, solver)
        .budget(Budget::iterations(iterations))
        .run()
        .unwrap()
}

/// Runs `solver` on `problem` for `iterations` from `start`.
pub fn run_from<'a, P, S>(
    problem: &'a P,
    solver: S,
    start: Vec<f64>,
    iterations: u64,
) -> OptimResult
where
    P: Problem + ?Sized,
    S: Solver<Counting<'a, P>>,
{
    Executor::new(problem, solver)
        .start(start)
        .budget(Budget::iterations(iterations))
        .run()
        .unwrap()
}
