//! Unit tests of the plotting layer (layout, decimation, ranges, determinism).

use super::*;

fn ramp(n: usize, dt: f64) -> Vec<f64> {
    (0..n).map(|i| i as f64 * dt).collect()
}

/// Checks that every tag is closed in order (a small well-formedness check) and returns
/// the text contents of all `<text>` elements.
fn check_xmlish(svg: &str) -> Vec<String> {
    assert!(svg.starts_with("<svg"), "does not start with <svg");
    let mut stack: Vec<String> = Vec::new();
    let mut texts = Vec::new();
    let mut rest = svg;
    while let Some(open) = rest.find('<') {
        let between = &rest[..open];
        if stack.last().map(String::as_str) == Some("text") {
            texts.push(between.trim().to_string());
        }
        let close = rest[open..].find('>').expect("unterminated tag") + open;
        let tag = &rest[open + 1..close];
        assert!(!tag.contains('<'), "'<' inside a tag: {tag}");
        assert!(
            !tag.contains("NaN") && !tag.contains("inf"),
            "non-finite number written: {tag}"
        );
        if let Some(name) = tag.strip_prefix('/') {
            assert_eq!(
                stack.pop().as_deref(),
                Some(name.trim()),
                "mismatched </{name}>"
            );
        } else if !tag.ends_with('/') {
            stack.push(tag.split_whitespace().next().unwrap_or("").to_string());
        }
        rest = &rest[close + 1..];
    }
    assert!(stack.is_empty(), "unclosed tags: {stack:?}");
    texts
}

fn count(svg: &str, pat: &str) -> usize {
    svg.matches(pat).count()
}

fn sample_fig<'a>(t: &'a [f64], y: &'a [f64], lo: &'a [f64], hi: &'a [f64]) -> Figure<'a> {
    Figure::new("Run 3 & checks <OE>")
        .panel(
            Panel::new("Angle of attack", "t / s", "alpha / deg")
                .band(Band::new("tolerance ±0.5 deg", t, lo, hi))
                .series(Series::solid("measured", t, y))
                .series(Series::dashed("model", t, lo))
                .vline(1.5, "omega_high"),
        )
        .panel(
            Panel::new("Pitch rate", "t / s", "q / deg/s").series(Series::solid(
                "q measured",
                t,
                hi,
            )),
        )
}

#[test]
fn labels_legend_and_structure_present() {
    let t = ramp(200, 0.02);
    let y: Vec<f64> = t.iter().map(|t| (3.0 * t).sin()).collect();
    let lo: Vec<f64> = y.iter().map(|v| v - 0.5).collect();
    let hi: Vec<f64> = y.iter().map(|v| v + 0.5).collect();
    let svg = render_svg(&sample_fig(&t, &y, &lo, &hi)).unwrap();
    let texts = check_xmlish(&svg);
    for want in [
        "Run 3 &amp; checks &lt;OE&gt;",
        "Angle of attack",
        "Pitch rate",
        "t / s",
        "alpha / deg",
        "q / deg/s",
        "measured",
        "model",
        "q measured",
        "tolerance ±0.5 deg",
        "omega_high",
    ] {
        assert!(
            texts.iter().any(|s| s == want),
            "missing text '{want}' in {texts:?}"
        );
    }
    // One filled polygon for the band, and the legend swatch for it.
    assert_eq!(count(&svg, "<polygon"), 1);
    assert!(svg.contains("fill-opacity") || svg.contains("opacity=\"0.22\""));
    // Sizes: two panels of 320 px plus the 40 px title.
    assert!(svg.starts_with("<svg width=\"960\" height=\"680\""));
}

#[test]
fn byte_identical_on_two_renders() {
    let t = ramp(5000, 0.01);
    let y: Vec<f64> = t
        .iter()
        .map(|t| (t * 1.7).sin() + 0.1 * (t * 37.0).cos())
        .collect();
    let lo: Vec<f64> = y.iter().map(|v| v - 0.2).collect();
    let hi: Vec<f64> = y.iter().map(|v| v + 0.2).collect();
    let a = render_svg(&sample_fig(&t, &y, &lo, &hi)).unwrap();
    let b = render_svg(&sample_fig(&t, &y, &lo, &hi)).unwrap();
    assert_eq!(a, b);
}

#[test]
fn nan_and_inf_are_skipped_as_gaps() {
    let t = ramp(30, 0.1);
    let mut y: Vec<f64> = t.iter().map(|t| t * t).collect();
    y[10] = f64::NAN;
    y[20] = f64::INFINITY;
    let mut x = t.clone();
    x[25] = f64::NEG_INFINITY;
    let fig =
        Figure::new("").panel(Panel::new("p", "t / s", "y / m").series(Series::solid("y", &x, &y)));
    let svg = render_svg(&fig).unwrap();
    check_xmlish(&svg);
    // Runs 0..10, 11..20, 21..25, 26..30: four separate lines (a gap at each bad point).
    let lines: Vec<&str> = svg
        .lines()
        .filter(|l| l.contains("stroke=\"#0072B2\""))
        .collect();
    assert_eq!(lines.len(), 4 + 1, "4 runs + 1 legend sample: {lines:?}");
    // The same figure without the bad points has one line.
    let fig2 =
        Figure::new("").panel(Panel::new("p", "t / s", "y / m").series(Series::solid("y", &t, &t)));
    let svg2 = render_svg(&fig2).unwrap();
    assert_eq!(
        svg2.lines()
            .filter(|l| l.contains("stroke=\"#0072B2\""))
            .count(),
        2
    );
}

#[test]
fn log_axis_has_decade_labels_and_skips_nonpositive() {
    let w: Vec<f64> = (0..100)
        .map(|i| 10f64.powf(-1.0 + 3.0 * i as f64 / 99.0))
        .collect();
    let mut wx = w.clone();
    wx[0] = 0.0;
    wx[1] = -1.0;
    let m: Vec<f64> = w.iter().map(|w| -20.0 * w.log10()).collect();
    let fig = Figure::new("Bode").panel(
        Panel::new("q/de", "omega / rad/s", "|H| / dB")
            .log_x(true)
            .series(Series::solid("estimate", &wx, &m))
            .vline(-3.0, "not drawn")
            .vline(6.3, "omega_high = 6.3 rad/s"),
    );
    let svg = render_svg(&fig).unwrap();
    let texts = check_xmlish(&svg);
    for dec in ["0.1", "1", "10", "100"] {
        assert!(
            texts.iter().any(|s| s == dec),
            "decade label {dec} missing: {texts:?}"
        );
    }
    assert!(texts.iter().any(|s| s == "omega_high = 6.3 rad/s"));
    assert!(!texts.iter().any(|s| s == "not drawn"));
    // Log spacing: the tick labels 0.1, 1, 10, 100 are equally spaced in x.
    let xs: Vec<i32> = ["0.1", "1", "10", "100"]
        .iter()
        .map(|d| {
            let line = svg
                .lines()
                .zip(svg.lines().skip(1))
                .find(|(l, n)| n.trim() == *d && l.contains("text-anchor=\"middle\""))
                .unwrap()
                .0;
            let v = line
                .split("x=\"")
                .nth(1)
                .unwrap()
                .split('"')
                .next()
                .unwrap();
            v.parse().unwrap()
        })
        .collect();
    let d1 = xs[1] - xs[0];
    assert!(d1 > 50);
    assert!(
        (xs[2] - xs[1] - d1).abs() <= 1 && (xs[3] - xs[2] - d1).abs() <= 1,
        "{xs:?}"
    );
}

#[test]
fn log_axis_key_points() {
    let one = LogAxis { lo: 1.0, hi: 10.0 };
    assert_eq!(
        one.key_points(BoldPointsHint(10)),
        vec![1.0, 2.0, 5.0, 10.0]
    );
    let four = LogAxis { lo: 1e-2, hi: 1e2 };
    assert_eq!(
        four.key_points(BoldPointsHint(10)),
        vec![0.01, 0.1, 1.0, 10.0, 100.0]
    );
    let many = LogAxis {
        lo: 1e-10,
        hi: 1e10,
    };
    let k = many.key_points(BoldPointsHint(10));
    assert!(k.len() <= 11 && k.contains(&1.0), "{k:?}");
    assert_eq!(one.map(&1.0, (0, 100)), 0);
    assert_eq!(one.map(&10.0, (0, 100)), 100);
    assert_eq!(one.map(&10f64.sqrt(), (0, 100)), 50);
}

/// A bold-only hint (plotters' `BoldPoints` is not constructible from outside here).
struct BoldPointsHint(usize);
impl KeyPointHint for BoldPointsHint {
    fn max_num_points(&self) -> usize {
        self.0
    }
    fn weight(&self) -> plotters::coord::ranged1d::KeyPointWeight {
        plotters::coord::ranged1d::KeyPointWeight::Bold
    }
}

#[test]
fn empty_inputs() {
    assert!(matches!(
        render_svg(&Figure::new("none")),
        Err(PlotError::NoPanels(_))
    ));
    let nan = [f64::NAN; 3];
    let empty: [f64; 0] = [];
    let fig = Figure::new("blank")
        .panel(Panel::new("nothing", "t / s", "y / m"))
        .panel(Panel::new("all NaN", "t / s", "y / m").series(Series::solid("nan", &nan, &nan)))
        .panel(
            Panel::new("empty", "t / s", "y / m")
                .series(Series::solid("e", &empty, &empty))
                .vline(1.0, "m"),
        );
    let svg = render_svg(&fig).unwrap();
    let texts = check_xmlish(&svg);
    assert_eq!(
        texts.iter().filter(|s| *s == "no plottable data").count(),
        3
    );
}

#[test]
fn bad_lengths_and_sizes_are_errors() {
    let a = [1.0, 2.0, 3.0];
    let b = [1.0, 2.0];
    let fig = Figure::new("f").panel(Panel::new("p", "x", "y").series(Series::solid("s", &a, &b)));
    let e = render_svg(&fig).unwrap_err();
    assert!(
        e.to_string().contains("series 0 ('s')")
            && e.to_string().contains("x has 3 points but y has 2"),
        "{e}"
    );
    let fig = Figure::new("f").panel(Panel::new("p", "x", "y").band(Band::new("b", &a, &a, &b)));
    assert!(matches!(
        render_svg(&fig),
        Err(PlotError::LengthMismatch { .. })
    ));
    let fig = Figure::new("f")
        .panel(Panel::new("p", "x", "y"))
        .size(10, 300);
    assert!(matches!(render_svg(&fig), Err(PlotError::BadSize { .. })));
    let fig = Figure::new("f")
        .panel(Panel::new("p", "x", "y"))
        .size(800, u32::MAX);
    assert!(matches!(render_svg(&fig), Err(PlotError::BadSize { .. })));
}

#[test]
fn constant_and_single_point_series_are_drawable() {
    let t = ramp(50, 0.1);
    let c = vec![-2.5; 50];
    let z = vec![0.0; 50];
    let one = [3.0];
    for y in [&c, &z] {
        let fig = Figure::new("")
            .panel(Panel::new("p", "t / s", "y / m").series(Series::solid("c", &t, y)));
        let svg = render_svg(&fig).unwrap();
        let texts = check_xmlish(&svg);
        // The constant value is inside the axis with ticks on both sides of it.
        let ticks: Vec<f64> = texts.iter().filter_map(|s| s.parse::<f64>().ok()).collect();
        assert!(
            ticks.iter().any(|v| *v < y[0]) && ticks.iter().any(|v| *v > y[0]),
            "{ticks:?}"
        );
        assert!(svg.contains("<polyline"));
    }
    let fig = Figure::new("")
        .panel(Panel::new("p", "x / m", "y / m").series(Series::solid("one", &one, &one)));
    let svg = render_svg(&fig).unwrap();
    check_xmlish(&svg);
    assert!(svg.contains("<circle"));
}

#[test]
fn extreme_values_do_not_panic() {
    let t = ramp(10, 1.0);
    let cases: Vec<Vec<f64>> = vec![
        vec![1e140, -1e140, 0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0],
        vec![
            f64::MAX,
            f64::MIN,
            f64::MIN_POSITIVE,
            1e-300,
            0.0,
            5e-324,
            1.0,
            1.0,
            1.0,
            1.0,
        ],
        vec![
            1.0 + 1e-15,
            1.0,
            1.0 - 1e-15,
            1.0,
            1.0,
            1.0,
            1.0,
            1.0,
            1.0,
            1.0,
        ],
        vec![
            1e-300, 2e-300, 3e-300, 4e-300, 5e-300, 6e-300, 7e-300, 8e-300, 9e-300, 1e-299,
        ],
    ];
    for y in &cases {
        for log_x in [false, true] {
            let fig = Figure::new("x").panel(
                Panel::new("p", "x", "y")
                    .log_x(log_x)
                    .series(Series::solid("s", y, y))
                    .series(Series::solid("t", &t, y)),
            );
            let svg = render_svg(&fig).unwrap();
            check_xmlish(&svg);
        }
    }
}

#[test]
fn decimation_keeps_extremes_and_bounds_points() {
    let n = 5000;
    let t = ramp(n, 0.01);
    let mut y: Vec<f64> = t.iter().map(|t| t.sin()).collect();
    y[2345] = 40.0;
    y[3001] = -40.0;
    let run: Vec<(f64, f64)> = t.iter().copied().zip(y.iter().copied()).collect();
    let chunk = bucket_size(n, 800);
    assert!(chunk > 1);
    let d = decimate_line(&run, chunk);
    assert!(
        d.len() <= 2 * n.div_ceil(chunk) + 2 && d.len() < 4000,
        "{}",
        d.len()
    );
    assert!(d.contains(&run[2345]) && d.contains(&run[3001]));
    assert_eq!(d.first(), run.first());
    assert_eq!(d.last(), run.last());
    assert!(d.windows(2).all(|w| w[0].0 < w[1].0), "order kept");
    // Small series are untouched.
    assert_eq!(bucket_size(4000, 800), 1);
    // The rendered y axis still covers the spikes.
    let fig =
        Figure::new("").panel(Panel::new("p", "t / s", "y / m").series(Series::solid("y", &t, &y)));
    let texts = check_xmlish(&render_svg(&fig).unwrap());
    let ticks: Vec<f64> = texts.iter().filter_map(|s| s.parse::<f64>().ok()).collect();
    assert!(
        ticks.iter().any(|v| *v >= 30.0) && ticks.iter().any(|v| *v <= -30.0),
        "{ticks:?}"
    );
    // Bands: per bucket the outer envelope.
    let band: Vec<(f64, f64, f64)> = run.iter().map(|&(x, v)| (x, v - 1.0, v + 1.0)).collect();
    let db = decimate_band(&band, chunk);
    assert!(db.iter().any(|p| p.2 == 41.0) && db.iter().any(|p| p.1 == -41.0));
}

#[test]
fn tick_formatting() {
    assert_eq!(fmt_linear(0.30000000000000004, 0.0, 1.0), "0.3");
    assert_eq!(fmt_linear(-1e-17, -1.0, 1.0), "0");
    assert_eq!(fmt_linear(2.0, 0.0, 10.0), "2");
    assert_eq!(fmt_linear(3.5e6, 3e6, 3.5e6), "3.5e6");
    assert_eq!(fmt_linear(5e-6, -1e-5, 1e-5), "5e-6");
    assert_eq!(fmt_linear(1.0002, 1.0, 1.001), "1.0002");
    assert_eq!(fmt_log(0.1), "0.1");
    assert_eq!(fmt_log(100.0), "100");
    assert_eq!(fmt_log(1e-5), "1e-5");
    assert_eq!(fmt_log(1e6), "1e6");
}

#[test]
fn long_legend_labels_are_shortened() {
    let t = ramp(10, 1.0);
    let long = "x".repeat(300);
    let fig = Figure::new("").panel(Panel::new("p", "t / s", "y").series(Series::solid(
        long.clone(),
        &t,
        &t,
    )));
    let svg = render_svg(&fig).unwrap();
    let texts = check_xmlish(&svg);
    assert!(texts
        .iter()
        .any(|s| s.ends_with('…') && s.chars().count() < 60));
}

#[test]
fn an_svg_output_file_holds_the_rendered_document() {
    let t = ramp(10, 1.0);
    let fig =
        Figure::new("w").panel(Panel::new("p", "t / s", "y").series(Series::solid("s", &t, &t)));
    let f = crate::OutputFile::svg("f.svg", &fig).unwrap();
    assert_eq!(f.path, std::path::PathBuf::from("f.svg"));
    assert_eq!(f.bytes, render_svg(&fig).unwrap().into_bytes());
}

#[test]
fn categories_label_their_ticks_by_name_and_fix_the_x_range_around_them() {
    let x = [0.0, 0.0, f64::NAN, 2.0, 2.0];
    let y = [0.5, 1.5, f64::NAN, -1.2, -0.8];
    let fig = Figure::new("estimates").panel(
        Panel::new("equation M", "parameter", "estimate / |estimate|")
            .categories(["M_alpha", "M_q", "a_very_long_parameter_name"])
            .series(Series::solid("bars", &x, &y)),
    );
    let svg = render_svg(&fig).unwrap();
    let texts = check_xmlish(&svg);
    // Three slots of about 250 px: the long name fits its slot and is written whole.
    for want in ["M_alpha", "M_q", "a_very_long_parameter_name"] {
        assert!(texts.iter().any(|t| t == want), "{want} not in {texts:?}");
    }
    // Only the categories label the x axis: no numeric x tick such as "2" (the y axis
    // ends below 2).
    assert!(!texts.iter().any(|t| t == "2" || t == "2.0"), "{texts:?}");
    assert_eq!(texts.iter().filter(|t| t.as_str() == "M_q").count(), 1);
}

/// `(font-size, bold, content)` of every `<text>` of `svg`.
fn text_fonts(svg: &str) -> Vec<(f64, bool, String)> {
    let mut out = Vec::new();
    let mut rest = svg;
    while let Some(k) = rest.find("<text") {
        let open_end = k + rest[k..].find('>').unwrap();
        let tag = &rest[k..open_end];
        let close = open_end + rest[open_end..].find("</text>").unwrap();
        let fs_at = tag.find("font-size=\"").unwrap() + 11;
        let fs: f64 = tag[fs_at..fs_at + tag[fs_at..].find('"').unwrap()]
            .parse()
            .unwrap();
        out.push((
            fs,
            tag.contains("font-weight=\"bold\""),
            rest[open_end + 1..close].trim().to_string(),
        ));
        rest = &rest[close..];
    }
    out
}

#[test]
fn text_width_is_the_embedded_fonts_advance_sum() {
    // DejaVu Sans: the space advances 651 of 2048 units, "M" 1767, at 2048 px one unit each.
    assert!((text_width(" ", 2048.0, false) - 651.0).abs() < 1e-9);
    assert!((text_width("M", 2048.0, false) - 1767.0).abs() < 1e-9);
    // Linear in the size, wider in bold, proportional (an "i" is narrower than an "M").
    let w = text_width("pitch rate / deg/s", 16.0, false);
    assert!((text_width("pitch rate / deg/s", 32.0, false) - 2.0 * w).abs() < 1e-9);
    assert!(text_width("pitch rate / deg/s", 16.0, true) > w);
    assert!(text_width("iiii", 16.0, false) < 0.5 * text_width("MMMM", 16.0, false));
    assert_eq!(text_width("", 16.0, false), 0.0);
}

#[test]
fn fit_text_keeps_what_fits_and_ellipsises_the_rest_by_measurement() {
    assert_eq!(fit_text("short", 16.0, false, 100.0), "short");
    let long = "a rather long panel title that cannot fit";
    let fitted = fit_text(long, 16.0, false, 120.0);
    assert!(
        fitted.ends_with('…') && fitted.len() < long.len(),
        "{fitted}"
    );
    assert!(text_width(&fitted, 16.0, false) <= 120.0);
    // The longest such prefix: one more character would not fit.
    let kept = fitted.trim_end_matches('…');
    let next = &long[..kept.len() + 1];
    assert!(text_width(&format!("{next}…"), 16.0, false) > 120.0 || next.ends_with(' '));
    // Nothing fits: the ellipsis alone, no panic.
    assert_eq!(fit_text(long, 16.0, false, 0.0), "…");
}

#[test]
fn a_long_figure_title_is_shortened_to_the_canvas_by_measurement() {
    let t = ramp(10, 1.0);
    let title = "row07: 0.1-2.0 rad/s logarithmic sweep of 3 deg for 60 s in a 90 s record, seed 12345, CCAR-60 validation";
    let fig = Figure::new(title)
        .size(480, 240)
        .panel(Panel::new("p", "t / s", "y").series(Series::solid("s", &t, &t)));
    let svg = render_svg(&fig).unwrap();
    let (fs, bold, shown) = text_fonts(&svg)
        .into_iter()
        .find(|(_, b, c)| *b && c.starts_with("row07"))
        .expect("title");
    assert!(bold && shown.ends_with('…'), "{shown}");
    // In drawing units (4 per pixel): at most the 480 px canvas less 12 px each side.
    let w = text_width(&shown, fs, true);
    assert!(w <= 4.0 * (480.0 - 24.0), "{w}");
    assert!(
        w > 4.0 * 300.0,
        "shortened far more than needed: {shown} ({w})"
    );
}

#[test]
fn every_text_names_the_embedded_family_with_a_generic_fallback() {
    let t = ramp(10, 1.0);
    let fig =
        Figure::new("w").panel(Panel::new("p", "t / s", "y").series(Series::solid("s", &t, &t)));
    let svg = render_svg(&fig).unwrap();
    let n = count(&svg, "<text");
    assert!(n > 5);
    assert_eq!(count(&svg, "font-family=\"DejaVu Sans, sans-serif\""), n);
}

#[test]
fn lines_are_drawn_with_sub_pixel_coordinates_shown_at_the_nominal_size() {
    let t = ramp(500, 0.02);
    let y: Vec<f64> = t.iter().map(|t| (1.3 * t).sin()).collect();
    let fig = Figure::new("sub-pixel")
        .panel(Panel::new("p", "t / s", "y").series(Series::solid("s", &t, &y)));
    let svg = render_svg(&fig).unwrap();
    assert!(
        svg.starts_with("<svg width=\"960\" height=\"360\" viewBox=\"0 0 3840 1440\""),
        "{:.120}",
        svg
    );
    // The data line's points: most are not on whole displayed pixels (multiples of 4).
    let pts = svg
        .split("<polyline")
        .skip(1)
        .map(|p| {
            let p = &p[p.find("points=\"").unwrap() + 8..];
            &p[..p.find('"').unwrap()]
        })
        .max_by_key(|p| p.len())
        .unwrap();
    let ys: Vec<i64> = pts
        .split_whitespace()
        .map(|p| p.split(',').nth(1).unwrap().parse().unwrap())
        .collect();
    assert!(ys.len() > 400);
    let off_grid = ys.iter().filter(|y| *y % 4 != 0).count();
    assert!(off_grid > ys.len() / 2, "{off_grid} of {}", ys.len());
}

#[test]
fn a_marker_is_a_red_ring_with_its_label_inside_the_plot() {
    let t = ramp(100, 0.1);
    let y: Vec<f64> = t.iter().map(|t| t.sin()).collect();
    // At the right edge: the label goes left of the ring and stays inside the canvas.
    let fig = Figure::new("m").panel(
        Panel::new("p", "t / s", "y")
            .series(Series::solid("s", &t, &y))
            .marker(
                9.9,
                9.9f64.sin(),
                "fails: |error| 2.31 > 1.5 deg/s at t = 9.9 s",
            )
            .marker(f64::NAN, 0.0, "never drawn"),
    );
    let svg = render_svg(&fig).unwrap();
    let texts = check_xmlish(&svg);
    assert!(
        texts
            .iter()
            .any(|s| s == "fails: |error| 2.31 &gt; 1.5 deg/s at t = 9.9 s"),
        "{texts:?}"
    );
    assert!(!texts.iter().any(|s| s == "never drawn"));
    assert_eq!(count(&svg, "stroke=\"#C80000\""), 1, "one ring");
    let k = svg.find("fails:").unwrap();
    let tag = &svg[svg[..k].rfind("<text").unwrap()..k];
    assert!(tag.contains("text-anchor=\"end\""), "{tag}");
}
