//! `ispkit sweep`: isolation against any numeric scenario keys (a line, or a
//! grid for several keys), each point a seeded campaign.

use std::path::{Path, PathBuf};

use clap::Args;
use ispkit_sim::Table;
use ispkit_sim::campaign::{Missing, Shard};
use ispkit_sim::scenario::Scenario;
use ispkit_sim::sweep::{Grid, Point, SweepError, SweepPlan, describe, sweep_shard};
use serde::{Deserialize, Serialize};

use crate::exit::BadInput;
use crate::out_path::{OutDir, Summary};
use crate::plot::{Chart, Series};
use crate::run::Workers;

/// Arguments of `ispkit sweep`.
#[derive(Debug, Args)]
pub struct SweepArgs {
    /// The scenario (TOML).
    scenario: PathBuf,
    /// A numeric key to sweep, as a dotted path (repeat for a grid), e.g.
    /// `carrier.yaw.frequency_hz`.
    #[arg(long, required = true)]
    key: Vec<String>,
    /// The values of each `--key`, in order: a list `0.1,0.2,0.5`, a linear
    /// range `a:b:n` or a logarithmic one `a:b:logn`. A list may start with
    /// a negative number (`--values -90,0`).
    #[arg(long, required = true, allow_hyphen_values = true)]
    values: Vec<String>,
    /// Experiments per point (default: the scenario's `experiments.count`).
    #[arg(long)]
    experiments: Option<u64>,
    #[command(flatten)]
    workers: Workers,
    /// Run only part `i/n` of the sweep (the grid points p, in grid order,
    /// with p mod n = i); with --out it also writes `sweep-part.json`, and
    /// `ispkit merge` joins the parts.
    #[arg(long)]
    shard: Option<String>,
    /// Folder for `sweep.csv`, `sweep.json` and `sweep.svg` (default: print only).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Print the results as JSON.
    #[arg(long)]
    json: bool,
}

/// Parses a value specification.
pub fn parse_values(spec: &str) -> Result<Vec<f64>, BadInput> {
    let bad = |why: &str| BadInput::new(format!("--values {spec:?}: {why}"));
    let parts: Vec<&str> = spec.split(':').collect();
    let num = |s: &str| -> Result<f64, BadInput> {
        s.trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| bad(&format!("{s:?} is not a finite number")))
    };
    match parts.as_slice() {
        [list] => list.split(',').map(num).collect(),
        [a, b, n] => {
            let (a, b) = (num(a)?, num(b)?);
            let (log, n) = match n.trim().strip_prefix("log") {
                Some(rest) => (true, rest),
                None => (false, n.trim()),
            };
            let n: usize = n
                .parse()
                .ok()
                .filter(|n| *n >= 2 && *n <= 100_000)
                .ok_or_else(|| bad("the count must be an integer from 2 to 100000"))?;
            if log && (a <= 0.0 || b <= 0.0) {
                return Err(bad("a logarithmic range needs positive ends"));
            }
            Ok((0..n).map(|i| range_value(a, b, i, n, log)).collect())
        }
        _ => Err(bad("expected a list a,b,c or a range a:b:n or a:b:logn")),
    }
}

/// Value `i` of the `n` of the range from `a` to `b` (linear, or with `log`
/// logarithmic): `a` and `b` exactly at the ends, and between them
/// `a + i (b - a) / (n - 1)` (or its logarithmic counterpart) rounded to 15
/// significant digits, so that `0.1:0.5:5` gives 0.1, 0.2, 0.3, 0.4, 0.5
/// and not 0.30000000000000004 (a float's rounding, not a value asked for).
fn range_value(a: f64, b: f64, i: usize, n: usize, log: bool) -> f64 {
    if i == 0 {
        return a;
    }
    if i + 1 >= n {
        return b;
    }
    let (i, steps) = (i as f64, (n - 1) as f64);
    let v = if log {
        (a.ln() + i * (b.ln() - a.ln()) / steps).exp()
    } else {
        a + i * (b - a) / steps
    };
    // 15 significant digits read back as the nearest f64; a float's
    // formatting of a finite value always parses.
    format!("{v:.14e}").parse().unwrap_or(v)
}

/// Values as a person reads them: at most 6 significant digits.
fn readable(values: &[f64]) -> String {
    values
        .iter()
        .map(|v| {
            let short: f64 = format!("{v:.5e}").parse().unwrap_or(*v);
            short.to_string()
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// A point of a [`SweepPart`]: its place in the grid and its results,
/// non-finite values kept (a still carrier has no isolation).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PartPoint {
    /// Index of the point in the grid (first key slowest).
    pub index: u64,
    /// The keys' values.
    pub values: Vec<f64>,
    /// Mean isolation, %.
    #[serde(with = "ispkit_sim::serde_nan")]
    pub isolation_percent: f64,
    /// Standard deviation over the experiments, percentage points.
    #[serde(with = "ispkit_sim::serde_nan")]
    pub isolation_std: f64,
    /// Mean RMS ratio, %.
    #[serde(with = "ispkit_sim::serde_nan")]
    pub rms_percent: f64,
    /// Each diverged experiment of this point, named with the point.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub diverged: Vec<String>,
}

/// What `sweep --shard i/n --out DIR` writes as `sweep-part.json`: the
/// sweep it is a part of and its points, for `ispkit merge`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SweepPart {
    /// The scenario's name.
    pub scenario: String,
    /// [`fingerprint`](ispkit_sim::campaign::fingerprint) of the swept
    /// scenario (before the keys are set).
    pub fingerprint: String,
    /// The base seed of every point's campaign.
    pub base_seed: u64,
    /// The swept keys.
    pub keys: Vec<String>,
    /// The values of each key, in `keys` order.
    pub axes: Vec<Vec<f64>>,
    /// Experiments per point.
    pub experiments: u64,
    /// Points in the whole grid.
    pub total_points: u64,
    /// The shard of the grid these points are (the whole grid after a merge).
    pub shard: Shard,
    /// The points, by index.
    pub points: Vec<PartPoint>,
    /// Present only in a partial merge: the points missing.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub partial: Option<Missing>,
}

impl SweepPart {
    /// Each diverged experiment, in grid order.
    pub fn diverged(&self) -> Vec<String> {
        self.points
            .iter()
            .flat_map(|p| p.diverged.iter().cloned())
            .collect()
    }

    /// The sweep's points in the form `sweep.json` has.
    pub fn plain_points(&self) -> Vec<Point> {
        self.points
            .iter()
            .map(|p| Point {
                values: p.values.clone(),
                isolation_percent: p.isolation_percent,
                isolation_std: p.isolation_std,
                rms_percent: p.rms_percent,
            })
            .collect()
    }
}

/// The same numbers, bit for bit.
fn same_bits(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

/// Runs `ispkit sweep`.
pub fn run(args: &SweepArgs) -> anyhow::Result<()> {
    if let Some(dir) = &args.out {
        preflight(dir, args.shard.is_some())?;
    }
    if args.key.len() != args.values.len() {
        return Err(BadInput::new(format!(
            "{} --key but {} --values: give one --values per --key",
            args.key.len(),
            args.values.len()
        ))
        .into());
    }
    let axes: Vec<Vec<f64>> = args
        .values
        .iter()
        .map(|s| parse_values(s))
        .collect::<Result<_, _>>()?;
    // Counted before anything is read or run: a grid too large is refused.
    let grid = Grid::new(&axes).map_err(BadInput::new)?;
    if args.experiments == Some(0) {
        return Err(BadInput::new("--experiments 0: a point needs at least 1 experiment").into());
    }
    crate::verbose!("reading scenario {}", args.scenario.display());
    let scenario = Scenario::read(&args.scenario).map_err(BadInput::new)?;
    let base = args.scenario.parent().unwrap_or(Path::new("."));
    let shard = match &args.shard {
        Some(s) => Shard::parse(s).map_err(BadInput::new)?,
        None => Shard::WHOLE,
    };
    let total_points = grid.len();
    // The points of this shard: grid indices `g` with `g % count == index`.
    let mine = shard.len(total_points);
    let n = args
        .experiments
        .unwrap_or(u64::from(scenario.experiments.count));
    if n == 0 {
        return Err(BadInput::new(format!(
            "{}: experiments.count = 0: a point needs at least 1 experiment (give --experiments)",
            args.scenario.display()
        ))
        .into());
    }
    for (key, axis) in args.key.iter().zip(&axes) {
        crate::verbose!("{key}: {} value(s): {}", axis.len(), readable(axis));
    }
    crate::verbose!(
        "{} of {total_points} point(s), {n} experiment(s) each, base seed {}",
        mine,
        scenario.experiments.seed
    );
    let fingerprint = ispkit_sim::campaign::fingerprint(&scenario)?;
    let started = std::time::Instant::now();
    let bar = crate::progress::bar(mine, "points", args.json);
    let plan = SweepPlan {
        keys: &args.key,
        axes: &axes,
        experiments: n,
        shard,
        threads: args.workers.threads,
    };
    let mut point_started = std::time::Instant::now();
    let mut diverged_at = std::collections::BTreeMap::<u64, Vec<String>>::new();
    let swept = sweep_shard(&scenario, base, &plan, &mut |index, point, r| {
        let at = describe(&args.key, &point.values);
        let lines: Vec<String> = crate::run::divergences(r)
            .into_iter()
            .map(|line| format!("at {at}: {line}"))
            .collect();
        diverged_at.insert(index, lines);
        bar.suspend(|| {
            crate::verbose!(
                "{at}: isolation {:.4} % ({:.3} s)",
                r.isolation_percent,
                point_started.elapsed().as_secs_f64()
            );
        });
        bar.inc(1);
        point_started = std::time::Instant::now();
    })
    .map_err(|e| match e {
        SweepError::Campaign(e) => anyhow::Error::from(e),
        e => BadInput::new(e).into(),
    })?;
    let points: Vec<PartPoint> = swept
        .into_iter()
        .map(|(index, p)| PartPoint {
            index,
            values: p.values,
            isolation_percent: p.isolation_percent,
            isolation_std: p.isolation_std,
            rms_percent: p.rms_percent,
            diverged: diverged_at.remove(&index).unwrap_or_default(),
        })
        .collect();
    bar.finish_and_clear();
    crate::verbose!("swept in {:.3} s", started.elapsed().as_secs_f64());
    let part = SweepPart {
        scenario: scenario.name.clone(),
        fingerprint,
        base_seed: scenario.experiments.seed,
        keys: args.key.clone(),
        axes,
        experiments: n,
        total_points,
        shard,
        points,
        partial: None,
    };
    let write_part = args.shard.is_some();
    write_outputs(&part, args.out.as_deref(), args.json, write_part)?;
    let diverged = part.diverged();
    if !diverged.is_empty() {
        let which = format!(
            "{} experiment(s) of the sweep of {}",
            diverged.len(),
            args.scenario.display()
        );
        return Err(crate::run::diverged_error(&which, &diverged).into());
    }
    Ok(())
}

/// The files a sweep writes in its folder (`sweep-part.json` too if `part`).
fn sweep_files(part: bool) -> Vec<String> {
    let mut names = vec!["sweep.csv", "sweep.json", "sweep.svg"];
    if part {
        names.push("sweep-part.json");
    }
    names.into_iter().map(String::from).collect()
}

/// Checks, before any work, that the sweep's files can be written in `dir`.
fn preflight(dir: &Path, part: bool) -> anyhow::Result<()> {
    crate::out_path::OutDir::preflight(dir, "sweep", Some(Summary::Sweep), &sweep_files(part))?;
    Ok(())
}

/// Writes the results of `part`: `sweep.csv`, `sweep.json`, `sweep.svg` (and
/// `sweep-part.json` if `write_part`) in `out`, and the CSV (or with `json`
/// the points as JSON) on standard output.
fn write_outputs(
    part: &SweepPart,
    out: Option<&Path>,
    json: bool,
    write_part: bool,
) -> anyhow::Result<()> {
    let points = part.plain_points();
    let mut names: Vec<&str> = part.keys.iter().map(String::as_str).collect();
    names.extend(["isolation_percent", "isolation_std", "rms_percent"]);
    let mut table = Table::with_columns(&names);
    for p in &points {
        let mut row = p.values.clone();
        row.extend([p.isolation_percent, p.isolation_std, p.rms_percent]);
        table.push_row(&row);
    }
    if let Some(dir) = out {
        let out = OutDir::open(dir, "sweep", Some(Summary::Sweep), &sweep_files(write_part))?;
        out.write_with("sweep.csv", |f| table.write_csv(f))?;
        out.write("sweep.json", &serde_json::to_string_pretty(&points)?)?;
        out.write(
            "sweep.svg",
            &chart(&part.keys, &part.axes, &points).to_svg(900, 500)?,
        )?;
        if write_part {
            // Written last: a `sweep-part.json` is there only if the part
            // finished.
            out.write("sweep-part.json", &serde_json::to_string_pretty(part)?)?;
        }
        out.finish()?;
        crate::verbose!(
            "wrote sweep.csv, sweep.json and sweep.svg in {}",
            dir.display()
        );
    }
    if json {
        crate::outln!("{}", serde_json::to_string_pretty(&points)?)?;
    } else {
        crate::exit::write_stdout(|out| table.write_csv(out))?;
    }
    Ok(())
}

/// Checks that `part`, read from `file`, is a part of the sweep of `first`
/// (and its file): the same scenario, keys, values and experiments per
/// point, and points of its own shard at their place in the grid.
fn check_part(
    file: &Path,
    part: &SweepPart,
    first: &SweepPart,
    first_file: &Path,
) -> Result<(), BadInput> {
    let bad = |why: String| BadInput::new(format!("{}: {why}", file.display()));
    if part.scenario != first.scenario
        || part.fingerprint != first.fingerprint
        || part.base_seed != first.base_seed
        || part.keys != first.keys
        || part.keys.is_empty()
        || part.keys.len() != part.axes.len()
        || part.axes.len() != first.axes.len()
        || part
            .axes
            .iter()
            .zip(&first.axes)
            .any(|(a, b)| !same_bits(a, b))
        || part.experiments != first.experiments
        || part.total_points != first.total_points
    {
        return Err(bad(format!(
            "a part of another sweep than {} (the scenario, its fingerprint, seed, keys, values or experiments per point differ)",
            first_file.display()
        )));
    }
    let shard = part.shard;
    if shard.count == 0 || shard.index >= shard.count {
        return Err(bad(format!(
            "shard {}/{} is no shard (expected i/n with 0 <= i < n)",
            shard.index, shard.count
        )));
    }
    let grid = Grid::new(&part.axes).map_err(|e| bad(e.to_string()))?;
    if grid.len() != part.total_points {
        return Err(bad(format!(
            "{} points, but its values make a grid of {}",
            part.total_points,
            grid.len()
        )));
    }
    for p in &part.points {
        let Some(values) = grid.point(p.index) else {
            return Err(bad(format!(
                "point {} of a grid of {}",
                p.index, part.total_points
            )));
        };
        if p.index % u64::from(shard.count) != u64::from(shard.index) {
            return Err(bad(format!(
                "point {} is not of shard {}/{}",
                p.index, shard.index, shard.count
            )));
        }
        if !same_bits(&values, &p.values) {
            return Err(bad(format!(
                "point {} has values {:?}, not the grid's {values:?}",
                p.index, p.values
            )));
        }
    }
    Ok(())
}

/// Joins the `sweep-part.json` files `files` into the sweep a single run
/// gives: its `sweep.csv`, `sweep.json` and `sweep.svg` in `out` (without,
/// the CSV on standard output). `unfinished` are the part folders without
/// a `sweep-part.json`. With `partial`, missing points are allowed: the
/// outputs hold the points there are and `out` also gets a
/// `sweep-part.json` whose `partial` names the points missing.
pub fn merge(
    files: &[PathBuf],
    unfinished: &[PathBuf],
    out: Option<&Path>,
    partial: bool,
) -> anyhow::Result<()> {
    if let Some(dir) = out {
        preflight(dir, partial)?;
    }
    let mut first: Option<(PathBuf, SweepPart)> = None;
    let mut owner = std::collections::BTreeMap::<u64, (PathBuf, PartPoint)>::new();
    let mut parts = Vec::new();
    for file in files {
        crate::verbose!("reading {}", file.display());
        let text = std::fs::read_to_string(file)
            .map_err(|e| BadInput::new(format!("{}: {e}", file.display())))?;
        let part: SweepPart = serde_json::from_str(&text)
            .map_err(|e| BadInput::new(format!("{}: not a sweep part: {e}", file.display())))?;
        match &first {
            Some((f, p)) => check_part(file, &part, p, f)?,
            None => check_part(file, &part, &part, file)?,
        }
        for p in &part.points {
            if let Some((other, _)) = owner.insert(p.index, (file.clone(), p.clone())) {
                return Err(BadInput::new(format!(
                    "{}: point {} is also in {}",
                    file.display(),
                    p.index,
                    other.display()
                ))
                .into());
            }
        }
        parts.push((part.shard, part.partial.clone()));
        if first.is_none() {
            first = Some((file.clone(), part));
        }
    }
    let Some((_, first)) = first else {
        return Err(crate::parts::no_parts(unfinished, "sweep-part.json").into());
    };
    let counts: Vec<Option<u32>> = parts
        .iter()
        .map(|(shard, p)| match p {
            Some(m) => m.shard_count,
            None => Some(shard.count),
        })
        .collect();
    let shard_count = counts
        .first()
        .copied()
        .flatten()
        .filter(|c| counts.iter().all(|d| *d == Some(*c)));
    let present: Vec<u64> = owner.keys().copied().collect();
    let missing =
        Missing::find(first.total_points, shard_count, &present).map_err(BadInput::new)?;
    crate::parts::incomplete(
        &format!("the sweep of `{}`", first.scenario),
        missing.as_ref(),
        first.total_points,
        "points",
        unfinished,
        "sweep-part.json",
        partial,
    )?;
    let merged = SweepPart {
        shard: Shard::WHOLE,
        points: owner.into_values().map(|(_, p)| p).collect(),
        partial: missing,
        ..first
    };
    let is_partial = merged.partial.is_some();
    write_outputs(&merged, out, false, is_partial)?;
    // As for a campaign: the parts' runs exited 3 for these; the merge
    // names them.
    let diverged = merged.diverged();
    if !diverged.is_empty() {
        crate::status!(
            "{} experiment(s) of the sweep diverged:\n  {}",
            diverged.len(),
            diverged.join("\n  ")
        );
    }
    Ok(())
}

/// Isolation against the first key; one line per value of the second key
/// (the points of a partial merge included).
fn chart(keys: &[String], axes: &[Vec<f64>], points: &[Point]) -> Chart {
    let inner = axes.get(1).map_or(1, Vec::len);
    let mut series = Vec::new();
    for j in 0..inner {
        let pts: Vec<&Point> = match axes.get(1).and_then(|v| v.get(j)) {
            Some(v) => points
                .iter()
                .filter(|p| p.values.get(1).is_some_and(|w| w.to_bits() == v.to_bits()))
                .collect(),
            None => points.iter().collect(),
        };
        let x: Vec<f64> = pts.iter().map(|p| p.values[0]).collect();
        let y: Vec<f64> = pts.iter().map(|p| p.isolation_percent).collect();
        let name = match axes.get(1).and_then(|v| v.get(j)) {
            Some(v) => format!("{} = {v}", keys[1]),
            None => "isolation".to_owned(),
        };
        series.push(Series::line(&name, &x, &y));
    }
    Chart {
        title: format!("Isolation by Eq. (1) against {}", keys[0]),
        x_label: keys[0].clone(),
        y_label: "isolation (%)".into(),
        series,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn value_specifications() {
        assert_eq!(parse_values("1,2.5,4").unwrap(), [1.0, 2.5, 4.0]);
        assert_eq!(parse_values("0:1:3").unwrap(), [0.0, 0.5, 1.0]);
        let l = parse_values("0.1:10:log3").unwrap();
        assert!((l[1] - 1.0).abs() < 1e-12 && (l[2] - 10.0).abs() < 1e-12);
        assert!(parse_values("0:1:log3").is_err());
        assert!(parse_values("a,b").is_err());
        assert!(parse_values("0:1:1").is_err());
        assert!(parse_values("1:2").is_err());
        // The ends of a range are its ends, bit for bit.
        let r = parse_values("0.1:178.5448420380003:log7").unwrap();
        assert_eq!((r[0], r[6]), (0.1, 178.5448420380003));
        // The terminal shows 6 significant digits.
        assert_eq!(
            readable(&[178.5448420380003, 0.1, -2.0]),
            "178.545, 0.1, -2"
        );
    }
}
