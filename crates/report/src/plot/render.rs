//! Drawing: layout constants, palette, checks, panels, charts and legends.

use super::*;

// ---------------------------------------------------------------------------------------------
// Layout constants and palette.

/// Internal resolution: a figure is drawn at this many drawing units per displayed pixel and
/// shown at its nominal size through the SVG `viewBox`, so that lines and bands have
/// quarter-pixel coordinates instead of whole-pixel staircases. Every layout size below is in
/// displayed pixels and multiplied by it when drawn ([`px`], [`fsize`]).
pub(crate) const SCALE: u32 = 4;

/// Displayed pixels to drawing units.
pub(crate) fn px(v: u32) -> u32 {
    v * SCALE
}

/// Displayed pixels to drawing units (signed offsets).
pub(crate) fn ipx(v: i32) -> i32 {
    v * SCALE as i32
}

/// A plotters font size (display scale) in drawing units.
pub(crate) fn fsize(size: f64) -> f64 {
    size * f64::from(SCALE)
}

/// The drawn width, in drawing units, of `text` at plotters size `size` (display scale):
/// measured with the embedded font at the SVG font-size plotters writes (size / 1.24).
pub(crate) fn measure(text: &str, size: f64, bold: bool) -> f64 {
    super::font::text_width(text, fsize(size) / 1.24, bold)
}

/// `text` shortened with an ellipsis to at most `max_units` drawing units at plotters size
/// `size` ([`super::font::fit_text`]).
pub(crate) fn fit(text: &str, size: f64, bold: bool, max_units: f64) -> String {
    super::font::fit_text(text, fsize(size) / 1.24, bold, max_units)
}

/// A font of plotters size `size` (display scale) in the embedded family.
pub(crate) fn font(size: f64) -> FontDesc<'static> {
    (super::font::FAMILY, fsize(size)).into_font()
}

pub(crate) const TITLE_H: u32 = 40;
pub(crate) const Y_LABEL_AREA: u32 = 84;
pub(crate) const X_LABEL_AREA: u32 = 48;
/// Figure-title font size (plotters size, bold).
pub(crate) const TITLE_FONT: f64 = 24.0;
/// Panel-title font size (plotters size, bold).
pub(crate) const CAPTION_FONT: f64 = 20.0;
/// Tick-label font size (plotters size).
pub(crate) const TICK_FONT: f64 = 15.0;
/// Axis-label font size (plotters size).
pub(crate) const AXIS_FONT: f64 = 17.0;
/// Series with at most this many plottable points are drawn point for point.
pub(crate) const MAX_POINTS_UNDECIMATED: usize = 4000;
/// Values beyond this magnitude are treated as unplottable (they would break the axis maths).
pub(crate) const MAX_ABS: f64 = 1e150;
/// Legend font size (plotters size; the SVG font-size is this / 1.24).
pub(crate) const LEGEND_FONT: f64 = 16.0;
/// Marker-label font size (plotters size).
pub(crate) const VLINE_FONT: f64 = 14.0;

/// Okabe–Ito colour-blind-safe palette (yellow left out: unreadable on white), then a purple.
pub(crate) const PALETTE: [RGBColor; 8] = [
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
pub(crate) const BAND_PALETTE: [RGBColor; 4] = [
    RGBColor(120, 120, 120),
    RGBColor(86, 180, 233),
    RGBColor(230, 159, 0),
    RGBColor(0, 158, 115),
];

pub(crate) fn series_colour(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

pub(crate) fn band_colour(i: usize) -> RGBColor {
    BAND_PALETTE[i % BAND_PALETTE.len()]
}

pub(crate) fn draw_err<E: std::fmt::Display>(e: E) -> PlotError {
    PlotError::Draw(e.to_string())
}

pub(crate) fn validate(fig: &Figure) -> Result<(), PlotError> {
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

/// Legend column width in displayed pixels, shared by all panels (0 when no panel has a
/// legend entry): the widest label measured with the embedded font plus the key and margins,
/// between 120 px and 35 % of the figure width (longer labels are shortened in
/// [`draw_legend`]).
pub(crate) fn legend_width(fig: &Figure) -> u32 {
    let labels = fig.panels.iter().flat_map(|p| {
        p.series
            .iter()
            .map(|s| s.label.as_str())
            .chain(p.bands.iter().map(|b| b.label.as_str()))
    });
    let mut any = false;
    let mut widest = 0.0f64;
    for l in labels.filter(|l| !l.is_empty()) {
        any = true;
        widest = widest.max(measure(l, LEGEND_FONT, false) / f64::from(SCALE));
    }
    if !any {
        return 0;
    }
    let want = (LEGEND_TEXT_X + LEGEND_RIGHT_MARGIN) as f64 + widest.ceil();
    (want as u32).clamp(120, fig.width_px * 35 / 100)
}

/// Where legend texts start, in displayed pixels from the legend column's left edge.
pub(crate) const LEGEND_TEXT_X: u32 = 46;
/// Space kept right of the longest legend text, in displayed pixels.
pub(crate) const LEGEND_RIGHT_MARGIN: u32 = 10;

// ---------------------------------------------------------------------------------------------
// Drawing.

pub(crate) type Area<'b> = DrawingArea<SVGBackend<'b>, Shift>;

/// Draws one panel into `area` (drawing units); `legend_w` is in displayed pixels.
pub(crate) fn draw_panel(area: &Area, p: &Panel, legend_w: u32) -> Result<(), PlotError> {
    let (w, _) = area.dim_in_pixel();
    let (chart_area, legend_area) = area.split_horizontally(w.saturating_sub(px(legend_w)));
    // Decimation works per displayed pixel column; the plot's width in drawing units is the
    // chart's less the y-label area and the margins.
    let plot_w = (w / SCALE).saturating_sub(legend_w + Y_LABEL_AREA + 20);
    let plot_units = f64::from(px(plot_w));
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
            10,
            &|v: &f64| fmt_log(*v),
        )?;
    } else if !p.categories.is_empty() {
        let n = p.categories.len();
        let mut prep = prep;
        prep.x = (-0.5, n as f64 - 0.5);
        // Each name gets the width of its category slot, less a gap, by measurement.
        let slot = plot_units / n as f64 - f64::from(px(6));
        let names: Vec<String> = p
            .categories
            .iter()
            .map(|c| fit(c, TICK_FONT, false, slot))
            .collect();
        let label = move |v: &f64| {
            let k = v.round();
            if (v - k).abs() < 1e-6 && k >= 0.0 && (k as usize) < names.len() {
                names[k as usize].clone()
            } else {
                String::new()
            }
        };
        draw_chart(&chart_area, p, &prep, prep.x.0..prep.x.1, n, &label)?;
    } else {
        let (lo, hi) = prep.x;
        draw_chart(&chart_area, p, &prep, lo..hi, 10, &move |v: &f64| {
            fmt_linear(*v, lo, hi)
        })?;
    }
    if legend_w > 0 {
        draw_legend(&legend_area, p)?;
    }
    Ok(())
}

pub(crate) fn draw_chart<X>(
    area: &Area,
    p: &Panel,
    prep: &Prepared,
    x_spec: X,
    x_labels: usize,
    x_fmt: &dyn Fn(&f64) -> String,
) -> Result<(), PlotError>
where
    X: AsRangedCoord<Value = f64>,
    X::CoordDescType: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let (ylo, yhi) = prep.y;
    let y_fmt = move |v: &f64| fmt_linear(*v, ylo, yhi);
    let (aw, ah) = area.dim_in_pixel();
    // The caption is centred over the chart area, the axis labels over the plot: each is
    // measured and shortened with an ellipsis when it would not fit.
    let caption = fit(
        &p.title,
        CAPTION_FONT,
        true,
        f64::from(aw.saturating_sub(px(24))),
    );
    let x_desc = fit(
        &p.x_label,
        AXIS_FONT,
        false,
        f64::from(aw.saturating_sub(px(Y_LABEL_AREA + 30))),
    );
    let y_desc = fit(
        &p.y_label,
        AXIS_FONT,
        false,
        f64::from(ah.saturating_sub(px(X_LABEL_AREA + 40))),
    );
    let mut chart = ChartBuilder::on(area)
        .caption(&caption, font(CAPTION_FONT).style(FontStyle::Bold))
        .margin_left(px(6))
        .margin_right(px(16))
        .margin_top(px(4))
        .margin_bottom(px(4))
        .x_label_area_size(px(X_LABEL_AREA))
        .y_label_area_size(px(Y_LABEL_AREA))
        .build_cartesian_2d(x_spec, ylo..yhi)
        .map_err(draw_err)?;
    chart
        .configure_mesh()
        .x_desc(&x_desc)
        .y_desc(&y_desc)
        .x_labels(x_labels)
        .y_labels(8)
        .max_light_lines(4)
        .x_label_formatter(x_fmt)
        .y_label_formatter(&y_fmt)
        .label_style(font(TICK_FONT))
        .axis_desc_style(font(AXIS_FONT))
        .set_all_tick_mark_size(ipx(5))
        .bold_line_style(RGBColor(200, 200, 200).stroke_width(px(1)))
        .light_line_style(RGBColor(236, 236, 236).stroke_width(px(1)))
        .axis_style(RGBColor(60, 60, 60).stroke_width(px(1)))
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
            let edge = c.mix(0.6).stroke_width(px(1));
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
        let style = series_colour(si).stroke_width(px(2));
        for run in runs {
            if run.len() == 1 {
                chart
                    .draw_series(std::iter::once(Circle::new(run[0], px(2), style.filled())))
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
                            px(8),
                            px(5),
                            style,
                        )))
                        .map_err(draw_err)?;
                }
            }
        }
    }

    let vstyle = RGBColor(40, 40, 40).stroke_width(px(1));
    let vcolour = RGBColor(40, 40, 40);
    let (px_range, _) = chart.plotting_area().get_pixel_range();
    for (i, (x, label)) in prep.vlines.iter().enumerate() {
        chart
            .draw_series(std::iter::once(DashedPathElement::new(
                [(*x, ylo), (*x, yhi)],
                px(4),
                px(4),
                vstyle,
            )))
            .map_err(draw_err)?;
        if label.is_empty() {
            continue;
        }
        // Right of the line, or left of it when the text would run past the plot's right edge;
        // successive markers' labels are staggered in three rows so that neighbours stay legible.
        // The label is measured; on the side chosen it is shortened to the room left.
        let (lx, _) = chart.backend_coord(&(*x, yhi));
        let width = measure(label, VLINE_FONT, false).ceil() as i32;
        let right_room = px_range.end - lx - ipx(4);
        let left_room = lx - px_range.start - ipx(4);
        let (dx, h, room) = if width <= right_room || right_room >= left_room {
            (ipx(4), HPos::Left, right_room)
        } else {
            (-ipx(4), HPos::Right, left_room)
        };
        let shown = fit(label, VLINE_FONT, false, f64::from(room.max(0)));
        let dy = ipx(3 + 16 * (i % 3) as i32);
        let style = TextStyle::from(font(VLINE_FONT))
            .color(&vcolour)
            .pos(Pos::new(h, VPos::Top));
        chart
            .draw_series(std::iter::once(
                EmptyElement::at((*x, yhi)) + Text::new(shown, (dx, dy), style),
            ))
            .map_err(draw_err)?;
    }

    // Marked points: a red ring, the label beside it on the side with room, above the point
    // when it is in the lower half of the plot and below it otherwise.
    let mark = RGBColor(200, 0, 0);
    let (_, py_range) = chart.plotting_area().get_pixel_range();
    for m in &p.markers {
        let inside = usable_x(m.x, p.log_x)
            && usable(m.y)
            && m.x >= prep.x.0.min(prep.x.1)
            && m.x <= prep.x.0.max(prep.x.1)
            && m.y >= ylo
            && m.y <= yhi;
        if !inside {
            continue;
        }
        let (mx, my) = chart.backend_coord(&(m.x, m.y));
        let r = ipx(7);
        chart
            .plotting_area()
            .strip_coord_spec()
            .draw(&Circle::new(
                (mx - px_range.start, my - py_range.start),
                r as u32,
                mark.stroke_width(px(2)),
            ))
            .map_err(draw_err)?;
        if m.label.is_empty() {
            continue;
        }
        let right_room = px_range.end - mx - r - ipx(4);
        let left_room = mx - px_range.start - r - ipx(4);
        let width = measure(&m.label, VLINE_FONT, true).ceil() as i32;
        let (tx, h, room) = if width <= right_room || right_room >= left_room {
            (mx + r + ipx(2), HPos::Left, right_room)
        } else {
            (mx - r - ipx(2), HPos::Right, left_room)
        };
        let lower_half = my > (py_range.start + py_range.end) / 2;
        let (ty, v) = if lower_half {
            (my - r, VPos::Bottom)
        } else {
            (my + r, VPos::Top)
        };
        let shown = fit(&m.label, VLINE_FONT, true, f64::from(room.max(0)));
        let style = TextStyle::from(font(VLINE_FONT).style(FontStyle::Bold))
            .color(&mark)
            .pos(Pos::new(h, v));
        chart
            .plotting_area()
            .strip_coord_spec()
            .draw(&Text::new(
                shown,
                (tx - px_range.start, ty - py_range.start),
                style,
            ))
            .map_err(draw_err)?;
    }

    if prep.empty {
        let plot = chart.plotting_area();
        let (pw, ph) = plot.dim_in_pixel();
        let style = TextStyle::from(font(18.0))
            .color(&RGBColor(120, 120, 120))
            .pos(Pos::new(HPos::Center, VPos::Center));
        plot.strip_coord_spec()
            .draw_text("no plottable data", &style, (pw as i32 / 2, ph as i32 / 2))
            .map_err(draw_err)?;
    }
    Ok(())
}

pub(crate) fn draw_legend(area: &Area, p: &Panel) -> Result<(), PlotError> {
    let (w, _) = area.dim_in_pixel();
    let max_units = f64::from(w.saturating_sub(px(LEGEND_TEXT_X + LEGEND_RIGHT_MARGIN)));
    let label = |l: &str| fit(l, LEGEND_FONT, false, max_units);
    let text = TextStyle::from(font(LEGEND_FONT))
        .color(&RGBColor(20, 20, 20))
        .pos(Pos::new(HPos::Left, VPos::Center));
    let row_h = ipx(22);
    let mut y = ipx(40); // below the panel caption, level with the top of the plot
    let x0 = ipx(8);
    let x1 = ipx(38);
    let tx = ipx(LEGEND_TEXT_X as i32);
    for (si, s) in p.series.iter().enumerate() {
        if s.label.is_empty() {
            continue;
        }
        let style = series_colour(si).stroke_width(px(2));
        match s.style {
            LineStyle::Solid => area
                .draw(&PathElement::new(vec![(x0, y), (x1, y)], style))
                .map_err(draw_err)?,
            LineStyle::Dashed => area
                .draw(&DashedPathElement::new(
                    [(x0, y), (x1, y)],
                    px(8),
                    px(5),
                    style,
                ))
                .map_err(draw_err)?,
        }
        area.draw(&Text::new(label(&s.label), (tx, y), &text))
            .map_err(draw_err)?;
        y += row_h;
    }
    for (bi, b) in p.bands.iter().enumerate() {
        if b.label.is_empty() {
            continue;
        }
        let c = band_colour(bi);
        area.draw(&Rectangle::new(
            [(x0, y - ipx(7)), (x1, y + ipx(7))],
            c.mix(0.22).filled(),
        ))
        .map_err(draw_err)?;
        area.draw(&Rectangle::new(
            [(x0, y - ipx(7)), (x1, y + ipx(7))],
            c.mix(0.6).stroke_width(px(1)),
        ))
        .map_err(draw_err)?;
        area.draw(&Text::new(label(&b.label), (tx, y), &text))
            .map_err(draw_err)?;
        y += row_h;
    }
    Ok(())
}
