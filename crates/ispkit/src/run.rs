//! `ispkit run` and `ispkit merge`: campaigns of a scenario.

use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::Args;
use ispkit_sim::campaign::{CampaignResult, Shard, run_campaign};
use ispkit_sim::experiment::Experiment;
use ispkit_sim::scenario::Scenario;

use crate::exit::BadInput;

/// Arguments of `ispkit run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// The scenario (TOML).
    scenario: PathBuf,
    /// Number of experiments (default: the scenario's `experiments.count`).
    #[arg(long)]
    experiments: Option<u64>,
    /// Base seed (default: the scenario's `experiments.seed`).
    #[arg(long)]
    seed: Option<u64>,
    /// Worker threads (default: one per core).
    #[arg(long)]
    threads: Option<usize>,
    /// Run only part `i/n` of the campaign (experiments k with k mod n = i);
    /// `ispkit merge` joins the parts.
    #[arg(long)]
    shard: Option<String>,
    /// Write the recorded signals (one CSV per experiment) and `summary.json` here.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Print the summary as JSON on standard output.
    #[arg(long)]
    json: bool,
}

/// The folder a scenario's relative file paths are resolved from.
fn base_of(scenario: &Path) -> &Path {
    scenario.parent().unwrap_or(Path::new("."))
}

/// Loads and builds a scenario file, with the overrides of the command line.
pub fn load(path: &Path, seed: Option<u64>) -> anyhow::Result<Experiment> {
    crate::verbose!("reading scenario {}", path.display());
    let mut scenario = Scenario::read(path).map_err(BadInput::new)?;
    if let Some(s) = seed {
        scenario.experiments.seed = s;
    }
    Experiment::new(&scenario, base_of(path)).map_err(|e| {
        // An invalid value names its line, as an unknown key does.
        let at = ispkit_sim::scenario::place_in_file(path, &e)
            .map(|(line, column)| format!(" line {line}, column {column}:"))
            .unwrap_or_default();
        BadInput::new(format!("{}:{at} {e}", path.display())).into()
    })
}

/// Runs `ispkit run`.
pub fn run(a: &RunArgs) -> anyhow::Result<()> {
    if let Some(dir) = &a.out {
        crate::out_path::check_dir(dir)?;
    }
    let experiment = load(&a.scenario, a.seed)?;
    let n = a
        .experiments
        .unwrap_or(u64::from(experiment.scenario().experiments.count));
    if n == 0 {
        return Err(BadInput::new("--experiments must be at least 1").into());
    }
    let shard = match &a.shard {
        Some(s) => Shard::parse(s).map_err(BadInput::new)?,
        None => Shard::WHOLE,
    };
    let count = shard.indices(n).len() as u64;
    let s = experiment.scenario();
    crate::verbose!(
        "scenario {}: {:?}, mode {:?}, ts {} s, {} periods ({} s), isolation from {} s",
        s.name,
        s.topology,
        s.controller.mode,
        s.timing.ts,
        experiment.periods(),
        s.timing.duration,
        s.metric.settle
    );
    crate::verbose!(
        "running {count} of {n} experiment(s), base seed {}, threads {}",
        s.experiments.seed,
        a.threads
            .map_or_else(|| "one per core".to_owned(), |t| t.to_string())
    );
    let started = std::time::Instant::now();
    let bar = crate::progress::bar(count, "experiments", a.json);
    let result = run_campaign(&experiment, n, shard, a.threads, a.out.is_some(), &|_| {
        bar.inc(1)
    })?;
    bar.finish_and_clear();
    crate::verbose!("simulated in {:.3} s", started.elapsed().as_secs_f64());
    if let Some(dir) = &a.out {
        write_out(dir, &result)?;
        let path = dir.join("scenario.toml");
        // Its files made absolute, so that the copy runs from the output folder.
        let saved = experiment
            .scenario()
            .with_absolute_files(base_of(&a.scenario));
        std::fs::write(&path, saved.to_toml()?)
            .with_context(|| format!("writing {}", path.display()))?;
        crate::verbose!("wrote {}", path.display());
    }
    if a.json {
        crate::outln!("{}", serde_json::to_string_pretty(&result)?)?;
    } else {
        print_table(&result)?;
    }
    diverged(&result)?;
    Ok(())
}

/// One line per experiment of `r` whose plant state became non-finite: its
/// index, seed, time and state.
pub(crate) fn divergences(r: &CampaignResult) -> Vec<String> {
    r.experiments
        .iter()
        .filter_map(|e| {
            e.diverged_at_s.map(|t| {
                format!(
                    "experiment {} (seed {}) diverged at t = {t} s: {}",
                    e.index,
                    e.seed,
                    e.diverged_state.as_deref().unwrap_or("non-finite state")
                )
            })
        })
        .collect()
}

/// The error of the diverged experiments `which` (`2 of 5 experiment(s) of
/// scenario x`), `lines` naming each: exit code 3.
pub(crate) fn diverged_error(which: &str, lines: &[String]) -> crate::exit::Diverged {
    crate::exit::Diverged(format!(
        "{which} diverged (the plant state became NaN or infinite; \
         a smaller timing.ts or more timing.substeps may hold it):\n  {}",
        lines.join("\n  ")
    ))
}

/// The experiments whose plant state became non-finite, as a
/// [`Diverged`](crate::exit::Diverged) error (exit code 3); `Ok` if none.
fn diverged(r: &CampaignResult) -> Result<(), crate::exit::Diverged> {
    let lines = divergences(r);
    if lines.is_empty() {
        return Ok(());
    }
    let which = format!(
        "{} of {} experiment(s) of scenario {}",
        lines.len(),
        r.experiments.len(),
        r.scenario
    );
    Err(diverged_error(&which, &lines))
}

fn write_out(dir: &Path, result: &CampaignResult) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    for r in &result.experiments {
        if let Some(sig) = &r.signals {
            let path = dir.join(format!("experiment-{:04}.csv", r.index));
            sig.table().write_csv_file(&path)?;
            crate::verbose!("wrote {}", path.display());
        }
    }
    // Written whole and renamed into place: a `summary.json` is there only
    // if its shard finished (`merge` names a folder without one).
    let path = dir.join("summary.json");
    crate::out_path::write_whole(&path, &serde_json::to_string_pretty(result)?)?;
    crate::verbose!("wrote {}", path.display());
    Ok(())
}

/// A percentage with four decimals, or a dash where there is none (Eq. (1)
/// divides by the turbulence: on a still carrier there is none).
pub(crate) fn percent_or_dash(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.4}")
    } else {
        "-".to_owned()
    }
}

fn print_table(r: &CampaignResult) -> Result<(), crate::exit::OutputError> {
    let percent = |v: f64, width: usize| format!("{:>width$}", percent_or_dash(v));
    crate::outln!("scenario {}  (base seed {})", r.scenario, r.base_seed)?;
    crate::outln!(
        "{:>6} {:>20} {:>14} {:>10} {:>12}",
        "exp",
        "seed",
        "isolation %",
        "rms %",
        "max|w1| deg/s"
    )?;
    for e in &r.experiments {
        crate::outln!(
            "{:>6} {:>20} {} {} {:>12.5}",
            e.index,
            e.seed,
            percent(e.isolation_percent, 14),
            percent(e.rms_percent, 10),
            e.max_residual_deg_s
        )?;
    }
    let diverged = r
        .experiments
        .iter()
        .filter(|e| e.diverged_at_s.is_some())
        .count();
    if diverged > 0 {
        crate::outln!(
            "{diverged} of {} experiment(s) diverged: no mean",
            r.experiments.len()
        )?;
        return Ok(());
    }
    if r.experiments.iter().all(|e| e.max_turbulence_deg_s == 0.0) {
        crate::outln!(
            "{} experiment(s) on a still carrier: no turbulence, so no isolation (Eq. 1)",
            r.experiments.len()
        )?;
        return Ok(());
    }
    crate::outln!(
        "mean over {} experiment(s): isolation {:.4} % (std {:.4}), rms {:.4} %",
        r.experiments.len(),
        r.isolation_percent,
        r.isolation_std,
        r.rms_percent
    )?;
    Ok(())
}
