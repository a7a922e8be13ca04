//! `ispkit run` and `ispkit merge`: campaigns of a scenario.

use std::path::{Path, PathBuf};

use std::io::Write as _;

use clap::Args;
use ispkit_sim::campaign::{CampaignResult, Shard, run_campaign, run_campaign_recorded};
use ispkit_sim::experiment::{CHANNELS, Experiment, Recorder, Row};
use ispkit_sim::scenario::Scenario;

use crate::exit::BadInput;
use crate::out_path::{AtomicFile, OutDir, Summary, WriteError, experiment_csv};

/// The `--threads` option: the worker threads of a command's campaigns.
#[derive(Debug, Args)]
pub struct Workers {
    /// Worker threads (default: one per core).
    #[arg(long)]
    pub threads: Option<usize>,
}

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
    #[command(flatten)]
    workers: Workers,
    /// Run only part `i/n` of the campaign (experiments k with k mod n = i);
    /// `ispkit merge` joins the parts.
    #[arg(long)]
    shard: Option<String>,
    /// Write the recorded signals (one CSV per experiment, streamed to disk
    /// as the experiment runs), `scenario.toml` and `summary.json` here. A
    /// folder of an earlier run is reused: its files that this run does not
    /// write are removed; a file ispkit did not write is never overwritten.
    #[arg(long)]
    out: Option<PathBuf>,
    /// With --out: record every N-th control period only (t = 0, N ts, 2N ts,
    /// ...), for long runs; the statistics still cover every period, and
    /// summary.json notes N as `recorded_every`.
    #[arg(long, value_name = "N", default_value_t = 1)]
    record_every: u64,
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
pub fn run(args: &RunArgs) -> anyhow::Result<()> {
    if let Some(dir) = &args.out {
        crate::out_path::check_dir(dir)?;
    }
    if args.record_every == 0 {
        return Err(BadInput::new("--record-every must be at least 1").into());
    }
    if args.record_every > 1 && args.out.is_none() {
        return Err(BadInput::new("--record-every is for --out (the recorded signals)").into());
    }
    let experiment = load(&args.scenario, args.seed)?;
    let n = args
        .experiments
        .unwrap_or(u64::from(experiment.scenario().experiments.count));
    if n == 0 {
        return Err(BadInput::new("--experiments must be at least 1").into());
    }
    let shard = match &args.shard {
        Some(s) => Shard::parse(s).map_err(BadInput::new)?,
        None => Shard::WHOLE,
    };
    let count = shard.len(n);
    // Every file this run writes, checked before any work.
    let out = match &args.out {
        Some(dir) => {
            let mut planned: Vec<String> = (0..count)
                .map(|p| experiment_csv(shard.experiment(p)))
                .collect();
            planned.extend(["scenario.toml", "summary.json"].map(String::from));
            Some(OutDir::open(dir, "run", Some(Summary::Run), &planned)?)
        }
        None => None,
    };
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
        args.workers
            .threads
            .map_or_else(|| "one per core".to_owned(), |t| t.to_string())
    );
    let started = std::time::Instant::now();
    let bar = crate::progress::bar(count, "experiments", args.json);
    let progress = |_| bar.inc(1);
    let result = match &out {
        Some(out) => {
            let every = args.record_every;
            let open = |k: u64| -> anyhow::Result<CsvRecorder> {
                CsvRecorder::create(out.create(&experiment_csv(k))?, every)
            };
            let close = |rec: CsvRecorder, _: &_| -> anyhow::Result<()> {
                let path = rec.finish()?;
                crate::verbose!("wrote {}", path.display());
                Ok(())
            };
            let mut result = run_campaign_recorded(
                &experiment,
                n,
                shard,
                args.workers.threads,
                &open,
                &close,
                &progress,
            )?;
            result.recorded_every = (every > 1).then_some(every);
            result
        }
        None => run_campaign(
            &experiment,
            n,
            shard,
            args.workers.threads,
            false,
            &progress,
        )?,
    };
    bar.finish_and_clear();
    crate::verbose!("simulated in {:.3} s", started.elapsed().as_secs_f64());
    if let Some(out) = out {
        // Its files made absolute, so that the copy runs from the output folder.
        let saved = experiment
            .scenario()
            .with_absolute_files(base_of(&args.scenario));
        out.write("scenario.toml", &saved.to_toml()?)?;
        // Written last: a `summary.json` is there only if its shard
        // finished (`merge` names a folder without one).
        out.write("summary.json", &serde_json::to_string_pretty(&result)?)?;
        out.finish()?;
    }
    if args.json {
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

/// One experiment's recorded signals written as they are produced: the CSV
/// of [`Table::write_csv`](ispkit_sim::Table::write_csv) (header of
/// [`CHANNELS`], each value in Rust's shortest round-trip form), byte for
/// byte, to an [`AtomicFile`] renamed into place when the experiment ends.
/// It holds one line, whatever the run's length; with `every` = n it writes
/// periods 0, n, 2n, ...
struct CsvRecorder {
    file: AtomicFile,
    line: String,
    every: u64,
    period: u64,
    /// The first write failure: later rows are dropped, and
    /// [`CsvRecorder::finish`] reports it.
    error: Option<std::io::Error>,
}

impl CsvRecorder {
    fn create(mut file: AtomicFile, every: u64) -> anyhow::Result<CsvRecorder> {
        let mut header = CHANNELS.map(|c| c.0).join(",");
        header.push('\n');
        file.write_all(header.as_bytes())
            .map_err(|e| file.error(e))?;
        Ok(CsvRecorder {
            file,
            line: String::with_capacity(512),
            every,
            period: 0,
            error: None,
        })
    }

    /// Renames the file into place, or reports its first failure (the
    /// temporary file removed); returns the file's path.
    fn finish(self) -> Result<PathBuf, WriteError> {
        let path = self.file.path().to_owned();
        if let Some(e) = self.error {
            return Err(self.file.error(e));
        }
        self.file.commit()?;
        Ok(path)
    }
}

impl Recorder for CsvRecorder {
    fn record(&mut self, row: &Row) {
        use std::fmt::Write as _;
        let keep = self.period.is_multiple_of(self.every);
        self.period += 1;
        if !keep || self.error.is_some() {
            return;
        }
        self.line.clear();
        for (j, v) in row.iter().enumerate() {
            if j > 0 {
                self.line.push(',');
            }
            let _ = write!(self.line, "{v}");
        }
        self.line.push('\n');
        if let Err(e) = self.file.write_all(self.line.as_bytes()) {
            self.error = Some(e);
        }
    }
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
    if r.experiments.is_empty() {
        crate::outln!(
            "shard {}/{} of a campaign of {} experiment(s) holds none of them (its experiments are k with k mod {} = {})",
            r.shard.index,
            r.shard.count,
            r.total_experiments,
            r.shard.count,
            r.shard.index
        )?;
        return Ok(());
    }
    if r.experiments.iter().all(|e| e.max_turbulence_deg_s == 0.0) {
        crate::outln!(
            "{} experiment(s) on a still carrier: no turbulence, so no isolation by Eq. (1)",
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
