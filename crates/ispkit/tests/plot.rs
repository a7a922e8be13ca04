//! `ispkit plot` to SVG and PNG, as a user runs it.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test helpers: a failure is the test failing

mod common;
use common::*;
use std::path::Path;

/// A log with a sine and a ramp.
fn log(dir: &Path) -> std::path::PathBuf {
    let mut text = String::from("t,w,w1\n");
    for k in 0..2000 {
        let t = f64::from(k) * 1e-3;
        text.push_str(&format!(
            "{t},{},{}\n",
            (std::f64::consts::TAU * 2.0 * t).sin(),
            t - 1.0
        ));
    }
    let p = dir.join("log.csv");
    std::fs::write(&p, text).unwrap();
    p
}

/// RGB pixels of a PNG, with its size.
fn decode(path: &Path) -> (u32, u32, Vec<[u8; 3]>) {
    let decoder = png::Decoder::new(std::fs::File::open(path).unwrap());
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.bit_depth, png::BitDepth::Eight);
    let channels = match info.color_type {
        png::ColorType::Rgb => 3,
        png::ColorType::Rgba => 4,
        other => panic!("unexpected colour type {other:?}"),
    };
    let pixels = buf[..info.buffer_size()]
        .chunks(channels)
        .map(|p| [p[0], p[1], p[2]])
        .collect();
    (info.width, info.height, pixels)
}

#[test]
fn png_figures_have_their_size_series_colours_and_text() {
    let (_dir, csv, out) = run_folder(log, "w.png");
    let o = ispkit_ok(&plot(
        &csv,
        "t",
        "w,w1",
        &["--size", "640x400", "--out", out.to_str().unwrap()],
    ));
    assert!(String::from_utf8_lossy(&o.stderr).contains("wrote"));
    let (w, h, pixels) = decode(&out);
    assert_eq!((w, h), (640, 400));
    assert_eq!(pixels.len(), 640 * 400);
    let count = |c: [u8; 3]| pixels.iter().filter(|p| **p == c).count();
    // The first two series' colours (Okabe-Ito blue and vermillion): each
    // line is hundreds of pixels long and 2 px wide.
    let blue = count([0, 114, 178]);
    let vermillion = count([213, 94, 0]);
    assert!(blue > 500, "blue pixels: {blue}");
    assert!(vermillion > 500, "vermillion pixels: {vermillion}");
    // Mostly white background, not blank, not filled.
    let white = count([255, 255, 255]);
    assert!(
        white > pixels.len() / 2 && white < pixels.len() - 2000,
        "{white}"
    );
    // Text was drawn with the built-in font: dark pixels in the title band
    // (top 30 rows, where no axis or series is).
    let title_ink = pixels[..640 * 30]
        .iter()
        .filter(|p| p.iter().all(|c| *c < 100))
        .count();
    assert!(title_ink > 50, "title pixels: {title_ink}");
}

#[test]
fn svg_is_the_default_and_other_extensions_are_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let csv = log(dir.path());
    ispkit_ok(&plot(&csv, "t", "w", &[]));
    let svg = std::fs::read_to_string(dir.path().join("log.svg")).unwrap();
    assert!(
        svg.starts_with("<svg") && svg.contains("<polyline") && svg.contains(">\nt (s)\n</text>")
    );
    let bad = dir.path().join("w.jpg");
    let err = ispkit_fails(&plot(&csv, "t", "w", &["--out", bad.to_str().unwrap()]), 2);
    assert!(err.contains(".svg or a .png"));
    ispkit_fails(&plot(&csv, "t", "w", &["--size", "10x10"]), 2);
}

/// A column spanning ±9e307 (whose width overflows to infinity) plots, in
/// SVG and in PNG, and a sweep over such values writes its figure (issue 13,
/// item 8; these looped forever laying out the ticks).
#[test]
fn columns_spanning_nearly_the_whole_f64_range_plot() {
    let dir = tempfile::tempdir().unwrap();
    let q = dir.path().join("q.csv");
    std::fs::write(&q, "a,b\n1,-9e307\n2,9e307\n").unwrap();
    for ext in ["svg", "png"] {
        let out = dir.path().join(format!("q.{ext}"));
        ispkit_ok(&plot(&q, "b", "b,a", &["--out", out.to_str().unwrap()]));
        assert!(std::fs::metadata(&out).unwrap().len() > 0);
    }
    let svg = std::fs::read_to_string(dir.path().join("q.svg")).unwrap();
    assert!(svg.starts_with("<svg"));

    let s = write_file(
        dir.path(),
        "short.toml",
        &shortened("cb1-pa", "0.5", "0.25"),
    );
    let sweep = dir.path().join("sweep");
    ispkit_ok(&[
        "sweep",
        s.to_str().unwrap(),
        "--key",
        "carrier.yaw.phase_deg",
        "--values=-9e307,9e307",
        "--experiments",
        "1",
        "--out",
        sweep.to_str().unwrap(),
    ]);
    let svg = std::fs::read_to_string(sweep.join("sweep.svg")).unwrap();
    assert!(svg.starts_with("<svg"));
}

/// `--y w --y w1`: two panels, each on its own scale, the columns' units on
/// the axes (issue 19: w1, about 1/60 of w, was a flat line beside it).
#[test]
fn each_y_is_a_panel_with_its_units() {
    let (dir, csv, two) = run_folder(log, "two.svg");
    ispkit_ok(&plot(
        &csv,
        "t",
        "w",
        &["--y", "w1", "--out", two.to_str().unwrap()],
    ));
    let svg = std::fs::read_to_string(&two).unwrap();
    for label in [">\nw (deg/s)\n</text>", ">\nw1 (deg/s)\n</text>"] {
        assert_eq!(svg.matches(label).count(), 1, "{label}");
    }
    // One shared x axis, labelled once.
    assert_eq!(svg.matches(">\nt (s)\n</text>").count(), 1);
    // w1 = t - 1 over [0, 2) has its own ticks: -1 to 1 by 0.5 (w, a sine
    // of amplitude 1, too); both panels' ticks read without trailing zeros.
    assert!(svg.contains(">\n0.5\n</text>") && !svg.contains(">\n0.50\n</text>"));
    assert!(!svg.contains(">\n-0\n</text>") && !svg.contains(">\n-0.0\n</text>"));
    // One comma list is one panel, with the unit the columns share.
    let one = dir.path().join("one.svg");
    ispkit_ok(&plot(
        &csv,
        "t",
        "w,w1",
        &["--unit", "t=ms", "--out", one.to_str().unwrap()],
    ));
    let svg = std::fs::read_to_string(&one).unwrap();
    assert!(svg.contains(">\nw, w1 (deg/s)\n</text>"));
    assert!(svg.contains(">\nt (ms)\n</text>"), "--unit names the unit");
    // A bad --unit is bad input.
    let err = ispkit_fails(&plot(&csv, "t", "w", &["--unit", "t"]), 2);
    assert!(err.contains("COLUMN=UNIT"));
}
