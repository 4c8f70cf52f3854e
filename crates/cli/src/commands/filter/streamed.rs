//! `gyroaid filter` in blocks: read a block, filter it, write it, so that the memory is a
//! block's whatever the length of the log.
//!
//! [`chosen`] takes this path for a CSV log (plain or gzip) when the job allows it: no
//! `--report` (its figures need the whole log), a filter that streams
//! ([`StreamedFilter::streams`]: `raw`, `kalman`, `bias-aware`, or `butterworth`, `pt1`,
//! `pt2`, `pt3` and `notch` alone or chained), an
//! output file (not standard output, which could not be taken back after a late error) and
//! an input that can be read twice (a regular file) unless `--rate` is given. Everything else
//! runs in memory, as does a log this path declines after looking at it (a flight-controller
//! or columnar log, one whose time stamps the first pass refuses, a refused `--from`/`--to`,
//! one whose whole read measures another rate than the first pass): the in-memory path then
//! reads it and gives its usual messages.
//!
//! The output is the in-memory path's, byte for byte, and so is the summary (the noise levels
//! to 1e-12 relative, [`gyroaid_analysis::log_filter::stream`]): the filters are designed at
//! the rate the in-memory read measures, the mean of the regular steps of the whole log. A
//! first pass over the time column alone measures it (the reader's own check, so the same
//! bits); with `--rate` the rate is the one given and there is one pass.

use std::path::Path;

use gyroaid_analysis::log_filter::stream::{FilteredBlock, StreamedFilter};
use gyroaid_analysis::log_filter::{FilteredLog, NoiseOrigin};
use gyroaid_analysis::platform::Platform;
use gyroaid_analysis::progress::Progress;
use gyroaid_core::Axis;
use gyroaid_logs::csv::time::TimeReport;
use gyroaid_logs::csv::{Column, ReadOptions, TableBlock, TimeAxis};

use super::{Args, Job, finish, noise_origin, read_notes, usage_error};
use crate::commands::Context;
use crate::export::csv::{FilteredRows, filtered_block};
use crate::export::results::{FilterResult, LogShape};
use crate::io::Input;
use crate::io::columnar_out::{BLOCK_ROWS, TableFormat};
use crate::io::csv_out::CsvSink;
use crate::io::flight::FlightChoice;
use crate::io::log::{OpenLog, open_log};
use crate::io::output::{Outputs, is_stdout};
use crate::io::platform::platform_at_rate;
use crate::io::sink::{Rechunk, RunError, TableSink};

/// Whether `filter` runs in blocks (module docs); [`run`] may still decline the log.
pub(super) fn chosen(
    args: &Args,
    input: &Input,
    spec: &gyroaid_analysis::filter_spec::FilterSpec,
) -> bool {
    let read_twice = match input {
        Input::Path(path) => std::fs::metadata(path).is_ok_and(|m| m.is_file()),
        Input::Stdin => false,
    };
    !args.in_memory
        && args.motors.motor_column.is_empty()
        && args.report.is_none()
        && !is_stdout(&args.out)
        && StreamedFilter::streams(spec)
        && (read_twice || args.read.input.rate.is_some())
}

/// Runs the job in blocks; `Ok(false)` when the log is left to the in-memory path (module
/// docs), which then reads it from the start.
pub(super) fn run(args: &Args, ctx: &Context, input: &Input, job: &Job) -> anyhow::Result<bool> {
    let Ok(window) = args.read.window.bounds() else {
        return Ok(false);
    };
    let options = args.read.options(&job.platform)?;
    let choice = args.read.input.flight_choice();
    let rate_hz = match options.rate_hz {
        Some(rate_hz) => rate_hz,
        None => {
            let progress = ctx.progress();
            match whole_log_rate(input, &options, &choice, progress.as_ref()) {
                Some(rate_hz) => rate_hz,
                None => return Ok(false),
            }
        }
    };
    let (platform, rate_note) = platform_at_rate(&job.platform, rate_hz);
    let progress = ctx.progress();
    let noise = noise_origin(args, job.kalman, &platform, progress.as_ref())?;
    let log = open_log(input, &options, &choice, progress.as_ref())?;
    let requests = args.read.requests(&job.requests);
    log.refuse_arrays(&requests)?;
    // Moved out whole (not partly), so that nothing borrows `progress` past `blocks`.
    let OpenLog::Csv(table) = std::convert::identity(log) else {
        return Ok(false);
    };
    let mut blocks = table.blocks(&requests)?;
    let mut run = Run {
        args,
        job,
        platform: &platform,
        noise,
        read: blocks.columns().to_vec(),
        window,
        seen: Seen::default(),
        kept: 0,
        kept_times: (0.0, 0.0),
        filter: None,
        held: Held::default(),
    };
    let mut files = Outputs::new();
    let mut summary = None;
    write_streamed(&mut files, &args.out, |sink| {
        while let Some(block) = blocks.next_block()? {
            run.push(&block, sink)?;
        }
        let report = blocks
            .time_report()
            .expect("the blocks were read to the end")
            .clone();
        // The first pass read the time column alone; should the whole read have kept other
        // rows (it checks more columns), its rate differs, and the log goes in memory.
        if report.sample_rate_hz.to_bits() == rate_hz.to_bits() {
            summary = Some(run.end(sink, blocks.source().to_string(), report)?);
        }
        Ok(())
    })?;
    drop(blocks);
    drop(progress);
    let Some((log, shape)) = summary else {
        return Ok(false); // `files` goes, and takes what it staged
    };
    let notes = read_notes(args, &platform, rate_note, &shape.time_report)?;
    let result = FilterResult::new(
        &log,
        shape,
        &platform.name,
        args.out.display().to_string(),
        None,
        notes,
    );
    finish(args, ctx, files, &result)?;
    Ok(true)
}

/// The sample rate the whole-table read of `input` measures (a first pass over the time
/// column); `None` when it cannot be had so (not a CSV, or a read error: the in-memory path
/// reports it).
fn whole_log_rate(
    input: &Input,
    options: &ReadOptions,
    choice: &FlightChoice,
    progress: &dyn Progress,
) -> Option<f64> {
    let Ok(OpenLog::Csv(table)) = open_log(input, options, choice, progress) else {
        return None;
    };
    let mut blocks = table.blocks(&[]).ok()?;
    while blocks.next_block().ok()?.is_some() {}
    blocks.time_report().map(|r| r.sample_rate_hz)
}

/// Stages `path` (CSV, gzip-compressed by name, or a columnar format by extension) and fills
/// it through a sink; an error of `fill` (a read or filter error mid-way) is returned as it
/// is, and the staged file goes with the transaction.
fn write_streamed(
    files: &mut Outputs,
    path: &Path,
    fill: impl FnOnce(&mut dyn TableSink) -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    let mut failure = RunError::default();
    let written = match TableFormat::of(path) {
        Some(format) => files.write_table(path, format, |sink| {
            // The batches of the whole table, whatever the reader's blocks.
            let mut chunked = Rechunk::new(sink, BLOCK_ROWS, path);
            failure
                .pass(path, fill(&mut chunked))
                .and_then(|()| chunked.flush())
        }),
        None => files.write_data(path, |w| {
            let mut sink = CsvSink::new(w, path);
            failure
                .pass(path, fill(&mut sink))
                .and_then(|()| sink.finish_into().map(drop))
                .map_err(std::io::Error::other)
        }),
    };
    failure.outcome(written)
}

/// The first and last time of the whole log and its rows (for the window's message).
#[derive(Default)]
struct Seen {
    rows: usize,
    first_s: Option<f64>,
    last_s: f64,
    rate_hz: Option<f64>,
}

impl Seen {
    /// The duration of the whole log, as the in-memory table gives it.
    fn duration_s(&self) -> f64 {
        match self.rate_hz {
            Some(rate_hz) => self.rows.saturating_sub(1) as f64 / rate_hz,
            None => self.first_s.map_or(0.0, |t0| self.last_s - t0),
        }
    }
}

/// Rows held back while every gyro sample so far is missing (the filters start at the first
/// finite one): the times, the columns read and the angular acceleration from the array.
#[derive(Default)]
struct Held {
    times_s: Vec<f64>,
    read: Vec<Vec<f64>>,
    alpha: Vec<(Axis, Vec<f64>)>,
}

impl Held {
    fn is_empty(&self) -> bool {
        self.times_s.is_empty()
    }

    fn extend(&mut self, times_s: &[f64], read: &[&[f64]], alpha: &[(Axis, Vec<f64>)]) {
        self.times_s.extend_from_slice(times_s);
        self.read.resize(read.len(), Vec::new());
        for (h, v) in self.read.iter_mut().zip(read) {
            h.extend_from_slice(v);
        }
        if self.alpha.is_empty() {
            self.alpha = alpha.iter().map(|(a, _)| (*a, Vec::new())).collect();
        }
        for ((_, h), (_, v)) in self.alpha.iter_mut().zip(alpha) {
            h.extend_from_slice(v);
        }
    }
}

/// A streamed run past its first pass.
struct Run<'a> {
    args: &'a Args,
    job: &'a Job,
    /// The platform at the log's rate.
    platform: &'a Platform,
    noise: NoiseOrigin,
    /// The columns read (names, units; no values).
    read: Vec<Column>,
    /// `--from`/`--to`, s after the first sample.
    window: Option<(f64, f64)>,
    seen: Seen,
    /// Rows kept by the window so far, and the first and last of their times.
    kept: usize,
    kept_times: (f64, f64),
    filter: Option<StreamedFilter>,
    held: Held,
}

impl Run<'_> {
    /// Windows, filters and writes one block.
    fn push(&mut self, block: &TableBlock, sink: &mut dyn TableSink) -> anyhow::Result<()> {
        let times = block.times_s();
        let uniform = match block.time {
            TimeAxis::Uniform { rate_hz, .. } => Some(rate_hz),
            TimeAxis::Stamps(_) => None,
        };
        let t0 = *self
            .seen
            .first_s
            .get_or_insert(times.first().copied().unwrap_or(0.0));
        self.seen.rows += times.len();
        self.seen.last_s = times.last().copied().unwrap_or(self.seen.last_s);
        self.seen.rate_hz = uniform;
        // The stamps never decrease, so the rows a window keeps are one run of the block.
        let (lo, hi) = match self.window {
            None => (0, times.len()),
            Some((from, to)) => {
                let lo = times.partition_point(|&t| t - t0 < from);
                let hi = times.partition_point(|&t| t - t0 <= to).max(lo);
                (lo, hi)
            }
        };
        if lo == hi {
            return Ok(());
        }
        // A window restarts a uniform time base at 0 s, as the in-memory table does.
        let times_s: Vec<f64> = match uniform {
            Some(rate_hz) => (self.kept..self.kept + hi - lo)
                .map(|j| j as f64 / rate_hz)
                .collect(),
            None => times[lo..hi].to_vec(),
        };
        if self.kept == 0 {
            self.kept_times.0 = times_s[0];
        }
        self.kept += hi - lo;
        self.kept_times.1 = times_s[times_s.len() - 1];
        let read: Vec<&[f64]> = block.columns.iter().map(|c| &c[lo..hi]).collect();
        let column = |_: &_, i: usize| read[i];
        let (gyros, acceleration) = self.job.records(&column);
        if self.filter.is_none() {
            let first = self.job.input(
                self.args,
                self.platform,
                &gyros,
                acceleration.clone(),
                self.noise.clone(),
                None,
                &[],
            );
            let started = StreamedFilter::start(&first).map_err(usage_error)?;
            self.filter = Some(started.ok_or_else(|| {
                anyhow::anyhow!(
                    "internal error: the filter {} does not stream",
                    self.job.spec
                )
            })?);
        }
        let filter = self.filter.as_mut().expect("started");
        let rates: Vec<&[f64]> = gyros.iter().map(|g| g.rate_rad_s).collect();
        let out = filter.push(&rates, &acceleration).map_err(usage_error)?;
        self.write(&times_s, &read, out, sink)
    }

    /// Writes rows and their outputs, after the rows held back; holds them while the
    /// outputs have not come.
    fn write(
        &mut self,
        times_s: &[f64],
        read: &[&[f64]],
        out: FilteredBlock,
        sink: &mut dyn TableSink,
    ) -> anyhow::Result<()> {
        let waiting = out.outputs_rad_s.iter().all(Vec::is_empty) && !times_s.is_empty();
        let design = self.filter.as_ref().expect("started").design();
        if waiting || !self.held.is_empty() {
            self.held
                .extend(times_s, read, &out.alpha_from_array_rad_s2);
            if waiting {
                return Ok(());
            }
            let held = std::mem::take(&mut self.held);
            let read: Vec<&[f64]> = held.read.iter().map(Vec::as_slice).collect();
            return write_rows(
                &self.read,
                design,
                &held.times_s,
                &read,
                &held.alpha,
                &out.outputs_rad_s,
                sink,
            );
        }
        write_rows(
            &self.read,
            design,
            times_s,
            read,
            &out.alpha_from_array_rad_s2,
            &out.outputs_rad_s,
            sink,
        )
    }

    /// Ends the log: the rows still held back, the summary of the whole log and the shape of
    /// what was filtered; the window's error when it kept fewer than 2 rows.
    fn end(
        mut self,
        sink: &mut dyn TableSink,
        source: String,
        time_report: TimeReport,
    ) -> anyhow::Result<(FilteredLog, LogShape)> {
        if self.window.is_some() && self.kept <= 1 {
            return Err(self.args.read.window.empty(self.seen.duration_s()));
        }
        let filter = self.filter.take().expect("a log has rows");
        let (log, rest) = filter.finish();
        if !self.held.is_empty() {
            // Every gyro sample of the log is missing: the held rows come out with the rest.
            let held = std::mem::take(&mut self.held);
            let read: Vec<&[f64]> = held.read.iter().map(Vec::as_slice).collect();
            write_rows(
                &self.read,
                &log,
                &held.times_s,
                &read,
                &held.alpha,
                &rest.outputs_rad_s,
                sink,
            )?;
        }
        let duration_s = match self.seen.rate_hz {
            Some(rate_hz) => self.kept.saturating_sub(1) as f64 / rate_hz,
            None => self.kept_times.1 - self.kept_times.0,
        };
        let shape = LogShape {
            source,
            samples: self.kept,
            duration_s,
            time_report,
            streamed: true,
        };
        Ok((log, shape))
    }
}

/// Writes rows of the filtered log: `read_columns` names the columns read, `design` the
/// outputs; every output has a value per row.
fn write_rows(
    read_columns: &[Column],
    design: &FilteredLog,
    times_s: &[f64],
    read: &[&[f64]],
    alpha: &[(Axis, Vec<f64>)],
    outputs: &[Vec<f64>],
    sink: &mut dyn TableSink,
) -> anyhow::Result<()> {
    if outputs.iter().any(|o| o.len() != times_s.len()) {
        anyhow::bail!("internal error: a streamed block's outputs have other rows than its input");
    }
    let axes: Vec<Axis> = design.axes.iter().map(|a| a.axis).collect();
    let rows = FilteredRows {
        times_s,
        read: read_columns.iter().zip(read.iter().copied()).collect(),
        alpha_from_array_rad_s2: alpha,
        outputs_rad_s: outputs,
    };
    Ok(filtered_block(sink, &rows, &design.stem, &axes)?)
}
