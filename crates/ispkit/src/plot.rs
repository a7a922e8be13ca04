//! SVG figures: line charts of recorded signals, fits and campaign results,
//! and `ispkit plot` for any CSV the tool writes.

use std::path::PathBuf;

use anyhow::Context;
use clap::Args;
use ispkit_sim::Table;
use plotters::prelude::*;

use crate::exit::BadInput;

/// How a series is drawn.
#[derive(Debug, Clone, PartialEq)]
pub enum Style {
    /// A polyline.
    Line,
    /// Markers only.
    Points,
    /// A dashed polyline (a second curve that may lie on the first).
    Dashed,
}

/// One series of a chart.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend entry.
    pub name: String,
    /// `(x, y)` points; non-finite points are skipped.
    pub points: Vec<(f64, f64)>,
    /// Line or markers.
    pub style: Style,
}

impl Series {
    /// A line series from two columns.
    pub fn line(name: &str, x: &[f64], y: &[f64]) -> Series {
        Series {
            name: name.to_owned(),
            points: x.iter().copied().zip(y.iter().copied()).collect(),
            style: Style::Line,
        }
    }

    /// A dashed line series from two columns.
    pub fn dashed(name: &str, x: &[f64], y: &[f64]) -> Series {
        Series {
            style: Style::Dashed,
            ..Series::line(name, x, y)
        }
    }

    /// A marker series from two columns.
    pub fn points(name: &str, x: &[f64], y: &[f64]) -> Series {
        Series {
            style: Style::Points,
            ..Series::line(name, x, y)
        }
    }
}

/// A chart: title, axis labels, series.
#[derive(Debug, Clone, PartialEq)]
pub struct Chart {
    /// Title above the plot.
    pub title: String,
    /// Label of the x axis, with its unit.
    pub x_label: String,
    /// Label of the y axis, with its unit.
    pub y_label: String,
    /// The series, drawn in order.
    pub series: Vec<Series>,
}

/// Colours of successive series (colour-blind friendly, Okabe–Ito).
const PALETTE: [RGBColor; 7] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(0, 0, 0),
];

/// Most points drawn per series: longer series are reduced to the minimum and
/// maximum of each of `MAX_POINTS / 2` buckets, so that peaks stay visible.
const MAX_POINTS: usize = 4000;

fn envelope(points: impl Iterator<Item = (f64, f64)>, max: usize) -> Vec<(f64, f64)> {
    let all: Vec<(f64, f64)> = points.collect();
    if all.len() <= max || max < 2 {
        return all;
    }
    let bucket = all.len().div_ceil(max / 2);
    let mut out = Vec::with_capacity(max);
    for chunk in all.chunks(bucket) {
        let (mut lo, mut hi) = (0, 0);
        for (i, p) in chunk.iter().enumerate() {
            if p.1 < chunk[lo].1 {
                lo = i;
            }
            if p.1 > chunk[hi].1 {
                hi = i;
            }
        }
        let (a, b) = if lo <= hi { (lo, hi) } else { (hi, lo) };
        out.push(chunk[a]);
        if b != a {
            out.push(chunk[b]);
        }
    }
    out
}

/// Largest magnitude an axis reaches. The tick layout takes the axis's
/// width, a power of ten of it and ten times that, all of which must be
/// finite: a column spanning `±9e307` has an infinite width and its ticks
/// would never be found. Values beyond are drawn at the axis's edge.
const AXIS_LIMIT: f64 = 1e306;

/// The axis `(lo, hi)` that shows `values`: their finite range with a margin
/// of 5 % each side, clamped to `±AXIS_LIMIT`, widened around a single value;
/// `(0, 1)` when none is finite. Always finite with `lo < hi` or, for
/// values too close to widen, `lo == hi`.
fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let lo = lo.clamp(-AXIS_LIMIT, AXIS_LIMIT);
    let hi = hi.clamp(-AXIS_LIMIT, AXIS_LIMIT);
    if hi - lo <= f64::EPSILON * hi.abs().max(1e-300) {
        let d = if lo == 0.0 { 1.0 } else { lo.abs() * 0.1 };
        return (lo - d, hi + d);
    }
    let pad = 0.05 * (hi - lo);
    (lo - pad, hi + pad)
}

/// The font of every figure: DejaVu Sans (Bitstream Vera license, see
/// `assets/DejaVuSans-LICENSE.txt`), built in so that PNG text renders on a
/// machine without fonts and SVG labels are laid out with real metrics.
static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

fn register_font() -> anyhow::Result<()> {
    static REGISTERED: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font("sans-serif", FontStyle::Normal, FONT).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(anyhow::anyhow!("the built-in font could not be loaded"))
    }
}

impl Chart {
    /// Renders the chart as an SVG document of `width` × `height` pixels.
    pub fn to_svg(&self, width: u32, height: u32) -> anyhow::Result<String> {
        register_font()?;
        let mut svg = String::new();
        {
            let root = SVGBackend::with_string(&mut svg, (width, height)).into_drawing_area();
            self.draw(&root)?;
        }
        Ok(svg)
    }

    /// Renders the chart as a PNG image of `width` × `height` pixels.
    pub fn write_png(&self, path: &std::path::Path, width: u32, height: u32) -> anyhow::Result<()> {
        register_font()?;
        let root = BitMapBackend::new(path, (width, height)).into_drawing_area();
        self.draw(&root)
            .with_context(|| format!("writing {}", path.display()))
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, plotters::coord::Shift>,
    ) -> anyhow::Result<()>
    where
        DB::ErrorType: 'static,
    {
        let fail = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow::anyhow!("{e}");
        root.fill(&WHITE).map_err(fail)?;
        let all = || self.series.iter().flat_map(|s| s.points.iter());
        let (x0, x1) = range(all().map(|p| p.0));
        let (y0, y1) = range(all().map(|p| p.1));
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(64)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(fail)?;
        chart
            .configure_mesh()
            .x_desc(&self.x_label)
            .y_desc(&self.y_label)
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(fail)?;
        for (i, s) in self.series.iter().enumerate() {
            let color = PALETTE[i % PALETTE.len()];
            let pts: Vec<(f64, f64)> = envelope(
                s.points
                    .iter()
                    .copied()
                    .filter(|p| p.0.is_finite() && p.1.is_finite()),
                MAX_POINTS,
            );
            let anno = match s.style {
                Style::Line => chart
                    .draw_series(LineSeries::new(pts, color.stroke_width(2)))
                    .map_err(fail)?,
                Style::Points => chart
                    .draw_series(pts.into_iter().map(|p| Circle::new(p, 3, color.filled())))
                    .map_err(fail)?,
                Style::Dashed => chart
                    .draw_series(DashedLineSeries::new(pts, 8, 5, color.stroke_width(2)))
                    .map_err(fail)?,
            };
            let dashed = s.style == Style::Dashed;
            anno.label(&s.name).legend(move |(x, y)| {
                let end = if dashed { x + 7 } else { x + 18 };
                EmptyElement::at((x, y))
                    + PathElement::new(vec![(0, 0), (end - x, 0)], color.stroke_width(2))
                    + PathElement::new(
                        if dashed {
                            vec![(11, 0), (18, 0)]
                        } else {
                            vec![(0, 0), (0, 0)]
                        },
                        color.stroke_width(2),
                    )
            });
        }
        if self.series.len() > 1 || self.series.iter().any(|s| !s.name.is_empty()) {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .position(SeriesLabelPosition::UpperRight)
                .draw()
                .map_err(fail)?;
        }
        root.present().map_err(fail)?;
        Ok(())
    }
}

/// Arguments of `ispkit plot`.
#[derive(Debug, Args)]
pub struct PlotArgs {
    /// A CSV file (any table ispkit writes, or a log), or a MATLAB .mat log.
    file: PathBuf,
    /// Column on the x axis.
    #[arg(long)]
    x: String,
    /// Columns on the y axis, comma separated.
    #[arg(long, value_delimiter = ',', required = true)]
    y: Vec<String>,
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
pub fn run(a: &PlotArgs) -> anyhow::Result<()> {
    let started = std::time::Instant::now();
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| a.file.with_extension("svg"));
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
    if a.out.is_some() || a.file.exists() {
        crate::out_path::not_the_input(&out, &a.file)?;
        crate::out_path::check_single(&out, "plot")?;
    }
    let table = Table::read_any(&a.file)?;
    crate::verbose!(
        "read {}: {} row(s), columns {}",
        a.file.display(),
        table.rows(),
        table.names().join(",")
    );
    let x = table.column(&a.x)?;
    let mut series = Vec::new();
    for name in &a.y {
        series.push(Series::line(name, x, table.column(name)?));
    }
    let chart = Chart {
        title: a.title.clone().unwrap_or_else(|| {
            a.file
                .file_name()
                .map_or_else(String::new, |n| n.to_string_lossy().into_owned())
        }),
        x_label: a.x.clone(),
        y_label: a.y.join(", "),
        series,
    };
    let (width, height) = a.size;
    if png {
        crate::out_path::write_single_by_path(&out, "plot", |p| chart.write_png(p, width, height))?;
    } else {
        let svg = chart.to_svg(width, height)?;
        crate::out_path::write_single(&out, "plot", |f| {
            std::io::Write::write_all(f, svg.as_bytes())
        })?;
    }
    crate::verbose!(
        "{} x {} px, {} series, in {:.3} s",
        width,
        height,
        chart.series.len(),
        started.elapsed().as_secs_f64()
    );
    crate::status!("wrote {}", out.display());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn charts_have_axes_labels_and_one_path_per_line_series() {
        let x: Vec<f64> = (0..100).map(f64::from).collect();
        let y: Vec<f64> = x.iter().map(|v| (v / 10.0).sin()).collect();
        let chart = Chart {
            title: "Fig. 4 analog".into(),
            x_label: "t (ms)".into(),
            y_label: "error (deg/s)".into(),
            series: vec![Series::line("PA", &x, &y), Series::line("RLS", &x, &x)],
        };
        let svg = chart.to_svg(640, 400).unwrap();
        assert!(svg.starts_with("<svg"));
        for text in ["Fig. 4 analog", "t (ms)", "error (deg/s)", "PA", "RLS"] {
            assert!(svg.contains(text), "{text}");
        }
        assert!(svg.matches("<polyline").count() >= 2);
        assert!((range([1.0, 1.0].into_iter()).0 - 0.9).abs() < 1e-12);
        // The envelope keeps every bucket's extremes.
        let pts: Vec<(f64, f64)> = (0..10_000)
            .map(|i| (f64::from(i), if i == 7777 { 5.0 } else { 0.0 }))
            .collect();
        let env = envelope(pts.into_iter(), 100);
        assert!(env.len() <= 100);
        assert!(
            env.iter()
                .any(|p| (p.1 - 5.0).abs() < 1e-12 && (p.0 - 7777.0).abs() < 1e-9)
        );
        assert_eq!(range([f64::NAN].into_iter()), (0.0, 1.0));
    }

    /// Any finite range, however wide or narrow, gives an axis whose ticks
    /// can be laid out, and a chart of it renders (issue 13, item 8).
    #[test]
    fn axes_of_extreme_and_non_finite_ranges_are_finite_and_render() {
        let cases: [&[f64]; 10] = [
            &[-9e307, 9e307],
            &[-f64::MAX, f64::MAX],
            &[f64::MAX, f64::MAX],
            &[-f64::MAX, 0.0],
            &[5e-324, 1e-323],
            &[f64::MIN_POSITIVE, f64::MIN_POSITIVE],
            &[1e15, 1e15 + 1.0],
            &[f64::NAN, f64::INFINITY, f64::NEG_INFINITY],
            &[f64::INFINITY, 3.0],
            &[],
        ];
        for values in cases {
            let (lo, hi) = range(values.iter().copied());
            assert!(lo.is_finite() && hi.is_finite(), "{values:?}: {lo}..{hi}");
            assert!(lo <= hi, "{values:?}: {lo}..{hi}");
            assert!(((hi - lo) * 10.0).is_finite(), "{values:?}: {lo}..{hi}");
            let x: Vec<f64> = (0..values.len()).map(|i| i as f64).collect();
            let chart = Chart {
                title: "extreme".into(),
                x_label: "x".into(),
                y_label: "y".into(),
                series: vec![
                    Series::line("", values, values),
                    Series::points("", &x, values),
                ],
            };
            let svg = chart.to_svg(320, 200).unwrap();
            assert!(svg.starts_with("<svg"), "{values:?}");
        }
        let (lo, hi) = range([-9e307, 9e307].into_iter());
        assert!(
            (lo + 1.1e306).abs() < 1e294 && (hi - 1.1e306).abs() < 1e294,
            "{lo}..{hi}"
        );
    }
}
