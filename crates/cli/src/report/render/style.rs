//! The figure's look: fonts and colours, and the colour and marker of every legend label
//! (fixed across a report).

use crate::report::plot::{Color, Dash, Figure, MARKERS, Mark, Marker, PALETTE, Series};

pub(super) const TICK_FONT: f64 = 11.0;
pub(super) const AXIS_FONT: f64 = 12.0;
pub(super) const TITLE_FONT: f64 = 14.0;
pub(super) const LEGEND_FONT: f64 = 11.5;
pub(super) const NOTE_FONT: f64 = 10.5;
pub(super) const INK: &str = "#222";
pub(super) const MUTED: &str = "#555";
pub(super) const FRAME: &str = "#8a8a8a";
pub(super) const GRID: &str = "#e2e2e2";
pub(super) const GRID_MINOR: &str = "#f1f1f1";
pub(super) const REF: &str = "#666";
pub(super) const LEGEND_ROW: f64 = 18.0;
pub(super) const SWATCH: f64 = 26.0;

/// Legend entry: how one distinct label is drawn.
#[derive(Clone, Debug)]
pub(super) struct Style {
    pub(super) color: Color,
    pub(super) marker: Marker,
}

/// Resolved per-label styles, in order of first appearance.
pub(super) struct Styles {
    pub(super) labels: Vec<String>,
    pub(super) styles: Vec<Style>,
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
pub(super) fn fig_labels(fig: &Figure) -> Vec<(String, Option<Color>, Option<Marker>)> {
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
    pub(super) fn collect(fig: &Figure, report: &[LabelStyle]) -> Self {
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
    pub(super) fn get(&self, label: &str) -> Option<&Style> {
        self.labels
            .iter()
            .position(|l| l == label)
            .map(|i| &self.styles[i])
    }
    /// Colour and marker of a series: explicit settings win over the label's.
    pub(super) fn of(&self, s: &Series) -> (Color, Marker) {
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
pub(super) struct LegendEntry {
    pub(super) label: String,
    pub(super) color: Color,
    pub(super) dash: Dash,
    pub(super) line: bool,
    pub(super) marker: Option<Marker>,
    pub(super) bar: bool,
    pub(super) width: f64,
}

pub(super) fn legend_entries(fig: &Figure, styles: &Styles) -> Vec<LegendEntry> {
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
