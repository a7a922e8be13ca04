//! `ispkit replay`: logged data through the real-time blocks, before any
//! simulator is involved, so the core can be checked on real logs.

use std::path::{Path, PathBuf};

use clap::{Args, Subcommand, ValueEnum};
use ispkit_core::adaptive_law::{AdaptiveLaw, LawParams, ProjectionParams, RlsParams, Safeguards};
use ispkit_core::filter::SmoothingParams;
use ispkit_core::observer::{Observer, ObserverInput, ObserverParams};
use ispkit_sim::Table;

use crate::exit::BadInput;

/// What to replay.
#[derive(Debug, Subcommand)]
pub enum ReplayCommand {
    /// Replay `w2` and `u` through an adaptive law (Eqs. (10)-(11) or 13).
    ///
    /// For k >= 1 the law is updated with x = w2(k-1), y = w2(k) - b0 u(k-1);
    /// row 0 of the output holds the initial values.
    ///
    /// Example: ispkit replay adaptive-law --law rls --lambda 0.95 --b0 0.9827 --s0 7.07e-7 log.csv --out s0.csv
    AdaptiveLaw(AdaptiveLawArgs),
    /// Run a scenario's controller (velocity loop, NFFCS, MRAC, observer) on
    /// logged sensor signals, and write its commands and internal signals:
    /// try lambda, gamma or b0 on a recorded flight before touching hardware.
    ///
    /// LOG.csv: columns `w1`, `w2`, `theta2` (deg/s, deg) and, for the MRAC,
    /// `theta_e`, `theta_E`, `w2A`; an optional `w_obs` column replaces the
    /// observer. A run's recorded signals (`ispkit run --out`) are read as
    /// they are (`w1_gyro`, `w2_hat`, `w2a_hat`, `w_obs`). Output:
    /// `k,v,u,ff,w_obs,s0,fallback,status`.
    ///
    /// Example: ispkit replay controller scenarios/cb1-pa.toml flight.csv --out commands.csv
    Controller(ControllerArgs),
    /// Replay the measured values through the turbulence observer (Eq. (18)).
    ///
    /// Example: ispkit replay observer --ts 0.001 --cutoff-hz 50 log.csv --out w_obs.csv
    Observer(ObserverArgs),
}

/// The adaptive law to replay.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum LawKind {
    /// Improved projection algorithm, Eqs. (10)-(11).
    Pa,
    /// Fading-memory recursive least squares, Eq. (13).
    Rls,
}

/// Arguments of `ispkit replay adaptive-law`.
#[derive(Debug, Args)]
pub struct AdaptiveLawArgs {
    /// The adaptive law.
    #[arg(long, value_enum)]
    law: LawKind,
    /// Forgetting factor lambda, in (0, 1] (paper: PA 0.99, RLS 0.95).
    #[arg(long)]
    lambda: f64,
    /// Input gain b0 of the general controlled process (deg/s per deg/s).
    #[arg(long)]
    b0: f64,
    /// Initial estimate s0(0).
    #[arg(long)]
    s0: f64,
    /// PA: initial rho(0), (deg/s)^2.
    #[arg(long, default_value_t = 1.0)]
    rho0: f64,
    /// RLS: initial covariance P(0), (deg/s)^-2.
    #[arg(long, default_value_t = 1000.0)]
    p0: f64,
    /// Run exactly the paper's recursion, without safeguards.
    #[arg(long)]
    pure: bool,
    /// Input CSV (or MATLAB .mat) with columns `w2` and `u` (deg/s), one row per sample.
    input: PathBuf,
    /// Output CSV (`k,s0,rho` or `k,s0,p`); standard output if absent.
    #[arg(long)]
    out: Option<PathBuf>,
}

/// Arguments of `ispkit replay observer`.
#[derive(Debug, Args)]
pub struct ObserverArgs {
    /// Eq. (18) as printed: no filters on the measured values.
    #[arg(long)]
    raw: bool,
    /// Sample period of the log, s.
    #[arg(long, default_value_t = 0.001)]
    ts: f64,
    /// Cut-off of the first-order filter on each measured value, Hz (ignored with --raw).
    #[arg(long, default_value_t = 50.0)]
    cutoff_hz: f64,
    /// Input CSV (or MATLAB .mat) with columns `w1`, `w2`, `theta_e`, `theta_E`, `w2A` (deg/s, deg).
    input: PathBuf,
    /// Output CSV (`k,w_obs`); standard output if absent.
    #[arg(long)]
    out: Option<PathBuf>,
}

/// Arguments of `ispkit replay controller`.
#[derive(Debug, Args)]
pub struct ControllerArgs {
    /// The scenario whose controller (and compensator model) runs.
    scenario: PathBuf,
    /// The log of sensor signals.
    log: PathBuf,
    /// Output CSV; standard output if absent.
    #[arg(long)]
    out: Option<PathBuf>,
}

/// Runs a replay command.
pub fn run(cmd: ReplayCommand) -> anyhow::Result<()> {
    let (out, inputs) = match &cmd {
        ReplayCommand::AdaptiveLaw(a) => (a.out.as_deref(), vec![a.input.as_path()]),
        ReplayCommand::Controller(a) => (
            a.out.as_deref(),
            vec![a.log.as_path(), a.scenario.as_path()],
        ),
        ReplayCommand::Observer(a) => (a.out.as_deref(), vec![a.input.as_path()]),
    };
    if let Some(p) = out {
        for input in inputs {
            crate::out_path::not_the_input(p, input)?;
        }
        crate::out_path::check_single(p, "replay")?;
    }
    match cmd {
        ReplayCommand::AdaptiveLaw(a) => adaptive_law(&a),
        ReplayCommand::Controller(a) => controller(&a),
        ReplayCommand::Observer(a) => observer(&a),
    }
}

fn controller(args: &ControllerArgs) -> anyhow::Result<()> {
    use ispkit_sim::replay::{ControllerError, is_run_log, replay};
    use ispkit_sim::scenario::{CompensatorParams, Scenario};
    crate::verbose!("reading scenario {}", args.scenario.display());
    let scenario = Scenario::read(&args.scenario).map_err(BadInput::new)?;
    let base = args.scenario.parent().unwrap_or(Path::new("."));
    let ts = scenario.timing.ts;
    crate::verbose!(
        "controller: mode {:?}, ts {ts} s, compensator {}",
        scenario.controller.mode,
        match &scenario.compensator {
            CompensatorParams::Curve(_) => "curve in the scenario".to_owned(),
            CompensatorParams::File(f) => format!("file {}", base.join(f).display()),
        }
    );
    let mut c = ispkit_sim::replay::controller(&scenario, base).map_err(|e| match e {
        ControllerError::Scenario(e) => BadInput::new(e),
        ControllerError::Build(e) => BadInput::new(format!("{}: {e}", args.scenario.display())),
    })?;
    let log = read_log(&args.log)?;
    if is_run_log(&log) {
        crate::status!(
            "{}: a run's recorded signals: w1_gyro, w2_hat, w2a_hat and w_obs are the controller's inputs",
            args.log.display()
        );
    }
    let out = replay(&mut c, scenario.controller.mode, &log)?;
    write_table(&out, args.out.as_deref())
}

fn adaptive_law(args: &AdaptiveLawArgs) -> anyhow::Result<()> {
    let table = read_log(&args.input)?;
    let w2 = table.column("w2")?;
    let u = table.column("u")?;
    if !args.b0.is_finite() || args.b0 == 0.0 {
        return Err(BadInput::new(format!("--b0 {} must be finite and non-zero", args.b0)).into());
    }
    let safeguards = if args.pure {
        Safeguards::pure()
    } else {
        Safeguards::default()
    };
    let (params, gain_name) = match args.law {
        LawKind::Pa => (
            LawParams::Projection(ProjectionParams {
                lambda: args.lambda,
                rho0: args.rho0,
                s0_init: args.s0,
                safeguards,
            }),
            "rho",
        ),
        LawKind::Rls => (
            LawParams::Rls(RlsParams {
                lambda: args.lambda,
                p0: args.p0,
                s0_init: args.s0,
                safeguards,
            }),
            "p",
        ),
    };
    let mut law = params.try_build().map_err(flag_error)?;
    let out = replay_adaptive_law(&mut law, args.b0, w2, u, gain_name);
    write_table(&out, args.out.as_deref())
}

/// The replay itself: row 0 the initial values, then one update per sample.
pub fn replay_adaptive_law(
    law: &mut dyn AdaptiveLaw,
    b0: f64,
    w2: &[f64],
    u: &[f64],
    gain_name: &str,
) -> Table {
    let mut out = Table::with_columns(&["k", "s0", gain_name]);
    out.push_row(&[0.0, law.s0(), law.gain()]);
    for k in 1..w2.len().min(u.len()) {
        let x = w2[k - 1];
        let y = w2[k] - b0 * u[k - 1];
        let s0 = law.update(x, y);
        out.push_row(&[k as f64, s0, law.gain()]);
    }
    out
}

fn observer(args: &ObserverArgs) -> anyhow::Result<()> {
    let table = read_log(&args.input)?;
    let cols = ["w1", "w2", "theta_e", "theta_E", "w2A"];
    let mut data = Vec::with_capacity(cols.len());
    for c in cols {
        data.push(table.column(c)?);
    }
    let params = if args.raw {
        ObserverParams::RAW
    } else {
        ObserverParams::uniform(SmoothingParams::CutoffHz(args.cutoff_hz))
    };
    let config = params
        .try_build(args.ts)
        .map_err(|e| BadInput::new(format!("observer settings (--ts, --cutoff-hz): {e}")))?;
    let mut obs = Observer::new(config);
    let mut out = Table::with_columns(&["k", "w_obs"]);
    for k in 0..table.rows() {
        let at = |j: usize| {
            data.get(j)
                .and_then(|c| c.get(k))
                .copied()
                .unwrap_or(f64::NAN)
        };
        let input = ObserverInput {
            w1: at(0),
            w2: at(1),
            theta_e: at(2),
            theta_big_e: at(3),
            w2a: at(4),
        };
        out.push_row(&[k as f64, obs.update(&input)]);
    }
    write_table(&out, args.out.as_deref())
}

/// A core parameter error, phrased in terms of the command's flags.
fn flag_error(e: ispkit_core::Error) -> BadInput {
    BadInput::new(format!("invalid adaptive-law settings: {e}"))
}

/// Reads a log, saying so with `-v`.
fn read_log(path: &Path) -> anyhow::Result<Table> {
    let started = std::time::Instant::now();
    let table = Table::read_any(path)?;
    crate::verbose!(
        "read {}: {} row(s), columns {} ({:.3} s)",
        path.display(),
        table.rows(),
        table.names().join(","),
        started.elapsed().as_secs_f64()
    );
    Ok(table)
}

fn write_table(table: &Table, out: Option<&Path>) -> anyhow::Result<()> {
    match out {
        Some(path) => {
            crate::out_path::write_single(path, "replay", |f| table.write_csv(f))?;
            crate::verbose!("wrote {} ({} row(s))", path.display(), table.rows());
            Ok(())
        }
        None => Ok(crate::exit::write_stdout(|out| table.write_csv(out))?),
    }
}
