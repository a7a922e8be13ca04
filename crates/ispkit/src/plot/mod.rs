//! SVG figures: line charts of recorded signals, fits and campaign results,
//! and `ispkit plot` for any CSV the tool writes.

use anyhow::Context;
use plotters::prelude::*;

mod command;

pub use command::{PlotArgs, run};
#[cfg(test)]
use command::{axis_label, parse_unit, unit_of};

/// How a series is drawn.
#[derive(Debug, Clone, PartialEq)]
pub enum Style {
    /// A polyline.
    Line,
    /// Markers only.
    Points,
    /// A dashed polyline (a second curve that may lie on the first).
    Dashed,
    /// A filled band: the points are its outline, the lower edge left to
    /// right and then the upper edge right to left ([`Series::band`]).
    Band,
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
    /// Index into the palette (default: the series' place in its figure),
    /// so that related series (a curve, its band, its data) share a colour.
    pub colour: Option<usize>,
}

impl Series {
    /// The same series in palette colour `i`.
    pub fn coloured(self, i: usize) -> Series {
        Series {
            colour: Some(i),
            ..self
        }
    }

    /// A line series from two columns.
    pub fn line(name: &str, x: &[f64], y: &[f64]) -> Series {
        Series {
            name: name.to_owned(),
            points: x.iter().copied().zip(y.iter().copied()).collect(),
            style: Style::Line,
            colour: None,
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

    /// The band between `lo` and `hi` over `x` (a 95 % band, say).
    pub fn band(name: &str, x: &[f64], lo: &[f64], hi: &[f64]) -> Series {
        let lower = x.iter().copied().zip(lo.iter().copied());
        let upper = x.iter().copied().zip(hi.iter().copied()).rev();
        Series {
            name: name.to_owned(),
            points: lower.chain(upper).collect(),
            style: Style::Band,
            colour: None,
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

/// One panel of a [`Figure`]: its own y axis, the figure's x axis.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// Label of the y axis, with its unit.
    pub y_label: String,
    /// The series, drawn in order.
    pub series: Vec<Series>,
}

/// Panels stacked over one x axis (a small signal beside a large one, each
/// on its own scale), with one legend beside them, outside the data.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// Title above the panels.
    pub title: String,
    /// Label of the shared x axis, with its unit.
    pub x_label: String,
    /// The panels, top to bottom.
    pub panels: Vec<Panel>,
    /// Ticks at whole numbers only (experiment indices, counts).
    pub integer_x: bool,
}

impl Figure {
    /// Panels of signals over time: `t (s)` on the shared x axis.
    pub fn over_time(title: String, panels: Vec<Panel>) -> Figure {
        Figure {
            title,
            x_label: "t (s)".into(),
            panels,
            integer_x: false,
        }
    }
}

impl From<&Chart> for Figure {
    fn from(c: &Chart) -> Figure {
        Figure {
            title: c.title.clone(),
            x_label: c.x_label.clone(),
            panels: vec![Panel {
                y_label: c.y_label.clone(),
                series: c.series.clone(),
            }],
            integer_x: false,
        }
    }
}

impl Chart {
    /// A chart of signals over time: `t (s)` on the x axis.
    pub fn over_time(title: String, y_label: &str, series: Vec<Series>) -> Chart {
        Chart {
            title,
            x_label: "t (s)".into(),
            y_label: y_label.into(),
            series,
        }
    }

    /// The chart as a one-panel figure whose x axis is ticked at whole
    /// numbers (an experiment axis: `0, 1, 2`, not `0.0, 0.5, 1.0`).
    pub fn with_integer_x(&self) -> Figure {
        Figure {
            integer_x: true,
            ..Figure::from(self)
        }
    }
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
static FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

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
        Figure::from(self).to_svg(width, height)
    }
}

/// Tick positions of an axis over `lo..=hi`: multiples of a step of 1, 2
/// or 5 times a power of ten giving at most about `target` ticks (of a whole
/// step of at least 1 with `integer`), with the step. Always at least one
/// tick; the ends themselves when no step can be formed (a range too narrow
/// for its magnitude).
fn ticks(lo: f64, hi: f64, target: usize, integer: bool) -> (Vec<f64>, f64) {
    let span = hi - lo;
    let raw = span / target.max(1) as f64;
    let step = if raw > 0.0 && raw.is_finite() {
        let mag = 10f64.powf(raw.log10().floor());
        let n = raw / mag;
        // A hair of tolerance: 0.05 / 0.01 is 5.000000000000001.
        let nice = if n <= 1.0 + 1e-9 {
            1.0
        } else if n <= 2.0 + 1e-9 {
            2.0
        } else if n <= 5.0 + 1e-9 {
            5.0
        } else {
            10.0
        };
        let step = nice * mag;
        if integer { step.max(1.0).round() } else { step }
    } else {
        0.0
    };
    let fallback = || {
        let mut v = vec![lo];
        if hi > lo {
            v.push(hi);
        }
        (v, span.max(0.0))
    };
    if !(step > 0.0 && step.is_finite()) || (lo + step).to_bits() == lo.to_bits() {
        return fallback();
    }
    let first = (lo / step).ceil();
    let mut out: Vec<f64> = Vec::new();
    for i in 0..(4 * target + 8) {
        let v = (first + i as f64) * step;
        if v > hi + step * 1e-9 {
            break;
        }
        if out.last() != Some(&v) {
            out.push(v);
        }
    }
    if out.is_empty() {
        return fallback();
    }
    (out, step)
}

/// The label of a tick at `v` on an axis ticked every `step` with the
/// largest magnitude `top`: as many decimals as the step needs (`0.5`,
/// `1`, `2.5`, no trailing zeros), `0` for a zero of either sign, and a
/// power of ten for magnitudes beyond `[1e-3, 1e6)`.
fn tick_label(v: f64, step: f64, top: f64) -> String {
    if v == 0.0 || (step > 0.0 && v.abs() < step * 1e-6) {
        return "0".to_owned();
    }
    let trim = |s: String| -> String {
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_owned()
        } else {
            s
        }
    };
    if (1e-3..1e6).contains(&top) {
        let decimals = if step > 0.0 {
            (-(step.log10() - 1e-9).floor()).clamp(0.0, 12.0) as usize
        } else {
            4
        };
        let s = trim(format!("{v:.decimals$}"));
        return if s == "-0" { "0".to_owned() } else { s };
    }
    // Enough significant digits to tell neighbouring ticks apart.
    let digits = if step > 0.0 && top > 0.0 {
        ((top.log10().floor() - step.log10().floor()) as i64).clamp(0, 12) as usize
    } else {
        3
    };
    let s = format!("{v:.digits$e}");
    match s.split_once('e') {
        Some((m, e)) => format!("{}e{e}", trim(m.to_owned())),
        None => s,
    }
}

/// An axis: its range, bold ticks (labelled), light ticks (the grid) and
/// the labels' step and magnitude.
struct Axis {
    lo: f64,
    hi: f64,
    bold: Vec<f64>,
    light: Vec<f64>,
    step: f64,
    top: f64,
}

impl Axis {
    fn new((lo, hi): (f64, f64), target: usize, integer: bool) -> Axis {
        let (bold, step) = ticks(lo, hi, target, integer);
        let light = if integer || bold.len() < 2 {
            Vec::new()
        } else {
            let (all, _) = ticks(lo, hi, target * 5, false);
            all
        };
        let top = lo.abs().max(hi.abs());
        Axis {
            lo,
            hi,
            bold,
            light,
            step,
            top,
        }
    }

    fn label(&self, v: f64) -> String {
        tick_label(v, self.step, self.top)
    }

    fn coord(&self) -> Ticked {
        Ticked {
            inner: (self.lo..self.hi).into(),
            bold: self.bold.clone(),
            light: self.light.clone(),
        }
    }
}

/// A linear `f64` axis ticked where [`Axis`] says (its labels come from
/// the mesh's formatter, [`Axis::label`]).
struct Ticked {
    inner: plotters::coord::types::RangedCoordf64,
    bold: Vec<f64>,
    light: Vec<f64>,
}

impl plotters::coord::ranged1d::Ranged for Ticked {
    type FormatOption = plotters::coord::ranged1d::DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        self.inner.map(value, limit)
    }

    fn key_points<H: plotters::coord::ranged1d::KeyPointHint>(&self, hint: H) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            self.light.clone()
        } else {
            self.bold.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.inner.range()
    }
}

/// Width of the legend column for these entries, in pixels (none without
/// named series).
fn legend_width(names: &[&str], width: u32) -> u32 {
    let longest = names.iter().map(|n| n.chars().count()).max().unwrap_or(0);
    if longest == 0 {
        return 0;
    }
    // DejaVu Sans at 13 px: about 7.5 px a character, a 30 px key.
    let w = (longest as f64 * 7.5) as u32 + 48;
    w.clamp(80, width / 3)
}

impl Figure {
    /// Renders the figure as an SVG document of `width` × `height` pixels.
    pub fn to_svg(&self, width: u32, height: u32) -> anyhow::Result<String> {
        register_font()?;
        let mut svg = String::new();
        {
            let root = SVGBackend::with_string(&mut svg, (width, height)).into_drawing_area();
            self.draw(&root)?;
        }
        Ok(svg)
    }

    /// Renders the figure as a PNG image of `width` × `height` pixels.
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
        let area = root.titled(&self.title, ("sans-serif", 18)).map_err(fail)?;
        let all_series: Vec<&Series> = self.panels.iter().flat_map(|p| &p.series).collect();
        let names: Vec<&str> = all_series.iter().map(|s| s.name.as_str()).collect();
        let (w, _) = area.dim_in_pixel();
        let lw = legend_width(&names, w);
        let (plots, legend) = area.split_horizontally(w - lw);
        let xs = || all_series.iter().flat_map(|s| s.points.iter().map(|p| p.0));
        let x_range = if self.integer_x {
            let (lo, hi) = range(xs());
            // Whole numbers half a step inside each end.
            let (a, b) = (lo.ceil(), hi.floor());
            if a <= b { (a - 0.5, b + 0.5) } else { (lo, hi) }
        } else {
            range(xs())
        };
        let (_, ph) = plots.dim_in_pixel();
        let n = self.panels.len().max(1);
        let x_axis = Axis::new(x_range, 10, self.integer_x);
        let cells = if n == 1 {
            vec![plots.clone()]
        } else {
            plots.split_evenly((n, 1))
        };
        let mut place = 0usize;
        for (i, (panel, cell)) in self.panels.iter().zip(&cells).enumerate() {
            let last = i + 1 == n;
            let y_axis = Axis::new(
                range(
                    panel
                        .series
                        .iter()
                        .flat_map(|s| s.points.iter().map(|p| p.1)),
                ),
                if ph / n as u32 > 220 { 8 } else { 5 },
                false,
            );
            let mut chart = ChartBuilder::on(cell)
                .margin(12)
                .x_label_area_size(if last { 40 } else { 16 })
                .y_label_area_size(64)
                .build_cartesian_2d(x_axis.coord(), y_axis.coord())
                .map_err(fail)?;
            let x_label = |v: &f64| {
                if last {
                    x_axis.label(*v)
                } else {
                    String::new()
                }
            };
            let y_label = |v: &f64| y_axis.label(*v);
            let mut mesh = chart.configure_mesh();
            mesh.y_desc(&panel.y_label)
                .x_label_formatter(&x_label)
                .y_label_formatter(&y_label)
                .light_line_style(RGBColor(235, 235, 235));
            if last {
                mesh.x_desc(&self.x_label);
            }
            mesh.draw().map_err(fail)?;
            for s in &panel.series {
                let color = PALETTE[s.colour.unwrap_or(place) % PALETTE.len()];
                place += 1;
                let finite = s
                    .points
                    .iter()
                    .copied()
                    .filter(|p| p.0.is_finite() && p.1.is_finite());
                match s.style {
                    Style::Line => {
                        let pts = envelope(finite, MAX_POINTS);
                        chart
                            .draw_series(LineSeries::new(pts, color.stroke_width(2)))
                            .map_err(fail)?;
                    }
                    Style::Points => {
                        let pts = envelope(finite, MAX_POINTS);
                        chart
                            .draw_series(pts.into_iter().map(|p| Circle::new(p, 3, color.filled())))
                            .map_err(fail)?;
                    }
                    Style::Dashed => {
                        let pts = envelope(finite, MAX_POINTS);
                        chart
                            .draw_series(DashedLineSeries::new(pts, 8, 5, color.stroke_width(2)))
                            .map_err(fail)?;
                    }
                    Style::Band => {
                        let pts: Vec<(f64, f64)> = finite.collect();
                        chart
                            .draw_series(std::iter::once(Polygon::new(
                                pts,
                                color.mix(0.2).filled(),
                            )))
                            .map_err(fail)?;
                    }
                }
            }
        }
        if lw > 0 {
            let font = ("sans-serif", 13).into_font().color(&BLACK);
            let mut y = 24;
            for (i, s) in all_series.iter().enumerate() {
                if s.name.is_empty() {
                    continue;
                }
                let color = PALETTE[s.colour.unwrap_or(i) % PALETTE.len()];
                let (x0, x1) = (6, 30);
                match s.style {
                    Style::Line => legend
                        .draw(&PathElement::new(
                            vec![(x0, y), (x1, y)],
                            color.stroke_width(2),
                        ))
                        .map_err(fail)?,
                    Style::Dashed => {
                        legend
                            .draw(&PathElement::new(
                                vec![(x0, y), (x0 + 9, y)],
                                color.stroke_width(2),
                            ))
                            .map_err(fail)?;
                        legend
                            .draw(&PathElement::new(
                                vec![(x1 - 9, y), (x1, y)],
                                color.stroke_width(2),
                            ))
                            .map_err(fail)?;
                    }
                    Style::Points => legend
                        .draw(&Circle::new(((x0 + x1) / 2, y), 4, color.filled()))
                        .map_err(fail)?,
                    Style::Band => legend
                        .draw(&Rectangle::new(
                            [(x0, y - 6), (x1, y + 6)],
                            color.mix(0.2).filled(),
                        ))
                        .map_err(fail)?,
                }
                legend
                    .draw(&Text::new(s.name.clone(), (x1 + 8, y - 7), font.clone()))
                    .map_err(fail)?;
                y += 20;
            }
        }
        root.present().map_err(fail)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests;
