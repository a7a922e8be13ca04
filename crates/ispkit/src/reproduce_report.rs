//! The HTML report of `ispkit reproduce`, with its figures and the CSV
//! behind every figure.

use std::path::Path;

use anyhow::Context;
use ispkit_ident::first_order::FirstOrderFit;
use ispkit_sim::Table;
use ispkit_sim::campaign::CampaignResult;
use ispkit_sim::experiment::SimResult;

use crate::plot::{Chart, Series};
use crate::report::Report;
use crate::reproduce::{Reproduction, paper};

/// The runs the figures are drawn from.
pub struct Runs<'a> {
    /// Step 1's identification run.
    pub identification: &'a SimResult,
    /// Step 3's identification run.
    pub general_process: &'a SimResult,
    /// Step 4's tracking simulations on the identified model, PA and RLS
    /// (columns `t`, `w`, `w2`, ...).
    pub tracking: [&'a ispkit_sim::Table; 2],
    /// The PA-MRAC experiment of Fig. 9.
    pub fig9: &'a SimResult,
    /// The RLS-MRAC experiment of Fig. 10.
    pub fig10: &'a SimResult,
    /// The four campaigns: PI, PI+NFFCS, PA, RLS.
    pub campaigns: [&'a CampaignResult; 4],
    /// Step 3's fit.
    pub first_order: &'a FirstOrderFit,
}

fn col<'a>(r: &'a SimResult, name: &str) -> anyhow::Result<&'a [f64]> {
    Ok(r.signals
        .as_ref()
        .context("signals were recorded")?
        .table()
        .column(name)?)
}

/// Writes a figure's data as CSV and returns the file name.
fn csv(dir: &Path, name: &str, columns: &[(&str, &[f64])]) -> anyhow::Result<String> {
    let names: Vec<&str> = columns.iter().map(|c| c.0).collect();
    let mut t = Table::with_columns(&names);
    let n = columns.iter().map(|c| c.1.len()).min().unwrap_or(0);
    for i in 0..n {
        let row: Vec<f64> = columns.iter().map(|c| c.1[i]).collect();
        t.push_row(&row);
    }
    let file = format!("{name}.csv");
    t.write_csv_file(&dir.join(&file))?;
    Ok(file)
}

fn f(v: f64) -> String {
    if v.abs() < 1e-3 && v != 0.0 {
        format!("{v:.4e}")
    } else {
        format!("{v:.4}")
    }
}

/// Writes `dir/index.html` and the CSV files.
pub fn write(dir: &Path, r: &Reproduction, runs: &Runs<'_>) -> anyhow::Result<()> {
    let mut rep = Report::new("ispkit reproduce: discrete-time direct MRAC in an ISP");
    rep.paragraph(&format!(
        "The paper's procedure on the default platform (scenarios/paper-platform.toml), {:.1} s. \
         The platform is calibrated on the PI and PI+NFFCS rows only; every other figure is a prediction of the model.",
        r.seconds
    ));
    // Section II.A.
    rep.heading("Section II.A: the velocity-loop model");
    let vl = &r.velocity_loop;
    rep.table(
        &["", "paper", "ispkit"],
        &[
            vec![
                "RMSE, deg/s".into(),
                f(paper::VELOCITY_LOOP_RMSE),
                f(vl.rmse_deg_s),
            ],
            vec![
                "RMSE, % of input".into(),
                f(paper::VELOCITY_LOOP_RMSE_PERCENT),
                f(vl.rmse_percent_of_input),
            ],
        ],
    );
    let rows: Vec<Vec<String>> = vl
        .parameters
        .iter()
        .map(|(n, v, ci)| vec![n.clone(), f(*v), format!("[{}, {}]", f(ci[0]), f(ci[1]))])
        .collect();
    rep.table(
        &["parameter (SI, deg/s, V)", "value", "95 % interval"],
        &rows,
    );
    let checks: Vec<String> = vl.validation_rmse_deg_s.iter().map(|v| f(*v)).collect();
    rep.paragraph(&format!(
        "Fitted by the closed-loop replay of the reference through the known PI and notch (input delay {} period(s), {} evaluations, {:.1} s). Intervals: {}. Verified, as the paper, on four further records, each with its own noise and environment draw: closed-loop RMSE {} deg/s.",
        vl.delay,
        vl.evaluations,
        vl.seconds,
        vl.ci_method,
        checks.join(", ")
    ));
    let id = runs.identification;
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
            Series::line("reference (Eq. 20)", t, u),
            Series::line("measured w1", t, w),
        ],
    };
    rep.figure(
        &chart.to_svg(900, 380)?,
        "The identification record.",
        Some(&file),
    );
    // The identified friction curves.
    let model_path = dir.join("identified-model.toml");
    if let Ok(m) = ispkit_sim::model::ModelFile::read(&model_path)
        && let Ok(curve) = m.friction.try_build()
    {
        let ws: Vec<f64> = (-200..=200).map(|i| f64::from(i) * 0.02).collect();
        let left: Vec<f64> = ws
            .iter()
            .map(|w| curve.torque(w.to_radians(), -0.01))
            .collect();
        let right: Vec<f64> = ws
            .iter()
            .map(|w| curve.torque(w.to_radians(), 0.01))
            .collect();
        let file = csv(
            dir,
            "friction-fit",
            &[
                ("w_deg_s", &ws),
                ("torque_left", &left),
                ("torque_right", &right),
            ],
        )?;
        let chart = Chart {
            title: "Identified improved Stribeck friction (the compensator's model)".into(),
            x_label: "w2 (deg/s)".into(),
            y_label: "friction torque (N m)".into(),
            series: vec![
                Series::line("left half-plane", &ws, &left),
                Series::line("right half-plane", &ws, &right),
            ],
        };
        rep.figure(
            &chart.to_svg(900, 380)?,
            "The friction fit, per half-plane.",
            Some(&file),
        );
    }
    // Table I.
    rep.heading("Table I: the general controlled process, Eq. (19)");
    let t1 = &r.table1;
    let names = ["a+", "b+", "a-", "b-", "RMSE (deg/s)", "b0", "s0(0)"];
    let ours = [
        t1.a_pos, t1.b_pos, t1.a_neg, t1.b_neg, t1.rmse, t1.b0, t1.s0,
    ];
    let rows: Vec<Vec<String>> = names
        .iter()
        .zip(paper::TABLE1)
        .zip(ours)
        .map(|((n, p), o)| vec![(*n).into(), f(p), f(o)])
        .collect();
    rep.table(&["", "paper", "ispkit"], &rows);
    if runs.first_order.s0_from == ispkit_ident::first_order::Combination::PooledFallback {
        rep.paragraph("a+ and a- differ in sign: s0(0) is the pooled fit's pole, not sqrt(a+ a-).");
    }
    if runs.first_order.b0_from == ispkit_ident::first_order::Combination::PooledFallback {
        rep.paragraph("b+ and b- differ in sign: b0 is the pooled fit's gain, not sqrt(b+ b-).");
    }
    // Section III.D, Fig. 4.
    rep.heading("Section III.D: the tracking simulation (Fig. 4)");
    let tr = &r.tracking_simulation;
    rep.paragraph(&format!(
        "As the paper, the tracking system of Fig. 3 is simulated with the identified velocity-loop model as the plant (its input delay {} period(s)), the NFFCS built from the same model with gamma halved, and the MRAC at the period of Table I ({:.0} ms). The same system on the simulated platform gives PA {:.2} %, RLS {:.2} % (a prediction).",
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
                f(paper::TRACKING[0]),
                f(tr.pa_isolation_percent),
            ],
            vec![
                "RLS-MRAC isolation %".into(),
                f(paper::TRACKING[1]),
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
        ],
    );
    let mut series = Vec::new();
    let mut cols_t = Vec::new();
    let mut cols_e = Vec::new();
    for (name, run) in [("PA", runs.tracking[0]), ("RLS", runs.tracking[1])] {
        let t = run.column("t")?;
        let w = run.column("w")?;
        let w2 = run.column("w2")?;
        let n = t.iter().take_while(|t| **t < 0.06).count();
        let tm: Vec<f64> = t[..n].iter().map(|t| t * 1e3).collect();
        let e: Vec<f64> = w2[..n].iter().zip(&w[..n]).map(|(a, b)| a + b).collect();
        series.push(Series::line(name, &tm, &e));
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
        "Fig. 4: MRAC with PA and with RLS.",
        Some(&file),
    );
    // Tables II-III.
    rep.heading("Sections II.B and IV: ten experiments per controller (Tables II, III)");
    let row = |name: &str, row: &crate::reproduce::Row| {
        vec![
            name.to_owned(),
            f(row.paper_percent),
            f(row.isolation_percent),
            format!("{:+.2}", row.isolation_percent - row.paper_percent),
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
        "Improvement of PI+NFFCS over PI: paper 41.76 %, ispkit {:.2} %. Over PI+NFFCS: PA paper 32.01 %, ispkit {:.2} %; RLS paper 27.76 %, ispkit {:.2} %.",
        r.nffcs_improvement_percent, r.improvement_over_nffcs_percent[0], r.improvement_over_nffcs_percent[1]
    ));
    if let Some(d) = &r.diagnosis {
        rep.paragraph(&format!(
            "In this model MRAC does not improve on PI+NFFCS. Diagnosis ({}): {}",
            d.change, d.finding
        ));
    }
    let mut series = Vec::new();
    let mut table_cols: Vec<Vec<f64>> = Vec::new();
    for (name, c) in ["PI", "PI+NFFCS", "PA-MRAC", "RLS-MRAC"]
        .iter()
        .zip(runs.campaigns)
    {
        let k: Vec<f64> = c.experiments.iter().map(|e| e.index as f64 + 1.0).collect();
        let phi: Vec<f64> = c.experiments.iter().map(|e| e.isolation_percent).collect();
        series.push(Series::points(name, &k, &phi));
        table_cols.push(phi);
    }
    let k: Vec<f64> = (1..=table_cols[0].len()).map(|i| i as f64).collect();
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
        title: "Isolation (Eq. 1) per experiment and controller".into(),
        x_label: "experiment".into(),
        y_label: "isolation (%)".into(),
        series,
    };
    rep.figure(
        &chart.to_svg(900, 400)?,
        "Each experiment has its own seed and environment draw.",
        Some(&file),
    );
    // Figs. 9-10.
    for (fig, name, run) in [
        ("fig9", "PA-MRAC", runs.fig9),
        ("fig10", "RLS-MRAC", runs.fig10),
    ] {
        let (t, w, w1, s0) = (
            col(run, "t")?,
            col(run, "w")?,
            col(run, "w1")?,
            col(run, "s0")?,
        );
        let file = csv(dir, fig, &[("t", t), ("w", w), ("w1", w1), ("s0", s0)])?;
        let chart = Chart {
            title: format!(
                "{} analog: {name}, experiment {} (isolation {:.2} %)",
                if fig == "fig9" { "Fig. 9" } else { "Fig. 10" },
                run.index + 1,
                run.isolation_percent
            ),
            x_label: "t (s)".into(),
            y_label: "w1 (deg/s)".into(),
            series: vec![Series::line("w1", t, w1)],
        };
        rep.figure(
            &chart.to_svg(900, 340)?,
            &format!("(a) w1 of the best {name} experiment."),
            Some(&file),
        );
        let chart = Chart {
            title: format!("{name}: s0(k)"),
            x_label: "t (s)".into(),
            y_label: "s0".into(),
            series: vec![Series::line("s0", t, s0)],
        };
        rep.figure(
            &chart.to_svg(900, 300)?,
            &format!("(b) s0 of the same {name} experiment."),
            Some(&file),
        );
    }
    rep.heading("Section IV.F: statistics of s0");
    let s0row = |name: &str, s: Option<ispkit_sim::experiment::S0Statistics>, p: [f64; 4]| {
        let o = s.map_or([f64::NAN; 4], |s| [s.max, s.min, s.range, s.normalized_std]);
        vec![
            name.to_owned(),
            format!("{} / {}", f(p[0]), f(o[0])),
            format!("{} / {}", f(p[1]), f(o[1])),
            format!("{} / {}", f(p[2]), f(o[2])),
            format!("{} / {}", f(p[3]), f(o[3])),
        ]
    };
    rep.table(
        &[
            "law (paper / ispkit)",
            "max",
            "min",
            "range",
            "std (mean 1)",
        ],
        &[
            s0row("PA", r.s0_statistics.pa, paper::S0_PA),
            s0row("RLS", r.s0_statistics.rls, paper::S0_RLS),
        ],
    );
    let _ = runs.general_process;
    std::fs::write(dir.join("index.html"), rep.to_html())
        .with_context(|| format!("writing {}", dir.join("index.html").display()))?;
    std::fs::write(dir.join("reproduce.json"), serde_json::to_string_pretty(r)?)?;
    Ok(())
}
