//! `ispkit reproduce`: the paper's procedure, end to end, on the default
//! platform, with every table beside the paper's.
//!
//! 1. identify the velocity loop (Section II.A) from the identification
//!    signal through the PI loop on a still carrier: the 24-parameter model;
//! 2. build the NFFCS from the fitted model (never the simulator's truth);
//! 3. identify the general controlled process PI + NFFCS + plant with
//!    Eq. (19), split by direction (Table I), and derive `b0`, `s0(0)`;
//! 4. the simulation of Section III.D: tracking with the compensation halved
//!    (Fig. 4, isolation over one 6000 ms period);
//! 5. ten experiments each for PI, PI + NFFCS, PA-MRAC, RLS-MRAC (Tables II, III);
//! 6. the statistics of `s0` (Section IV.F).

use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::Args;
use ispkit_core::adaptive_law::{LawParams, ProjectionParams, RlsParams};
use ispkit_core::controller::Mode;
use ispkit_sim::campaign::{CampaignResult, Shard, run_campaign};
use ispkit_sim::carrier::{ProfileParams, SineComponent};
use ispkit_sim::experiment::{Experiment, S0Statistics, SimResult};
use ispkit_sim::scenario::{Scenario, Topology};
use serde::Serialize;

use crate::exit::BadInput;

/// The paper's figures, for the side-by-side tables.
pub mod paper {
    /// Section II.A: RMSE of the velocity-loop model, deg/s, and as % of the input amplitude.
    pub const VELOCITY_LOOP_RMSE: f64 = 0.134;
    /// Section II.A: the RMSE as a percentage of the input's amplitude.
    pub const VELOCITY_LOOP_RMSE_PERCENT: f64 = 3.8;
    /// Table I: a+, b+, a-, b-, RMSE (deg/s), b0, s0(0).
    pub const TABLE1: [f64; 7] = [
        1.3672e-6, 0.9921, 3.6532e-7, 0.9734, 0.1532, 0.9827, 7.07e-7,
    ];
    /// Section III.D: isolation of the tracking simulation, PA and RLS, %.
    pub const TRACKING: [f64; 2] = [1.36, 1.53];
    /// Section II.B: PI and PI + NFFCS averages, %.
    pub const PI: f64 = 23.01;
    /// Section II.B.
    pub const PI_NFFCS: f64 = 13.40;
    /// Table II.
    pub const PA: [f64; 10] = [8.96, 9.35, 8.63, 9.84, 8.62, 9.04, 8.80, 8.10, 9.97, 9.80];
    /// Table III.
    pub const RLS: [f64; 10] = [
        9.81, 9.11, 10.06, 9.12, 9.52, 9.57, 10.48, 10.72, 8.56, 9.86,
    ];
    /// Section IV.F: s0 max, min, range, normalized std for PA and RLS.
    pub const S0_PA: [f64; 4] = [0.048, -0.099, 0.147, 19.33];
    /// Section IV.F.
    pub const S0_RLS: [f64; 4] = [0.0030, -0.0061, 0.0091, 0.92];
}

/// Arguments of `ispkit reproduce`.
#[derive(Debug, Args)]
pub struct ReproduceArgs {
    /// The platform (default: scenarios/paper-platform.toml).
    #[arg(long, default_value = "scenarios/paper-platform.toml")]
    scenario: PathBuf,
    /// Fewer experiments and shorter runs (a smoke test).
    #[arg(long)]
    quick: bool,
    /// Folder for the HTML report, its figures and their CSV.
    #[arg(long, default_value = "reproduce")]
    out: PathBuf,
    /// Print the results as JSON on standard output.
    #[arg(long)]
    json: bool,
    /// Worker threads (default: one per core).
    #[arg(long)]
    threads: Option<usize>,
}

/// The identification signal of Eq. (20), t in seconds, deg/s.
pub fn eq20_profile() -> ProfileParams {
    let c = |a: f64, period: f64| SineComponent {
        amplitude: a,
        frequency_hz: 1.0 / period,
        phase_deg: 90.0,
    };
    ProfileParams::Multisine {
        components: vec![c(PI / 2.0, 6.0), c(PI / 3.0, 3.0), c(PI / 6.0, 2.0)],
    }
}

/// One controller row of Tables II/III.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    /// Mean isolation, %.
    pub isolation_percent: f64,
    /// Each experiment's isolation, %.
    pub experiments: Vec<f64>,
    /// The paper's mean, %.
    pub paper_percent: f64,
}

impl Row {
    fn of(c: &CampaignResult, paper: f64) -> Row {
        Row {
            isolation_percent: c.isolation_percent,
            experiments: c.experiments.iter().map(|e| e.isolation_percent).collect(),
            paper_percent: paper,
        }
    }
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

/// Section III.D.
#[derive(Debug, Clone, Serialize)]
pub struct Tracking {
    /// Isolation of the PA-MRAC tracking system over one 6000 ms period, %,
    /// simulated as the paper did: the identified velocity-loop model is the
    /// plant.
    pub pa_isolation_percent: f64,
    /// Same, RLS-MRAC.
    pub rls_isolation_percent: f64,
    /// Largest |tracking error| in the first 60 ms, PA and RLS, deg/s.
    pub initial_error_deg_s: [f64; 2],
    /// First time after which |error| stays below 10 % of its first-60 ms peak, ms.
    pub convergence_ms: [f64; 2],
    /// The same tracking system on the simulated platform (LuGre truth,
    /// sensors, current loop, structural mode), PA and RLS, %: a prediction.
    pub platform_isolation_percent: [f64; 2],
}

/// Section III.D as the paper ran it: the tracking system of Fig. 3 with the
/// identified velocity-loop model (input delay `delay`) as the plant, the
/// scenario's controller (its NFFCS built from the same model, so that
/// `1 - gamma` of the model's friction is left uncompensated), the reference
/// `-w(k)` of the carrier profile, Eq. (1) on `w2 + w` over the scenario's
/// window. Returns the isolation, % and the signals `t`, `w`, `w2`, `u`, `v`, `s0`.
fn model_tracking(
    s: &Scenario,
    model: &ispkit_core::friction::VelocityLoopModel,
    delay: usize,
    base: &Path,
) -> anyhow::Result<(f64, ispkit_sim::Table)> {
    use ispkit_core::controller::Measurements;
    use ispkit_core::isolation::{IsolationMeter, IsolationParams};
    use ispkit_core::math::RAD_PER_DEG;
    let ts = s.timing.ts;
    let core = |k: &str, e| BadInput::new(ispkit_sim::SimError::core(k, e));
    let mut ctl = s
        .controller
        .try_build(ts, *model.friction())
        .map_err(|e| core("controller", e))?;
    let profile = s
        .carrier
        .yaw
        .try_build("carrier.yaw", base)
        .map_err(BadInput::new)?;
    let window = IsolationParams::from_seconds(s.metric.settle, s.metric.length, ts)
        .and_then(|p| p.try_build())
        .map_err(|e| core("metric", e))?;
    let mut meter = IsolationMeter::new(window);
    let n = (s.timing.duration / ts).round() as usize;
    let mut table = ispkit_sim::Table::with_columns(&["t", "w", "w2", "u", "v", "s0"]);
    table.reserve(n);
    let (mut wm, mut th) = (0.0, s.plant.initial_angle_deg);
    let mut late = ispkit_ident::velocity_loop::InputDelay::new(delay);
    for k in 0..n {
        let t = k as f64 * ts;
        let w = profile.rate(t) / RAD_PER_DEG;
        meter.update(wm + w, w);
        let m = Measurements {
            w1: wm,
            w2: wm,
            theta2: th,
            theta_e: 0.0,
            theta_big_e: 0.0,
            w2a: 0.0,
        };
        let out = ctl.update(&m, Some(w));
        table.push_row(&[t, w, wm, out.u, out.v, out.s0]);
        let next = model.step_with_stiction(wm, late.push(out.v), th);
        th += ts * wm;
        wm = next;
    }
    let phi = meter.report().map_or(f64::NAN, |r| r.percent());
    Ok((phi, table))
}

/// Section IV.F, with the paper's figures.
#[derive(Debug, Clone, Serialize)]
pub struct S0Report {
    /// PA-MRAC (in the experiment with the best isolation, as Fig. 9).
    pub pa: Option<S0Statistics>,
    /// RLS-MRAC (as Fig. 10).
    pub rls: Option<S0Statistics>,
}

/// Runs a campaign of `scenario` with `n` experiments.
pub(crate) fn campaign(
    scenario: &Scenario,
    base: &Path,
    n: u64,
    threads: Option<usize>,
    record: bool,
) -> anyhow::Result<CampaignResult> {
    let e = Experiment::new(scenario, base).map_err(BadInput::new)?;
    Ok(run_campaign(&e, n, Shard::WHOLE, threads, record, &|_| {})?)
}

pub(crate) fn with_mode(s: &Scenario, name: &str, mode: Mode) -> Scenario {
    let mut s = s.clone();
    s.name = format!("{}-{name}", s.name);
    s.controller.mode = mode;
    s
}

/// The tracking error `w2 + w` of a recorded run, and the time, ms.
fn tracking_error(sig: &ispkit_sim::Table) -> anyhow::Result<(Vec<f64>, Vec<f64>)> {
    let t = sig.column("t")?;
    let w = sig.column("w")?;
    let w2 = sig.column("w2")?;
    Ok((
        t.iter().map(|t| t * 1e3).collect(),
        w2.iter().zip(w).map(|(a, b)| a + b).collect(),
    ))
}

/// Fig. 4's two figures of merit: the peak error in the first 60 ms, and the
/// time after which the error stays below 10 % of that peak (within 60 ms).
fn convergence(t_ms: &[f64], e: &[f64]) -> (f64, f64) {
    let n = t_ms.iter().take_while(|t| **t < 60.0).count();
    let peak = e.iter().take(n).fold(0.0f64, |m, v| m.max(v.abs()));
    let last_big = e
        .iter()
        .take(n)
        .rposition(|v| v.abs() > 0.1 * peak)
        .map_or(0.0, |i| t_ms.get(i).copied().unwrap_or(0.0));
    (peak, last_big)
}

/// Everything `reproduce` measured (the `--json` output).
#[derive(Debug, Clone, Serialize)]
pub struct Reproduction {
    /// Step 1: the velocity-loop fit.
    pub velocity_loop: VelocityLoopReport,
    /// Step 3: Table I.
    pub table1: Table1,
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
    /// When neither MRAC improves on PI + NFFCS: the model's explanation.
    pub diagnosis: Option<Diagnosis>,
    /// Wall time, s.
    pub seconds: f64,
}

/// Why MRAC does not improve on PI + NFFCS in this model, measured: the same
/// MRAC campaigns with what the model suspects removed.
#[derive(Debug, Clone, Serialize)]
pub struct Diagnosis {
    /// What was changed for the what-if campaigns.
    pub change: String,
    /// PA-MRAC mean isolation with the change, %.
    pub pa_isolation_percent: f64,
    /// RLS-MRAC mean isolation with the change, %.
    pub rls_isolation_percent: f64,
    /// The explanation.
    pub finding: String,
}

/// RMS errors of the MRAC loop's rate (`w2_hat + w2a_hat` against the true
/// `w1 - w`) and of the gyro (`w1_gyro - w1`) over a recorded run, deg/s.
fn measurement_errors(r: &SimResult) -> anyhow::Result<(f64, f64)> {
    let t = r.signals.as_ref().context("signals were recorded")?.table();
    let col = |n: &str| t.column(n);
    let (w, w1, g, w2, w2a) = (
        col("w")?,
        col("w1")?,
        col("w1_gyro")?,
        col("w2_hat")?,
        col("w2a_hat")?,
    );
    let n = w.len().max(1) as f64;
    let rate: f64 = (0..w.len())
        .map(|k| (w2[k] + w2a[k] - (w1[k] - w[k])).powi(2))
        .sum();
    let gyro: f64 = (0..w.len()).map(|k| (g[k] - w1[k]).powi(2)).sum();
    Ok(((rate / n).sqrt(), (gyro / n).sqrt()))
}

/// The what-if of [`Diagnosis`]: noise-free 24-bit resolvers on every gimbal.
fn ideal_resolvers(s: &Scenario) -> Scenario {
    let mut s = s.clone();
    for r in [
        &mut s.sensors.iag_resolver,
        &mut s.sensors.oag_resolver,
        &mut s.sensors.ieg_resolver,
        &mut s.sensors.oeg_resolver,
    ] {
        r.bits = 24;
        r.noise_deg = 0.0;
    }
    s
}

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
    /// Seconds the fit took.
    pub seconds: f64,
}

/// Step 3's result, Table I.
#[derive(Debug, Clone, Serialize)]
pub struct Table1 {
    /// a+.
    pub a_pos: f64,
    /// b+.
    pub b_pos: f64,
    /// a-.
    pub a_neg: f64,
    /// b-.
    pub b_neg: f64,
    /// One-step RMSE, deg/s.
    pub rmse: f64,
    /// sqrt(b+ b-).
    pub b0: f64,
    /// s0(0) from a+, a-.
    pub s0: f64,
    /// The MRAC's period at which Eq. (19) was identified, ms: the shortest
    /// multiple of the velocity-loop period at which the process is a
    /// one-step delay as in the paper's Table I (the pole of the fit without
    /// split at most 0.05).
    pub mrac_period_ms: f64,
    /// The pole of the fit without split at that period.
    pub a_pooled: f64,
}

/// `100 (1 - new / old)`.
fn improvement(old: f64, new: f64) -> f64 {
    100.0 * (1.0 - new / old)
}

/// The paper's mean of a row.
fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

fn print_tables(r: &Reproduction) {
    let vl = &r.velocity_loop;
    println!("\nSection II.A  velocity-loop model (24 parameters)   paper      ispkit");
    println!(
        "  RMSE, deg/s                                 {:>10.4} {:>10.4}",
        paper::VELOCITY_LOOP_RMSE,
        vl.rmse_deg_s
    );
    println!(
        "  RMSE, % of input amplitude                  {:>10.2} {:>10.2}",
        paper::VELOCITY_LOOP_RMSE_PERCENT,
        vl.rmse_percent_of_input
    );
    let v: Vec<String> = vl
        .validation_rmse_deg_s
        .iter()
        .map(|x| format!("{x:.4}"))
        .collect();
    println!(
        "  verified on {} further records (RMSE, deg/s): {}; input delay {} period(s)",
        v.len(),
        v.join(" "),
        vl.delay
    );
    let t = &r.table1;
    println!("\nTable I  general controlled process, Eq. (19)     paper      ispkit");
    let names = ["a+", "b+", "a-", "b-", "RMSE deg/s", "b0", "s0(0)"];
    let ours = [t.a_pos, t.b_pos, t.a_neg, t.b_neg, t.rmse, t.b0, t.s0];
    for ((n, p), o) in names.iter().zip(paper::TABLE1).zip(ours) {
        println!("  {n:<12} {p:>20.4e} {o:>14.4e}");
    }
    println!(
        "  identified at the MRAC period {:.0} ms, where the process is a one-step delay as in Table I",
        t.mrac_period_ms
    );
    let tr = &r.tracking_simulation;
    println!("\nSection III.D  tracking simulation, compensation halved   paper   ispkit   diff");
    for (name, p, o) in [
        (
            "PA-MRAC isolation %",
            paper::TRACKING[0],
            tr.pa_isolation_percent,
        ),
        (
            "RLS-MRAC isolation %",
            paper::TRACKING[1],
            tr.rls_isolation_percent,
        ),
    ] {
        println!("  {name:<24} {p:>25.2} {o:>8.2} {:>+6.2}", o - p);
    }
    println!(
        "  (the identified model as the plant, as the paper; on the simulated platform: PA {:.2} %, RLS {:.2} %)",
        tr.platform_isolation_percent[0], tr.platform_isolation_percent[1]
    );
    println!(
        "  first 60 ms: peak error PA {:.3}, RLS {:.3} deg/s; settled after PA {:.0} ms, RLS {:.0} ms",
        tr.initial_error_deg_s[0],
        tr.initial_error_deg_s[1],
        tr.convergence_ms[0],
        tr.convergence_ms[1]
    );
    println!("\nTables II-III  isolation %, ten experiments each     paper   ispkit     diff");
    for (name, row) in [
        ("PI", &r.rows.pi),
        ("PI+NFFCS", &r.rows.pi_nffcs),
        ("PA-MRAC", &r.rows.pa_mrac),
        ("RLS-MRAC", &r.rows.rls_mrac),
    ] {
        println!(
            "  {name:<10} {:>38.2} {:>8.2} {:>+8.2}",
            row.paper_percent,
            row.isolation_percent,
            row.isolation_percent - row.paper_percent
        );
        let each: Vec<String> = row.experiments.iter().map(|v| format!("{v:.2}")).collect();
        println!("             experiments: {}", each.join(" "));
    }
    println!(
        "  improvement of PI+NFFCS over PI: paper 41.76 %, ispkit {:.2} %",
        r.nffcs_improvement_percent
    );
    println!(
        "  improvement over PI+NFFCS: PA paper 32.01 %, ispkit {:.2} %; RLS paper 27.76 %, ispkit {:.2} %",
        r.improvement_over_nffcs_percent[0], r.improvement_over_nffcs_percent[1]
    );
    println!("\nSection IV.F  s0 statistics        max        min      range   norm. std");
    for (name, p, o) in [
        ("PA paper", Some(paper::S0_PA), None),
        ("PA ispkit", None, r.s0_statistics.pa),
        ("RLS paper", Some(paper::S0_RLS), None),
        ("RLS ispkit", None, r.s0_statistics.rls),
    ] {
        let v = match (p, o) {
            (Some(p), _) => p,
            (None, Some(s)) => [s.max, s.min, s.range, s.normalized_std],
            _ => [f64::NAN; 4],
        };
        println!(
            "  {name:<12} {:>12.4} {:>10.4} {:>10.4} {:>11.3}",
            v[0], v[1], v[2], v[3]
        );
    }
    if let Some(d) = &r.diagnosis {
        println!(
            "\nWhy MRAC does not improve on PI+NFFCS here ({}):",
            d.change
        );
        println!("  {}", d.finding);
    }
    println!("\n{:.1} s", r.seconds);
}

/// The settings of one `reproduce` run.
pub struct Plan {
    /// Experiments per controller.
    pub experiments: u64,
    /// Duration of an experiment, s.
    pub duration: f64,
    /// Settling time before Eq. (1) is measured, s.
    pub settle: f64,
    /// Duration of an identification run, s.
    pub identification_duration: f64,
    /// Objective evaluations of the velocity-loop fit's global search.
    pub fit_evaluations: u64,
    /// Levenberg-Marquardt iterations of its polish, per candidate delay.
    pub fit_polish_iterations: u64,
}

impl Plan {
    /// The paper's plan on `platform`: its experiment count and timing, and
    /// identification runs of two periods of Eq. (20) (12 s).
    pub fn full(platform: &Scenario) -> Plan {
        Plan {
            experiments: u64::from(platform.experiments.count.max(1)),
            duration: platform.timing.duration,
            settle: platform.metric.settle,
            identification_duration: 12.0,
            fit_evaluations: 8000,
            fit_polish_iterations: 60,
        }
    }
}

/// The compensator's model file from a velocity-loop fit.
pub(crate) fn model_file(
    model: &ispkit_core::friction::VelocityLoopModel,
    rmse: f64,
) -> ispkit_sim::model::ModelFile {
    ispkit_sim::model::ModelFile {
        kind: ispkit_sim::model::ModelKind::VelocityLoop,
        friction: ispkit_ident::velocity_loop::friction_params(model),
        linear: Some(ispkit_sim::model::LinearPart {
            a: model.a(),
            b: model.b(),
            ke: model.ke(),
        }),
        rmse: Some(rmse),
    }
}

/// The scenario of an identification run: the platform on a still carrier,
/// the velocity loop following Eq. (20), the nominal environment, and the
/// outer azimuth gimbal held (its follow-up off), as an engineer identifies
/// one axis: with the OAG following, the IAG's bearing turns relative to a
/// moving mount (`w1 = w2 + dthA/dt`), and a record of the gyro rate no
/// longer shows the bearing's friction as a function of the rate it sees.
pub fn identification_scenario(platform: &Scenario, plan: &Plan, mode: Mode) -> Scenario {
    let mut s = with_mode(platform, "identification", mode);
    s.plant.follow_up_hz = 0.0;
    if mode == Mode::Pi {
        // The PI loop uses no compensator; the platform's may not exist yet.
        s.compensator = ispkit_sim::scenario::CompensatorParams::default();
    }
    s.carrier.yaw = ProfileParams::Zero;
    s.carrier.roll = ProfileParams::Zero;
    s.carrier.pitch = ProfileParams::Zero;
    s.reference = Some(eq20_profile());
    s.environment = Default::default();
    s.timing.duration = plan.identification_duration;
    s.metric.settle = 0.0;
    s
}

/// The four controllers' scenarios of step 5, and the tracking scenarios of step 4.
fn controller_scenarios(
    platform: &Scenario,
    plan: &Plan,
    b0: f64,
    s0: f64,
) -> [(&'static str, Scenario); 4] {
    let mut base = platform.clone();
    base.timing.duration = plan.duration;
    base.metric.settle = plan.settle;
    base.controller.mrac.b0 = b0;
    let pa = LawParams::Projection(ProjectionParams {
        lambda: 0.99,
        rho0: 1.0,
        s0_init: s0,
        safeguards: ispkit_core::adaptive_law::Safeguards::pure(),
    });
    let rls = LawParams::Rls(RlsParams {
        lambda: 0.95,
        p0: 1000.0,
        s0_init: s0,
        safeguards: ispkit_core::adaptive_law::Safeguards::pure(),
    });
    let mut pa_s = with_mode(&base, "pa-mrac", Mode::Mrac);
    pa_s.controller.law = pa;
    let mut rls_s = with_mode(&base, "rls-mrac", Mode::Mrac);
    rls_s.controller.law = rls;
    [
        ("pi", with_mode(&base, "pi", Mode::Pi)),
        ("pi_nffcs", with_mode(&base, "pi-nffcs", Mode::PiNffcs)),
        ("pa_mrac", pa_s),
        ("rls_mrac", rls_s),
    ]
}

/// Section III.D: the tracking system (Fig. 3) with the friction compensation
/// halved, an ideal reference `-w`, over one 6000 ms period after settling.
fn tracking_scenario(mrac: &Scenario) -> Scenario {
    let mut s = mrac.clone();
    s.name = format!("{}-tracking", s.name);
    s.topology = Topology::Tracking;
    s.sensors.ideal_observer = true;
    // Fig. 3 is the inner gimbal alone: no outer gimbal follows it.
    s.plant.follow_up_hz = 0.0;
    s.controller.nffcs.gamma *= 0.5;
    s.environment = Default::default();
    s.timing.duration = 12.0;
    s.metric.settle = 6.0;
    s.metric.length = Some(6.0);
    s
}

/// Step 1: the 24-parameter velocity-loop model from an identification run.
pub(crate) fn identify_velocity_loop(
    platform: &Scenario,
    base: &Path,
    plan: &Plan,
) -> anyhow::Result<(
    ispkit_ident::velocity_loop::VelocityLoopFit,
    VelocityLoopReport,
    SimResult,
)> {
    use ispkit_ident::velocity_loop::{
        self as vl, KnownLoop, SimulationSettings, VelocityLoopData,
    };
    let started = std::time::Instant::now();
    let id = identification_scenario(platform, plan, Mode::Pi);
    let run = Experiment::new(&id, base)
        .map_err(BadInput::new)?
        .run(0, true);
    let sig = run
        .signals
        .as_ref()
        .context("signals were recorded")?
        .table();
    let data = VelocityLoopData {
        v: sig.column("v")?.to_vec(),
        w: sig.column("w1_gyro")?.to_vec(),
        theta: sig.column("theta2")?.to_vec(),
        ke: platform.controller.nffcs.ke,
        ts: platform.timing.ts,
    };
    let pi = platform
        .controller
        .pi
        .try_build(platform.timing.ts)
        .map_err(|e| BadInput::new(ispkit_sim::SimError::core("controller.pi", e)))?;
    let notch = match &platform.controller.notch {
        Some(n) => Some(
            n.try_build(platform.timing.ts)
                .map_err(|e| BadInput::new(ispkit_sim::SimError::core("controller.notch", e)))?,
        ),
        None => None,
    };
    let known = KnownLoop {
        pi,
        notch,
        reference: sig.column("u")?.to_vec(),
        theta0: data.theta.first().copied().unwrap_or(0.0),
    };
    let settings = SimulationSettings {
        max_delay: 2,
        evaluations: plan.fit_evaluations,
        polish_iterations: plan.fit_polish_iterations,
        ..SimulationSettings::default()
    };
    crate::verbose!(
        "velocity-loop fit: closed-loop replay of {} periods, delays 0..={}, {} evaluations, {} LM iterations per delay",
        data.w.len(),
        settings.max_delay,
        settings.evaluations,
        settings.polish_iterations
    );
    let bar = crate::progress::bar(1000, "fit", false);
    let sim_fit = vl::fit_simulation_observed(&data, Some(&known), None, &settings, &mut |done| {
        bar.set_position((done * 1000.0) as u64)
    })?;
    bar.finish_and_clear();
    crate::verbose!(
        "velocity-loop fit: RMSE {:.4} deg/s, delay {}, {:.2} s",
        sim_fit.rmse,
        sim_fit.delay,
        started.elapsed().as_secs_f64()
    );
    let rmse = sim_fit.rmse;
    let fit = sim_fit.fit;
    // Verification on four further records (the paper's four other data
    // sets): the same signal through the same loop, each with its own noise
    // and the platform's drawn environment (friction level, Ke, drift).
    let model = fit.model.as_ref().context("the fit gives a model")?;
    let mut validation = Vec::new();
    let mut check = id.clone();
    check.environment = platform.environment.clone();
    let e = Experiment::new(&check, base).map_err(BadInput::new)?;
    for i in 1..=VALIDATION_RECORDS {
        let r = e.run(i, true);
        let t = r.signals.as_ref().context("signals were recorded")?.table();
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
    let report = VelocityLoopReport {
        rmse_deg_s: rmse,
        rmse_percent_of_input: 100.0 * rmse / amplitude,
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
        seconds: started.elapsed().as_secs_f64(),
    };
    Ok((fit, report, run))
}

/// Step 3: Table I from an identification run of PI + NFFCS + plant.
fn identify_general_process(
    platform: &Scenario,
    base: &Path,
    plan: &Plan,
) -> anyhow::Result<(ispkit_ident::first_order::FirstOrderFit, usize, SimResult)> {
    let id = identification_scenario(platform, plan, Mode::PiNffcs);
    let run = Experiment::new(&id, base)
        .map_err(BadInput::new)?
        .run(0, true);
    let sig = run
        .signals
        .as_ref()
        .context("signals were recorded")?
        .table();
    use ispkit_ident::first_order::{FirstOrderData, Split, fit_least_squares};
    // The IAG's rate relative to the carrier, as the MRAC loop sees it.
    let w2c: Vec<f64> = sig
        .column("w2_hat")?
        .iter()
        .zip(sig.column("w2a_hat")?)
        .map(|(a, b)| a + b)
        .collect();
    let u = sig.column("u")?.to_vec();
    // The MRAC's period: the shortest multiple of the velocity-loop period
    // at which the general process is, as in the paper's Table I (a ~ 1e-6,
    // b ~ 0.98), essentially a one-step delay. At the velocity loop's own
    // period the closed inner loop is far from that (a ~ 0.6-0.9 at 1 kHz),
    // and the model-matching law of Eq. (21), which inverts b0, would ask
    // for a deadbeat response that the inner loop's unmodelled dynamics
    // (gyro lag, current loop, structural mode) cannot give.
    let mut chosen = None;
    for m in 1..=MAX_MRAC_DIVIDER {
        let d = FirstOrderData::new(
            w2c.iter().step_by(m).copied().collect(),
            u.iter().step_by(m).copied().collect(),
            None,
        )?;
        let f = fit_least_squares(&d, Split::Direction)?;
        // Fitted without split: the two directions' poles cross zero at
        // different periods, and noise moves each of them by a few hundredths.
        let delay_like = f.pooled.a <= ONE_STEP_POLE;
        if delay_like || m == MAX_MRAC_DIVIDER {
            chosen = Some((m, f));
            break;
        }
    }
    let (divider, fit) = chosen.context("no MRAC period was tried")?;
    crate::verbose!(
        "Eq. (19): MRAC divider {divider} (pole without split {:.4}), b0 {:.4}, s0 {:.4}",
        fit.pooled.a,
        fit.b0,
        fit.s0
    );
    Ok((fit, divider, run))
}

/// Further identification records the velocity-loop model is verified on
/// (the paper: four).
const VALIDATION_RECORDS: u64 = 4;

/// Largest MRAC divider `reproduce` tries (100 ms at 1 kHz).
const MAX_MRAC_DIVIDER: usize = 100;

/// Pole `a` (of the fit without split) below which the identified process
/// counts as a one-step delay.
const ONE_STEP_POLE: f64 = 0.05;

/// Runs `ispkit reproduce`.
pub fn run(a: &ReproduceArgs) -> anyhow::Result<()> {
    let started = std::time::Instant::now();
    let mut platform = Scenario::read(&a.scenario).map_err(BadInput::new)?;
    crate::verbose!("read {}", a.scenario.display());
    let base = a.scenario.parent().unwrap_or(Path::new(".")).to_path_buf();
    let plan = if a.quick {
        Plan {
            experiments: 3,
            duration: 9.0,
            settle: 3.0,
            identification_duration: 12.0,
            fit_evaluations: 1500,
            fit_polish_iterations: 20,
        }
    } else {
        Plan::full(&platform)
    };
    let say = |m: &str| {
        if !crate::progress::quiet() && !a.json {
            eprintln!("{m}");
        }
    };
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    // 1-2. The velocity loop, and the compensator built from its fit.
    say("1/5 identifying the velocity loop (Section II.A) and building its NFFCS ...");
    let (vl_fit, vl_report, id_run) = identify_velocity_loop(&platform, &base, &plan)?;
    let model = vl_fit.model.as_ref().context("the fit gives a model")?;
    let friction = ispkit_ident::velocity_loop::friction_params(model);
    model_file(model, vl_report.rmse_deg_s).write(&a.out.join("identified-model.toml"))?;
    platform.compensator = ispkit_sim::scenario::CompensatorParams::Curve(friction);
    // 3. The general controlled process.
    say("2/5 identifying the general controlled process, Eq. (19) ...");
    let (fo, divider, fo_run) = identify_general_process(&platform, &base, &plan)?;
    platform.controller.mrac_divider = divider as u32;
    use ispkit_ident::first_order::Class;
    let class = |c: Class| fo.class(c).map_or((f64::NAN, f64::NAN), |f| (f.a, f.b));
    let ((a_pos, b_pos), (a_neg, b_neg)) = (class(Class::Pos), class(Class::Neg));
    let table1 = Table1 {
        a_pos,
        b_pos,
        a_neg,
        b_neg,
        rmse: fo.rmse,
        b0: fo.b0,
        s0: fo.s0,
        mrac_period_ms: divider as f64 * platform.timing.ts * 1e3,
        a_pooled: fo.pooled.a,
    };
    // 4. Section III.D.
    say("3/5 tracking simulation (Section III.D) ...");
    let rows_s = controller_scenarios(&platform, &plan, fo.b0, fo.s0);
    let track_pa = tracking_scenario(&rows_s[2].1);
    let track_rls = tracking_scenario(&rows_s[3].1);
    let tr_pa = Experiment::new(&track_pa, &base)
        .map_err(BadInput::new)?
        .run(0, true);
    let tr_rls = Experiment::new(&track_rls, &base)
        .map_err(BadInput::new)?
        .run(0, true);
    let (m_pa, sig_pa) = model_tracking(&track_pa, model, vl_report.delay, &base)?;
    let (m_rls, sig_rls) = model_tracking(&track_rls, model, vl_report.delay, &base)?;
    let (t_pa, e_pa) = tracking_error(&sig_pa)?;
    let (t_rls, e_rls) = tracking_error(&sig_rls)?;
    let (peak_pa, conv_pa) = convergence(&t_pa, &e_pa);
    let (peak_rls, conv_rls) = convergence(&t_rls, &e_rls);
    let tracking = Tracking {
        pa_isolation_percent: m_pa,
        rls_isolation_percent: m_rls,
        initial_error_deg_s: [peak_pa, peak_rls],
        convergence_ms: [conv_pa, conv_rls],
        platform_isolation_percent: [tr_pa.isolation_percent, tr_rls.isolation_percent],
    };
    // 5. The experiments.
    say("4/5 ten experiments per controller (Sections II.B, IV) ...");
    let mut results = Vec::new();
    for (name, s) in &rows_s {
        let t = std::time::Instant::now();
        results.push(campaign(s, &base, plan.experiments, a.threads, false)?);
        crate::verbose!(
            "{name}: {} experiments of {} s, {:.2} s",
            plan.experiments,
            plan.duration,
            t.elapsed().as_secs_f64()
        );
    }
    let [pi, nffcs, pa, rls] = [0, 1, 2, 3].map(|i| &results[i]);
    let rows = Rows {
        pi: Row::of(pi, paper::PI),
        pi_nffcs: Row::of(nffcs, paper::PI_NFFCS),
        pa_mrac: Row::of(pa, mean(&paper::PA)),
        rls_mrac: Row::of(rls, mean(&paper::RLS)),
    };
    // 6. s0 in the best experiment of each law, as the paper's Figs. 9-10.
    say("5/5 s0 statistics (Section IV.F) ...");
    let best = |c: &CampaignResult| {
        c.experiments
            .iter()
            .min_by(|x, y| x.isolation_percent.total_cmp(&y.isolation_percent))
            .map(|e| e.index)
            .unwrap_or(0)
    };
    let fig9 = Experiment::new(&rows_s[2].1, &base)
        .map_err(BadInput::new)?
        .run(best(pa), true);
    let fig10 = Experiment::new(&rows_s[3].1, &base)
        .map_err(BadInput::new)?
        .run(best(rls), true);
    let diagnosis = if pa.isolation_percent > nffcs.isolation_percent
        && rls.isolation_percent > nffcs.isolation_percent
    {
        say("   MRAC does not improve on PI+NFFCS: the same campaigns with ideal resolvers ...");
        let pa_w = campaign(
            &ideal_resolvers(&rows_s[2].1),
            &base,
            plan.experiments,
            a.threads,
            false,
        )?;
        let rls_w = campaign(
            &ideal_resolvers(&rows_s[3].1),
            &base,
            plan.experiments,
            a.threads,
            false,
        )?;
        let (rate_err, gyro_err) = measurement_errors(&fig9)?;
        let helps = pa_w.isolation_percent < nffcs.isolation_percent
            || rls_w.isolation_percent < nffcs.isolation_percent;
        Some(Diagnosis {
            change: "noise-free 24-bit resolvers on every gimbal (what-if, not a prediction)"
                .into(),
            pa_isolation_percent: pa_w.isolation_percent,
            rls_isolation_percent: rls_w.isolation_percent,
            finding: if helps {
                format!(
                    "The MRAC loop is closed on the IAG's rate relative to the carrier, which comes from the resolvers' converter tracking loops: its error is {rate_err:.4} deg/s rms against the gyro's {gyro_err:.4} deg/s that the PI + NFFCS loop uses ({:.0} times more); that noise, and the observer's, enter the line of sight at the velocity loop's bandwidth and set the peaks of Eq. (1). With noise-free resolvers the same MRAC gives PA {:.2} % and RLS {:.2} % against PI + NFFCS {:.2} %: in this model the adaptation helps, and the rate measurement is what limits it.",
                    rate_err / gyro_err,
                    pa_w.isolation_percent,
                    rls_w.isolation_percent,
                    nffcs.isolation_percent
                )
            } else {
                format!(
                    "Even with noise-free resolvers the MRAC gives PA {:.2} % and RLS {:.2} % against PI + NFFCS {:.2} %: the limit is not the rate measurement; the MRAC's period (its held command) and the inner loop's dynamics beyond Eq. (19)'s first order remain.",
                    pa_w.isolation_percent, rls_w.isolation_percent, nffcs.isolation_percent
                )
            },
        })
    } else {
        None
    };
    let reproduction = Reproduction {
        diagnosis,
        velocity_loop: vl_report,
        table1,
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
        },
        seconds: started.elapsed().as_secs_f64(),
    };
    crate::reproduce_report::write(
        &a.out,
        &reproduction,
        &crate::reproduce_report::Runs {
            identification: &id_run,
            general_process: &fo_run,
            tracking: [&sig_pa, &sig_rls],
            fig9: &fig9,
            fig10: &fig10,
            campaigns: [pi, nffcs, pa, rls],
            first_order: &fo,
        },
    )?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&reproduction)?);
    } else {
        print_tables(&reproduction);
        println!("report: {}", a.out.join("index.html").display());
    }
    Ok(())
}
