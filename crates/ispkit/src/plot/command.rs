//! `ispkit plot`: the columns of a CSV file or a MATLAB log as a figure of
//! panels, each column's unit on its axis.

use std::path::PathBuf;

use clap::Args;
use ispkit_sim::Table;

use super::{Figure, Panel, Series};
use crate::exit::BadInput;

/// Arguments of `ispkit plot`.
#[derive(Debug, Args)]
pub struct PlotArgs {
    /// A CSV file (any table ispkit writes, or a log), or a MATLAB .mat log.
    file: PathBuf,
    /// Column on the x axis.
    #[arg(long)]
    x: String,
    /// Columns of one panel, comma separated; give --y again for a panel
    /// below it, on its own scale (`--y w --y w1`: the turbulence above, the
    /// much smaller residual rate below).
    #[arg(long, required = true, action = clap::ArgAction::Append)]
    y: Vec<String>,
    /// The unit of a column, COLUMN=UNIT (repeatable), for the axis labels;
    /// the columns ispkit writes are known (docs/formats.md).
    #[arg(long = "unit", value_name = "COLUMN=UNIT", value_parser = parse_unit)]
    units: Vec<(String, String)>,
    /// Title (default: the file name).
    #[arg(long)]
    title: Option<String>,
    /// Output file, SVG or PNG by its extension (default: FILE with `.svg`).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Size of the figure in pixels, WIDTHxHEIGHT.
    #[arg(long, default_value = "900x500", value_parser = parse_size)]
    size: (u32, u32),
}

/// The units of the columns ispkit writes: an experiment's signals
/// (docs/formats.md, `experiment-NNNN.csv`) and the reproduce report's CSV
/// files.
const COLUMN_UNITS: &[(&str, &str)] = &[
    ("t", "s"),
    ("w", "deg/s"),
    ("w1", "deg/s"),
    ("w1_gyro", "deg/s"),
    ("w2", "deg/s"),
    ("w2_hat", "deg/s"),
    ("w2a_hat", "deg/s"),
    ("theta2", "deg"),
    ("v", "V"),
    ("u", "deg/s"),
    ("ff", "V"),
    ("w_obs", "deg/s"),
    ("s0", "1"),
    ("status", "bits"),
    ("fallback", "1"),
    ("gain", "(deg/s)^2 or (deg/s)^-2"),
    ("reference", "deg/s"),
    ("t_ms", "ms"),
    ("error_pa", "deg/s"),
    ("error_rls", "deg/s"),
    ("w_deg_s", "deg/s"),
    ("torque_left", "N m"),
    ("torque_right", "N m"),
    ("torque_left_lo", "N m"),
    ("torque_left_hi", "N m"),
    ("torque_right_lo", "N m"),
    ("torque_right_hi", "N m"),
    ("torque", "N m"),
];

pub(super) fn parse_unit(s: &str) -> Result<(String, String), String> {
    match s.split_once('=') {
        Some((c, u)) if !c.trim().is_empty() && !u.trim().is_empty() => {
            Ok((c.trim().to_owned(), u.trim().to_owned()))
        }
        _ => Err(format!("{s:?} is not COLUMN=UNIT (for example w=deg/s)")),
    }
}

/// The unit of `column`: the user's `--unit`, else a known column's.
pub(super) fn unit_of<'a>(column: &str, given: &'a [(String, String)]) -> Option<&'a str> {
    given
        .iter()
        .rev()
        .find(|(c, _)| c == column)
        .map(|(_, u)| u.as_str())
        .or_else(|| {
            COLUMN_UNITS
                .iter()
                .find(|(c, _)| *c == column)
                .map(|(_, u)| *u)
        })
}

/// An axis label of `columns`: `w, w1 (deg/s)` when they share a unit,
/// `v (V), w (deg/s)` when not, a bare name where the unit is unknown.
pub(super) fn axis_label(columns: &[&str], given: &[(String, String)]) -> String {
    let units: Vec<Option<&str>> = columns.iter().map(|c| unit_of(c, given)).collect();
    match units.first() {
        Some(Some(u)) if units.iter().all(|x| *x == Some(*u)) => {
            format!("{} ({u})", columns.join(", "))
        }
        _ => columns
            .iter()
            .zip(&units)
            .map(|(c, u)| match u {
                Some(u) => format!("{c} ({u})"),
                None => (*c).to_owned(),
            })
            .collect::<Vec<_>>()
            .join(", "),
    }
}

fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let bad = || format!("{s:?} is not WIDTHxHEIGHT in pixels (for example 900x500)");
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(bad)?;
    let (w, h): (u32, u32) = (
        w.trim().parse().map_err(|_| bad())?,
        h.trim().parse().map_err(|_| bad())?,
    );
    if !(64..=10_000).contains(&w) || !(64..=10_000).contains(&h) {
        return Err(format!(
            "{s:?}: width and height must be 64 to 10000 pixels"
        ));
    }
    Ok((w, h))
}

/// Runs `ispkit plot`.
pub fn run(args: &PlotArgs) -> anyhow::Result<()> {
    let started = std::time::Instant::now();
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| args.file.with_extension("svg"));
    let png = match out
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .as_deref()
    {
        Some("svg") => false,
        Some("png") => true,
        _ => {
            return Err(BadInput::new(format!(
                "{}: the output must be an .svg or a .png file",
                out.display()
            ))
            .into());
        }
    };
    // The default lies beside FILE: a missing FILE is reported as such.
    if args.out.is_some() || args.file.exists() {
        crate::out_path::not_the_input(&out, &args.file)?;
        crate::out_path::check_single(&out, "plot")?;
    }
    let table = Table::read_any(&args.file)?;
    crate::verbose!(
        "read {}: {} row(s), columns {}",
        args.file.display(),
        table.rows(),
        table.names().join(",")
    );
    let x = table.column(&args.x)?;
    let mut panels = Vec::new();
    for group in &args.y {
        let columns: Vec<&str> = group
            .split(',')
            .map(str::trim)
            .filter(|c| !c.is_empty())
            .collect();
        if columns.is_empty() {
            return Err(BadInput::new(format!("--y {group:?}: no column named")).into());
        }
        let mut series = Vec::new();
        for name in &columns {
            series.push(Series::line(name, x, table.column(name)?));
        }
        panels.push(Panel {
            y_label: axis_label(&columns, &args.units),
            series,
        });
    }
    let chart = Figure {
        title: args.title.clone().unwrap_or_else(|| {
            args.file
                .file_name()
                .map_or_else(String::new, |n| n.to_string_lossy().into_owned())
        }),
        x_label: axis_label(&[args.x.as_str()], &args.units),
        panels,
        integer_x: false,
    };
    let (width, height) = args.size;
    if png {
        crate::out_path::write_single_by_path(&out, "plot", |p| chart.write_png(p, width, height))?;
    } else {
        let svg = chart.to_svg(width, height)?;
        crate::out_path::write_single(&out, "plot", |f| {
            std::io::Write::write_all(f, svg.as_bytes())
        })?;
    }
    crate::verbose!(
        "{} x {} px, {} series in {} panel(s), in {:.3} s",
        width,
        height,
        chart.panels.iter().map(|p| p.series.len()).sum::<usize>(),
        chart.panels.len(),
        started.elapsed().as_secs_f64()
    );
    crate::status!("wrote {}", out.display());
    Ok(())
}
