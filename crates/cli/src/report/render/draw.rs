//! Drawing one panel: grid, series, bars, frame, ticks, categories and annotations.

use std::collections::HashSet;
use std::fmt::Write as _;

use super::scale::{Map, Rect};
use super::style::*;
use crate::report::decimate::m4_indices;
use crate::report::fmt_sig;
use crate::report::plot::{
    Anchor, Annotation, Axis, Bars, Color, Dash, Mark, Marker, Panel, Series,
};
use crate::report::svg::{escape, num, push_label, push_num, text_width};
use crate::report::ticks::{Label, TickSet};

pub(super) struct PanelCtx<'a> {
    pub(super) id: &'a str,
    pub(super) index: usize,
    pub(super) xmap: Map,
    pub(super) ymap: Map,
    pub(super) rect: Rect,
    pub(super) styles: &'a Styles,
}

pub(super) fn draw_legend(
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

pub(super) fn dash_attr(d: Dash) -> String {
    d.dasharray()
        .map(|a| format!(" stroke-dasharray=\"{a}\""))
        .unwrap_or_default()
}

pub(super) fn draw_grid(
    o: &mut String,
    c: &PanelCtx<'_>,
    xt: &TickSet,
    yt: &TickSet,
    is_bars: bool,
) {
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
pub(super) fn clip_segment(
    a: (f64, f64),
    b: (f64, f64),
    r: Rect,
) -> Option<((f64, f64), (f64, f64))> {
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
pub(super) fn push_polyline(d: &mut String, pts: &[Option<(f64, f64)>], r: Rect) {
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
pub(super) fn screen_points(
    c: &PanelCtx<'_>,
    s: &Series,
    decimate: bool,
) -> Vec<Option<(f64, f64)>> {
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

pub(super) fn push_marker(o: &mut String, m: Marker, x: f64, y: f64, color: &str) {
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
pub(super) fn draw_content(o: &mut String, c: &PanelCtx<'_>, p: &Panel, band: f64) -> bool {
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

pub(super) fn draw_bars(o: &mut String, c: &PanelCtx<'_>, b: &Bars, band: f64) -> bool {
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
                escape(&format!("{}: {}", g.label, fmt_sig(v, 4)))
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
                    escape(&fmt_sig(v, digits))
                );
            }
        }
    }
    o.push_str(&labels);
    drew
}

pub(super) fn draw_frame_and_y(
    o: &mut String,
    c: &PanelCtx<'_>,
    yt: &TickSet,
    y: &Axis,
    left: f64,
) {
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

pub(super) fn draw_xticks(o: &mut String, c: &PanelCtx<'_>, xt: &TickSet, labels: bool) {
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

pub(super) fn draw_categories(
    o: &mut String,
    c: &PanelCtx<'_>,
    cats: &[String],
    band: f64,
    rotate: bool,
) {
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
pub(super) fn halo_text(o: &mut String, x: f64, y: f64, anchor: &str, text: &str, color: &str) {
    let _ = write!(
        o,
        "<text x=\"{}\" y=\"{}\" text-anchor=\"{anchor}\" font-size=\"{NOTE_FONT}\" fill=\"{color}\" stroke=\"#fff\" stroke-width=\"3\" stroke-linejoin=\"round\" paint-order=\"stroke\">{}</text>",
        num(x, 1),
        num(y, 1),
        escape(text)
    );
}

pub(super) fn draw_notes(o: &mut String, c: &PanelCtx<'_>, p: &Panel) {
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
