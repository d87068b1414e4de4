//! Drawing: layout constants, palette, checks, panels, charts and legends.

use super::*;

// ---------------------------------------------------------------------------------------------
// Layout constants and palette.

pub(crate) const TITLE_H: u32 = 40;
pub(crate) const Y_LABEL_AREA: u32 = 84;
pub(crate) const X_LABEL_AREA: u32 = 48;
/// Series with at most this many plottable points are drawn point for point.
pub(crate) const MAX_POINTS_UNDECIMATED: usize = 4000;
/// Values beyond this magnitude are treated as unplottable (they would break the axis maths).
pub(crate) const MAX_ABS: f64 = 1e150;
/// Legend font size (plotters size; the SVG font-size is this / 1.24).
pub(crate) const LEGEND_FONT: f64 = 16.0;
/// Estimated width of one legend character in pixels.
pub(crate) const LEGEND_CHAR_PX: u32 = 7;
/// Marker-label font size (plotters size).
pub(crate) const VLINE_FONT: f64 = 14.0;
/// Estimated width of one marker-label character in pixels.
pub(crate) const VLINE_CHAR_PX: u32 = 6;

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

/// Legend column width shared by all panels (0 when no panel has a legend entry).
pub(crate) fn legend_width(fig: &Figure) -> u32 {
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
// Drawing.

pub(crate) type Area<'b> = DrawingArea<SVGBackend<'b>, Shift>;

pub(crate) fn draw_panel(area: &Area, p: &Panel, legend_w: u32) -> Result<(), PlotError> {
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
            10,
            &|v: &f64| fmt_log(*v),
        )?;
    } else if !p.categories.is_empty() {
        let n = p.categories.len();
        let mut prep = prep;
        prep.x = (-0.5, n as f64 - 0.5);
        let names: Vec<String> = p.categories.iter().map(|c| ellipsize(c, 14)).collect();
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
        .x_labels(x_labels)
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
pub(crate) fn ellipsize(s: &str, max: usize) -> String {
    if s.chars().count() <= max {
        s.to_string()
    } else {
        let mut t: String = s.chars().take(max.saturating_sub(1)).collect();
        t.push('…');
        t
    }
}

pub(crate) fn draw_legend(area: &Area, p: &Panel) -> Result<(), PlotError> {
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
