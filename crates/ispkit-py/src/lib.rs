//! The native module `ispkit._ispkit` of the Python package `ispkit`: the
//! library crates (`ispkit-sim`, `ispkit-ident`, `ispkit-paper`) behind a
//! Python API, with numpy arrays in and out. The package's `__init__.py`
//! re-exports it; `ispkit/__init__.pyi` holds its typed stubs.
//!
//! Numbers are in the units the command line uses (deg/s at the
//! controller's interface, V, s). Every long call releases the GIL.

mod campaign;
mod controller;
mod convert;
mod errors;
mod identify;
mod reproduce;
mod scenario;

use pyo3::prelude::*;

/// The module: its classes, functions and exceptions.
#[pymodule]
fn _ispkit(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("ScenarioError", py.get_type::<errors::ScenarioError>())?;
    m.add("DataError", py.get_type::<errors::DataError>())?;
    m.add("FitError", py.get_type::<errors::FitError>())?;
    m.add("SimulationError", py.get_type::<errors::SimulationError>())?;
    m.add_class::<scenario::PyScenario>()?;
    m.add_class::<campaign::RunResult>()?;
    m.add_class::<controller::Controller>()?;
    m.add_function(wrap_pyfunction!(campaign::run, m)?)?;
    m.add_function(wrap_pyfunction!(campaign::merge, m)?)?;
    m.add_function(wrap_pyfunction!(campaign::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(campaign::sweep, m)?)?;
    m.add_function(wrap_pyfunction!(identify::identify, m)?)?;
    m.add_function(wrap_pyfunction!(reproduce::reproduce, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
