//! Step 1 (Section II.A): the 24-parameter velocity-loop model from the
//! signal of Eq. (20) through the PI loop on a still carrier, fitted by the
//! closed-loop replay of the record through the known PI and notch, and
//! verified on four further records.

use std::path::Path;

use ispkit_core::controller::{ControllerParams, Mode};
use ispkit_core::friction::{ImprovedStribeckParams, VelocityLoopModel};
use ispkit_core::math::RAD_PER_DEG;
use ispkit_ident::velocity_loop::{
    self as vl, KnownLoop, SimulationSettings, VelocityLoopData, VelocityLoopFit,
};
use ispkit_sim::experiment::{Experiment, SimResult};
use ispkit_sim::model::{LinearPart, ModelFile, ModelKind};
use ispkit_sim::scenario::Scenario;
use serde::Serialize;

use crate::identifiability::{FixedParameter, fixed_parameters};
use crate::plan::identification_scenario;
use crate::{PaperError, Plan, Progress};

/// Further identification records the model is verified on (the paper: four).
pub const VALIDATION_RECORDS: u64 = 4;

/// Step 1's result.
#[derive(Debug, Clone, Serialize)]
pub struct VelocityLoopReport {
    /// RMSE of the fitted model against the measured rate, deg/s.
    pub rmse_deg_s: f64,
    /// The RMSE as % of the input's absolute maximum amplitude.
    pub rmse_percent_of_input: f64,
    /// Parameters and their 95 % intervals.
    pub parameters: Vec<(String, f64, [f64; 2])>,
    /// Objective evaluations of the fit.
    pub evaluations: u64,
    /// The model's input delay, periods.
    pub delay: usize,
    /// Closed-loop replay RMSE of the model on four further records (each
    /// with its own noise and environment draw), deg/s.
    pub validation_rmse_deg_s: Vec<f64>,
    /// How the intervals were computed.
    pub ci_method: String,
    /// The search coordinates that ended on a bound of the search box: the
    /// record did not place them.
    pub parameters_at_bounds: Vec<String>,
    /// The search coordinates held at stated values (the record does not
    /// identify them), with their values and reasons.
    pub fixed_parameters: Vec<FixedParameter>,
    /// The fit's warnings (the same `ispkit identify` prints).
    pub warnings: Vec<String>,
    /// RMS difference between the fitted steady-state friction torque and
    /// the simulator's truth (friction, cable and imbalance) at the record's
    /// rates and angles, % of the truth's mean static level.
    pub curve_error_percent: f64,
    /// Seconds the fit took.
    pub seconds: f64,
}

/// The compensator's model file from a velocity-loop fit.
pub fn model_file(model: &VelocityLoopModel, rmse: f64) -> ModelFile {
    ModelFile {
        kind: ModelKind::VelocityLoop,
        friction: vl::friction_params(model),
        linear: Some(LinearPart {
            a: model.a(),
            b: model.b(),
            ke: model.ke(),
        }),
        rmse: Some(rmse),
    }
}

/// The truth's steady-state torque against the motion at rate `w` (rad/s)
/// and angle `theta` (rad): the friction curve plus the cable restraint and
/// the imbalance (`Tpos`, which the identified half-plane biases stand for).
fn truth_torque(platform: &Scenario, w: f64, theta: f64) -> Option<f64> {
    let curve = platform.plant.friction.curve().try_build().ok()?;
    let p = &platform.plant;
    Some(
        curve.torque(w, theta)
            + p.cable_stiffness * theta
            + p.imbalance_torque * (theta + p.imbalance_phase_deg.to_radians()).sin(),
    )
}

/// RMS of `fitted - truth` over the record's `(w, theta)` samples (deg/s,
/// deg), % of the truth curve's mean static level.
pub fn curve_error_percent(
    platform: &Scenario,
    fitted: &ImprovedStribeckParams,
    w_deg_s: &[f64],
    theta_deg: &[f64],
) -> f64 {
    let Ok(fit) = fitted.try_build() else {
        return f64::NAN;
    };
    let truth = platform.plant.friction.curve();
    let level = [
        truth.pos_left.static_friction,
        truth.pos_right.static_friction,
        truth.neg_left.static_friction,
        truth.neg_right.static_friction,
    ]
    .iter()
    .sum::<f64>()
        / 4.0;
    let (mut ss, mut n) = (0.0, 0usize);
    for (w, th) in w_deg_s.iter().zip(theta_deg) {
        let (w, th) = (w * RAD_PER_DEG, th * RAD_PER_DEG);
        if let Some(t) = truth_torque(platform, w, th) {
            let e = fit.torque(w, th) - t;
            ss += e * e;
            n += 1;
        }
    }
    100.0 * (ss / n.max(1) as f64).sqrt() / level
}

/// The loop a velocity-loop record was taken in, for its closed-loop replay:
/// the controller's PI and notch built at the period `ts`, with the record's
/// velocity-loop reference (deg/s) and its first gimbal angle (deg).
pub fn known_loop(
    controller: &ControllerParams,
    ts: f64,
    reference: Vec<f64>,
    theta0: f64,
) -> Result<KnownLoop, PaperError> {
    let pi = controller
        .pi
        .try_build(ts)
        .map_err(|e| PaperError::core("controller.pi", e))?;
    let notch = match &controller.notch {
        Some(n) => Some(
            n.try_build(ts)
                .map_err(|e| PaperError::core("controller.notch", e))?,
        ),
        None => None,
    };
    Ok(KnownLoop {
        pi,
        notch,
        reference,
        theta0,
    })
}

/// Step 1: the 24-parameter velocity-loop model from an identification run;
/// returns the fit, its report and the identification run (signals
/// recorded).
pub fn identify_velocity_loop(
    platform: &Scenario,
    base: &Path,
    plan: &Plan,
    progress: &mut dyn Progress,
) -> Result<(VelocityLoopFit, VelocityLoopReport, SimResult), PaperError> {
    let started = std::time::Instant::now();
    let id = identification_scenario(platform, plan, Mode::Pi);
    let run = Experiment::new(&id, base)?.run(0, true);
    let sig = recorded(&run)?;
    let data = VelocityLoopData {
        v: sig.column("v")?.to_vec(),
        w: sig.column("w1_gyro")?.to_vec(),
        theta: sig.column("theta2")?.to_vec(),
        ke: platform.controller.nffcs.ke,
        ts: platform.timing.ts,
    };
    let known = known_loop(
        &platform.controller,
        platform.timing.ts,
        sig.column("u")?.to_vec(),
        data.theta.first().copied().unwrap_or(0.0),
    )?;
    let settings = SimulationSettings {
        max_delay: 2,
        evaluations: plan.fit_evaluations,
        polish_iterations: plan.fit_polish_iterations,
        stribeck_reach: plan.fit_stribeck_reach,
        fixed: plan.fit_fixed,
        ..SimulationSettings::default()
    };
    progress.detail(&format!(
        "velocity-loop fit: closed-loop replay of {} periods, delays 0..={}, {} evaluations, {} LM iterations per delay",
        data.w.len(),
        settings.max_delay,
        settings.evaluations,
        settings.polish_iterations
    ));
    let sim_fit = vl::fit_simulation_observed(&data, Some(&known), None, &settings, &mut |done| {
        progress.fit(done)
    })?;
    progress.detail(&format!(
        "velocity-loop fit: RMSE {:.4} deg/s, delay {}, {:.2} s",
        sim_fit.rmse,
        sim_fit.delay,
        started.elapsed().as_secs_f64()
    ));
    let fit = sim_fit.fit;
    let model = fit
        .model
        .as_ref()
        .ok_or_else(|| PaperError::Failed("the velocity-loop fit gave no model".into()))?;
    // Verification on four further records (the paper's four other data
    // sets): the same signal through the same loop, each with its own noise
    // and the platform's drawn environment (friction level, Ke, drift).
    let mut validation = Vec::new();
    let mut check = id.clone();
    check.environment = platform.environment.clone();
    let e = Experiment::new(&check, base)?;
    for i in 1..=VALIDATION_RECORDS {
        let r = e.run(i, true);
        let t = recorded(&r)?;
        let known_i = KnownLoop {
            reference: t.column("u")?.to_vec(),
            theta0: t.column("theta2")?.first().copied().unwrap_or(0.0),
            ..known.clone()
        };
        validation.push(vl::closed_loop_rmse(
            model,
            &known_i,
            t.column("w1_gyro")?,
            data.ts,
            sim_fit.delay,
        ));
    }
    let amplitude = known.reference.iter().fold(0.0f64, |m, r| m.max(r.abs()));
    let curve_error = curve_error_percent(
        platform,
        &vl::friction_params(model),
        sig.column("w2")?,
        &data.theta,
    );
    let report = VelocityLoopReport {
        rmse_deg_s: sim_fit.rmse,
        rmse_percent_of_input: 100.0 * sim_fit.rmse / amplitude,
        parameters: fit
            .parameters
            .iter()
            .zip(&fit.ci95)
            .map(|((n, v), ci)| (n.clone(), *v, *ci))
            .collect(),
        evaluations: fit.evaluations,
        delay: sim_fit.delay,
        validation_rmse_deg_s: validation,
        ci_method: sim_fit.ci_method,
        parameters_at_bounds: sim_fit.at_bounds,
        fixed_parameters: fixed_parameters(&sim_fit.fixed, &settings.fixed),
        warnings: sim_fit.warnings,
        curve_error_percent: curve_error,
        seconds: started.elapsed().as_secs_f64(),
    };
    Ok((fit, report, run))
}

/// The recorded signals of a run.
pub(crate) fn recorded(r: &SimResult) -> Result<&ispkit_sim::Table, PaperError> {
    r.signals
        .as_ref()
        .map(|s| s.table())
        .ok_or_else(|| PaperError::Failed("the run's signals were not recorded".into()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_truth_has_no_curve_error_and_a_scaled_curve_its_scale() {
        let platform = crate::platform::default_platform().unwrap();
        let w: Vec<f64> = (-50..=50).map(|i| f64::from(i) * 0.06).collect();
        let theta: Vec<f64> = w.iter().map(|x| 0.8 * x).collect();
        // The truth's own curve, with Tpos folded into nothing: the error is
        // exactly Tpos's RMS, which is zero at theta = 0.
        let curve = *platform.plant.friction.curve();
        let at_zero = vec![0.0; w.len()];
        let mut flat = platform.clone();
        flat.plant.cable_stiffness = 0.0;
        flat.plant.imbalance_torque = 0.0;
        assert!(curve_error_percent(&flat, &curve, &w, &theta) < 1e-12);
        // Doubling every level, bias and viscous term of the curve doubles
        // the torque: the error is the curve's RMS torque over its static
        // level, computed here by hand.
        let c = curve.try_build().unwrap();
        let scaled = curve.map(
            |p| ispkit_core::friction::StribeckParams {
                coulomb: 2.0 * p.coulomb,
                static_friction: 2.0 * p.static_friction,
                viscous: 2.0 * p.viscous,
                ..*p
            },
            |b| 2.0 * b,
        );
        let rms = (w
            .iter()
            .map(|x| c.torque(x * RAD_PER_DEG, 0.0).powi(2))
            .sum::<f64>()
            / w.len() as f64)
            .sqrt();
        let level = (curve.pos_left.static_friction
            + curve.pos_right.static_friction
            + curve.neg_left.static_friction
            + curve.neg_right.static_friction)
            / 4.0;
        let got = curve_error_percent(&flat, &scaled, &w, &at_zero);
        assert!((got - 100.0 * rms / level).abs() < 1e-9, "{got}");
    }
}
