//! The HTML report: one self-contained file with inline CSS and inline SVG figures.
//!
//! A command builds a [`Report`] from its result structs (the report recomputes nothing,
//! docs/architecture.md): sections with headings, paragraphs, notes, tables whose column
//! headers carry units, [`Figure`]s, a "conditions and assumptions" box, and a footer with the
//! gyroaid version and the command line. [`Report::render`] returns the page as a `String`;
//! the caller writes it (atomically, through the CLI's `io` module).
//!
//! ```
//! use gyroaid::report::{Axis, Cell, Density, Figure, Report, Table};
//!
//! let f_hz: Vec<f64> = (1..400).map(|i| i as f64).collect();
//! let psd: Vec<f64> = f_hz.iter().map(|f| 2.5e-5 / (1.0 + (f / 50.0).powi(4))).collect();
//!
//! let mut report = Report::new("Noise analysis");
//! report
//!     .subtitle("Static recording, 800 Hz, 60 s")
//!     .condition("Sample rate", "800 Hz")
//!     .condition_with_source("Gyro bandwidth", "first-order, 50 Hz", "assumed");
//!
//! let mut fig = Figure::psd("Gyro PSD", "°/s", Density::Power);
//! fig.plot().line("gyro x", &f_hz, &psd).vline(50.0, "50 Hz");
//! fig.caption("Welch, periodic Hann, 4096-point segments, 50 % overlap.");
//!
//! let mut table = Table::new("Noise levels");
//! table
//!     .column("Signal", "")
//!     .column("Noise level", "°/s/√Hz")
//!     .row([Cell::text("raw"), Cell::num(0.00498, 3)]);
//!
//! report.section("Spectra").paragraph("The gyro is flat below 50 Hz.").figure(fig).table(table);
//! let html = report.render();
//! assert!(html.starts_with("<!DOCTYPE html>"));
//! ```
//!
//! # Why a hand-written SVG module and not `plotters`
//!
//! `plotters` (0.3.7, `svg_backend`, no `ttf`) was evaluated against what a report needs:
//!
//! - Without a font backend its layout guesses every label as `0.7 em × byte count`, so
//!   margins for `°/s/√Hz`-style labels (multi-byte UTF-8) come out far too wide, and tick
//!   labels cannot be measured at all for overlap thinning.
//! - Its backend coordinates are integer pixels (`(i32, i32)`): a NaN or ±∞ sample casts to 0
//!   or `i32::MAX` and draws a spurious segment to the plot edge instead of a gap.
//! - It has no per-pixel min/max decimation (a 10⁶-point trace would be written whole, ~15 MB
//!   of SVG), no decade labels with superscript exponents or labelled minor ticks on narrow log
//!   axes, no shared-x stacked panels with one legend (Bode plots), and error bars need its
//!   extra `errorbar` feature.
//!
//! The module here is about 1 500 lines: nice-number and decade ticks (`ticks`), M4
//! decimation (`decimate`), escaping and text-width estimates (`svg`), and the drawing
//! (`render`). Text is left to the browser's font (a system font stack), coordinates are
//! floats, gaps break lines, every string is escaped, and the output is deterministic.
//!
//! # Conventions
//!
//! - Figures are drawn on a fixed 720-px-wide canvas and scale to the page (`viewBox`).
//! - Axis titles read `Quantity [unit]`, as in the CSV headers (docs/design.md §4).
//! - Series colours come from the Okabe–Ito palette ([`PALETTE`]), assigned per distinct
//!   legend label across all panels of a figure; marker shapes differ too.
//! - Non-finite values and non-positive values on a log axis are gaps, never errors.

mod decimate;
mod html;
mod plot;
mod render;
mod svg;
mod ticks;

pub use plot::{
    Anchor, Axis, BarGroup, Bars, Color, Dash, Density, FIGURE_WIDTH_PX, Figure, HeatMap, Marker,
    PALETTE, Panel, Scale, Series, power_unit,
};
pub use svg::escape;

/// The Content-Security-Policy every report carries: nothing may be fetched or run, only the
/// inline style sheet applies. A report therefore makes no network request when opened.
pub const CONTENT_SECURITY_POLICY: &str =
    "default-src 'none'; style-src 'unsafe-inline'; img-src data:";

/// Formats `v` with `digits` significant digits: plain decimals for 10⁻⁴ ≤ |v| < 10⁶,
/// `m×10ⁿ` outside, typographic minus, "—" for a non-finite value.
///
/// `format_sig(0.0012534, 3)` is `"0.00125"`, `format_sig(-2.5e-7, 2)` is `"−2.5×10⁻⁷"`.
pub fn format_sig(v: f64, digits: usize) -> String {
    fmt_sig(v, digits)
}

pub(crate) fn fmt_sig(v: f64, digits: usize) -> String {
    if !v.is_finite() {
        return "—".to_string();
    }
    let digits = digits.clamp(1, 17);
    if v == 0.0 {
        return "0".to_string();
    }
    // The exponent after rounding to `digits` (9.996 at 3 digits is 10.0, exponent 1).
    let sci = format!("{:.*e}", digits - 1, v);
    let (mant, exp) = sci.split_once('e').unwrap_or((&sci, "0"));
    let exp: i32 = exp.parse().unwrap_or(0);
    let s = if (-4..6).contains(&exp) {
        let decimals = (digits as i32 - 1 - exp).max(0) as usize;
        format!("{v:.decimals$}")
    } else {
        format!("{mant}×10{}", ticks::superscript(exp))
    };
    ticks::minus(s)
}

/// One entry of the conditions box: a quantity, its value, and where the value comes from.
#[derive(Debug, Clone, PartialEq)]
pub struct Condition {
    /// What it is ("Sample rate").
    pub name: String,
    /// Its value with unit ("800 Hz").
    pub value: String,
    /// Where it comes from ("paper", "assumed", "measured", "platform file"); may be empty.
    pub source: String,
}

/// Tone of a table cell: how a result compares with its target.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Tone {
    /// Plain.
    #[default]
    Normal,
    /// Meets the target (green, bold).
    Good,
    /// Misses the target (red, bold).
    Bad,
    /// Secondary information (grey).
    Dim,
}

/// The content of a table cell.
#[derive(Debug, Clone, PartialEq)]
pub enum CellValue {
    /// Text, left-aligned.
    Text(String),
    /// A number with this many significant digits, right-aligned.
    Sig(f64, usize),
    /// A number with this many decimals, right-aligned.
    Fixed(f64, usize),
    /// Nothing.
    Empty,
}

/// A table cell: a value and a tone.
#[derive(Debug, Clone, PartialEq)]
pub struct Cell {
    /// What the cell shows.
    pub value: CellValue,
    /// How it is emphasized.
    pub tone: Tone,
}

impl Cell {
    /// Text.
    pub fn text(s: impl Into<String>) -> Self {
        Cell {
            value: CellValue::Text(s.into()),
            tone: Tone::Normal,
        }
    }
    /// A number with `digits` significant digits (see [`format_sig`]).
    pub fn num(v: f64, digits: usize) -> Self {
        Cell {
            value: CellValue::Sig(v, digits),
            tone: Tone::Normal,
        }
    }
    /// A number with a fixed number of decimals.
    pub fn fixed(v: f64, decimals: usize) -> Self {
        Cell {
            value: CellValue::Fixed(v, decimals),
            tone: Tone::Normal,
        }
    }
    /// An empty cell.
    pub fn empty() -> Self {
        Cell {
            value: CellValue::Empty,
            tone: Tone::Normal,
        }
    }
    /// Marks the cell as meeting its target.
    pub fn good(mut self) -> Self {
        self.tone = Tone::Good;
        self
    }
    /// Marks the cell as missing its target.
    pub fn bad(mut self) -> Self {
        self.tone = Tone::Bad;
        self
    }
    /// Marks the cell as secondary.
    pub fn dim(mut self) -> Self {
        self.tone = Tone::Dim;
        self
    }
    /// Good if `ok`, bad otherwise.
    pub fn pass(self, ok: bool) -> Self {
        if ok { self.good() } else { self.bad() }
    }
    pub(crate) fn is_numeric(&self) -> bool {
        matches!(self.value, CellValue::Sig(..) | CellValue::Fixed(..))
    }
    pub(crate) fn display(&self) -> String {
        match &self.value {
            CellValue::Text(s) => s.clone(),
            CellValue::Sig(v, d) => fmt_sig(*v, *d),
            CellValue::Fixed(v, d) if v.is_finite() => ticks::minus(format!("{v:.d$}")),
            CellValue::Fixed(..) => "—".to_string(),
            CellValue::Empty => String::new(),
        }
    }
}

impl From<&str> for Cell {
    fn from(s: &str) -> Self {
        Cell::text(s)
    }
}

impl From<String> for Cell {
    fn from(s: String) -> Self {
        Cell::text(s)
    }
}

impl From<f64> for Cell {
    /// Four significant digits.
    fn from(v: f64) -> Self {
        Cell::num(v, 4)
    }
}

/// A table column: its name and unit (shown under the name; empty for none).
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    /// Header text.
    pub name: String,
    /// Unit, shown under the header.
    pub unit: String,
}

/// A table with a caption, unit-carrying column headers, rows and an optional footnote.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Table {
    pub(crate) caption: String,
    pub(crate) columns: Vec<Column>,
    pub(crate) rows: Vec<Vec<Cell>>,
    pub(crate) footnote: String,
}

impl Table {
    /// An empty table with a caption (printed above it, numbered).
    pub fn new(caption: impl Into<String>) -> Self {
        Table {
            caption: caption.into(),
            ..Table::default()
        }
    }

    /// Adds a column; `unit` may be empty.
    pub fn column(&mut self, name: impl Into<String>, unit: impl Into<String>) -> &mut Self {
        self.columns.push(Column {
            name: name.into(),
            unit: unit.into(),
        });
        self
    }

    /// Adds a row; a short row is padded with empty cells, extra cells are dropped.
    pub fn row<I, C>(&mut self, cells: I) -> &mut Self
    where
        I: IntoIterator<Item = C>,
        C: Into<Cell>,
    {
        let mut row: Vec<Cell> = cells.into_iter().map(Into::into).collect();
        row.resize(self.columns.len(), Cell::empty());
        self.rows.push(row);
        self
    }

    /// A note printed under the table (sources, definitions).
    pub fn footnote(&mut self, text: impl Into<String>) -> &mut Self {
        self.footnote = text.into();
        self
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// Whether the table has no rows.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }
}

/// Kind of a highlighted note.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NoteKind {
    /// Information ("Note").
    Info,
    /// Something the reader must not miss ("Caution"): a deviation from the paper, an
    /// assumption that changes a number.
    Warning,
}

/// One block of a section.
#[derive(Debug, Clone, PartialEq)]
pub enum Block {
    /// A paragraph of text.
    Paragraph(String),
    /// A sub-heading.
    Subheading(String),
    /// A highlighted note.
    Note(NoteKind, String),
    /// A list of name–value pairs (a results summary).
    Facts(Vec<(String, String)>),
    /// A table.
    Table(Table),
    /// A figure.
    Figure(Box<Figure>),
}

/// A numbered section: a heading and its blocks in order.
#[derive(Debug, Clone, PartialEq)]
pub struct Section {
    pub(crate) heading: String,
    pub(crate) blocks: Vec<Block>,
}

impl Section {
    /// A paragraph (plain text; markup is escaped).
    pub fn paragraph(&mut self, text: impl Into<String>) -> &mut Self {
        self.blocks.push(Block::Paragraph(text.into()));
        self
    }

    /// A sub-heading inside the section.
    pub fn subheading(&mut self, text: impl Into<String>) -> &mut Self {
        self.blocks.push(Block::Subheading(text.into()));
        self
    }

    /// An informational note box.
    pub fn note(&mut self, text: impl Into<String>) -> &mut Self {
        self.blocks.push(Block::Note(NoteKind::Info, text.into()));
        self
    }

    /// A caution box: where a result departs from the paper or rests on an assumption.
    pub fn warning(&mut self, text: impl Into<String>) -> &mut Self {
        self.blocks
            .push(Block::Note(NoteKind::Warning, text.into()));
        self
    }

    /// Name–value pairs, e.g. `[("Noise level", "0.00125 °/s/√Hz")]`.
    pub fn facts<K: Into<String>, V: Into<String>>(
        &mut self,
        pairs: impl IntoIterator<Item = (K, V)>,
    ) -> &mut Self {
        self.blocks.push(Block::Facts(
            pairs
                .into_iter()
                .map(|(k, v)| (k.into(), v.into()))
                .collect(),
        ));
        self
    }

    /// A table (numbered "Table n").
    pub fn table(&mut self, table: Table) -> &mut Self {
        self.blocks.push(Block::Table(table));
        self
    }

    /// A figure (numbered "Figure n").
    pub fn figure(&mut self, figure: Figure) -> &mut Self {
        self.blocks.push(Block::Figure(Box::new(figure)));
        self
    }

    /// The heading.
    pub fn heading(&self) -> &str {
        &self.heading
    }

    /// The blocks in order.
    pub fn blocks(&self) -> &[Block] {
        &self.blocks
    }
}

/// A report under construction; [`Report::render`] turns it into one HTML page.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    pub(crate) title: String,
    pub(crate) subtitle: String,
    pub(crate) conditions: Vec<Condition>,
    pub(crate) sections: Vec<Section>,
    pub(crate) version: String,
    pub(crate) command_line: String,
    pub(crate) generated: String,
}

impl Report {
    /// A report with a title; the footer names this gyroaid version and the command line of
    /// the running process (replace it with [`Report::command_line`]).
    pub fn new(title: impl Into<String>) -> Self {
        Report {
            title: title.into(),
            subtitle: String::new(),
            conditions: Vec::new(),
            sections: Vec::new(),
            version: env!("CARGO_PKG_VERSION").to_string(),
            command_line: shell_join(std::env::args()),
            generated: String::new(),
        }
    }

    /// A line under the title.
    pub fn subtitle(&mut self, text: impl Into<String>) -> &mut Self {
        self.subtitle = text.into();
        self
    }

    /// Adds an entry to the "Conditions and assumptions" box.
    pub fn condition(&mut self, name: impl Into<String>, value: impl Into<String>) -> &mut Self {
        self.condition_with_source(name, value, "")
    }

    /// Adds an entry with its source ("paper", "assumed", "measured", …).
    pub fn condition_with_source(
        &mut self,
        name: impl Into<String>,
        value: impl Into<String>,
        source: impl Into<String>,
    ) -> &mut Self {
        self.conditions.push(Condition {
            name: name.into(),
            value: value.into(),
            source: source.into(),
        });
        self
    }

    /// Sets the command line shown in the footer (arguments are quoted for a POSIX shell).
    pub fn command_line<I, S>(&mut self, args: I) -> &mut Self
    where
        I: IntoIterator<Item = S>,
        S: AsRef<str>,
    {
        self.command_line = shell_join(args);
        self
    }

    /// A "generated" note under the title, e.g. a UTC timestamp. Empty by default, which keeps
    /// the output byte-for-byte reproducible.
    pub fn generated(&mut self, text: impl Into<String>) -> &mut Self {
        self.generated = text.into();
        self
    }

    /// Appends a section and returns it for filling in.
    pub fn section(&mut self, heading: impl Into<String>) -> &mut Section {
        self.sections.push(Section {
            heading: heading.into(),
            blocks: Vec::new(),
        });
        self.sections.last_mut().expect("just pushed")
    }

    /// The sections so far.
    pub fn sections(&self) -> &[Section] {
        &self.sections
    }

    /// Number of figures in all sections.
    pub fn figure_count(&self) -> usize {
        self.sections
            .iter()
            .flat_map(|s| &s.blocks)
            .filter(|b| matches!(b, Block::Figure(_)))
            .count()
    }
}

/// Joins arguments into a command line a POSIX shell would split back the same way.
fn shell_join<I, S>(args: I) -> String
where
    I: IntoIterator<Item = S>,
    S: AsRef<str>,
{
    let mut out = String::new();
    for (i, a) in args.into_iter().enumerate() {
        let a = a.as_ref();
        if i > 0 {
            out.push(' ');
        }
        let plain = !a.is_empty()
            && a.chars()
                .all(|c| c.is_ascii_alphanumeric() || "-_./=:,+@%^".contains(c) || !c.is_ascii());
        if plain {
            out.push_str(a);
        } else {
            out.push('\'');
            out.push_str(&a.replace('\'', "'\\''"));
            out.push('\'');
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn significant_digits() {
        assert_eq!(format_sig(0.0012534, 3), "0.00125");
        assert_eq!(format_sig(-2.5e-7, 2), "−2.5×10⁻⁷");
        assert_eq!(format_sig(9.996, 3), "10.0");
        assert_eq!(format_sig(123456.0, 3), "123456");
        assert_eq!(format_sig(1.5e6, 3), "1.50×10⁶");
        assert_eq!(format_sig(f64::NAN, 3), "—");
        assert_eq!(format_sig(0.0, 3), "0");
    }

    #[test]
    fn command_lines_are_quoted_for_the_shell() {
        assert_eq!(
            shell_join(["gyroaid", "noise", "--out", "my dir", "it's"]),
            "gyroaid noise --out 'my dir' 'it'\\''s'"
        );
    }
}
