//! `ispkit identify`: the paper's fits on a user's CSV log.

use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::{Args, ValueEnum};
use ispkit_ident::identify::{
    BoundsError, FitOutcome, IdentifyReport, IdimReport, IdimValidation, Optimizer, Validation,
};
use ispkit_ident::rigid_body::{self, Friction, ModelForm, Objective, OutputKind, RigidBodyData};
use ispkit_sim::Table;

use crate::exit::BadInput;
use crate::plot::{Chart, Series};

mod velocity_loop;

/// Which model to fit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ModelArg {
    /// Eq. (19) split by direction of motion (Table I): u -> w2.
    FirstOrderPm,
    /// A rigid body with friction, from a torque (or voltage x gain) and a rate or angle.
    RigidBody,
    /// The 24-parameter velocity-loop model (Section II.A): first-order
    /// part and the improved Stribeck friction, from the voltage, the rate
    /// and the gimbal angle.
    VelocityLoop,
}

/// The friction law of a rigid-body fit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum FrictionArg {
    /// Coulomb + viscous.
    Coulomb,
    /// Stribeck curve + viscous (IDENT-1's model).
    Stribeck,
}

/// The method of a rigid-body fit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum MethodArg {
    /// Simulation error (the --objective), started as --start says.
    SimulationError,
    /// The inverse-model least squares (IDIM-LS): closed form, Coulomb laws.
    IdimLs,
}

/// Where a simulation-error fit starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum StartArg {
    /// idim-ls for a Coulomb law, the equation error for a Stribeck law.
    Auto,
    /// The equation error (integral form).
    EquationError,
    /// The inverse-model least squares.
    IdimLs,
}

/// The objective of a rigid-body fit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ObjectiveArg {
    /// One-step prediction error.
    OneStep,
    /// Segmented simulation error, reset to the measurement every --segment samples.
    Segmented,
    /// Closed-loop replay of --reference through the controller of
    /// --controller (velocity-loop).
    ClosedLoop,
}

/// The global optimizer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum OptimizerArg {
    /// Local search only (Levenberg-Marquardt) from the equation-error
    /// start, no global search.
    Local,
    /// Differential evolution, then the local search.
    De,
    /// The paper's genetic algorithm, then the local search.
    Ga,
}

/// How the 95 % intervals of a simulation-error fit are computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum IntervalsArg {
    /// sigma^2 (J^T J)^-1: independent residuals (not so for segments).
    Jacobian,
    /// Clustered by segment with the Gauss-Newton bread J^T J.
    SegmentSandwich,
    /// Clustered by segment with the objective's secant Hessian.
    HessianSandwich,
    /// The Hessian sandwich, shifted and widened by the reset-noise bias.
    BiasAware,
}

impl From<IntervalsArg> for ispkit_ident::uncertainty::CiMethod {
    fn from(a: IntervalsArg) -> Self {
        use ispkit_ident::uncertainty::CiMethod;
        match a {
            IntervalsArg::Jacobian => CiMethod::Jacobian,
            IntervalsArg::SegmentSandwich => CiMethod::SegmentSandwich,
            IntervalsArg::HessianSandwich => CiMethod::HessianSandwich,
            IntervalsArg::BiasAware => CiMethod::BiasAware,
        }
    }
}

/// Arguments of `ispkit identify`.
#[derive(Debug, Args)]
pub struct IdentifyArgs {
    /// The model.
    #[arg(long, value_enum)]
    model: ModelArg,
    /// Input column (the command u for first-order-pm; the torque, or the voltage with --input-gain, for rigid-body).
    #[arg(long)]
    input: String,
    /// Gain applied to the input column (e.g. 0.6 N m/V).
    #[arg(long, default_value_t = 1.0)]
    input_gain: f64,
    /// Output column (w2 for first-order-pm; the rate or angle for rigid-body).
    #[arg(long)]
    output: String,
    /// Whether the output is a rate or an angle (rigid-body).
    #[arg(long, value_enum, default_value = "velocity")]
    output_kind: OutputKindArg,
    /// Sample period, s (default: the spacing of the log's `t` column, which
    /// must agree with it when both are given; for first-order-pm without a
    /// `t` column, 0.001, which only labels the plots' time axis).
    #[arg(long)]
    ts: Option<f64>,
    /// Friction law (rigid-body).
    #[arg(long, value_enum, default_value = "stribeck")]
    friction: FrictionArg,
    /// Direction-dependent Coulomb and viscous levels (rigid-body).
    #[arg(long)]
    asymmetric: bool,
    /// Identify a constant torque offset too (rigid-body, symmetric laws;
    /// `offset` in the report, torque units).
    #[arg(long)]
    offset: bool,
    /// Method (rigid-body).
    #[arg(long, value_enum, default_value = "simulation-error")]
    method: MethodArg,
    /// Cut-off of the idim-ls derivative filter, Hz (default: 40 x the
    /// record's RMS frequency, at most a tenth of the sample rate).
    #[arg(long)]
    cutoff: Option<f64>,
    /// Decimation factor of idim-ls (default: ceil(fs / (2 cutoff))).
    #[arg(long)]
    decimate: Option<usize>,
    /// Start of a simulation-error fit (rigid-body; default: auto).
    #[arg(long, value_enum)]
    start: Option<StartArg>,
    /// A second record (same columns, CSV or .mat) on which the fitted model
    /// is validated (rigid-body): the objective's RMSE and, for a Coulomb
    /// law, the inverse model's relative torque error.
    #[arg(long)]
    validate: Option<PathBuf>,
    /// Objective of the fit: one-step or segmented (rigid-body),
    /// closed-loop (velocity-loop, with --reference and --controller).
    #[arg(long, value_enum, default_value = "segmented")]
    objective: ObjectiveArg,
    /// Samples per segment of the segmented objective.
    #[arg(long, default_value_t = 50)]
    segment: usize,
    /// Global optimizer (rigid-body).
    #[arg(long, value_enum, default_value = "local")]
    optimizer: OptimizerArg,
    /// Seed of the global optimizer.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// How the 95 % intervals are computed (rigid-body; the coverage of each
    /// on IDENT-1's replicates is in crates/ispkit-ident/README.md).
    #[arg(long, value_enum, default_value = "bias-aware")]
    intervals: IntervalsArg,
    /// Bounds `name=LO:HI,...` in the units of the columns (default: from the data).
    #[arg(long)]
    bounds: Option<String>,
    /// Gimbal angle column, deg (velocity-loop).
    #[arg(long)]
    theta: Option<String>,
    /// The known amplifier and motor gain Ke, N m/V (velocity-loop).
    #[arg(long)]
    ke: Option<f64>,
    /// Reference column of the velocity loop, deg/s (closed-loop objective).
    #[arg(long)]
    reference: Option<String>,
    /// Scenario whose [controller.pi] and [controller.notch] the record was
    /// taken with (closed-loop objective).
    #[arg(long)]
    controller: Option<PathBuf>,
    /// Input delay of the velocity-loop model, periods (default: chosen in 0..=3).
    #[arg(long)]
    delay: Option<usize>,
    /// Objective evaluations of the global search (velocity-loop).
    #[arg(long, default_value_t = 8000)]
    evaluations: u64,
    /// The log: CSV with a header, or a MATLAB .mat file (version 5/7; its
    /// vectors are the columns).
    data: PathBuf,
    /// Print the report as JSON.
    #[arg(long)]
    json: bool,
    /// Write the model (TOML), the report (JSON) and SVG plots here.
    #[arg(long)]
    out: Option<PathBuf>,
}

/// Rate or angle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum OutputKindArg {
    /// A rate (deg/s).
    Velocity,
    /// An angle (deg), differentiated after a zero-phase low-pass.
    Position,
}

/// `name=LO:HI,...` as (name, lower, upper); the names are checked
/// against the model by [`ispkit_ident::identify::rigid_body_bounds`].
fn parse_bounds(spec: &str) -> Result<Vec<(String, f64, f64)>, BadInput> {
    let mut out = Vec::new();
    for part in spec.split(',').filter(|p| !p.trim().is_empty()) {
        let bad = || BadInput::new(format!("--bounds: {part:?} is not name=LO:HI"));
        let (name, range) = part.split_once('=').ok_or_else(bad)?;
        let (lo, hi) = range.split_once(':').ok_or_else(bad)?;
        let (lo, hi): (f64, f64) = (
            lo.trim().parse().map_err(|_| bad())?,
            hi.trim().parse().map_err(|_| bad())?,
        );
        out.push((name.trim().to_owned(), lo, hi));
    }
    Ok(out)
}

/// The sample period: `--ts`, or the spacing of the log's `t` column (which
/// must be increasing and even); both given, they must agree within 1 %.
fn sample_time(args: &IdentifyArgs, table: &Table) -> anyhow::Result<f64> {
    let bad = |m: String| BadInput::new(format!("{}: {m}", args.data.display()));
    let from_column = match table.column("t") {
        Ok(t) => Some(ispkit_ident::error::sample_time_of("t", t).map_err(|e| bad(e.to_string()))?),
        Err(_) => None,
    };
    match (args.ts, from_column) {
        (Some(ts), _) if !(ts.is_finite() && ts > 0.0) => Err(BadInput::new(format!(
            "--ts {ts}: the sample period must be a positive number of seconds"
        ))
        .into()),
        (Some(ts), Some(tc)) if (ts - tc).abs() > 0.01 * tc => Err(bad(format!(
            "--ts {ts} s disagrees with the spacing of the `t` column, {tc} s: drop --ts or fix it"
        ))
        .into()),
        (Some(ts), _) => Ok(ts),
        (None, Some(tc)) => Ok(tc),
        // Eq. (19) is a model per period: the period only labels the plots.
        (None, None) if args.model == ModelArg::FirstOrderPm => Ok(1e-3),
        (None, None) => Err(bad(
            "the log has no `t` column: give the sample period with --ts SECONDS".to_owned(),
        )
        .into()),
    }
}

/// Runs `ispkit identify`.
pub fn run(args: &IdentifyArgs) -> anyhow::Result<()> {
    if args.model != ModelArg::RigidBody
        && (args.offset || args.validate.is_some() || args.method == MethodArg::IdimLs)
    {
        return Err(BadInput::new(
            "--offset, --method idim-ls and --validate are for --model rigid-body",
        )
        .into());
    }
    check_idim_options(args)?;
    // Its files are checked, and its folder made, after the options and
    // before the record is read or fitted.
    let out = match &args.out {
        Some(dir) => Some(crate::out_path::OutDir::open(
            dir,
            "identify",
            None,
            &["report.json".to_owned()],
        )?),
        None => None,
    };
    let started = Instant::now();
    // The fit holds the whole record: say how much before it is read.
    let mib = |b: u64| b as f64 / (1024.0 * 1024.0);
    if let Some(bound) = Table::memory_bound(&args.data) {
        let note = format!(
            "reading {} whole: its numbers take at most {:.1} MiB (8 bytes each)",
            args.data.display(),
            mib(bound)
        );
        if bound >= 1 << 30 {
            crate::status!("{note}");
        } else {
            crate::verbose!("{note}");
        }
    }
    let table = Table::read_any(&args.data)?;
    crate::verbose!(
        "read {}: {} rows, columns {} ({:.1} MiB of numbers)",
        args.data.display(),
        table.rows(),
        table.names().join(", "),
        mib(table.bytes())
    );
    let ts = sample_time(args, &table)?;
    crate::verbose!("sample period {ts} s");
    let input = table.column(&args.input)?;
    let output = table.column(&args.output)?;
    let mut extra_svgs: Vec<(&'static str, String)> = Vec::new();
    let (report, svg, model_toml) = match args.model {
        ModelArg::VelocityLoop => {
            let (report, model, svgs) =
                velocity_loop::velocity_loop(args, ts, &table, input, output)?;
            if let Some(out) = &out {
                for (name, svg) in &svgs {
                    out.write(name, svg)?;
                }
            }
            (report, None, Some(model))
        }
        ModelArg::FirstOrderPm => {
            use ispkit_ident::first_order::{FirstOrderData, Split, fit_least_squares};
            let u: Vec<f64> = input.iter().map(|v| v * args.input_gain).collect();
            let data = FirstOrderData::new(output.to_vec(), u, None)
                .map_err(|e| BadInput::new(format!("{}: {e}", args.data.display())))?;
            let fit = fit_least_squares(&data, Split::Direction)
                .map_err(|e| BadInput::new(format!("{}: {e}", args.data.display())))?;
            (
                IdentifyReport::Fit(FitOutcome {
                    report: fit.report,
                    validation: None,
                }),
                None,
                None,
            )
        }
        ModelArg::RigidBody if args.method == MethodArg::IdimLs => {
            let (report, model) = rigid_body_idim(args, ts, input, output)?;
            (report, None, Some(model))
        }
        ModelArg::RigidBody => {
            let kind = output_kind(args);
            let data = RigidBodyData::from_columns(input, args.input_gain, output, kind, ts, 20.0)
                .map_err(|e| BadInput::new(format!("{}: {e}", args.data.display())))?;
            let friction = friction_of(args);
            let form = ModelForm {
                friction,
                offset: args.offset,
            };
            let given = match &args.bounds {
                Some(spec) => parse_bounds(spec)?,
                None => Vec::new(),
            };
            let bounds = ispkit_ident::identify::rigid_body_bounds(&data, form, &given).map_err(
                |e| match e {
                    BoundsError::Defaults(e) => {
                        anyhow::Error::from(BadInput::new(format!("{}: {e}", args.data.display())))
                    }
                    BoundsError::Unknown { .. } => BadInput::new(format!("--bounds: {e}")).into(),
                    BoundsError::Invalid(e) => BadInput::new(e).into(),
                },
            )?;
            let objective = match args.objective {
                ObjectiveArg::ClosedLoop => {
                    return Err(BadInput::new(
                        "--objective closed-loop is for --model velocity-loop (a rigid-body log has no controller)",
                    )
                    .into());
                }
                ObjectiveArg::OneStep => Objective::OneStep,
                ObjectiveArg::Segmented => Objective::Segmented {
                    length: args.segment,
                    start_at_rest: true,
                },
            };
            let optimizer = match args.optimizer {
                OptimizerArg::Local => Optimizer::Local,
                OptimizerArg::De => Optimizer::DifferentialEvolution,
                OptimizerArg::Ga => Optimizer::Genetic,
            };
            let settings = ispkit_ident::identify::rigid_body_settings(
                objective,
                optimizer,
                args.seed,
                args.intervals.into(),
            );
            let settings = rigid_body::FitSettings {
                start: start_of(args, friction),
                ..settings
            };
            let fit = rigid_body::fit(&data, form, &bounds, &settings)
                .map_err(|e| BadInput::new(format!("{}: {e}", args.data.display())))?;
            let p = fit.params;
            let ws: Vec<f64> = {
                let top = data
                    .velocity()
                    .iter()
                    .fold(0.0f64, |m, w| m.max(w.abs()))
                    .max(1e-9);
                (-200..=200).map(|i| f64::from(i) / 200.0 * top).collect()
            };
            let tf: Vec<f64> = ws.iter().map(|w| p.friction(*w)).collect();
            // The band: the envelope of the curves with each parameter at an
            // end of its 95 % interval, one at a time.
            let problem = rigid_body::SimulationError::new(
                &data,
                form,
                objective,
                bounds.clone(),
                settings.substeps,
                p,
            )?;
            let x: Vec<f64> = fit.report.parameters.iter().map(|(_, v)| *v).collect();
            let intervals: Vec<[f64; 2]> = fit.report.ci95.iter().map(|(_, c)| *c).collect();
            let (lo, hi) = band(&tf, &x, &intervals, |xe| {
                let q = problem.params(xe);
                Some(ws.iter().map(|w| q.friction(*w)).collect())
            });
            // The record's friction by the inverse model, u - offset - J dw/dt
            // (the rate's central difference), binned: the data the curve
            // was fitted to (40 bins over the record's rates).
            let top = ws.last().copied().unwrap_or(1e-9);
            let (u, w) = (data.torque(), data.velocity());
            let samples = (1..w.len().saturating_sub(1)).map(|k| {
                let acceleration = (w[k + 1] - w[k - 1]) / (2.0 * ts);
                (w[k], u[k] - p.offset - p.inertia * acceleration)
            });
            let (bw, bt): (Vec<f64>, Vec<f64>) =
                crate::friction_bins::binned_means(samples, top, top / 20.0)
                    .into_iter()
                    .unzip();
            let chart = Chart {
                title: "Identified friction curve with its 95 % band and the record's".into(),
                x_label: format!("{} (deg/s)", args.output),
                y_label: friction_label(args),
                series: vec![
                    Series::band("95 % band", &ws, &lo, &hi).coloured(0),
                    Series::line("fit", &ws, &tf).coloured(0),
                    Series::points("record, binned", &bw, &bt).coloured(0),
                ],
            };
            // The objective's model rate against the measured one.
            let residual = problem.residuals_at(&p);
            let measured = data.velocity();
            let t: Vec<f64> = (0..residual.len()).map(|k| k as f64 * ts).collect();
            let model_rate: Vec<f64> = residual.iter().zip(measured).map(|(r, w)| r + w).collect();
            extra_svgs.push((
                "fit.svg",
                Chart {
                    title: format!(
                        "Model ({}) against the measured rate",
                        settings.objective.label()
                    ),
                    x_label: "t (s)".into(),
                    y_label: format!("{} (deg/s)", args.output),
                    series: vec![
                        Series::line("measured", &t, &measured[..t.len().min(measured.len())]),
                        Series::line("model", &t, &model_rate),
                    ],
                }
                .to_svg(900, 420)?,
            ));
            extra_svgs.push((
                "residuals.svg",
                Chart {
                    title: "Residuals of the fit".into(),
                    x_label: "t (s)".into(),
                    y_label: "model - measured (deg/s)".into(),
                    series: vec![Series::line("residual", &t, &residual)],
                }
                .to_svg(900, 320)?,
            ));
            let model = ispkit_paper::rigid_body::model_file(&p, friction, fit.report.rmse);
            let report = IdentifyReport::Fit(FitOutcome {
                validation: validation(args, &p, form, objective, settings.substeps, ts)?,
                report: fit.report,
            });
            (report, Some(chart.to_svg(900, 420)?), Some(model))
        }
    };
    let mut typed = report;
    typed.set_seconds(started.elapsed().as_secs_f64());
    let report = typed.to_value()?;
    if let Some(out) = out {
        if let Some(svg) = &svg {
            out.write("friction.svg", svg)?;
        }
        for (name, svg) in &extra_svgs {
            out.write(name, svg)?;
        }
        if let Some(m) = &model_toml {
            out.write_model("model.toml", m)?;
        }
        out.write("report.json", &serde_json::to_string_pretty(&report)?)?;
        out.finish()?;
    }
    if args.json {
        crate::outln!("{}", serde_json::to_string_pretty(&report)?)?;
    } else {
        print_report(&report, &args.data)?;
    }
    Ok(())
}

/// The friction axis of a rigid-body fit: a torque in the units of the
/// input column, times `--input-gain` when one is given.
fn friction_label(args: &IdentifyArgs) -> String {
    if args.input_gain.to_bits() == 1f64.to_bits() {
        format!("friction torque (units of {})", args.input)
    } else {
        format!(
            "friction torque (units of {} x {})",
            args.input, args.input_gain
        )
    }
}

/// The friction law of `--friction` and `--asymmetric`.
fn friction_of(args: &IdentifyArgs) -> Friction {
    match (args.friction, args.asymmetric) {
        (FrictionArg::Coulomb, false) => Friction::Coulomb,
        (FrictionArg::Coulomb, true) => Friction::AsymmetricCoulomb,
        (FrictionArg::Stribeck, false) => Friction::Stribeck,
        (FrictionArg::Stribeck, true) => Friction::AsymmetricStribeck,
    }
}

/// The settings of idim-ls from `--cutoff` and `--decimate`.
fn idim_settings(args: &IdentifyArgs) -> rigid_body::IdimSettings {
    rigid_body::IdimSettings {
        cutoff_hz: args.cutoff,
        decimate: args.decimate,
        deadband: None,
    }
}

/// Refuses `--start` where no simulation-error fit runs, and `--cutoff` or
/// `--decimate` where no idim-ls runs (as the method, or as the start of a
/// simulation-error fit), instead of ignoring them.
fn check_idim_options(args: &IdentifyArgs) -> Result<(), BadInput> {
    let rigid_body = args.model == ModelArg::RigidBody;
    let simulation_error = rigid_body && args.method == MethodArg::SimulationError;
    if args.start.is_some() && !simulation_error {
        return Err(BadInput::new(
            "--start is the start of a simulation-error fit: it applies to --model rigid-body with --method simulation-error",
        ));
    }
    let runs_idim = rigid_body
        && (args.method == MethodArg::IdimLs
            || matches!(
                start_of(args, friction_of(args)),
                rigid_body::Start::Idim(_)
            ));
    if (args.cutoff.is_some() || args.decimate.is_some()) && !runs_idim {
        return Err(BadInput::new(
            "--cutoff and --decimate set the idim-ls filter: they apply to --model rigid-body with --method idim-ls, or to a simulation-error fit that starts from it (--start idim-ls, or auto with --friction coulomb)",
        ));
    }
    Ok(())
}

/// The start of a simulation-error fit (`--start`, default auto).
fn start_of(args: &IdentifyArgs, friction: Friction) -> rigid_body::Start {
    match (args.start.unwrap_or(StartArg::Auto), friction) {
        (StartArg::EquationError, _)
        | (StartArg::Auto, Friction::Stribeck | Friction::AsymmetricStribeck) => {
            rigid_body::Start::EquationError
        }
        _ => rigid_body::Start::Idim(idim_settings(args)),
    }
}

fn output_kind(args: &IdentifyArgs) -> OutputKind {
    match args.output_kind {
        OutputKindArg::Velocity => OutputKind::Velocity,
        OutputKindArg::Position => OutputKind::Position,
    }
}

/// `--method idim-ls`: the report, with the standard errors, the relative
/// torque error, the filter and decimation used, and the validation; and
/// the compensator's model file of the fit, as a simulation-error fit
/// writes it.
fn rigid_body_idim(
    args: &IdentifyArgs,
    ts: f64,
    input: &[f64],
    output: &[f64],
) -> anyhow::Result<(IdentifyReport, ispkit_sim::model::ModelFile)> {
    let form = ModelForm {
        friction: friction_of(args),
        offset: args.offset,
    };
    let kind = output_kind(args);
    let torque: Vec<f64> = input.iter().map(|v| v * args.input_gain).collect();
    let fit = rigid_body::fit_idim(&torque, output, kind, ts, form, &idim_settings(args))
        .map_err(|e| BadInput::new(format!("{}: {e}", args.data.display())))?;
    let validation = match &args.validate {
        Some(path) => {
            let (vu, vy, vts) = validation_record(args, path, ts)?;
            let e = rigid_body::idim_relative_error(
                &fit.params,
                form,
                &fit.settings(),
                &vu,
                &vy,
                kind,
                vts,
            )
            .map_err(|e| BadInput::new(format!("{}: {e}", path.display())))?;
            Some(IdimValidation {
                file: path.display().to_string(),
                relative_error_percent: e,
            })
        }
        None => None,
    };
    let model = ispkit_paper::rigid_body::model_file(&fit.params, form.friction, fit.report.rmse);
    let standard_errors = fit
        .report
        .parameters
        .iter()
        .map(|(n, _)| n.clone())
        .zip(fit.standard_errors.iter().copied())
        .collect();
    let report = IdentifyReport::Idim(IdimReport {
        report: fit.report,
        method: "idim-ls".to_owned(),
        standard_errors,
        relative_error_percent: fit.relative_error,
        bandwidth_hz: fit.bandwidth_hz,
        cutoff_hz: fit.cutoff_hz,
        decimate: fit.decimate,
        validation,
    });
    Ok((report, model))
}

/// The record of `--validate`: torque (input x gain), output and sample
/// period (its `t` column, else the estimation record's, which it must match).
fn validation_record(
    args: &IdentifyArgs,
    path: &Path,
    ts: f64,
) -> anyhow::Result<(Vec<f64>, Vec<f64>, f64)> {
    let table = Table::read_any(path)?;
    let bad = |m: String| BadInput::new(format!("{}: {m}", path.display()));
    let vts = match table.column("t") {
        Ok(t) => ispkit_ident::error::sample_time_of("t", t).map_err(|e| bad(e.to_string()))?,
        Err(_) => ts,
    };
    if (vts - ts).abs() > 0.01 * ts {
        return Err(bad(format!(
            "sample period {vts} s differs from the estimation record's {ts} s"
        ))
        .into());
    }
    let u = table
        .column(&args.input)?
        .iter()
        .map(|v| v * args.input_gain)
        .collect();
    Ok((u, table.column(&args.output)?.to_vec(), vts))
}

/// `--validate`'s figures of a simulation-error fit: the objective's RMSE
/// on the second record and, for a Coulomb law, the inverse model's
/// relative torque error.
fn validation(
    args: &IdentifyArgs,
    p: &rigid_body::RigidBodyParams,
    form: ModelForm,
    objective: Objective,
    substeps: usize,
    ts: f64,
) -> anyhow::Result<Option<Validation>> {
    let Some(path) = &args.validate else {
        return Ok(None);
    };
    let (u, y, vts) = validation_record(args, path, ts)?;
    let kind = output_kind(args);
    let bad =
        |e: ispkit_ident::error::IdentError| BadInput::new(format!("{}: {e}", path.display()));
    let data = RigidBodyData::from_columns(&u, 1.0, &y, kind, vts, 20.0).map_err(bad)?;
    let rmse = rigid_body::cross_validate(p, form, objective, substeps, &[data])
        .map_err(bad)?
        .first()
        .copied();
    let relative = if form.has_stribeck() {
        None
    } else {
        let s = idim_settings(args);
        Some(rigid_body::idim_relative_error(p, form, &s, &u, &y, kind, vts).map_err(bad)?)
    };
    Ok(Some(Validation {
        file: path.display().to_string(),
        rmse,
        relative_error_percent: relative,
    }))
}

/// The envelope of `curve(x')` over the points `x'` that move one
/// coordinate of `x` to an end of its interval, around `mid = curve(x)`: a
/// friction curve's 95 % band, one parameter at a time (a point whose curve
/// cannot be computed is skipped).
fn band(
    mid: &[f64],
    x: &[f64],
    intervals: &[[f64; 2]],
    curve: impl Fn(&[f64]) -> Option<Vec<f64>>,
) -> (Vec<f64>, Vec<f64>) {
    let (mut lo, mut hi) = (mid.to_vec(), mid.to_vec());
    for (i, ci) in intervals.iter().enumerate() {
        for end in ci {
            let mut xe = x.to_vec();
            xe[i] = *end;
            if let Some(c) = curve(&xe) {
                for (k, v) in c.iter().enumerate() {
                    lo[k] = lo[k].min(*v);
                    hi[k] = hi[k].max(*v);
                }
            }
        }
    }
    (lo, hi)
}

fn print_report(r: &serde_json::Value, file: &Path) -> Result<(), crate::exit::OutputError> {
    use crate::numbers::readable;
    crate::outln!(
        "{}: model {}",
        file.display(),
        r["model"].as_str().unwrap_or("?")
    )?;
    if let (Some(p), ci) = (r["parameters"].as_object(), r["ci95"].as_object()) {
        for (name, v) in p {
            let interval = ci
                .and_then(|c| c.get(name))
                .and_then(|c| c.as_array())
                .map(|c| {
                    let end = |v: &serde_json::Value| v.as_f64().unwrap_or(f64::NAN);
                    format!("[{}, {}]", readable(end(&c[0])), readable(end(&c[1])))
                })
                .unwrap_or_default();
            crate::outln!(
                "  {name:<20} {:>10}  95 % {interval}",
                readable(v.as_f64().unwrap_or(f64::NAN))
            )?;
        }
    }
    crate::outln!(
        "  RMSE {}, {} evaluations, {:.2} s",
        readable(r["rmse"].as_f64().unwrap_or(f64::NAN)),
        r["evaluations"],
        r["seconds"].as_f64().unwrap_or(f64::NAN)
    )?;
    if let Some(e) = r["relative_error_percent"].as_f64() {
        crate::outln!("  relative torque error {e:.3} %")?;
    }
    let v = &r["validation"];
    if let Some(f) = v["file"].as_str() {
        let mut line = format!("  validation on {f}:");
        if let Some(x) = v["rmse"].as_f64() {
            line.push_str(&format!(" RMSE {}", readable(x)));
        }
        if let Some(x) = v["relative_error_percent"].as_f64() {
            line.push_str(&format!(" relative torque error {x:.3} %"));
        }
        crate::outln!("{line}")?;
    }
    // What the fit could not tell (weakly identified, on a bound, biased):
    // on the terminal too, not only in report.json.
    for w in r["warnings"].as_array().into_iter().flatten() {
        if let Some(w) = w.as_str() {
            crate::progress::diagnostic(format_args!("warning: {w}"));
        }
    }
    Ok(())
}
