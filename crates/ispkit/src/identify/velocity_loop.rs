//! `ispkit identify --model velocity-loop`: the 24-parameter fit of the
//! velocity loop, its report, model file and plots.

use std::time::Instant;

use anyhow::Context;
use ispkit_ident::identify::{IdentifyReport, VelocityLoopReport};
use ispkit_sim::Table;

use super::{IdentifyArgs, ObjectiveArg, band};
use crate::exit::BadInput;
use crate::plot::{Chart, Series};

/// The report, the model file and the SVG plots (file name, SVG).
pub(super) type VelocityLoopOutput = (
    IdentifyReport,
    ispkit_sim::model::ModelFile,
    Vec<(&'static str, String)>,
);

/// The velocity-loop fit: its JSON report, the model file and the SVG plots.
pub(super) fn velocity_loop(
    args: &IdentifyArgs,
    ts: f64,
    table: &Table,
    input: &[f64],
    output: &[f64],
) -> anyhow::Result<VelocityLoopOutput> {
    use ispkit_core::friction::VelocityLoopModel;
    use ispkit_ident::velocity_loop::{
        self as vl, SimulationObjective, SimulationSettings, VelocityLoopData, VelocityLoopSettings,
    };
    let started = Instant::now();
    let bad = |m: String| BadInput::new(format!("{}: {m}", args.data.display()));
    let theta_col = args.theta.as_deref().ok_or_else(|| {
        BadInput::new("--model velocity-loop needs --theta COL (the gimbal angle, deg)")
    })?;
    let ke = args
        .ke
        .ok_or_else(|| BadInput::new("--model velocity-loop needs --ke (the known N m/V)"))?;
    let data = VelocityLoopData {
        v: input.iter().map(|v| v * args.input_gain).collect(),
        w: output.to_vec(),
        theta: table.column(theta_col)?.to_vec(),
        ke,
        ts,
    };
    let known = match args.objective {
        ObjectiveArg::ClosedLoop => {
            let r = args.reference.as_deref().ok_or_else(|| {
                BadInput::new("--objective closed-loop needs --reference COL (the velocity loop's reference, deg/s)")
            })?;
            let path = args.controller.as_deref().ok_or_else(|| {
                BadInput::new("--objective closed-loop needs --controller SCENARIO.toml (the PI and notch the record was taken with)")
            })?;
            let s = ispkit_sim::scenario::Scenario::read(path).map_err(BadInput::new)?;
            let known = ispkit_paper::velocity_loop::known_loop(
                &s.controller,
                ts,
                table.column(r)?.to_vec(),
                data.theta.first().copied().unwrap_or(0.0),
            )
            .map_err(|e| BadInput::new(format!("{}: {e}", path.display())))?;
            Some(known)
        }
        _ => None,
    };
    let (fit, rmse, delay, objective, method, warnings) = match args.objective {
        ObjectiveArg::OneStep => {
            let f =
                vl::fit(&data, &VelocityLoopSettings::default()).map_err(|e| bad(e.to_string()))?;
            let rmse = f.one_step_rmse;
            (
                f,
                rmse,
                0,
                "one-step".to_owned(),
                "linear coefficients from the least-squares covariance, Stribeck shapes from the Jacobian".to_owned(),
                Vec::new(),
            )
        }
        ObjectiveArg::Segmented | ObjectiveArg::ClosedLoop => {
            let objective = if known.is_some() {
                SimulationObjective::ClosedLoop
            } else {
                SimulationObjective::Segmented {
                    length: args.segment,
                }
            };
            let settings = SimulationSettings {
                objective,
                delay: args.delay,
                seed: args.seed,
                evaluations: args.evaluations,
                ..SimulationSettings::default()
            };
            let bar = crate::progress::bar(1000, "fit", args.json);
            let f =
                vl::fit_simulation_observed(&data, known.as_ref(), None, &settings, &mut |done| {
                    bar.set_position((done * 1000.0) as u64)
                })
                .map_err(|e| bad(e.to_string()))?;
            bar.finish_and_clear();
            let name = match objective {
                SimulationObjective::ClosedLoop => "closed-loop".to_owned(),
                SimulationObjective::Segmented { length } => format!("segmented({length})"),
            };
            (f.fit, f.rmse, f.delay, name, f.ci_method, f.warnings)
        }
    };
    let model = fit.model.as_ref().context("the fit gives a model")?;
    let file = ispkit_paper::velocity_loop::model_file(model, rmse);
    let report = IdentifyReport::VelocityLoop(VelocityLoopReport {
        model: "velocity-loop".to_owned(),
        objective: objective.clone(),
        parameters: fit.parameters.clone(),
        ci95: fit
            .parameters
            .iter()
            .zip(&fit.ci95)
            .map(|((n, _), c)| (n.clone(), *c))
            .collect(),
        ci_method: method,
        rmse,
        delay,
        ke,
        evaluations: fit.evaluations,
        seconds: started.elapsed().as_secs_f64(),
        warnings,
    });
    let mut svgs = Vec::new();
    if args.out.is_some() {
        let t: Vec<f64> = (0..data.w.len()).map(|k| k as f64 * ts).collect();
        let simulated = match &known {
            Some(k) => vl::closed_loop_response(model, k, &data.w, ts, delay),
            None => one_step_response(model, &data, delay),
        };
        let residual: Vec<f64> = simulated.iter().zip(&data.w).map(|(m, w)| m - w).collect();
        let fit_chart = Chart {
            title: format!("Velocity-loop model ({objective}) against the measured rate"),
            x_label: "t (s)".into(),
            y_label: "rate (deg/s)".into(),
            series: vec![
                Series::line("measured", &t, &data.w),
                Series::line("model", &t, &simulated),
            ],
        };
        let residual_chart = Chart {
            title: "Residuals of the fit".into(),
            x_label: "t (s)".into(),
            y_label: "model - measured (deg/s)".into(),
            series: vec![Series::line("residual", &t, &residual)],
        };
        // The friction curve of each half-plane, with the envelope of the
        // curves whose parameters sit at the ends of their 95 % intervals,
        // one at a time.
        let top = data.w.iter().fold(0.0f64, |m, w| m.max(w.abs())).max(1e-6);
        let ws: Vec<f64> = (-200..=200).map(|i| f64::from(i) / 200.0 * top).collect();
        let p = model.to_array();
        let curve_of = |q: &[f64; 24], theta: f64| -> Option<Vec<f64>> {
            let m = VelocityLoopModel::from_array(q, ke).ok()?;
            Some(
                ws.iter()
                    .map(|w| {
                        m.friction()
                            .torque(w * ispkit_core::math::RAD_PER_DEG, theta)
                    })
                    .collect(),
            )
        };
        // The record's friction by the model's inverse, binned: the data the
        // curves were fitted to (40 bins over the record's rates).
        let measured = match &file.linear {
            Some(lin) => crate::friction_bins::measured_friction(
                data.w.len(),
                &data.w,
                &data.v,
                &data.theta,
                lin,
                delay,
                top,
                top / 20.0,
            ),
            None => Vec::new(),
        };
        let mut series = Vec::new();
        for (i, (name, theta)) in [("left half-plane", -1.0), ("right half-plane", 1.0)]
            .into_iter()
            .enumerate()
        {
            let Some(mid) = curve_of(&p, theta) else {
                continue;
            };
            let (lo, hi) = band(&mid, &p, &fit.ci95, |q| curve_of(q.try_into().ok()?, theta));
            series.extend(crate::friction_bins::half_plane_series(
                name,
                i,
                i == 1,
                &ws,
                &mid,
                (&lo, &hi),
                &measured,
            ));
        }
        let friction_chart = Chart {
            title: "Identified friction, its 95 % band and the record's (left: theta <= 0, right: theta > 0)".into(),
            x_label: "rate (deg/s)".into(),
            y_label: "friction torque (N m)".into(),
            series,
        };
        svgs.push(("fit.svg", fit_chart.to_svg(900, 420)?));
        svgs.push(("residuals.svg", residual_chart.to_svg(900, 320)?));
        svgs.push(("friction.svg", friction_chart.to_svg(900, 420)?));
    }
    Ok((report, file, svgs))
}

/// The model's one-step predictions of the measured rate (delay `d`).
fn one_step_response(
    model: &ispkit_core::friction::VelocityLoopModel,
    data: &ispkit_ident::velocity_loop::VelocityLoopData,
    d: usize,
) -> Vec<f64> {
    let mut out = Vec::with_capacity(data.w.len());
    for k in 0..data.w.len() {
        if k == 0 {
            out.push(data.w[0]);
        } else {
            let v = if k > d { data.v[k - 1 - d] } else { 0.0 };
            out.push(model.step_with_stiction(data.w[k - 1], v, data.theta[k - 1]));
        }
    }
    out
}
