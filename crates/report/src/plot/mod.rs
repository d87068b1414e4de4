//! SVG plots (plotters, no system fonts).
//!
//! A small, generic plotting layer: it takes data (no physics) and returns an SVG document.
//! A [`Figure`] is a title over panels stacked vertically; each [`Panel`] has labelled axes
//! (pass units in the labels, e.g. `"t / s"`, `"alpha / deg"`), line [`Series`], shaded
//! tolerance [`Band`]s, labelled vertical markers, an optional logarithmic x axis, and a
//! legend in a column to the right of the plot (the same width in every panel, so that stacked
//! panels share their x-axis alignment).
//!
//! Text is written as plain SVG `<text>` elements in the family `DejaVu Sans, sans-serif`; its
//! width is measured with DejaVu Sans, embedded in the crate ([`text_width`]), and plotters
//! lays labels out with the same font (its `ab_glyph` feature), so titles, axis labels,
//! legends, category names and marker labels fit their room or are shortened with an
//! ellipsis by measurement. No system font is read, so rendering never fails for lack of fonts.
//!
//! Coordinates are sub-pixel: the figure is drawn at 4 drawing units per pixel and shown at
//! its nominal `width_px` by the SVG's `viewBox` (`<svg width="960" height="680"
//! viewBox="0 0 3840 2720">`), so lines step by a quarter pixel.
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
//! - a panel with category labels ([`Panel::categories`]) has the x range `-0.5` to
//!   `n - 0.5` whatever its data;
//! - a panel with nothing plottable is drawn blank (axes over [0, 1], the note "no plottable
//!   data"); a figure with no panels, x/y/bound slices of different lengths, or an absurd size is
//!   an error ([`PlotError`]);
//! - the output is deterministic: the same figure gives a byte-identical SVG.
//!
//! ```
//! use report::plot::{render_svg, Figure, Panel, Series};
//! let t: Vec<f64> = (0..100).map(|i| i as f64 * 0.1).collect();
//! let alpha: Vec<f64> = t.iter().map(|t| 2.0 + t.sin()).collect();
//! let fig = Figure::new("Example")
//!     .panel(Panel::new("Angle of attack", "t / s", "alpha / deg").series(Series::solid("measured", &t, &alpha)));
//! let svg = render_svg(&fig).unwrap();
//! assert!(svg.contains("alpha / deg"));
//! ```

mod data;
mod font;
mod render;
#[cfg(test)]
mod tests;
mod ticks;

pub use font::{fit_text, text_width, FAMILY};

use data::*;
use render::*;
use ticks::*;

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
    /// Category labels of the x axis (e.g. parameter names): when not empty, `x = i` is the
    /// `i`-th category, written under its tick (shortened with an ellipsis past 14
    /// characters); the x range is `-0.5` to `n - 0.5` and no other tick is labelled. Linear
    /// axes only.
    pub categories: Vec<String>,
    /// Marked points (e.g. the worst point outside a tolerance band), drawn over the lines as
    /// a red ring with its label beside it (measured and kept inside the plot); a point that
    /// is not plottable is left out.
    pub markers: Vec<Marker>,
}

/// A marked point of a panel: a red ring at (`x`, `y`) with `label` beside it.
#[derive(Debug, Clone, PartialEq)]
pub struct Marker {
    /// Abscissa.
    pub x: f64,
    /// Ordinate.
    pub y: f64,
    /// Text written beside the ring (e.g. `fails: |error| 2.1 > 1.5 deg at t = 3.2 s`).
    pub label: String,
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

    /// Adds a marked point (see [`Panel::markers`]).
    pub fn marker(mut self, x: f64, y: f64, label: impl Into<String>) -> Self {
        self.markers.push(Marker {
            x,
            y,
            label: label.into(),
        });
        self
    }

    /// Sets category labels on the x axis (see [`Panel::categories`]).
    pub fn categories<S: Into<String>>(mut self, names: impl IntoIterator<Item = S>) -> Self {
        self.categories = names.into_iter().map(Into::into).collect();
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

/// `title` shortened with an ellipsis to fit a figure `width_px` wide (less 12 px each side)
/// in the bold title font, by measurement with the embedded font; in drawing units.
fn fit_title(title: &str, width_px: u32) -> String {
    fit(
        title,
        TITLE_FONT,
        true,
        f64::from(px(width_px.saturating_sub(24))),
    )
}

/// The drawn SVG with its root element's `width` and `height` set to the displayed size
/// (the `viewBox` keeps the drawing units).
fn displayed_size(svg: String, width: u32, height: u32) -> String {
    let drawn = format!("<svg width=\"{}\" height=\"{}\"", px(width), px(height));
    match svg.strip_prefix(&drawn) {
        Some(rest) => format!("<svg width=\"{width}\" height=\"{height}\"{rest}"),
        None => svg,
    }
}

/// Renders `fig` as an SVG document (panels stacked vertically).
pub fn render_svg(fig: &Figure) -> Result<String, PlotError> {
    validate(fig)?;
    if !font::register() {
        return Err(PlotError::Draw(
            "the embedded font could not be registered".into(),
        ));
    }
    let title_h = if fig.title.is_empty() { 0 } else { TITLE_H };
    let height = title_h + fig.height_px_per_panel * fig.panels.len() as u32;
    let width = fig.width_px;
    let legend_w = legend_width(fig);

    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, (px(width), px(height))).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        let body = if title_h > 0 {
            let (top, body) = root.split_vertically(px(title_h));
            let style = TextStyle::from(font(TITLE_FONT).style(FontStyle::Bold))
                .pos(Pos::new(HPos::Center, VPos::Center));
            top.draw_text(
                &fit_title(&fig.title, width),
                &style,
                (px(width) as i32 / 2, px(title_h) as i32 / 2),
            )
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
    Ok(displayed_size(buf, width, height))
}
