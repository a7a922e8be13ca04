//! Campaigns (`run`, `merge`), one experiment's signals (`simulate`) and
//! sweeps (`sweep`): the simulator's runs of `ispkit run` and `ispkit
//! sweep`, with the GIL released while they simulate.

use ispkit_sim::campaign::{CampaignResult, Shard, run_campaign};
use ispkit_sim::sweep::SweepError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::convert::{floats, table_to_dict, to_python};
use crate::errors::{ScenarioError, SimulationError, sim};
use crate::scenario::PyScenario;

/// What a campaign (or a shard of one) gave: the content of `ispkit run
/// --json`.
#[pyclass(module = "ispkit", frozen)]
pub struct RunResult {
    result: CampaignResult,
}

#[pymethods]
impl RunResult {
    /// Mean isolation over the experiments, % (Eq. (1)).
    #[getter]
    fn isolation_percent(&self) -> f64 {
        self.result.isolation_percent
    }

    /// Sample standard deviation of the isolation, percentage points.
    #[getter]
    fn isolation_std(&self) -> f64 {
        self.result.isolation_std
    }

    /// Mean RMS ratio, %.
    #[getter]
    fn rms_percent(&self) -> f64 {
        self.result.rms_percent
    }

    /// The scenario's name.
    #[getter]
    fn scenario(&self) -> String {
        self.result.scenario.clone()
    }

    /// The campaign's base seed.
    #[getter]
    fn base_seed(&self) -> u64 {
        self.result.base_seed
    }

    /// Experiments in the whole campaign.
    #[getter]
    fn total_experiments(&self) -> u64 {
        self.result.total_experiments
    }

    /// The shard these results are, `(index, count)`; `(0, 1)` for a whole
    /// campaign.
    #[getter]
    fn shard(&self) -> (u32, u32) {
        (self.result.shard.index, self.result.shard.count)
    }

    /// The scenario's fingerprint (shards of one campaign share it).
    #[getter]
    fn fingerprint(&self) -> Option<String> {
        self.result.fingerprint.clone()
    }

    /// Each experiment as a dict (`index`, `seed`, `isolation_percent`,
    /// `rms_percent`, ..., `diverged_at_s`), by index.
    #[getter]
    fn experiments<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, &self.result.experiments)
    }

    /// The whole result as a dict: the content of `ispkit run --json`.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, &self.result)
    }

    /// The text `ispkit run --json` prints (without its final newline).
    fn to_json(&self) -> PyResult<String> {
        serde_json::to_string_pretty(&self.result).map_err(crate::errors::json)
    }

    /// Reads a result back from the JSON of `to_json` or a `summary.json`.
    #[staticmethod]
    fn from_json(text: &str) -> PyResult<RunResult> {
        let result = serde_json::from_str(text).map_err(|e| {
            crate::errors::DataError::new_err(format!("not a campaign summary: {e}"))
        })?;
        Ok(RunResult { result })
    }

    fn __repr__(&self) -> String {
        format!(
            "RunResult(scenario={:?}, experiments={}, isolation_percent={})",
            self.result.scenario,
            self.result.experiments.len(),
            self.result.isolation_percent
        )
    }
}

/// The shard `(i, n)`, checked as `--shard i/n` is.
fn shard_of(shard: Option<(u32, u32)>) -> PyResult<Shard> {
    match shard {
        Some((i, n)) => Shard::parse(&format!("{i}/{n}")).map_err(sim),
        None => Ok(Shard::WHOLE),
    }
}

/// A simulator error from inside a campaign: a thread pool that could not
/// be built (`--threads`).
fn campaign_error(e: ispkit_sim::SimError) -> PyErr {
    SimulationError::new_err(e.to_string())
}

/// Runs a seeded campaign of `experiments` experiments (default: the
/// scenario's `experiments.count`), optionally only its shard `(i, n)`
/// (experiments k with k mod n = i), on `threads` threads (default: one
/// per core), as `ispkit run` does. The GIL is released while it runs.
#[pyfunction]
#[pyo3(signature = (scenario, experiments = None, seed = None, threads = None, shard = None))]
pub fn run(
    py: Python<'_>,
    scenario: PyRef<'_, PyScenario>,
    experiments: Option<u64>,
    seed: Option<u64>,
    threads: Option<usize>,
    shard: Option<(u32, u32)>,
) -> PyResult<RunResult> {
    let experiment = scenario.experiment(seed)?;
    drop(scenario);
    let n = experiments.unwrap_or(u64::from(experiment.scenario().experiments.count));
    if n == 0 {
        return Err(ScenarioError::new_err("experiments must be at least 1"));
    }
    let shard = shard_of(shard)?;
    let result = py
        .detach(|| run_campaign(&experiment, n, shard, threads, false, &|_| {}))
        .map_err(campaign_error)?;
    Ok(RunResult { result })
}

/// Joins the results of the shards of one campaign into the result of the
/// whole campaign, as `ispkit merge` does.
#[pyfunction]
pub fn merge(parts: Vec<PyRef<'_, RunResult>>) -> PyResult<RunResult> {
    let parts: Vec<CampaignResult> = parts.iter().map(|p| p.result.clone()).collect();
    let result = CampaignResult::merge(parts).map_err(sim)?;
    Ok(RunResult { result })
}

/// One experiment's recorded signals (the columns of the CSV files of
/// `ispkit run --out`) as a dict of numpy float64 arrays. The GIL is
/// released while it runs.
#[pyfunction]
#[pyo3(signature = (scenario, experiment = 0, seed = None))]
pub fn simulate<'py>(
    py: Python<'py>,
    scenario: PyRef<'_, PyScenario>,
    experiment: u64,
    seed: Option<u64>,
) -> PyResult<Bound<'py, PyDict>> {
    let e = scenario.experiment(seed)?;
    drop(scenario);
    let r = py.detach(|| e.run(experiment, true));
    match &r.signals {
        Some(signals) => table_to_dict(py, signals.table()),
        None => Err(SimulationError::new_err(
            "the experiment recorded no signals",
        )),
    }
}

/// Isolation against numeric keys: one seeded campaign of `experiments`
/// experiments per point of the grid of `keys` (a dict of key path to
/// values; several keys make a grid, the first slowest), as `ispkit sweep`
/// does. Rows as dicts: the keys' values, `isolation_percent`,
/// `isolation_std`, `rms_percent`. The GIL is released while it runs.
#[pyfunction]
#[pyo3(signature = (scenario, keys, experiments = None, threads = None))]
pub fn sweep<'py>(
    py: Python<'py>,
    scenario: PyRef<'_, PyScenario>,
    keys: &Bound<'py, PyDict>,
    experiments: Option<u64>,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyList>> {
    let mut names = Vec::new();
    let mut axes = Vec::new();
    for (k, v) in keys.iter() {
        let name: String = k.extract()?;
        let values = floats(&format!("the values of `{name}`"), &v)?;
        if let Some(bad) = values.iter().find(|x| !x.is_finite()) {
            return Err(ScenarioError::new_err(format!(
                "the values of `{name}`: {bad} is not a finite number"
            )));
        }
        names.push(name);
        axes.push(values);
    }
    if names.is_empty() {
        return Err(ScenarioError::new_err("a sweep needs at least one key"));
    }
    let s = scenario.scenario.clone();
    let base = scenario.base.clone();
    drop(scenario);
    let n = experiments.unwrap_or(u64::from(s.experiments.count));
    if n == 0 {
        return Err(ScenarioError::new_err(
            "experiments must be at least 1 (a point of a sweep is a campaign)",
        ));
    }
    let points = py
        .detach(|| ispkit_sim::sweep::sweep(&s, &base, &names, &axes, n, threads, &mut |_, _| {}))
        .map_err(|e| match e {
            SweepError::Campaign(e) => campaign_error(e),
            e => ScenarioError::new_err(e.to_string()),
        })?;
    let rows = PyList::empty(py);
    for p in &points {
        let dict = PyDict::new(py);
        for (name, v) in names.iter().zip(&p.values) {
            dict.set_item(name, v)?;
        }
        dict.set_item("isolation_percent", p.isolation_percent)?;
        dict.set_item("isolation_std", p.isolation_std)?;
        dict.set_item("rms_percent", p.rms_percent)?;
        rows.append(dict)?;
    }
    Ok(rows)
}
