//! SVG plots (plotters, no system fonts).
//!
//! A small, generic plotting layer: it takes data (no physics) and returns an SVG document.
//! A [`Figure`] is a title over panels stacked vertically; each [`Panel`] has labelled axes
//! (pass units in the labels, e.g. `"t / s"`, `"alpha / deg"`), line [`Series`], shaded
//! tolerance [`Band`]s, labelled vertical markers, an optional logarithmic x axis, and a
//! legend in a column to the right of the plot (the same width in every panel, so that stacked
//! panels share their x-axis alignment).
//!
//! Text is written as plain SVG `<text>` elements (font family `sans-serif`); no font files are
//! read, so rendering never fails for lack of fonts.
//!
//! Data handling, documented so that a plot can be read without the code:
//! - non-finite points (NaN, ±inf), points with |value| > 1e150, and on a log axis points with
//!   x <= 0 (or below 1e-150) are skipped; a skipped point breaks the line (a visible gap, never a false bridge);
//! - a series with more than 4000 plottable points is decimated deterministically: its points
//!   are cut into consecutive buckets of about one pixel column each and, per bucket, the
//!   minimum and the maximum (in their original order) are kept, with the first and last points
//!   always kept; bands keep per bucket the lowest lower and the highest upper bound;
//! - the y range covers all series, bands with a 5 % margin; a constant series is centred in a
//!   range of ±10 % of its value (±1 around zero); the x range is the data range (log axis:
//!   widened to whole decades); vertical markers are included in the x range;
//! - a panel with nothing plottable is drawn blank (axes over [0, 1], the note "no plottable
//!   data"); a figure with no panels, x/y/bound slices of different lengths, or an absurd size is
//!   an error ([`PlotError`]);
//! - the output is deterministic: the same figure gives a byte-identical SVG.
//!
//! ```
//! use aeroid::plot::{render_svg, Figure, Panel, Series};
//! let t: Vec<f64> = (0..100).map(|i| i as f64 * 0.1).collect();
//! let alpha: Vec<f64> = t.iter().map(|t| 2.0 + t.sin()).collect();
//! let fig = Figure::new("Example")
//!     .panel(Panel::new("Angle of attack", "t / s", "alpha / deg").series(Series::solid("measured", &t, &alpha)));
//! let svg = render_svg(&fig).unwrap();
//! assert!(svg.contains("alpha / deg"));
//! ```

use plotters::coord::ranged1d::{
    AsRangedCoord, DefaultFormatting, KeyPointHint, Ranged, ValueFormatter,
};
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// How a series' line is drawn. Colours are chosen automatically from the series' position
/// in its panel (a colour-blind-safe palette of eight).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LineStyle {
    /// A continuous line.
    #[default]
    Solid,
    /// A dashed line (e.g. a model prediction over a solid measurement).
    Dashed,
}

/// One line: `x[i]`, `y[i]` pairs (the two slices must have the same length).
#[derive(Debug, Clone)]
pub struct Series<'a> {
    /// Legend entry (an empty label gives no legend entry).
    pub label: String,
    /// Abscissae.
    pub x: &'a [f64],
    /// Ordinates.
    pub y: &'a [f64],
    /// Solid or dashed.
    pub style: LineStyle,
}

impl<'a> Series<'a> {
    /// A solid line.
    pub fn solid(label: impl Into<String>, x: &'a [f64], y: &'a [f64]) -> Self {
        Series {
            label: label.into(),
            x,
            y,
            style: LineStyle::Solid,
        }
    }

    /// A dashed line.
    pub fn dashed(label: impl Into<String>, x: &'a [f64], y: &'a [f64]) -> Self {
        Series {
            label: label.into(),
            x,
            y,
            style: LineStyle::Dashed,
        }
    }
}

/// A shaded band between `lower[i]` and `upper[i]` at `x[i]` (e.g. a tolerance band).
#[derive(Debug, Clone)]
pub struct Band<'a> {
    /// Legend entry (an empty label gives no legend entry).
    pub label: String,
    /// Abscissae.
    pub x: &'a [f64],
    /// Lower bound at each abscissa.
    pub lower: &'a [f64],
    /// Upper bound at each abscissa.
    pub upper: &'a [f64],
}

impl<'a> Band<'a> {
    /// A band between `lower` and `upper`.
    pub fn new(label: impl Into<String>, x: &'a [f64], lower: &'a [f64], upper: &'a [f64]) -> Self {
        Band {
            label: label.into(),
            x,
            lower,
            upper,
        }
    }
}

/// One plot: axes, lines, bands and vertical markers.
#[derive(Debug, Clone, Default)]
pub struct Panel<'a> {
    /// Title above the plot.
    pub title: String,
    /// x-axis label, with its unit (e.g. `"t / s"`).
    pub x_label: String,
    /// y-axis label, with its unit (e.g. `"q / deg/s"`).
    pub y_label: String,
    /// Lines, drawn in order over the bands.
    pub series: Vec<Series<'a>>,
    /// Shaded bands, drawn first.
    pub bands: Vec<Band<'a>>,
    /// Logarithmic (base 10) x axis; points with x <= 0 (or x < 1e-150) are then skipped.
    pub log_x: bool,
    /// Vertical markers at x, each with a label written next to its top.
    pub vlines: Vec<(f64, String)>,
}

impl<'a> Panel<'a> {
    /// An empty panel with a title and axis labels.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        Panel {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            ..Default::default()
        }
    }

    /// Adds a series.
    pub fn series(mut self, s: Series<'a>) -> Self {
        self.series.push(s);
        self
    }

    /// Adds a band.
    pub fn band(mut self, b: Band<'a>) -> Self {
        self.bands.push(b);
        self
    }

    /// Adds a labelled vertical marker.
    pub fn vline(mut self, x: f64, label: impl Into<String>) -> Self {
        self.vlines.push((x, label.into()));
        self
    }

    /// Sets a logarithmic x axis.
    pub fn log_x(mut self, on: bool) -> Self {
        self.log_x = on;
        self
    }
}

/// A titled stack of panels.
#[derive(Debug, Clone)]
pub struct Figure<'a> {
    /// Title on top of the figure.
    pub title: String,
    /// Panels, top to bottom.
    pub panels: Vec<Panel<'a>>,
    /// Width of the SVG in pixels (240 to 16384).
    pub width_px: u32,
    /// Height of each panel in pixels (120 to 8192); the figure title adds 40 px.
    pub height_px_per_panel: u32,
}

impl Default for Figure<'_> {
    fn default() -> Self {
        Figure {
            title: String::new(),
            panels: Vec::new(),
            width_px: 960,
            height_px_per_panel: 320,
        }
    }
}

impl<'a> Figure<'a> {
    /// An empty figure, 960 px wide, 320 px per panel.
    pub fn new(title: impl Into<String>) -> Self {
        Figure {
            title: title.into(),
            ..Default::default()
        }
    }

    /// Adds a panel below the others.
    pub fn panel(mut self, p: Panel<'a>) -> Self {
        self.panels.push(p);
        self
    }

    /// Sets the size: total width and height of each panel, in pixels.
    pub fn size(mut self, width_px: u32, height_px_per_panel: u32) -> Self {
        self.width_px = width_px;
        self.height_px_per_panel = height_px_per_panel;
        self
    }
}

/// Why a figure could not be drawn.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlotError {
    /// The figure has no panels.
    #[error("figure '{0}' has no panels")]
    NoPanels(String),
    /// Width or height outside the accepted range.
    #[error("figure '{title}': size {width_px} x {height_px_per_panel} px per panel is outside 240..=16384 x 120..=8192 (total height at most 65536)")]
    BadSize {
        /// Figure title.
        title: String,
        /// Requested width.
        width_px: u32,
        /// Requested height per panel.
        height_px_per_panel: u32,
    },
    /// The slices of a series or band have different lengths.
    #[error("panel {panel} ('{panel_title}'), {item}: {detail}")]
    LengthMismatch {
        /// Panel index (0 = top).
        panel: usize,
        /// Panel title.
        panel_title: String,
        /// Which series or band, e.g. `series 1 ('model')`.
        item: String,
        /// What differs, e.g. `x has 100 points but y has 99`.
        detail: String,
    },
    /// The drawing library failed.
    #[error("drawing failed: {0}")]
    Draw(String),
}

/// Renders `fig` as an SVG document (panels stacked vertically).
pub fn render_svg(fig: &Figure) -> Result<String, PlotError> {
    validate(fig)?;
    let title_h = if fig.title.is_empty() { 0 } else { TITLE_H };
    let height = title_h + fig.height_px_per_panel * fig.panels.len() as u32;
    let width = fig.width_px;
    let legend_w = legend_width(fig);

    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        let body = if title_h > 0 {
            let (top, body) = root.split_vertically(title_h);
            let style = TextStyle::from(("sans-serif", 24).into_font().style(FontStyle::Bold))
                .pos(Pos::new(HPos::Center, VPos::Center));
            top.draw_text(&fig.title, &style, (width as i32 / 2, title_h as i32 / 2))
                .map_err(draw_err)?;
            body
        } else {
            root.clone()
        };
        let areas = body.split_evenly((fig.panels.len(), 1));
        for (panel, area) in fig.panels.iter().zip(areas.iter()) {
            draw_panel(area, panel, legend_w)?;
        }
        root.present().map_err(draw_err)?;
    }
    Ok(buf)
}

/// Renders `fig` and writes it to `path` atomically.
pub fn write_svg(path: &std::path::Path, fig: &Figure) -> anyhow::Result<()> {
    let svg = render_svg(fig).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    crate::fsio::write_atomic(path, svg.as_bytes())
}

// ---------------------------------------------------------------------------------------------
// Layout constants and palette.

const TITLE_H: u32 = 40;
const Y_LABEL_AREA: u32 = 84;
const X_LABEL_AREA: u32 = 48;
/// Series with at most this many plottable points are drawn point for point.
const MAX_POINTS_UNDECIMATED: usize = 4000;
/// Values beyond this magnitude are treated as unplottable (they would break the axis maths).
const MAX_ABS: f64 = 1e150;
/// Legend font size (plotters size; the SVG font-size is this / 1.24).
const LEGEND_FONT: f64 = 16.0;
/// Estimated width of one legend character in pixels.
const LEGEND_CHAR_PX: u32 = 7;
/// Marker-label font size (plotters size).
const VLINE_FONT: f64 = 14.0;
/// Estimated width of one marker-label character in pixels.
const VLINE_CHAR_PX: u32 = 6;

/// Okabe–Ito colour-blind-safe palette (yellow left out: unreadable on white), then a purple.
const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(86, 180, 233),
    RGBColor(230, 159, 0),
    RGBColor(0, 0, 0),
    RGBColor(117, 112, 179),
];

/// Band fills: neutral grey first, then light palette colours.
const BAND_PALETTE: [RGBColor; 4] = [
    RGBColor(120, 120, 120),
    RGBColor(86, 180, 233),
    RGBColor(230, 159, 0),
    RGBColor(0, 158, 115),
];

fn series_colour(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

fn band_colour(i: usize) -> RGBColor {
    BAND_PALETTE[i % BAND_PALETTE.len()]
}

fn draw_err<E: std::fmt::Display>(e: E) -> PlotError {
    PlotError::Draw(e.to_string())
}

fn validate(fig: &Figure) -> Result<(), PlotError> {
    if fig.panels.is_empty() {
        return Err(PlotError::NoPanels(fig.title.clone()));
    }
    let total = u64::from(fig.height_px_per_panel) * fig.panels.len() as u64 + u64::from(TITLE_H);
    if !(240..=16384).contains(&fig.width_px)
        || !(120..=8192).contains(&fig.height_px_per_panel)
        || total > 65536
    {
        return Err(PlotError::BadSize {
            title: fig.title.clone(),
            width_px: fig.width_px,
            height_px_per_panel: fig.height_px_per_panel,
        });
    }
    for (pi, p) in fig.panels.iter().enumerate() {
        let mismatch = |item: String, detail: String| PlotError::LengthMismatch {
            panel: pi,
            panel_title: p.title.clone(),
            item,
            detail,
        };
        for (si, s) in p.series.iter().enumerate() {
            if s.x.len() != s.y.len() {
                return Err(mismatch(
                    format!("series {si} ('{}')", s.label),
                    format!("x has {} points but y has {}", s.x.len(), s.y.len()),
                ));
            }
        }
        for (bi, b) in p.bands.iter().enumerate() {
            if b.x.len() != b.lower.len() || b.x.len() != b.upper.len() {
                return Err(mismatch(
                    format!("band {bi} ('{}')", b.label),
                    format!(
                        "x has {} points, lower {}, upper {}",
                        b.x.len(),
                        b.lower.len(),
                        b.upper.len()
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// Legend column width shared by all panels (0 when no panel has a legend entry).
fn legend_width(fig: &Figure) -> u32 {
    let longest = fig
        .panels
        .iter()
        .flat_map(|p| {
            p.series
                .iter()
                .map(|s| s.label.chars().count())
                .chain(p.bands.iter().map(|b| b.label.chars().count()))
        })
        .max()
        .unwrap_or(0);
    if longest == 0 {
        return 0;
    }
    let want = 56 + LEGEND_CHAR_PX * longest as u32;
    want.clamp(120, fig.width_px * 35 / 100)
}

// ---------------------------------------------------------------------------------------------
// Data preparation.

fn usable(v: f64) -> bool {
    v.is_finite() && v.abs() <= MAX_ABS
}

fn usable_x(v: f64, log_x: bool) -> bool {
    usable(v) && (!log_x || v >= 1.0 / MAX_ABS)
}

/// Splits a series into runs of consecutive plottable points.
fn line_runs(x: &[f64], y: &[f64], log_x: bool) -> Vec<Vec<(f64, f64)>> {
    let mut runs = Vec::new();
    let mut cur = Vec::new();
    for (&xi, &yi) in x.iter().zip(y) {
        if usable_x(xi, log_x) && usable(yi) {
            cur.push((xi, yi));
        } else if !cur.is_empty() {
            runs.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        runs.push(cur);
    }
    runs
}

/// Splits a band into runs of consecutive plottable (x, lower, upper) triples.
fn band_runs(b: &Band, log_x: bool) -> Vec<Vec<(f64, f64, f64)>> {
    let mut runs = Vec::new();
    let mut cur = Vec::new();
    for ((&xi, &lo), &hi) in b.x.iter().zip(b.lower).zip(b.upper) {
        if usable_x(xi, log_x) && usable(lo) && usable(hi) {
            cur.push((xi, lo, hi));
        } else if !cur.is_empty() {
            runs.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        runs.push(cur);
    }
    runs
}

/// Bucket size for decimation: 1 (no decimation) up to [`MAX_POINTS_UNDECIMATED`] points,
/// else about one bucket per pixel column of the plot.
fn bucket_size(total: usize, plot_width_px: u32) -> usize {
    if total <= MAX_POINTS_UNDECIMATED {
        1
    } else {
        total.div_ceil(plot_width_px.max(100) as usize)
    }
}

/// Min/max per bucket of `chunk` consecutive points, in original order, first and last kept.
fn decimate_line(run: &[(f64, f64)], chunk: usize) -> Vec<(f64, f64)> {
    if chunk <= 1 || run.len() <= 2 {
        return run.to_vec();
    }
    let mut out = Vec::with_capacity(2 * run.len() / chunk + 4);
    let mut last: Option<usize> = None;
    let mut push = |i: usize, out: &mut Vec<(f64, f64)>| {
        if last != Some(i) {
            out.push(run[i]);
            last = Some(i);
        }
    };
    push(0, &mut out);
    for start in (0..run.len()).step_by(chunk) {
        let end = (start + chunk).min(run.len());
        let (mut imin, mut imax) = (start, start);
        for i in start..end {
            if run[i].1 < run[imin].1 {
                imin = i;
            }
            if run[i].1 > run[imax].1 {
                imax = i;
            }
        }
        let (a, b) = if imin <= imax {
            (imin, imax)
        } else {
            (imax, imin)
        };
        push(a, &mut out);
        push(b, &mut out);
    }
    push(run.len() - 1, &mut out);
    out
}

/// Per bucket: first x, lowest lower, highest upper; the last triple kept exactly.
fn decimate_band(run: &[(f64, f64, f64)], chunk: usize) -> Vec<(f64, f64, f64)> {
    if chunk <= 1 || run.len() <= 2 {
        return run.to_vec();
    }
    let mut out: Vec<(f64, f64, f64)> = run
        .chunks(chunk)
        .map(|c| {
            let lo = c.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
            let hi = c.iter().map(|p| p.2).fold(f64::NEG_INFINITY, f64::max);
            (c[0].0, lo, hi)
        })
        .collect();
    out.push(run[run.len() - 1]);
    out
}

/// Running minimum and maximum.
#[derive(Clone, Copy)]
struct Extent {
    lo: f64,
    hi: f64,
}

impl Extent {
    fn new() -> Self {
        Extent {
            lo: f64::INFINITY,
            hi: f64::NEG_INFINITY,
        }
    }
    fn add(&mut self, v: f64) {
        self.lo = self.lo.min(v);
        self.hi = self.hi.max(v);
    }
    fn is_empty(&self) -> bool {
        self.lo > self.hi
    }
}

/// True when `lo..hi` is too narrow to draw ticks (constant data).
fn degenerate(lo: f64, hi: f64) -> bool {
    hi - lo <= 1e-9 * lo.abs().max(hi.abs()) || hi - lo < 1e-290
}

fn linear_x_range(e: Extent) -> (f64, f64) {
    if e.is_empty() {
        return (0.0, 1.0);
    }
    if degenerate(e.lo, e.hi) {
        let c = 0.5 * (e.lo + e.hi);
        let d = if c.abs() > 1e-290 { 0.1 * c.abs() } else { 1.0 };
        return (c - d, c + d);
    }
    (e.lo, e.hi)
}

fn y_range(e: Extent) -> (f64, f64) {
    if e.is_empty() {
        return (0.0, 1.0);
    }
    if degenerate(e.lo, e.hi) {
        let c = 0.5 * (e.lo + e.hi);
        let d = if c.abs() > 1e-290 { 0.1 * c.abs() } else { 1.0 };
        return (c - d, c + d);
    }
    let m = 0.05 * (e.hi - e.lo);
    (e.lo - m, e.hi + m)
}

/// Whole decades covering the data (at least one decade).
fn log_x_range(e: Extent) -> (f64, f64) {
    if e.is_empty() {
        return (1.0, 10.0);
    }
    let lo = 10f64.powf(e.lo.log10().floor());
    let mut hi = 10f64.powf(e.hi.log10().ceil());
    if hi <= lo * 1.000001 {
        hi = lo * 10.0;
    }
    (lo, hi)
}

/// Everything a panel draws, in data coordinates, already cleaned and decimated.
struct Prepared {
    lines: Vec<Vec<Vec<(f64, f64)>>>,
    bands: Vec<Vec<Vec<(f64, f64, f64)>>>,
    vlines: Vec<(f64, String)>,
    x: (f64, f64),
    y: (f64, f64),
    empty: bool,
}

fn prepare(p: &Panel, plot_width_px: u32) -> Prepared {
    let mut ex = Extent::new();
    let mut ey = Extent::new();
    let lines: Vec<_> = p
        .series
        .iter()
        .map(|s| {
            let runs = line_runs(s.x, s.y, p.log_x);
            let total: usize = runs.iter().map(Vec::len).sum();
            let chunk = bucket_size(total, plot_width_px);
            let runs: Vec<_> = runs.iter().map(|r| decimate_line(r, chunk)).collect();
            for &(x, y) in runs.iter().flatten() {
                ex.add(x);
                ey.add(y);
            }
            runs
        })
        .collect();
    let bands: Vec<_> = p
        .bands
        .iter()
        .map(|b| {
            let runs = band_runs(b, p.log_x);
            let total: usize = runs.iter().map(Vec::len).sum();
            let chunk = bucket_size(total, plot_width_px);
            let runs: Vec<_> = runs.iter().map(|r| decimate_band(r, chunk)).collect();
            for &(x, lo, hi) in runs.iter().flatten() {
                ex.add(x);
                ey.add(lo);
                ey.add(hi);
            }
            runs
        })
        .collect();
    let empty = ex.is_empty();
    let vlines: Vec<_> = p
        .vlines
        .iter()
        .filter(|(x, _)| usable_x(*x, p.log_x))
        .cloned()
        .collect();
    if !empty {
        for (x, _) in &vlines {
            ex.add(*x);
        }
    }
    let x = if p.log_x {
        log_x_range(ex)
    } else {
        linear_x_range(ex)
    };
    let vlines = vlines
        .into_iter()
        .filter(|(v, _)| *v >= x.0 && *v <= x.1)
        .collect();
    Prepared {
        lines,
        bands,
        vlines,
        x,
        y: y_range(ey),
        empty,
    }
}

// ---------------------------------------------------------------------------------------------
// Log axis (own key points: plotters' log axis repeats the end decade when the range is one
// decade, and can drop the first decade to rounding).

/// A base-10 logarithmic axis over `lo..hi` (both > 0, whole decades).
struct LogAxis {
    lo: f64,
    hi: f64,
}

impl LogAxis {
    /// Decade exponents inside the range.
    fn decades(&self) -> std::ops::RangeInclusive<i32> {
        // Clamped: the data are limited to 1e-150..1e150, this only guards the loop.
        let k0 = (self.lo.log10() - 1e-9).ceil().clamp(-300.0, 300.0) as i32;
        let k1 = (self.hi.log10() + 1e-9).floor().clamp(-300.0, 300.0) as i32;
        k0..=k1
    }

    /// Multiples `m * 10^k` (m in `mults`) inside the range, every `every`-th decade.
    fn points(&self, mults: &[f64], every: i32) -> Vec<f64> {
        let (lo, hi) = (self.lo * (1.0 - 1e-9), self.hi * (1.0 + 1e-9));
        let mut out = Vec::new();
        for k in self.decades().filter(|k| k.rem_euclid(every) == 0) {
            // Decades are exact powers of ten written as text and parsed: no drift.
            let d: f64 = format!("1e{k}").parse().unwrap_or(f64::NAN);
            for &m in mults {
                let v = m * d;
                if v >= lo && v <= hi {
                    out.push(v);
                }
            }
        }
        out
    }
}

impl Ranged for LogAxis {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        let f = (v.ln() - self.lo.ln()) / (self.hi.ln() - self.lo.ln());
        let px = f64::from(limit.0) + f * f64::from(limit.1 - limit.0);
        if px.is_finite() {
            px.round().clamp(-1e9, 1e9) as i32
        } else {
            limit.0
        }
    }

    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        let n_dec = self.decades().count().max(1);
        let max = hint.max_num_points().max(1);
        const ALL: [f64; 9] = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0];
        if hint.weight().allow_light_points() && n_dec * 9 <= max {
            self.points(&ALL, 1)
        } else if n_dec * 3 <= max && n_dec <= 2 {
            self.points(&[1.0, 2.0, 5.0], 1)
        } else {
            let every = n_dec.div_ceil(max).max(1) as i32;
            self.points(&[1.0], every)
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}

// ---------------------------------------------------------------------------------------------
// Tick labels.

/// Formats a linear-axis tick with as many decimals as the tick spacing needs.
fn fmt_linear(v: f64, lo: f64, hi: f64) -> String {
    let step = ((hi - lo) / 10.0).abs();
    let big = lo.abs().max(hi.abs());
    if v == 0.0 || v.abs() < 1e-6 * step {
        return "0".into();
    }
    if !(1e-3..1e6).contains(&big) {
        let sig = ((big / step).log10().ceil() as i64 + 1).clamp(1, 15) as usize;
        return trim_exp(&format!("{:.*e}", sig - 1, v));
    }
    let decimals = (1 - step.log10().floor() as i64).clamp(0, 15) as usize;
    let s = format!("{v:.decimals$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

/// Removes trailing zeros from the mantissa of `1.500e3`-style text.
fn trim_exp(s: &str) -> String {
    match s.split_once('e') {
        Some((m, e)) => {
            let m = if m.contains('.') {
                m.trim_end_matches('0').trim_end_matches('.')
            } else {
                m
            };
            format!("{m}e{e}")
        }
        None => s.to_string(),
    }
}

/// Formats a log-axis tick (decades and their multiples): short decimal or `1e-4` form.
fn fmt_log(v: f64) -> String {
    let r: f64 = format!("{v:.5e}").parse().unwrap_or(v);
    if (1e-3..1e5).contains(&r.abs()) {
        format!("{r}")
    } else {
        trim_exp(&format!("{r:e}"))
    }
}

// ---------------------------------------------------------------------------------------------
// Drawing.

type Area<'b> = DrawingArea<SVGBackend<'b>, Shift>;

fn draw_panel(area: &Area, p: &Panel, legend_w: u32) -> Result<(), PlotError> {
    let (w, _) = area.dim_in_pixel();
    let (chart_area, legend_area) = area.split_horizontally(w.saturating_sub(legend_w));
    let plot_w = w.saturating_sub(legend_w + Y_LABEL_AREA + 20);
    let prep = prepare(p, plot_w);
    if p.log_x {
        draw_chart(
            &chart_area,
            p,
            &prep,
            LogAxis {
                lo: prep.x.0,
                hi: prep.x.1,
            },
            &|v: &f64| fmt_log(*v),
        )?;
    } else {
        let (lo, hi) = prep.x;
        draw_chart(&chart_area, p, &prep, lo..hi, &move |v: &f64| {
            fmt_linear(*v, lo, hi)
        })?;
    }
    if legend_w > 0 {
        draw_legend(&legend_area, p)?;
    }
    Ok(())
}

fn draw_chart<X>(
    area: &Area,
    p: &Panel,
    prep: &Prepared,
    x_spec: X,
    x_fmt: &dyn Fn(&f64) -> String,
) -> Result<(), PlotError>
where
    X: AsRangedCoord<Value = f64>,
    X::CoordDescType: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let (ylo, yhi) = prep.y;
    let y_fmt = move |v: &f64| fmt_linear(*v, ylo, yhi);
    let mut chart = ChartBuilder::on(area)
        .caption(
            &p.title,
            ("sans-serif", 20).into_font().style(FontStyle::Bold),
        )
        .margin_left(6)
        .margin_right(16)
        .margin_top(4)
        .margin_bottom(4)
        .x_label_area_size(X_LABEL_AREA)
        .y_label_area_size(Y_LABEL_AREA)
        .build_cartesian_2d(x_spec, ylo..yhi)
        .map_err(draw_err)?;
    chart
        .configure_mesh()
        .x_desc(&p.x_label)
        .y_desc(&p.y_label)
        .x_labels(10)
        .y_labels(8)
        .max_light_lines(4)
        .x_label_formatter(x_fmt)
        .y_label_formatter(&y_fmt)
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
        .bold_line_style(RGBColor(200, 200, 200))
        .light_line_style(RGBColor(236, 236, 236))
        .axis_style(RGBColor(60, 60, 60))
        .draw()
        .map_err(draw_err)?;

    for (bi, runs) in prep.bands.iter().enumerate() {
        let c = band_colour(bi);
        for run in runs {
            let poly: Vec<(f64, f64)> = run
                .iter()
                .map(|&(x, lo, _)| (x, lo))
                .chain(run.iter().rev().map(|&(x, _, hi)| (x, hi)))
                .collect();
            chart
                .draw_series(std::iter::once(Polygon::new(poly, c.mix(0.22).filled())))
                .map_err(draw_err)?;
            let edge = c.mix(0.6).stroke_width(1);
            chart
                .draw_series(std::iter::once(PathElement::new(
                    run.iter().map(|&(x, lo, _)| (x, lo)).collect::<Vec<_>>(),
                    edge,
                )))
                .map_err(draw_err)?;
            chart
                .draw_series(std::iter::once(PathElement::new(
                    run.iter().map(|&(x, _, hi)| (x, hi)).collect::<Vec<_>>(),
                    edge,
                )))
                .map_err(draw_err)?;
        }
    }

    for (si, (s, runs)) in p.series.iter().zip(&prep.lines).enumerate() {
        let style = series_colour(si).stroke_width(2);
        for run in runs {
            if run.len() == 1 {
                chart
                    .draw_series(std::iter::once(Circle::new(run[0], 2, style.filled())))
                    .map_err(draw_err)?;
                continue;
            }
            match s.style {
                LineStyle::Solid => {
                    chart
                        .draw_series(std::iter::once(PathElement::new(run.clone(), style)))
                        .map_err(draw_err)?;
                }
                LineStyle::Dashed => {
                    chart
                        .draw_series(std::iter::once(DashedPathElement::new(
                            run.iter().copied(),
                            8,
                            5,
                            style,
                        )))
                        .map_err(draw_err)?;
                }
            }
        }
    }

    let vstyle = RGBColor(40, 40, 40).stroke_width(1);
    let vcolour = RGBColor(40, 40, 40);
    let (px_range, _) = chart.plotting_area().get_pixel_range();
    for (i, (x, label)) in prep.vlines.iter().enumerate() {
        chart
            .draw_series(std::iter::once(DashedPathElement::new(
                [(*x, ylo), (*x, yhi)],
                4,
                4,
                vstyle,
            )))
            .map_err(draw_err)?;
        if label.is_empty() {
            continue;
        }
        // Right of the line, or left of it when the text would run past the plot's right edge;
        // successive markers' labels are staggered in three rows so that neighbours stay legible.
        let (px, _) = chart.backend_coord(&(*x, yhi));
        let est_w = (label.chars().count() as u32 * VLINE_CHAR_PX) as i32;
        let fits_right = px + 4 + est_w <= px_range.end;
        let (dx, h) = if fits_right {
            (4, HPos::Left)
        } else {
            (-4, HPos::Right)
        };
        let dy = 3 + 16 * (i % 3) as i32;
        let style = TextStyle::from(("sans-serif", VLINE_FONT).into_font())
            .color(&vcolour)
            .pos(Pos::new(h, VPos::Top));
        chart
            .draw_series(std::iter::once(
                EmptyElement::at((*x, yhi)) + Text::new(label.clone(), (dx, dy), style),
            ))
            .map_err(draw_err)?;
    }

    if prep.empty {
        let plot = chart.plotting_area();
        let (pw, ph) = plot.dim_in_pixel();
        let style = TextStyle::from(("sans-serif", 18).into_font())
            .color(&RGBColor(120, 120, 120))
            .pos(Pos::new(HPos::Center, VPos::Center));
        plot.strip_coord_spec()
            .draw_text("no plottable data", &style, (pw as i32 / 2, ph as i32 / 2))
            .map_err(draw_err)?;
    }
    Ok(())
}

/// Shortens `s` to at most `max` characters, marking the cut with an ellipsis.
fn ellipsize(s: &str, max: usize) -> String {
    if s.chars().count() <= max {
        s.to_string()
    } else {
        let mut t: String = s.chars().take(max.saturating_sub(1)).collect();
        t.push('…');
        t
    }
}

fn draw_legend(area: &Area, p: &Panel) -> Result<(), PlotError> {
    let (w, _) = area.dim_in_pixel();
    let max_chars = (w.saturating_sub(56) / LEGEND_CHAR_PX).max(4) as usize;
    let text = TextStyle::from(("sans-serif", LEGEND_FONT).into_font())
        .color(&RGBColor(20, 20, 20))
        .pos(Pos::new(HPos::Left, VPos::Center));
    let row_h = 22;
    let mut y = 40; // below the panel caption, level with the top of the plot
    let x0 = 8;
    let x1 = 38;
    let tx = 46;
    for (si, s) in p.series.iter().enumerate() {
        if s.label.is_empty() {
            continue;
        }
        let style = series_colour(si).stroke_width(2);
        match s.style {
            LineStyle::Solid => area
                .draw(&PathElement::new(vec![(x0, y), (x1, y)], style))
                .map_err(draw_err)?,
            LineStyle::Dashed => area
                .draw(&DashedPathElement::new([(x0, y), (x1, y)], 8, 5, style))
                .map_err(draw_err)?,
        }
        area.draw(&Text::new(ellipsize(&s.label, max_chars), (tx, y), &text))
            .map_err(draw_err)?;
        y += row_h;
    }
    for (bi, b) in p.bands.iter().enumerate() {
        if b.label.is_empty() {
            continue;
        }
        let c = band_colour(bi);
        area.draw(&Rectangle::new(
            [(x0, y - 7), (x1, y + 7)],
            c.mix(0.22).filled(),
        ))
        .map_err(draw_err)?;
        area.draw(&Rectangle::new(
            [(x0, y - 7), (x1, y + 7)],
            c.mix(0.6).stroke_width(1),
        ))
        .map_err(draw_err)?;
        area.draw(&Text::new(ellipsize(&b.label, max_chars), (tx, y), &text))
            .map_err(draw_err)?;
        y += row_h;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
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
        let fig = Figure::new("")
            .panel(Panel::new("p", "t / s", "y / m").series(Series::solid("y", &x, &y)));
        let svg = render_svg(&fig).unwrap();
        check_xmlish(&svg);
        // Runs 0..10, 11..20, 21..25, 26..30: four separate lines (a gap at each bad point).
        let lines: Vec<&str> = svg
            .lines()
            .filter(|l| l.contains("stroke=\"#0072B2\""))
            .collect();
        assert_eq!(lines.len(), 4 + 1, "4 runs + 1 legend sample: {lines:?}");
        // The same figure without the bad points has one line.
        let fig2 = Figure::new("")
            .panel(Panel::new("p", "t / s", "y / m").series(Series::solid("y", &t, &t)));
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
        let fig =
            Figure::new("f").panel(Panel::new("p", "x", "y").series(Series::solid("s", &a, &b)));
        let e = render_svg(&fig).unwrap_err();
        assert!(
            e.to_string().contains("series 0 ('s')")
                && e.to_string().contains("x has 3 points but y has 2"),
            "{e}"
        );
        let fig =
            Figure::new("f").panel(Panel::new("p", "x", "y").band(Band::new("b", &a, &a, &b)));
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
        let fig = Figure::new("")
            .panel(Panel::new("p", "t / s", "y / m").series(Series::solid("y", &t, &y)));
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
        assert_eq!(ellipsize("abcdef", 4), "abc…");
        assert_eq!(ellipsize("abc", 4), "abc");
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
    fn write_svg_writes_the_rendered_document() {
        let dir = std::env::temp_dir().join(format!("aeroid-plot-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("f.svg");
        let t = ramp(10, 1.0);
        let fig = Figure::new("w")
            .panel(Panel::new("p", "t / s", "y").series(Series::solid("s", &t, &t)));
        write_svg(&path, &fig).unwrap();
        assert_eq!(
            std::fs::read_to_string(&path).unwrap(),
            render_svg(&fig).unwrap()
        );
        std::fs::remove_dir_all(&dir).ok();
    }
}
