//! `ispkit merge`: joins the parts of a campaign (`run --shard i/n`) or of a
//! sweep (`sweep --shard i/n`) into the result a single run gives, naming
//! the shards that are missing or did not finish.

use std::path::{Path, PathBuf};

use clap::Args;
use ispkit_sim::campaign::CampaignResult;

use crate::exit::BadInput;
use crate::parts::{incomplete, no_parts};

/// Arguments of `ispkit merge`.
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// The parts: output folders of `run --shard` (holding `summary.json`)
    /// or of `sweep --shard` (holding `sweep-part.json`), or those files.
    #[arg(required = true)]
    parts: Vec<PathBuf>,
    /// Campaign: write the merged summary to this file instead of standard
    /// output. Sweep: write `sweep.csv`, `sweep.json` and `sweep.svg` in
    /// this folder (else the CSV goes to standard output).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Merge what is there when shards are missing or did not finish: the
    /// result says it is partial and which shards and experiments (or
    /// points) are missing. Without it, `merge` refuses and names them.
    #[arg(long)]
    partial: bool,
}

/// What a part is.
enum Part {
    /// A campaign's `summary.json`.
    Campaign(PathBuf),
    /// A sweep's `sweep-part.json`.
    Sweep(PathBuf),
    /// A folder with neither: its shard did not finish.
    Unfinished(PathBuf),
}

fn classify(p: &Path) -> Part {
    if p.is_dir() {
        if p.join("summary.json").exists() {
            Part::Campaign(p.join("summary.json"))
        } else if p.join("sweep-part.json").exists() {
            Part::Sweep(p.join("sweep-part.json"))
        } else {
            Part::Unfinished(p.to_path_buf())
        }
    } else if p.file_name().is_some_and(|n| n == "sweep-part.json") {
        Part::Sweep(p.to_path_buf())
    } else {
        Part::Campaign(p.to_path_buf())
    }
}

/// Runs `ispkit merge`.
pub fn run(args: &MergeArgs) -> anyhow::Result<()> {
    let (mut campaigns, mut sweeps, mut unfinished) = (Vec::new(), Vec::new(), Vec::new());
    for p in &args.parts {
        match classify(p) {
            Part::Campaign(f) => campaigns.push(f),
            Part::Sweep(f) => sweeps.push(f),
            Part::Unfinished(d) => unfinished.push(d),
        }
    }
    match (campaigns.first(), sweeps.first()) {
        (Some(c), Some(s)) => Err(BadInput::new(format!(
            "{} is a campaign's summary but {} a sweep's part: merge the parts of one campaign or one sweep",
            c.display(),
            s.display()
        ))
        .into()),
        (None, Some(_)) => crate::sweep::merge(&sweeps, &unfinished, args.out.as_deref(), args.partial),
        _ => merge_campaign(&campaigns, &unfinished, args),
    }
}

/// Checks that `part`, read from `file`, is a part of the campaign of
/// `first` (the first part and its file): the same scenario (by its
/// fingerprint), name, base seed and size, and experiments of its own shard.
fn check_part(
    file: &Path,
    part: &CampaignResult,
    first: Option<(&Path, &CampaignResult)>,
) -> Result<(), BadInput> {
    let Some((first_file, first)) = first else {
        return part
            .check_part_of(part.fingerprint.as_deref())
            .map_err(|e| BadInput::new(format!("{}: {e}", file.display())));
    };
    if part.scenario != first.scenario
        || part.base_seed != first.base_seed
        || part.total_experiments != first.total_experiments
    {
        return Err(BadInput::new(format!(
            "{}: campaign `{}` seed {} ({} experiments), but {} is of `{}` seed {} ({} experiments)",
            file.display(),
            part.scenario,
            part.base_seed,
            part.total_experiments,
            first_file.display(),
            first.scenario,
            first.base_seed,
            first.total_experiments
        )));
    }
    part.check_part_of(first.fingerprint.as_deref())
        .map_err(|e| {
            BadInput::new(format!(
                "{}: {e} (first part: {})",
                file.display(),
                first_file.display()
            ))
        })
}

/// Merges the `summary.json` files `files` of a campaign.
fn merge_campaign(
    files: &[PathBuf],
    unfinished: &[PathBuf],
    args: &MergeArgs,
) -> anyhow::Result<()> {
    if let Some(p) = &args.out {
        // Never over a file ispkit did not write, nor over a part.
        crate::out_path::check_single(p, "merge")?;
        for part in files {
            crate::out_path::not_the_input(p, part)?;
        }
    }
    let mut parts = Vec::new();
    // The first part (all others must be of its campaign), and which file
    // holds each experiment.
    let mut first: Option<(PathBuf, CampaignResult)> = None;
    let mut owner = std::collections::BTreeMap::<u64, PathBuf>::new();
    for file in files {
        crate::verbose!("reading {}", file.display());
        let text = std::fs::read_to_string(file)
            .map_err(|e| BadInput::new(format!("{}: {e}", file.display())))?;
        let part: CampaignResult = serde_json::from_str(&text).map_err(|e| {
            BadInput::new(format!("{}: not a campaign summary: {e}", file.display()))
        })?;
        check_part(file, &part, first.as_ref().map(|(f, p)| (f.as_path(), p)))?;
        for e in &part.experiments {
            if let Some(other) = owner.insert(e.index, file.clone()) {
                return Err(BadInput::new(format!(
                    "{}: experiment {} is also in {}",
                    file.display(),
                    e.index,
                    other.display()
                ))
                .into());
            }
        }
        if first.is_none() {
            first = Some((file.clone(), part.clone()));
        }
        parts.push(part);
    }
    if parts.is_empty() {
        return Err(no_parts(unfinished, "summary.json").into());
    }
    let merged = CampaignResult::merge_partial(parts).map_err(BadInput::new)?;
    incomplete(
        &format!("the campaign `{}`", merged.scenario),
        merged.partial.as_ref(),
        merged.total_experiments,
        "experiments",
        unfinished,
        "summary.json",
        args.partial,
    )?;
    let text = serde_json::to_string_pretty(&merged)?;
    match &args.out {
        Some(p) => crate::out_path::write_single(p, "merge", |f| {
            use std::io::Write as _;
            f.write_all(text.as_bytes())
        })?,
        None => crate::outln!("{text}")?,
    }
    // The parts' runs exited 3 for these already; the merge reads them
    // back (exit 0) and names them.
    let lines = crate::run::divergences(&merged);
    if !lines.is_empty() {
        crate::status!(
            "{} of {} experiment(s) diverged:\n  {}",
            lines.len(),
            merged.experiments.len(),
            lines.join("\n  ")
        );
    }
    Ok(())
}
