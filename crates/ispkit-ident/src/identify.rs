//! The settings of a rigid-body fit as a user states them (the friction
//! law, the objective, which global search with which seed, how the
//! intervals are computed, bounds for some parameters) turned into the
//! settings of the [rigid-body fit](mod@crate::rigid_body): what `ispkit
//! identify --model rigid-body` and the Python package's `identify` both
//! run; and the typed report of every model's fit ([`IdentifyReport`]).

mod report;

pub use report::{
    FitOutcome, IdentifyReport, IdimReport, IdimValidation, Validation, VelocityLoopReport,
};

use crate::error::IdentError;
use crate::optimize::{Bounds, Budget, DifferentialEvolution, GeneticAlgorithm};
use crate::rigid_body::{
    self, FitSettings, GlobalSearch, ModelForm, Objective, RigidBodyData, RigidBodyFit,
};
use crate::uncertainty::CiMethod;

/// Objective evaluations of a rigid-body fit's global search.
pub const GLOBAL_EVALUATIONS: u64 = 2000;

/// The global search before the local one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Optimizer {
    /// None: the local search from the equation-error start.
    Local,
    /// Differential evolution.
    DifferentialEvolution,
    /// The paper's genetic algorithm.
    Genetic,
}

/// Why a rigid-body fit's bounds could not be made.
#[derive(Debug, thiserror::Error)]
pub enum BoundsError {
    /// The data give no default bounds.
    #[error(transparent)]
    Defaults(IdentError),
    /// A bound names no parameter of the model.
    #[error("no parameter `{name}` in this model (it has: {known})")]
    Unknown {
        /// The name given.
        name: String,
        /// The model's parameters, comma-separated.
        known: String,
    },
    /// A bound is not a finite interval.
    #[error(transparent)]
    Invalid(IdentError),
}

/// The bounds of a fit of `form` to `data`: the defaults the data give,
/// with the parameters of `given` (name, lower, upper) replaced.
///
/// # Errors
///
/// [`BoundsError`]: no defaults, an unknown name, or an invalid interval.
pub fn rigid_body_bounds(
    data: &RigidBodyData,
    form: ModelForm,
    given: &[(String, f64, f64)],
) -> Result<Bounds, BoundsError> {
    let defaults = rigid_body::default_bounds(data, form).map_err(BoundsError::Defaults)?;
    if given.is_empty() {
        return Ok(defaults);
    }
    let names = form.names();
    if let Some((name, ..)) = given.iter().find(|g| !names.contains(&g.0.as_str())) {
        return Err(BoundsError::Unknown {
            name: name.clone(),
            known: names.join(", "),
        });
    }
    let spec: Vec<(String, f64, f64)> = names
        .iter()
        .enumerate()
        .map(|(i, n)| {
            given.iter().find(|g| g.0 == *n).cloned().unwrap_or((
                (*n).to_owned(),
                defaults.lower()[i],
                defaults.upper()[i],
            ))
        })
        .collect();
    Bounds::new(&spec).map_err(BoundsError::Invalid)
}

/// The fit settings of `objective`, the global search `optimizer` (seeded
/// with `seed`, [`GLOBAL_EVALUATIONS`] evaluations) and the intervals
/// `confidence`; the rest default.
pub fn rigid_body_settings(
    objective: Objective,
    optimizer: Optimizer,
    seed: u64,
    confidence: CiMethod,
) -> FitSettings {
    let global = match optimizer {
        Optimizer::Local => GlobalSearch::None,
        Optimizer::DifferentialEvolution => GlobalSearch::DifferentialEvolution {
            solver: DifferentialEvolution {
                seed,
                ..DifferentialEvolution::default()
            },
            budget: Budget::evaluations(GLOBAL_EVALUATIONS),
        },
        Optimizer::Genetic => GlobalSearch::Genetic {
            solver: GeneticAlgorithm {
                seed,
                ..GeneticAlgorithm::default()
            },
            budget: Budget::evaluations(GLOBAL_EVALUATIONS),
        },
    };
    FitSettings {
        objective,
        global,
        confidence,
        ..FitSettings::default()
    }
}

/// A rigid-body fit as stated: its form, bounds and settings, and the fit.
#[derive(Debug)]
pub struct RigidBodyIdentification {
    /// The model's form.
    pub form: ModelForm,
    /// The bounds searched.
    pub bounds: Bounds,
    /// The fit's settings.
    pub settings: FitSettings,
    /// The fit (its report is `ispkit identify --json`'s content).
    pub fit: RigidBodyFit,
}

/// Why a stated rigid-body fit failed.
#[derive(Debug, thiserror::Error)]
pub enum RigidBodyError {
    /// Its bounds could not be made.
    #[error(transparent)]
    Bounds(#[from] BoundsError),
    /// The fit failed.
    #[error(transparent)]
    Fit(IdentError),
}

/// Fits `form` to `data` within [`rigid_body_bounds`] with
/// [`rigid_body_settings`].
///
/// # Errors
///
/// [`RigidBodyError`]: the bounds, or the fit.
pub fn rigid_body(
    data: &RigidBodyData,
    form: ModelForm,
    given_bounds: &[(String, f64, f64)],
    settings: FitSettings,
) -> Result<RigidBodyIdentification, RigidBodyError> {
    let bounds = rigid_body_bounds(data, form, given_bounds)?;
    let fit = rigid_body::fit(data, form, &bounds, &settings).map_err(RigidBodyError::Fit)?;
    Ok(RigidBodyIdentification {
        form,
        bounds,
        settings,
        fit,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_given_bound_replaces_the_default_and_the_others_stay() {
        let data = crate::ident1::record().unwrap();
        let form = crate::ident1::form();
        let defaults = rigid_body::default_bounds(&data, form).unwrap();
        let names = form.names();
        let i = names.iter().position(|n| *n == "inertia").unwrap();
        let b = rigid_body_bounds(&data, form, &[("inertia".to_owned(), 1.7e-4, 3.5e-3)]).unwrap();
        assert_eq!((b.lower()[i], b.upper()[i]), (1.7e-4, 3.5e-3));
        for j in (0..names.len()).filter(|j| *j != i) {
            assert_eq!(
                (b.lower()[j].to_bits(), b.upper()[j].to_bits()),
                (defaults.lower()[j].to_bits(), defaults.upper()[j].to_bits())
            );
        }
    }

    #[test]
    fn an_unknown_or_empty_bound_is_refused() {
        let data = crate::ident1::record().unwrap();
        let form = crate::ident1::form();
        let e = rigid_body_bounds(&data, form, &[("inertai".to_owned(), 1.0, 2.0)]).unwrap_err();
        assert!(matches!(&e, BoundsError::Unknown { name, .. } if name == "inertai"));
        assert!(e.to_string().contains("(it has: "), "{e}");
        let e = rigid_body_bounds(&data, form, &[("inertia".to_owned(), 2.0, 1.0)]).unwrap_err();
        assert!(matches!(e, BoundsError::Invalid(_)));
    }

    #[test]
    fn the_optimizer_is_seeded_with_its_budget() {
        let s = rigid_body_settings(
            Objective::OneStep,
            Optimizer::Genetic,
            9,
            CiMethod::Jacobian,
        );
        match s.global {
            GlobalSearch::Genetic { solver, budget } => {
                assert_eq!(solver.seed, 9);
                assert_eq!(budget, Budget::evaluations(GLOBAL_EVALUATIONS));
            }
            other => panic!("{other:?}"),
        }
        let s = rigid_body_settings(Objective::OneStep, Optimizer::Local, 9, CiMethod::Jacobian);
        assert!(matches!(s.global, GlobalSearch::None));
    }
}
