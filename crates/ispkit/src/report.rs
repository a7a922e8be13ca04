//! Self-contained HTML reports: tables and inline SVG figures, no network
//! fetches, readable offline.

use std::fmt::Write as _;

/// An HTML report under construction.
#[derive(Debug, Clone, Default)]
pub struct Report {
    title: String,
    body: String,
}

/// Escapes text for HTML.
pub fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            c => out.push(c),
        }
    }
    out
}

impl Report {
    /// An empty report.
    pub fn new(title: &str) -> Report {
        Report {
            title: title.to_owned(),
            body: String::new(),
        }
    }

    /// A section heading.
    pub fn heading(&mut self, text: &str) -> &mut Self {
        let _ = writeln!(self.body, "<h2>{}</h2>", escape(text));
        self
    }

    /// A paragraph of text.
    pub fn paragraph(&mut self, text: &str) -> &mut Self {
        let _ = writeln!(self.body, "<p>{}</p>", escape(text));
        self
    }

    /// A table with a header row.
    pub fn table(&mut self, header: &[&str], rows: &[Vec<String>]) -> &mut Self {
        self.body.push_str("<table>\n<thead><tr>");
        for h in header {
            let _ = write!(self.body, "<th>{}</th>", escape(h));
        }
        self.body.push_str("</tr></thead>\n<tbody>\n");
        for r in rows {
            self.body.push_str("<tr>");
            for c in r {
                let _ = write!(self.body, "<td>{}</td>", escape(c));
            }
            self.body.push_str("</tr>\n");
        }
        self.body.push_str("</tbody></table>\n");
        self
    }

    /// A figure: an SVG document inlined, with a caption and the CSV behind it.
    pub fn figure(&mut self, svg: &str, caption: &str, csv: Option<&str>) -> &mut Self {
        self.body.push_str("<figure>\n");
        // Drop an XML prolog if there is one; the <svg> element is inlined.
        let start = svg.find("<svg").unwrap_or(0);
        self.body.push_str(&svg[start..]);
        let _ = write!(self.body, "\n<figcaption>{}", escape(caption));
        if let Some(file) = csv {
            let f = escape(file);
            let _ = write!(self.body, " (data: <a href=\"{f}\">{f}</a>)");
        }
        self.body.push_str("</figcaption>\n</figure>\n");
        self
    }

    /// Preformatted text (a scenario, a command line).
    pub fn code(&mut self, text: &str) -> &mut Self {
        let _ = writeln!(self.body, "<pre>{}</pre>", escape(text));
        self
    }

    /// The whole page.
    pub fn to_html(&self) -> String {
        format!(
            "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{t}</title>\n<style>\n\
             body {{ font-family: sans-serif; max-width: 1000px; margin: 2em auto; color: #222; }}\n\
             table {{ border-collapse: collapse; margin: 1em 0; }}\n\
             th, td {{ border: 1px solid #bbb; padding: 0.25em 0.6em; text-align: right; }}\n\
             th {{ background: #eee; }}\n\
             figure {{ margin: 1.5em 0; }} figcaption {{ color: #555; font-size: 0.9em; }}\n\
             pre {{ background: #f6f6f6; padding: 0.8em; overflow-x: auto; }}\n\
             </style>\n</head>\n<body>\n<h1>{t}</h1>\n{b}</body>\n</html>\n",
            t = escape(&self.title),
            b = self.body
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reports_escape_text_and_inline_figures() {
        let mut r = Report::new("a <b> & c");
        r.heading("Table II")
            .table(&["k", "phi"], &[vec!["1".into(), "8.96".into()]])
            .figure(
                "<?xml version=\"1.0\"?><svg></svg>",
                "Fig. 9",
                Some("fig9.csv"),
            );
        let html = r.to_html();
        assert!(html.contains("<title>a &lt;b&gt; &amp; c</title>"));
        assert!(html.contains("<td>8.96</td>"));
        assert!(html.contains("<figure>\n<svg></svg>"));
        assert!(html.contains("href=\"fig9.csv\""));
        assert!(!html.contains("http"), "self-contained");
    }
}

/// Arguments of `ispkit report`.
#[derive(Debug, clap::Args)]
pub struct ReportArgs {
    /// An output folder of `ispkit run --out` (holding `summary.json`),
    /// `ispkit sweep --out` (`sweep.csv`) or `ispkit identify --out`
    /// (`report.json`).
    dir: std::path::PathBuf,
}

/// Runs `ispkit report`: `DIR/index.html` from the outputs found in `DIR`.
pub fn run(a: &ReportArgs) -> anyhow::Result<()> {
    let dir = &a.dir;
    crate::verbose!("report: reading {}", dir.display());
    let r = if dir.join("summary.json").exists() {
        run_report(dir)?
    } else if dir.join("sweep.csv").exists() {
        sweep_report(dir)?
    } else if dir.join("report.json").exists() {
        identify_report(dir)?
    } else {
        return Err(crate::exit::BadInput::new(format!(
            "{}: no summary.json, sweep.csv or report.json (expected the output folder of `ispkit run --out`, `ispkit sweep --out` or `ispkit identify --out`)",
            dir.display()
        ))
        .into());
    };
    let out = dir.join("index.html");
    crate::out_path::write_single(&out, "report", |f| {
        std::io::Write::write_all(f, r.to_html().as_bytes())
    })?;
    crate::status!("wrote {}", out.display());
    Ok(())
}

fn read_text(path: &std::path::Path) -> anyhow::Result<String> {
    std::fs::read_to_string(path)
        .map_err(|e| crate::exit::BadInput::new(format!("{}: {e}", path.display())).into())
}

fn versions(r: &mut Report) {
    r.paragraph(&format!("ispkit {}", env!("CARGO_PKG_VERSION")));
}

fn run_report(dir: &std::path::Path) -> anyhow::Result<Report> {
    use crate::plot::{Chart, Series};
    use ispkit_sim::campaign::CampaignResult;

    let summary = dir.join("summary.json");
    let text = read_text(&summary)?;
    let result: CampaignResult = serde_json::from_str(&text).map_err(|e| {
        crate::exit::BadInput::new(format!(
            "{}: not a campaign summary: {e}",
            summary.display()
        ))
    })?;
    let mut r = Report::new(&format!("ispkit run: {}", result.scenario));
    if let Some(missing) = &result.partial {
        r.paragraph(&format!(
            "A partial merge: {} of the campaign's {} experiments, the statistics over those alone. {}.",
            result.experiments.len(),
            result.total_experiments,
            missing
                .describe(result.total_experiments, "experiments")
                .join("; ")
        ));
    }
    let still = result.isolation_percent.is_nan();
    if still {
        r.paragraph(&format!(
            "{} experiment(s), base seed {}, on a still carrier: no turbulence, so no isolation (Eq. 1).",
            result.experiments.len(),
            result.base_seed,
        ));
    } else {
        r.paragraph(&format!(
            "{} experiment(s), base seed {}: mean isolation (Eq. 1) {:.4} % (std {:.4}), mean RMS ratio {:.4} %.",
            result.experiments.len(),
            result.base_seed,
            result.isolation_percent,
            result.isolation_std,
            result.rms_percent
        ));
    }
    let scenario_file = dir.join("scenario.toml");
    if let Ok(text) = std::fs::read_to_string(&scenario_file) {
        r.heading("Scenario");
        r.code(&text);
    }
    versions(&mut r);
    r.heading("Isolation per experiment");
    let rows: Vec<Vec<String>> = result
        .experiments
        .iter()
        .map(|e| {
            vec![
                e.index.to_string(),
                e.seed.to_string(),
                crate::run::percent_or_dash(e.isolation_percent),
                crate::run::percent_or_dash(e.rms_percent),
                format!("{:.5}", e.max_residual_deg_s),
                format!("{:.2} - {:.2}", e.settle_s, e.window_end_s),
            ]
        })
        .collect();
    r.table(
        &[
            "experiment",
            "seed",
            "isolation %",
            "rms %",
            "max |w1| deg/s",
            "window s",
        ],
        &rows,
    );
    let k: Vec<f64> = result.experiments.iter().map(|e| e.index as f64).collect();
    let phi: Vec<f64> = result
        .experiments
        .iter()
        .map(|e| e.isolation_percent)
        .collect();
    let chart = Chart {
        title: "Isolation per experiment".into(),
        x_label: "experiment".into(),
        y_label: "isolation (%)".into(),
        series: vec![Series::points("isolation", &k, &phi)],
    };
    if !still {
        r.figure(
            &chart.to_svg(800, 360)?,
            "Isolation (Eq. 1) of each experiment.",
            None,
        );
    }
    // The first experiment whose signals were written.
    if let Some((e, name)) = result
        .experiments
        .iter()
        .map(|e| (e, format!("experiment-{:04}.csv", e.index)))
        .find(|(_, name)| dir.join(name).exists())
    {
        let table = ispkit_sim::Table::read_csv(&dir.join(&name))?;
        let t = table.column("t")?;
        let chart = Chart {
            title: format!("Experiment {}: turbulence and residual rate", e.index),
            x_label: "t (s)".into(),
            y_label: "rate (deg/s)".into(),
            series: vec![
                Series::line("w (carrier)", t, table.column("w")?),
                Series::line("w1 (payload)", t, table.column("w1")?),
            ],
        };
        r.figure(
            &chart.to_svg(900, 400)?,
            &format!("Experiment {}.", e.index),
            Some(&name),
        );
    }
    Ok(r)
}

/// The folder of `ispkit sweep --out`: the table and the curve.
fn sweep_report(dir: &std::path::Path) -> anyhow::Result<Report> {
    let table = ispkit_sim::Table::read_csv(&dir.join("sweep.csv"))?;
    let results = ["isolation_percent", "isolation_std", "rms_percent"];
    let keys: Vec<&str> = table
        .names()
        .iter()
        .map(String::as_str)
        .filter(|c| !results.contains(c))
        .collect();
    let mut r = Report::new(&format!("ispkit sweep: {}", keys.join(" x ")));
    if let Some(part) = std::fs::read_to_string(dir.join("sweep-part.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<crate::sweep::SweepPart>(&t).ok())
        && let Some(missing) = &part.partial
    {
        r.paragraph(&format!(
            "A partial merge: {} of the sweep's {} points. {}.",
            part.points.len(),
            part.total_points,
            missing.describe(part.total_points, "points").join("; ")
        ));
    }
    r.paragraph(&format!(
        "{} point(s) over {}; isolation (Eq. 1) is the mean over each point's experiments.",
        table.rows(),
        keys.join(", ")
    ));
    versions(&mut r);
    let svg = dir.join("sweep.svg");
    if svg.exists() {
        r.figure(
            &read_text(&svg)?,
            "Isolation against the swept keys.",
            Some("sweep.csv"),
        );
    }
    r.heading("Points");
    let header: Vec<&str> = table.names().iter().map(String::as_str).collect();
    let columns: Vec<&[f64]> = header
        .iter()
        .map(|c| table.column(c))
        .collect::<Result<_, _>>()?;
    let rows: Vec<Vec<String>> = (0..table.rows())
        .map(|i| columns.iter().map(|c| format!("{}", c[i])).collect())
        .collect();
    r.table(&header, &rows);
    Ok(r)
}

/// The folder of `ispkit identify --out`: parameters with their intervals,
/// the friction curve and the model file.
fn identify_report(dir: &std::path::Path) -> anyhow::Result<Report> {
    let path = dir.join("report.json");
    let v: serde_json::Value = serde_json::from_str(&read_text(&path)?).map_err(|e| {
        crate::exit::BadInput::new(format!("{}: not a fit report: {e}", path.display()))
    })?;
    let model = v["model"].as_str().unwrap_or("?");
    let mut r = Report::new(&format!("ispkit identify: {model}"));
    r.paragraph(&format!(
        "RMSE {}, {} samples, {} evaluations.",
        v["rmse"], v["samples"], v["evaluations"]
    ));
    versions(&mut r);
    r.heading("Parameters");
    let mut rows = Vec::new();
    if let Some(p) = v["parameters"].as_object() {
        for (name, value) in p {
            let ci = &v["ci95"][name.as_str()];
            rows.push(vec![
                name.clone(),
                format!("{:.6e}", value.as_f64().unwrap_or(f64::NAN)),
                format!("{}", ci[0]),
                format!("{}", ci[1]),
            ]);
        }
    }
    r.table(&["parameter", "value", "95 % low", "95 % high"], &rows);
    for (file, caption) in [
        (
            "friction.svg",
            "The identified friction curve with its 95 % band.",
        ),
        ("fit.svg", "The fitted model against the measurement."),
        ("residuals.svg", "The residuals of the fit."),
    ] {
        let svg = dir.join(file);
        if svg.exists() {
            r.figure(&read_text(&svg)?, caption, None);
        }
    }
    let model_file = dir.join("model.toml");
    if model_file.exists() {
        r.heading("Model file");
        r.code(&read_text(&model_file)?);
    }
    Ok(r)
}
