//! The whole procedure on one platform, and everything it measured.

use std::path::Path;

use ispkit_ident::first_order::FirstOrderFit;
use ispkit_sim::Table;
use ispkit_sim::campaign::CampaignResult;
use ispkit_sim::experiment::{Experiment, S0Statistics, SimResult};
use ispkit_sim::scenario::{CompensatorParams, Scenario};
use serde::Serialize;

use crate::general_process::{Table1, identify_general_process};
use crate::plan::{campaign, controller_scenarios, mrac_laws, tracking_scenario};
use crate::tracking::{Tracking, convergence, model_tracking, tracking_error};
use crate::velocity_loop::{VelocityLoopReport, identify_velocity_loop, model_file};
use crate::what_if::{Change, WhatIf, what_if};
use crate::{PaperError, Plan, Progress, paper};

/// Start-up window of [`Row::startup_peak_deg_s`], s.
pub const STARTUP_S: f64 = 1.0;

/// One controller row of Tables II/III.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    /// Mean isolation, %.
    pub isolation_percent: f64,
    /// Each experiment's isolation, %, by experiment index (0, 1, ...).
    pub experiments: Vec<f64>,
    /// The paper's mean, %.
    pub paper_percent: f64,
    /// Largest |w1| over the first second of any experiment, deg/s (the
    /// paper's purpose of the identified initial values is "avoiding large
    /// initial oscillation").
    pub startup_peak_deg_s: f64,
}

/// The four controllers.
#[derive(Debug, Clone, Serialize)]
pub struct Rows {
    /// PI.
    pub pi: Row,
    /// PI + NFFCS.
    pub pi_nffcs: Row,
    /// PA-MRAC.
    pub pa_mrac: Row,
    /// RLS-MRAC.
    pub rls_mrac: Row,
}

/// Section IV.F, with its window.
#[derive(Debug, Clone, Serialize)]
pub struct S0Report {
    /// PA-MRAC (in the experiment with the best isolation, as Fig. 9).
    pub pa: Option<S0Statistics>,
    /// RLS-MRAC (as Fig. 10).
    pub rls: Option<S0Statistics>,
    /// The window the statistics cover, s: the isolation window of Eq. (1).
    pub window_s: [f64; 2],
}

/// What the MRAC rows give with one fit's `b0` and `s0(0)`.
#[derive(Debug, Clone, Serialize)]
pub struct MracByFit {
    /// The fit (`simulation` or `one-step`).
    pub fit: String,
    /// Its b0.
    pub b0: f64,
    /// Its s0(0).
    pub s0: f64,
    /// PA-MRAC mean isolation, %.
    pub pa_percent: f64,
    /// RLS-MRAC mean isolation, %.
    pub rls_percent: f64,
    /// Largest start-up |w1| of the two rows, deg/s.
    pub startup_peak_deg_s: f64,
}

/// A sensor of the platform as the run used it.
#[derive(Debug, Clone, Serialize)]
pub struct SensorEntry {
    /// The signal it gives.
    pub signal: String,
    /// Its settings, as the scenario gives them.
    pub figures: String,
    /// Where the figures come from (the scenario file's comments).
    pub source: String,
}

/// Everything `reproduce` measured (the `--json` output).
#[derive(Debug, Clone, Serialize)]
pub struct Reproduction {
    /// Step 1: the velocity-loop fit.
    pub velocity_loop: VelocityLoopReport,
    /// Step 3: Table I.
    pub table1: Table1,
    /// The MRAC rows with each fit of Table I.
    pub mrac_by_fit: Vec<MracByFit>,
    /// Step 4: Section III.D.
    pub tracking_simulation: Tracking,
    /// Step 5: Tables II and III and Section II.B's rows.
    pub rows: Rows,
    /// Improvements over PI + NFFCS (Section IV.F), %: PA, RLS (paper: 32.01, 27.76).
    pub improvement_over_nffcs_percent: [f64; 2],
    /// Improvement of PI + NFFCS over PI (Section II.B), % (paper: 41.76).
    pub nffcs_improvement_percent: f64,
    /// Step 6.
    pub s0_statistics: S0Report,
    /// The sensors every row used.
    pub sensor_chain: Vec<SensorEntry>,
    /// What-ifs, each on all four rows.
    pub what_if: Vec<WhatIf>,
    /// Wall time, s.
    pub seconds: f64,
}

/// The runs the figures are drawn from.
pub struct Runs {
    /// Step 1's identification run.
    pub identification: SimResult,
    /// Step 3's identification run.
    pub general_process: SimResult,
    /// Step 3's fits: the GA on the output error, the one-step least squares.
    pub first_order: [FirstOrderFit; 2],
    /// Step 4's tracking simulations on the identified model, PA and RLS
    /// (columns `t`, `w`, `w2`, `u`, `v`, `s0`).
    pub tracking: [Table; 2],
    /// The PA-MRAC experiment of Fig. 9.
    pub fig9: SimResult,
    /// The RLS-MRAC experiment of Fig. 10.
    pub fig10: SimResult,
    /// The four campaigns: PI, PI+NFFCS, PA, RLS (without signals).
    pub campaigns: [CampaignResult; 4],
    /// The identified compensator's model file.
    pub model: ispkit_sim::model::ModelFile,
}

/// `100 (1 - new / old)`.
pub fn improvement(old: f64, new: f64) -> f64 {
    100.0 * (1.0 - new / old)
}

/// Largest |w1| over the first [`STARTUP_S`] of a recorded run, deg/s.
fn startup_peak(r: &SimResult) -> f64 {
    let Some(sig) = r.signals.as_ref().map(|s| s.table()) else {
        return f64::NAN;
    };
    let (Ok(t), Ok(w1)) = (sig.column("t"), sig.column("w1")) else {
        return f64::NAN;
    };
    t.iter()
        .zip(w1)
        .take_while(|(t, _)| **t < STARTUP_S)
        .fold(0.0f64, |m, (_, w)| m.max(w.abs()))
}

/// A campaign recorded for its start-up peaks, returned without signals.
fn row_campaign(
    s: &Scenario,
    base: &Path,
    plan: &Plan,
) -> Result<(CampaignResult, f64), PaperError> {
    let mut c = campaign(s, base, plan.experiments, plan.threads, true)?;
    let peak = c
        .experiments
        .iter()
        .map(startup_peak)
        .fold(0.0f64, f64::max);
    for e in &mut c.experiments {
        e.signals = None;
    }
    Ok((c, peak))
}

fn row(c: &CampaignResult, paper: f64, peak: f64) -> Row {
    Row {
        isolation_percent: c.isolation_percent,
        experiments: c.experiments.iter().map(|e| e.isolation_percent).collect(),
        paper_percent: paper,
        startup_peak_deg_s: peak,
    }
}

/// The sensors of `s`, with the figures it runs them at.
pub fn sensor_chain(s: &Scenario) -> Vec<SensorEntry> {
    let src =
        "scenario [sensors]; each figure's part class and source are in the comment beside it";
    let e = |signal: &str, figures: String| SensorEntry {
        signal: signal.into(),
        figures,
        source: src.into(),
    };
    let sn = &s.sensors;
    vec![
        e("w1 (IAG inertial rate, gyro)", format!("{:?}", sn.gyro)),
        e(
            "theta2 (IAG angle, resolver)",
            format!("{:?}", sn.iag_resolver),
        ),
        e("w2_hat (IAG relative rate)", format!("{:?}", sn.iag_rate)),
        e(
            "thetaA (OAG angle, resolver)",
            format!("{:?}", sn.oag_resolver),
        ),
        e("w2a_hat (OAG relative rate)", format!("{:?}", sn.oag_rate)),
        e(
            "theta_e (IEG angle, resolver)",
            format!("{:?}", sn.ieg_resolver),
        ),
        e(
            "theta_E (OEG angle, resolver)",
            format!("{:?}", sn.oeg_resolver),
        ),
    ]
}

/// The what-ifs `reproduce` runs, each on all four rows: exact resolvers,
/// the study's other two sensor chains (a 1X resolver and a 26-bit optical
/// encoder in place of the platform's 64X resolvers, not recalibrated: the
/// sensor study recalibrates), and an MRAC ten times slower than the loop.
pub fn default_changes() -> Result<Vec<Change>, PaperError> {
    let platform = crate::platform::default_platform()?;
    let mut changes = vec![Change::IdealResolvers];
    for ((file, _), chain) in crate::sensor_study::CHAIN_FILES
        .iter()
        .zip(crate::sensor_study::chains()?)
    {
        // The platform's own chain is no what-if.
        if chain.apply(&platform) != platform {
            changes.push(Change::SensorChain {
                name: format!("{} (scenarios/chains/{file})", chain.name),
                chain: Box::new(chain),
            });
        }
    }
    changes.push(Change::MracDivider(10));
    Ok(changes)
}

/// Runs the paper's procedure on `platform` (relative paths against `base`);
/// `changes` are the what-ifs to run on all four rows.
pub fn reproduce(
    platform: &Scenario,
    base: &Path,
    plan: &Plan,
    changes: &[Change],
    progress: &mut dyn Progress,
) -> Result<(Reproduction, Runs), PaperError> {
    let started = std::time::Instant::now();
    let steps = 6;
    // Every what-if is checked before the long work, so that a bad chain
    // fails in a second rather than after the rows.
    for c in changes {
        Experiment::new(&c.apply(platform), base)?;
    }
    let mut platform = platform.clone();
    // 1-2. The velocity loop, and the compensator built from its fit.
    progress.step(
        1,
        steps,
        "identifying the velocity loop (Section II.A) and building its NFFCS",
    );
    let (vl_fit, vl_report, id_run) = identify_velocity_loop(&platform, base, plan, progress)?;
    let model = vl_fit
        .model
        .as_ref()
        .ok_or_else(|| PaperError::Failed("the velocity-loop fit gave no model".into()))?;
    let model_file = model_file(model, vl_report.rmse_deg_s);
    platform.compensator = CompensatorParams::Curve(model_file.friction);
    // 3. The general controlled process.
    progress.step(
        2,
        steps,
        "identifying the general controlled process, Eq. (19)",
    );
    let (table1, fits, fo_run) = identify_general_process(&platform, base, plan, progress)?;
    // 4. Section III.D.
    progress.step(3, steps, "tracking simulation (Section III.D)");
    let rows_s = controller_scenarios(&platform, plan, table1.b0, table1.s0);
    let track = [tracking_scenario(&rows_s[2]), tracking_scenario(&rows_s[3])];
    let mut platform_tr = [f64::NAN; 2];
    let mut model_tr = Vec::new();
    for (i, t) in track.iter().enumerate() {
        platform_tr[i] = Experiment::new(t, base)?.run(0, false).isolation_percent;
        model_tr.push(model_tracking(t, model, vl_report.delay, base)?);
    }
    let mut peaks = [0.0; 2];
    let mut conv = [0.0; 2];
    for (i, (_, sig)) in model_tr.iter().enumerate() {
        let (t, e) = tracking_error(sig)?;
        (peaks[i], conv[i]) = convergence(&t, &e);
    }
    let tracking = Tracking {
        pa_isolation_percent: model_tr[0].0,
        rls_isolation_percent: model_tr[1].0,
        initial_error_deg_s: peaks,
        convergence_ms: conv,
        mrac_period_ms: table1.mrac_period_ms,
        platform_isolation_percent: platform_tr,
    };
    // 5. The experiments.
    progress.step(
        4,
        steps,
        "ten experiments per controller (Sections II.B, IV)",
    );
    let mut results = Vec::new();
    let mut row_peaks = Vec::new();
    for s in &rows_s {
        let t = std::time::Instant::now();
        let (c, p) = row_campaign(s, base, plan)?;
        progress.detail(&format!(
            "{}: {} experiments of {} s, {:.2} s",
            s.name,
            plan.experiments,
            plan.duration,
            t.elapsed().as_secs_f64()
        ));
        results.push(c);
        row_peaks.push(p);
    }
    let [pi, nffcs, pa, rls]: [CampaignResult; 4] = results
        .try_into()
        .map_err(|_| PaperError::Failed("four campaigns".into()))?;
    let rows = Rows {
        pi: row(&pi, paper::PI, row_peaks[0]),
        pi_nffcs: row(&nffcs, paper::PI_NFFCS, row_peaks[1]),
        pa_mrac: row(&pa, paper::PA_MEAN, row_peaks[2]),
        rls_mrac: row(&rls, paper::RLS_MEAN, row_peaks[3]),
    };
    // What the MRAC does with the other fit's values.
    let mut mrac_by_fit = vec![MracByFit {
        fit: table1.simulation_ga.objective.clone(),
        b0: table1.b0,
        s0: table1.s0,
        pa_percent: pa.isolation_percent,
        rls_percent: rls.isolation_percent,
        startup_peak_deg_s: row_peaks[2].max(row_peaks[3]),
    }];
    {
        let f = &table1.one_step;
        let mut other = rows_s.clone();
        let laws = mrac_laws(f.s0);
        let mut iso = [f64::NAN; 2];
        let mut peak = 0.0f64;
        for (i, law) in laws.into_iter().enumerate() {
            let s = &mut other[2 + i];
            s.controller.mrac.b0 = f.b0;
            s.controller.law = law;
            let (c, p) = row_campaign(s, base, plan)?;
            iso[i] = c.isolation_percent;
            peak = peak.max(p);
        }
        mrac_by_fit.push(MracByFit {
            fit: f.objective.clone(),
            b0: f.b0,
            s0: f.s0,
            pa_percent: iso[0],
            rls_percent: iso[1],
            startup_peak_deg_s: peak,
        });
    }
    // 6. s0 in the best experiment of each law, as the paper's Figs. 9-10.
    progress.step(5, steps, "s0 statistics (Section IV.F)");
    let best = |c: &CampaignResult| {
        c.experiments
            .iter()
            .min_by(|x, y| x.isolation_percent.total_cmp(&y.isolation_percent))
            .map_or(0, |e| e.index)
    };
    let fig9 = Experiment::new(&rows_s[2], base)?.run(best(&pa), true);
    let fig10 = Experiment::new(&rows_s[3], base)?.run(best(&rls), true);
    // What-ifs, each on every row.
    progress.step(6, steps, "what-ifs, each on all four rows");
    let mut what_ifs = Vec::new();
    for c in changes {
        what_ifs.push(what_if(&platform, base, plan, c, progress)?);
    }
    let reproduction = Reproduction {
        velocity_loop: vl_report,
        table1,
        mrac_by_fit,
        tracking_simulation: tracking,
        nffcs_improvement_percent: improvement(pi.isolation_percent, nffcs.isolation_percent),
        improvement_over_nffcs_percent: [
            improvement(nffcs.isolation_percent, pa.isolation_percent),
            improvement(nffcs.isolation_percent, rls.isolation_percent),
        ],
        rows,
        s0_statistics: S0Report {
            pa: fig9.s0,
            rls: fig10.s0,
            window_s: [fig9.settle_s, fig9.window_end_s],
        },
        sensor_chain: sensor_chain(&platform),
        what_if: what_ifs,
        seconds: started.elapsed().as_secs_f64(),
    };
    let [tr_pa, tr_rls]: [Table; 2] = model_tr
        .into_iter()
        .map(|(_, t)| t)
        .collect::<Vec<_>>()
        .try_into()
        .map_err(|_| PaperError::Failed("two tracking runs".into()))?;
    Ok((
        reproduction,
        Runs {
            identification: id_run,
            general_process: fo_run,
            first_order: fits,
            tracking: [tr_pa, tr_rls],
            fig9,
            fig10,
            campaigns: [pi, nffcs, pa, rls],
            model: model_file,
        },
    ))
}
