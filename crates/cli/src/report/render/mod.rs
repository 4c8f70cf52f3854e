//! Drawing a [`Figure`] as SVG: layout, grids, ticks, legend, series, bars and annotations.
//!
//! [`style`] fixes the look, [`scale`] maps data to the screen and picks ticks, [`draw`] draws
//! one panel; this module lays out the figure (ranges, margins, legend rows, panels) and puts
//! the pieces together.

mod draw;
mod heat;
mod scale;
mod style;

use std::fmt::Write as _;

use crate::report::plot::{Annotation, Figure, Scale};
use crate::report::svg::{escape, label_width, num, text_width};
use crate::report::ticks::TickSet;
use draw::{
    PanelCtx, draw_categories, draw_content, draw_frame_and_y, draw_grid, draw_legend, draw_notes,
    draw_xticks,
};
use heat::{ColorScale, draw_cells, draw_colorbar};
use scale::{Extent, Map, Rect, axis_ticks, resolve_range};
use style::*;

pub(crate) use style::{LabelStyle, report_styles};

/// Everything computed for one panel before drawing.
struct PanelLayout {
    ymap: Map,
    yticks: TickSet,
    rect: Rect,
    color: Option<ColorScale>,
}

impl Figure {
    /// Draws the figure as a standalone `<svg>` element. `id` prefixes the element ids
    /// (clip paths), so figures sharing a page need distinct ids.
    pub fn to_svg(&self, id: &str) -> String {
        render(self, &escape(id), &[])
    }
}

/// Draws `fig` as an `<svg>` element; `id` (already escaped) prefixes element ids.
pub(crate) fn render(fig: &Figure, id: &str, report: &[LabelStyle]) -> String {
    let styles = Styles::collect(fig, report);
    let entries = legend_entries(fig, &styles);
    let layout = FigureLayout::of(fig, &entries);
    draw_figure(fig, id, &styles, &entries, &layout)
}

/// Where everything of a figure goes: the panels, the axes, the legend rows and the margins.
struct FigureLayout {
    /// The x mapping shared by the panels.
    xmap: Map,
    xticks: TickSet,
    panels: Vec<PanelLayout>,
    legend_rows: Vec<Vec<(usize, f64)>>,
    title_h: f64,
    left: f64,
    /// Width of the plot areas, px.
    pw: f64,
    total_h: f64,
    is_bars: bool,
    categories: Vec<String>,
    /// Width of one category band, px.
    band: f64,
    rotate_cats: bool,
    xtitle: String,
}

/// The default height of a panel, px: less for a stack of them.
fn default_height(fig: &Figure) -> f64 {
    match fig.panels.len().max(1) {
        1 => 300.0,
        2 => 190.0,
        _ => 150.0,
    }
}

/// The x range over every panel's autoscaled series (points with a y a log axis can show)
/// and vertical lines.
fn x_range(fig: &Figure) -> (f64, f64) {
    let xlog = fig.x.scale == Scale::Log;
    let mut xext = Extent::default();
    for p in &fig.panels {
        let ylog = p.y.scale == Scale::Log;
        for s in p.series.iter().filter(|s| s.autoscale) {
            for (&x, &y) in s.x.iter().zip(&s.y) {
                if y.is_finite() && (!ylog || y > 0.0) {
                    xext.add(x, xlog);
                }
            }
        }
        for n in &p.notes {
            if let Annotation::VLine { x, .. } = n {
                xext.add(*x, xlog);
            }
        }
        if let Some(h) = &p.heat {
            for &x in [h.x_edges.first(), h.x_edges.last()].into_iter().flatten() {
                xext.add(x, xlog);
            }
        }
    }
    resolve_range(&fig.x, xext, 0.02)
}

/// Each panel's y range over its autoscaled series within the x range (error bars too), its
/// bars and horizontal lines; more headroom when bars carry value labels.
fn y_ranges(fig: &Figure, xlo: f64, xhi: f64) -> Vec<(f64, f64)> {
    let xlog = fig.x.scale == Scale::Log;
    let mut yranges = Vec::new();
    for p in &fig.panels {
        let ylog = p.y.scale == Scale::Log;
        let mut ext = Extent::default();
        let in_x = |x: f64| {
            x.is_finite() && (!xlog || x > 0.0) && x >= xlo - 1e-12 * xlo.abs().max(1.0) && {
                x <= xhi + 1e-12 * xhi.abs().max(1.0)
            }
        };
        for s in p.series.iter().filter(|s| s.autoscale) {
            for i in 0..s.x.len() {
                if !in_x(s.x[i]) {
                    continue;
                }
                ext.add(s.y[i], ylog);
                if let Some((lo, hi)) = &s.err {
                    ext.add(lo[i], ylog);
                    ext.add(hi[i], ylog);
                }
            }
        }
        let mut bar_labels = false;
        if let Some(b) = &p.bars {
            bar_labels = b.value_digits != Some(0);
            for g in &b.groups {
                for (i, &v) in g.values.iter().enumerate() {
                    ext.add(v, ylog);
                    if let Some((lo, hi)) = &g.err {
                        ext.add(lo[i], ylog);
                        ext.add(hi[i], ylog);
                    }
                }
            }
        }
        for n in &p.notes {
            if let Annotation::HLine { y, .. } = n {
                ext.add(*y, ylog);
            }
        }
        if let Some(h) = &p.heat {
            for &y in [h.y_edges.first(), h.y_edges.last()].into_iter().flatten() {
                ext.add(y, ylog);
            }
        }
        let pad = if bar_labels { 0.12 } else { 0.05 };
        yranges.push(resolve_range(&p.y, ext, pad));
    }

    yranges
}

/// The legend entries laid out in rows no wider than `pw`: (entry, x offset) per row.
fn legend_rows(entries: &[LegendEntry], pw: f64) -> Vec<Vec<(usize, f64)>> {
    let mut legend_rows: Vec<Vec<(usize, f64)>> = Vec::new();
    let mut row: Vec<(usize, f64)> = Vec::new();
    let mut x = 0.0;
    for (i, e) in entries.iter().enumerate() {
        let ew = SWATCH + 6.0 + text_width(&e.label, LEGEND_FONT);
        if !row.is_empty() && x + ew > pw {
            legend_rows.push(std::mem::take(&mut row));
            x = 0.0;
        }
        row.push((i, x));
        x += ew + 18.0;
    }
    if !row.is_empty() {
        legend_rows.push(row);
    }
    legend_rows
}

impl FigureLayout {
    fn of(fig: &Figure, entries: &[LegendEntry]) -> Self {
        let w = fig.width;
        let xlog = fig.x.scale == Scale::Log;
        let is_bars = fig.panels.iter().any(|p| p.bars.is_some());
        let (xlo, xhi) = x_range(fig);
        let default_h = default_height(fig);
        let yranges = y_ranges(fig, xlo, xhi);
        // Vertical layout.
        let title_h = if fig.title.is_empty() { 8.0 } else { 28.0 };
        let heights: Vec<f64> = fig
            .panels
            .iter()
            .map(|p| p.height.unwrap_or(default_h))
            .collect();
        let yticks: Vec<TickSet> = fig
            .panels
            .iter()
            .zip(&yranges)
            .zip(&heights)
            .map(|((p, &(lo, hi)), &h)| axis_ticks(&p.y, lo, hi, h, false))
            .collect();

        // Horizontal layout: the widest y label sets the left margin of every panel.
        let max_ylabel = yticks
            .iter()
            .flat_map(|t| t.ticks.iter())
            .filter_map(|t| t.label.as_ref())
            .map(|l| label_width(l, TICK_FONT))
            .fold(0.0f64, f64::max);
        let any_ytitle = fig.panels.iter().any(|p| !p.y.title().is_empty());
        // At least 76 px, so that the plot areas of most figures line up down the page.
        let left =
            (8.0 + if any_ytitle { AXIS_FONT + 8.0 } else { 0.0 } + max_ylabel + 9.0).max(76.0);
        let colors: Vec<Option<ColorScale>> = fig
            .panels
            .iter()
            .zip(&heights)
            .map(|(p, &h)| p.heat.as_ref().map(|heat| ColorScale::of(heat, h)))
            .collect();
        let right = colors
            .iter()
            .flatten()
            .map(|c| c.width() + 8.0)
            .fold(22.0f64, f64::max);
        let pw = (w - left - right).max(50.0);

        let legend_rows = legend_rows(entries, pw);
        let legend_h = legend_rows.len() as f64 * LEGEND_ROW;
        let offset_h = |t: &TickSet| if t.offset_exp.is_some() { 14.0 } else { 0.0 };
        let top = title_h + legend_h + 6.0 + yticks.first().map_or(0.0, offset_h);

        // x ticks (or categories) along the bottom.
        let xticks = axis_ticks(&fig.x, xlo, xhi, pw, true);
        let categories: Vec<String> = fig
            .panels
            .iter()
            .find_map(|p| p.bars.as_ref().map(|b| b.categories.clone()))
            .unwrap_or_default();
        let band = pw / categories.len().max(1) as f64;
        let cat_w = categories
            .iter()
            .map(|c| text_width(c, TICK_FONT))
            .fold(0.0f64, f64::max);
        let rotate_cats = is_bars && cat_w > band - 6.0;
        let xlabels_h = if rotate_cats {
            cat_w * 0.5 + TICK_FONT + 10.0
        } else {
            TICK_FONT + 8.0
        };
        let xtitle = fig.x.title();
        let bottom = 6.0
            + xlabels_h
            + if xtitle.is_empty() {
                0.0
            } else {
                AXIS_FONT + 10.0
            }
            + if xticks.offset_exp.is_some() && !is_bars {
                4.0
            } else {
                0.0
            };

        let mut layouts = Vec::new();
        let mut y = top;
        for (i, p) in fig.panels.iter().enumerate() {
            if i > 0 {
                y += 14.0 + offset_h(&yticks[i]);
            }
            let h = heights[i];
            let (lo, hi) = yranges[i];
            layouts.push(PanelLayout {
                ymap: Map {
                    lo,
                    hi,
                    log: p.y.scale == Scale::Log,
                    p0: y + h,
                    p1: y,
                },
                yticks: yticks[i].clone(),
                color: colors[i].clone(),
                rect: Rect {
                    x0: left,
                    y0: y,
                    x1: left + pw,
                    y1: y + h,
                },
            });
            y += h;
        }
        if fig.panels.is_empty() {
            y += default_h;
        }
        let total_h = (y + bottom).ceil();
        let xmap = Map {
            lo: xlo,
            hi: xhi,
            log: xlog,
            p0: left,
            p1: left + pw,
        };

        FigureLayout {
            xmap,
            xticks,
            panels: layouts,
            legend_rows,
            title_h,
            left,
            pw,
            total_h,
            is_bars,
            categories,
            band,
            rotate_cats,
            xtitle,
        }
    }
}

/// Draws the laid-out figure.
fn draw_figure(
    fig: &Figure,
    id: &str,
    styles: &Styles,
    entries: &[LegendEntry],
    layout: &FigureLayout,
) -> String {
    let FigureLayout {
        xmap,
        xticks,
        panels: layouts,
        legend_rows,
        title_h,
        left,
        pw,
        total_h,
        is_bars,
        categories,
        band,
        rotate_cats,
        xtitle,
    } = layout;
    let (xmap, title_h, left, pw, total_h, is_bars, band, rotate_cats) = (
        *xmap,
        *title_h,
        *left,
        *pw,
        *total_h,
        *is_bars,
        *band,
        *rotate_cats,
    );
    let w = fig.width;
    let mut o = String::with_capacity(16 * 1024);
    let _ = write!(
        o,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" class=\"gyro-fig\" id=\"{id}\" \
         viewBox=\"0 0 {w} {h}\" width=\"{w}\" height=\"{h}\" role=\"img\" \
         aria-labelledby=\"{id}-t\" font-family=\"system-ui, -apple-system, 'Segoe UI', Roboto, \
         'Helvetica Neue', Arial, 'Liberation Sans', 'DejaVu Sans', sans-serif\" \
         font-size=\"{TICK_FONT}\" fill=\"{INK}\">",
        w = num(w, 1),
        h = num(total_h, 1),
    );
    let _ = write!(o, "<title id=\"{id}-t\">{}</title>", escape(&fig.title));
    let _ = write!(o, "<rect width=\"100%\" height=\"100%\" fill=\"#fff\"/>");
    let _ = write!(o, "<defs>");
    for (i, l) in layouts.iter().enumerate() {
        let r = l.rect;
        let _ = write!(
            o,
            "<clipPath id=\"{id}-c{i}\"><rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\"/></clipPath>",
            num(r.x0, 2),
            num(r.y0, 2),
            num(r.x1 - r.x0, 2),
            num(r.y1 - r.y0, 2)
        );
    }
    o.push_str("</defs>");

    if !fig.title.is_empty() {
        let _ = write!(
            o,
            "<text x=\"{}\" y=\"19\" font-size=\"{TITLE_FONT}\" font-weight=\"600\">{}</text>",
            num(left, 1),
            escape(&fig.title)
        );
    }
    draw_legend(&mut o, entries, legend_rows, left, title_h);

    let last = layouts.len().saturating_sub(1);
    for (i, (p, l)) in fig.panels.iter().zip(layouts).enumerate() {
        let ctx = PanelCtx {
            id,
            index: i,
            xmap,
            ymap: l.ymap,
            rect: l.rect,
            styles,
        };
        draw_grid(&mut o, &ctx, xticks, &l.yticks, is_bars);
        let mut drew = false;
        if let (Some(h), Some(cs)) = (&p.heat, &l.color) {
            let _ = write!(o, "<g clip-path=\"url(#{id}-c{i})\">");
            drew |= draw_cells(&mut o, &ctx, h, cs);
            o.push_str("</g>");
        }
        drew |= draw_content(&mut o, &ctx, p, band);
        draw_frame_and_y(&mut o, &ctx, &l.yticks, &p.y, left);
        if let Some(cs) = &l.color {
            draw_colorbar(&mut o, l.rect, cs);
        }
        draw_notes(&mut o, &ctx, p);
        if !drew {
            let _ = write!(
                o,
                "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\" fill=\"{MUTED}\" font-size=\"{AXIS_FONT}\">no data</text>",
                num((l.rect.x0 + l.rect.x1) / 2.0, 1),
                num((l.rect.y0 + l.rect.y1) / 2.0, 1)
            );
        }
        if i == last {
            if is_bars {
                draw_categories(&mut o, &ctx, categories, band, rotate_cats);
            } else {
                draw_xticks(&mut o, &ctx, xticks, true);
            }
        } else if !is_bars {
            draw_xticks(&mut o, &ctx, xticks, false);
        }
    }
    if !xtitle.is_empty() {
        let _ = write!(
            o,
            "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\" font-size=\"{AXIS_FONT}\">{}</text>",
            num(left + pw / 2.0, 1),
            num(total_h - 8.0, 1),
            escape(xtitle)
        );
    }
    o.push_str("</svg>");
    o
}
