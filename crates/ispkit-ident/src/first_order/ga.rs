//! The paper's GA fits of Eq. (19): on the one-step RMSE ([`fit_ga`]) and
//! on the RMSE of the model's own simulated output ([`fit_ga_simulation`],
//! the output error), with the simulation itself ([`simulate`]).

use super::*;

/// Eq. (19) over the class parameters `[a_1, b_1, a_2, b_2, ...]`, scored
/// by `score` (an RMSE of the record at those parameters).
struct ClassProblem<'a> {
    data: &'a FirstOrderData,
    split: Split,
    bounds: Bounds,
    score: fn(&FirstOrderData, Split, &[f64]) -> f64,
}

impl<'a> ClassProblem<'a> {
    /// `a` in `[a_lo, a_hi]` and `b` in `[b_lo, b_hi]` for every class of `split`.
    fn new(
        data: &'a FirstOrderData,
        split: Split,
        (a_lo, a_hi): (f64, f64),
        (b_lo, b_hi): (f64, f64),
        score: fn(&FirstOrderData, Split, &[f64]) -> f64,
    ) -> Result<Self, IdentError> {
        let mut spec = Vec::new();
        for c in Class::all(split) {
            spec.push((format!("a_{}", c.name()), a_lo, a_hi));
            spec.push((format!("b_{}", c.name()), b_lo, b_hi));
        }
        Ok(ClassProblem {
            data,
            split,
            bounds: Bounds::new(&spec)?,
            score,
        })
    }
}

impl Problem for ClassProblem<'_> {
    fn bounds(&self) -> &Bounds {
        &self.bounds
    }

    fn cost(&self, x: &[f64]) -> f64 {
        (self.score)(self.data, self.split, x)
    }
}

/// The one-step RMSE of Eq. (19) at the class parameters `x`.
fn one_step_rmse(data: &FirstOrderData, split: Split, x: &[f64]) -> f64 {
    let models: Vec<(Class, f64, f64)> = Class::all(split)
        .iter()
        .enumerate()
        .map(|(i, c)| (*c, x[2 * i], x[2 * i + 1]))
        .collect();
    data.rmse(split, &models).unwrap_or(f64::INFINITY)
}

/// The paper's way: Eq. (19) fitted by the GA minimizing the one-step RMSE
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
    let problem = ClassProblem::new(data, split, a_bounds, b_bounds, one_step_rmse)?;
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

/// The output-error RMSE of Eq. (19) at the class parameters `x`.
fn output_error_rmse(data: &FirstOrderData, split: Split, x: &[f64]) -> f64 {
    rms(&simulation_residuals(data, split, x))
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
    let problem = ClassProblem::new(
        data,
        split,
        settings.a_bounds,
        settings.b_bounds,
        output_error_rmse,
    )?;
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
    // b0 and s0: geometric means over the classes (Eq. (6) with Table I's
    // split), the delta method over the full covariance.
    let a: Vec<f64> = classes.iter().map(|f| f.a).collect();
    let bs: Vec<f64> = classes.iter().map(|f| f.b).collect();
    let (b0, b0_from) = combined(&bs, true, ls.pooled.b);
    let (s0, s0_from) = combined(&a, false, ls.pooled.a);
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
        stages: vec![Stage::from(&g), Stage::from(&polish)],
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
