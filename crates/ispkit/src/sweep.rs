//! `ispkit sweep`: isolation against any numeric scenario keys (a line, or a
//! grid for several keys), each point a seeded campaign.

use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::Args;
use ispkit_sim::Table;
use ispkit_sim::scenario::Scenario;
use ispkit_sim::sweep::{Point, SweepError, describe, sweep};

use crate::exit::BadInput;
use crate::plot::{Chart, Series};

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
    /// Worker threads (default: one per core).
    #[arg(long)]
    threads: Option<usize>,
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
            Ok((0..n)
                .map(|i| {
                    let f = i as f64 / (n - 1) as f64;
                    if log {
                        (a.ln() + f * (b.ln() - a.ln())).exp()
                    } else {
                        a + f * (b - a)
                    }
                })
                .collect())
        }
        _ => Err(bad("expected a list a,b,c or a range a:b:n or a:b:logn")),
    }
}

/// Runs `ispkit sweep`.
pub fn run(a: &SweepArgs) -> anyhow::Result<()> {
    if let Some(dir) = &a.out {
        crate::out_path::check_dir(dir)?;
    }
    if a.key.len() != a.values.len() {
        return Err(BadInput::new(format!(
            "{} --key but {} --values: give one --values per --key",
            a.key.len(),
            a.values.len()
        ))
        .into());
    }
    let axes: Vec<Vec<f64>> = a
        .values
        .iter()
        .map(|s| parse_values(s))
        .collect::<Result<_, _>>()?;
    crate::verbose!("reading scenario {}", a.scenario.display());
    let scenario = Scenario::read(&a.scenario).map_err(BadInput::new)?;
    let base = a.scenario.parent().unwrap_or(Path::new("."));
    let points_count: usize = axes.iter().map(Vec::len).product();
    let n = a
        .experiments
        .unwrap_or(u64::from(scenario.experiments.count))
        .max(1);
    for (key, axis) in a.key.iter().zip(&axes) {
        crate::verbose!("{key}: {} value(s) {axis:?}", axis.len());
    }
    crate::verbose!(
        "{} point(s), {n} experiment(s) each, base seed {}",
        points_count,
        scenario.experiments.seed
    );
    let started = std::time::Instant::now();
    let bar = crate::progress::bar(points_count as u64, "points", a.json);
    // Each diverged experiment, at its point.
    let mut diverged = Vec::new();
    let mut point_started = std::time::Instant::now();
    let points = sweep(
        &scenario,
        base,
        &a.key,
        &axes,
        n,
        a.threads,
        &mut |point, r| {
            for line in crate::run::divergences(r) {
                diverged.push(format!("at {}: {line}", describe(&a.key, &point.values)));
            }
            bar.suspend(|| {
                crate::verbose!(
                    "{}: isolation {:.4} % ({:.3} s)",
                    describe(&a.key, &point.values),
                    r.isolation_percent,
                    point_started.elapsed().as_secs_f64()
                );
            });
            bar.inc(1);
            point_started = std::time::Instant::now();
        },
    )
    .map_err(|e| match e {
        SweepError::Campaign(e) => anyhow::Error::from(e),
        e => BadInput::new(e).into(),
    })?;
    bar.finish_and_clear();
    crate::verbose!("swept in {:.3} s", started.elapsed().as_secs_f64());
    let mut names: Vec<&str> = a.key.iter().map(String::as_str).collect();
    names.extend(["isolation_percent", "isolation_std", "rms_percent"]);
    let mut table = Table::with_columns(&names);
    for p in &points {
        let mut row = p.values.clone();
        row.extend([p.isolation_percent, p.isolation_std, p.rms_percent]);
        table.push_row(&row);
    }
    if let Some(dir) = &a.out {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        table.write_csv_file(&dir.join("sweep.csv"))?;
        std::fs::write(
            dir.join("sweep.json"),
            serde_json::to_string_pretty(&points)?,
        )?;
        std::fs::write(
            dir.join("sweep.svg"),
            chart(a, &axes, &points).to_svg(900, 500)?,
        )?;
        crate::verbose!(
            "wrote sweep.csv, sweep.json and sweep.svg in {}",
            dir.display()
        );
    }
    if a.json {
        crate::outln!("{}", serde_json::to_string_pretty(&points)?)?;
    } else {
        crate::exit::write_stdout(|out| table.write_csv(out))?;
    }
    if !diverged.is_empty() {
        let which = format!(
            "{} experiment(s) of the sweep of {}",
            diverged.len(),
            a.scenario.display()
        );
        return Err(crate::run::diverged_error(&which, &diverged).into());
    }
    Ok(())
}

/// Isolation against the first key; one line per value of the second key.
fn chart(a: &SweepArgs, axes: &[Vec<f64>], points: &[Point]) -> Chart {
    let inner = axes.get(1).map_or(1, Vec::len);
    let mut series = Vec::new();
    for j in 0..inner {
        let pts: Vec<&Point> = points.iter().skip(j).step_by(inner.max(1)).collect();
        let x: Vec<f64> = pts.iter().map(|p| p.values[0]).collect();
        let y: Vec<f64> = pts.iter().map(|p| p.isolation_percent).collect();
        let name = match axes.get(1).and_then(|v| v.get(j)) {
            Some(v) => format!("{} = {v}", a.key[1]),
            None => "isolation".to_owned(),
        };
        series.push(Series::line(&name, &x, &y));
    }
    Chart {
        title: format!("Isolation (Eq. 1) against {}", a.key[0]),
        x_label: a.key[0].clone(),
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
    }
}
