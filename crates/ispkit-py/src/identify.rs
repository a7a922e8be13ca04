//! `ispkit.identify`: the fits of `ispkit identify` on arrays, their report
//! the content of `ispkit identify --json`.

use std::collections::BTreeMap;
use std::time::Instant;

use ispkit_ident::error::IdentError;
use ispkit_ident::identify::{Optimizer, RigidBodyError, rigid_body, rigid_body_settings};
use ispkit_ident::rigid_body::{Friction, ModelForm, Objective, OutputKind, RigidBodyData};
use ispkit_ident::uncertainty::CiMethod;
use pyo3::prelude::*;

use crate::convert::{floats, to_python};
use crate::errors::{DataError, FitError};

/// An identification error as the exception of its kind: data that cannot
/// be used as [`DataError`], everything else as [`FitError`].
fn ident_error(e: &IdentError) -> PyErr {
    match e {
        IdentError::LengthMismatch { .. }
        | IdentError::TooFewSamples { .. }
        | IdentError::NonFinite { .. }
        | IdentError::NonMonotonicTime { .. }
        | IdentError::IrregularSampling { .. } => DataError::new_err(e.to_string()),
        _ => FitError::new_err(e.to_string()),
    }
}

/// `value`, one of `accepted` (the command line's spellings), or a
/// [`FitError`] naming the argument and what is accepted.
fn choice<'a>(argument: &str, value: &str, accepted: &[&'a str]) -> PyResult<&'a str> {
    accepted
        .iter()
        .find(|a| **a == value)
        .copied()
        .ok_or_else(|| {
            FitError::new_err(format!(
                "{argument}={value:?}: accepted: {}",
                accepted.join(", ")
            ))
        })
}

/// Fits a model to a record, as `ispkit identify --json` does, and returns
/// its report as a dict (`parameters`, `ci95`, `rmse`, ..., `seconds`).
///
/// `model` is `"rigid-body"` (a rigid body with friction, from the torque,
/// or the voltage times `input_gain`, and a rate or an angle) or
/// `"first-order-pm"` (Eq. (19) split by direction, from u to w2). The
/// other arguments are those of the command line, in its units; `bounds`
/// maps parameter names to `(lower, upper)`. With `model_file`, a
/// rigid-body fit also writes the compensator's model file there (the
/// `model.toml` of `ispkit identify --out`), which a scenario's
/// `compensator.file` names. The GIL is released while it
/// fits.
#[pyfunction]
#[pyo3(signature = (
    model, input, output, ts = None, input_gain = 1.0, output_kind = "velocity",
    friction = "stribeck", asymmetric = false, objective = "segmented", segment = 50,
    optimizer = "local", seed = 1, intervals = "bias-aware", bounds = None, model_file = None
))]
#[allow(clippy::too_many_arguments)]
pub fn identify<'py>(
    py: Python<'py>,
    model: &str,
    input: &Bound<'py, PyAny>,
    output: &Bound<'py, PyAny>,
    ts: Option<f64>,
    input_gain: f64,
    output_kind: &str,
    friction: &str,
    asymmetric: bool,
    objective: &str,
    segment: usize,
    optimizer: &str,
    seed: u64,
    intervals: &str,
    bounds: Option<BTreeMap<String, (f64, f64)>>,
    model_file: Option<std::path::PathBuf>,
) -> PyResult<Bound<'py, PyAny>> {
    let started = Instant::now();
    let model = choice(
        "model",
        model,
        &["rigid-body", "first-order-pm", "velocity-loop"],
    )?;
    if model_file.is_some() && model != "rigid-body" {
        return Err(FitError::new_err(
            "model_file: only a rigid-body fit writes a compensator model",
        ));
    }
    let input = floats("input", input)?;
    let output = floats("output", output)?;
    let mut report = match model {
        "first-order-pm" => {
            use ispkit_ident::first_order::{FirstOrderData, Split, fit_least_squares};
            let u: Vec<f64> = input.iter().map(|v| v * input_gain).collect();
            let fit = py
                .detach(|| {
                    let data = FirstOrderData::new(output, u, None)?;
                    fit_least_squares(&data, Split::Direction)
                })
                .map_err(|e| ident_error(&e))?;
            serde_json::to_value(&fit.report).map_err(crate::errors::json)?
        }
        "rigid-body" => {
            let ts = ts.ok_or_else(|| {
                FitError::new_err("ts: a rigid-body fit needs the sample period, s")
            })?;
            if !(ts.is_finite() && ts > 0.0) {
                return Err(FitError::new_err(format!(
                    "ts={ts}: the sample period must be a positive number of seconds"
                )));
            }
            let kind = match choice("output_kind", output_kind, &["velocity", "position"])? {
                "position" => OutputKind::Position,
                _ => OutputKind::Velocity,
            };
            let law = choice("friction", friction, &["coulomb", "stribeck"])?;
            let friction = match (law, asymmetric) {
                ("coulomb", false) => Friction::Coulomb,
                ("coulomb", true) => Friction::AsymmetricCoulomb,
                (_, false) => Friction::Stribeck,
                (_, true) => Friction::AsymmetricStribeck,
            };
            let objective = match choice("objective", objective, &["one-step", "segmented"])? {
                "one-step" => Objective::OneStep,
                _ => Objective::Segmented {
                    length: segment,
                    start_at_rest: true,
                },
            };
            let optimizer = match choice("optimizer", optimizer, &["local", "de", "ga"])? {
                "de" => Optimizer::DifferentialEvolution,
                "ga" => Optimizer::Genetic,
                _ => Optimizer::Local,
            };
            let confidence = match choice(
                "intervals",
                intervals,
                &[
                    "jacobian",
                    "segment-sandwich",
                    "hessian-sandwich",
                    "bias-aware",
                ],
            )? {
                "jacobian" => CiMethod::Jacobian,
                "segment-sandwich" => CiMethod::SegmentSandwich,
                "hessian-sandwich" => CiMethod::HessianSandwich,
                _ => CiMethod::BiasAware,
            };
            let given: Vec<(String, f64, f64)> = bounds
                .unwrap_or_default()
                .into_iter()
                .map(|(k, (lo, hi))| (k, lo, hi))
                .collect();
            let settings = rigid_body_settings(objective, optimizer, seed, confidence);
            let identification = py
                .detach(|| {
                    let data =
                        RigidBodyData::from_columns(&input, input_gain, &output, kind, ts, 20.0)
                            .map_err(RigidBodyError::Fit)?;
                    rigid_body(&data, ModelForm::new(friction), &given, settings)
                })
                .map_err(|e| match &e {
                    RigidBodyError::Fit(i) => ident_error(i),
                    RigidBodyError::Bounds(ispkit_ident::identify::BoundsError::Defaults(i)) => {
                        ident_error(i)
                    }
                    _ => FitError::new_err(format!("bounds: {e}")),
                })?;
            let fit = &identification.fit;
            if let Some(path) = &model_file {
                ispkit_paper::rigid_body::model_file(&fit.params, friction, fit.report.rmse)
                    .write(path)
                    .map_err(crate::errors::sim)?;
            }
            serde_json::to_value(&fit.report).map_err(crate::errors::json)?
        }
        _ => {
            return Err(FitError::new_err(
                "model=\"velocity-loop\" is not available from Python; \
                 use `ispkit identify --model velocity-loop`",
            ));
        }
    };
    if let Some(obj) = report.as_object_mut() {
        obj.insert(
            "seconds".into(),
            serde_json::json!(started.elapsed().as_secs_f64()),
        );
    }
    to_python(py, &report)
}
