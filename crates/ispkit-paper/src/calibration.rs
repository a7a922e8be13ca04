//! The default platform's calibration: its two calibrated values from the
//! two figures they are calibrated on.
//!
//! The paper's plant is not published; the default platform is physically
//! plausible and calibrated on exactly two of the paper's figures, the PI
//! row (23.01 %) and the PI + NFFCS row (13.40 %), each the mean of ten
//! experiments. The two calibrated values are the velocity loop's
//! proportional gain `kp` (with `ki = ratio kp`) and a common friction level
//! (a factor on every Coulomb and static level and half-plane bias of the
//! true friction curve). For a candidate pair [`evaluate`] runs the PI
//! campaign, identifies the velocity loop exactly as the procedure does
//! (step 1), builds the NFFCS from that fit and runs the PI + NFFCS
//! campaign; [`calibrate`] drives both rows to their targets by two nested
//! one-dimensional solves (Brent's method on `ln kp` for the PI row inside
//! Brent's method on the log friction level for the PI + NFFCS row).
//! Nothing here looks at an MRAC row.

use std::path::Path;

use ispkit_core::controller::Mode;
use ispkit_core::friction::{ImprovedStribeckParams, StribeckParams};
use ispkit_ident::optimize::{BrentSettings, BrentTermination, bracket_and_solve};
use ispkit_sim::model::ModelFile;
use ispkit_sim::plant::FrictionTruthParams;
use ispkit_sim::scenario::{CompensatorParams, Scenario};
use serde::Serialize;

use crate::plan::{campaign, with_mode};
use crate::velocity_loop::{identify_velocity_loop, model_file};
use crate::{PaperError, Plan, Progress};

/// One evaluation of the two rows.
#[derive(Debug, Clone, Serialize)]
pub struct Evaluation {
    /// `kp`, V/(deg/s).
    pub kp: f64,
    /// Friction level relative to the scenario file's curve.
    pub friction_level: f64,
    /// Mean isolation of the PI row, %.
    pub pi_percent: f64,
    /// Mean isolation of the PI + NFFCS row, %.
    pub pi_nffcs_percent: f64,
    /// RMSE of the velocity-loop fit, deg/s.
    pub fit_rmse_deg_s: f64,
    /// PI campaigns the inner solve for `kp` ran at this level.
    pub pi_campaigns: usize,
}

/// What [`calibrate`] found.
#[derive(Debug, Clone, Serialize)]
pub struct Calibration {
    /// Targets: PI, PI + NFFCS, %.
    pub targets: [f64; 2],
    /// `ki / kp`, kept.
    pub ki_ratio: f64,
    /// Every evaluation of the outer solve, in order.
    pub evaluations: Vec<Evaluation>,
    /// The evaluation taken as the result (the closest to the targets).
    pub result: Evaluation,
    /// Whether both rows are within the tolerance.
    pub converged: bool,
    /// Why the outer search stopped.
    pub termination: BrentTermination,
    /// Wall time, s.
    pub seconds: f64,
}

/// Settings of [`calibrate`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CalibrationSettings {
    /// Targets: the PI and PI + NFFCS rows, %.
    pub targets: [f64; 2],
    /// Converged when both rows are within this many points.
    pub tolerance: f64,
    /// Most evaluations of the outer solve (the friction level), each with
    /// its inner solve for `kp`.
    pub max_evaluations: usize,
    /// Worker threads of every campaign (`None`: one per core).
    pub threads: Option<usize>,
}

impl Default for CalibrationSettings {
    /// The defaults of `ispkit calibrate` and `ispkit sensor-study`: the
    /// paper's PI and PI + NFFCS rows as targets, within 0.25 points, at most
    /// 12 evaluations of the friction level, one thread per core.
    fn default() -> Self {
        CalibrationSettings {
            targets: [crate::paper::PI, crate::paper::PI_NFFCS],
            tolerance: 0.25,
            max_evaluations: 12,
            threads: None,
        }
    }
}

/// Scales every Coulomb and static level and both biases by `f`.
pub fn scale_curve(c: &ImprovedStribeckParams, f: f64) -> ImprovedStribeckParams {
    c.map(
        |p| StribeckParams {
            coulomb: p.coulomb * f,
            static_friction: p.static_friction * f,
            ..*p
        },
        |b| b * f,
    )
}

/// The platform with `kp` (and `ki = ratio kp`) and the friction level `f`.
pub fn candidate(base: &Scenario, kp: f64, ratio: f64, f: f64) -> Scenario {
    let mut s = base.clone();
    s.controller.pi.kp = kp;
    s.controller.pi.ki = ratio * kp;
    s.plant.friction = match &base.plant.friction {
        FrictionTruthParams::Static { curve } => FrictionTruthParams::Static {
            curve: scale_curve(curve, f),
        },
        FrictionTruthParams::LuGre { curve, bristles } => FrictionTruthParams::LuGre {
            curve: scale_curve(curve, f),
            bristles: *bristles,
        },
    };
    s
}

/// The PI + NFFCS row at one candidate (friction level already applied to
/// `s`): the velocity loop identified as step 1 does, the NFFCS built from
/// that fit. Returns the row's mean isolation (%), the fit's RMSE (deg/s)
/// and the compensator's model file.
pub fn nffcs_row(
    s: &Scenario,
    dir: &Path,
    plan: &Plan,
    progress: &mut dyn Progress,
) -> Result<(f64, f64, ModelFile), PaperError> {
    let (fit, report, _) = identify_velocity_loop(s, dir, plan, progress)?;
    let model = fit
        .model
        .as_ref()
        .ok_or_else(|| PaperError::Failed("the velocity-loop fit gave no model".into()))?;
    let file = model_file(model, report.rmse_deg_s);
    let mut nffcs_scenario = with_mode(s, "pi-nffcs", Mode::PiNffcs);
    nffcs_scenario.compensator = CompensatorParams::Curve(file.friction);
    let nffcs = campaign(&nffcs_scenario, dir, plan.experiments, plan.threads, false)?;
    Ok((nffcs.isolation_percent, report.rmse_deg_s, file))
}

/// Runs the two rows at one candidate (friction level `f` already applied
/// to `s`); returns the evaluation and the compensator's model file.
pub fn evaluate(
    s: &Scenario,
    dir: &Path,
    plan: &Plan,
    f: f64,
    progress: &mut dyn Progress,
) -> Result<(Evaluation, ModelFile), PaperError> {
    let pi = campaign(
        &with_mode(s, "pi", Mode::Pi),
        dir,
        plan.experiments,
        plan.threads,
        false,
    )?;
    let (nffcs, rmse, file) = nffcs_row(s, dir, plan, progress)?;
    Ok((
        Evaluation {
            kp: s.controller.pi.kp,
            friction_level: f,
            pi_percent: pi.isolation_percent,
            pi_nffcs_percent: nffcs,
            fit_rmse_deg_s: rmse,
            pi_campaigns: 1,
        },
        file,
    ))
}

/// Solves `kp` (with `ki = ratio kp`) for the PI row's target at friction
/// level `f`: Brent's method on `ln kp`, from `kp0`. The PI row needs no
/// fit, so this inner solve is smooth and cheap (one campaign per
/// evaluation). Returns `kp`, the PI row there, the campaigns run and
/// whether it met the tolerance.
fn solve_kp(
    base: &Scenario,
    dir: &Path,
    plan: &Plan,
    (kp0, ratio, f): (f64, f64, f64),
    target: f64,
    tolerance: f64,
) -> Result<(f64, f64, usize, bool), PaperError> {
    let mut seen: Vec<(f64, f64)> = Vec::new();
    let out = bracket_and_solve(
        |x: f64| -> Result<f64, PaperError> {
            let s = candidate(base, x.exp(), ratio, f);
            let pi = campaign(
                &with_mode(&s, "pi", Mode::Pi),
                dir,
                plan.experiments,
                plan.threads,
                false,
            )?
            .isolation_percent;
            seen.push((x, pi));
            Ok(pi - target)
        },
        kp0.ln(),
        // 15 % in kp for the second point; the PI row moves by about half
        // that (measured: PI ~ kp^-0.6 at a fixed level).
        0.15,
        // kp within a factor 100 either way of the start.
        [kp0.ln() - 4.6, kp0.ln() + 4.6],
        &BrentSettings {
            f_tolerance: tolerance,
            x_tolerance: 1e-4,
            max_evaluations: 12,
        },
    )?;
    Ok((out.x.exp(), out.f + target, seen.len(), out.is_converged()))
}

/// Calibrates `base` (relative paths against `dir`): `kp` and the friction
/// level such that the PI and PI + NFFCS rows meet `settings.targets`.
///
/// Two nested one-dimensional solves, each by Brent's bracketed method
/// ([`ispkit_ident::optimize::brent`]): at each friction level `f` the inner
/// solve finds the `kp` that puts the PI row on its target (smooth: no fit
/// involved); the outer one moves `ln f` until the PI + NFFCS row, with the
/// velocity loop identified afresh at `(kp(f), f)`, is on its target. The
/// refit makes the outer function slightly rough (its optimum moves with
/// the record); a bracketed method stays inside its bracket whatever the
/// roughness, where the earlier two-dimensional Broyden iteration could
/// wander. `settings.max_evaluations` counts the outer evaluations (each:
/// the inner solve's PI campaigns, one fit, one PI + NFFCS campaign).
///
/// Returns the calibration and the model file of its result.
pub fn calibrate(
    base: &Scenario,
    dir: &Path,
    settings: &CalibrationSettings,
    progress: &mut dyn Progress,
) -> Result<(Calibration, ModelFile), PaperError> {
    let started = std::time::Instant::now();
    let [t_pi, t_nffcs] = settings.targets;
    if !(t_pi > 0.0 && t_nffcs > 0.0 && settings.tolerance > 0.0) {
        return Err(PaperError::Argument(
            "the targets (--pi, --pi-nffcs) and --tolerance must be positive".into(),
        ));
    }
    if settings.max_evaluations == 0 {
        return Err(PaperError::Argument(
            "--max-evaluations must be at least 1".into(),
        ));
    }
    let plan = Plan {
        threads: settings.threads,
        ..Plan::full(base)
    };
    let kp0 = base.controller.pi.kp;
    let ratio = base.controller.pi.ki / kp0;
    if !(kp0 > 0.0 && ratio.is_finite() && ratio > 0.0) {
        return Err(PaperError::Argument(
            "controller.pi.kp and ki must be positive to calibrate".into(),
        ));
    }
    let mut evals: Vec<Evaluation> = Vec::new();
    // Per evaluation: the outer coordinate it was made at (Brent's method
    // returns that coordinate), its model file and whether its inner solve
    // met the tolerance.
    let mut made: Vec<(f64, ModelFile, bool)> = Vec::new();
    // The last solved (ln f, ln kp), to start the next inner solve from the
    // kp the PI row's scaling predicts: the PI row's kp is about
    // proportional to the friction level (measured on the 64X and 1X chains
    // over levels 0.37 to 1.65).
    let mut last: Option<(f64, f64)> = None;
    let tolerance = settings.tolerance;
    let outer = bracket_and_solve(
        |x: f64| -> Result<f64, PaperError> {
            let f = x.exp();
            let kp_start = match last {
                Some((lf, lk)) => (lk + (x - lf)).exp(),
                None => kp0,
            };
            let (kp, pi, runs, ok) = solve_kp(
                base,
                dir,
                &plan,
                (kp_start, ratio, f),
                t_pi,
                0.5 * tolerance,
            )?;
            last = Some((x, kp.ln()));
            let s = candidate(base, kp, ratio, f);
            let (nffcs, rmse, file) = nffcs_row(&s, dir, &plan, progress)?;
            let e = Evaluation {
                kp,
                friction_level: f,
                pi_percent: pi,
                pi_nffcs_percent: nffcs,
                fit_rmse_deg_s: rmse,
                pi_campaigns: runs,
            };
            progress.note(&format!(
                "friction level {:.4}: kp {:.4} V/(deg/s) puts PI at {:.2} % ({} campaigns); PI+NFFCS {:.2} % (fit RMSE {:.4} deg/s)",
                f, kp, pi, runs, e.pi_nffcs_percent, e.fit_rmse_deg_s
            ));
            let g = e.pi_nffcs_percent - t_nffcs;
            evals.push(e);
            made.push((x, file, ok));
            if g.is_finite() {
                Ok(g)
            } else {
                Err(PaperError::Failed(format!(
                    "the PI + NFFCS row is not finite at kp {kp}, level {f}"
                )))
            }
        },
        0.0,
        // 25 % in the friction level for the second point.
        -0.25,
        // Within a factor 20 either way of the file's level.
        [-3.0, 3.0],
        &BrentSettings {
            f_tolerance: tolerance,
            x_tolerance: 1e-3,
            max_evaluations: settings.max_evaluations,
        },
    )?;
    // The result is the evaluation Brent's method returned (the best).
    let k = made
        .iter()
        .position(|(x, _, _)| x.to_bits() == outer.x.to_bits())
        .or(made.len().checked_sub(1))
        .ok_or_else(|| PaperError::Failed("no evaluation was made".into()))?;
    let (_, file, inner_ok) = made.swap_remove(k);
    let result = evals[k].clone();
    let converged = outer.is_converged() && inner_ok;
    Ok((
        Calibration {
            targets: settings.targets,
            ki_ratio: ratio,
            evaluations: evals,
            result,
            converged,
            termination: outer.termination,
            seconds: started.elapsed().as_secs_f64(),
        },
        file,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_friction_level_scales_levels_and_biases_only() {
        let c = ImprovedStribeckParams {
            bias_left: -0.004,
            bias_right: 0.002,
            ..ImprovedStribeckParams::uniform(StribeckParams::default())
        };
        let s = scale_curve(&c, 1.5);
        let same = |a: f64, b: f64| a.to_bits() == b.to_bits();
        assert!(same(s.pos_left.coulomb, 1.5 * c.pos_left.coulomb));
        assert!(same(
            s.neg_right.static_friction,
            1.5 * c.neg_right.static_friction
        ));
        assert!(same(s.pos_right.viscous, c.pos_right.viscous));
        assert!(same(
            s.neg_left.stribeck_velocity,
            c.neg_left.stribeck_velocity
        ));
        assert!(same(s.neg_left.exponent, c.neg_left.exponent));
        assert!(same(s.bias_left, 1.5 * -0.004));
        assert!(same(s.bias_right, 1.5 * 0.002));
    }

    #[test]
    fn bad_targets_are_refused_before_any_run() {
        let p = crate::platform::default_platform().unwrap();
        for targets in [[0.0, 13.4], [23.0, -1.0], [f64::NAN, 13.4]] {
            let e = calibrate(
                &p,
                Path::new("."),
                &CalibrationSettings {
                    targets,
                    max_evaluations: 1,
                    ..CalibrationSettings::default()
                },
                &mut crate::Silent,
            )
            .unwrap_err();
            assert!(e.is_bad_input(), "{e}");
        }
    }
}
