//! `ispkit.Scenario`: a scenario read from a file or text, or the built-in
//! paper platform, with its keys read and set by their dotted paths (those
//! of `ispkit scenario keys`) and validated on each set.

use std::path::{Path, PathBuf};

use ispkit_sim::experiment::Experiment;
use ispkit_sim::scenario::Scenario;
use pyo3::prelude::*;

use crate::convert::{python_to_toml, toml_to_python};
use crate::errors::{ScenarioError, sim, sim_at};

/// A validated scenario, the folder its relative file paths are resolved
/// from, and where it came from (named in messages).
#[pyclass(module = "ispkit", name = "Scenario")]
pub struct PyScenario {
    /// The scenario.
    pub scenario: Scenario,
    /// The folder its relative files (compensator model, recorded
    /// profiles) are read from.
    pub base: PathBuf,
    /// Its file, or what it was made from, for messages.
    pub origin: String,
}

impl PyScenario {
    /// `scenario` validated as the command line validates a scenario file
    /// (building its experiment), or the error naming `origin` and the key.
    fn validated(scenario: Scenario, base: PathBuf, origin: String) -> PyResult<PyScenario> {
        Experiment::new(&scenario, &base).map_err(|e| sim_at(&origin, e))?;
        Ok(PyScenario {
            scenario,
            base,
            origin,
        })
    }

    /// The scenario's experiment (what a run simulates), with its seed
    /// replaced by `seed` if given.
    pub fn experiment(&self, seed: Option<u64>) -> PyResult<Experiment> {
        let mut s = self.scenario.clone();
        if let Some(seed) = seed {
            s.experiments.seed = seed;
        }
        Experiment::new(&s, &self.base).map_err(|e| sim_at(&self.origin, e))
    }
}

#[pymethods]
impl PyScenario {
    /// Reads and validates a scenario file (TOML); its relative files are
    /// resolved from its folder.
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<PyScenario> {
        let scenario = Scenario::read(&path).map_err(sim)?;
        let base = path.parent().unwrap_or(Path::new(".")).to_path_buf();
        // An invalid value names its line, as the command line says it.
        if let Err(e) = Experiment::new(&scenario, &base) {
            let at = ispkit_sim::scenario::place_in_file(&path, &e)
                .map(|(line, column)| format!(": line {line}, column {column}"))
                .unwrap_or_default();
            return Err(sim_at(&format!("{}{at}", path.display()), e));
        }
        PyScenario::validated(scenario, base, path.display().to_string())
    }

    /// Parses and validates a scenario from TOML text; its relative files
    /// are resolved from `base_dir`.
    #[staticmethod]
    #[pyo3(signature = (text, base_dir = PathBuf::from(".")))]
    fn from_toml(text: &str, base_dir: PathBuf) -> PyResult<PyScenario> {
        let origin = "<text>";
        let scenario = Scenario::from_toml(text, Path::new(origin)).map_err(sim)?;
        PyScenario::validated(scenario, base_dir, origin.to_owned())
    }

    /// The built-in paper platform (`scenarios/paper-platform.toml`, its
    /// compensator model inlined): the platform `ispkit reproduce` runs.
    #[staticmethod]
    fn paper_platform() -> PyResult<PyScenario> {
        let scenario = ispkit_paper::platform::default_platform()
            .map_err(|e| ScenarioError::new_err(e.to_string()))?;
        PyScenario::validated(
            scenario,
            PathBuf::from("."),
            "paper-platform.toml (built in)".to_owned(),
        )
    }

    /// The scenario's default (`ispkit scenario default`).
    #[staticmethod]
    fn default() -> PyResult<PyScenario> {
        PyScenario::validated(
            Scenario::default(),
            PathBuf::from("."),
            "default scenario".to_owned(),
        )
    }

    /// The value of a key path (`"controller.mrac.b0"`); tables as dicts.
    fn __getitem__<'py>(&self, py: Python<'py>, key: &str) -> PyResult<Bound<'py, PyAny>> {
        let v = self.scenario.value(key).map_err(sim)?;
        toml_to_python(py, &v)
    }

    /// Sets a key path to a value and validates the scenario; on an error
    /// the scenario is left as it was.
    fn __setitem__(&mut self, key: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
        let v = python_to_toml(key, value)?;
        let s = self.scenario.with_toml_value(key, v).map_err(sim)?;
        Experiment::new(&s, &self.base).map_err(|e| sim_at(&self.origin, e))?;
        self.scenario = s;
        Ok(())
    }

    /// The scenario as TOML (every key, as `ispkit run --out` saves it).
    fn to_toml(&self) -> PyResult<String> {
        self.scenario.to_toml().map_err(sim)
    }

    /// A copy of this scenario.
    fn copy(&self) -> PyScenario {
        PyScenario {
            scenario: self.scenario.clone(),
            base: self.base.clone(),
            origin: self.origin.clone(),
        }
    }

    /// The scenario's name.
    #[getter]
    fn name(&self) -> String {
        self.scenario.name.clone()
    }

    /// The folder its relative files are resolved from.
    #[getter]
    fn base_dir(&self) -> PathBuf {
        self.base.clone()
    }

    fn __repr__(&self) -> String {
        format!("Scenario({:?} from {})", self.scenario.name, self.origin)
    }
}
