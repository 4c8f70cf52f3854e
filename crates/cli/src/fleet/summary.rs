//! The summary table of a multi-log run: one row per log and column (or axis, or signal and
//! frequency), read from each log's result JSON, so every value is the one its own
//! `results.json` holds; every header cell carries its unit (`arw_n_fit[deg/sqrt(h)]`).
//! Written as `summary.csv` and `summary.json` (and shown in `summary.html`,
//! [`super::report`]).

use serde::ser::{Serialize, SerializeMap, Serializer};
use serde_json::Value;

use super::inputs::LogInput;
use crate::io::csv_out::format_f64;

/// Which command's results the summary holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// `gyroaid noise`: a row per column.
    Noise,
    /// `gyroaid filter`: a row per axis.
    Filter,
    /// `gyroaid delay`: a row per signal and frequency.
    Delay,
    /// `gyroaid tune`: a row per axis.
    Tune,
}

/// Where a column's value comes from in a log's result JSON.
#[derive(Debug, Clone)]
enum Src {
    /// A JSON pointer into the whole result (`/sample_rate_hz`).
    Top(String),
    /// A pointer into the row's item (`/mean_deg_s` of one entry of `columns`).
    Item(String),
    /// A pointer into the row's sub-item (one frequency of a delay signal).
    Sub(String),
    /// The duration `samples / sample_rate_hz`, s (for results that do not carry it).
    Duration,
}

/// A summary column: its name, unit (empty for a plain number or text) and source.
#[derive(Debug, Clone)]
struct Col(String, &'static str, Src);

use Src::{Duration, Item, Sub, Top};

fn col(name: impl Into<String>, unit: &'static str, from: Src) -> Col {
    Col(name.into(), unit, from)
}
fn top(p: &str) -> Src {
    Top(p.into())
}
fn item(p: impl Into<String>) -> Src {
    Item(p.into())
}
fn sub(p: &str) -> Src {
    Sub(p.into())
}
/// Columns read from the row's item, as (name, unit, JSON pointer).
fn items<'a>(list: &'a [(&str, &'static str, &str)]) -> impl Iterator<Item = Col> + 'a {
    list.iter().map(|&(name, unit, p)| col(name, unit, item(p)))
}

/// The IEEE-952 terms in the units `noise` prints them in, as (summary name, JSON key, unit).
const TERMS: [(&str, &str, &str); 6] = [
    ("arw_n", "angle_random_walk_deg_rt_h", "deg/sqrt(h)"),
    ("white_density", "white_density_deg_s_rt_hz", "deg/s/rtHz"),
    ("bias_instability_b", "bias_instability_deg_h", "deg/h"),
    (
        "rate_random_walk_k",
        "rate_random_walk_deg_h_rt_h",
        "deg/h/sqrt(h)",
    ),
    ("quantization_q", "quantization_urad", "urad"),
    ("rate_ramp_r", "rate_ramp_deg_h2", "deg/h^2"),
];

impl Kind {
    /// The command's name.
    pub fn command(self) -> &'static str {
        match self {
            Kind::Noise => "noise",
            Kind::Filter => "filter",
            Kind::Delay => "delay",
            Kind::Tune => "tune",
        }
    }

    /// The kind of a command name.
    pub fn from_command(name: &str) -> Option<Kind> {
        [Kind::Noise, Kind::Filter, Kind::Delay, Kind::Tune]
            .into_iter()
            .find(|k| k.command() == name)
    }

    /// Whether the command writes `results.json` into its folder itself (else the runner
    /// does).
    pub fn writes_results_json(self) -> bool {
        matches!(self, Kind::Noise | Kind::Delay)
    }

    /// Whether the run's notes come only from what it printed on standard error (its JSON
    /// carries none).
    fn notes_from_stderr(self) -> bool {
        self == Kind::Delay
    }

    /// The JSON pointers to a result's rows (and, for delay, to each row's sub-rows).
    fn items(self) -> (&'static str, Option<&'static str>) {
        match self {
            Kind::Noise => ("/columns", None),
            Kind::Filter | Kind::Tune => ("/axes", None),
            Kind::Delay => ("/signals", Some("/at")),
        }
    }

    /// Where the notes of a row are in the result (text or array of text).
    fn notes(self) -> Option<Src> {
        match self {
            Kind::Noise => Some(item("/warnings")),
            Kind::Filter | Kind::Tune => Some(top("/notes")),
            Kind::Delay => None,
        }
    }

    fn columns(self) -> Vec<Col> {
        let mut c = Vec::new();
        match self {
            Kind::Noise => {
                c.push(col("column", "", item("/column")));
                c.extend(common());
                c.extend([
                    col("band_lo", "Hz", top("/settings/band_hz/0")),
                    col("band_hi", "Hz", top("/settings/band_hz/1")),
                ]);
                c.extend(items(&[
                    ("mean", "deg/s", "/mean_deg_s"),
                    ("rms", "deg/s", "/rms_deg_s"),
                    ("paper_level", "deg/s/rtHz", "/paper_level_deg_s_rt_hz"),
                    ("band_density", "deg/s/rtHz", "/band_density_deg_s_rt_hz"),
                    ("band_rms", "deg/s", "/band_rms_deg_s"),
                    ("static", "", "/static_check/is_static"),
                    ("static_ratio", "", "/static_check/ratio"),
                ]));
                for (name, key, unit) in TERMS {
                    let fit = |field: &str| item(format!("/fit/terms/{key}/{field}"));
                    c.push(col(format!("{name}_fit"), unit, fit("value")));
                    c.push(col(format!("{name}_fit_sigma"), unit, fit("uncertainty")));
                    c.push(col(
                        format!("{name}_slope"),
                        unit,
                        item(format!("/slope_readings/{key}/value")),
                    ));
                }
                c.extend(items(&[
                    ("fit_reduced_chi2", "", "/fit/reduced_chi2"),
                    ("verdict", "", "/verdict"),
                    ("filter_r", "deg^2/s^2", "/filter_r/r_deg2_s2"),
                ]));
            }
            Kind::Filter => {
                c.extend(items(&[
                    ("axis", "", "/axis"),
                    ("gyro_column", "", "/gyro_column"),
                ]));
                c.extend(common());
                c.push(col("filter", "", top("/kind")));
                c.extend(items(&[
                    ("settings", "", "/filter"),
                    ("order", "", "/settings/order"),
                    ("cutoff", "Hz", "/settings/cutoff_hz"),
                ]));
                c.push(col("noise_source", "", top("/noise_source")));
                c.extend(items(&[
                    ("r", "deg^2/s^2", "/r_deg2_s2"),
                    ("q", "deg^2/s^4", "/q_deg2_s4"),
                    ("steady_gain", "", "/steady_gain"),
                    ("crossover", "Hz", "/crossover_hz"),
                    ("missing_gyro", "", "/missing_gyro"),
                    ("missing_accel", "", "/missing_accel"),
                    ("rejected", "", "/rejected"),
                    ("static", "", "/static_ish"),
                    ("input_level", "deg/s/rtHz", "/input_level_deg_s_rt_hz"),
                    ("output_level", "deg/s/rtHz", "/output_level_deg_s_rt_hz"),
                    ("level_ratio", "", "/level_ratio"),
                    ("input_rms", "deg/s", "/input_rms_deg_s"),
                    ("output_rms", "deg/s", "/output_rms_deg_s"),
                    ("output_column", "", "/output_column"),
                ]));
            }
            Kind::Delay => {
                c.push(col("signal", "", item("/signal")));
                c.push(col("reference", "", top("/reference")));
                c.extend([
                    col("sample_rate", "Hz", top("/sample_rate_hz")),
                    col("duration", "s", Duration),
                    col("samples", "", top("/samples")),
                ]);
                c.extend(
                    [
                        ("freq", "Hz", "/freq_hz"),
                        ("delay", "ms", "/delay_ms"),
                        ("delay_sigma", "ms", "/delay_std_error_ms"),
                        ("phase", "deg", "/phase_deg"),
                        ("gain", "", "/gain"),
                        ("gain_sigma", "", "/gain_std_error"),
                        ("gain_db", "dB", "/gain_db"),
                        ("segments", "", "/segments"),
                    ]
                    .map(|(name, unit, p)| col(name, unit, sub(p))),
                );
                c.push(col(
                    "xcorr_delay",
                    "ms",
                    item("/cross_correlation_delay_ms"),
                ));
            }
            Kind::Tune => {
                c.extend(items(&[
                    ("axis", "", "/axis"),
                    ("gyro_column", "", "/gyro_column"),
                ]));
                c.extend(common());
                c.push(col("q_source", "", top("/q_source")));
                c.extend(items(&[
                    ("gyro_mean", "deg/s", "/gyro_mean_deg_s"),
                    ("r", "deg^2/s^2", "/r_deg2_s2"),
                    ("r_welch", "deg^2/s^2", "/r_welch_deg2_s2"),
                    ("gyro_density", "deg/s/rtHz", "/gyro_density_deg_s_rt_hz"),
                    ("q", "deg^2/s^4", "/q_deg2_s4"),
                    ("spec_r", "deg^2/s^2", "/spec_r_deg2_s2"),
                    ("spec_q", "deg^2/s^4", "/spec_q_deg2_s4"),
                    ("r_ratio_to_spec", "", "/r_ratio_to_spec"),
                    ("q_ratio_to_spec", "", "/q_ratio_to_spec"),
                    ("steady_gain", "", "/steady_gain"),
                    ("crossover", "Hz", "/crossover_hz"),
                    (
                        "predicted_level",
                        "deg/s/rtHz",
                        "/predicted_level_deg_s_rt_hz",
                    ),
                ]));
            }
        }
        c
    }

    /// The column the report plots per log, and the column that names the plotted groups.
    pub fn plotted(self) -> (&'static str, &'static str) {
        match self {
            Kind::Noise => ("arw_n_fit[deg/sqrt(h)]", "column"),
            Kind::Filter => ("output_level[deg/s/rtHz]", "axis"),
            Kind::Delay => ("delay[ms]", "signal"),
            Kind::Tune => ("r[deg^2/s^2]", "axis"),
        }
    }

    /// The columns the terminal table and the report's first table show.
    pub fn key_columns(self) -> &'static [&'static str] {
        match self {
            Kind::Noise => &[
                "column",
                "samples",
                "paper_level[deg/s/rtHz]",
                "arw_n_fit[deg/sqrt(h)]",
                "bias_instability_b_fit[deg/h]",
                "rate_random_walk_k_fit[deg/h/sqrt(h)]",
            ],
            Kind::Filter => &[
                "axis",
                "filter",
                "input_level[deg/s/rtHz]",
                "output_level[deg/s/rtHz]",
                "level_ratio",
                "rejected",
            ],
            Kind::Delay => &["signal", "freq[Hz]", "delay[ms]", "gain", "xcorr_delay[ms]"],
            Kind::Tune => &[
                "axis",
                "r[deg^2/s^2]",
                "q[deg^2/s^4]",
                "steady_gain",
                "crossover[Hz]",
            ],
        }
    }
}

/// The columns every log result has.
fn common() -> [Col; 3] {
    [
        col("sample_rate", "Hz", top("/sample_rate_hz")),
        col("duration", "s", top("/duration_s")),
        col("samples", "", top("/samples")),
    ]
}

/// The header cell of a column: `name[unit]`, or `name` for a plain number or text.
fn header(col: &Col) -> String {
    if col.1.is_empty() {
        col.0.to_string()
    } else {
        format!("{}[{}]", col.0, col.1)
    }
}

/// One row: the header cells with their values, in column order.
#[derive(Debug, Clone, PartialEq)]
pub struct Row(pub Vec<(String, Value)>);

impl Row {
    /// The value of a column.
    pub fn get(&self, header: &str) -> Option<&Value> {
        self.0.iter().find(|(h, _)| h == header).map(|(_, v)| v)
    }
}

impl Serialize for Row {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut map = s.serialize_map(Some(self.0.len()))?;
        for (k, v) in &self.0 {
            map.serialize_entry(k, v)?;
        }
        map.end()
    }
}

/// The summary of a run: its header and rows.
#[derive(Debug, Clone)]
pub struct Summary {
    /// The command.
    pub kind: Kind,
    /// The header cells, in order.
    pub header: Vec<String>,
    /// The rows, logs in input order.
    pub rows: Vec<Row>,
}

/// The leading columns of every row, before the command's.
const LEAD: [&str; 4] = ["log", "format", "status", "error"];

impl Summary {
    /// An empty summary of `kind`'s results.
    pub fn new(kind: Kind) -> Self {
        let mut cells: Vec<String> = LEAD.iter().map(|s| s.to_string()).collect();
        cells.extend(kind.columns().iter().map(header));
        cells.push("notes".into());
        Summary {
            kind,
            header: cells,
            rows: Vec::new(),
        }
    }

    /// Adds the rows of one log's result.
    pub fn add_log(
        &mut self,
        log: &LogInput,
        format: Option<&str>,
        result: &Value,
        notes: &[String],
    ) {
        self.rows
            .extend(rows(self.kind, log, format, result, notes));
    }

    /// Adds the row of a log that failed.
    pub fn add_failure(&mut self, log: &LogInput, format: Option<&str>, error: &str) {
        let mut row = lead(log, format, "failed", Value::String(error.to_string()));
        row.extend(
            self.header[LEAD.len()..]
                .iter()
                .map(|h| (h.clone(), Value::Null)),
        );
        self.rows.push(Row(row));
    }

    /// Logs that failed.
    pub fn failed(&self) -> usize {
        self.rows
            .iter()
            .filter(|r| r.get("status") == Some(&Value::String("failed".into())))
            .count()
    }

    /// `summary.csv`: the header, then one line per row; text quoted as CSV needs, numbers
    /// in their shortest round-trip form, booleans `true`/`false`, nothing for a missing
    /// value.
    pub fn write_csv(&self, w: &mut dyn std::io::Write) -> std::io::Result<()> {
        let mut out = csv::WriterBuilder::new().from_writer(w);
        out.write_record(&self.header)?;
        let mut buffer = ryu::Buffer::new();
        for row in &self.rows {
            let cells: Vec<String> = row
                .0
                .iter()
                .map(|(_, v)| cell_text(&mut buffer, v))
                .collect();
            out.write_record(&cells)?;
        }
        out.flush()
    }

    /// The JSON of `summary.json` and `--json`: the command, the header (the column order)
    /// and the rows, each an object keyed by header cell.
    pub fn json(&self) -> Value {
        serde_json::json!({
            "command": self.kind.command(),
            "logs": self.logs(),
            "failed": self.failed(),
            "columns": self.header,
            "rows": serde_json::to_value(&self.rows).unwrap_or(Value::Null),
        })
    }

    /// Logs in the summary.
    pub fn logs(&self) -> usize {
        let mut logs: Vec<&Value> = self.rows.iter().filter_map(|r| r.get("log")).collect();
        logs.dedup();
        logs.len()
    }

    /// The terminal table: the key columns of every row.
    pub fn text(&self) -> String {
        let mut heads: Vec<&str> = vec!["log", "status"];
        heads.extend(self.kind.key_columns());
        if self.failed() > 0 {
            heads.push("error");
        }
        let mut buffer = ryu::Buffer::new();
        let cells: Vec<Vec<String>> = self
            .rows
            .iter()
            .map(|r| {
                heads
                    .iter()
                    .map(|h| match (h, r.get(h)) {
                        (_, Some(Value::Number(n))) => match n.as_f64() {
                            Some(x) if !(n.is_u64() || n.is_i64()) => {
                                crate::report::format_sig(x, 4)
                            }
                            _ => n.to_string(),
                        },
                        (_, Some(v)) => cell_text(&mut buffer, v),
                        (_, None) => String::new(),
                    })
                    .collect()
            })
            .collect();
        let widths: Vec<usize> = (0..heads.len())
            .map(|k| {
                cells
                    .iter()
                    .map(|r| r[k].chars().count())
                    .chain([heads[k].chars().count()])
                    .max()
                    .unwrap_or(0)
            })
            .collect();
        let line = |cells: &[&str]| {
            let mut s = String::new();
            for (k, c) in cells.iter().enumerate() {
                if k + 1 == cells.len() {
                    s.push_str(c);
                } else {
                    s.push_str(&format!("{c:<w$}  ", w = widths[k]));
                }
            }
            s.trim_end().to_string() + "\n"
        };
        let mut s = format!(
            "Summary of {} logs ({} failed), gyroaid {}\n",
            self.logs(),
            self.failed(),
            self.kind.command()
        );
        s.push_str(&line(&heads));
        for r in &cells {
            let refs: Vec<&str> = r.iter().map(String::as_str).collect();
            s.push_str(&line(&refs));
        }
        s
    }
}

/// A value as a CSV cell.
fn cell_text(buffer: &mut ryu::Buffer, v: &Value) -> String {
    match v {
        Value::Null => String::new(),
        Value::Bool(b) => b.to_string(),
        Value::Number(n) if n.is_u64() || n.is_i64() => n.to_string(),
        Value::Number(n) => format_f64(buffer, n.as_f64().unwrap_or(f64::NAN)).to_string(),
        Value::String(s) => s.clone(),
        Value::Array(a) => a
            .iter()
            .map(|v| cell_text(buffer, v))
            .collect::<Vec<_>>()
            .join("; "),
        Value::Object(_) => v.to_string(),
    }
}

fn lead(log: &LogInput, format: Option<&str>, status: &str, error: Value) -> Vec<(String, Value)> {
    vec![
        ("log".into(), Value::String(log.name.clone())),
        (
            "format".into(),
            format.map_or(Value::Null, |f| Value::String(f.to_string())),
        ),
        ("status".into(), Value::String(status.into())),
        ("error".into(), error),
    ]
}

/// Notes as one text: the items of an array joined by `; `.
fn joined(v: Option<&Value>) -> Vec<String> {
    match v {
        Some(Value::Array(a)) => a
            .iter()
            .filter_map(|n| n.as_str().map(str::to_string))
            .collect(),
        Some(Value::String(s)) => vec![s.clone()],
        _ => Vec::new(),
    }
}

/// The rows of one log's result `result` (its JSON), with the notes it printed.
pub fn rows(
    kind: Kind,
    log: &LogInput,
    format: Option<&str>,
    result: &Value,
    stderr_notes: &[String],
) -> Vec<Row> {
    let cols = kind.columns();
    let (items_ptr, subs_ptr) = kind.items();
    let empty = Vec::new();
    let items = result
        .pointer(items_ptr)
        .and_then(Value::as_array)
        .unwrap_or(&empty);
    let null = Value::Null;
    let mut out = Vec::new();
    for item in items {
        let subs: Vec<&Value> = match subs_ptr {
            Some(p) => item
                .pointer(p)
                .and_then(Value::as_array)
                .map(|a| a.iter().collect())
                .unwrap_or_default(),
            None => vec![&null],
        };
        for sub in subs {
            let mut row = lead(log, format, "ok", Value::Null);
            for col in &cols {
                let v = match &col.2 {
                    Top(p) => result.pointer(p).cloned(),
                    Item(p) => item.pointer(p).cloned(),
                    Sub(p) => sub.pointer(p).cloned(),
                    Duration => Some(duration(result)),
                };
                let v = v.unwrap_or(Value::Null);
                row.push((header(col), v));
            }
            let mut notes = match kind.notes() {
                Some(Top(p)) => joined(result.pointer(&p)),
                Some(Item(p)) => joined(item.pointer(&p)),
                _ => Vec::new(),
            };
            if kind.notes_from_stderr() {
                notes.extend(stderr_notes.iter().cloned());
            }
            row.push((
                "notes".into(),
                if notes.is_empty() {
                    Value::Null
                } else {
                    Value::String(notes.join("; "))
                },
            ));
            out.push(Row(row));
        }
    }
    out
}

/// `samples / sample_rate_hz` of a result, s.
fn duration(result: &Value) -> Value {
    match (
        result.pointer("/samples").and_then(Value::as_f64),
        result.pointer("/sample_rate_hz").and_then(Value::as_f64),
    ) {
        (Some(n), Some(fs)) if fs > 0.0 => serde_json::Number::from_f64(n / fs)
            .map(Value::Number)
            .unwrap_or(Value::Null),
        _ => Value::Null,
    }
}

/// The type of a summary column in `summary.parquet`: fixed by the column (not by the values
/// of one run), so the summaries of many runs have one schema and concatenate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CellType {
    /// Text (names, settings, verdicts, notes, errors).
    Text,
    /// A real number; every column with a unit is one.
    Real,
    /// A count.
    Count,
    /// true/false.
    Flag,
}

/// Unit-less columns that hold counts.
const COUNTS: [&str; 6] = [
    "samples",
    "order",
    "missing_gyro",
    "missing_accel",
    "rejected",
    "segments",
];
/// Unit-less columns that hold real numbers (ratios, gains).
const REALS: [&str; 8] = [
    "static_ratio",
    "fit_reduced_chi2",
    "steady_gain",
    "level_ratio",
    "gain",
    "gain_sigma",
    "r_ratio_to_spec",
    "q_ratio_to_spec",
];

impl Summary {
    /// The type of each header cell, in header order.
    pub fn cell_types(&self) -> Vec<CellType> {
        let mut types = vec![CellType::Text; LEAD.len()];
        types.extend(self.kind.columns().iter().map(|c| {
            if !c.1.is_empty() || REALS.contains(&c.0.as_str()) {
                CellType::Real
            } else if COUNTS.contains(&c.0.as_str()) {
                CellType::Count
            } else if c.0 == "static" {
                CellType::Flag
            } else {
                CellType::Text
            }
        }));
        types.push(CellType::Text);
        types
    }

    /// The unit of every column, in header order (`""` for text, counts and ratios): the
    /// bracket of the header cell, as the column tables give it.
    #[cfg(feature = "columnar")]
    fn units(&self) -> Vec<&'static str> {
        let mut units = vec![""; LEAD.len()];
        units.extend(self.kind.columns().iter().map(|c| c.1));
        units.push("");
        units
    }
}

#[cfg(feature = "columnar")]
mod parquet_out {
    use std::collections::HashMap;
    use std::sync::Arc;

    use arrow_array::{ArrayRef, BooleanArray, Float64Array, Int64Array, RecordBatch, StringArray};
    use arrow_schema::{DataType, Field, Schema};
    use gyroaid_logs::columnar::UNIT_KEY;
    use parquet::arrow::ArrowWriter;
    use parquet::basic::Compression;
    use parquet::file::properties::WriterProperties;
    use serde_json::Value;

    use super::{CellType, Summary, cell_text};

    impl Summary {
        /// `summary.parquet` (Snappy): the rows of `summary.csv` with typed columns
        /// ([`CellType`]: text as UTF-8, reals as float64, counts as int64, flags as boolean,
        /// a missing value as null), the same column names (`output_level[deg/s/rtHz]`) and
        /// each unit also in the field's metadata under `unit`. A value that does not fit its
        /// column's type (which the results never give) is null, never a wrong number.
        pub fn parquet(&self) -> Result<Vec<u8>, String> {
            let types = self.cell_types();
            let units = self.units();
            let mut fields = Vec::with_capacity(self.header.len());
            let mut arrays: Vec<ArrayRef> = Vec::with_capacity(self.header.len());
            let mut buffer = ryu::Buffer::new();
            for (k, ((name, ty), unit)) in self.header.iter().zip(&types).zip(units).enumerate() {
                let cells = self.rows.iter().map(|r| r.0.get(k).map(|(_, v)| v));
                let (data_type, array): (DataType, ArrayRef) = match ty {
                    CellType::Real => (
                        DataType::Float64,
                        Arc::new(Float64Array::from_iter(
                            cells.map(|v| v.and_then(Value::as_f64)),
                        )),
                    ),
                    CellType::Count => (
                        DataType::Int64,
                        Arc::new(Int64Array::from_iter(
                            cells.map(|v| v.and_then(Value::as_i64)),
                        )),
                    ),
                    CellType::Flag => (
                        DataType::Boolean,
                        Arc::new(BooleanArray::from_iter(
                            cells.map(|v| v.and_then(Value::as_bool)),
                        )),
                    ),
                    CellType::Text => (
                        DataType::Utf8,
                        Arc::new(StringArray::from_iter(cells.map(|v| match v {
                            None | Some(Value::Null) => None,
                            Some(v) => Some(cell_text(&mut buffer, v)),
                        }))),
                    ),
                };
                let mut field = Field::new(name, data_type, true);
                if !unit.is_empty() {
                    field = field
                        .with_metadata(HashMap::from([(UNIT_KEY.to_string(), unit.to_string())]));
                }
                fields.push(field);
                arrays.push(array);
            }
            let schema = Arc::new(Schema::new(fields));
            let batch = RecordBatch::try_new(schema.clone(), arrays).map_err(|e| e.to_string())?;
            let props = WriterProperties::builder()
                .set_compression(Compression::SNAPPY)
                .build();
            let mut bytes = Vec::new();
            let mut writer =
                ArrowWriter::try_new(&mut bytes, schema, Some(props)).map_err(|e| e.to_string())?;
            writer.write(&batch).map_err(|e| e.to_string())?;
            writer.close().map_err(|e| e.to_string())?;
            Ok(bytes)
        }
    }
}
