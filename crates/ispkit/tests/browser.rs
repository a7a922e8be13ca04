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
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use serde_json::Value;

const PROBE: &str = include_str!("browser/probe.js");

/// Everything but inline styles and scripts is refused, and reported.
const POLICY: &str = "default-src 'none'; style-src 'unsafe-inline'; script-src 'unsafe-inline'";

fn ispkit(args: &[&str]) -> Output {
    let out = Command::new(env!("CARGO_BIN_EXE_ispkit"))
        .args(args)
        .output()
        .expect("the ispkit binary runs");
    assert!(
        out.status.success(),
        "ispkit {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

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
        let texts: Vec<&str> = f["texts"]
            .as_array()
            .unwrap()
            .iter()
            .map(|t| t.as_str().unwrap())
            .collect();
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
    }
}

/// A 3 s CB-1 PA-MRAC scenario (the shipped one runs 12 s).
fn short_scenario(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(repo().join("scenarios/cb1-pa.toml"))
        .unwrap()
        .replace("duration = 12.0", "duration = 3.0")
        .replace("settle = 6.0", "settle = 1.0");
    let path = dir.join("short.toml");
    std::fs::write(&path, text).unwrap();
    path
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
    let dir = tempfile::tempdir().unwrap();
    let scenario = short_scenario(dir.path());
    let out = dir.path().join("run");
    ispkit(&[
        "run",
        scenario.to_str().unwrap(),
        "--experiments",
        "3",
        "--out",
        out.to_str().unwrap(),
    ]);
    ispkit(&["report", out.to_str().unwrap()]);
    let html = out.join("index.html");
    let page = load(&browser, &html);
    assert_clean(&page, "run report");
    assert_figures(
        &page,
        &html,
        &[
            Expect {
                texts: &["Isolation per experiment", "experiment", "isolation (%)"],
                polylines: 0,
                circles: 3,
            },
            Expect {
                texts: &[
                    "Experiment 0: turbulence and residual rate",
                    "t (s)",
                    "rate (deg/s)",
                    "w (carrier)",
                    "w1 (payload)",
                ],
                polylines: 2,
                circles: 0,
            },
        ],
    );
}

#[test]
fn sweep_reports_render_in_a_browser() {
    let Some(browser) = chromium() else { return };
    let dir = tempfile::tempdir().unwrap();
    let scenario = short_scenario(dir.path());
    let out = dir.path().join("sweep");
    ispkit(&[
        "sweep",
        scenario.to_str().unwrap(),
        "--key",
        "carrier.yaw.frequency_hz",
        "--values",
        "0.2:1:log3",
        "--key",
        "carrier.yaw.amplitude",
        "--values",
        "1,3",
        "--out",
        out.to_str().unwrap(),
    ]);
    ispkit(&["report", out.to_str().unwrap()]);
    let html = out.join("index.html");
    let page = load(&browser, &html);
    assert_clean(&page, "sweep report");
    let expect = [Expect {
        texts: &[
            "Isolation (Eq. 1) against carrier.yaw.frequency_hz",
            "carrier.yaw.frequency_hz",
            "isolation (%)",
            "carrier.yaw.amplitude = 1",
            "carrier.yaw.amplitude = 3",
        ],
        // Two curves and their two legend keys.
        polylines: 4,
        circles: 0,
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
    let data = repo().join("crates/ispkit-ident/data/ident1.csv");
    ispkit(&[
        "identify",
        "--model",
        "rigid-body",
        "--friction",
        "stribeck",
        "--input",
        "v",
        "--input-gain",
        "0.6",
        "--output",
        "w",
        data.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    ispkit(&["report", out.to_str().unwrap()]);
    let html = out.join("index.html");
    let page = load(&browser, &html);
    assert_clean(&page, "identify report");
    assert_figures(
        &page,
        &html,
        &[
            Expect {
                texts: &[
                    "Identified friction curve with its 95 % band",
                    "fit",
                    "95 % low",
                ],
                polylines: 4,
                circles: 0,
            },
            Expect {
                texts: &[
                    "Model (segmented(50)) against the measured rate",
                    "measured",
                    "model",
                ],
                polylines: 3,
                circles: 0,
            },
            Expect {
                texts: &["Residuals of the fit", "residual"],
                polylines: 2,
                circles: 0,
            },
        ],
    );
    let source = std::fs::read_to_string(&html).unwrap();
    assert!(
        source.contains("<td>coulomb</td>") && source.contains("kind = &quot;rigid-body&quot;")
    );
}

#[test]
fn the_reproduce_report_renders_in_a_browser() {
    let Some(browser) = chromium() else { return };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("reproduce");
    let scenario = repo().join("scenarios/paper-platform.toml");
    ispkit(&[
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
    };
    assert_figures(&page, &html, &vec![any; n]);
}
