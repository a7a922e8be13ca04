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

    /// The "what am I looking at" paragraph at the top of a page: what
    /// the run was and which figure answers which question.
    pub fn about(&mut self, text: &str) -> &mut Self {
        let _ = writeln!(self.body, "<p class=\"about\">{}</p>", escape(text));
        self
    }

    /// The last line of a page: which ispkit wrote it.
    pub fn footer(&mut self) -> &mut Self {
        let _ = writeln!(
            self.body,
            "<footer>Written by ispkit {}.</footer>",
            env!("CARGO_PKG_VERSION")
        );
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

    /// Preformatted text folded under a summary line (a long scenario at
    /// the end of a page), open with a click.
    pub fn folded_code(&mut self, summary: &str, text: &str) -> &mut Self {
        let _ = writeln!(
            self.body,
            "<details>\n<summary>{}</summary>\n<pre>{}</pre>\n</details>",
            escape(summary),
            escape(text)
        );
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
             summary {{ cursor: pointer; margin: 1em 0; }} p.about {{ background: #f4f8fb; padding: 0.6em 0.8em; }}\n\
             footer {{ color: #777; font-size: 0.85em; margin-top: 2em; }}\n\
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

    /// What a page shows comes first, a long text folds, the version closes.
    #[test]
    fn pages_open_with_what_they_show_and_end_with_the_version() {
        let mut r = Report::new("t");
        r.about("What this page shows: a <run>.")
            .heading("Results")
            .folded_code("scenario.toml", "[a]\nb = \"<c>\"")
            .footer();
        let html = r.to_html();
        let about = html.find("<p class=\"about\">What this page shows: a &lt;run&gt;.</p>");
        let results = html.find("<h2>Results</h2>");
        assert!(about.is_some() && about < results, "{html}");
        assert!(html.contains(
            "<details>\n<summary>scenario.toml</summary>\n<pre>[a]\nb = &quot;&lt;c&gt;&quot;</pre>\n</details>"
        ));
        let footer = format!(
            "<footer>Written by ispkit {}.</footer>",
            env!("CARGO_PKG_VERSION")
        );
        assert!(
            html.trim_end()
                .ends_with(&format!("{footer}\n</body>\n</html>")),
            "{html}"
        );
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
pub fn run(args: &ReportArgs) -> anyhow::Result<()> {
    let dir = &args.dir;
    crate::verbose!("report: reading {}", dir.display());
    if !dir.is_dir() {
        let what = if dir.exists() {
            "is not a folder"
        } else {
            "does not exist"
        };
        return Err(crate::exit::BadInput::new(format!(
            "{}: {what} (expected the output folder of `ispkit run --out`, `ispkit sweep --out` or `ispkit identify --out`)",
            dir.display()
        ))
        .into());
    }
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

fn run_report(dir: &std::path::Path) -> anyhow::Result<Report> {
    use crate::numbers::readable;
    use crate::plot::{Chart, Figure, Panel, Series};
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
    // The first experiment whose signals were written.
    let signals = result
        .experiments
        .iter()
        .map(|e| (e, format!("experiment-{:04}.csv", e.index)))
        .find(|(_, name)| dir.join(name).exists());
    let table = match &signals {
        Some((_, name)) => Some(ispkit_sim::Table::read_csv(&dir.join(name))?),
        None => None,
    };
    // An MRAC run records its adaptive gain (0 without MRAC).
    let mrac = table
        .as_ref()
        .and_then(|t| t.column("gain").ok())
        .is_some_and(|g| g.iter().any(|v| *v != 0.0));
    r.about(&format!(
        "What this page shows: ispkit run of the scenario {:?}, {} experiment(s) of the closed loop (experiments numbered from 0, as the files experiment-NNNN.csv), each with its own seed and environment draw. \
         The table and the first figure answer how well the platform isolates the payload from the carrier's turbulence (Eq. (1): 100 % x max|w1| / max|w| in the window; smaller is better) and how much that varies from experiment to experiment. {} \
         The scenario that ran is folded at the end.",
        result.scenario,
        result.experiments.len(),
        match &signals {
            Some((e, _)) if mrac => format!(
                "The figures of experiment {} show what the loop did: the rates (turbulence w and the much smaller residual w1, each on its own scale), the commands (the velocity-loop command u and the voltage v), and the MRAC's adaptive parameter s0 with the supervisor's fallback weight (0: the MRAC drives).",
                e.index
            ),
            Some((e, _)) => format!(
                "The figures of experiment {} show what the loop did: the rates (turbulence w and the much smaller residual w1, each on its own scale) and the commands (the velocity-loop command u and the voltage v).",
                e.index
            ),
            None => "No experiment's signals are in this folder, so no signal figures.".to_owned(),
        }
    ));
    if let Some(missing) = &result.partial {
        r.paragraph(&format!(
            "A partial merge: {} of the campaign's {} experiments, the statistics over those alone. {}.",
            result.experiments.len(),
            result.total_experiments,
            missing.summary(result.total_experiments, "experiments")
        ));
    }
    let still = result.isolation_percent.is_nan();
    if still {
        r.paragraph(&format!(
            "{} experiment(s), base seed {}, on a still carrier: no turbulence, so no isolation by Eq. (1).",
            result.experiments.len(),
            result.base_seed,
        ));
    } else {
        r.paragraph(&format!(
            "{} experiment(s), base seed {}: mean isolation by Eq. (1) {} % (std {}), mean RMS ratio {} %.",
            result.experiments.len(),
            result.base_seed,
            readable(result.isolation_percent),
            readable(result.isolation_std),
            readable(result.rms_percent)
        ));
    }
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
            &chart.with_integer_x().to_svg(800, 360)?,
            "Isolation by Eq. (1) of each experiment, numbered from 0 as in the table and the file names.",
            None,
        );
    }
    if let (Some((e, name)), Some(table)) = (&signals, &table) {
        r.heading(&format!("Signals of experiment {}", e.index));
        let t = table.column("t")?;
        let panel = |(column, legend, unit): (&str, &str, &str)| -> anyhow::Result<Panel> {
            Ok(Panel {
                y_label: format!("{column} ({unit})"),
                series: vec![Series::line(legend, t, table.column(column)?)],
            })
        };
        // Each figure: what it shows, its two panels (column, legend, unit)
        // top to bottom, and its caption.
        let mut figures = vec![
            (
                "turbulence and residual rate",
                [
                    ("w", "w (carrier)", "deg/s"),
                    ("w1", "w1 (payload)", "deg/s"),
                ],
                format!(
                    "Rates of experiment {}: the carrier's turbulence w (top) and the payload's residual inertial rate w1 (bottom, on its own scale; Eq. (1) compares their maxima after t = {} s).",
                    e.index, e.settle_s
                ),
            ),
            (
                "commands",
                [
                    ("u", "u (velocity-loop command)", "deg/s"),
                    ("v", "v (control voltage)", "V"),
                ],
                format!(
                    "Commands of experiment {}: the velocity-loop command u (the MRAC's output, or the reference without MRAC) and the control voltage v after the PI's bound.",
                    e.index
                ),
            ),
        ];
        if mrac {
            figures.push((
                "MRAC and supervisor",
                [("s0", "s0 (adaptive parameter)", "1"), ("fallback", "fallback weight", "1")],
                format!(
                    "The MRAC of experiment {}: its adaptive parameter s0(k) (top) and the supervisor's fallback weight (bottom: 0 while the MRAC drives, 1 on the fallback loop).",
                    e.index
                ),
            ));
        }
        for (what, [top, bottom], caption) in figures {
            let figure = Figure::over_time(
                format!("Experiment {}: {what}", e.index),
                vec![panel(top)?, panel(bottom)?],
            );
            r.figure(&figure.to_svg(900, 460)?, &caption, Some(name));
        }
    }
    let scenario_file = dir.join("scenario.toml");
    if let Ok(text) = std::fs::read_to_string(&scenario_file) {
        r.heading("Scenario");
        r.folded_code("scenario.toml: every key as it ran (click to open)", &text);
    }
    r.footer();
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
    r.about(&format!(
        "What this page shows: ispkit sweep, a campaign of the same scenario at each point of a grid of {}. \
         The figure answers how the isolation (Eq. (1): 100 % x max|w1| / max|w|, the mean over each point's experiments; smaller is better) changes with {}; \
         the table below it lists every point to four significant digits (sweep.csv has every digit).",
        keys.join(" x "),
        keys.first().copied().unwrap_or("the swept key")
    ));
    if let Some(part) = std::fs::read_to_string(dir.join("sweep-part.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<crate::sweep::SweepPart>(&t).ok())
        && let Some(missing) = &part.partial
    {
        r.paragraph(&format!(
            "A partial merge: {} of the sweep's {} points. {}.",
            part.points.len(),
            part.total_points,
            missing.summary(part.total_points, "points")
        ));
    }
    r.paragraph(&format!(
        "{} point(s) over {}; isolation by Eq. (1) is the mean over each point's experiments.",
        table.rows(),
        keys.join(", ")
    ));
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
        .map(|i| {
            columns
                .iter()
                .map(|c| crate::numbers::readable(c[i]))
                .collect()
        })
        .collect();
    r.table(&header, &rows);
    r.footer();
    Ok(r)
}

/// The folder of `ispkit identify --out`: parameters with their intervals,
/// the friction curve and the model file.
fn identify_report(dir: &std::path::Path) -> anyhow::Result<Report> {
    use crate::numbers::readable;
    let path = dir.join("report.json");
    let v: serde_json::Value = serde_json::from_str(&read_text(&path)?).map_err(|e| {
        crate::exit::BadInput::new(format!("{}: not a fit report: {e}", path.display()))
    })?;
    let model = v["model"].as_str().unwrap_or("?");
    let mut r = Report::new(&format!("ispkit identify: {model}"));
    r.about(&format!(
        "What this page shows: ispkit identify, a fit of the {model} model to a logged record. \
         The table gives each parameter with its 95 % interval (in the units of the record's columns); \
         the friction figure answers what friction law the record implies, and how well it is placed (the band); \
         the fit and residual figures answer whether the model reproduces the measurement, and where it does not. \
         The model file at the end is what a scenario's compensator reads."
    ));
    let num = |x: &serde_json::Value| x.as_f64().map_or_else(|| x.to_string(), readable);
    r.paragraph(&format!(
        "RMSE {}, {} samples, {} evaluations.",
        num(&v["rmse"]),
        v["samples"],
        v["evaluations"]
    ));
    r.heading("Parameters");
    let mut rows = Vec::new();
    if let Some(p) = v["parameters"].as_object() {
        for (name, value) in p {
            let ci = &v["ci95"][name.as_str()];
            rows.push(vec![name.clone(), num(value), num(&ci[0]), num(&ci[1])]);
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
    r.footer();
    Ok(r)
}
