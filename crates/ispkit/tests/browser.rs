//! The HTML reports in a real browser (headless Chromium): no console error,
//! no request other than the page itself, and every figure drawn with its
//! axes and series.
//!
//! A copy of each report gets a Content-Security-Policy that blocks every
//! fetch (so an attempted request is reported, not made) and the probe of
//! `browser/probe.js`, which records errors and measures the figures with the
//! browser's own layout (`getBBox`); `chromium --headless --dump-dom` prints
//! the page with the probe's findings in it, and Chromium's console log
//! (`--enable-logging=stderr`) is checked as well.
//!
//! Chromium is looked up in `ISPKIT_CHROMIUM`, then as `chromium`,
//! `chromium-browser` or `google-chrome` on the `PATH`. Without it the tests
//! print a notice and pass, unless `ISPKIT_REQUIRE_BROWSER=1` (set by
//! `.ci/run`), which makes a missing browser a failure.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test helpers: a failure is the test failing

use std::io::Write as _;
mod common;
use common::*;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::Value;

const PROBE: &str = include_str!("browser/probe.js");

/// Everything but inline styles and scripts is refused, and reported.
const POLICY: &str = "default-src 'none'; style-src 'unsafe-inline'; script-src 'unsafe-inline'";

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The browser, or `None` (with a notice on the terminal) if there is none
/// and none is required.
fn chromium() -> Option<PathBuf> {
    let required = std::env::var("ISPKIT_REQUIRE_BROWSER").is_ok_and(|v| v == "1");
    let found = std::env::var_os("ISPKIT_CHROMIUM")
        .map(PathBuf::from)
        .filter(|p| p.is_file())
        .or_else(|| {
            let path = std::env::var_os("PATH")?;
            ["chromium", "chromium-browser", "google-chrome"]
                .iter()
                .flat_map(|name| std::env::split_paths(&path).map(move |d| d.join(name)))
                .find(|p| p.is_file())
        });
    if found.is_none() {
        assert!(
            !required,
            "ISPKIT_REQUIRE_BROWSER=1 but no Chromium was found (set ISPKIT_CHROMIUM or install Debian's `chromium`)"
        );
        // Straight to the terminal: the test harness captures `eprintln!`.
        let _ = writeln!(
            std::io::stderr(),
            "note: browser tests skipped: no Chromium found (install Debian's `chromium`, or set ISPKIT_CHROMIUM)"
        );
    }
    found
}

/// What the browser saw on one page.
#[derive(Debug)]
struct Page {
    /// The probe's record: `log`, `resources`, `figures`.
    probe: Value,
    /// Console messages from Chromium's own log.
    console: Vec<String>,
}

impl Page {
    fn figures(&self) -> &[Value] {
        self.probe["figures"].as_array().unwrap()
    }

    /// The body's children in order: `h2:TEXT`, `p.about`, `figure`, ...
    fn outline(&self) -> Vec<String> {
        self.probe["outline"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_str().unwrap().to_owned())
            .collect()
    }

    /// The section headings, in order.
    fn headings(&self) -> Vec<String> {
        self.outline()
            .into_iter()
            .filter_map(|o| o.strip_prefix("h2:").map(str::to_owned))
            .collect()
    }
}

/// A figure's texts with their boxes on the page (left, top, width, height).
fn text_boxes(f: &Value) -> Vec<(String, [f64; 4])> {
    let texts = f["texts"].as_array().unwrap();
    let boxes = f["textBoxes"].as_array().unwrap();
    texts
        .iter()
        .zip(boxes)
        .map(|(t, b)| {
            let b: Vec<f64> = b
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect();
            (t.as_str().unwrap().to_owned(), [b[0], b[1], b[2], b[3]])
        })
        .filter(|(t, b)| !t.is_empty() && b[2] > 0.0)
        .collect()
}

/// The tick labels of a figure's (lowest) x axis: the numbers in the
/// bottom row of numeric texts.
fn x_ticks(f: &Value) -> Vec<String> {
    let numeric: Vec<(String, [f64; 4])> = text_boxes(f)
        .into_iter()
        .filter(|(t, _)| t.parse::<f64>().is_ok())
        .collect();
    let bottom = numeric.iter().map(|(_, b)| b[1]).fold(f64::MIN, f64::max);
    numeric
        .into_iter()
        .filter(|(_, b)| (b[1] - bottom).abs() < 3.0)
        .map(|(t, _)| t)
        .collect()
}

/// No tick label reads `-0` or `-0.0`, none has a trailing zero after
/// its point (`1.0`, `0.50`): a number has the digits its step needs.
fn assert_tick_formats(page: &Page, what: &str) {
    for (i, f) in page.figures().iter().enumerate() {
        for (t, _) in text_boxes(f) {
            let Ok(v) = t.parse::<f64>() else {
                continue;
            };
            if v == 0.0 {
                assert_eq!(t, "0", "{what}, figure {i}: a zero tick");
            }
            let mantissa = t.split('e').next().unwrap();
            assert!(
                !(mantissa.contains('.') && mantissa.ends_with('0')),
                "{what}, figure {i}: tick {t:?} has a trailing zero"
            );
        }
    }
}

/// The legend entries lie right of the data (right of every x tick
/// label) and cover no marker.
fn assert_legend_outside(f: &Value, legend: &[&str], what: &str) {
    let boxes = text_boxes(f);
    let right_of_ticks = boxes
        .iter()
        .filter(|(t, _)| x_ticks(f).contains(t))
        .map(|(_, b)| b[0] + b[2])
        .fold(f64::MIN, f64::max);
    let circles: Vec<Vec<f64>> = f["circleBoxes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|b| {
            b.as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect()
        })
        .collect();
    for name in legend {
        let (_, b) = boxes
            .iter()
            .find(|(t, _)| t == name)
            .unwrap_or_else(|| panic!("{what}: no legend entry {name:?}"));
        assert!(
            b[0] > right_of_ticks,
            "{what}: legend entry {name:?} at {b:?} is not right of the data (ticks end at {right_of_ticks})"
        );
        for c in &circles {
            let apart = c[0] + c[2] <= b[0]
                || b[0] + b[2] <= c[0]
                || c[1] + c[3] <= b[1]
                || b[1] + b[3] <= c[1];
            assert!(
                apart,
                "{what}: the marker {c:?} lies under the legend entry {name:?} {b:?}"
            );
        }
    }
}

/// Loads a copy of `html` (with the policy and the probe) in headless Chromium.
fn load(browser: &Path, html: &Path) -> Page {
    let source = std::fs::read_to_string(html).unwrap();
    assert!(source.contains("<head>"), "{}: no <head>", html.display());
    let injected = format!(
        "<head>\n<meta http-equiv=\"Content-Security-Policy\" content=\"{POLICY}\">\n<script>\n{PROBE}\n</script>"
    );
    let copy = html.with_file_name("browser-probe.html");
    std::fs::write(&copy, source.replacen("<head>", &injected, 1)).unwrap();
    let profile = tempfile::tempdir().unwrap();
    let url = format!("file://{}", copy.canonicalize().unwrap().display());
    let mut child = Command::new(browser)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--disable-extensions",
            "--enable-logging=stderr",
            "--v=0",
            "--virtual-time-budget=10000",
            "--window-size=1200,900",
            "--dump-dom",
        ])
        .arg(format!("--user-data-dir={}", profile.path().display()))
        .arg(&url)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("chromium starts");
    // Read both pipes on threads so neither can fill up and stall the browser.
    let mut stdout = child.stdout.take().unwrap();
    let mut stderr = child.stderr.take().unwrap();
    let out = std::thread::spawn(move || {
        let mut s = String::new();
        std::io::Read::read_to_string(&mut stdout, &mut s).map(|_| s)
    });
    let err = std::thread::spawn(move || {
        let mut s = String::new();
        std::io::Read::read_to_string(&mut stderr, &mut s).map(|_| s)
    });
    let started = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if started.elapsed() > Duration::from_secs(120) {
            let _ = child.kill();
            panic!("chromium did not finish {url} within 120 s");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let dom = out.join().unwrap().unwrap();
    let log = err.join().unwrap().unwrap();
    let start = dom
        .rfind("<pre id=\"ispkit-probe\">")
        .unwrap_or_else(|| panic!("{url}: the probe did not report; chromium said:\n{log}"));
    let body = &dom[start + "<pre id=\"ispkit-probe\">".len()..];
    let body = &body[..body.find("</pre>").unwrap()];
    let json = body
        .replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&nbsp;", "\u{a0}")
        .replace("&amp;", "&");
    let probe: Value = serde_json::from_str(&json).unwrap();
    let console = log
        .lines()
        .filter(|l| l.contains(":CONSOLE"))
        .map(str::to_owned)
        .collect();
    std::fs::remove_file(&copy).unwrap();
    Page { probe, console }
}

/// No console message, no error, no request.
fn assert_clean(page: &Page, what: &str) {
    assert_eq!(page.probe["log"], Value::Array(vec![]), "{what}: {page:#?}");
    assert_eq!(
        page.probe["resources"],
        Value::Array(vec![]),
        "{what}: requests other than the page itself"
    );
    assert!(
        page.console.is_empty(),
        "{what}: console: {:#?}",
        page.console
    );
}

/// What a figure must show.
#[derive(Clone, Copy)]
struct Expect<'a> {
    /// Texts that must be drawn (title, axis labels, legend entries).
    texts: &'a [&'a str],
    /// Line series (polylines with a non-empty bounding box; legend keys count too).
    polylines: u64,
    /// Point markers.
    circles: u64,
    /// Legend entries, each of which must lie outside the data.
    legend: &'a [&'a str],
}

/// One figure per `<svg>` of the source, each drawn, with axes, tick labels
/// and the expected texts and series.
fn assert_figures(page: &Page, html: &Path, expect: &[Expect<'_>]) {
    let source = std::fs::read_to_string(html).unwrap();
    let figures = page.figures();
    assert_eq!(figures.len(), source.matches("<svg").count(), "{html:?}");
    assert_eq!(figures.len(), expect.len(), "{html:?}: {figures:#?}");
    for (i, (f, e)) in figures.iter().zip(expect).enumerate() {
        let num = |v: &Value| v.as_f64().unwrap();
        let bbox: Vec<f64> = f["bbox"].as_array().unwrap().iter().map(num).collect();
        let rect: Vec<f64> = f["rect"].as_array().unwrap().iter().map(num).collect();
        assert!(
            bbox[2] > 100.0 && bbox[3] > 100.0,
            "figure {i}: bounding box {bbox:?}"
        );
        assert!(
            rect[0] > 100.0 && rect[1] > 100.0,
            "figure {i}: laid out at {rect:?}"
        );
        // Two axes and the grid.
        assert!(f["lines"].as_u64().unwrap() >= 10, "figure {i}: {f}");
        let texts: Vec<&str> = strings(&f["texts"]);
        for t in e.texts {
            assert!(texts.contains(t), "figure {i}: no text {t:?} in {texts:?}");
        }
        let ticks = texts.iter().filter(|t| t.parse::<f64>().is_ok()).count();
        assert!(ticks >= 4, "figure {i}: tick labels {texts:?}");
        assert!(
            f["polylines"].as_u64().unwrap() >= e.polylines,
            "figure {i}: {f}"
        );
        assert!(
            f["circles"].as_u64().unwrap() >= e.circles,
            "figure {i}: {f}"
        );
        assert_legend_outside(f, e.legend, &format!("{html:?}, figure {i}"));
    }
    assert_tick_formats(page, &format!("{html:?}"));
}

/// A 3 s CB-1 PA-MRAC scenario (the shipped one runs 12 s).
fn short_scenario(dir: &Path) -> PathBuf {
    write_file(dir, "short.toml", &shortened("cb1-pa", "3.0", "1.0"))
}

/// Runs `ispkit report` on the folder `out` and loads its `index.html`,
/// which must render cleanly (`what` names it in failures).
fn rendered_report(browser: &Path, out: &Path, what: &str) -> (PathBuf, Page) {
    ispkit_ok(&["report", arg(out)]);
    let html = out.join("index.html");
    let page = load(browser, &html);
    assert_clean(&page, what);
    (html, page)
}

#[test]
fn the_probe_sees_errors_requests_and_empty_figures() {
    let Some(browser) = chromium() else { return };
    let dir = tempfile::tempdir().unwrap();
    let html = dir.path().join("bad.html");
    std::fs::write(
        &html,
        "<!DOCTYPE html>\n<html><head>\n<title>bad</title></head><body>\n\
         <img src=\"http://example.invalid/a.png\">\n\
         <link rel=\"stylesheet\" href=\"missing.css\">\n\
         <script>console.error('boom'); notDefined();</script>\n\
         <svg width=\"200\" height=\"100\"></svg>\n</body></html>\n",
    )
    .unwrap();
    let page = load(&browser, &html);
    let log = page.probe["log"].to_string();
    for needle in [
        "boom",
        "notDefined",
        "http://example.invalid/a.png (img-src)",
        "style-src",
    ] {
        assert!(log.contains(needle), "{needle} not in {log}");
    }
    assert!(page.console.iter().any(|l| l.contains("boom")), "{page:#?}");
    let figures = page.figures();
    assert_eq!(figures.len(), 1);
    assert_eq!(figures[0]["bbox"][2].as_f64(), Some(0.0), "empty svg");
}

#[test]
fn run_reports_render_in_a_browser() {
    let Some(browser) = chromium() else { return };
    let (_dir, scenario, out) = run_folder(short_scenario, "run");
    ispkit_ok(&campaign(&scenario, "3", &out, &[]));
    let (html, page) = rendered_report(&browser, &out, "run report");
    assert_figures(
        &page,
        &html,
        &[
            Expect {
                texts: &["Isolation per experiment", "experiment", "isolation (%)"],
                polylines: 0,
                // Three experiments and the legend's key: a dot, as drawn.
                circles: 4,
                legend: &["isolation"],
            },
            Expect {
                texts: &[
                    "Experiment 0: turbulence and residual rate",
                    "t (s)",
                    "w (deg/s)",
                    "w1 (deg/s)",
                    "w (carrier)",
                    "w1 (payload)",
                ],
                polylines: 2,
                circles: 0,
                legend: &["w (carrier)", "w1 (payload)"],
            },
            Expect {
                texts: &[
                    "Experiment 0: commands",
                    "u (deg/s)",
                    "v (V)",
                    "u (velocity-loop command)",
                    "v (control voltage)",
                ],
                polylines: 2,
                circles: 0,
                legend: &["u (velocity-loop command)", "v (control voltage)"],
            },
            Expect {
                texts: &[
                    "Experiment 0: MRAC and supervisor",
                    "s0 (1)",
                    "fallback (1)",
                ],
                polylines: 2,
                circles: 0,
                legend: &["s0 (adaptive parameter)", "fallback weight"],
            },
        ],
    );
    // The experiment axis is ticked at whole numbers: the three experiments.
    assert_eq!(x_ticks(&page.figures()[0]), ["0", "1", "2"]);
    // Results first: what the page shows, the isolation, the signals; the
    // scenario folded at the end, the version in the footer.
    let outline = page.outline();
    assert_eq!(
        outline.get(1).map(String::as_str),
        Some("p.about"),
        "{outline:?}"
    );
    assert_eq!(
        page.headings(),
        [
            "Isolation per experiment",
            "Signals of experiment 0",
            "Scenario"
        ]
    );
    assert_eq!(
        &outline[outline.len() - 2..],
        ["details", "footer"],
        "{outline:?}"
    );
    let source = std::fs::read_to_string(&html).unwrap();
    assert!(!source.contains("<p>ispkit "), "a stray version line");
    assert!(source.contains("<footer>Written by ispkit "));
    assert!(source.contains("<details>\n<summary>scenario.toml"));
}

#[test]
fn sweep_reports_render_in_a_browser() {
    let Some(browser) = chromium() else { return };
    let (dir, scenario, out) = run_folder(short_scenario, "sweep");
    ispkit_ok(&sweep(
        &scenario,
        "carrier.yaw.frequency_hz",
        "0.2:1:log3",
        &[
            "--key",
            "carrier.yaw.amplitude",
            "--values",
            "1,3",
            "--out",
            out.to_str().unwrap(),
        ],
    ));
    let (html, page) = rendered_report(&browser, &out, "sweep report");
    assert_eq!(page.outline().get(1).map(String::as_str), Some("p.about"));
    assert_eq!(page.outline().last().map(String::as_str), Some("footer"));
    // The table reads to four significant digits; sweep.csv keeps them all.
    let source = std::fs::read_to_string(&html).unwrap();
    assert!(source.contains("<td>0.4472</td>"), "{source}");
    assert!(!source.contains("0.44721359"));
    let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    assert!(csv.contains("0.44721359"), "{csv}");
    let expect = [Expect {
        texts: &[
            "Isolation by Eq. (1) against carrier.yaw.frequency_hz",
            "carrier.yaw.frequency_hz",
            "isolation (%)",
            "carrier.yaw.amplitude = 1",
            "carrier.yaw.amplitude = 3",
        ],
        // Two curves and their two legend keys.
        polylines: 4,
        circles: 0,
        legend: &["carrier.yaw.amplitude = 1", "carrier.yaw.amplitude = 3"],
    }];
    assert_figures(&page, &html, &expect);
    // The sweep's own SVG, opened on its own.
    let svg_page = dir.path().join("sweep.html");
    let svg = std::fs::read_to_string(out.join("sweep.svg")).unwrap();
    std::fs::write(
        &svg_page,
        format!(
            "<!DOCTYPE html>\n<html><head><title>sweep</title></head><body>{svg}</body></html>\n"
        ),
    )
    .unwrap();
    let page = load(&browser, &svg_page);
    assert_clean(&page, "sweep.svg");
    assert_figures(&page, &svg_page, &expect);
}

#[test]
fn identify_reports_render_in_a_browser() {
    let Some(browser) = chromium() else { return };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("ident");
    let data = ident1_record();
    ispkit_ok(&identify(
        "rigid-body",
        "v",
        "w",
        &[
            "--friction",
            "stribeck",
            "--input-gain",
            "0.6",
            arg(&data),
            "--out",
            arg(&out),
        ],
    ));
    let (html, page) = rendered_report(&browser, &out, "identify report");
    assert_figures(
        &page,
        &html,
        &[
            Expect {
                texts: &[
                    "Identified friction curve with its 95 % band and the record's",
                    "fit",
                    "95 % band",
                    "record, binned",
                    "w (deg/s)",
                    "friction torque (units of v x 0.6)",
                ],
                // The fit and its legend key; the record's bins as dots.
                polylines: 2,
                circles: 10,
                legend: &["95 % band", "fit", "record, binned"],
            },
            Expect {
                texts: &[
                    "Model (segmented(50)) against the measured rate",
                    "measured",
                    "model",
                ],
                polylines: 3,
                circles: 0,
                legend: &["measured", "model"],
            },
            Expect {
                texts: &[
                    "Residuals of the fit",
                    "residual",
                    "model - measured (deg/s)",
                ],
                polylines: 2,
                circles: 0,
                legend: &["residual"],
            },
        ],
    );
    let source = std::fs::read_to_string(&html).unwrap();
    assert!(
        source.contains("<td>coulomb</td>") && source.contains("kind = &quot;rigid-body&quot;")
    );
    assert_eq!(page.outline().get(1).map(String::as_str), Some("p.about"));
    // One readable format: four significant digits, no 16-digit RMSE.
    let rmse = &source[source.find("<p>RMSE ").unwrap()..];
    let rmse = &rmse[..rmse.find(',').unwrap()];
    assert!(rmse.len() <= "<p>RMSE 0.01234".len(), "{rmse}");
}

#[test]
fn the_reproduce_report_renders_in_a_browser() {
    let Some(browser) = chromium() else { return };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("reproduce");
    let scenario = repo().join("scenarios/paper-platform.toml");
    ispkit_ok(&[
        "reproduce",
        "--quick",
        "--scenario",
        scenario.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    let html = out.join("index.html");
    let page = load(&browser, &html);
    assert_clean(&page, "reproduce report");
    let source = std::fs::read_to_string(&html).unwrap();
    let n = source.matches("<svg").count();
    assert!(n >= 4, "{n} figures");
    // Its figures change with the report; each must be drawn with axes,
    // ticks and a series.
    let any = Expect {
        texts: &[],
        polylines: 0,
        circles: 0,
        legend: &[],
    };
    assert_figures(&page, &html, &vec![any; n]);
    let figures = page.figures();
    let titled = |title: &str| {
        figures
            .iter()
            .find(|f| f["texts"].as_array().unwrap().iter().any(|t| t == title))
            .unwrap_or_else(|| panic!("no figure {title:?}"))
    };
    // Isolation per experiment: whole-number ticks from 0 (--quick: three
    // experiments), dots in the legend, the legend beside the data.
    let per = titled("Isolation by Eq. (1) per experiment and controller");
    assert_eq!(x_ticks(per), ["0", "1", "2"]);
    assert!(per["circles"].as_u64().unwrap() >= 4 * 3 + 4, "{per}");
    assert_legend_outside(
        per,
        &["PI", "PI+NFFCS", "PA-MRAC", "RLS-MRAC"],
        "isolation per experiment",
    );
    // The friction fit with the record it was fitted to, and its bands.
    let friction = titled("Identified improved Stribeck friction against the record");
    assert!(friction["circles"].as_u64().unwrap() > 10, "{friction}");
    assert_legend_outside(
        friction,
        &[
            "left: 95 % band",
            "left: fit",
            "left: record, binned",
            "right: record, binned",
        ],
        "friction fit",
    );
    // The caption says what a half-plane is.
    assert!(
        source
            .contains("half-plane of the gimbal angle (left: theta2 &lt;= 0, right: theta2 &gt; 0")
    );
    // The page: what it shows first, then the sections in the paper's order.
    assert_eq!(page.outline().get(1).map(String::as_str), Some("p.about"));
    let headings = page.headings();
    let order = [
        "The sensor chain (the same for every row)",
        "Section II.A: the velocity-loop model",
        "Table I: the general controlled process, Eq. (19)",
        "Section III.D: the tracking simulation (Fig. 4)",
        "Sections II.B and IV: ten experiments per controller (Tables II, III)",
        "Section IV.F: statistics of s0",
    ];
    assert_eq!(headings, order);
    // Paper values with the paper's digits.
    for cell in [
        "<td>23.01</td>",
        "<td>13.40</td>",
        "<td>9.11</td>",
        "<td>9.68</td>",
        "<td>1.36</td>",
        "<td>1.53</td>",
        "<td>0.134</td>",
        "<td>3.8</td>",
    ] {
        assert!(source.contains(cell), "{cell}");
    }
    for bad in ["23.0100", "13.4000", "9.1100", "9.6800"] {
        assert!(!source.contains(bad), "{bad}");
    }
    assert!(
        source.contains("0.0030 / "),
        "s0 max of RLS as the paper prints it"
    );
}
