//! Drawing a heat map: its cells (merged for display when the grid is large, runs of one
//! colour joined) and its colour bar with ticks and title.

use std::fmt::Write as _;

use super::draw::PanelCtx;
use super::scale::{Map, Rect, axis_ticks};
use super::style::*;
use crate::report::plot::{Axis, HeatMap, Scale};
use crate::report::svg::{escape, label_width, num, push_label, text_width};
use crate::report::ticks::TickSet;

/// Width of the colour bar, px.
const BAR_W: f64 = 14.0;
/// Gap between the plot area and the bar, px.
const BAR_GAP: f64 = 12.0;

/// The colour scale of a panel's heat map: its range, its ticks, and the bar's title.
#[derive(Clone, Debug)]
pub(super) struct ColorScale {
    pub(super) range: (f64, f64),
    pub(super) ticks: TickSet,
    title: String,
    log: bool,
}

impl ColorScale {
    pub(super) fn of(heat: &HeatMap, height_px: f64) -> Self {
        let (lo, hi) = heat.color_range();
        let axis: &Axis = heat.color_axis();
        ColorScale {
            range: (lo, hi),
            ticks: axis_ticks(axis, lo, hi, height_px, false),
            title: axis.title(),
            log: axis.scale() == Scale::Log,
        }
    }

    /// The room the bar, its labels and its title take right of the plot area, px.
    pub(super) fn width(&self) -> f64 {
        let labels = self
            .ticks
            .ticks
            .iter()
            .filter_map(|t| t.label.as_ref())
            .map(|l| label_width(l, TICK_FONT))
            .fold(0.0f64, f64::max);
        BAR_GAP + BAR_W + 7.0 + labels + 8.0 + AXIS_FONT
    }
}

/// Draws the cells of `h` (inside the panel's clip group); false when none is drawn.
pub(super) fn draw_cells(o: &mut String, c: &PanelCtx<'_>, h: &HeatMap, cs: &ColorScale) -> bool {
    let (xe, ye, values) = h.display_grid();
    let ny = ye.len().saturating_sub(1);
    // Screen edges rounded once, so that neighbouring cells share them exactly.
    let sx: Vec<Option<f64>> = xe.iter().map(|&v| screen(c.xmap, v)).collect();
    let sy: Vec<Option<f64>> = ye.iter().map(|&v| screen(c.ymap, v)).collect();
    let mut paths = vec![String::new(); HeatMap::LEVELS];
    for j in 0..ny {
        let (Some(ya), Some(yb)) = (sy[j], sy[j + 1]) else {
            continue;
        };
        let (top, height) = (ya.min(yb), (ya - yb).abs());
        let mut run: Option<(usize, f64, f64)> = None; // level, x0, x1
        let flush = |run: &mut Option<(usize, f64, f64)>, paths: &mut Vec<String>| {
            if let Some((level, x0, x1)) = run.take() {
                let _ = write!(
                    paths[level],
                    "M{} {}h{}v{}h-{}z",
                    num(x0, 2),
                    num(top, 2),
                    num(x1 - x0, 2),
                    num(height, 2),
                    num(x1 - x0, 2)
                );
            }
        };
        for i in 0..xe.len().saturating_sub(1) {
            let cell = match (sx[i], sx[i + 1], h.level(values[i * ny + j], cs.range)) {
                (Some(a), Some(b), Some(level)) => Some((level, a.min(b), a.max(b))),
                _ => None,
            };
            match (cell, run.as_mut()) {
                (Some((level, x0, x1)), Some(r)) if r.0 == level && (r.2 - x0).abs() < 1e-9 => {
                    r.2 = x1;
                }
                (Some(cell), _) => {
                    flush(&mut run, &mut paths);
                    run = Some(cell);
                }
                (None, _) => flush(&mut run, &mut paths),
            }
        }
        flush(&mut run, &mut paths);
    }
    let drew = paths.iter().any(|p| !p.is_empty());
    if drew {
        o.push_str("<g class=\"heat\" shape-rendering=\"crispEdges\">");
        for (level, d) in paths.iter().enumerate().filter(|(_, d)| !d.is_empty()) {
            let _ = write!(
                o,
                "<path fill=\"{}\" d=\"{d}\"/>",
                HeatMap::level_color(level).hex()
            );
        }
        o.push_str("</g>");
    }
    drew
}

fn screen(m: Map, v: f64) -> Option<f64> {
    m.t(v).map(|p| (p * 100.0).round() / 100.0)
}

/// Draws the colour bar right of the plot area `r`: the steps bottom (low) to top, the frame,
/// ticks and labels at the right, the title turned along the bar.
pub(super) fn draw_colorbar(o: &mut String, r: Rect, cs: &ColorScale) {
    let x0 = r.x1 + BAR_GAP;
    let (y0, y1) = (r.y0, r.y1);
    let step = (y1 - y0) / HeatMap::LEVELS as f64;
    o.push_str("<g class=\"colorbar\" shape-rendering=\"crispEdges\">");
    for level in 0..HeatMap::LEVELS {
        let top = y1 - (level + 1) as f64 * step;
        let _ = write!(
            o,
            "<rect x=\"{}\" y=\"{}\" width=\"{BAR_W}\" height=\"{}\" fill=\"{}\"/>",
            num(x0, 2),
            num(top, 2),
            num(step + 0.05, 2),
            HeatMap::level_color(level).hex()
        );
    }
    o.push_str("</g>");
    let _ = write!(
        o,
        "<rect x=\"{}\" y=\"{}\" width=\"{BAR_W}\" height=\"{}\" fill=\"none\" stroke=\"{FRAME}\" stroke-width=\"1\"/>",
        num(x0, 2),
        num(y0, 2),
        num(y1 - y0, 2)
    );
    let map = Map {
        lo: cs.range.0,
        hi: cs.range.1,
        log: cs.log,
        p0: y1,
        p1: y0,
    };
    let mut marks = String::new();
    let mut text = String::new();
    let xr = x0 + BAR_W;
    for t in &cs.ticks.ticks {
        let Some(yp) = map.t(t.value) else {
            continue;
        };
        if yp < y0 - 0.5 || yp > y1 + 0.5 {
            continue;
        }
        let len = if t.major { 4.0 } else { 2.5 };
        let _ = write!(marks, "M{} {}h{len}", num(xr, 1), num(yp, 2));
        if let Some(l) = &t.label {
            let _ = write!(
                text,
                "<text class=\"cbtick\" x=\"{}\" y=\"{}\" dy=\"0.34em\">",
                num(xr + 7.0, 1),
                num(yp, 1)
            );
            push_label(&mut text, l);
            text.push_str("</text>");
        }
    }
    if !marks.is_empty() {
        let _ = write!(o, "<path d=\"{marks}\" stroke=\"{FRAME}\" fill=\"none\"/>");
    }
    let _ = write!(o, "<g fill=\"{MUTED}\">{text}</g>");
    if let Some(e) = cs.ticks.offset_exp {
        let _ = write!(
            o,
            "<text x=\"{}\" y=\"{}\" fill=\"{MUTED}\">×10{}</text>",
            num(x0, 1),
            num(y0 - 5.0, 1),
            crate::report::ticks::superscript(e)
        );
    }
    if !cs.title.is_empty() {
        let room = y1 - y0 + 8.0;
        let font =
            (AXIS_FONT * room / text_width(&cs.title, AXIS_FONT).max(1.0)).clamp(9.0, AXIS_FONT);
        let _ = write!(
            o,
            "<text class=\"cbtitle\" transform=\"translate({} {}) rotate(-90)\" text-anchor=\"middle\" font-size=\"{}\">{}</text>",
            num(r.x1 + cs.width() - AXIS_FONT * 0.3, 1),
            num((y0 + y1) / 2.0, 1),
            num(font, 1),
            escape(&cs.title)
        );
    }
}
