//! The figure model: a [`Figure`] is one or more stacked [`Panel`]s sharing an x [`Axis`]; a
//! panel holds [`Series`] (lines, points, error bars), grouped bars, and annotations.
//!
//! Everything here is plain data; [`Figure::to_svg`] draws it. Data are taken by value in
//! the axis units the reader should see (°/s, ms, dB — convert from SI before plotting).
//! Non-finite values, and values ≤ 0 on a logarithmic axis, are gaps: a line breaks there and
//! a point is not drawn. Empty series and empty panels are allowed (the panel says "no data").

/// An sRGB colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Color {
    /// Red, 0–255.
    pub r: u8,
    /// Green, 0–255.
    pub g: u8,
    /// Blue, 0–255.
    pub b: u8,
}

impl Color {
    /// A colour from its red, green and blue components.
    pub const fn rgb(r: u8, g: u8, b: u8) -> Self {
        Color { r, g, b }
    }
    /// Okabe–Ito blue.
    pub const BLUE: Color = Color::rgb(0x00, 0x72, 0xB2);
    /// Okabe–Ito vermillion.
    pub const VERMILLION: Color = Color::rgb(0xD5, 0x5E, 0x00);
    /// Okabe–Ito bluish green.
    pub const GREEN: Color = Color::rgb(0x00, 0x9E, 0x73);
    /// Okabe–Ito reddish purple.
    pub const PURPLE: Color = Color::rgb(0xCC, 0x79, 0xA7);
    /// Okabe–Ito orange.
    pub const ORANGE: Color = Color::rgb(0xE6, 0x9F, 0x00);
    /// Okabe–Ito sky blue.
    pub const SKY: Color = Color::rgb(0x56, 0xB4, 0xE9);
    /// Near-black, for a series that must read as "the reference".
    pub const INK: Color = Color::rgb(0x22, 0x22, 0x22);
    /// Mid grey, for raw or background traces and reference lines.
    pub const GREY: Color = Color::rgb(0x99, 0x99, 0x99);

    /// The `i`-th colour of the series palette (wrapping around).
    pub fn palette(i: usize) -> Color {
        PALETTE[i % PALETTE.len()]
    }

    /// `#rrggbb`.
    pub fn hex(self) -> String {
        format!("#{:02x}{:02x}{:02x}", self.r, self.g, self.b)
    }
}

/// Series colours in order of use: the Okabe–Ito palette without its yellow (too pale on
/// white), distinguishable under the common colour-vision deficiencies, then black.
pub const PALETTE: [Color; 7] = [
    Color::BLUE,
    Color::VERMILLION,
    Color::GREEN,
    Color::PURPLE,
    Color::ORANGE,
    Color::SKY,
    Color::INK,
];

/// How values map to positions on an axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scale {
    /// Evenly spaced values, "nice" ticks (1, 2, 5 × 10ⁿ).
    Linear,
    /// Evenly spaced decades, minor ticks at 2…9; values ≤ 0 are not drawn.
    Log,
}

/// One axis: its quantity, unit, scale and range.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    pub(crate) label: String,
    pub(crate) unit: String,
    pub(crate) scale: Scale,
    pub(crate) range: Option<(f64, f64)>,
    pub(crate) include_zero: bool,
    pub(crate) tight: bool,
    pub(crate) angles: bool,
    pub(crate) max_decades: Option<f64>,
}

impl Axis {
    /// A linear axis; `unit` is shown in brackets after the label (empty for none).
    pub fn linear(label: impl Into<String>, unit: impl Into<String>) -> Self {
        Axis {
            label: label.into(),
            unit: unit.into(),
            scale: Scale::Linear,
            range: None,
            include_zero: false,
            tight: false,
            angles: false,
            max_decades: None,
        }
    }

    /// A logarithmic axis.
    pub fn log(label: impl Into<String>, unit: impl Into<String>) -> Self {
        Axis {
            scale: Scale::Log,
            ..Axis::linear(label, unit)
        }
    }

    /// Time in seconds, linear, fitted tightly to the data.
    pub fn time_s() -> Self {
        Axis::linear("Time", "s").tight()
    }

    /// Frequency in hertz on a logarithmic axis, fitted tightly to the data.
    pub fn frequency_hz_log() -> Self {
        Axis::log("Frequency", "Hz").tight()
    }

    /// Fixes the range instead of fitting it to the data (reversed bounds are swapped).
    pub fn range(mut self, lo: f64, hi: f64) -> Self {
        self.range = Some((lo.min(hi), lo.max(hi)));
        self
    }

    /// Extends an automatic range to include zero (linear axes).
    pub fn include_zero(mut self) -> Self {
        self.include_zero = true;
        self
    }

    /// Fits an automatic range to the data without the usual 5 % padding.
    pub fn tight(mut self) -> Self {
        self.tight = true;
        self
    }

    /// Prefers angle steps (15°, 30°, 45°, 90°) for ticks: for phase axes in degrees.
    pub fn angles(mut self) -> Self {
        self.angles = true;
        self
    }

    /// Limits an automatic log range to `decades` below its top, so that one deep notch (the
    /// zero a bilinear filter puts at Nyquist) does not flatten the rest of a spectrum; lines
    /// below run off the bottom of the panel. No effect on linear axes or fixed ranges.
    pub fn max_decades(mut self, decades: f64) -> Self {
        if decades.is_finite() && decades > 0.0 {
            self.max_decades = Some(decades);
        }
        self
    }

    /// The axis title: `label [unit]`, or the label alone.
    pub fn title(&self) -> String {
        if self.unit.is_empty() {
            self.label.clone()
        } else {
            format!("{} [{}]", self.label, self.unit)
        }
    }

    /// The scale.
    pub fn scale(&self) -> Scale {
        self.scale
    }
}

/// Dash pattern of a line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dash {
    /// Continuous.
    Solid,
    /// Long dashes: fits and models.
    Dashed,
    /// Dots: reference and slope lines.
    Dotted,
    /// Dash-dot.
    DashDot,
}

impl Dash {
    pub(crate) fn dasharray(self) -> Option<&'static str> {
        match self {
            Dash::Solid => None,
            Dash::Dashed => Some("6 4"),
            Dash::Dotted => Some("1.5 3"),
            Dash::DashDot => Some("7 3 1.5 3"),
        }
    }
}

/// Marker shape of a point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Marker {
    /// Filled circle.
    Circle,
    /// Filled square.
    Square,
    /// Filled triangle, apex up.
    Triangle,
    /// Filled diamond.
    Diamond,
    /// Filled triangle, apex down.
    TriangleDown,
}

/// Marker shapes in order of automatic use, so that series differ by shape as well as colour.
pub(crate) const MARKERS: [Marker; 5] = [
    Marker::Circle,
    Marker::Square,
    Marker::Triangle,
    Marker::Diamond,
    Marker::TriangleDown,
];

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Mark {
    Line,
    Points,
    LinePoints,
}

/// A sequence of (x, y) points with a legend label and a style.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    pub(crate) label: String,
    pub(crate) x: Vec<f64>,
    pub(crate) y: Vec<f64>,
    pub(crate) err: Option<(Vec<f64>, Vec<f64>)>,
    pub(crate) mark: Mark,
    pub(crate) color: Option<Color>,
    pub(crate) dash: Dash,
    pub(crate) width: f64,
    pub(crate) marker: Option<Marker>,
    pub(crate) opacity: f64,
    pub(crate) in_legend: bool,
    pub(crate) autoscale: bool,
}

impl Series {
    fn new(label: impl Into<String>, x: &[f64], y: &[f64], mark: Mark) -> Self {
        let n = x.len().min(y.len());
        Series {
            label: label.into(),
            x: x[..n].to_vec(),
            y: y[..n].to_vec(),
            err: None,
            mark,
            color: None,
            dash: Dash::Solid,
            width: 1.6,
            marker: None,
            opacity: 1.0,
            in_legend: true,
            autoscale: true,
        }
    }

    /// A line through the points (long series are decimated for display, keeping peaks).
    /// If `x` and `y` differ in length the extra values are ignored.
    pub fn line(label: impl Into<String>, x: &[f64], y: &[f64]) -> Self {
        Series::new(label, x, y, Mark::Line)
    }

    /// Markers only.
    pub fn points(label: impl Into<String>, x: &[f64], y: &[f64]) -> Self {
        Series::new(label, x, y, Mark::Points)
    }

    /// A line with a marker on every point: measurements, sweeps.
    pub fn line_points(label: impl Into<String>, x: &[f64], y: &[f64]) -> Self {
        Series::new(label, x, y, Mark::LinePoints)
    }

    /// `f` sampled at 200 points over `[x_lo, x_hi]`, evenly in `scale` (log spacing for a
    /// model drawn on a log axis): fitted terms, analytic responses.
    pub fn function(
        label: impl Into<String>,
        x_lo: f64,
        x_hi: f64,
        scale: Scale,
        f: impl Fn(f64) -> f64,
    ) -> Self {
        const N: usize = 200;
        let x: Vec<f64> = (0..N)
            .map(|i| {
                let u = i as f64 / (N - 1) as f64;
                match scale {
                    Scale::Linear => x_lo + u * (x_hi - x_lo),
                    Scale::Log => x_lo * (x_hi / x_lo).powf(u),
                }
            })
            .collect();
        let y: Vec<f64> = x.iter().map(|&x| f(x)).collect();
        Series::new(label, &x, &y, Mark::Line)
    }

    /// Error bars from absolute lower and upper bounds (e.g. a confidence interval).
    pub fn errors(mut self, lower: &[f64], upper: &[f64]) -> Self {
        let n = self.x.len();
        let pad = |v: &[f64]| {
            let mut v = v[..v.len().min(n)].to_vec();
            v.resize(n, f64::NAN);
            v
        };
        self.err = Some((pad(lower), pad(upper)));
        self
    }

    /// Symmetric error bars `y ± half_width`.
    pub fn errors_sym(self, half_width: &[f64]) -> Self {
        let lo: Vec<f64> = self.y.iter().zip(half_width).map(|(y, e)| y - e).collect();
        let hi: Vec<f64> = self.y.iter().zip(half_width).map(|(y, e)| y + e).collect();
        self.errors(&lo, &hi)
    }

    /// Sets the colour (otherwise the figure assigns one per distinct label).
    pub fn color(mut self, color: Color) -> Self {
        self.color = Some(color);
        self
    }

    /// Sets the dash pattern.
    pub fn dash(mut self, dash: Dash) -> Self {
        self.dash = dash;
        self
    }

    /// Sets the line width in px (default 1.6).
    pub fn width(mut self, px: f64) -> Self {
        if px.is_finite() && px > 0.0 {
            self.width = px;
        }
        self
    }

    /// Sets the marker shape (otherwise assigned per label; only drawn for points).
    pub fn marker(mut self, marker: Marker) -> Self {
        self.marker = Some(marker);
        self
    }

    /// Draws the series translucent (0…1): a raw trace behind a filtered one.
    pub fn opacity(mut self, opacity: f64) -> Self {
        if opacity.is_finite() {
            self.opacity = opacity.clamp(0.05, 1.0);
        }
        self
    }

    /// Leaves the series out of the legend.
    pub fn no_legend(mut self) -> Self {
        self.in_legend = false;
        self
    }

    /// Keeps the series out of the automatic axis ranges: a fitted term or model line that
    /// spans more than the data (an Allan term line over all τ) should not stretch the axes.
    pub fn no_autoscale(mut self) -> Self {
        self.autoscale = false;
        self
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// Whether the series has no points.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }
}

/// One group of bars: one value per category.
#[derive(Debug, Clone, PartialEq)]
pub struct BarGroup {
    pub(crate) label: String,
    pub(crate) values: Vec<f64>,
    pub(crate) err: Option<(Vec<f64>, Vec<f64>)>,
    pub(crate) color: Option<Color>,
}

/// A grouped bar chart: categories along x, one bar per group in each.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Bars {
    pub(crate) categories: Vec<String>,
    pub(crate) groups: Vec<BarGroup>,
    pub(crate) value_digits: Option<usize>,
}

/// A text anchor relative to its point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Anchor {
    /// Text starts at the point.
    Start,
    /// Text is centred on the point.
    Middle,
    /// Text ends at the point.
    End,
}

/// Something drawn over the data.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Annotation {
    Text {
        x: f64,
        y: f64,
        text: String,
        anchor: Anchor,
    },
    HLine {
        y: f64,
        label: String,
    },
    VLine {
        x: f64,
        label: String,
    },
    Slope {
        x0: f64,
        y0: f64,
        slope: f64,
        label: String,
    },
}

/// A heat map: one value per cell of a grid over the panel's x and y, coloured through a
/// colour bar (a [`Axis`] of its own: label, unit, linear or log scale, range) drawn right of
/// the panel. Spectrograms (time × frequency) and frequency-vs-throttle maps.
///
/// Cells are `[x_edges[i], x_edges[i+1]] × [y_edges[j], y_edges[j+1]]` with value
/// `values[i · n_y + j]` (x-major: one column of the grid after the other, as a spectrogram
/// stores one periodogram per segment). Non-finite values, and values ≤ 0 on a log colour
/// scale, are gaps (not drawn). The automatic colour range spans the finite values, on a log
/// scale at most [`HeatMap::DEFAULT_DECADES`] decades below the largest (change it with
/// [`Axis::max_decades`]); values beyond the range take the end colours. The colours are
/// viridis (perceptually uniform, readable in grey and under colour-vision deficiencies) in
/// [`HeatMap::LEVELS`] steps. For display, a grid wider than [`HeatMap::MAX_COLUMNS`] or taller
/// than [`HeatMap::MAX_ROWS`] is drawn with neighbouring cells merged, each merged cell the
/// mean of the finite values it covers (for a spectrogram: the mean periodogram, the Welch
/// estimate over that span).
#[derive(Debug, Clone, PartialEq)]
pub struct HeatMap {
    pub(crate) x_edges: Vec<f64>,
    pub(crate) y_edges: Vec<f64>,
    pub(crate) values: Vec<f64>,
    pub(crate) color: Axis,
}

impl HeatMap {
    /// Colour steps of the map and its bar.
    pub const LEVELS: usize = 64;
    /// Default depth of an automatic log colour range, decades (60 dB of power).
    pub const DEFAULT_DECADES: f64 = 6.0;
    /// Widest grid drawn cell by cell.
    pub const MAX_COLUMNS: usize = 240;
    /// Tallest grid drawn cell by cell.
    pub const MAX_ROWS: usize = 160;

    /// A map over the given cell edges (`n_x + 1` and `n_y + 1` of them, increasing);
    /// `values` is x-major, `n_x · n_y` long (missing values are gaps, extra ones ignored).
    pub fn new(x_edges: &[f64], y_edges: &[f64], values: &[f64], color: Axis) -> Self {
        let (nx, ny) = (
            x_edges.len().saturating_sub(1),
            y_edges.len().saturating_sub(1),
        );
        let mut v = values[..values.len().min(nx * ny)].to_vec();
        v.resize(nx * ny, f64::NAN);
        HeatMap {
            x_edges: x_edges.to_vec(),
            y_edges: y_edges.to_vec(),
            values: v,
            color,
        }
    }

    /// A map over cell centres (segment times, bin frequencies): the edges lie half-way
    /// between centres and half a step beyond the first and last.
    pub fn from_centres(x: &[f64], y: &[f64], values: &[f64], color: Axis) -> Self {
        HeatMap::new(&edges_of(x), &edges_of(y), values, color)
    }

    /// Number of columns (cells along x).
    pub fn n_x(&self) -> usize {
        self.x_edges.len().saturating_sub(1)
    }

    /// Number of rows (cells along y).
    pub fn n_y(&self) -> usize {
        self.y_edges.len().saturating_sub(1)
    }

    /// The value of cell (`i` along x, `j` along y).
    pub fn value(&self, i: usize, j: usize) -> f64 {
        self.values[i * self.n_y() + j]
    }

    /// The grid as drawn: x edges, y edges and x-major values after merging groups of cells
    /// (the type's docs); the grid itself when it is small enough.
    pub fn display_grid(&self) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let h = self;
        let (nx, ny) = (h.n_x(), h.n_y());
        let gx = nx.div_ceil(HeatMap::MAX_COLUMNS).max(1);
        let gy = ny.div_ceil(HeatMap::MAX_ROWS).max(1);
        let group_edges = |e: &[f64], n: usize, g: usize| -> Vec<f64> {
            let mut out: Vec<f64> = (0..n.div_ceil(g)).map(|k| e[k * g]).collect();
            if n > 0 {
                out.push(e[n]);
            }
            out
        };
        let (xe, ye) = (
            group_edges(&h.x_edges, nx, gx),
            group_edges(&h.y_edges, ny, gy),
        );
        let (dx, dy) = (nx.div_ceil(gx), ny.div_ceil(gy));
        let mut values = Vec::with_capacity(dx * dy);
        for i in 0..dx {
            for j in 0..dy {
                let (mut sum, mut count) = (0.0, 0usize);
                for ii in i * gx..((i + 1) * gx).min(nx) {
                    for jj in j * gy..((j + 1) * gy).min(ny) {
                        let v = h.value(ii, jj);
                        if v.is_finite() {
                            sum += v;
                            count += 1;
                        }
                    }
                }
                values.push(if count == 0 {
                    f64::NAN
                } else {
                    sum / count as f64
                });
            }
        }
        (xe, ye, values)
    }

    /// The colour bar's axis.
    pub fn color_axis(&self) -> &Axis {
        &self.color
    }

    /// The colour range: fixed, or fitted to the finite values (see the type's docs).
    pub fn color_range(&self) -> (f64, f64) {
        let log = self.color.scale == Scale::Log;
        if let Some((lo, hi)) = self.color.range {
            return crate::report::ticks::sanitize_range(lo, hi, log);
        }
        let usable = |v: &&f64| v.is_finite() && (!log || **v > 0.0);
        let hi = self
            .values
            .iter()
            .filter(usable)
            .fold(f64::NEG_INFINITY, |a, &b| a.max(b));
        let mut lo = self
            .values
            .iter()
            .filter(usable)
            .fold(f64::INFINITY, |a, &b| a.min(b));
        if log {
            let decades = self.color.max_decades.unwrap_or(Self::DEFAULT_DECADES);
            lo = lo.max(hi / 10f64.powf(decades));
        }
        crate::report::ticks::sanitize_range(lo, hi, log)
    }

    /// The colour step (`0..LEVELS`) of `v` in the range `(lo, hi)`; `None` for a gap.
    pub fn level(&self, v: f64, (lo, hi): (f64, f64)) -> Option<usize> {
        let log = self.color.scale == Scale::Log;
        if !v.is_finite() || (log && v <= 0.0) {
            return None;
        }
        let u = if log {
            (v.log10() - lo.log10()) / (hi.log10() - lo.log10())
        } else {
            (v - lo) / (hi - lo)
        };
        let u = if u.is_finite() {
            u.clamp(0.0, 1.0)
        } else {
            0.5
        };
        Some((u * (Self::LEVELS - 1) as f64).round() as usize)
    }

    /// The colour of step `level` (viridis, `0` darkest).
    pub fn level_color(level: usize) -> Color {
        viridis(level.min(Self::LEVELS - 1) as f64 / (Self::LEVELS - 1) as f64)
    }
}

/// Cell edges around centres: midpoints, and half a step beyond the ends (one centre: ± ½).
fn edges_of(c: &[f64]) -> Vec<f64> {
    match c.len() {
        0 => Vec::new(),
        1 => vec![c[0] - 0.5, c[0] + 0.5],
        n => {
            let mut e = Vec::with_capacity(n + 1);
            e.push(c[0] - (c[1] - c[0]) / 2.0);
            e.extend(c.windows(2).map(|w| (w[0] + w[1]) / 2.0));
            e.push(c[n - 1] + (c[n - 1] - c[n - 2]) / 2.0);
            e
        }
    }
}

/// Viridis (matplotlib's), linear between nine stops at `u = 0, 1/8, …, 1`.
fn viridis(u: f64) -> Color {
    const STOPS: [(u8, u8, u8); 9] = [
        (0x44, 0x01, 0x54),
        (0x47, 0x2c, 0x7a),
        (0x3b, 0x51, 0x8b),
        (0x2c, 0x71, 0x8e),
        (0x21, 0x90, 0x8d),
        (0x27, 0xad, 0x81),
        (0x5c, 0xc8, 0x63),
        (0xaa, 0xdc, 0x32),
        (0xfd, 0xe7, 0x25),
    ];
    let x = u.clamp(0.0, 1.0) * 8.0;
    let i = (x.floor() as usize).min(7);
    let f = x - i as f64;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    let mix = |p: u8, q: u8| (p as f64 + (q as f64 - p as f64) * f).round() as u8;
    Color::rgb(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// One plot area with its y axis; the x axis belongs to the [`Figure`].
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    pub(crate) y: Axis,
    pub(crate) series: Vec<Series>,
    pub(crate) bars: Option<Bars>,
    pub(crate) heat: Option<HeatMap>,
    pub(crate) notes: Vec<Annotation>,
    pub(crate) height: Option<f64>,
}

impl Panel {
    /// Adds a series.
    pub fn add(&mut self, series: Series) -> &mut Self {
        self.series.push(series);
        self
    }

    /// Adds a line (see [`Series::line`]).
    pub fn line(&mut self, label: impl Into<String>, x: &[f64], y: &[f64]) -> &mut Self {
        self.add(Series::line(label, x, y))
    }

    /// Adds markers (see [`Series::points`]).
    pub fn points(&mut self, label: impl Into<String>, x: &[f64], y: &[f64]) -> &mut Self {
        self.add(Series::points(label, x, y))
    }

    /// Adds a line with markers (see [`Series::line_points`]).
    pub fn line_points(&mut self, label: impl Into<String>, x: &[f64], y: &[f64]) -> &mut Self {
        self.add(Series::line_points(label, x, y))
    }

    /// Adds one group of bars (one value per category of [`Figure::bars`]); missing values
    /// are left out, extra ones ignored.
    pub fn bar_group(&mut self, label: impl Into<String>, values: &[f64]) -> &mut Self {
        self.push_bar_group(label.into(), values, None)
    }

    /// Adds one group of bars with error bars (absolute lower and upper bounds).
    pub fn bar_group_with_errors(
        &mut self,
        label: impl Into<String>,
        values: &[f64],
        lower: &[f64],
        upper: &[f64],
    ) -> &mut Self {
        self.push_bar_group(label.into(), values, Some((lower.to_vec(), upper.to_vec())))
    }

    fn push_bar_group(
        &mut self,
        label: String,
        values: &[f64],
        err: Option<(Vec<f64>, Vec<f64>)>,
    ) -> &mut Self {
        let bars = self.bars.get_or_insert_with(Bars::default);
        let n = bars.categories.len();
        let fit = |v: &[f64]| {
            let mut v = v[..v.len().min(n)].to_vec();
            v.resize(n, f64::NAN);
            v
        };
        bars.groups.push(BarGroup {
            label,
            values: fit(values),
            err: err.map(|(l, u)| (fit(&l), fit(&u))),
            color: None,
        });
        self
    }

    /// Colours the most recently added bar group.
    pub fn bar_color(&mut self, color: Color) -> &mut Self {
        if let Some(g) = self.bars.as_mut().and_then(|b| b.groups.last_mut()) {
            g.color = Some(color);
        }
        self
    }

    /// Prints each bar's value above it with `digits` significant digits (on by default
    /// with 3 digits; 0 turns it off).
    pub fn bar_values(&mut self, digits: usize) -> &mut Self {
        if let Some(b) = self.bars.as_mut() {
            b.value_digits = Some(digits);
        }
        self
    }

    /// Sets the panel's heat map (drawn under its series, with a colour bar at the right).
    pub fn heat_map(&mut self, heat: HeatMap) -> &mut Self {
        self.heat = Some(heat);
        self
    }

    /// Writes `text` at data point (x, y).
    pub fn text(&mut self, x: f64, y: f64, text: impl Into<String>, anchor: Anchor) -> &mut Self {
        self.notes.push(Annotation::Text {
            x,
            y,
            text: text.into(),
            anchor,
        });
        self
    }

    /// A horizontal reference line at `y` with a label at its right end (may be empty).
    /// The automatic y range includes it.
    pub fn hline(&mut self, y: f64, label: impl Into<String>) -> &mut Self {
        self.notes.push(Annotation::HLine {
            y,
            label: label.into(),
        });
        self
    }

    /// A vertical reference line at `x` with a label at its top (may be empty).
    /// The automatic x range includes it.
    pub fn vline(&mut self, x: f64, label: impl Into<String>) -> &mut Self {
        self.notes.push(Annotation::VLine {
            x,
            label: label.into(),
        });
        self
    }

    /// A reference line through (x0, y0) across the panel with slope `slope` in axis
    /// coordinates (log₁₀ of the value on a log axis): on log–log axes, the power law
    /// `y = y0·(x/x0)^slope` — the IEEE 952 slope lines (−½ for angle random walk at τ = 1 s,
    /// +½ for rate random walk at τ = 3 s, 0 for bias instability). The point is marked and
    /// labelled.
    pub fn slope_line(
        &mut self,
        x0: f64,
        y0: f64,
        slope: f64,
        label: impl Into<String>,
    ) -> &mut Self {
        self.notes.push(Annotation::Slope {
            x0,
            y0,
            slope,
            label: label.into(),
        });
        self
    }

    /// Sets the plot-area height in px (default: 300 for a single panel, less when stacked).
    pub fn height(&mut self, px: f64) -> &mut Self {
        if px.is_finite() && px >= 40.0 {
            self.height = Some(px);
        }
        self
    }
}

/// Whether a PSD figure shows power or amplitude density.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Density {
    /// One-sided power spectral density, unit²/Hz.
    Power,
    /// Amplitude spectral density, unit/√Hz (the square root of the PSD).
    Amplitude,
}

/// A figure: a title, stacked panels sharing one x axis, a caption, and a legend built from
/// the series labels (a label used in several panels appears once and keeps its colour).
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    pub(crate) title: String,
    pub(crate) caption: String,
    pub(crate) x: Axis,
    pub(crate) panels: Vec<Panel>,
    pub(crate) width: f64,
}

/// Default drawing width in px (the SVG scales to the page; all figures share it).
pub const FIGURE_WIDTH_PX: f64 = 720.0;

impl Figure {
    /// An empty figure with the given x axis; add panels with [`Figure::panel`].
    pub fn new(title: impl Into<String>, x: Axis) -> Self {
        Figure {
            title: title.into(),
            caption: String::new(),
            x,
            panels: Vec::new(),
            width: FIGURE_WIDTH_PX,
        }
    }

    /// A single-panel x–y figure (sweeps, comparisons).
    pub fn xy(title: impl Into<String>, x: Axis, y: Axis) -> Self {
        let mut f = Figure::new(title, x);
        f.panel(y);
        f
    }

    /// A time series: x is time in seconds, one panel with axis `y` (add more with
    /// [`Figure::panel`] for other quantities).
    pub fn time_series(title: impl Into<String>, y: Axis) -> Self {
        Figure::xy(title, Axis::time_s(), y)
    }

    /// A spectral density on log–log axes over frequency in Hz. `unit` is the signal's unit
    /// (e.g. "°/s"); the y axis reads `(°/s)²/Hz` for [`Density::Power`] and `°/s/√Hz` for
    /// [`Density::Amplitude`]. The automatic y range spans at most 10 decades of power
    /// (5 of amplitude) below the highest value; see [`Axis::max_decades`].
    pub fn psd(title: impl Into<String>, unit: &str, density: Density) -> Self {
        let (label, unit, decades) = match density {
            Density::Power => ("Power spectral density", power_unit(unit), 10.0),
            Density::Amplitude => ("Amplitude spectral density", format!("{unit}/√Hz"), 5.0),
        };
        Figure::xy(
            title,
            Axis::frequency_hz_log(),
            Axis::log(label, unit).max_decades(decades),
        )
    }

    /// An Allan deviation on log–log axes: averaging time τ in s against deviation in `unit`.
    pub fn allan(title: impl Into<String>, unit: &str) -> Self {
        Figure::xy(
            title,
            Axis::log("Averaging time τ", "s"),
            Axis::log("Allan deviation", unit),
        )
    }

    /// A Bode plot: gain in dB above phase in degrees, over frequency in Hz on a log axis.
    /// Add curves with [`Figure::bode_line`].
    pub fn bode(title: impl Into<String>) -> Self {
        let mut f = Figure::new(title, Axis::frequency_hz_log());
        f.panel(Axis::linear("Gain", "dB")).height(190.0);
        f.panel(Axis::linear("Phase", "°").angles()).height(190.0);
        f
    }

    /// Adds one response to a Bode figure: the gain to the first panel and the phase to the
    /// second, under one legend entry.
    pub fn bode_line(
        &mut self,
        label: impl Into<String>,
        freq_hz: &[f64],
        gain_db: &[f64],
        phase_deg: &[f64],
    ) -> &mut Self {
        self.bode_series(
            Series::line(label, freq_hz, gain_db),
            Series::line("", freq_hz, phase_deg),
        )
    }

    /// Adds gain and phase series to a Bode figure; the phase series takes the gain series'
    /// label and style, so both panels show the same curve.
    pub fn bode_series(&mut self, gain: Series, phase: Series) -> &mut Self {
        while self.panels.len() < 2 {
            self.panel(Axis::linear("", ""));
        }
        let phase = Series {
            label: gain.label.clone(),
            color: gain.color,
            dash: gain.dash,
            width: gain.width,
            marker: gain.marker,
            mark: gain.mark,
            opacity: gain.opacity,
            in_legend: gain.in_legend,
            autoscale: gain.autoscale,
            ..phase
        };
        self.panels[0].add(gain);
        self.panels[1].add(phase);
        self
    }

    /// A heat map figure: `heat` over axes `x` and `y`, both fitted tightly to its cells.
    pub fn heat_map(title: impl Into<String>, x: Axis, y: Axis, heat: HeatMap) -> Self {
        let mut f = Figure::new(title, x.tight());
        f.panel(y.tight()).heat_map(heat);
        f
    }

    /// A spectrogram: time in s along x, frequency in Hz along y (linear), power spectral
    /// density on a log colour scale in `power_unit(unit)` ([`power_unit`]). `power` is
    /// time-major (one periodogram per segment), as `gyroaid_analysis::views` stores it.
    pub fn spectrogram(
        title: impl Into<String>,
        time_s: &[f64],
        frequency_hz: &[f64],
        power: &[f64],
        unit: &str,
    ) -> Self {
        let color = Axis::log("Power spectral density", power_unit(unit));
        Figure::heat_map(
            title,
            Axis::time_s(),
            Axis::linear("Frequency", "Hz"),
            HeatMap::from_centres(time_s, frequency_hz, power, color),
        )
    }

    /// A grouped bar chart over the given categories (e.g. one per filter), y axis from zero.
    /// Add groups with [`Panel::bar_group`] on [`Figure::plot`].
    pub fn bars<S: AsRef<str>>(title: impl Into<String>, categories: &[S], y: Axis) -> Self {
        let mut f = Figure::new(title, Axis::linear("", ""));
        let p = f.panel(y.include_zero());
        p.bars = Some(Bars {
            categories: categories.iter().map(|c| c.as_ref().to_string()).collect(),
            groups: Vec::new(),
            value_digits: None,
        });
        f
    }

    /// Adds a panel below the others with y axis `y` and returns it.
    pub fn panel(&mut self, y: Axis) -> &mut Panel {
        self.panels.push(Panel {
            y,
            series: Vec::new(),
            bars: None,
            heat: None,
            notes: Vec::new(),
            height: None,
        });
        self.panels.last_mut().expect("just pushed")
    }

    /// The first panel (created with an unlabelled linear y axis if there is none).
    pub fn plot(&mut self) -> &mut Panel {
        if self.panels.is_empty() {
            self.panel(Axis::linear("", ""));
        }
        &mut self.panels[0]
    }

    /// The `i`-th panel from the top, if it exists.
    pub fn panel_mut(&mut self, i: usize) -> Option<&mut Panel> {
        self.panels.get_mut(i)
    }

    /// Sets the caption printed under the figure.
    pub fn caption(&mut self, text: impl Into<String>) -> &mut Self {
        self.caption = text.into();
        self
    }

    /// Sets the drawing width in px (default [`FIGURE_WIDTH_PX`]).
    pub fn width(&mut self, px: f64) -> &mut Self {
        if px.is_finite() && px >= 200.0 {
            self.width = px;
        }
        self
    }

    /// The title.
    pub fn title(&self) -> &str {
        &self.title
    }
}

/// `u²/Hz`, with parentheses around a compound unit: `(°/s)²/Hz`, `g²/Hz`.
pub fn power_unit(unit: &str) -> String {
    if unit.is_empty() {
        "1/Hz".to_string()
    } else if unit.chars().any(|c| "/·* ".contains(c)) {
        format!("({unit})²/Hz")
    } else {
        format!("{unit}²/Hz")
    }
}
