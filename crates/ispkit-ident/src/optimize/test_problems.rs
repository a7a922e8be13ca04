use super::*;

/// Rosenbrock in `d` dimensions on [-2, 2]^d, minimum 0 at (1, ..., 1).
pub struct Rosenbrock(pub Bounds);

impl Rosenbrock {
    pub fn new(d: usize) -> Self {
        let spec: Vec<(String, f64, f64)> = (0..d).map(|i| (format!("x{i}"), -2.0, 2.0)).collect();
        Rosenbrock(Bounds::new(&spec).unwrap())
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
pub struct Rastrigin(pub Bounds);

impl Rastrigin {
    pub fn new(d: usize) -> Self {
        let spec: Vec<(String, f64, f64)> =
            (0..d).map(|i| (format!("x{i}"), -5.12, 5.12)).collect();
        Rastrigin(Bounds::new(&spec).unwrap())
    }
}

impl Problem for Rastrigin {
    fn bounds(&self) -> &Bounds {
        &self.0
    }
    fn cost(&self, x: &[f64]) -> f64 {
        assert!(self.0.contains(x), "outside the bounds: {x:?}");
        x.iter()
            .map(|v| {
                let z = v - 0.5;
                z * z - 10.0 * (std::f64::consts::TAU * z).cos() + 10.0
            })
            .sum()
    }
}

pub fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}
