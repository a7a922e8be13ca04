//! A scenario's whole controller (velocity loop, NFFCS, MRAC, observer,
//! supervisor) run on logged sensor signals instead of the simulator:
//! `ispkit replay controller` and the Python package's `Controller`.
//!
//! A log has the columns `w1`, `w2`, `theta2` (deg/s, deg) and, for the
//! MRAC, `theta_e`, `theta_E`, `w2A`; an optional `w_obs` column replaces
//! the observer. A run's recorded signals (`ispkit run --out`) are read as
//! they are: what the controller measured (`w1_gyro`, `w2_hat`, `w2a_hat`)
//! and the observer's output it used (`w_obs`), so the elevation angles are
//! not needed.

use std::path::Path;

use ispkit_core::controller::{Controller, ControllerOutput, Measurements, Mode};
use ispkit_core::friction::ImprovedStribeckConfig;

use crate::error::SimError;
use crate::scenario::{CompensatorParams, Scenario, validate_controller};
use crate::table::{Table, TableError};

/// The controller a scenario runs, with the compensator it identified.
pub type ScenarioController = Controller<ImprovedStribeckConfig>;

/// The columns of a replay's output, in order.
pub const OUTPUT_COLUMNS: [&str; 8] = ["k", "v", "u", "ff", "w_obs", "s0", "fallback", "status"];

/// Why a scenario's controller could not be built.
#[derive(Debug, thiserror::Error)]
pub enum ControllerError {
    /// The compensator's model or a controller setting is invalid (the
    /// message names the key).
    #[error(transparent)]
    Scenario(#[from] SimError),
    /// The controller's blocks did not build together.
    #[error("{0}")]
    Build(ispkit_core::Error),
}

/// The scenario's compensator curve: inline, or read from its model file
/// (relative to `base`).
///
/// # Errors
///
/// [`SimError`] if the model file cannot be read.
pub fn compensator(
    scenario: &Scenario,
    base: &Path,
) -> Result<ispkit_core::friction::ImprovedStribeckParams, SimError> {
    match &scenario.compensator {
        CompensatorParams::Curve(c) => Ok(*c),
        CompensatorParams::File(f) => crate::model::read_compensator(&base.join(f)),
    }
}

/// Builds the scenario's whole controller at rest, its compensator model
/// read from `base` when it is a file.
///
/// # Errors
///
/// [`ControllerError`]: the model or a setting (naming its key), or the
/// blocks together.
pub fn controller(scenario: &Scenario, base: &Path) -> Result<ScenarioController, ControllerError> {
    let ts = scenario.timing.ts;
    let curve = compensator(scenario, base)?;
    let model = curve
        .try_build()
        .map_err(|e| SimError::core("compensator.curve", e))?;
    validate_controller(&scenario.controller, ts)?;
    scenario
        .controller
        .try_build(ts, model)
        .map_err(ControllerError::Build)
}

/// Whether `log` is a run's recorded signals (`ispkit run --out`): it has
/// `w1_gyro` and `w2_hat`.
pub fn is_run_log(log: &Table) -> bool {
    log.column("w1_gyro").is_ok() && log.column("w2_hat").is_ok()
}

/// One period's output as a row of [`OUTPUT_COLUMNS`], `k` first.
pub fn output_row(k: usize, o: &ControllerOutput) -> [f64; 8] {
    [
        k as f64,
        o.v,
        o.u,
        o.ff,
        o.w_obs,
        o.s0,
        o.fallback,
        f64::from(o.status.bits()),
    ]
}

/// Runs `controller` (its MRAC on if `mode` is [`Mode::Mrac`]) on every
/// row of `log`, from the state it is in, and returns its commands and
/// internal signals (columns [`OUTPUT_COLUMNS`]).
///
/// # Errors
///
/// [`TableError`] naming a column the log lacks.
pub fn replay(
    controller: &mut ScenarioController,
    mode: Mode,
    log: &Table,
) -> Result<Table, TableError> {
    let mrac = mode == Mode::Mrac;
    let run_log = is_run_log(log);
    let (w1, w2, theta2) = if run_log {
        (
            log.column("w1_gyro")?,
            log.column("w2_hat")?,
            log.column("theta2")?,
        )
    } else {
        (log.column("w1")?, log.column("w2")?, log.column("theta2")?)
    };
    let zeros = vec![0.0; log.rows()];
    let geometry = match (mrac, run_log) {
        (true, true) => Some((&zeros[..], &zeros[..], log.column("w2a_hat")?)),
        (true, false) => Some((
            log.column("theta_e")?,
            log.column("theta_E")?,
            log.column("w2A")?,
        )),
        (false, _) => None,
    };
    let w_obs = if run_log {
        Some(log.column("w_obs")?)
    } else {
        log.column("w_obs").ok()
    };
    let mut out = Table::with_columns(&OUTPUT_COLUMNS);
    out.reserve(log.rows());
    let at = |c: &[f64], k: usize| c.get(k).copied().unwrap_or(f64::NAN);
    for k in 0..log.rows() {
        let (te, tbe, w2a) = match geometry {
            Some((a, b, c)) => (at(a, k), at(b, k), at(c, k)),
            None => (0.0, 0.0, 0.0),
        };
        let m = Measurements {
            w1: at(w1, k),
            w2: at(w2, k),
            theta2: at(theta2, k),
            theta_e: te,
            theta_big_e: tbe,
            w2a,
        };
        let o = controller.update(&m, w_obs.map(|w| at(w, k)));
        out.push_row(&output_row(k, &o));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiment::Experiment;

    fn cb1() -> Scenario {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/cb1-pa.toml");
        Scenario::read(&path).unwrap()
    }

    #[test]
    fn a_runs_recorded_signals_replay_to_its_commands() {
        // The controller on what it measured in a run gives the run's own
        // commands, bit for bit: the replay is the simulation's controller.
        let s = cb1();
        let e = Experiment::new(&s, Path::new(".")).unwrap();
        let r = e.run(0, true);
        let log = r.signals.as_ref().unwrap().table();
        assert!(is_run_log(log));
        let mut c = controller(&s, Path::new(".")).unwrap();
        let out = replay(&mut c, s.controller.mode, log).unwrap();
        assert_eq!(out.names(), OUTPUT_COLUMNS);
        assert_eq!(out.rows(), log.rows());
        for name in ["v", "u", "ff", "s0", "fallback"] {
            let (a, b) = (out.column(name).unwrap(), log.column(name).unwrap());
            assert!(
                a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits()),
                "{name}"
            );
        }
    }

    #[test]
    fn a_missing_column_is_named() {
        let s = cb1();
        let mut c = controller(&s, Path::new(".")).unwrap();
        let mut log = Table::with_columns(&["w1", "theta2"]);
        log.push_row(&[0.0, 0.0]);
        let e = replay(&mut c, s.controller.mode, &log).unwrap_err();
        assert!(e.to_string().contains("w2"), "{e}");
    }
}
