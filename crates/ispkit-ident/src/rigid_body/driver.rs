//! The fit driver: the equation-error start, the optional global search,
//! Levenberg–Marquardt, the polish and the intervals ([`fit`]); default
//! bounds and cross-validation.

use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::bias;
use super::{
    IdimSettings, LinearSettings, ModelForm, Objective, OutputKind, RigidBodyData, RigidBodyParams,
    SegmentSurrogate, SimulationError, fit_idim, fit_linear,
};
use crate::conditioning::{central_difference, zero_phase_lowpass};
use crate::error::IdentError;
use crate::fit_report::{FitReport, Stage};
use crate::optimize::{
    Bounds, Budget, Counting, DifferentialEvolution, EvolutionStrategy, Executor, GeneticAlgorithm,
    JacobianMethod, LevenbergMarquardt, NelderMead, OptimResult, Problem, Solver, Termination,
};
use crate::uncertainty::{self, CiMethod};

/// The global search before the local polish.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum GlobalSearch {
    /// None: start the local search from the equation-error fit.
    None,
    /// Differential evolution (its start member is the equation-error fit).
    DifferentialEvolution {
        /// Solver settings.
        solver: DifferentialEvolution,
        /// Budget.
        budget: Budget,
    },
    /// The paper's GA.
    Genetic {
        /// Solver settings.
        solver: GeneticAlgorithm,
        /// Budget.
        budget: Budget,
    },
}

/// The derivative-free finish on the objective's fine-scale roughness.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Polish {
    /// None: the result of the local search.
    None,
    /// Nelder–Mead on the full objective.
    NelderMead {
        /// Solver settings.
        solver: NelderMead,
        /// Budget.
        budget: Budget,
    },
    /// A (1+λ) evolution strategy on the [`SegmentSurrogate`] (smooth
    /// segments linearized, stick-slip segments simulated), its search
    /// covariance the inverse of the smooth segments' `JᵀJ`, its step such
    /// that one step raises the smooth part of the RMSE by `step` (relative).
    /// Run `rounds` times, the surrogate rebuilt at each round's result; every
    /// result is checked on the full objective and kept only if better.
    Surrogate {
        /// Solver settings (its `covariance` and `sigma` are set per round).
        solver: EvolutionStrategy,
        /// Surrogate evaluations per round.
        budget: Budget,
        /// Rounds.
        rounds: usize,
        /// Relative RMSE increase per step of the smooth part.
        step: f64,
        /// Rate (rate unit) under which a segment counts as rough; `None` is
        /// five times the noise level of the rate ([`crate::conditioning::noise_std`]).
        threshold: Option<f64>,
    },
}

/// Settings of [`fit`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FitSettings {
    /// Simulation-error objective.
    pub objective: Objective,
    /// RK4 substeps per period.
    pub substeps: usize,
    /// The equation-error start.
    pub linear: LinearSettings,
    /// Optional global search.
    pub global: GlobalSearch,
    /// Levenberg–Marquardt on the residuals (`None`: skip).
    pub local: Option<LevenbergMarquardt>,
    /// Its budget.
    pub local_budget: Budget,
    /// The finish.
    pub polish: Polish,
    /// How the 95 % intervals are computed.
    pub confidence: CiMethod,
    /// Where the local search starts.
    pub start: Start,
}

/// Where the simulation-error fit starts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Start {
    /// The equation-error fit of [`FitSettings::linear`].
    #[default]
    EquationError,
    /// The inverse-model least squares ([`fit_idim`]) on the record's rate,
    /// for the laws linear in their parameters (Coulomb, symmetric or
    /// asymmetric); for a Stribeck law, or where it fails, the equation-error
    /// fit, with a warning that says why.
    Idim(IdimSettings),
}

impl Default for FitSettings {
    /// Segmented objective with `M = 50` started at rest, 10 substeps; the
    /// integral equation-error start; no global search; LM with 1 %
    /// central-difference steps (at most 30 iterations); the surrogate polish
    /// (λ = 16, 4 rounds of 1200 evaluations, step 3e-5); bias-aware
    /// intervals; started from the equation error.
    fn default() -> Self {
        FitSettings {
            objective: Objective::Segmented {
                length: 50,
                start_at_rest: true,
            },
            substeps: 10,
            linear: LinearSettings::default(),
            global: GlobalSearch::None,
            local: Some(LevenbergMarquardt {
                jacobian: JacobianMethod::Central {
                    relative_step: 1e-2,
                },
                cost_tolerance: 1e-6,
                step_tolerance: 1e-7,
                ..LevenbergMarquardt::default()
            }),
            local_budget: Budget::iterations(30),
            polish: Polish::Surrogate {
                solver: EvolutionStrategy {
                    lambda: 16,
                    expand: 1.1,
                    shrink: 0.95,
                    ..EvolutionStrategy::default()
                },
                budget: Budget::evaluations(1200),
                rounds: 4,
                step: 3e-5,
                threshold: None,
            },
            confidence: CiMethod::BiasAware,
            start: Start::EquationError,
        }
    }
}

/// The result of [`fit`].
#[derive(Debug, Clone, PartialEq)]
pub struct RigidBodyFit {
    /// All parameters.
    pub params: RigidBodyParams,
    /// The report.
    pub report: FitReport,
    /// The equation-error start.
    pub start: RigidBodyParams,
    /// Standard errors of the parameter vector (before any bias widening).
    pub standard_errors: Vec<f64>,
    /// The estimated bias from reset noise ([`CiMethod::BiasAware`]).
    pub bias: Option<Vec<f64>>,
}

/// Default bounds of a form for a record: inertia, levels and viscous from
/// the scale of the data (wide), `ws` over `[1e-3, 1] × max|w|`, `δ` in
/// `[0.5, 3]`.
///
/// # Errors
///
/// A record that cannot identify the body ([`RigidBodyData::check_excitation`]).
pub fn default_bounds(data: &RigidBodyData, form: ModelForm) -> Result<Bounds, IdentError> {
    data.check_excitation()?;
    let umax = data
        .torque
        .iter()
        .fold(0.0f64, |a, v| a.max(v.abs()))
        .max(f64::MIN_POSITIVE);
    let wmax = data
        .velocity
        .iter()
        .fold(0.0f64, |a, v| a.max(v.abs()))
        .max(f64::MIN_POSITIVE);
    let amax = central_difference(
        &zero_phase_lowpass(&data.velocity, 0.02 / data.ts, data.ts)?,
        data.ts,
    )
    .iter()
    .fold(0.0f64, |a, v| a.max(v.abs()))
    .max(f64::MIN_POSITIVE);
    let spec: Vec<(String, f64, f64)> = form
        .names()
        .iter()
        .map(|n| {
            let (lo, hi) = match *n {
                "inertia" => (1e-3 * umax / amax, 1e3 * umax / amax),
                "coulomb" | "coulomb_pos" | "coulomb_neg" | "static" | "static_pos"
                | "static_neg" => (0.0, umax),
                "stribeck_velocity" => (1e-3 * wmax, wmax),
                "exponent" => (0.5, 3.0),
                "viscous" | "viscous_pos" | "viscous_neg" => (0.0, 10.0 * umax / wmax),
                _ => (-umax, umax),
            };
            ((*n).to_owned(), lo, hi)
        })
        .collect();
    Bounds::new(&spec)
}

/// The surrogate polish (see [`Polish::Surrogate`]); returns the new point,
/// its exact cost, and the stages.
#[allow(clippy::too_many_arguments)]
fn surrogate_polish(
    problem: &SimulationError,
    x0: &[f64],
    cost0: f64,
    solver: &EvolutionStrategy,
    budget: Budget,
    rounds: usize,
    step: f64,
    threshold: f64,
) -> Result<(Vec<f64>, f64, Vec<Stage>, u64), IdentError> {
    let n = x0.len();
    let mut x = x0.to_vec();
    let mut cost = cost0;
    let mut stages = Vec::new();
    let mut full_equivalents = 0u64;
    for round in 0..rounds {
        let t = Instant::now();
        let s = SegmentSurrogate::new(problem, &x, threshold)?;
        full_equivalents += s.evaluations();
        let Some(cov) = crate::least_squares::spd_inverse(s.information(), n) else {
            break;
        };
        let dssr = 2.0 * cost * cost * problem.scored() as f64 * step;
        let es = EvolutionStrategy {
            covariance: Some(cov),
            sigma: (dssr / n as f64).sqrt(),
            seed: solver.seed.wrapping_add(round as u64),
            ..solver.clone()
        };
        let r = Executor::new(&s, es)
            .start(x.clone())
            .budget(budget)
            .run()?;
        let exact = problem.cost(&r.x);
        // A surrogate evaluation simulates the rough segments only.
        let frac = s.rough_segments() as f64 / problem.segments.len().max(1) as f64;
        let eq = (r.evaluations as f64 * frac).ceil() as u64 + 1;
        full_equivalents += eq;
        stages.push(Stage {
            solver: format!("es-surrogate({} rough segments)", s.rough_segments()),
            cost: exact,
            iterations: r.iterations,
            evaluations: r.evaluations,
            termination: r.termination,
            seconds: t.elapsed().as_secs_f64(),
        });
        // A round that finds nothing better is not the end: the next one
        // draws other candidates around the same centre.
        if exact < cost {
            x = r.x;
            cost = exact;
        }
    }
    Ok((x, cost, stages, full_equivalents))
}

/// The fit so far: the stages done, the evaluations they spent and the
/// point they reached.
struct FitSoFar {
    stages: Vec<Stage>,
    evaluations: u64,
    x: Vec<f64>,
}

impl FitSoFar {
    /// Runs one stage (`solver` from the point so far, within `budget`)
    /// and records it: its stage, its evaluations, its point.
    fn run<'p, S: Solver<Counting<'p, SimulationError>>>(
        &mut self,
        problem: &'p SimulationError,
        solver: S,
        budget: Budget,
    ) -> Result<OptimResult, IdentError> {
        let r = Executor::new(problem, solver)
            .start(self.x.clone())
            .budget(budget)
            .run()?;
        self.stages.push(Stage::from(&r));
        self.evaluations += r.evaluations;
        self.x.clone_from(&r.x);
        Ok(r)
    }
}

/// Simulation-error fit of `form` to `data` (see the module docs): the
/// equation-error start, an optional global search, Levenberg–Marquardt on
/// the residual vector, the polish, and 95 % intervals.
///
/// `report.evaluations` counts full evaluations of the objective, a
/// surrogate evaluation as the fraction of the segments it simulates.
pub fn fit(
    data: &RigidBodyData,
    form: ModelForm,
    bounds: &Bounds,
    settings: &FitSettings,
) -> Result<RigidBodyFit, IdentError> {
    let t0 = Instant::now();
    form.check_identifiable()?;
    data.check_excitation()?;
    let base = RigidBodyParams::default();
    let problem = SimulationError::new(
        data,
        form,
        settings.objective,
        bounds.clone(),
        settings.substeps,
        base,
    )?;
    if form.is_asymmetric() {
        data.check_directions(0.0, 10)?;
    }
    // Two scored samples per parameter at least, whatever the segments.
    crate::excitation::check_length(
        &format!(
            "scored samples of the {} objective",
            settings.objective.label()
        ),
        problem.scored(),
        2 * form.names().len(),
    )?;
    // 1. The start (equation error, or IDIM-LS), clamped into the bounds.
    let mut start_warnings = Vec::new();
    let idim = match &settings.start {
        Start::EquationError => None,
        Start::Idim(_) if form.has_stribeck() => {
            start_warnings.push(
                "started from the equation error: the inverse-model least squares fits the Coulomb laws only".to_owned(),
            );
            None
        }
        Start::Idim(s) => {
            match fit_idim(
                &data.torque,
                &data.velocity,
                OutputKind::Velocity,
                data.ts,
                form,
                s,
            ) {
                Ok(r) => Some(r),
                Err(e) => {
                    start_warnings.push(format!(
                        "started from the equation error: the inverse-model least squares failed ({e})"
                    ));
                    None
                }
            }
        }
    };
    let (start_params, start_stages) = match idim {
        Some(r) => (r.params, r.report.stages),
        None => {
            let lin = fit_linear(data, form, &settings.linear, Some(bounds))?;
            (lin.params, lin.report.stages)
        }
    };
    let mut x = start_params.to_vector(form);
    bounds.clamp(&mut x);
    let mut so_far = FitSoFar {
        stages: start_stages,
        evaluations: 0,
        x,
    };
    // 2. Global search.
    match &settings.global {
        GlobalSearch::None => {}
        GlobalSearch::DifferentialEvolution { solver, budget } => {
            so_far.run(&problem, solver.clone(), *budget)?;
        }
        GlobalSearch::Genetic { solver, budget } => {
            so_far.run(&problem, solver.clone(), *budget)?;
        }
    }
    // 3. Levenberg–Marquardt.
    let mut termination = Termination::ClosedForm;
    let mut cost = f64::NAN;
    if let Some(lm) = &settings.local {
        let r = so_far.run(&problem, lm.clone(), settings.local_budget)?;
        termination = r.termination;
        cost = r.cost;
    }
    if !cost.is_finite() {
        cost = problem.cost(&so_far.x);
        so_far.evaluations += 1;
    }
    // 4. Polish.
    match &settings.polish {
        Polish::None => {}
        Polish::NelderMead { solver, budget } => {
            let r = so_far.run(&problem, solver.clone(), *budget)?;
            termination = r.termination;
            cost = r.cost;
        }
        Polish::Surrogate {
            solver,
            budget,
            rounds,
            step,
            threshold,
        } => {
            let thr = match threshold {
                Some(t) => *t,
                None => 5.0 * crate::conditioning::noise_std(&data.velocity),
            };
            let (xp, cp, st, ev) = surrogate_polish(
                &problem,
                &so_far.x,
                cost,
                solver,
                *budget,
                *rounds,
                *step,
                thr.max(1e-12),
            )?;
            if let Some(last) = st.last() {
                termination = last.termination;
            }
            so_far.stages.extend(st);
            so_far.evaluations += ev;
            so_far.x = xp;
            cost = cp;
        }
    }
    let FitSoFar {
        stages,
        mut evaluations,
        x,
    } = so_far;
    // 5. Intervals.
    let rel = match &settings.local {
        Some(LevenbergMarquardt {
            jacobian:
                JacobianMethod::Forward { relative_step } | JacobianMethod::Central { relative_step },
            ..
        }) => *relative_step,
        None => 1e-2,
    };
    let mut ci = uncertainty::jacobian_intervals(
        &problem,
        &x,
        settings.confidence,
        rel,
        problem.clusters(),
    )?;
    let mut bias = None;
    if settings.confidence == CiMethod::BiasAware && ci.bread.iter().all(|v| v.is_finite()) {
        let sigma = crate::conditioning::noise_std(&data.velocity);
        let (b, ev) = bias::reset_noise_bias(&problem, &x, sigma, &ci.bread, rel);
        evaluations += ev;
        ci.widen_by_bias(&x, &b, bounds);
        bias = Some(b);
    }
    evaluations += ci.evaluations;
    let params = problem.params(&x);
    let names = form.names();
    let mut warnings = start_warnings;
    warnings.extend(ci.warnings.iter().cloned());
    for (i, n) in names.iter().enumerate() {
        let (lo, hi) = (bounds.lower()[i], bounds.upper()[i]);
        let tol = 1e-9 * (hi - lo);
        if x[i] <= lo + tol || x[i] >= hi - tol {
            warnings.push(format!("`{n}` = {} is on its bound [{lo}, {hi}]", x[i]));
        }
    }
    let report = FitReport {
        model: "rigid-body".to_owned(),
        objective: settings.objective.label(),
        parameters: names
            .iter()
            .map(|s| (*s).to_owned())
            .zip(x.iter().copied())
            .collect(),
        ci95: names
            .iter()
            .map(|s| (*s).to_owned())
            .zip(ci.intervals.iter().copied())
            .collect(),
        ci_method: ci.method,
        rmse: cost,
        samples: problem.scored(),
        evaluations,
        seconds: t0.elapsed().as_secs_f64(),
        termination,
        stages,
        warnings,
    };
    Ok(RigidBodyFit {
        params,
        report,
        start: start_params,
        standard_errors: ci.standard_errors,
        bias,
    })
}

/// Cross-validation: the RMSE of fitted rigid-body parameters on held-out
/// records (same objective), one value per record.
pub fn cross_validate(
    params: &RigidBodyParams,
    form: ModelForm,
    objective: Objective,
    substeps: usize,
    held_out: &[RigidBodyData],
) -> Result<Vec<f64>, IdentError> {
    held_out
        .iter()
        .map(|d| {
            let bounds = default_bounds(d, form)?;
            let p = SimulationError::new(d, form, objective, bounds, substeps, *params)?;
            Ok(p.rmse_at(params))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rigid_body::kernel::{self, Segment};
    use crate::rigid_body::testing::{offset_record, stribeck_bounds, synthetic, truth};
    use crate::rigid_body::{Friction, RigidBodyData};

    #[test]
    fn simulation_error_fit_recovers_a_stick_slip_stribeck_body() {
        // Noise-free with stick-slip: the truth is an exact zero of the
        // residuals, but a breakaway that moves by one substep makes the
        // objective piecewise smooth, so the fit ends in a "cell" next to
        // the truth: levels and inertia to 1 %, ws and δ to 5 %.
        let p = RigidBodyParams {
            static_pos: 0.06,
            static_neg: 0.06,
            stribeck_velocity: 0.01,
            exponent: 2.0,
            ..truth()
        };
        let data = synthetic(&p, 2000, 1e-3);
        let form = ModelForm::new(Friction::Stribeck);
        let bounds = stribeck_bounds();
        let objective = Objective::Segmented {
            length: 50,
            start_at_rest: true,
        };
        let problem = SimulationError::new(
            &data,
            form,
            objective,
            bounds.clone(),
            10,
            RigidBodyParams::default(),
        )
        .unwrap();
        let x = p.to_vector(form);
        assert!(
            problem.cost(&x) < 1e-9,
            "the truth is a zero of the residuals"
        );
        let mut settings = FitSettings {
            local_budget: Budget::iterations(12),
            confidence: CiMethod::SegmentSandwich,
            ..FitSettings::default()
        };
        if let Polish::Surrogate { budget, rounds, .. } = &mut settings.polish {
            *budget = Budget::evaluations(200);
            *rounds = 1;
        }
        let r = fit(&data, form, &bounds, &settings).unwrap();
        assert!(r.report.rmse < 1e-4, "{:?}", r.report);
        for (i, (name, v)) in r.report.parameters.iter().enumerate() {
            let tol = if name == "exponent" || name == "stribeck_velocity" {
                0.05
            } else {
                0.01
            };
            assert!(
                (v / x[i] - 1.0).abs() < tol,
                "{name}: {v} vs {} ({:?})",
                x[i],
                r.report
            );
        }
        assert_eq!(r.report.parameters.len(), 6);
        assert!(
            r.report
                .stages
                .iter()
                .any(|s| s.solver.starts_with("es-surrogate"))
        );
    }

    #[test]
    fn the_whole_fit_is_bitwise_identical_on_one_and_two_threads() {
        use rand::RngExt as _;
        let p = RigidBodyParams {
            static_pos: 0.06,
            static_neg: 0.06,
            stribeck_velocity: 0.01,
            ..truth()
        };
        let clean = synthetic(&p, 1000, 1e-3);
        let mut rng = ispkit_data::seed::rng(9);
        let w: Vec<f64> = clean
            .velocity()
            .iter()
            .map(|v| v + 2e-4 * rng.sample::<f64, _>(rand_distr::StandardNormal))
            .collect();
        let data = RigidBodyData::new(clean.torque().to_vec(), w, 1e-3).unwrap();
        let mut settings = FitSettings {
            local_budget: Budget::iterations(4),
            ..FitSettings::default()
        };
        if let Polish::Surrogate { budget, rounds, .. } = &mut settings.polish {
            *budget = Budget::evaluations(64);
            *rounds = 1;
        }
        let run = || {
            fit(
                &data,
                ModelForm::new(Friction::Stribeck),
                &stribeck_bounds(),
                &settings,
            )
            .unwrap()
        };
        let pool = |n: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .unwrap()
        };
        let a = pool(1).install(run);
        let b = pool(2).install(run);
        for (x, y) in a.report.parameters.iter().zip(&b.report.parameters) {
            assert_eq!(x.1.to_bits(), y.1.to_bits(), "{}", x.0);
        }
        for (x, y) in a.report.ci95.iter().zip(&b.report.ci95) {
            assert_eq!(
                (x.1[0].to_bits(), x.1[1].to_bits()),
                (y.1[0].to_bits(), y.1[1].to_bits()),
                "{}",
                x.0
            );
        }
        assert_eq!(a.report.rmse.to_bits(), b.report.rmse.to_bits());
        assert_eq!(a.report.evaluations, b.report.evaluations);
    }

    #[test]
    fn cross_validation_rmse_on_held_out_records() {
        // The paper verifies its model on four further records: the RMSE of
        // the fitted parameters on records they were not fitted to.
        let p = RigidBodyParams {
            static_pos: 0.06,
            static_neg: 0.06,
            stribeck_velocity: 0.01,
            ..truth()
        };
        let form = ModelForm::new(Friction::Stribeck);
        let objective = Objective::Segmented {
            length: 50,
            start_at_rest: true,
        };
        let held_out = [synthetic(&p, 1200, 1e-3), synthetic(&p, 900, 2e-3)];
        let exact = cross_validate(&p, form, objective, 10, &held_out).unwrap();
        assert_eq!(exact.len(), 2);
        assert!(exact.iter().all(|r| *r < 1e-9), "{exact:?}");
        let off = RigidBodyParams {
            coulomb_pos: 0.042,
            coulomb_neg: 0.042,
            ..p
        };
        let worse = cross_validate(&off, form, objective, 10, &held_out).unwrap();
        assert!(worse.iter().all(|r| *r > 1e-4), "{worse:?}");
    }

    #[test]
    fn simulation_error_fit_is_exact_without_stick() {
        // The axis never stops (u > Tc throughout): the objective is smooth,
        // and Levenberg-Marquardt with small central differences recovers
        // the truth of a Coulomb + viscous body to 1e-7.
        let p = truth();
        let n = 1500;
        let u: Vec<f64> = (0..n)
            .map(|k| 0.1 + 0.05 * (std::f64::consts::TAU * 2.0 * k as f64 * 1e-3).sin())
            .collect();
        let seg = [Segment {
            start: 0,
            periods: n - 1,
            w0: 0.0,
            score_start: true,
        }];
        let w = kernel::reference_residuals(&p.coefs(), &u, &vec![0.0; n], &seg, 1e-3, 10);
        let data = RigidBodyData::new(u, w, 1e-3).unwrap();
        let form = ModelForm::new(Friction::Coulomb);
        let bounds = Bounds::new(&[
            ("inertia", 0.01, 0.2),
            ("coulomb", 0.0, 0.2),
            ("viscous", 0.0, 0.1),
        ])
        .unwrap();
        let settings = FitSettings {
            local: Some(LevenbergMarquardt {
                jacobian: JacobianMethod::Central {
                    relative_step: 1e-6,
                },
                ..LevenbergMarquardt::default()
            }),
            polish: Polish::None,
            confidence: CiMethod::Jacobian,
            ..FitSettings::default()
        };
        let r = fit(&data, form, &bounds, &settings).unwrap();
        let x = p.to_vector(form);
        for (i, (name, v)) in r.report.parameters.iter().enumerate() {
            assert!((v / x[i] - 1.0).abs() < 1e-7, "{name}: {v} vs {}", x[i]);
        }
        assert!(
            r.report.termination.is_converged(),
            "{:?}",
            r.report.termination
        );
    }

    #[test]
    fn an_inverse_model_start_recovers_the_offset_and_says_where_it_applies() {
        // The noise-free stick-slip record of the equation-error tests, with
        // an offset, fitted by simulation error from IDIM-LS on its rate.
        let (p, data) = offset_record();
        let form = ModelForm {
            friction: Friction::Coulomb,
            offset: true,
        };
        let bounds = Bounds::new(&[
            ("inertia", 0.01, 0.2),
            ("coulomb", 0.0, 0.2),
            ("viscous", 0.0, 0.1),
            ("offset", -0.05, 0.05),
        ])
        .unwrap();
        let settings = FitSettings {
            local_budget: Budget::iterations(12),
            polish: Polish::None,
            confidence: CiMethod::SegmentSandwich,
            start: Start::Idim(IdimSettings::default()),
            ..FitSettings::default()
        };
        let r = fit(&data, form, &bounds, &settings).unwrap();
        assert_eq!(r.report.stages[0].solver, "idim-ls");
        let x = p.to_vector(form);
        for (i, (name, v)) in r.report.parameters.iter().enumerate().take(3) {
            assert!((v / x[i] - 1.0).abs() < 0.01, "{name}: {v} vs {}", x[i]);
        }
        assert!((r.params.offset - 0.004).abs() < 3e-4, "{:?}", r.params);
        assert!(r.report.rmse < 1e-3, "{}", r.report.rmse);
        // A Stribeck law: the equation-error start, and a warning that says so.
        let sb = FitSettings {
            local_budget: Budget::iterations(2),
            polish: Polish::None,
            confidence: CiMethod::Jacobian,
            start: Start::Idim(IdimSettings::default()),
            ..FitSettings::default()
        };
        let r = fit(
            &data,
            ModelForm::new(Friction::Stribeck),
            &stribeck_bounds(),
            &sb,
        )
        .unwrap();
        assert_ne!(r.report.stages[0].solver, "idim-ls");
        assert!(
            r.report.warnings[0].contains("fits the Coulomb laws only"),
            "{:?}",
            r.report.warnings
        );
    }
}
