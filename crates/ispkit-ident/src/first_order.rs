//! The first-order model of the general controlled process, split by the
//! direction of motion (Section IV.C, eq. (19), Table I):
//!
//! ```text
//! w2(k) = a± w2(k-1) + b± u(k-1)                                  (19)
//! ```
//!
//! `+` when the gimbal moves in the positive direction (`w2(k-1) >= 0`; a
//! sample at exactly 0 counts as positive, as in `ispkit_core`'s
//! sub-movements), `-` otherwise; optionally also split by the half-plane of
//! the gimbal angle (`theta(k-1) <= 0` left). `u` and `w2` in deg/s.
//!
//! The MRAC's settings follow from it (eqs. (5)-(6): `S = s0 = -a1`,
//! `R = r0 = b0` for `B/A = b0/(z + a1)`, and (19) has `a1 = -a`):
//!
//! ```text
//! b0 = sqrt(b+ b-),   s0(0) = sqrt(a+ a-)
//! ```
//!
//! (Table I: b0 = 0.9827, s0(0) = 7.07e-7). With the half-plane split the
//! geometric mean runs over the four classes.
//!
//! # When the geometric mean does not exist
//!
//! The geometric mean of two numbers of one sign keeps that sign (two
//! negative poles give a negative `s0`). When the classes disagree in sign
//! (`a+ a- < 0`, or `b+ b- <= 0`), no geometric mean describes both, and
//! ispkit takes the value of the **pooled fit** (one `a`, `b` over all
//! samples, the least-squares model of the process without the split) and
//! records a warning in the fit. A sign disagreement means the split model
//! is not a small correction of one process, and the pooled model is the
//! best single model of it; a signed mean of magnitudes would invent a
//! process that neither class shows.
//!
//! # Fits
//!
//! [`fit_least_squares`] is closed form (per class, QR); [`fit_ga`] is the
//! paper's GA on the same one-step RMSE, for comparison;
//! [`fit_ga_simulation`] is the paper's GA on the RMSE of the model's own
//! simulated output (the output error: each `w2(k-1)` on the right of (19)
//! is the model's, not the record's), which is what "the RMSE between the
//! model output and measured output" of Section II.A reads as.
//!
//! The two objectives see different processes when the record's input is
//! slow against the loop: the one-step fit finds the loop's one-period
//! pole (`a` near 1, `b` small), while the output error, which only sees
//! the response to the slow components, is flat along `b / (1 - a)` = the
//! loop's static gain and places the pole poorly: its interval says how
//! poorly.

use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::error::{IdentError, check_finite, check_same_length};
use crate::least_squares::{LinearFit, least_squares};
use crate::optimize::{Bounds, Budget, Executor, GeneticAlgorithm, Problem, Termination};
use crate::report::{FitReport, Stage};
use crate::uncertainty::{cluster_covariance, t95};

/// Fewest samples per class.
pub const MIN_CLASS_SAMPLES: usize = 10;

/// How the samples are split.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Split {
    /// One model for all samples (the pooled fit).
    None,
    /// By direction of motion, `+`/`-` (the paper's Table I).
    #[default]
    Direction,
    /// By direction and half-plane: four classes (needs the angle).
    DirectionAndHalfPlane,
}

/// A class of samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Hash)]
#[serde(rename_all = "snake_case")]
pub enum Class {
    /// All samples.
    All,
    /// `w2(k-1) >= 0`.
    Pos,
    /// `w2(k-1) < 0`.
    Neg,
    /// Positive direction, `theta(k-1) <= 0`.
    PosLeft,
    /// Positive direction, `theta(k-1) > 0`.
    PosRight,
    /// Negative direction, left half-plane.
    NegLeft,
    /// Negative direction, right half-plane.
    NegRight,
}

impl Class {
    /// Suffix of the parameter names: `pos`, `neg`, `pos_left`, ...
    pub fn name(self) -> &'static str {
        match self {
            Class::All => "all",
            Class::Pos => "pos",
            Class::Neg => "neg",
            Class::PosLeft => "pos_left",
            Class::PosRight => "pos_right",
            Class::NegLeft => "neg_left",
            Class::NegRight => "neg_right",
        }
    }

    fn describe(self) -> &'static str {
        match self {
            Class::All => "all samples",
            Class::Pos => "samples moving in the positive direction (w2(k-1) >= 0)",
            Class::Neg => "samples moving in the negative direction (w2(k-1) < 0)",
            Class::PosLeft => "samples moving positive in the left half-plane",
            Class::PosRight => "samples moving positive in the right half-plane",
            Class::NegLeft => "samples moving negative in the left half-plane",
            Class::NegRight => "samples moving negative in the right half-plane",
        }
    }

    fn of(split: Split, w_prev: f64, theta_prev: Option<f64>) -> Class {
        let pos = w_prev >= 0.0 || w_prev.is_nan();
        match split {
            Split::None => Class::All,
            Split::Direction => {
                if pos {
                    Class::Pos
                } else {
                    Class::Neg
                }
            }
            Split::DirectionAndHalfPlane => {
                let right = theta_prev.is_some_and(|t| t > 0.0);
                match (pos, right) {
                    (true, false) => Class::PosLeft,
                    (true, true) => Class::PosRight,
                    (false, false) => Class::NegLeft,
                    (false, true) => Class::NegRight,
                }
            }
        }
    }

    fn all(split: Split) -> &'static [Class] {
        match split {
            Split::None => &[Class::All],
            Split::Direction => &[Class::Pos, Class::Neg],
            Split::DirectionAndHalfPlane => &[
                Class::PosLeft,
                Class::PosRight,
                Class::NegLeft,
                Class::NegRight,
            ],
        }
    }
}

/// Logged signals of the general controlled process.
#[derive(Debug, Clone, PartialEq)]
pub struct FirstOrderData {
    w2: Vec<f64>,
    u: Vec<f64>,
    theta: Option<Vec<f64>>,
}

impl FirstOrderData {
    /// `w2` (output rate, deg/s), `u` (input, deg/s) and optionally the
    /// gimbal angle `theta` (deg, only its sign is used), sample by sample.
    /// Errors on different lengths and non-finite samples (naming them).
    pub fn new(w2: Vec<f64>, u: Vec<f64>, theta: Option<Vec<f64>>) -> Result<Self, IdentError> {
        check_same_length(("w2", &w2), ("u", &u))?;
        check_finite("w2", &w2)?;
        check_finite("u", &u)?;
        if let Some(t) = &theta {
            check_same_length(("w2", &w2), ("theta", t))?;
            check_finite("theta", t)?;
        }
        if w2.len() < 3 {
            return Err(IdentError::TooFewSamples {
                what: "first-order record".to_owned(),
                found: w2.len(),
                needed: 3,
            });
        }
        Ok(FirstOrderData { w2, u, theta })
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.w2.len()
    }

    /// Whether empty (never, once built).
    pub fn is_empty(&self) -> bool {
        self.w2.is_empty()
    }

    /// The class of each regression row `k = 1..n` (index `k - 1`).
    fn classes(&self, split: Split) -> Result<Vec<Class>, IdentError> {
        if split == Split::DirectionAndHalfPlane && self.theta.is_none() {
            return Err(IdentError::setting(
                "split",
                "direction_and_half_plane",
                "needs the gimbal angle (theta) column",
            ));
        }
        Ok((1..self.len())
            .map(|k| Class::of(split, self.w2[k - 1], self.theta.as_ref().map(|t| t[k - 1])))
            .collect())
    }

    /// One-step prediction RMSE of a split model `(class, a, b)`.
    fn rmse(&self, split: Split, models: &[(Class, f64, f64)]) -> Result<f64, IdentError> {
        let classes = self.classes(split)?;
        let mut ssr = 0.0;
        for (i, c) in classes.iter().enumerate() {
            let k = i + 1;
            let (a, b) = models
                .iter()
                .find(|m| m.0 == *c)
                .map_or((0.0, 0.0), |m| (m.1, m.2));
            let e = self.w2[k] - a * self.w2[k - 1] - b * self.u[k - 1];
            ssr += e * e;
        }
        Ok((ssr / classes.len().max(1) as f64).sqrt())
    }
}

/// The fit of one class.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClassFit {
    /// The class.
    pub class: Class,
    /// `a`.
    pub a: f64,
    /// `b`.
    pub b: f64,
    /// Rows in the class.
    pub samples: usize,
    /// One-step RMSE within the class, deg/s.
    pub rmse: f64,
    /// Covariance of `(a, b)`, row-major 2 × 2.
    pub covariance: [f64; 4],
}

/// How `b0` and `s0(0)` were obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Combination {
    /// The geometric mean of the classes (keeping their common sign).
    GeometricMean,
    /// The classes disagree in sign: the pooled fit's value.
    PooledFallback,
}

/// The result of a first-order fit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FirstOrderFit {
    /// The split used.
    pub split: Split,
    /// Per-class fits, in the order `pos, neg` (or the four sub-movements).
    pub classes: Vec<ClassFit>,
    /// The fit without split.
    pub pooled: ClassFit,
    /// One-step prediction RMSE over all rows, each predicted by its class, deg/s.
    pub rmse: f64,
    /// `b0` for the MRAC (eq. (6)).
    pub b0: f64,
    /// How `b0` was obtained.
    pub b0_from: Combination,
    /// `s0(0)` for the MRAC.
    pub s0: f64,
    /// How `s0(0)` was obtained.
    pub s0_from: Combination,
    /// The report: parameters `a_pos, b_pos, a_neg, b_neg` (or per
    /// sub-movement), then the derived `b0`, `s0`.
    pub report: FitReport,
}

impl FirstOrderFit {
    /// The fit of `class`.
    pub fn class(&self, class: Class) -> Option<&ClassFit> {
        self.classes.iter().find(|c| c.class == class)
    }
}

fn class_fit(data: &FirstOrderData, rows: &[usize], class: Class) -> Result<ClassFit, IdentError> {
    if rows.is_empty() {
        return Err(IdentError::unidentifiable(format!(
            "no {}: the record moves in one direction (or half-plane) only; excite both, or fit with split = none",
            class.describe()
        )));
    }
    if rows.len() < MIN_CLASS_SAMPLES {
        return Err(IdentError::TooFewSamples {
            what: class.describe().to_owned(),
            found: rows.len(),
            needed: MIN_CLASS_SAMPLES,
        });
    }
    let x1: Vec<f64> = rows.iter().map(|&k| data.w2[k - 1]).collect();
    let x2: Vec<f64> = rows.iter().map(|&k| data.u[k - 1]).collect();
    let y: Vec<f64> = rows.iter().map(|&k| data.w2[k]).collect();
    let name_a = format!("w2(k-1) of the {}", class.describe());
    let name_b = format!("u(k-1) of the {}", class.describe());
    let fit: LinearFit = least_squares(&[x1, x2], &y, &[&name_a, &name_b])?;
    let s2 = fit.sigma2;
    let c = &fit.unscaled_covariance;
    Ok(ClassFit {
        class,
        a: fit.coefficients[0],
        b: fit.coefficients[1],
        samples: rows.len(),
        rmse: fit.rmse(),
        covariance: [s2 * c[0], s2 * c[1], s2 * c[2], s2 * c[3]],
    })
}

/// Geometric mean keeping the common sign; `None` if the signs differ (or,
/// with `strict`, any value is 0).
fn geometric_mean(v: &[f64], strict: bool) -> Option<f64> {
    let all_pos = v.iter().all(|x| *x > 0.0 || (!strict && *x == 0.0));
    let all_neg = v.iter().all(|x| *x < 0.0 || (!strict && *x == 0.0));
    if !(all_pos || all_neg) {
        return None;
    }
    let n = v.len() as f64;
    let m = v.iter().map(|x| x.abs().ln()).sum::<f64>() / n;
    let g = if v.contains(&0.0) { 0.0 } else { m.exp() };
    Some(if all_pos { g } else { -g })
}

/// The closed-form (per-class linear least squares) fit of eq. (19).
///
/// Errors: a class without samples ([`IdentError::Unidentifiable`], naming
/// the missing direction), a class with fewer than
/// [`MIN_CLASS_SAMPLES`] rows, a class whose input is proportional to its
/// output ([`IdentError::Singular`]), the half-plane split without angles.
pub fn fit_least_squares(data: &FirstOrderData, split: Split) -> Result<FirstOrderFit, IdentError> {
    let t0 = Instant::now();
    let classes = data.classes(split)?;
    let all_rows: Vec<usize> = (1..data.len()).collect();
    let pooled = class_fit(data, &all_rows, Class::All)?;
    let mut fits = Vec::new();
    for &c in Class::all(split) {
        let rows: Vec<usize> = classes
            .iter()
            .enumerate()
            .filter(|(_, x)| **x == c)
            .map(|(i, _)| i + 1)
            .collect();
        fits.push(class_fit(data, &rows, c)?);
    }
    finish(
        data,
        split,
        fits,
        pooled,
        t0,
        "least-squares",
        1,
        Termination::ClosedForm,
        None,
    )
}

#[allow(clippy::too_many_arguments)]
fn finish(
    data: &FirstOrderData,
    split: Split,
    fits: Vec<ClassFit>,
    pooled: ClassFit,
    t0: Instant,
    solver: &str,
    evaluations: u64,
    termination: Termination,
    iterations: Option<u64>,
) -> Result<FirstOrderFit, IdentError> {
    let models: Vec<(Class, f64, f64)> = fits.iter().map(|f| (f.class, f.a, f.b)).collect();
    let rmse = data.rmse(split, &models)?;
    let mut warnings = Vec::new();
    let a: Vec<f64> = fits.iter().map(|f| f.a).collect();
    let b: Vec<f64> = fits.iter().map(|f| f.b).collect();
    let (b0, b0_from) = match geometric_mean(&b, true) {
        Some(g) => (g, Combination::GeometricMean),
        None => {
            warnings.push(format!(
                "the input gains {b:?} do not share a sign (b+ b- <= 0): b0 is the pooled fit's b = {}",
                pooled.b
            ));
            (pooled.b, Combination::PooledFallback)
        }
    };
    let (s0, s0_from) = match geometric_mean(&a, false) {
        Some(g) => (g, Combination::GeometricMean),
        None => {
            warnings.push(format!(
                "the poles {a:?} do not share a sign (a+ a- < 0): s0(0) is the pooled fit's a = {}",
                pooled.a
            ));
            (pooled.a, Combination::PooledFallback)
        }
    };
    // Intervals: per class from its covariance; b0, s0 by the delta method
    // (classes are disjoint, so independent).
    let mut parameters = Vec::new();
    let mut ci95 = Vec::new();
    for f in &fits {
        let t = t95(f.samples.saturating_sub(2).max(1) as f64);
        let (sa, sb) = (
            f.covariance[0].max(0.0).sqrt(),
            f.covariance[3].max(0.0).sqrt(),
        );
        let n = f.class.name();
        parameters.push((format!("a_{n}"), f.a));
        ci95.push((format!("a_{n}"), [f.a - t * sa, f.a + t * sa]));
        parameters.push((format!("b_{n}"), f.b));
        ci95.push((format!("b_{n}"), [f.b - t * sb, f.b + t * sb]));
    }
    let delta_sd = |g: f64,
                    from: Combination,
                    vals: &[f64],
                    var: &dyn Fn(&ClassFit) -> f64,
                    pooled_var: f64|
     -> f64 {
        match from {
            Combination::PooledFallback => pooled_var.max(0.0).sqrt(),
            Combination::GeometricMean => {
                // g = (Π v_i)^(1/n): ∂g/∂v_i = g / (n v_i).
                let n = vals.len() as f64;
                fits.iter()
                    .zip(vals)
                    .map(|(f, v)| {
                        if *v == 0.0 {
                            0.0
                        } else {
                            (g / (n * v)).powi(2) * var(f)
                        }
                    })
                    .sum::<f64>()
                    .max(0.0)
                    .sqrt()
            }
        }
    };
    let z = t95(data.len() as f64);
    let sd_b0 = delta_sd(b0, b0_from, &b, &|f| f.covariance[3], pooled.covariance[3]);
    let sd_s0 = delta_sd(s0, s0_from, &a, &|f| f.covariance[0], pooled.covariance[0]);
    parameters.push(("b0".to_owned(), b0));
    ci95.push(("b0".to_owned(), [b0 - z * sd_b0, b0 + z * sd_b0]));
    parameters.push(("s0".to_owned(), s0));
    ci95.push(("s0".to_owned(), [s0 - z * sd_s0, s0 + z * sd_s0]));
    let secs = t0.elapsed().as_secs_f64();
    let report = FitReport {
        model: "first-order-pm".to_owned(),
        objective: "one-step".to_owned(),
        parameters,
        ci95,
        ci_method: "least squares per class, sigma^2 (X^T X)^-1; b0 and s0 by the delta method"
            .to_owned(),
        rmse,
        samples: data.len() - 1,
        evaluations,
        seconds: secs,
        termination,
        stages: vec![Stage {
            solver: solver.to_owned(),
            cost: rmse,
            iterations: iterations.unwrap_or(0),
            evaluations,
            termination,
            seconds: secs,
        }],
        warnings,
    };
    Ok(FirstOrderFit {
        split,
        classes: fits,
        pooled,
        rmse,
        b0,
        b0_from,
        s0,
        s0_from,
        report,
    })
}

/// The one-step RMSE of eq. (19) over the class parameters `[a_1, b_1, a_2, b_2, ...]`.
struct GaProblem<'a> {
    data: &'a FirstOrderData,
    split: Split,
    bounds: Bounds,
}

impl Problem for GaProblem<'_> {
    fn bounds(&self) -> &Bounds {
        &self.bounds
    }

    fn cost(&self, x: &[f64]) -> f64 {
        let models: Vec<(Class, f64, f64)> = Class::all(self.split)
            .iter()
            .enumerate()
            .map(|(i, c)| (*c, x[2 * i], x[2 * i + 1]))
            .collect();
        self.data.rmse(self.split, &models).unwrap_or(f64::INFINITY)
    }
}

/// The paper's way: eq. (19) fitted by the GA minimizing the one-step RMSE
/// (Section IV.C: "the GA toolbox of MATLAB is also employed"), with `a` in
/// `a_bounds` and `b` in `b_bounds` for every class. The intervals, `b0` and
/// `s0` are computed as for [`fit_least_squares`] at the GA's parameters
/// (using the least-squares covariances).
pub fn fit_ga(
    data: &FirstOrderData,
    split: Split,
    a_bounds: (f64, f64),
    b_bounds: (f64, f64),
    ga: &GeneticAlgorithm,
    budget: Budget,
) -> Result<FirstOrderFit, IdentError> {
    let t0 = Instant::now();
    let ls = fit_least_squares(data, split)?;
    let mut spec = Vec::new();
    for c in Class::all(split) {
        spec.push((format!("a_{}", c.name()), a_bounds.0, a_bounds.1));
        spec.push((format!("b_{}", c.name()), b_bounds.0, b_bounds.1));
    }
    let problem = GaProblem {
        data,
        split,
        bounds: Bounds::new(&spec)?,
    };
    let r = Executor::new(&problem, ga.clone()).budget(budget).run()?;
    let fits: Vec<ClassFit> = ls
        .classes
        .iter()
        .enumerate()
        .map(|(i, f)| ClassFit {
            a: r.x[2 * i],
            b: r.x[2 * i + 1],
            ..f.clone()
        })
        .collect();
    finish(
        data,
        split,
        fits,
        ls.pooled,
        t0,
        "ga",
        r.evaluations,
        r.termination,
        Some(r.iterations),
    )
}

/// Eq. (19) run on its own output from the record's first sample: `w(0) =
/// w2(0)`, `w(k) = a_c w(k-1) + b_c u(k-1)` with the class `c` of
/// `(w(k-1), theta(k-1))` (the model's own direction of motion; the angle is
/// the record's). `x` is `[a_1, b_1, a_2, b_2, ...]` in the order of the
/// split's classes. A model that diverges gives non-finite values.
pub fn simulate(data: &FirstOrderData, split: Split, x: &[f64]) -> Vec<f64> {
    let classes = Class::all(split);
    let mut w = vec![0.0; data.len()];
    w[0] = data.w2[0];
    for k in 1..data.len() {
        let c = Class::of(split, w[k - 1], data.theta.as_ref().map(|t| t[k - 1]));
        let i = classes.iter().position(|x| *x == c).unwrap_or(0);
        w[k] = x[2 * i] * w[k - 1] + x[2 * i + 1] * data.u[k - 1];
    }
    w
}

/// The output-error residuals `w2(k) - w(k)`, `k = 1..n`.
fn simulation_residuals(data: &FirstOrderData, split: Split, x: &[f64]) -> Vec<f64> {
    let w = simulate(data, split, x);
    (1..data.len()).map(|k| data.w2[k] - w[k]).collect()
}

fn rms(r: &[f64]) -> f64 {
    let ssr: f64 = r.iter().map(|e| e * e).sum();
    let v = (ssr / r.len().max(1) as f64).sqrt();
    if v.is_finite() { v } else { f64::INFINITY }
}

/// The output-error RMSE of eq. (19) over `[a_1, b_1, ...]`.
struct SimulationProblem<'a> {
    data: &'a FirstOrderData,
    split: Split,
    bounds: Bounds,
}

impl Problem for SimulationProblem<'_> {
    fn bounds(&self) -> &Bounds {
        &self.bounds
    }

    fn cost(&self, x: &[f64]) -> f64 {
        rms(&simulation_residuals(self.data, self.split, x))
    }
}

/// Settings of [`fit_ga_simulation`].
#[derive(Debug, Clone, PartialEq)]
pub struct SimulationFitSettings {
    /// Bounds of every class's `a` (the paper's process is stable and not
    /// oscillating: `[0, 1)`).
    pub a_bounds: (f64, f64),
    /// Bounds of every class's `b` (`(0, 2]`: a positive gain of the order
    /// of the loop's unit static gain).
    pub b_bounds: (f64, f64),
    /// The GA.
    pub ga: GeneticAlgorithm,
    /// Its budget.
    pub budget: Budget,
    /// Samples per cluster of the intervals' sandwich covariance (output
    /// errors are correlated over the record's slow components; clusters
    /// make the intervals honest about it).
    pub cluster: usize,
}

impl Default for SimulationFitSettings {
    /// `a` in `[0, 1 - 1e-9]`, `b` in `[1e-9, 2]`, the default GA (seed 1,
    /// population 60) for 300 generations, clusters of 500 samples.
    fn default() -> Self {
        SimulationFitSettings {
            a_bounds: (0.0, 1.0 - 1e-9),
            b_bounds: (1e-9, 2.0),
            ga: GeneticAlgorithm {
                seed: 1,
                population: 60,
                ..GeneticAlgorithm::default()
            },
            budget: Budget::iterations(300),
            cluster: 500,
        }
    }
}

/// Eq. (19) fitted as Section II.A's GA fits its model: minimising the RMSE
/// between the model's simulated output and the measured output, within
/// `settings`' bounds, then a Nelder-Mead polish of the GA's best (the GA
/// alone ends within its mutation scale of the optimum).
///
/// The 95 % intervals are the sandwich `(JᵀJ)⁻¹ (Σ_g J_gᵀ r_g r_gᵀ J_g)
/// (JᵀJ)⁻¹` over clusters of `settings.cluster` samples, `J` the central-
/// difference Jacobian of the simulated output, Student's t on `G - 1`
/// degrees of freedom. A parameter on its bound is not a stationary point:
/// it is left out of the covariance, reported with its whole range, and
/// named in a warning. `b0`, `s0` and their intervals follow as for
/// [`fit_least_squares`] (the delta method over the full covariance of the
/// classes, which the shared simulated state correlates). The fit's `rmse`
/// is the output-error RMSE; `pooled` is the one-step least-squares fit
/// without split.
pub fn fit_ga_simulation(
    data: &FirstOrderData,
    split: Split,
    settings: &SimulationFitSettings,
) -> Result<FirstOrderFit, IdentError> {
    let t0 = Instant::now();
    let ls = fit_least_squares(data, split)?;
    let (a_lo, a_hi) = settings.a_bounds;
    let (b_lo, b_hi) = settings.b_bounds;
    let mut spec = Vec::new();
    for c in Class::all(split) {
        spec.push((format!("a_{}", c.name()), a_lo, a_hi));
        spec.push((format!("b_{}", c.name()), b_lo, b_hi));
    }
    let problem = SimulationProblem {
        data,
        split,
        bounds: Bounds::new(&spec)?,
    };
    let g = Executor::new(&problem, settings.ga.clone())
        .budget(settings.budget)
        .run()?;
    let polish = Executor::new(&problem, crate::optimize::NelderMead::default())
        .start(g.x.clone())
        .budget(Budget::evaluations(4000))
        .run()?;
    let best = if polish.cost <= g.cost {
        polish.x.clone()
    } else {
        g.x.clone()
    };
    let p = best.len();
    let r = simulation_residuals(data, split, &best);
    let rmse = rms(&r);
    // Which parameters sit on a bound.
    let b = &problem.bounds;
    let at_bound: Vec<bool> = (0..p)
        .map(|i| {
            let w = b.width(i);
            best[i] - b.lower()[i] <= 1e-6 * w || b.upper()[i] - best[i] <= 1e-6 * w
        })
        .collect();
    let mut warnings = Vec::new();
    for i in (0..p).filter(|i| at_bound[*i]) {
        warnings.push(format!(
            "`{}` = {:.4e} is on its bound [{}, {}]: the record does not place it, its interval is the whole range",
            b.names()[i],
            best[i],
            b.lower()[i],
            b.upper()[i]
        ));
    }
    // Central-difference Jacobian of the simulated output over the free parameters.
    let free: Vec<usize> = (0..p).filter(|i| !at_bound[*i]).collect();
    let cols: Vec<Vec<f64>> = free
        .iter()
        .map(|&i| {
            let h = 1e-6 * b.width(i).clamp(1e-12, 1.0);
            let (mut xp, mut xm) = (best.clone(), best.clone());
            xp[i] = (best[i] + h).min(b.upper()[i]);
            xm[i] = (best[i] - h).max(b.lower()[i]);
            let (rp, rm) = (
                simulation_residuals(data, split, &xp),
                simulation_residuals(data, split, &xm),
            );
            let d = xp[i] - xm[i];
            // r = w2 - w: the output's derivative is -dr.
            rp.iter().zip(&rm).map(|(a, c)| -(a - c) / d).collect()
        })
        .collect();
    let clusters: Vec<usize> = (0..r.len()).map(|k| k / settings.cluster.max(1)).collect();
    let groups = clusters.last().map_or(1, |g| g + 1);
    let m = free.len();
    let cov_free = if m > 0 {
        cluster_covariance(
            &cols,
            &r.iter().map(|e| -e).collect::<Vec<_>>(),
            &vec![0.0; m],
            &clusters,
        )
    } else {
        Vec::new()
    };
    let mut cov = vec![0.0; p * p];
    for (a, &i) in free.iter().enumerate() {
        for (c, &j) in free.iter().enumerate() {
            cov[i * p + j] = cov_free[a * m + c];
        }
    }
    if cov_free.iter().any(|v| !v.is_finite()) {
        warnings.push(
            "the output error's information matrix is singular: the intervals are the whole ranges"
                .to_owned(),
        );
    }
    let t = t95(groups.saturating_sub(1).max(1) as f64);
    let interval = |i: usize| -> [f64; 2] {
        let v = cov[i * p + i];
        if at_bound[i] || !v.is_finite() {
            [b.lower()[i], b.upper()[i]]
        } else {
            let sd = v.max(0.0).sqrt();
            [best[i] - t * sd, best[i] + t * sd]
        }
    };
    let classes: Vec<ClassFit> = Class::all(split)
        .iter()
        .enumerate()
        .map(|(k, c)| {
            let (ia, ib) = (2 * k, 2 * k + 1);
            let samples = ls.class(*c).map_or(0, |f| f.samples);
            ClassFit {
                class: *c,
                a: best[ia],
                b: best[ib],
                samples,
                rmse,
                covariance: [
                    cov[ia * p + ia],
                    cov[ia * p + ib],
                    cov[ib * p + ia],
                    cov[ib * p + ib],
                ],
            }
        })
        .collect();
    let mut parameters = Vec::new();
    let mut ci95 = Vec::new();
    for (i, name) in b.names().iter().enumerate() {
        parameters.push((name.clone(), best[i]));
        ci95.push((name.clone(), interval(i)));
    }
    // b0 and s0: geometric means over the classes (eq. (6) with Table I's
    // split), the delta method over the full covariance.
    let a: Vec<f64> = classes.iter().map(|f| f.a).collect();
    let bs: Vec<f64> = classes.iter().map(|f| f.b).collect();
    let (b0, b0_from) = match geometric_mean(&bs, true) {
        Some(g) => (g, Combination::GeometricMean),
        None => (ls.pooled.b, Combination::PooledFallback),
    };
    let (s0, s0_from) = match geometric_mean(&a, false) {
        Some(g) => (g, Combination::GeometricMean),
        None => (ls.pooled.a, Combination::PooledFallback),
    };
    let delta = |g: f64, offset: usize, vals: &[f64]| -> f64 {
        let n = vals.len() as f64;
        let grad: Vec<(usize, f64)> = vals
            .iter()
            .enumerate()
            .map(|(k, v)| {
                let i = 2 * k + offset;
                (
                    i,
                    if *v == 0.0 || at_bound[i] {
                        0.0
                    } else {
                        g / (n * v)
                    },
                )
            })
            .collect();
        let mut var = 0.0;
        for (i, gi) in &grad {
            for (j, gj) in &grad {
                var += gi * gj * cov[i * p + j];
            }
        }
        var.max(0.0).sqrt()
    };
    let (sd_b0, sd_s0) = (delta(b0, 1, &bs), delta(s0, 0, &a));
    parameters.push(("b0".to_owned(), b0));
    ci95.push(("b0".to_owned(), [b0 - t * sd_b0, b0 + t * sd_b0]));
    parameters.push(("s0".to_owned(), s0));
    ci95.push(("s0".to_owned(), [s0 - t * sd_s0, s0 + t * sd_s0]));
    let secs = t0.elapsed().as_secs_f64();
    let evaluations = g.evaluations + polish.evaluations + 2 * m as u64 + 1;
    let report = FitReport {
        model: "first-order-pm".to_owned(),
        objective: "simulation".to_owned(),
        parameters,
        ci95,
        ci_method: format!(
            "Jacobian sandwich of the simulated output over {groups} clusters of {} samples, t({}); parameters on a bound: their whole range; b0 and s0 by the delta method",
            settings.cluster,
            groups.saturating_sub(1)
        ),
        rmse,
        samples: data.len() - 1,
        evaluations,
        seconds: secs,
        termination: polish.termination,
        stages: vec![
            Stage {
                solver: "ga".to_owned(),
                cost: g.cost,
                iterations: g.iterations,
                evaluations: g.evaluations,
                termination: g.termination,
                seconds: g.seconds,
            },
            Stage {
                solver: "nelder-mead".to_owned(),
                cost: polish.cost,
                iterations: polish.iterations,
                evaluations: polish.evaluations,
                termination: polish.termination,
                seconds: polish.seconds,
            },
        ],
        warnings,
    };
    Ok(FirstOrderFit {
        split,
        classes,
        pooled: ls.pooled,
        rmse,
        b0,
        b0_from,
        s0,
        s0_from,
        report,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Noise-free data from a split model driven by eq. (20) plus a small
    /// second tone, so that both directions are excited.
    fn synthetic(ap: f64, bp: f64, an: f64, bn: f64, noise: f64) -> FirstOrderData {
        let n = 6000;
        let u: Vec<f64> = (0..n)
            .map(|k| crate::signal::eq20(k as f64 * 1e-3) + 0.3 * (k as f64 * 0.37).sin())
            .collect();
        synthetic_from(u, ap, bp, an, bn, noise)
    }

    fn synthetic_from(
        u: Vec<f64>,
        ap: f64,
        bp: f64,
        an: f64,
        bn: f64,
        noise: f64,
    ) -> FirstOrderData {
        let n = u.len();
        let mut w = vec![0.0; n];
        let mut rng = ispkit_data::seed::rng(3);
        use rand::RngExt as _;
        for k in 1..n {
            let (a, b) = if w[k - 1] >= 0.0 { (ap, bp) } else { (an, bn) };
            let e: f64 = rng.sample(rand_distr::StandardNormal);
            w[k] = a * w[k - 1] + b * u[k - 1] + noise * e;
        }
        FirstOrderData::new(w, u, None).unwrap()
    }

    #[test]
    fn eq19_least_squares_recovers_a_split_model_exactly() {
        let d = synthetic(0.3, 0.69, 0.25, 0.74, 0.0);
        let f = fit_least_squares(&d, Split::Direction).unwrap();
        let p = f.class(Class::Pos).unwrap();
        let m = f.class(Class::Neg).unwrap();
        assert!(
            (p.a - 0.3).abs() < 1e-12 && (p.b - 0.69).abs() < 1e-12,
            "{p:?}"
        );
        assert!(
            (m.a - 0.25).abs() < 1e-12 && (m.b - 0.74).abs() < 1e-12,
            "{m:?}"
        );
        assert!(f.rmse < 1e-12);
        // b0 = sqrt(b+ b-), s0 = sqrt(a+ a-) (eqs. 5-6 as in Section IV.C).
        assert!((f.b0 - (0.69f64 * 0.74).sqrt()).abs() < 1e-12);
        assert!((f.s0 - (0.3f64 * 0.25).sqrt()).abs() < 1e-12);
        assert_eq!(
            (f.b0_from, f.s0_from),
            (Combination::GeometricMean, Combination::GeometricMean)
        );
        assert_eq!(f.report.parameter("a_pos"), Some(p.a));
        assert_eq!(f.report.model, "first-order-pm");
    }

    #[test]
    fn eq19_closed_form_matches_the_normal_equations_by_hand() {
        let d = synthetic(0.6, 0.4, 0.5, 0.45, 0.05);
        let f = fit_least_squares(&d, Split::Direction).unwrap();
        // 2x2 normal equations of the positive class, solved by Cramer's rule.
        let (mut sxx, mut sxu, mut suu, mut sxy, mut suy) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for k in 1..d.len() {
            if d.w2[k - 1] >= 0.0 {
                let (x, u, y) = (d.w2[k - 1], d.u[k - 1], d.w2[k]);
                sxx += x * x;
                sxu += x * u;
                suu += u * u;
                sxy += x * y;
                suy += u * y;
            }
        }
        let det = sxx * suu - sxu * sxu;
        let a = (sxy * suu - sxu * suy) / det;
        let b = (sxx * suy - sxu * sxy) / det;
        let p = f.class(Class::Pos).unwrap();
        assert!(
            (p.a - a).abs() < 1e-10 && (p.b - b).abs() < 1e-10,
            "{p:?} vs {a} {b}"
        );
        // Noise 0.05: the fit's intervals contain the truth.
        let ci = f.report.interval("a_pos").unwrap();
        assert!(ci[0] < 0.6 && 0.6 < ci[1], "{ci:?}");
    }

    #[test]
    fn opposite_signs_fall_back_to_the_pooled_fit() {
        // a+ > 0, a- < 0: no geometric mean; s0 is the pooled a.
        let d = synthetic(0.5, 0.5, -0.3, 0.6, 0.0);
        let f = fit_least_squares(&d, Split::Direction).unwrap();
        assert_eq!(f.s0_from, Combination::PooledFallback);
        assert!((f.s0 - f.pooled.a).abs() < 1e-15);
        assert_eq!(f.b0_from, Combination::GeometricMean);
        assert!(
            f.report.warnings.iter().any(|w| w.contains("a+ a- < 0")),
            "{:?}",
            f.report.warnings
        );
        // Both negative: the mean keeps the sign.
        assert_eq!(geometric_mean(&[-0.04, -0.09], false), Some(-0.06));
        assert_eq!(geometric_mean(&[0.5, -0.5], true), None);
        assert_eq!(geometric_mean(&[0.0, 0.5], true), None);
        assert_eq!(geometric_mean(&[0.0, 0.5], false), Some(0.0));
    }

    #[test]
    fn unidentifiable_data_names_the_problem() {
        // Positive motion only.
        let u: Vec<f64> = (0..200).map(|k| 1.0 + 0.1 * (k as f64).sin()).collect();
        let w: Vec<f64> = (0..200).map(|k| 0.5 + 0.01 * k as f64).collect();
        let d = FirstOrderData::new(w, u, None).unwrap();
        let e = fit_least_squares(&d, Split::Direction).unwrap_err();
        assert!(matches!(e, IdentError::Unidentifiable { .. }), "{e}");
        assert!(e.to_string().contains("negative direction"), "{e}");
        // The pooled model is fine.
        assert!(fit_least_squares(&d, Split::None).is_ok());
        // Too few samples in one direction.
        let mut w: Vec<f64> = (0..200).map(|k| 0.5 + 0.01 * k as f64).collect();
        for v in w.iter_mut().take(5) {
            *v = -0.1;
        }
        let u: Vec<f64> = (0..200).map(|k| (k as f64 * 0.3).sin()).collect();
        let e = fit_least_squares(&FirstOrderData::new(w, u, None).unwrap(), Split::Direction)
            .unwrap_err();
        assert!(
            matches!(e, IdentError::TooFewSamples { found: 5, .. }),
            "{e}"
        );
        // NaN row, and the half-plane split without an angle.
        let e = FirstOrderData::new(vec![0.0, f64::NAN, 1.0], vec![0.0; 3], None).unwrap_err();
        assert!(e.to_string().contains("`w2`, sample 1"), "{e}");
        let d = synthetic(0.3, 0.7, 0.3, 0.7, 0.0);
        assert!(fit_least_squares(&d, Split::DirectionAndHalfPlane).is_err());
    }

    #[test]
    fn half_plane_split_gives_four_classes() {
        let base = synthetic(0.3, 0.7, 0.2, 0.8, 0.0);
        // Angle: the integral of w2, so both half-planes are visited.
        let mut theta = vec![0.0; base.len()];
        for k in 1..base.len() {
            theta[k] = theta[k - 1] + base.w2[k - 1] * 1e-3 - 1e-3;
        }
        let d = FirstOrderData::new(base.w2.clone(), base.u.clone(), Some(theta)).unwrap();
        let f = fit_least_squares(&d, Split::DirectionAndHalfPlane).unwrap();
        assert_eq!(f.classes.len(), 4);
        for c in &f.classes {
            let (a, b) = if c.class == Class::PosLeft || c.class == Class::PosRight {
                (0.3, 0.7)
            } else {
                (0.2, 0.8)
            };
            assert!((c.a - a).abs() < 1e-10 && (c.b - b).abs() < 1e-10, "{c:?}");
        }
        let want = (0.7f64 * 0.7 * 0.8 * 0.8).powf(0.25);
        assert!((f.b0 - want).abs() < 1e-12);
    }

    #[test]
    fn the_papers_ga_agrees_with_least_squares() {
        // A PRBS on top of eq. (20) keeps w2(k-1) and u(k-1) apart, so that
        // a and b are separately well determined (with eq. (20) alone at
        // 1 kHz they are nearly collinear and only a + b is sharp).
        let prbs = crate::signal::Excitation::Prbs {
            amplitude: 1.0,
            band_hz: 200.0,
            seed: 5,
        }
        .samples(1e-3, 3000)
        .unwrap();
        let u: Vec<f64> = prbs
            .iter()
            .enumerate()
            .map(|(k, p)| crate::signal::eq20(k as f64 * 1e-3) + p)
            .collect();
        let d = synthetic_from(u, 0.3, 0.69, 0.25, 0.74, 0.02);
        let ls = fit_least_squares(&d, Split::Direction).unwrap();
        let ga = GeneticAlgorithm {
            seed: 1,
            population: 40,
            stall_generations: 0,
            ..GeneticAlgorithm::default()
        };
        let g = fit_ga(
            &d,
            Split::Direction,
            (-1.0, 1.0),
            (0.0, 2.0),
            &ga,
            Budget::iterations(150),
        )
        .unwrap();
        for (x, y) in g.classes.iter().zip(&ls.classes) {
            assert!(
                (x.a - y.a).abs() < 5e-3 && (x.b - y.b).abs() < 5e-3,
                "{x:?} vs {y:?}"
            );
        }
        // Least squares is the minimum of the same RMSE.
        assert!(g.rmse >= ls.rmse - 1e-12);
        assert!(g.rmse < ls.rmse * 1.01);
        assert_eq!(g.report.stages[0].solver, "ga");
    }

    #[test]
    fn eq19_simulated_output_error_fit_recovers_a_split_model() {
        // A PRBS on eq. (20) excites the pole; noise-free, the output error
        // is zero at the truth, so the GA + polish must land on it.
        let prbs = crate::signal::Excitation::Prbs {
            amplitude: 1.0,
            band_hz: 100.0,
            seed: 9,
        }
        .samples(1e-3, 4000)
        .unwrap();
        let u: Vec<f64> = prbs
            .iter()
            .enumerate()
            .map(|(k, p)| crate::signal::eq20(k as f64 * 1e-3) + p)
            .collect();
        let d = synthetic_from(u, 0.6, 0.41, 0.5, 0.48, 0.0);
        let f = fit_ga_simulation(&d, Split::Direction, &SimulationFitSettings::default()).unwrap();
        let (p, m) = (f.class(Class::Pos).unwrap(), f.class(Class::Neg).unwrap());
        assert!(
            (p.a - 0.6).abs() < 1e-3 && (p.b - 0.41).abs() < 1e-3,
            "{p:?}"
        );
        assert!(
            (m.a - 0.5).abs() < 1e-3 && (m.b - 0.48).abs() < 1e-3,
            "{m:?}"
        );
        assert!(f.rmse < 1e-3, "{}", f.rmse);
        assert_eq!(f.report.objective, "simulation");
        // b0 = sqrt(b+ b-), s0(0) = sqrt(a+ a-) (Section IV.C).
        assert!((f.b0 - (p.b * m.b).sqrt()).abs() < 1e-12);
        assert!((f.s0 - (p.a * m.a).sqrt()).abs() < 1e-12);
    }

    #[test]
    fn eq19_simulation_replays_the_recursion_by_hand() {
        // Three steps by hand: w(0) = 1 (positive), u = [2, -10, 0, 0].
        let d = FirstOrderData::new(vec![1.0, 0.0, 0.0, 0.0], vec![2.0, -10.0, 0.0, 0.0], None)
            .unwrap();
        let x = [0.5, 0.25, 0.8, 0.1]; // (a+, b+), (a-, b-)
        let w = simulate(&d, Split::Direction, &x);
        // w1 = 0.5*1 + 0.25*2 = 1; w2 = 0.5*1 + 0.25*(-10) = -2 (now negative);
        // w3 = 0.8*(-2) + 0.1*0 = -1.6.
        assert_eq!(w, vec![1.0, 1.0, -2.0, -1.6]);
    }

    #[test]
    fn eq19_output_error_on_a_slow_record_flags_the_bound_and_keeps_the_static_gain() {
        // The situation of Table I: a loop with a pole of 0.9 per period and
        // unit static gain, driven by eq. (20) alone, with measurement noise.
        // The output error only sees the static gain b / (1 - a): whatever
        // pole it picks, the gain is kept, and a pole that ends on its lower
        // bound is named.
        let n = 12_000;
        let u: Vec<f64> = (0..n)
            .map(|k| crate::signal::eq20(k as f64 * 1e-3))
            .collect();
        let d = synthetic_from(u, 0.9, 0.1, 0.9, 0.1, 0.05);
        let f = fit_ga_simulation(&d, Split::Direction, &SimulationFitSettings::default()).unwrap();
        for c in &f.classes {
            let gain = c.b / (1.0 - c.a);
            assert!((gain - 1.0).abs() < 0.02, "{c:?}: static gain {gain}");
        }
        for (name, v) in &f.report.parameters {
            let ci = f.report.interval(name).unwrap();
            assert!(ci[0] <= *v && *v <= ci[1], "{name}: {v} outside {ci:?}");
        }
        let on_bound = f.classes.iter().any(|c| c.a <= 1e-6);
        assert_eq!(
            on_bound,
            f.report.warnings.iter().any(|w| w.contains("on its bound")),
            "{:?}",
            f.report.warnings
        );
    }
}
