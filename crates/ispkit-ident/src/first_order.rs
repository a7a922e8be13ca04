//! The first-order model of the general controlled process, split by the
//! direction of motion (Section IV.C, Eq. (19), Table I):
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
//! The MRAC's settings follow from it (Eqs. (5)-(6): `S = s0 = -a1`,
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
use crate::fit_report::{FitReport, Stage};
use crate::least_squares::{LinearFit, least_squares};
use crate::optimize::{Bounds, Budget, Executor, GeneticAlgorithm, Problem, Termination};
use crate::uncertainty::{cluster_covariance, t95};

mod ga;

pub use ga::{SimulationFitSettings, fit_ga, fit_ga_simulation, simulate};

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

    /// Checks that the record can identify Eq. (19) (see
    /// [`crate::excitation::check_first_order`]): enough rows for the
    /// pooled fit, `u` and `w2` varying, `w2(k-1)` and `u(k-1)` not nearly
    /// proportional. Every fit of this module runs it first.
    ///
    /// # Errors
    ///
    /// What the record is missing.
    pub fn check_excitation(&self) -> Result<(), IdentError> {
        crate::excitation::check_first_order(
            ("w2", &self.w2),
            ("u", &self.u),
            MIN_CLASS_SAMPLES + 1,
        )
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
    /// `b0` for the MRAC (Eq. (6)).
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
    let of = match class {
        Class::All => "",
        _ => "the ",
    };
    let name_a = format!("w2(k-1) of {of}{}", class.describe());
    let name_b = format!("u(k-1) of {of}{}", class.describe());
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

/// A class parameter combined over the classes (Eqs. (5)-(6)): their
/// [`geometric_mean`], or `pooled` (the pooled fit's value) where it has none.
fn combined(values: &[f64], strict: bool, pooled: f64) -> (f64, Combination) {
    match geometric_mean(values, strict) {
        Some(g) => (g, Combination::GeometricMean),
        None => (pooled, Combination::PooledFallback),
    }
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

/// The closed-form (per-class linear least squares) fit of Eq. (19).
///
/// Errors: a class without samples ([`IdentError::Unidentifiable`], naming
/// the missing direction), a class with fewer than
/// [`MIN_CLASS_SAMPLES`] rows, a class whose input is proportional to its
/// output ([`IdentError::Singular`]), the half-plane split without angles.
pub fn fit_least_squares(data: &FirstOrderData, split: Split) -> Result<FirstOrderFit, IdentError> {
    let t0 = Instant::now();
    data.check_excitation()?;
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
    let (b0, b0_from) = combined(&b, true, pooled.b);
    if b0_from == Combination::PooledFallback {
        warnings.push(format!(
            "the input gains {b:?} do not share a sign (b+ b- <= 0): b0 is the pooled fit's b = {}",
            pooled.b
        ));
    }
    let (s0, s0_from) = combined(&a, false, pooled.a);
    if s0_from == Combination::PooledFallback {
        warnings.push(format!(
            "the poles {a:?} do not share a sign (a+ a- < 0): s0(0) is the pooled fit's a = {}",
            pooled.a
        ));
    }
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

#[cfg(test)]
mod tests;
