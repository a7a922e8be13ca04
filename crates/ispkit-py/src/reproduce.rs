//! `ispkit.reproduce`: the paper's procedure on the built-in platform (or a
//! scenario), its result the content of `ispkit reproduce --json`.

use ispkit_paper::{PaperError, Plan};
use pyo3::prelude::*;

use crate::convert::to_python;
use crate::errors::{DataError, FitError, ScenarioError};
use crate::scenario::PyScenario;

/// A procedure error as the exception of its kind.
fn paper_error(e: PaperError) -> PyErr {
    match e {
        PaperError::Table(_) => DataError::new_err(e.to_string()),
        e if e.is_bad_input() => ScenarioError::new_err(e.to_string()),
        e => FitError::new_err(e.to_string()),
    }
}

/// Runs the paper's procedure (identification, NFFCS, Table I, the
/// tracking simulation, the campaigns of each controller, s0 statistics,
/// the what-ifs) on `platform` (default: the built-in paper platform), the
/// quick plan if `quick`, as `ispkit reproduce --json` does, and returns
/// its JSON content as a dict (its `seconds` is this run's own time). No
/// report is written. The GIL is released while it runs.
#[pyfunction]
#[pyo3(signature = (quick = false, platform = None, threads = None))]
pub fn reproduce<'py>(
    py: Python<'py>,
    quick: bool,
    platform: Option<PyRef<'_, PyScenario>>,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyAny>> {
    let (scenario, base) = match platform {
        Some(p) => (p.scenario.clone(), p.base.clone()),
        None => (
            ispkit_paper::platform::default_platform().map_err(paper_error)?,
            std::path::PathBuf::from("."),
        ),
    };
    let mut plan = if quick {
        Plan::quick()
    } else {
        Plan::full(&scenario)
    };
    plan.threads = threads;
    let changes = ispkit_paper::reproduction::default_changes().map_err(paper_error)?;
    let (reproduction, _runs) = py
        .detach(|| {
            ispkit_paper::reproduce(
                &scenario,
                &base,
                &plan,
                &changes,
                &mut ispkit_paper::progress::Silent,
            )
        })
        .map_err(paper_error)?;
    to_python(py, &reproduction)
}
