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

/// Tick labels have the decimals their step needs and no more: no
/// `-0.0`, no `1.0` (issue 19: the friction plot's `-0.0`).
#[test]
#[allow(clippy::float_cmp)] // steps of 1, 2 and 5 times a power of ten are exact
fn tick_labels_have_no_negative_zero_and_no_trailing_zeros() {
    // A friction axis from -4.2 to 4.2 with about 8 ticks: 8.4 / 8 =
    // 1.05, above 1, so a step of 2 and the ticks -4..4.
    let (t, step) = ticks(-4.2, 4.2, 8, false);
    assert_eq!(step, 2.0);
    assert_eq!(t, vec![-4.0, -2.0, 0.0, 2.0, 4.0]);
    let labels: Vec<String> = t.iter().map(|v| tick_label(*v, step, 4.2)).collect();
    assert_eq!(labels, ["-4", "-2", "0", "2", "4"]);
    // A step of 0.05 over [-0.1, 0.1]: two decimals, -0.0 as 0.
    let (t, step) = ticks(-0.1, 0.1, 4, false);
    assert!((step - 0.05).abs() < 1e-15, "{step}");
    let labels: Vec<String> = t.iter().map(|v| tick_label(*v, step, 0.1)).collect();
    assert_eq!(labels, ["-0.1", "-0.05", "0", "0.05", "0.1"]);
    assert_eq!(tick_label(-0.0, 0.5, 3.0), "0");
    assert_eq!(tick_label(-1e-17, 0.5, 3.0), "0");
    assert_eq!(tick_label(2.5, 0.5, 3.0), "2.5");
    // Beyond [1e-3, 1e6) a power of ten, with the digits that tell
    // neighbouring ticks apart.
    assert_eq!(tick_label(2e7, 5e6, 2e7), "2e7");
    assert_eq!(tick_label(2.5e7, 5e6, 2.5e7), "2.5e7");
    assert_eq!(tick_label(4e-5, 2e-5, 1e-4), "4e-5");
    for l in ["2e7", "2.5e7", "4e-5"] {
        assert!(l.parse::<f64>().is_ok());
    }
}

/// An experiment axis is ticked at whole numbers: three experiments
/// 0, 1, 2 are ticked 0, 1, 2 (not 0.0, 0.5, ...).
#[test]
#[allow(clippy::float_cmp)] // whole-number steps are exact
fn integer_axes_tick_whole_numbers() {
    let (t, step) = ticks(-0.5, 2.5, 10, true);
    assert_eq!(step, 1.0);
    assert_eq!(t, vec![0.0, 1.0, 2.0]);
    let (t, step) = ticks(-0.5, 99.5, 10, true);
    assert_eq!(step, 10.0);
    assert_eq!(t.first(), Some(&0.0));
    assert_eq!(t.last(), Some(&90.0));
    let chart = Chart {
        title: "Isolation per experiment".into(),
        x_label: "experiment".into(),
        y_label: "isolation (%)".into(),
        series: vec![Series::points(
            "isolation",
            &[0.0, 1.0, 2.0],
            &[8.1, 8.4, 8.2],
        )],
    };
    let svg = chart.with_integer_x().to_svg(800, 360).unwrap();
    for tick in [">\n0\n</text>", ">\n1\n</text>", ">\n2\n</text>"] {
        assert!(svg.contains(tick), "{tick}");
    }
    assert!(!svg.contains(">\n0.5\n</text>") && !svg.contains(">\n1.0\n</text>"));
    // The legend's key of a dot plot is a dot: three data markers and one key.
    assert_eq!(svg.matches("<circle").count(), 4);
}

/// The legend sits right of the data: every legend text starts right
/// of the plot's right edge (the x of the rightmost tick label area).
#[test]
fn the_legend_is_beside_the_data_and_bands_are_filled() {
    let x: Vec<f64> = (0..50).map(f64::from).collect();
    let lo: Vec<f64> = x.iter().map(|v| v - 1.0).collect();
    let hi: Vec<f64> = x.iter().map(|v| v + 1.0).collect();
    let chart = Chart {
        title: "band".into(),
        x_label: "x".into(),
        y_label: "y".into(),
        series: vec![
            Series::band("95 % band", &x, &lo, &hi),
            Series::line("fit", &x, &x),
            Series::points("data", &x, &x),
        ],
    };
    let svg = chart.to_svg(900, 400).unwrap();
    assert!(svg.contains("<polygon"), "the band is a filled polygon");
    // The legend column is legend_width wide at the right edge.
    let lw = legend_width(&["95 % band", "fit", "data"], 900);
    assert!(lw >= 80);
    let text_x = |name: &str| -> f64 {
        let at = svg.find(&format!(">\n{name}\n</text>")).unwrap();
        let open = svg[..at].rfind("<text").unwrap();
        let tag = &svg[open..at];
        let x = tag.split("x=\"").nth(1).unwrap();
        x[..x.find('"').unwrap()].parse().unwrap()
    };
    for name in ["95 % band", "fit", "data"] {
        assert!(text_x(name) > f64::from(900 - lw), "{name}");
    }
    // Data markers lie left of the legend column.
    for c in svg.match_indices("<circle").map(|(i, _)| &svg[i..]) {
        let cx = c.split("cx=\"").nth(1).unwrap();
        let cx: f64 = cx[..cx.find('"').unwrap()].parse().unwrap();
        let key = cx > f64::from(900 - lw);
        // The one marker in the legend is its key.
        assert!(key || cx < f64::from(900 - lw - 10));
    }
}

/// Stacked panels: each its own y axis, one x axis label at the bottom.
#[test]
fn panels_stack_with_their_own_scales() {
    let t: Vec<f64> = (0..100).map(|i| f64::from(i) * 0.01).collect();
    let w: Vec<f64> = t.iter().map(|v| 3.0 * (v * 6.0).sin()).collect();
    let w1: Vec<f64> = t.iter().map(|v| 0.05 * (v * 6.0).cos()).collect();
    let figure = Figure {
        title: "two panels".into(),
        x_label: "t (s)".into(),
        panels: vec![
            Panel {
                y_label: "w (deg/s)".into(),
                series: vec![Series::line("w", &t, &w)],
            },
            Panel {
                y_label: "w1 (deg/s)".into(),
                series: vec![Series::line("w1", &t, &w1)],
            },
        ],
        integer_x: false,
    };
    let svg = figure.to_svg(900, 500).unwrap();
    assert_eq!(svg.matches(">\nt (s)\n</text>").count(), 1);
    assert!(svg.contains(">\nw (deg/s)\n</text>") && svg.contains(">\nw1 (deg/s)\n</text>"));
    // The lower panel's own scale: ticks of w1 at 0.02 steps.
    assert!(svg.contains(">\n0.04\n</text>"), "w1's own ticks");
    assert!(svg.contains(">\n3\n</text>"), "w's ticks");
}

#[test]
fn axis_labels_take_the_columns_units() {
    let none: Vec<(String, String)> = Vec::new();
    assert_eq!(axis_label(&["t"], &none), "t (s)");
    assert_eq!(axis_label(&["w", "w1"], &none), "w, w1 (deg/s)");
    assert_eq!(axis_label(&["v", "w"], &none), "v (V), w (deg/s)");
    assert_eq!(axis_label(&["load"], &none), "load");
    let given = vec![("load".to_owned(), "N m".to_owned())];
    assert_eq!(axis_label(&["load"], &given), "load (N m)");
    // The user's unit wins over a known one.
    let given = vec![("t".to_owned(), "ms".to_owned())];
    assert_eq!(axis_label(&["t"], &given), "t (ms)");
    assert!(parse_unit("w").is_err() && parse_unit("=V").is_err());
    assert_eq!(parse_unit("w=deg/s").unwrap(), ("w".into(), "deg/s".into()));
}

/// The known units are the units docs/formats.md gives the columns of
/// `experiment-NNNN.csv`.
#[test]
fn the_known_units_are_the_documented_ones() {
    let doc = include_str!("../../../../docs/formats.md");
    let section = &doc[doc.find("### `experiment-NNNN.csv`").unwrap()..];
    let section = &section[..section[4..].find("\n### ").unwrap()];
    let mut seen = 0;
    for line in section.lines().filter(|l| l.starts_with("| `")) {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        let column = cells[1].trim_matches('`');
        let unit = cells[2];
        assert_eq!(unit_of(column, &[]), Some(unit), "{column}");
        seen += 1;
    }
    assert!(seen >= 15, "{seen} columns");
}
