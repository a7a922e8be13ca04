//! `ispkit calibrate`: re-derives the two calibrated values of the default
//! platform from the two figures they are calibrated on.
//!
//! The paper's plant is not published; `scenarios/paper-platform.toml` is
//! physically plausible and calibrated on exactly two of the paper's
//! figures, the PI row (23.01 %) and the PI + NFFCS row (13.40 %), each the
//! mean of ten experiments. The two calibrated values are the velocity
//! loop's proportional gain `kp` (with `ki = 40 kp`) and a common friction
//! level (a factor on every Coulomb and static level and half-plane bias of
//! the true friction curve). For a candidate pair the command runs the PI
//! campaign, identifies the velocity loop exactly as `ispkit reproduce` does
//! (Section II.A: Eq. (20) through the PI loop, the 24-parameter fit),
//! builds the NFFCS from that fit and runs the PI + NFFCS campaign; two
//! nested bracketed solves (Brent's method: `kp` for the PI row inside the
//! friction level for the PI + NFFCS row) drive both rows to their targets. `--write` puts the result into the scenario file (keeping its
//! comments) and writes the compensator's model file beside it.

use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::Args;
use ispkit_paper::calibration::{CalibrationSettings, calibrate};
use ispkit_paper::paper;
use ispkit_sim::scenario::{CompensatorParams, Scenario};

use crate::exit::BadInput;
use crate::run::Workers;

/// Arguments of `ispkit calibrate`.
#[derive(Debug, Args)]
pub struct CalibrateArgs {
    /// The platform to calibrate.
    #[arg(default_value = "scenarios/paper-platform.toml")]
    scenario: PathBuf,
    /// Target of the PI row, % (Section II.B).
    #[arg(long, default_value = paper::printed::PI)]
    pi: f64,
    /// Target of the PI + NFFCS row, % (Section II.B).
    #[arg(long, default_value = paper::printed::PI_NFFCS)]
    pi_nffcs: f64,
    /// Stop when both rows are within this many points of their targets.
    #[arg(long, default_value_t = CalibrationSettings::default().tolerance)]
    tolerance: f64,
    /// Most evaluations of the friction level (each solves kp for the PI row,
    /// then runs one fit and the PI + NFFCS campaign).
    #[arg(long, default_value_t = CalibrationSettings::default().max_evaluations)]
    max_evaluations: usize,
    /// Write the calibrated values into the scenario file (comments kept) and
    /// the identified compensator model into the file its `[compensator]` names.
    #[arg(long)]
    write: bool,
    #[command(flatten)]
    workers: Workers,
    /// Print the result as JSON on standard output.
    #[arg(long)]
    json: bool,
}

/// Runs `ispkit calibrate`.
pub fn run(args: &CalibrateArgs) -> anyhow::Result<()> {
    let base = Scenario::read(&args.scenario).map_err(BadInput::new)?;
    crate::verbose!("read {}", args.scenario.display());
    let dir = args
        .scenario
        .parent()
        .unwrap_or(Path::new("."))
        .to_path_buf();
    if args.write {
        // The files --write replaces, checked before the calibration.
        crate::out_path::check_file(&args.scenario)?;
        if let CompensatorParams::File(file) = &base.compensator {
            crate::out_path::check_file(&dir.join(file))?;
        }
    }
    let settings = CalibrationSettings {
        targets: [args.pi, args.pi_nffcs],
        tolerance: args.tolerance,
        max_evaluations: args.max_evaluations,
        threads: args.workers.threads,
    };
    let mut progress = crate::reproduce::Terminal::new(args.json);
    let (result, model) = calibrate(&base, &dir, &settings, &mut progress)
        .map_err(crate::reproduce::procedure_error)?;
    let last = &result.result;
    let say = |m: &str| {
        if !crate::progress::quiet() && !args.json {
            crate::progress::diagnostic(format_args!("{m}"));
        }
    };
    if args.write {
        write_scenario(
            &args.scenario,
            &base,
            last.kp,
            result.ki_ratio,
            last.friction_level,
        )?;
        if let CompensatorParams::File(file) = &base.compensator {
            let path = dir.join(file);
            crate::out_path::write_model(&path, &model)?;
            say(&format!("wrote {}", path.display()));
        }
        say(&format!("wrote {}", args.scenario.display()));
    }
    if args.json {
        crate::outln!("{}", serde_json::to_string_pretty(&result)?)?;
    } else {
        crate::outln!(
            "{} after {} evaluations ({:.0} s): kp = {:.6} V/(deg/s), ki = {:.6} V/deg, friction level x{:.6}",
            if result.converged {
                "calibrated"
            } else {
                "NOT converged"
            },
            result.evaluations.len(),
            result.seconds,
            last.kp,
            result.ki_ratio * last.kp,
            last.friction_level
        )?;
        crate::outln!(
            "  PI {:.2} % (target {:.2}), PI+NFFCS {:.2} % (target {:.2})",
            last.pi_percent,
            settings.targets[0],
            last.pi_nffcs_percent,
            settings.targets[1]
        )?;
    }
    if result.converged {
        Ok(())
    } else {
        Err(anyhow::anyhow!(
            "calibration did not converge within {} evaluations ({:?})",
            args.max_evaluations,
            result.termination
        ))
    }
}

/// Writes `kp`, `ki` and the scaled friction curve into the scenario file,
/// keeping its layout and comments.
fn write_scenario(path: &Path, base: &Scenario, kp: f64, ratio: f64, f: f64) -> anyhow::Result<()> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let mut doc: toml_edit::DocumentMut = text
        .parse()
        .with_context(|| format!("parsing {}", path.display()))?;
    // Exactly (the shortest form that reads back to the same f64), so that
    // the file runs at the calibrated point bit for bit: the PI + NFFCS row
    // moves by up to a point for changes in the sixth digit of the friction
    // level (measured; the fit and the stick-slip dynamics), and a rounded
    // file would no longer meet its targets.
    let round = |v: f64| v;
    let set = |doc: &mut toml_edit::DocumentMut, keys: &[&str], v: f64| -> anyhow::Result<()> {
        let mut item = doc.as_item_mut();
        for k in keys {
            item = item
                .get_mut(k)
                .with_context(|| format!("{}: no key {}", path.display(), keys.join(".")))?;
        }
        let decor = item.as_value().map(|v| v.decor().clone());
        *item = toml_edit::value(v);
        if let (Some(d), Some(value)) = (decor, item.as_value_mut()) {
            *value.decor_mut() = d;
        }
        Ok(())
    };
    set(&mut doc, &["controller", "pi", "kp"], round(kp))?;
    set(&mut doc, &["controller", "pi", "ki"], round(ratio * kp))?;
    let curve = base.plant.friction.curve();
    for (name, p) in [
        ("pos_left", &curve.pos_left),
        ("pos_right", &curve.pos_right),
        ("neg_left", &curve.neg_left),
        ("neg_right", &curve.neg_right),
    ] {
        set(
            &mut doc,
            &["plant", "friction", "curve", name, "coulomb"],
            round(p.coulomb * f),
        )?;
        set(
            &mut doc,
            &["plant", "friction", "curve", name, "static"],
            round(p.static_friction * f),
        )?;
    }
    set(
        &mut doc,
        &["plant", "friction", "curve", "bias_left"],
        round(curve.bias_left * f),
    )?;
    set(
        &mut doc,
        &["plant", "friction", "curve", "bias_right"],
        round(curve.bias_right * f),
    )?;
    // Whole or not at all: a failed write leaves the scenario as it was.
    crate::out_path::write_whole(path, &doc.to_string())?;
    Ok(())
}
