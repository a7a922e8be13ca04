//! The whole procedure on one platform, and everything it measured.

use std::path::Path;

use ispkit_ident::first_order::FirstOrderFit;
use ispkit_sim::Table;
use ispkit_sim::campaign::CampaignResult;
use ispkit_sim::experiment::{Experiment, S0Statistics, SimResult};
use ispkit_sim::scenario::{CompensatorParams, Scenario};
use ispkit_sim::sensors::{
    GyroConfig, GyroParams, RateEstimatorConfig, RateEstimatorParams, ResolverConfig,
    ResolverParams, TrackingOutput,
};
use serde::Serialize;

use crate::general_process::{Table1, identify_general_process};
use crate::plan::{campaign, controller_scenarios, mrac_laws, tracking_scenario};
use crate::tracking::{
    Tracking, convergence, model_tracking, rms_percent as tracking_rms, tracking_error,
};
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

/// One named figure of a sensor: a number in the unit its name ends with
/// (`_hz`, `_deg`, `_urad`, `_deg_s`, ...; none for counts and ratios), or
/// a word (a model, an estimator kind).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Figure {
    /// A number.
    Number(f64),
    /// A word.
    Text(String),
}

/// A sensor's figures in the order they are given; serialised as a map
/// from name to value (`{"bandwidth_hz": 150.0, ...}`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Figures(pub Vec<(String, Figure)>);

impl Figures {
    fn number(&mut self, name: &str, value: f64) -> &mut Self {
        self.0.push((name.to_owned(), Figure::Number(value)));
        self
    }

    fn text(&mut self, name: &str, value: &str) -> &mut Self {
        self.0
            .push((name.to_owned(), Figure::Text(value.to_owned())));
        self
    }

    /// The figure called `name`.
    pub fn get(&self, name: &str) -> Option<&Figure> {
        self.0.iter().find(|(n, _)| n == name).map(|(_, f)| f)
    }

    /// The number called `name`, if it is one.
    pub fn number_of(&self, name: &str) -> Option<f64> {
        match self.get(name) {
            Some(Figure::Number(v)) => Some(*v),
            _ => None,
        }
    }

    /// The word called `name`, if it is one.
    pub fn text_of(&self, name: &str) -> Option<&str> {
        match self.get(name) {
            Some(Figure::Text(t)) => Some(t),
            _ => None,
        }
    }
}

impl Serialize for Figures {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut map = serializer.serialize_map(Some(self.0.len()))?;
        for (name, value) in &self.0 {
            map.serialize_entry(name, value)?;
        }
        map.end()
    }
}

/// What `part_class` and `source` read when the scenario does not state them.
pub const NOT_STATED: &str = "not stated in the scenario";

/// A sensor of the platform as the run used it: the signal it gives, the
/// part it is, its figures (the scenario's and the ones derived from them)
/// and where they come from.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SensorEntry {
    /// The signal it gives, with the paper's name (`w1`, `theta2`, ...).
    pub signal: String,
    /// The scenario table it is set in, e.g. `sensors.iag_resolver`.
    pub scenario_key: String,
    /// The part class (the scenario's `part_class`, or [`NOT_STATED`]). A
    /// relative rate is the one of the angle sensor it is estimated from.
    pub part_class: String,
    /// Named figures with their units.
    pub figures: Figures,
    /// Where the figures come from (the scenario's `source`, or
    /// [`NOT_STATED`]).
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

fn stated(text: &Option<String>) -> String {
    text.clone().unwrap_or_else(|| NOT_STATED.to_owned())
}

/// Micro-radians in `deg` degrees.
fn urad(deg: f64) -> f64 {
    deg * ispkit_core::math::RAD_PER_DEG * 1e6
}

/// The gyro's figures.
fn gyro_figures(p: &GyroParams, c: &GyroConfig) -> Figures {
    let mut f = Figures::default();
    if c.is_ideal() {
        f.text("model", "ideal: the true inertial rate");
        return f;
    }
    f.text(
        "model",
        "first-order response, white noise, bias, quantized; read at the period start",
    );
    if let Some(bw) = p.bandwidth_hz {
        // The first-order lag's delay at low frequency, 1 / (2 pi f).
        f.number("bandwidth_hz", bw)
            .number("delay_ms", 1e3 / (2.0 * std::f64::consts::PI * bw));
    }
    f.number("noise_density_deg_s_rthz", p.noise_density)
        // An angle random walk in deg/sqrt(h) is 60 N (sqrt(3600 s) = 60).
        .number("angle_random_walk_deg_rth", 60.0 * p.noise_density)
        .number("noise_rms_deg_s", c.noise_std())
        .number("bias_deg_s", p.bias)
        .number("bias_walk_deg_s_rts", p.bias_walk)
        .number("quantization_deg_s", p.quantization);
    f
}

/// A gimbal angle sensor's figures; `words` says whether its converter
/// runs inside the integration (IAG, OAG) or only its settled angle word is
/// modelled (IEG, OEG).
fn angle_figures(p: &ResolverParams, c: &ResolverConfig, words: bool) -> Figures {
    let mut f = Figures::default();
    match (&p.converter, c.converter()) {
        (Some(cp), Some(cc)) => {
            f.text(
                "model",
                if words {
                    "tracking resolver-to-digital converter inside the plant integration: \
                     angle and velocity words read at the period start"
                } else {
                    "tracking resolver-to-digital converter: its angle word settled on the \
                     angle at the period start"
                },
            );
            let (_, ka) = cc.gains();
            f.number("speed_ratio", cc.speed_ratio())
                .number("bits", f64::from(cp.bits))
                .number("resolution_el_deg", cc.lsb());
            if let Some(lsb) = c.lsb() {
                f.number("resolution_deg", lsb)
                    .number("resolution_urad", urad(lsb));
            }
            f.number("bandwidth_hz", cp.bandwidth_hz)
                .number("damping", cc.damping())
                .number("natural_frequency_rad_s", cc.natural_frequency())
                .number("acceleration_constant_s2", ka)
                .number("update_hz", cc.update_hz())
                .number("noise_lsb", cc.noise_lsb());
            if p.noise_deg > 0.0 {
                f.number("resolver_noise_deg", p.noise_deg);
            }
            f.number("settled_noise_deg", c.noise_std())
                .number("settled_noise_urad", urad(c.noise_std()));
        }
        _ => {
            if c.lsb().is_none() && c.noise_std() == 0.0 && c.offset() == 0.0 {
                f.text("model", "ideal: the true angle");
                return f;
            }
            f.text(
                "model",
                "static reading: angle + white noise + offset, quantized, read at the period start",
            );
            if let Some(lsb) = c.lsb() {
                f.number("bits", f64::from(p.bits))
                    .number("resolution_deg", lsb)
                    .number("resolution_urad", urad(lsb));
            }
            if c.noise_std() > 0.0 {
                f.number("noise_deg", c.noise_std())
                    .number("noise_urad", urad(c.noise_std()));
            }
        }
    }
    if c.offset() != 0.0 {
        f.number("offset_deg", c.offset());
    }
    f
}

/// A relative rate's figures: its estimator, and what it gives on the angle
/// sensor `angle` at the control period `ts` (s).
fn rate_figures(
    p: &RateEstimatorParams,
    c: &RateEstimatorConfig,
    angle: &ResolverParams,
    angle_config: &ResolverConfig,
    ts: f64,
) -> Figures {
    let mut f = Figures::default();
    match p {
        RateEstimatorParams::Ideal => {
            f.text("estimator", "ideal")
                .text("model", "the true relative rate (not measurable)");
        }
        RateEstimatorParams::TrackingLoop {
            bandwidth_hz,
            damping,
            output,
        } => {
            let wn = c.natural_frequency().unwrap_or(f64::NAN);
            f.text("estimator", "tracking_loop")
                .text(
                    "model",
                    "type-II tracking loop at the control period on the angle reading",
                )
                .number("bandwidth_hz", *bandwidth_hz)
                .number("damping", *damping)
                .text(
                    "output",
                    match output {
                        TrackingOutput::Integrator => "integrator",
                        TrackingOutput::LoopFilter => "loop_filter",
                    },
                )
                .number("natural_frequency_rad_s", wn);
            if *output == TrackingOutput::Integrator {
                // The integrator's lag 2 zeta / wn, and its quantization
                // floor LSB / sqrt 12 sqrt(wn^3 Ts / (4 zeta))
                // (RateEstimatorParams::TrackingLoop).
                f.number("delay_ms", 1e3 * 2.0 * damping / wn);
                if let Some(lsb) = angle_config.lsb() {
                    let floor = lsb / 12f64.sqrt() * (wn.powi(3) * ts / (4.0 * damping)).sqrt();
                    f.number("quantization_noise_deg_s", floor);
                }
            }
        }
        RateEstimatorParams::FilteredDifference { cutoff_hz } => {
            f.text("estimator", "filtered_difference")
                .text(
                    "model",
                    "backward difference of the angle reading over one period, low-passed",
                )
                .number("cutoff_hz", *cutoff_hz);
            if let Some(lsb) = angle_config.lsb() {
                // One count over one period.
                f.number("count_rate_deg_s", lsb / ts);
            }
        }
        RateEstimatorParams::Converter => {
            f.text("estimator", "converter").text(
                "model",
                "the converter's velocity word (its loop integrator), read at the period start",
            );
            if let (Some(cp), Some(cc)) = (&angle.converter, angle_config.converter()) {
                let n = cc.speed_ratio();
                f.number("bandwidth_hz", cp.bandwidth_hz)
                    .number(
                        "delay_ms",
                        1e3 * 2.0 * cc.damping() / cc.natural_frequency(),
                    )
                    .number("velocity_lsb_el_deg_s", cp.velocity_lsb)
                    .number("velocity_lsb_deg_s", cp.velocity_lsb / n)
                    .number("max_rate_deg_s", cp.max_rate / n);
            }
        }
    }
    f
}

/// The sensors of `s`, one entry per signal (the gyro's inertial rate, each
/// gimbal's angle, the IAG and OAG relative rates), with the figures it runs
/// them at: the scenario's and the ones they imply (resolutions in deg and
/// µrad, noise at the control rate, velocity LSB, delays), each from the
/// validated settings. Fails as the experiment would on invalid settings.
pub fn sensor_chain(s: &Scenario) -> Result<Vec<SensorEntry>, PaperError> {
    let ts = s.timing.ts;
    let substeps = s.timing.substeps;
    let sn = &s.sensors;
    let gyro = sn.gyro.try_build("sensors.gyro", ts, substeps)?;
    let h = gyro.h();
    let mut chain = vec![SensorEntry {
        signal: "w1: IAG inertial rate (rate gyro)".into(),
        scenario_key: "sensors.gyro".into(),
        part_class: stated(&sn.gyro.part_class),
        figures: gyro_figures(&sn.gyro, &gyro),
        source: stated(&sn.gyro.source),
    }];
    let gimbals: [(&str, &str, &ResolverParams, bool); 4] = [
        ("iag_resolver", "theta2: IAG angle", &sn.iag_resolver, true),
        ("oag_resolver", "theta_A: OAG angle", &sn.oag_resolver, true),
        (
            "ieg_resolver",
            "theta_e: IEG angle",
            &sn.ieg_resolver,
            false,
        ),
        (
            "oeg_resolver",
            "theta_E: OEG angle",
            &sn.oeg_resolver,
            false,
        ),
    ];
    let rates = [
        ("iag_rate", "w2_hat: IAG relative rate", &sn.iag_rate),
        ("oag_rate", "w2A_hat: OAG relative rate", &sn.oag_rate),
    ];
    for (i, (name, signal, p, words)) in gimbals.into_iter().enumerate() {
        let key = format!("sensors.{name}");
        let c = p.try_build_at(&key, h)?;
        chain.push(SensorEntry {
            signal: signal.into(),
            scenario_key: key,
            part_class: stated(&p.part_class),
            figures: angle_figures(p, &c, words),
            source: stated(&p.source),
        });
        if let Some((rate_name, rate_signal, rp)) = rates.get(i) {
            let rate_key = format!("sensors.{rate_name}");
            let rc = rp.try_build(&rate_key, ts)?;
            chain.push(SensorEntry {
                signal: (*rate_signal).into(),
                scenario_key: rate_key,
                part_class: stated(&p.part_class),
                figures: rate_figures(rp, &rc, p, &c, ts),
                source: stated(&p.source),
            });
        }
    }
    Ok(chain)
}

/// The what-ifs `reproduce` runs, each on all four rows: exact resolvers,
/// the study's other two sensor chains (a 1X resolver and a 26-bit optical
/// encoder in place of the platform's 64X resolvers, not recalibrated: the
/// sensor study recalibrates), and an MRAC ten times slower than the loop.
pub fn default_changes() -> Result<Vec<Change>, PaperError> {
    let platform = crate::platform::default_platform()?;
    let mut changes = vec![Change::IdealResolvers];
    for ((file, _), chain) in crate::chain::CHAIN_FILES
        .iter()
        .zip(crate::chain::chains()?)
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
    let row_scenarios =
        controller_scenarios(&platform, plan, table1.estimates.b0, table1.estimates.s0);
    let track = [
        tracking_scenario(&row_scenarios[2]),
        tracking_scenario(&row_scenarios[3]),
    ];
    let mut platform_tr = [f64::NAN; 2];
    let mut model_tr = Vec::new();
    for (i, t) in track.iter().enumerate() {
        platform_tr[i] = Experiment::new(t, base)?.run(0, false).isolation_percent;
        model_tr.push(model_tracking(t, model, vl_report.delay, base)?);
    }
    let mut peaks = [0.0; 2];
    let mut conv = [0.0; 2];
    let mut rms = [f64::NAN; 2];
    for (i, (_, sig)) in model_tr.iter().enumerate() {
        let (t, e) = tracking_error(sig)?;
        (peaks[i], conv[i]) = convergence(&t, &e);
        let m = &track[i].metric;
        let to = m.length.map_or(track[i].timing.duration, |l| m.settle + l);
        rms[i] = tracking_rms(sig, m.settle, to)?;
    }
    let tracking = Tracking {
        pa_isolation_percent: model_tr[0].0,
        rls_isolation_percent: model_tr[1].0,
        initial_error_deg_s: peaks,
        convergence_ms: conv,
        rms_percent: rms,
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
    for s in &row_scenarios {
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
        b0: table1.estimates.b0,
        s0: table1.estimates.s0,
        pa_percent: pa.isolation_percent,
        rls_percent: rls.isolation_percent,
        startup_peak_deg_s: row_peaks[2].max(row_peaks[3]),
    }];
    {
        let f = &table1.one_step;
        let mut other = row_scenarios.clone();
        let laws = mrac_laws(f.estimates.s0);
        let mut iso = [f64::NAN; 2];
        let mut peak = 0.0f64;
        for (i, law) in laws.into_iter().enumerate() {
            let s = &mut other[2 + i];
            s.controller.mrac.b0 = f.estimates.b0;
            s.controller.law = law;
            let (c, p) = row_campaign(s, base, plan)?;
            iso[i] = c.isolation_percent;
            peak = peak.max(p);
        }
        mrac_by_fit.push(MracByFit {
            fit: f.objective.clone(),
            b0: f.estimates.b0,
            s0: f.estimates.s0,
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
    let fig9 = Experiment::new(&row_scenarios[2], base)?.run(best(&pa), true);
    let fig10 = Experiment::new(&row_scenarios[3], base)?.run(best(&rls), true);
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
        sensor_chain: sensor_chain(&platform)?,
        what_if: what_ifs,
        seconds: started.elapsed().as_secs_f64(),
    };
    let [tracking_pa, tracking_rls]: [Table; 2] = model_tr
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
            tracking: [tracking_pa, tracking_rls],
            fig9,
            fig10,
            campaigns: [pi, nffcs, pa, rls],
            model: model_file,
        },
    ))
}

#[cfg(test)]
mod tests;
