//! `ispkit`: the command line of the ispkit toolkit for inertially stabilized
//! platforms.
//!
//! Exit codes: 0 success, 1 the run failed (a full disk included), 2 bad
//! input or usage, 3 a simulation diverged (its plant state became NaN or
//! infinite; the outputs are written, the experiment named), 141 standard
//! output closed by its reader (as `head` does).

mod calibrate;
mod exit;
mod friction_bins;
mod identify;
mod merge;
mod numbers;
mod out_path;
mod parts;
mod plot;
mod progress;
mod replay;
mod report;
mod reproduce;
mod reproduce_report;
mod run;
mod scenario_cmd;
mod scenario_keys;
mod sensor_study;
mod sweep;

use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};

/// Control of inertially stabilized platforms: simulate the paper's closed
/// loops, run campaigns, replay logs through the real-time blocks.
#[derive(Debug, Parser)]
#[command(name = "ispkit", version, about, long_about = None)]
struct Cli {
    /// Say what is being done on standard error: files read, settings, timings.
    #[arg(short, long, global = true, help_heading = "Global options")]
    verbose: bool,
    /// No progress bars or status lines; only results and errors.
    #[arg(short, long, global = true, help_heading = "Global options")]
    quiet: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Replay logged signals through a real-time block of `ispkit-core`.
    #[command(subcommand)]
    Replay(replay::ReplayCommand),
    /// The paper end to end on the default platform: identification, NFFCS,
    /// Table I, the tracking simulation, ten experiments per controller, s0
    /// statistics, beside the paper's figures; an HTML report in --out.
    ///
    /// Example: ispkit reproduce --quick
    Reproduce(reproduce::ReproduceArgs),
    /// Re-derive the default platform's two calibrated values (kp with ki =
    /// 40 kp, and the friction level) from the paper's PI (23.01 %) and
    /// PI + NFFCS (13.40 %) rows; --write puts them into the scenario.
    ///
    /// Example: ispkit calibrate scenarios/paper-platform.toml --write
    Calibrate(calibrate::CalibrateArgs),
    /// Which sensor chain makes MRAC pay off? Each shipped chain on every
    /// gimbal, recalibrated on the PI and PI + NFFCS rows, the four rows at
    /// MRAC periods of 1, 2, 5 and 10 ms; writes docs/sensor-study.md.
    ///
    /// Example: ispkit sensor-study --out docs
    SensorStudy(sensor_study::SensorStudyArgs),
    /// Identify a model from a CSV or MATLAB .mat log: Eq. (19) (first-order-pm) or a
    /// rigid-body friction model, with 95 % intervals.
    ///
    /// Example: ispkit identify --model rigid-body --friction stribeck --input v --input-gain 0.6 --output w --ts 0.001 --objective segmented --segment 50 crates/ispkit-ident/data/ident1.csv --json
    Identify(Box<identify::IdentifyArgs>),
    /// Run a scenario: one experiment or a seeded campaign, in parallel.
    ///
    /// Example: ispkit run scenarios/cb1-pa.toml --experiments 100 --json
    Run(run::RunArgs),
    /// Isolation against any numeric scenario keys (one key: a curve; several: a grid).
    ///
    /// Example: ispkit sweep scenarios/cb1-pa.toml --key carrier.yaw.frequency_hz --values 0.05:2:log8 --out sweep
    Sweep(sweep::SweepArgs),
    /// Join the shards of a campaign (`run --shard i/n`) or of a sweep
    /// (`sweep --shard i/n`), naming any that is missing or unfinished.
    ///
    /// Example: ispkit merge part0/ part1/ --out summary.json
    Merge(merge::MergeArgs),
    /// Plot columns of any CSV file as a line chart (SVG or PNG).
    ///
    /// Example: ispkit plot out/experiment-0000.csv --x t --y w,w1 --out w1.svg
    Plot(plot::PlotArgs),
    /// Write an HTML report (tables, inline SVG figures) of the output folder
    /// of run, sweep or identify.
    ///
    /// Example: ispkit run scenarios/cb1-pa.toml --out out && ispkit report out
    Report(report::ReportArgs),
    /// Scenario files: print the default scenario, check a file, print the
    /// JSON Schema (schema) or every key with its range and unit (keys).
    #[command(subcommand)]
    Scenario(scenario_cmd::ScenarioCommand),
}

/// Every option and positional argument that takes a value accepts a
/// negative number as that value (`--s0 -0.5`, `--ke -1`), in every
/// subcommand, however deep.
fn negative_numbers_allowed(cmd: clap::Command) -> clap::Command {
    let cmd = cmd.mut_args(|a| {
        if a.get_action().takes_values() {
            a.allow_negative_numbers(true)
        } else {
            a
        }
    });
    let names: Vec<String> = cmd
        .get_subcommands()
        .map(|s| s.get_name().to_string())
        .collect();
    names.iter().fold(cmd, |cmd, name| {
        cmd.mut_subcommand(name, negative_numbers_allowed)
    })
}

/// The command line as parsed: [`Cli`] with negative numbers allowed.
fn parse() -> Cli {
    let matches = negative_numbers_allowed(Cli::command()).get_matches();
    Cli::from_arg_matches(&matches).unwrap_or_else(|e| e.exit())
}

fn main() -> std::process::ExitCode {
    let cli = parse();
    progress::set_verbosity(cli.quiet, u8::from(cli.verbose));
    let result = match cli.command {
        Command::Replay(cmd) => replay::run(cmd),
        Command::Run(a) => run::run(&a),
        Command::Identify(a) => identify::run(&a),
        Command::Reproduce(a) => reproduce::run(&a),
        Command::Calibrate(a) => calibrate::run(&a),
        Command::SensorStudy(a) => sensor_study::run(&a),
        Command::Merge(a) => merge::run(&a),
        Command::Sweep(a) => sweep::run(&a),
        Command::Plot(a) => plot::run(&a),
        Command::Report(a) => report::run(&a),
        Command::Scenario(c) => scenario_cmd::run(&c),
    };
    exit::finish(result)
}
