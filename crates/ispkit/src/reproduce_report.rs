//! The HTML report of `ispkit reproduce`, with its figures and the CSV
//! behind every figure.

use anyhow::Context;
use ispkit_paper::reproduction::{Figure, SensorEntry};
use ispkit_paper::{Reproduction, Runs, paper};
use ispkit_sim::Table;
use ispkit_sim::experiment::SimResult;

use crate::friction_bins::{MIN_BIN, half_plane_series, measured_friction};
use crate::out_path::OutDir;
use crate::plot::{Chart, Series};
use crate::report::Report;

fn col<'a>(r: &'a SimResult, name: &str) -> anyhow::Result<&'a [f64]> {
    Ok(r.signals
        .as_ref()
        .context("signals were recorded")?
        .table()
        .column(name)?)
}

/// Writes a figure's data as CSV and returns the file name.
fn csv(dir: &OutDir, name: &str, columns: &[(&str, &[f64])]) -> anyhow::Result<String> {
    let names: Vec<&str> = columns.iter().map(|c| c.0).collect();
    let mut t = Table::with_columns(&names);
    let n = columns.iter().map(|c| c.1.len()).min().unwrap_or(0);
    for i in 0..n {
        let row: Vec<f64> = columns.iter().map(|c| c.1[i]).collect();
        t.push_row(&row);
    }
    let file = format!("{name}.csv");
    dir.write_with(&file, |f| t.write_csv(f))?;
    Ok(file)
}

/// A number as the report prints it: four significant digits
/// ([`crate::numbers::readable`]); every digit stays in the CSV and JSON.
fn f(v: f64) -> String {
    crate::numbers::readable(v)
}

/// A figure as the table shows it: a number to four significant places
/// (more would be noise for a reader), a word as it is.
fn figure_text(value: &Figure) -> String {
    match value {
        Figure::Number(v) if v.fract() == 0.0 && v.abs() < 1e9 => format!("{v:.0}"),
        Figure::Number(v) if v.abs() >= 1e-3 && v.abs() < 1e4 => {
            let digits = (3 - v.abs().log10().floor() as i32).max(0) as usize;
            format!("{v:.digits$}")
        }
        Figure::Number(v) => format!("{v:.3e}"),
        Figure::Text(t) => t.clone(),
    }
}

/// The sensor chain every row ran with: one row per signal.
fn sensor_chain(rep: &mut Report, chain: &[SensorEntry]) {
    rep.heading("The sensor chain (the same for every row)");
    let rows: Vec<Vec<String>> = chain
        .iter()
        .map(|e| {
            let figures: Vec<String> = e
                .figures
                .0
                .iter()
                .map(|(name, v)| format!("{name} = {}", figure_text(v)))
                .collect();
            vec![
                e.signal.clone(),
                e.scenario_key.clone(),
                e.part_class.clone(),
                figures.join("; "),
                e.source.clone(),
            ]
        })
        .collect();
    rep.table(
        &[
            "signal",
            "scenario key",
            "part class",
            "figures (unit in the name)",
            "source",
        ],
        &rows,
    );
    rep.paragraph(
        "Figures are the scenario's settings and what they imply, computed from the validated \
         settings: resolutions in mechanical deg and µrad, the noise per reading at the control \
         rate, velocity LSB and delays. A relative rate is estimated from the angle sensor of its \
         gimbal and carries that sensor's part class and source.",
    );
}

/// Width of the bins of the record's friction, deg/s.
const BIN_DEG_S: f64 = 0.2;

/// The envelope of the friction curves over `ws` (deg/s) at angle `theta`
/// (rad) whose 24 parameters are the fit's with one moved to an end of its
/// 95 % interval, one at a time, around `mid` (a parameter set that does
/// not build a model is skipped).
fn friction_band(
    mid: &[f64],
    ws: &[f64],
    parameters: &[(String, f64, [f64; 2])],
    ke: f64,
    theta: f64,
) -> (Vec<f64>, Vec<f64>) {
    use ispkit_core::friction::VelocityLoopModel;
    let (mut lo, mut hi) = (mid.to_vec(), mid.to_vec());
    let Ok(x): Result<[f64; 24], _> = parameters
        .iter()
        .map(|p| p.1)
        .collect::<Vec<f64>>()
        .try_into()
    else {
        return (lo, hi);
    };
    // The parameters must be the curve's (in the model's order): else no band.
    let same = VelocityLoopModel::from_array(&x, ke).is_ok_and(|m| {
        ws.iter().zip(mid).all(|(w, y)| {
            (m.friction().torque(w.to_radians(), theta) - y).abs() <= 1e-9 * (1.0 + y.abs())
        })
    });
    if !same {
        return (lo, hi);
    }
    for (i, (_, _, ci)) in parameters.iter().enumerate() {
        for end in ci {
            let mut q = x;
            q[i] = *end;
            let Ok(m) = VelocityLoopModel::from_array(&q, ke) else {
                continue;
            };
            for (k, w) in ws.iter().enumerate() {
                let y = m.friction().torque(w.to_radians(), theta);
                if y.is_finite() {
                    lo[k] = lo[k].min(y);
                    hi[k] = hi[k].max(y);
                }
            }
        }
    }
    (lo, hi)
}

/// Writes `dir/index.html` and the CSV files.
pub fn write(dir: &OutDir, r: &Reproduction, runs: &Runs) -> anyhow::Result<()> {
    let mut rep = Report::new("ispkit reproduce: discrete-time direct MRAC in an ISP");
    rep.about(
        "What this page shows: the paper's whole procedure, run on a simulated platform, each result beside the paper's own figure (the \"paper\" columns print the paper's values with its digits). \
         In order: the velocity-loop model identified from an Eq. (20) record (Section II.A; the identification record and the friction fit against the record's binned data answer \"is the model right?\"); \
         Table I, the general controlled process the MRAC is built on; the tracking simulation (Fig. 4: how fast PA and RLS converge); \
         the four controllers over ten experiments each (Tables II and III; the per-experiment figure answers \"how much do experiments vary?\", experiments numbered from 0 as ispkit run numbers them); \
         and the best PA and RLS experiments' residual rate w1 and adaptive parameter s0 (Figs. 9, 10; Section IV.F's statistics of s0). \
         Isolation is Eq. (1), 100 % x max|w1| / max|w| in the window: smaller is better.",
    );
    rep.paragraph(&format!(
        "The paper's procedure on the default platform (scenarios/paper-platform.toml), {:.1} s. \
         The platform is calibrated on the PI and PI+NFFCS rows only; every other figure is a prediction of the model. \
         Every row runs with the same sensors, filters and environment draws; the MRAC runs at {} ms.",
        r.seconds, r.table1.mrac_period_ms
    ));
    sensor_chain(&mut rep, &r.sensor_chain);
    // Section II.A.
    rep.heading("Section II.A: the velocity-loop model");
    let velocity_fit = &r.velocity_loop;
    rep.table(
        &["", "paper", "ispkit"],
        &[
            vec![
                "RMSE, deg/s".into(),
                paper::printed::VELOCITY_LOOP_RMSE.into(),
                f(velocity_fit.rmse_deg_s),
            ],
            vec![
                "RMSE, % of input".into(),
                paper::printed::VELOCITY_LOOP_RMSE_PERCENT.into(),
                f(velocity_fit.rmse_percent_of_input),
            ],
        ],
    );
    let rows: Vec<Vec<String>> = velocity_fit
        .parameters
        .iter()
        .map(|(n, v, ci)| {
            let fixed = velocity_fit.fixed_parameters.iter().any(|x| &x.name == n);
            // A parameter whose search coordinate ended on a bound (a
            // Coulomb level is its half-plane's `left/right.coulomb`, a
            // static level its `static_excess`).
            let on_bound = velocity_fit.parameters_at_bounds.iter().any(|c| {
                c == n
                    || c.strip_suffix(".static_excess")
                        .is_some_and(|s| n == &format!("{s}.static"))
                    || c.strip_suffix(".coulomb")
                        .is_some_and(|h| n.ends_with(".coulomb") && n.contains(&format!("_{h}")))
            });
            let note = match (fixed, on_bound) {
                (true, _) => "fixed",
                (false, true) => "on a bound",
                (false, false) => "",
            };
            vec![
                n.clone(),
                f(*v),
                format!("[{}, {}]", f(ci[0]), f(ci[1])),
                note.to_owned(),
            ]
        })
        .collect();
    rep.table(
        &["parameter (SI, deg/s, V)", "value", "95 % interval", ""],
        &rows,
    );
    for x in &velocity_fit.fixed_parameters {
        rep.paragraph(&format!(
            "Fixed: `{}` = {} ({}).",
            x.name,
            f(x.value),
            x.reason
        ));
    }
    let checks: Vec<String> = velocity_fit
        .validation_rmse_deg_s
        .iter()
        .map(|v| f(*v))
        .collect();
    rep.paragraph(&format!(
        "Fitted by the closed-loop replay of the reference through the known PI and notch (input delay {} period(s), {} evaluations, {:.1} s). Intervals: {}. Verified, as the paper, on four further records, each with its own noise and environment draw: closed-loop RMSE {} deg/s.",
        velocity_fit.delay,
        velocity_fit.evaluations,
        velocity_fit.seconds,
        velocity_fit.ci_method,
        checks.join(", ")
    ));
    rep.paragraph(&format!(
        "The fitted steady-state friction (with its half-plane biases) against the simulator's truth (friction, cable restraint and imbalance) at the record's rates and angles: RMS error {:.1} % of the truth's static level.{}",
        velocity_fit.curve_error_percent,
        if velocity_fit.parameters_at_bounds.is_empty() {
            " No search coordinate ended on a bound.".to_owned()
        } else {
            format!(
                " On a bound of the search (not placed by the record, reported with the whole range): {}.",
                velocity_fit.parameters_at_bounds.join(", ")
            )
        }
    ));
    for w in &velocity_fit.warnings {
        rep.paragraph(&format!("Warning: {w}"));
    }
    let id = &runs.identification;
    let (t, w, u) = (col(id, "t")?, col(id, "w1_gyro")?, col(id, "u")?);
    // Everything the fit used, so that `ispkit identify --model velocity-loop`
    // refits this very record.
    let (v, theta2) = (col(id, "v")?, col(id, "theta2")?);
    let file = csv(
        dir,
        "velocity-loop-identification",
        &[
            ("t", t),
            ("reference", u),
            ("w1_gyro", w),
            ("v", v),
            ("theta2", theta2),
        ],
    )?;
    let chart = Chart {
        title: "Identification run: Eq. (20) through the PI loop, still carrier".into(),
        x_label: "t (s)".into(),
        y_label: "rate (deg/s)".into(),
        series: vec![
            Series::line("reference, Eq. (20)", t, u),
            Series::line("measured w1", t, w),
        ],
    };
    rep.figure(
        &chart.to_svg(900, 380)?,
        "The identification record.",
        Some(&file),
    );
    // The identified friction curves, with their 95 % bands and the
    // record's friction they were fitted to.
    let model_path = dir.dir().join("identified-model.toml");
    if let Ok(m) = ispkit_sim::model::ModelFile::read(&model_path)
        && let Ok(curve) = m.friction.try_build()
    {
        let ws: Vec<f64> = (-200..=200).map(|i| f64::from(i) * 0.02).collect();
        // A half-plane is the side of the gimbal angle theta2: left for
        // theta2 <= 0, right for theta2 > 0 (only its sign matters).
        let sides = [("left", -0.01), ("right", 0.01)];
        let curves: Vec<Vec<f64>> = sides
            .iter()
            .map(|(_, theta)| {
                ws.iter()
                    .map(|w| curve.torque(w.to_radians(), *theta))
                    .collect()
            })
            .collect();
        let bands: Vec<(Vec<f64>, Vec<f64>)> = match &m.linear {
            Some(lin) => sides
                .iter()
                .zip(&curves)
                .map(|((_, theta), mid)| {
                    friction_band(mid, &ws, &velocity_fit.parameters, lin.ke, *theta)
                })
                .collect(),
            None => curves.iter().map(|c| (c.clone(), c.clone())).collect(),
        };
        let measured = match &m.linear {
            Some(lin) => measured_friction(
                t.len(),
                w,
                v,
                theta2,
                lin,
                velocity_fit.delay,
                4.0,
                BIN_DEG_S,
            ),
            None => Vec::new(),
        };
        let file = csv(
            dir,
            "friction-fit",
            &[
                ("w_deg_s", &ws),
                ("torque_left", &curves[0]),
                ("torque_right", &curves[1]),
                ("torque_left_lo", &bands[0].0),
                ("torque_left_hi", &bands[0].1),
                ("torque_right_lo", &bands[1].0),
                ("torque_right_hi", &bands[1].1),
            ],
        )?;
        let (mut bin_side, mut bin_w, mut bin_t, mut bin_n) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for b in &measured {
            bin_side.push(if b.right { 1.0 } else { -1.0 });
            bin_w.push(b.w_deg_s);
            bin_t.push(b.torque);
            bin_n.push(b.samples as f64);
        }
        let data_file = csv(
            dir,
            "friction-data",
            &[
                ("half_plane", &bin_side),
                ("w_deg_s", &bin_w),
                ("torque", &bin_t),
                ("samples", &bin_n),
            ],
        )?;
        let mut series = Vec::new();
        for (i, (side, _)) in sides.iter().enumerate() {
            let (lo, hi) = &bands[i];
            series.extend(half_plane_series(
                side,
                i,
                i == 1,
                &ws,
                &curves[i],
                (lo, hi),
                &measured,
            ));
        }
        let chart = Chart {
            title: "Identified improved Stribeck friction against the record".into(),
            x_label: "w2 (deg/s)".into(),
            y_label: "friction torque (N m)".into(),
            series,
        };
        rep.figure(
            &chart.to_svg(900, 420)?,
            &format!(
                "The friction fit, per half-plane of the gimbal angle (left: theta2 <= 0, right: theta2 > 0; the cable restraint and imbalance make the two differ by a bias): the fitted curve, its 95 % band (each of the 24 parameters at an end of its interval, one at a time) and the record's friction it was fitted to, Ke (v(k-1-d) - (w(k) - a w(k-1)) / b) from the identification record, averaged in bins of {BIN_DEG_S} deg/s (bins of at least {MIN_BIN} samples; {} bins, data: {data_file}).",
                measured.len()
            ),
            Some(&file),
        );
    }
    // Table I.
    rep.heading("Table I: the general controlled process, Eq. (19)");
    let t1 = &r.table1;
    let (g, o) = (&t1.simulation_ga, &t1.one_step);
    let ci = |f: &ispkit_paper::general_process::Table1Fit, k: &str| {
        f.estimates.ci95.get(k).map_or_else(
            || "-".to_owned(),
            |c| format!("[{}, {}]", self::f(c[0]), self::f(c[1])),
        )
    };
    let mark = |k: &str| {
        if g.on_bound(k) { " (on its bound)" } else { "" }
    };
    let labels = ["a+", "b+", "a-", "b-", "RMSE (deg/s)", "b0", "s0(0)"];
    let rows: Vec<Vec<String>> = labels
        .into_iter()
        .zip(paper::printed::TABLE1)
        .zip(g.estimates.rows().into_iter().zip(o.estimates.rows()))
        .map(|((n, p), ((k, a), (_, b)))| {
            vec![
                n.into(),
                p.to_owned(),
                format!("{}{}", f(a), mark(k)),
                ci(g, k),
                f(b),
                ci(o, k),
            ]
        })
        .collect();
    rep.table(
        &[
            "",
            "paper",
            "GA, output error",
            "95 % interval",
            "one-step least squares",
            "95 % interval",
        ],
        &rows,
    );
    rep.paragraph(&format!(
        "Eq. (20) into the PI+NFFCS loop on a still carrier, at the MRAC period {} ms, fitted as the paper names it: the GA minimising the RMSE of the model's simulated output, a in [0, 1), b in (0, 2] (then a Nelder-Mead polish of the GA's best); the one-step least-squares fit of the same record beside it. The MRAC rows use the GA's values. GA: {}. One-step: {}. Intervals (GA): {}.",
        t1.mrac_period_ms, g.s0_rule, o.s0_rule, g.ci_method
    ));
    for w in g.warnings.iter().chain(&o.warnings) {
        rep.paragraph(&format!("Warning: {w}"));
    }
    let rows: Vec<Vec<String>> = r
        .mrac_by_fit
        .iter()
        .map(|m| {
            vec![
                m.fit.clone(),
                f(m.b0),
                f(m.s0),
                f(m.pa_percent),
                f(m.rls_percent),
                f(m.startup_peak_deg_s),
            ]
        })
        .collect();
    rep.table(
        &[
            "MRAC with the fit",
            "b0",
            "s0(0)",
            "PA-MRAC %",
            "RLS-MRAC %",
            "start-up peak |w1|, deg/s",
        ],
        &rows,
    );
    // Section III.D, Fig. 4.
    rep.heading("Section III.D: the tracking simulation (Fig. 4)");
    let tr = &r.tracking_simulation;
    rep.paragraph(&format!(
        "As the paper, the tracking system of Fig. 3 is simulated with the identified velocity-loop model as the plant (its input delay {} period(s)), the NFFCS built from the same model with gamma halved, and the MRAC at the period of Table I ({} ms). The same system on the simulated platform gives PA {:.2} %, RLS {:.2} % (a prediction).",
        r.velocity_loop.delay,
        r.table1.mrac_period_ms,
        tr.platform_isolation_percent[0],
        tr.platform_isolation_percent[1]
    ));
    rep.table(
        &["", "paper", "ispkit"],
        &[
            vec![
                "PA-MRAC isolation %".into(),
                paper::printed::TRACKING[0].into(),
                f(tr.pa_isolation_percent),
            ],
            vec![
                "RLS-MRAC isolation %".into(),
                paper::printed::TRACKING[1].into(),
                f(tr.rls_isolation_percent),
            ],
            vec![
                "peak error, first 60 ms (PA, RLS), deg/s".into(),
                "RLS larger".into(),
                format!(
                    "{}, {}",
                    f(tr.initial_error_deg_s[0]),
                    f(tr.initial_error_deg_s[1])
                ),
            ],
            vec![
                "settled after (PA, RLS), ms".into(),
                "RLS faster".into(),
                format!("{:.0}, {:.0}", tr.convergence_ms[0], tr.convergence_ms[1]),
            ],
            vec![
                "RMS error / RMS turbulence, same window (PA, RLS), %".into(),
                "-".into(),
                format!("{}, {}", f(tr.rms_percent[0]), f(tr.rms_percent[1])),
            ],
        ],
    );
    let mut series = Vec::new();
    let mut cols_t = Vec::new();
    let mut cols_e = Vec::new();
    for (name, run) in [("PA", &runs.tracking[0]), ("RLS", &runs.tracking[1])] {
        let t = run.column("t")?;
        let w = run.column("w")?;
        let w2 = run.column("w2")?;
        let n = t.iter().take_while(|t| **t < 0.06).count();
        let tm: Vec<f64> = t[..n].iter().map(|t| t * 1e3).collect();
        let e: Vec<f64> = w2[..n].iter().zip(&w[..n]).map(|(a, b)| a + b).collect();
        series.push(if name == "PA" {
            Series::line(name, &tm, &e)
        } else {
            Series::dashed(name, &tm, &e)
        });
        cols_t.push(tm);
        cols_e.push(e);
    }
    let file = csv(
        dir,
        "fig4",
        &[
            ("t_ms", &cols_t[0]),
            ("error_pa", &cols_e[0]),
            ("error_rls", &cols_e[1]),
        ],
    )?;
    let chart = Chart {
        title: "Fig. 4 analog: tracking error w2 - (-w), first 60 ms".into(),
        x_label: "t (ms)".into(),
        y_label: "tracking error (deg/s)".into(),
        series,
    };
    rep.figure(
        &chart.to_svg(900, 380)?,
        &format!(
            "Fig. 4: MRAC with PA (solid) and with RLS (dashed), at {} ms.",
            r.tracking_simulation.mrac_period_ms
        ),
        Some(&file),
    );
    // Tables II-III.
    rep.heading("Sections II.B and IV: ten experiments per controller (Tables II, III)");
    let row = |name: &str, row: &ispkit_paper::reproduction::Row| {
        vec![
            name.to_owned(),
            paper::printed_percent(row.paper_percent),
            f(row.isolation_percent),
            format!("{:+.2}", row.isolation_percent - row.paper_percent),
            f(row.startup_peak_deg_s),
            row.experiments
                .iter()
                .map(|v| format!("{v:.2}"))
                .collect::<Vec<_>>()
                .join(" "),
        ]
    };
    rep.table(
        &[
            "controller",
            "paper %",
            "ispkit %",
            "difference",
            "start-up peak |w1| (first 1 s), deg/s",
            "experiments",
        ],
        &[
            row("PI", &r.rows.pi),
            row("PI+NFFCS", &r.rows.pi_nffcs),
            row("PA-MRAC", &r.rows.pa_mrac),
            row("RLS-MRAC", &r.rows.rls_mrac),
        ],
    );
    rep.paragraph(&format!(
        "Improvement of PI+NFFCS over PI: paper {} %, ispkit {:.2} %. Over PI+NFFCS: PA paper {} %, ispkit {:.2} %; RLS paper {} %, ispkit {:.2} %.",
        paper::printed::NFFCS_IMPROVEMENT,
        r.nffcs_improvement_percent,
        paper::printed::MRAC_IMPROVEMENT[0],
        r.improvement_over_nffcs_percent[0],
        paper::printed::MRAC_IMPROVEMENT[1],
        r.improvement_over_nffcs_percent[1]
    ));
    if !r.what_if.is_empty() {
        let mut rows = vec![vec![
            "as run".to_owned(),
            f(r.rows.pi.isolation_percent),
            f(r.rows.pi_nffcs.isolation_percent),
            f(r.rows.pa_mrac.isolation_percent),
            f(r.rows.rls_mrac.isolation_percent),
        ]];
        for w in &r.what_if {
            rows.push(vec![
                w.change.clone(),
                f(w.rows.pi),
                f(w.rows.pi_nffcs),
                f(w.rows.pa_mrac),
                f(w.rows.rls_mrac),
            ]);
        }
        rep.paragraph("What-ifs: each change applied to every row (Table I re-identified with it, the NFFCS of step 2 kept), mean isolation %:");
        rep.table(&["change", "PI", "PI+NFFCS", "PA-MRAC", "RLS-MRAC"], &rows);
        rep.paragraph("The chains here keep the platform's calibration. `ispkit sensor-study` compares them properly, each recalibrated on the PI and PI+NFFCS rows, with the MRAC at 1, 2, 5 and 10 ms (docs/sensor-study.md).");
    }
    let mut series = Vec::new();
    let mut table_cols: Vec<Vec<f64>> = Vec::new();
    for (j, (name, c)) in ["PI", "PI+NFFCS", "PA-MRAC", "RLS-MRAC"]
        .iter()
        .zip(&runs.campaigns)
        .enumerate()
    {
        // Each controller's dots a little apart around the experiment's
        // number (-0.15, -0.05, 0.05, 0.15), so that equal values do not hide
        // one another; the CSV has the numbers themselves.
        let dodge = (j as f64 - 1.5) * 0.1;
        let k: Vec<f64> = c
            .experiments
            .iter()
            .map(|e| e.index as f64 + dodge)
            .collect();
        let phi: Vec<f64> = c.experiments.iter().map(|e| e.isolation_percent).collect();
        series.push(Series::points(name, &k, &phi));
        table_cols.push(phi);
    }
    // Numbered from 0, as `ispkit run` and its experiment-NNNN.csv files.
    let k: Vec<f64> = (0..table_cols[0].len()).map(|i| i as f64).collect();
    let file = csv(
        dir,
        "isolation-per-experiment",
        &[
            ("experiment", &k),
            ("pi", &table_cols[0]),
            ("pi_nffcs", &table_cols[1]),
            ("pa_mrac", &table_cols[2]),
            ("rls_mrac", &table_cols[3]),
        ],
    )?;
    let chart = Chart {
        title: "Isolation by Eq. (1) per experiment and controller".into(),
        x_label: "experiment".into(),
        y_label: "isolation (%)".into(),
        series,
    };
    rep.figure(
        &chart.with_integer_x().to_svg(900, 400)?,
        "Isolation by Eq. (1) of each experiment, numbered from 0 as ispkit run numbers them (the four controllers' dots set a little apart around each number); each experiment has its own seed and environment draw, the same for every controller.",
        Some(&file),
    );
    // Figs. 9-10.
    for (fig, name, run) in [
        ("fig9", "PA-MRAC", &runs.fig9),
        ("fig10", "RLS-MRAC", &runs.fig10),
    ] {
        let (t, w, w1, s0) = (
            col(run, "t")?,
            col(run, "w")?,
            col(run, "w1")?,
            col(run, "s0")?,
        );
        let file = csv(dir, fig, &[("t", t), ("w", w), ("w1", w1), ("s0", s0)])?;
        let mut figure = |title: String,
                          y_label: &str,
                          legend: &str,
                          x: &[f64],
                          y: &[f64],
                          height: u32,
                          caption: &str|
         -> anyhow::Result<()> {
            let chart = Chart::over_time(title, y_label, vec![Series::line(legend, x, y)]);
            rep.figure(&chart.to_svg(900, height)?, caption, Some(&file));
            Ok(())
        };
        figure(
            format!(
                "{} analog: {name}, experiment {} (isolation {:.2} %)",
                if fig == "fig9" { "Fig. 9" } else { "Fig. 10" },
                run.index,
                run.isolation_percent
            ),
            "w1 (deg/s)",
            "w1",
            t,
            w1,
            340,
            &format!("(a) w1 of the best {name} experiment, the whole run."),
        )?;
        // The start-up transient and the steady state, each on its own scale.
        let start = t.iter().take_while(|t| **t < 1.0).count();
        let settle = run.settle_s;
        let steady = t.iter().take_while(|t| **t < settle).count();
        figure(
            format!("{name}: start-up, first second"),
            "w1 (deg/s)",
            "w1",
            &t[..start],
            &w1[..start],
            300,
            "(a1) the start-up transient.",
        )?;
        figure(
            format!("{name}: steady state, t >= {settle} s (the window of Eq. (1))"),
            "w1 (deg/s)",
            "w1",
            &t[steady..],
            &w1[steady..],
            300,
            "(a2) the steady state on its own scale.",
        )?;
        figure(
            format!("{name}: s0(k), t >= {settle} s"),
            "s0",
            "s0",
            &t[steady..],
            &s0[steady..],
            300,
            &format!(
                "(b) s0 of the same {name} experiment over the window of the statistics below (the whole run is in the CSV)."
            ),
        )?;
    }
    rep.heading("Section IV.F: statistics of s0");
    rep.paragraph(&format!(
        "Over t in [{}, {}] s, the isolation window of Eq. (1), of the best experiment of each law.",
        r.s0_statistics.window_s[0], r.s0_statistics.window_s[1]
    ));
    let s0row = |name: &str, s: Option<ispkit_sim::experiment::S0Statistics>, p: [&str; 4]| {
        let o = s.map_or([f64::NAN; 4], |s| [s.max, s.min, s.range, s.normalized_std]);
        vec![
            name.to_owned(),
            format!("{} / {}", p[0], f(o[0])),
            format!("{} / {}", p[1], f(o[1])),
            format!("{} / {}", p[2], f(o[2])),
            format!("{} / {}", p[3], f(o[3])),
        ]
    };
    rep.table(
        &[
            "law (paper / ispkit)",
            "max",
            "min",
            "range",
            "std, normalized to mean 1",
        ],
        &[
            s0row("PA", r.s0_statistics.pa, paper::printed::S0_PA),
            s0row("RLS", r.s0_statistics.rls, paper::printed::S0_RLS),
        ],
    );
    dir.write("index.html", &rep.to_html())?;
    dir.write("reproduce.json", &serde_json::to_string_pretty(r)?)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn figures_read_to_four_significant_places() {
        let n = |v: f64| figure_text(&Figure::Number(v));
        assert_eq!(n(18.0), "18");
        assert_eq!(n(67_000.0), "67000");
        assert_eq!(n(23.968_449_810_713_14), "23.97");
        assert_eq!(n(0.001_373_291_015_625), "0.001373");
        assert_eq!(n(0.041_507_28), "0.04151");
        assert_eq!(n(304.892_108_88), "304.9");
        assert_eq!(n(8.583_068_847_656_25e-5), "8.583e-5");
        assert_eq!(n(92_959.198), "9.296e4");
        assert_eq!(figure_text(&Figure::Text("converter".into())), "converter");
    }

    #[test]
    fn the_chain_is_a_table_row_per_signal() {
        let chain = ispkit_paper::reproduction::sensor_chain(
            &ispkit_paper::platform::default_platform().unwrap(),
        )
        .unwrap();
        let mut rep = Report::new("t");
        sensor_chain(&mut rep, &chain);
        let html = rep.to_html();
        assert_eq!(html.matches("<tr><td>").count(), chain.len());
        assert!(html.contains("<td>sensors.iag_resolver</td>"));
        // The platform's 64X resolvers on 16-bit converters: 360 / 2^16 el.
        // deg = 0.005493, 360 / (64 2^16) deg = 8.583e-5 = 1.498 urad.
        assert!(
            html.contains(
                "speed_ratio = 64; bits = 16; resolution_el_deg = 0.005493; resolution_deg = 8.583e-5; resolution_urad = 1.498"
            ),
            "{html}"
        );
        assert!(html.contains(&crate::report::escape(chain[0].part_class.as_str())));
    }
}
