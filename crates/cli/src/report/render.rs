//! Drawing a [`Figure`] as SVG: layout, grids, ticks, legend, series, bars and annotations.

use std::collections::HashSet;
use std::fmt::Write as _;

use super::decimate::m4_indices;
use super::plot::{
    Anchor, Annotation, Axis, Color, Dash, Figure, MARKERS, Mark, Marker, PALETTE, Panel, Scale,
    Series,
};
use super::svg::{escape, label_width, num, push_label, push_num, text_width};
use super::ticks::{self, Label, MinorLabels, TickSet};

const TICK_FONT: f64 = 11.0;
const AXIS_FONT: f64 = 12.0;
const TITLE_FONT: f64 = 14.0;
const LEGEND_FONT: f64 = 11.5;
const NOTE_FONT: f64 = 10.5;
const INK: &str = "#222";
const MUTED: &str = "#555";
const FRAME: &str = "#8a8a8a";
const GRID: &str = "#e2e2e2";
const GRID_MINOR: &str = "#f1f1f1";
const REF: &str = "#666";
const LEGEND_ROW: f64 = 18.0;
const SWATCH: f64 = 26.0;

/// A data → screen mapping along one axis.
#[derive(Clone, Copy, Debug)]
struct Map {
    lo: f64,
    hi: f64,
    log: bool,
    p0: f64,
    p1: f64,
}

impl Map {
    fn t(&self, v: f64) -> Option<f64> {
        if !v.is_finite() || (self.log && v <= 0.0) {
            return None;
        }
        let (a, b, v) = if self.log {
            (self.lo.log10(), self.hi.log10(), v.log10())
        } else {
            (self.lo, self.hi, v)
        };
        Some(self.p0 + (v - a) / (b - a) * (self.p1 - self.p0))
    }
    /// Like [`Map::t`], but a non-positive value on a log axis maps beyond the low end (for
    /// error bars and bars that start below a log axis).
    fn t_floor(&self, v: f64) -> Option<f64> {
        if self.log && v.is_finite() && v <= 0.0 {
            return Some(self.p0 + (self.p0 - self.p1) * 0.05);
        }
        self.t(v)
    }
    fn axis_coord(&self, v: f64) -> f64 {
        if self.log { v.log10() } else { v }
    }
    fn value_at_axis_coord(&self, c: f64) -> f64 {
        if self.log { 10f64.powf(c) } else { c }
    }
}

/// A rectangle on screen.
#[derive(Clone, Copy, Debug)]
struct Rect {
    x0: f64,
    y0: f64,
    x1: f64,
    y1: f64,
}

/// Legend entry: how one distinct label is drawn.
#[derive(Clone, Debug)]
struct Style {
    color: Color,
    marker: Marker,
}

/// Resolved per-label styles, in order of first appearance.
struct Styles {
    labels: Vec<String>,
    styles: Vec<Style>,
}

/// A label's colour and marker, fixed for a whole report so that "Kalman" looks the same in
/// every figure.
pub(crate) type LabelStyle = (String, Color, Marker);

/// Styles of the labels that appear in more than one of `figs`, in order of first appearance:
/// the first colour set explicitly for a label anywhere wins; the others take palette colours
/// in turn, skipping colours claimed explicitly. Labels of a single figure are styled there.
pub(crate) fn report_styles<'a>(figs: impl Iterator<Item = &'a Figure>) -> Vec<LabelStyle> {
    let mut explicit: Vec<(String, Color)> = Vec::new();
    // (label, first explicit marker, number of figures using it)
    let mut order: Vec<(String, Option<Marker>, usize)> = Vec::new();
    for fig in figs {
        let mut seen_here: Vec<String> = Vec::new();
        for (label, color, marker) in fig_labels(fig) {
            if label.is_empty() {
                continue;
            }
            if let Some(c) = color
                && !explicit.iter().any(|(l, _)| *l == label)
            {
                explicit.push((label.clone(), c));
            }
            let first_here = !seen_here.contains(&label);
            match order.iter_mut().find(|(l, ..)| *l == label) {
                Some(entry) => {
                    if entry.1.is_none() {
                        entry.1 = marker;
                    }
                    if first_here {
                        entry.2 += 1;
                    }
                }
                None => order.push((label.clone(), marker, 1)),
            }
            if first_here {
                seen_here.push(label);
            }
        }
    }
    let claimed: Vec<Color> = explicit.iter().map(|(_, c)| *c).collect();
    let free: Vec<Color> = PALETTE
        .iter()
        .copied()
        .filter(|c| !claimed.contains(c))
        .collect();
    let mut next = 0usize;
    order
        .into_iter()
        .filter(|(.., figures)| *figures > 1)
        .enumerate()
        .map(|(i, (label, marker, _))| {
            let color = explicit
                .iter()
                .find(|(l, _)| *l == label)
                .map(|(_, c)| *c)
                .unwrap_or_else(|| {
                    let c = if free.is_empty() {
                        Color::palette(next)
                    } else {
                        free[next % free.len()]
                    };
                    next += 1;
                    c
                });
            let marker = marker.unwrap_or(MARKERS[i % MARKERS.len()]);
            (label, color, marker)
        })
        .collect()
}

/// (label, explicit colour, explicit marker) of every series and bar group of `fig`.
fn fig_labels(fig: &Figure) -> Vec<(String, Option<Color>, Option<Marker>)> {
    let mut out = Vec::new();
    for p in &fig.panels {
        for s in &p.series {
            out.push((s.label.clone(), s.color, s.marker));
        }
        if let Some(b) = &p.bars {
            for g in &b.groups {
                out.push((g.label.clone(), g.color, None));
            }
        }
    }
    out
}

impl Styles {
    /// Styles for the labels of `fig`: its own explicit settings first, then the report-wide
    /// style of a label shared with other figures, then the first palette colour not yet used
    /// in this figure (so a figure's own series get the strongest colours).
    fn collect(fig: &Figure, report: &[LabelStyle]) -> Self {
        let labels = fig_labels(fig);
        let mut s = Styles {
            labels: Vec::new(),
            styles: Vec::new(),
        };
        let mut used: Vec<Color> = labels.iter().filter_map(|e| e.1).collect();
        for (label, ..) in &labels {
            if let Some(g) = report.iter().find(|g| g.0 == *label) {
                used.push(g.1);
            }
        }
        let mut local = 0usize;
        for (label, ..) in &labels {
            if label.is_empty() || s.labels.contains(label) {
                continue;
            }
            let own_color = labels
                .iter()
                .find_map(|e| (e.0 == *label).then_some(e.1).flatten());
            let own_marker = labels
                .iter()
                .find_map(|e| (e.0 == *label).then_some(e.2).flatten());
            let global = report.iter().find(|g| g.0 == *label);
            let color = own_color.or(global.map(|g| g.1)).unwrap_or_else(|| {
                let c = PALETTE
                    .iter()
                    .copied()
                    .find(|c| !used.contains(c))
                    .unwrap_or(Color::palette(local));
                used.push(c);
                c
            });
            let marker = own_marker
                .or(global.map(|g| g.2))
                .unwrap_or(MARKERS[local % MARKERS.len()]);
            local += 1;
            s.labels.push(label.clone());
            s.styles.push(Style { color, marker });
        }
        s
    }
    fn get(&self, label: &str) -> Option<&Style> {
        self.labels
            .iter()
            .position(|l| l == label)
            .map(|i| &self.styles[i])
    }
    /// Colour and marker of a series: explicit settings win over the label's.
    fn of(&self, s: &Series) -> (Color, Marker) {
        let st = self.get(&s.label);
        let color = s
            .color
            .or(st.map(|st| st.color))
            .unwrap_or(Color::rgb(0x55, 0x55, 0x55));
        let marker = s
            .marker
            .or(st.map(|st| st.marker))
            .unwrap_or(Marker::Circle);
        (color, marker)
    }
}

/// Legend entries: label and how to draw its swatch.
struct LegendEntry {
    label: String,
    color: Color,
    dash: Dash,
    line: bool,
    marker: Option<Marker>,
    bar: bool,
    width: f64,
}

fn legend_entries(fig: &Figure, styles: &Styles) -> Vec<LegendEntry> {
    let mut out: Vec<LegendEntry> = Vec::new();
    for p in &fig.panels {
        for s in &p.series {
            if s.label.is_empty() || !s.in_legend || out.iter().any(|e| e.label == s.label) {
                continue;
            }
            let (color, marker) = styles.of(s);
            out.push(LegendEntry {
                label: s.label.clone(),
                color,
                dash: s.dash,
                line: s.mark != Mark::Points,
                marker: (s.mark != Mark::Line).then_some(marker),
                bar: false,
                width: s.width,
            });
        }
        if let Some(b) = &p.bars {
            for g in &b.groups {
                if g.label.is_empty() || out.iter().any(|e| e.label == g.label) {
                    continue;
                }
                let color = styles.get(&g.label).map_or(Color::GREY, |s| s.color);
                out.push(LegendEntry {
                    label: g.label.clone(),
                    color: g.color.unwrap_or(color),
                    dash: Dash::Solid,
                    line: false,
                    marker: None,
                    bar: true,
                    width: 1.0,
                });
            }
        }
    }
    out
}

/// Data extent along one axis, for automatic ranges.
#[derive(Default, Clone, Copy)]
struct Extent {
    lo: f64,
    hi: f64,
    any: bool,
}

impl Extent {
    fn add(&mut self, v: f64, log: bool) {
        if !v.is_finite() || (log && v <= 0.0) {
            return;
        }
        if self.any {
            self.lo = self.lo.min(v);
            self.hi = self.hi.max(v);
        } else {
            *self = Extent {
                lo: v,
                hi: v,
                any: true,
            };
        }
    }
}

/// The final range of an axis from its settings and the data extent.
fn resolve_range(axis: &Axis, ext: Extent, pad: f64) -> (f64, f64) {
    let log = axis.scale == Scale::Log;
    if let Some((lo, hi)) = axis.range {
        return ticks::sanitize_range(lo, hi, log);
    }
    if !ext.any {
        return ticks::sanitize_range(f64::NAN, f64::NAN, log);
    }
    let (mut lo, mut hi) = (ext.lo, ext.hi);
    if let (true, Some(d)) = (log, axis.max_decades) {
        lo = lo.max(hi / 10f64.powf(d));
    }
    if axis.include_zero && !log {
        lo = lo.min(0.0);
        hi = hi.max(0.0);
    }
    let (lo, hi) = ticks::sanitize_range(lo, hi, log);
    if axis.tight {
        return (lo, hi);
    }
    let (plo, phi) = ticks::pad_range(lo, hi, pad, log);
    // Padding must not push a zero-based range below zero.
    let plo = if axis.include_zero && !log && lo >= 0.0 {
        lo
    } else {
        plo
    };
    let phi = if axis.include_zero && !log && hi <= 0.0 {
        hi
    } else {
        phi
    };
    (plo, phi)
}

/// Ticks for an axis of `len_px`, thinned until the labels do not overlap. `horizontal`
/// says whether labels sit side by side (x axis) or stacked (y axis).
fn axis_ticks(axis: &Axis, lo: f64, hi: f64, len_px: f64, horizontal: bool) -> TickSet {
    let spacing = if horizontal { 85.0 } else { 42.0 };
    let fits = |t: &TickSet| {
        let map = Map {
            lo,
            hi,
            log: axis.scale == Scale::Log,
            p0: 0.0,
            p1: len_px,
        };
        let mut last: Option<(f64, f64)> = None;
        for tk in &t.ticks {
            let (Some(l), Some(p)) = (&tk.label, map.t(tk.value)) else {
                continue;
            };
            let half = if horizontal {
                label_width(l, TICK_FONT) / 2.0
            } else {
                TICK_FONT * 0.6
            };
            if let Some((lp, lh)) = last
                && p - half < lp + lh + 6.0
            {
                return false;
            }
            last = Some((p, half));
        }
        true
    };
    match axis.scale {
        Scale::Linear => {
            let min_target = if horizontal { 3 } else { 4 };
            let mut target = ((len_px / spacing).round() as usize).clamp(min_target, 10);
            loop {
                let t = ticks::linear_ticks(lo, hi, target, axis.angles);
                if target <= 2 || fits(&t) {
                    return t;
                }
                target -= 1;
            }
        }
        Scale::Log => {
            // Label 2 and 5 (or every minor tick) when a decade is long enough on screen.
            let decades = (hi / lo).log10().max(1e-9);
            let px_per_decade = len_px / decades;
            let gap_needed = if horizontal { 60.0 } else { 32.0 };
            let minor = if px_per_decade * (10f64 / 9.0).log10() >= gap_needed * 1.4 {
                MinorLabels::All
            } else if px_per_decade * 2f64.log10() >= gap_needed {
                MinorLabels::TwoFive
            } else {
                MinorLabels::None
            };
            let mut t = ticks::log_ticks(lo, hi, minor);
            if fits(&t) {
                return t;
            }
            for tk in t.ticks.iter_mut().filter(|t| !t.major) {
                tk.label = None;
            }
            let labelled: Vec<usize> = (0..t.ticks.len())
                .filter(|&i| t.ticks[i].label.is_some())
                .collect();
            if labelled.len() < 2 {
                // A log axis narrower than a decade: label its ends.
                let mut t = ticks::log_ticks(lo, hi, MinorLabels::All);
                let n = t.ticks.len();
                for (i, tk) in t.ticks.iter_mut().enumerate() {
                    if i != 0 && i + 1 != n {
                        tk.label = None;
                    }
                }
                return t;
            }
            let mut every = 1;
            while !fits(&t) && every < 64 {
                every *= 2;
                for (j, &i) in labelled.iter().enumerate() {
                    if j % every != 0 {
                        t.ticks[i].label = None;
                    }
                }
            }
            t
        }
    }
}

/// Everything computed for one panel before drawing.
struct PanelLayout {
    ymap: Map,
    yticks: TickSet,
    rect: Rect,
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
    let w = fig.width;
    let n_panels = fig.panels.len().max(1);
    let xlog = fig.x.scale == Scale::Log;
    let is_bars = fig.panels.iter().any(|p| p.bars.is_some());

    // Ranges.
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
    }
    let (xlo, xhi) = resolve_range(&fig.x, xext, 0.02);

    let default_h = match n_panels {
        1 => 300.0,
        2 => 190.0,
        _ => 150.0,
    };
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
        let pad = if bar_labels { 0.12 } else { 0.05 };
        yranges.push(resolve_range(&p.y, ext, pad));
    }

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
    let left = (8.0 + if any_ytitle { AXIS_FONT + 8.0 } else { 0.0 } + max_ylabel + 9.0).max(76.0);
    let right = 22.0;
    let pw = (w - left - right).max(50.0);

    // Legend rows.
    let mut legend_rows: Vec<Vec<(usize, f64)>> = Vec::new();
    {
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
    }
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
    draw_legend(&mut o, &entries, &legend_rows, left, title_h);

    let last = layouts.len().saturating_sub(1);
    for (i, (p, l)) in fig.panels.iter().zip(&layouts).enumerate() {
        let ctx = PanelCtx {
            id,
            index: i,
            xmap,
            ymap: l.ymap,
            rect: l.rect,
            styles: &styles,
        };
        draw_grid(&mut o, &ctx, &xticks, &l.yticks, is_bars);
        let drew = draw_content(&mut o, &ctx, p, band);
        draw_frame_and_y(&mut o, &ctx, &l.yticks, &p.y, left);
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
                draw_categories(&mut o, &ctx, &categories, band, rotate_cats);
            } else {
                draw_xticks(&mut o, &ctx, &xticks, true);
            }
        } else if !is_bars {
            draw_xticks(&mut o, &ctx, &xticks, false);
        }
    }
    if !xtitle.is_empty() {
        let _ = write!(
            o,
            "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\" font-size=\"{AXIS_FONT}\">{}</text>",
            num(left + pw / 2.0, 1),
            num(total_h - 8.0, 1),
            escape(&xtitle)
        );
    }
    o.push_str("</svg>");
    o
}

struct PanelCtx<'a> {
    id: &'a str,
    index: usize,
    xmap: Map,
    ymap: Map,
    rect: Rect,
    styles: &'a Styles,
}

fn draw_legend(
    o: &mut String,
    entries: &[LegendEntry],
    rows: &[Vec<(usize, f64)>],
    left: f64,
    top: f64,
) {
    if entries.is_empty() {
        return;
    }
    o.push_str("<g class=\"legend\">");
    for (r, row) in rows.iter().enumerate() {
        let cy = top + r as f64 * LEGEND_ROW + LEGEND_ROW / 2.0;
        for &(i, x) in row {
            let e = &entries[i];
            let x0 = left + x;
            let c = e.color.hex();
            if e.bar {
                let _ = write!(
                    o,
                    "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"10\" fill=\"{c}\"/>",
                    num(x0 + 6.0, 1),
                    num(cy - 5.0, 1),
                    num(SWATCH - 12.0, 1)
                );
            }
            if e.line {
                let _ = write!(
                    o,
                    "<path d=\"M{} {}H{}\" stroke=\"{c}\" stroke-width=\"{}\"{}/>",
                    num(x0, 1),
                    num(cy, 1),
                    num(x0 + SWATCH, 1),
                    num(e.width.max(1.2), 2),
                    dash_attr(e.dash)
                );
            }
            if let Some(m) = e.marker {
                push_marker(o, m, x0 + SWATCH / 2.0, cy, &c);
            }
            let _ = write!(
                o,
                "<text x=\"{}\" y=\"{}\" dy=\"0.35em\" font-size=\"{LEGEND_FONT}\">{}</text>",
                num(x0 + SWATCH + 6.0, 1),
                num(cy, 1),
                escape(&e.label)
            );
        }
    }
    o.push_str("</g>");
}

fn dash_attr(d: Dash) -> String {
    d.dasharray()
        .map(|a| format!(" stroke-dasharray=\"{a}\""))
        .unwrap_or_default()
}

fn draw_grid(o: &mut String, c: &PanelCtx<'_>, xt: &TickSet, yt: &TickSet, is_bars: bool) {
    let r = c.rect;
    let mut minor = String::new();
    let mut major = String::new();
    if !is_bars {
        for t in &xt.ticks {
            if let Some(x) = c.xmap.t(t.value)
                && x > r.x0 + 0.5
                && x < r.x1 - 0.5
            {
                let d = if t.major { &mut major } else { &mut minor };
                let _ = write!(d, "M{} {}V{}", num(x, 2), num(r.y0, 1), num(r.y1, 1));
            }
        }
    }
    for t in &yt.ticks {
        if let Some(y) = c.ymap.t(t.value)
            && y > r.y0 + 0.5
            && y < r.y1 - 0.5
        {
            let d = if t.major { &mut major } else { &mut minor };
            let _ = write!(d, "M{} {}H{}", num(r.x0, 1), num(y, 2), num(r.x1, 1));
        }
    }
    if !minor.is_empty() {
        let _ = write!(
            o,
            "<path d=\"{minor}\" stroke=\"{GRID_MINOR}\" stroke-width=\"1\" fill=\"none\"/>"
        );
    }
    if !major.is_empty() {
        let _ = write!(
            o,
            "<path d=\"{major}\" stroke=\"{GRID}\" stroke-width=\"1\" fill=\"none\"/>"
        );
    }
}

/// Liang–Barsky: the part of segment a→b inside `r`, if any.
fn clip_segment(a: (f64, f64), b: (f64, f64), r: Rect) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let mut t0: f64 = 0.0;
    let mut t1: f64 = 1.0;
    for (p, q) in [
        (-dx, a.0 - r.x0),
        (dx, r.x1 - a.0),
        (-dy, a.1 - r.y0),
        (dy, r.y1 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
            if t0 > t1 {
                return None;
            }
        }
    }
    Some((
        (a.0 + t0 * dx, a.1 + t0 * dy),
        (a.0 + t1 * dx, a.1 + t1 * dy),
    ))
}

/// Appends a clipped polyline through screen points, broken at `None`s.
fn push_polyline(d: &mut String, pts: &[Option<(f64, f64)>], r: Rect) {
    // Clip to a slightly larger box than the plot; the SVG clip path trims the rest.
    let r = Rect {
        x0: r.x0 - 4.0,
        y0: r.y0 - 4.0,
        x1: r.x1 + 4.0,
        y1: r.y1 + 4.0,
    };
    let mut pen: Option<(f64, f64)> = None;
    for w in pts.windows(2) {
        let (Some(a), Some(b)) = (w[0], w[1]) else {
            pen = None;
            continue;
        };
        let Some((ca, cb)) = clip_segment(a, b, r) else {
            pen = None;
            continue;
        };
        let continues = pen.is_some_and(|p| (p.0 - ca.0).abs() < 1e-6 && (p.1 - ca.1).abs() < 1e-6);
        if !continues {
            d.push('M');
            push_num(d, ca.0, 1);
            d.push(' ');
            push_num(d, ca.1, 1);
            d.push('L');
        } else {
            d.push(' ');
        }
        push_num(d, cb.0, 1);
        d.push(' ');
        push_num(d, cb.1, 1);
        pen = Some(cb);
    }
    // A lone finite point between gaps draws nothing as a line; markers show it if wanted.
}

/// Screen points of a series (None for gaps), decimated per pixel column for long lines.
fn screen_points(c: &PanelCtx<'_>, s: &Series, decimate: bool) -> Vec<Option<(f64, f64)>> {
    let raw: Vec<Option<(f64, f64)>> =
        s.x.iter()
            .zip(&s.y)
            .map(|(&x, &y)| Some((c.xmap.t(x)?, c.ymap.t(y)?)))
            .collect();
    if !decimate {
        return raw;
    }
    let columns = (c.rect.x1 - c.rect.x0).ceil().max(1.0) as usize;
    let mut out = Vec::with_capacity(raw.len().min(8 * columns));
    let mut i = 0;
    while i < raw.len() {
        if raw[i].is_none() {
            if out.last().is_some_and(|p: &Option<_>| p.is_some()) {
                out.push(None);
            }
            i += 1;
            continue;
        }
        let start = i;
        while i < raw.len() && raw[i].is_some() {
            i += 1;
        }
        let run: Vec<(f64, f64)> = raw[start..i].iter().flatten().copied().collect();
        let sx: Vec<f64> = run.iter().map(|p| p.0 - c.rect.x0).collect();
        let sy: Vec<f64> = run.iter().map(|p| p.1).collect();
        for k in m4_indices(&sx, &sy, columns) {
            out.push(Some(run[k]));
        }
    }
    out
}

fn push_marker(o: &mut String, m: Marker, x: f64, y: f64, color: &str) {
    let (xs, ys) = (num(x, 1), num(y, 1));
    match m {
        Marker::Circle => {
            let _ = write!(
                o,
                "<circle cx=\"{xs}\" cy=\"{ys}\" r=\"3.2\" fill=\"{color}\" stroke=\"#fff\" stroke-width=\"0.8\"/>"
            );
        }
        Marker::Square => {
            let _ = write!(
                o,
                "<rect x=\"{}\" y=\"{}\" width=\"6\" height=\"6\" fill=\"{color}\" stroke=\"#fff\" stroke-width=\"0.8\"/>",
                num(x - 3.0, 1),
                num(y - 3.0, 1)
            );
        }
        Marker::Triangle | Marker::TriangleDown | Marker::Diamond => {
            let pts: &[(f64, f64)] = match m {
                Marker::Triangle => &[(0.0, -4.2), (3.8, 2.8), (-3.8, 2.8)],
                Marker::TriangleDown => &[(0.0, 4.2), (3.8, -2.8), (-3.8, -2.8)],
                _ => &[(0.0, -4.3), (3.6, 0.0), (0.0, 4.3), (-3.6, 0.0)],
            };
            o.push_str("<path d=\"M");
            for (k, (dx, dy)) in pts.iter().enumerate() {
                if k > 0 {
                    o.push('L');
                }
                push_num(o, x + dx, 1);
                o.push(' ');
                push_num(o, y + dy, 1);
            }
            let _ = write!(
                o,
                "Z\" fill=\"{color}\" stroke=\"#fff\" stroke-width=\"0.8\"/>"
            );
        }
    }
}

/// Draws series and bars inside the clip path; returns whether anything was drawable.
fn draw_content(o: &mut String, c: &PanelCtx<'_>, p: &Panel, band: f64) -> bool {
    let r = c.rect;
    let mut drew = false;
    let _ = write!(o, "<g clip-path=\"url(#{}-c{})\">", c.id, c.index);
    if let Some(b) = &p.bars {
        drew |= draw_bars(o, c, b, band);
    }
    // Lines first, then error bars and markers on top.
    for s in &p.series {
        if s.mark == Mark::Points {
            continue;
        }
        let pts = screen_points(c, s, true);
        let mut d = String::new();
        push_polyline(&mut d, &pts, r);
        if pts.iter().any(Option::is_some) {
            drew = true;
        }
        if d.is_empty() {
            continue;
        }
        let (color, _) = c.styles.of(s);
        let op = if s.opacity < 1.0 {
            format!(" stroke-opacity=\"{}\"", num(s.opacity, 2))
        } else {
            String::new()
        };
        let _ = write!(
            o,
            "<path d=\"{d}\" fill=\"none\" stroke=\"{}\" stroke-width=\"{}\" stroke-linejoin=\"round\" stroke-linecap=\"round\"{}{op}/>",
            color.hex(),
            num(s.width, 2),
            dash_attr(s.dash)
        );
    }
    for s in &p.series {
        let (color, marker) = c.styles.of(s);
        let hex = color.hex();
        if let Some((lo, hi)) = &s.err {
            let mut d = String::new();
            for i in 0..s.x.len() {
                let (Some(x), Some(yl), Some(yh)) = (
                    c.xmap.t(s.x[i]),
                    c.ymap.t_floor(lo[i]),
                    c.ymap.t_floor(hi[i]),
                ) else {
                    continue;
                };
                if x < r.x0 - 5.0 || x > r.x1 + 5.0 {
                    continue;
                }
                let (yl, yh) = (
                    yl.clamp(r.y0 - 5.0, r.y1 + 5.0),
                    yh.clamp(r.y0 - 5.0, r.y1 + 5.0),
                );
                let _ = write!(
                    d,
                    "M{} {}V{}M{} {}h6M{} {}h6",
                    num(x, 1),
                    num(yl, 1),
                    num(yh, 1),
                    num(x - 3.0, 1),
                    num(yl, 1),
                    num(x - 3.0, 1),
                    num(yh, 1)
                );
                drew = true;
            }
            if !d.is_empty() {
                let _ = write!(
                    o,
                    "<path d=\"{d}\" stroke=\"{hex}\" stroke-width=\"1.1\" fill=\"none\"/>"
                );
            }
        }
        if s.mark == Mark::Line {
            continue;
        }
        let mut seen = HashSet::new();
        for p in screen_points(c, s, false).into_iter().flatten() {
            if p.0 < r.x0 - 4.0 || p.0 > r.x1 + 4.0 || p.1 < r.y0 - 4.0 || p.1 > r.y1 + 4.0 {
                continue;
            }
            // One marker per pixel is enough, however dense the data.
            if seen.insert(((p.0 * 2.0).round() as i64, (p.1 * 2.0).round() as i64)) {
                push_marker(o, marker, p.0, p.1, &hex);
            }
            drew = true;
        }
    }
    o.push_str("</g>");
    drew
}

fn draw_bars(o: &mut String, c: &PanelCtx<'_>, b: &super::plot::Bars, band: f64) -> bool {
    let r = c.rect;
    let ng = b.groups.len().max(1) as f64;
    let group_w = band * 0.78;
    let bar_w = group_w / ng;
    let base = if c.ymap.log {
        r.y1 + 2.0
    } else {
        c.ymap.t(0.0).unwrap_or(r.y1).clamp(r.y0, r.y1)
    };
    let digits = b.value_digits.unwrap_or(3);
    let mut drew = false;
    let mut labels = String::new();
    for (gi, g) in b.groups.iter().enumerate() {
        let color = g
            .color
            .or(c.styles.get(&g.label).map(|s| s.color))
            .unwrap_or(Color::palette(gi));
        let hex = color.hex();
        for (ci, &v) in g.values.iter().enumerate() {
            let Some(y) = c.ymap.t(v) else { continue };
            let x = r.x0 + band * ci as f64 + (band - group_w) / 2.0 + bar_w * gi as f64;
            let (top, h) = if y < base {
                (y, base - y)
            } else {
                (base, y - base)
            };
            let _ = write!(
                o,
                "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"{hex}\"><title>{}</title></rect>",
                num(x + 0.5, 2),
                num(top, 2),
                num((bar_w - 1.0).max(0.5), 2),
                num(h.max(0.0), 2),
                escape(&format!("{}: {}", g.label, super::fmt_sig(v, 4)))
            );
            drew = true;
            let cx = x + bar_w / 2.0;
            if let Some((lo, hi)) = &g.err
                && let (Some(yl), Some(yh)) = (c.ymap.t_floor(lo[ci]), c.ymap.t_floor(hi[ci]))
            {
                let _ = write!(
                    o,
                    "<path d=\"M{x} {yl}V{yh}M{xa} {yl}h6M{xa} {yh}h6\" stroke=\"{INK}\" stroke-width=\"1.1\" fill=\"none\"/>",
                    x = num(cx, 1),
                    xa = num(cx - 3.0, 1),
                    yl = num(yl, 1),
                    yh = num(yh, 1)
                );
            }
            if digits > 0 {
                let above = y <= base;
                let ty = if above { y - 4.0 } else { y + NOTE_FONT + 2.0 };
                let ty = match &g.err {
                    Some((lo, hi)) if above => c.ymap.t(hi[ci]).map_or(ty, |yh| yh.min(y) - 4.0),
                    Some((lo, _)) => c
                        .ymap
                        .t(lo[ci])
                        .map_or(ty, |yl| yl.max(y) + NOTE_FONT + 2.0),
                    None => ty,
                };
                let _ = write!(
                    labels,
                    "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\" font-size=\"{NOTE_FONT}\" fill=\"{MUTED}\">{}</text>",
                    num(cx, 1),
                    num(ty, 1),
                    escape(&super::fmt_sig(v, digits))
                );
            }
        }
    }
    o.push_str(&labels);
    drew
}

fn draw_frame_and_y(o: &mut String, c: &PanelCtx<'_>, yt: &TickSet, y: &Axis, left: f64) {
    let r = c.rect;
    let _ = write!(
        o,
        "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"{FRAME}\" stroke-width=\"1\"/>",
        num(r.x0, 2),
        num(r.y0, 2),
        num(r.x1 - r.x0, 2),
        num(r.y1 - r.y0, 2)
    );
    let mut marks = String::new();
    let mut text = String::new();
    for t in &yt.ticks {
        let Some(yp) = c.ymap.t(t.value) else {
            continue;
        };
        if yp < r.y0 - 0.5 || yp > r.y1 + 0.5 {
            continue;
        }
        let len = if t.major { 4.0 } else { 2.5 };
        let _ = write!(marks, "M{} {}h-{len}", num(r.x0, 1), num(yp, 2));
        if let Some(l) = &t.label {
            let _ = write!(
                text,
                "<text x=\"{}\" y=\"{}\" dy=\"0.34em\" text-anchor=\"end\">",
                num(r.x0 - 7.0, 1),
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
    if let Some(e) = yt.offset_exp {
        let _ = write!(
            o,
            "<text x=\"{}\" y=\"{}\" fill=\"{MUTED}\">",
            num(r.x0, 1),
            num(r.y0 - 5.0, 1)
        );
        push_label(
            &mut *o,
            &Label::Pow10 {
                mantissa: Some(String::new()),
                exp: e,
            },
        );
        o.push_str("</text>");
    }
    let title = y.title();
    if !title.is_empty() {
        let cx = 8.0 + AXIS_FONT * 0.8;
        let cy = (r.y0 + r.y1) / 2.0;
        // A title longer than its panel is set smaller rather than overrun the next panel.
        let room = r.y1 - r.y0 + 8.0;
        let font =
            (AXIS_FONT * room / text_width(&title, AXIS_FONT).max(1.0)).clamp(9.0, AXIS_FONT);
        let _ = write!(
            o,
            "<text transform=\"translate({} {}) rotate(-90)\" text-anchor=\"middle\" font-size=\"{}\">{}</text>",
            num(cx.min(left - 10.0), 1),
            num(cy, 1),
            num(font, 1),
            escape(&title)
        );
    }
}

fn draw_xticks(o: &mut String, c: &PanelCtx<'_>, xt: &TickSet, labels: bool) {
    let r = c.rect;
    let mut marks = String::new();
    let mut text = String::new();
    for t in &xt.ticks {
        let Some(xp) = c.xmap.t(t.value) else {
            continue;
        };
        if xp < r.x0 - 0.5 || xp > r.x1 + 0.5 {
            continue;
        }
        let len = if t.major { 4.0 } else { 2.5 };
        let _ = write!(marks, "M{} {}v{len}", num(xp, 2), num(r.y1, 1));
        if labels && let Some(l) = &t.label {
            let _ = write!(
                text,
                "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">",
                num(xp, 1),
                num(r.y1 + 6.0 + TICK_FONT, 1)
            );
            push_label(&mut text, l);
            text.push_str("</text>");
        }
    }
    if !marks.is_empty() {
        let _ = write!(o, "<path d=\"{marks}\" stroke=\"{FRAME}\" fill=\"none\"/>");
    }
    let _ = write!(o, "<g fill=\"{MUTED}\">{text}</g>");
    if labels && let Some(e) = xt.offset_exp {
        let _ = write!(
            o,
            "<text x=\"{}\" y=\"{}\" text-anchor=\"end\" fill=\"{MUTED}\">",
            num(r.x1, 1),
            num(r.y1 + 8.0 + 2.0 * TICK_FONT, 1)
        );
        push_label(
            &mut *o,
            &Label::Pow10 {
                mantissa: Some(String::new()),
                exp: e,
            },
        );
        o.push_str("</text>");
    }
}

fn draw_categories(o: &mut String, c: &PanelCtx<'_>, cats: &[String], band: f64, rotate: bool) {
    let r = c.rect;
    o.push_str(&format!("<g fill=\"{INK}\">"));
    for (i, cat) in cats.iter().enumerate() {
        let cx = r.x0 + band * (i as f64 + 0.5);
        if rotate {
            let _ = write!(
                o,
                "<text transform=\"translate({} {}) rotate(-30)\" text-anchor=\"end\">{}</text>",
                num(cx + 3.0, 1),
                num(r.y1 + 6.0 + TICK_FONT * 0.8, 1),
                escape(cat)
            );
        } else {
            let _ = write!(
                o,
                "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{}</text>",
                num(cx, 1),
                num(r.y1 + 6.0 + TICK_FONT, 1),
                escape(cat)
            );
        }
    }
    o.push_str("</g>");
}

/// Text with a white halo, so it reads over grid lines and data.
fn halo_text(o: &mut String, x: f64, y: f64, anchor: &str, text: &str, color: &str) {
    let _ = write!(
        o,
        "<text x=\"{}\" y=\"{}\" text-anchor=\"{anchor}\" font-size=\"{NOTE_FONT}\" fill=\"{color}\" stroke=\"#fff\" stroke-width=\"3\" stroke-linejoin=\"round\" paint-order=\"stroke\">{}</text>",
        num(x, 1),
        num(y, 1),
        escape(text)
    );
}

fn draw_notes(o: &mut String, c: &PanelCtx<'_>, p: &Panel) {
    let r = c.rect;
    let mut lines = String::new();
    let mut texts = String::new();
    for n in &p.notes {
        match n {
            Annotation::HLine { y, label } => {
                let Some(yp) = c.ymap.t(*y) else { continue };
                if yp < r.y0 || yp > r.y1 {
                    continue;
                }
                let _ = write!(lines, "M{} {}H{}", num(r.x0, 1), num(yp, 2), num(r.x1, 1));
                if !label.is_empty() {
                    let ty = if yp - r.y0 < 16.0 {
                        yp + 13.0
                    } else {
                        yp - 4.0
                    };
                    halo_text(&mut texts, r.x1 - 4.0, ty, "end", label, REF);
                }
            }
            Annotation::VLine { x, label } => {
                let Some(xp) = c.xmap.t(*x) else { continue };
                if xp < r.x0 || xp > r.x1 {
                    continue;
                }
                let _ = write!(lines, "M{} {}V{}", num(xp, 2), num(r.y0, 1), num(r.y1, 1));
                if !label.is_empty() {
                    let right_room = r.x1 - xp > text_width(label, NOTE_FONT) + 8.0;
                    let (tx, anchor) = if right_room {
                        (xp + 4.0, "start")
                    } else {
                        (xp - 4.0, "end")
                    };
                    halo_text(&mut texts, tx, r.y0 + 13.0, anchor, label, REF);
                }
            }
            Annotation::Text { x, y, text, anchor } => {
                let (Some(xp), Some(yp)) = (c.xmap.t(*x), c.ymap.t(*y)) else {
                    continue;
                };
                let a = match anchor {
                    Anchor::Start => "start",
                    Anchor::Middle => "middle",
                    Anchor::End => "end",
                };
                let dx = match anchor {
                    Anchor::Start => 3.0,
                    Anchor::Middle => 0.0,
                    Anchor::End => -3.0,
                };
                halo_text(&mut texts, xp + dx, yp - 3.0, a, text, INK);
            }
            Annotation::Slope {
                x0,
                y0,
                slope,
                label,
            } => {
                let (Some(xp), Some(yp)) = (c.xmap.t(*x0), c.ymap.t(*y0)) else {
                    continue;
                };
                if !slope.is_finite() {
                    continue;
                }
                // Ends of the line in axis coordinates, then on screen.
                let ax0 = c.xmap.axis_coord(*x0);
                let ay0 = c.ymap.axis_coord(*y0);
                let end = |xa: f64| {
                    let xv = c.xmap.value_at_axis_coord(xa);
                    let yv = c.ymap.value_at_axis_coord(ay0 + slope * (xa - ax0));
                    Some((c.xmap.t(xv)?, c.ymap.t(yv)?))
                };
                let xl = c.xmap.axis_coord(c.xmap.lo);
                let xh = c.xmap.axis_coord(c.xmap.hi);
                let mut d = String::new();
                push_polyline(&mut d, &[end(xl), end(xh)], r);
                if !d.is_empty() {
                    let _ = write!(
                        o,
                        "<path d=\"{d}\" clip-path=\"url(#{}-c{})\" stroke=\"{REF}\" stroke-width=\"1\" stroke-dasharray=\"2 3\" fill=\"none\"/>",
                        c.id, c.index
                    );
                }
                if xp >= r.x0 && xp <= r.x1 && yp >= r.y0 && yp <= r.y1 {
                    let _ = write!(
                        texts,
                        "<circle cx=\"{}\" cy=\"{}\" r=\"3\" fill=\"#fff\" stroke=\"{INK}\" stroke-width=\"1.2\"/>",
                        num(xp, 1),
                        num(yp, 1)
                    );
                    if !label.is_empty() {
                        let (tx, ty, a) = if *slope < -1e-9 {
                            (xp + 6.0, yp - 6.0, "start")
                        } else if *slope > 1e-9 {
                            (xp - 6.0, yp - 6.0, "end")
                        } else {
                            (xp, yp - 8.0, "middle")
                        };
                        halo_text(&mut texts, tx, ty, a, label, INK);
                    }
                }
            }
        }
    }
    if !lines.is_empty() {
        let _ = write!(
            o,
            "<path d=\"{lines}\" stroke=\"{REF}\" stroke-width=\"1\" stroke-dasharray=\"5 3\" fill=\"none\"/>"
        );
    }
    o.push_str(&texts);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn liang_barsky_clips_to_the_box() {
        let r = Rect {
            x0: 0.0,
            y0: 0.0,
            x1: 10.0,
            y1: 10.0,
        };
        let (a, b) = clip_segment((-10.0, 5.0), (20.0, 5.0), r).unwrap();
        assert_eq!((a, b), ((0.0, 5.0), (10.0, 5.0)));
        assert!(clip_segment((-5.0, -5.0), (-1.0, 20.0), r).is_none());
        let (a, b) = clip_segment((5.0, 5.0), (15.0, 15.0), r).unwrap();
        assert_eq!((a, b), ((5.0, 5.0), (10.0, 10.0)));
    }
}
