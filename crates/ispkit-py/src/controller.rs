//! `ispkit.Controller`: a scenario's whole controller run on logged
//! signals (`ispkit replay controller`) or one period at a time.

use ispkit_core::controller::{Measurements, Mode};
use ispkit_sim::Table;
use ispkit_sim::replay::{ControllerError, OUTPUT_COLUMNS, ScenarioController, output_row};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{floats, table_to_dict};
use crate::errors::{DataError, ScenarioError};
use crate::scenario::PyScenario;

/// The columns of a log the controller reads, each optional here (the
/// library names the one it needs and lacks).
const LOG_COLUMNS: [&str; 10] = [
    "w1", "w2", "theta2", "theta_e", "theta_E", "w2A", "w_obs", "w1_gyro", "w2_hat", "w2a_hat",
];

/// A scenario's controller (velocity loop, NFFCS, MRAC, observer,
/// supervisor) built at rest, and the periods it has run.
#[pyclass(module = "ispkit")]
pub struct Controller {
    controller: ScenarioController,
    /// The controller built at rest, for `reset`.
    initial: ScenarioController,
    mode: Mode,
    /// Periods run since it was built or reset.
    periods: usize,
}

#[pymethods]
impl Controller {
    /// Builds the scenario's controller (and its compensator model).
    #[new]
    fn new(scenario: PyRef<'_, PyScenario>) -> PyResult<Controller> {
        let controller = ispkit_sim::replay::controller(&scenario.scenario, &scenario.base)
            .map_err(|e| match e {
                ControllerError::Scenario(e) => crate::errors::sim(e),
                ControllerError::Build(e) => {
                    ScenarioError::new_err(format!("{}: {e}", scenario.origin))
                }
            })?;
        Ok(Controller {
            initial: controller.clone(),
            controller,
            mode: scenario.scenario.controller.mode,
            periods: 0,
        })
    }

    /// Runs the controller on a log, a dict of equally long float
    /// sequences (`w1`, `w2`, `theta2`, deg/s and deg, and for the MRAC
    /// `theta_e`, `theta_E`, `w2A`; an optional `w_obs` replaces the
    /// observer; or a run's recorded signals as `simulate` returns them),
    /// from the state it is in, as `ispkit replay controller` does. Returns
    /// its output as a dict of numpy arrays: `k`, `v`, `u`, `ff`, `w_obs`,
    /// `s0`, `fallback`, `status`. The GIL is released while it runs.
    fn run<'py>(
        &mut self,
        py: Python<'py>,
        log: &Bound<'py, PyDict>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let mut names = Vec::new();
        let mut columns = Vec::new();
        for (k, v) in log.iter() {
            let name: String = k
                .extract()
                .map_err(|_| PyTypeError::new_err("a log's keys are column names (str)"))?;
            if !LOG_COLUMNS.contains(&name.as_str()) {
                continue;
            }
            columns.push(floats(&format!("column `{name}`"), &v)?);
            names.push(name);
        }
        let rows = columns.first().map_or(0, Vec::len);
        if let Some((name, c)) = names.iter().zip(&columns).find(|(_, c)| c.len() != rows) {
            return Err(DataError::new_err(format!(
                "column `{name}` has {} values but `{}` has {rows}: a log's columns are equally long",
                c.len(),
                names.first().map_or("", String::as_str)
            )));
        }
        let mut table = Table::with_columns(&names);
        table.reserve(rows);
        let mut row = vec![0.0; names.len()];
        for k in 0..rows {
            for (r, c) in row.iter_mut().zip(&columns) {
                *r = c[k];
            }
            table.push_row(&row);
        }
        let mode = self.mode;
        let controller = &mut self.controller;
        let out = py
            .detach(|| ispkit_sim::replay::replay(controller, mode, &table))
            .map_err(|e| DataError::new_err(format!("log: {e}")))?;
        self.periods += rows;
        table_to_dict(py, &out)
    }

    /// Runs one period on one set of measurements (deg/s, deg); `w_obs`, if
    /// given, replaces the observer. Returns the period's output as a dict
    /// (`k` counts the periods since the controller was built or reset).
    #[pyo3(signature = (w1, w2, theta2, theta_e = 0.0, theta_E = 0.0, w2A = 0.0, w_obs = None))]
    #[allow(non_snake_case)]
    #[allow(clippy::too_many_arguments)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        w1: f64,
        w2: f64,
        theta2: f64,
        theta_e: f64,
        theta_E: f64,
        w2A: f64,
        w_obs: Option<f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let m = Measurements {
            w1,
            w2,
            theta2,
            theta_e,
            theta_big_e: theta_E,
            w2a: w2A,
        };
        let o = self.controller.update(&m, w_obs);
        let row = output_row(self.periods, &o);
        self.periods += 1;
        let dict = PyDict::new(py);
        for (name, v) in OUTPUT_COLUMNS.iter().zip(row) {
            if *name == "k" || *name == "status" {
                dict.set_item(*name, v as u64)?;
            } else {
                dict.set_item(*name, v)?;
            }
        }
        Ok(dict)
    }

    /// Returns the controller to rest, as built.
    fn reset(&mut self) {
        self.controller = self.initial.clone();
        self.periods = 0;
    }

    /// Periods run since it was built or reset.
    #[getter]
    fn periods(&self) -> usize {
        self.periods
    }
}
