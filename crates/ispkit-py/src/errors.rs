//! The package's exceptions, all subclasses of `ValueError`, and the
//! mapping of the libraries' errors onto them. Each message is the one the
//! command line prints after `error: `.

use ispkit_sim::SimError;
use pyo3::PyErr;
use pyo3::exceptions::PyValueError;

pyo3::create_exception!(
    ispkit,
    ScenarioError,
    PyValueError,
    "A scenario that does not parse or validate; the message names the file, line and key."
);
pyo3::create_exception!(
    ispkit,
    DataError,
    PyValueError,
    "Data that cannot be used: a CSV file, a log column or an array (not finite, of the wrong length)."
);
pyo3::create_exception!(
    ispkit,
    FitError,
    PyValueError,
    "An identification that cannot be set up or does not converge."
);
pyo3::create_exception!(
    ispkit,
    SimulationError,
    PyValueError,
    "A simulation that cannot be run (a campaign's thread pool)."
);

/// A simulator error as the exception of its kind: data files as
/// [`DataError`], everything else (parse, keys, files the scenario names)
/// as [`ScenarioError`].
pub fn sim(e: SimError) -> PyErr {
    match e {
        SimError::Table(_) => DataError::new_err(e.to_string()),
        _ => ScenarioError::new_err(e.to_string()),
    }
}

/// A scenario error with the scenario's origin (its file) first, as the
/// command line says it: `scenarios/cb1-pa.toml: `plant.inertia`: ...`.
pub fn sim_at(origin: &str, e: SimError) -> PyErr {
    match e {
        SimError::Table(_) => DataError::new_err(format!("{origin}: {e}")),
        _ => ScenarioError::new_err(format!("{origin}: {e}")),
    }
}

/// A serialization failure (never expected: every result serializes).
pub fn json(e: serde_json::Error) -> PyErr {
    PyValueError::new_err(format!("serializing the result: {e}"))
}
