//! [`filter_log`](super::filter_log) in blocks of rows, so a log of any length is filtered in
//! the memory of a block.
//!
//! [`StreamedFilter::start`] designs the filters on the first block exactly as the in-memory
//! path does (the same labels, settings, gains and crossovers), then every block given to
//! [`StreamedFilter::push`] runs through filters whose state is carried from the block before;
//! [`StreamedFilter::finish`] gives the [`FilteredLog`] without its records.
//!
//! What is the same as the in-memory path, and what is not:
//!
//! * the filtered records and the angular acceleration solved from the array are the same
//!   bits whatever the blocks (every filter starts at the log's first finite gyro sample; the
//!   blocks before it are held back until it comes);
//! * the counts of missing and gated samples are the same integers;
//! * the levels and the static check skip the first `min(fs, len/4)` samples as the in-memory
//!   path does: the first `4·fs` rows of input and output are held, so a shorter log gives
//!   the in-memory numbers exactly; past them, mean, RMS and the least-squares line come from
//!   per-block two-pass moments merged by Chan's formulas, within 1e-12 relative of the
//!   two-pass numbers on a static log (the line's residual loses the digits its trend
//!   cancels: a record whose trend is 10⁶ times its noise keeps about 4 of the residual's);
//! * the low-passes, the static notch and their chains (`pt1:80+notch:220:40`), the raw gyro
//!   and the paper's Kalman filters stream; [`StreamedFilter::start`] gives `None` for a
//!   chain with a dynamic or RPM notch (the one looks at the spectrum, the other at the
//!   motors), a model filter or the smoother, which run in memory; and the report's figures
//!   are never made.

use gyroaid_core::filter::RateFilter;
use gyroaid_core::units::DEG_PER_RAD;

use super::{
    Acceleration, AxisFiltered, AxisRecords, Built, FilteredLog, LogFilterError, LogFilterInput,
    filter_log_built, summary_notes,
};
use crate::filter_spec::{ChainState, GyroChain};
use crate::rate_filter::{self, AxisFilter};
use crate::{levels, stationarity};

/// A log being filtered block by block (module docs).
pub struct StreamedFilter {
    log: FilteredLog,
    axes: Vec<AxisRun>,
    platform: crate::platform::Platform,
    /// Whether the filters fuse the angular acceleration.
    kalman: bool,
    /// Whether the angular acceleration is solved from the accelerometer array.
    from_array: bool,
}

/// The rows of one block after the filters.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FilteredBlock {
    /// The angular acceleration solved from the array, rad/s², per axis (empty otherwise).
    pub alpha_from_array_rad_s2: AxisRecords,
    /// The filtered rate of every axis, rad/s: as many rows as the block, or none while every
    /// gyro sample so far is missing (those rows are held back, and come out before the rows
    /// of the block that has a finite sample of every axis, or from
    /// [`StreamedFilter::finish`]).
    pub outputs_rad_s: Vec<Vec<f64>>,
}

/// The state of a filter of [`AxisFilter`], started or not.
enum State {
    Raw(<gyroaid_core::filter::PassThrough<f64> as RateFilter<f64>>::State),
    Butterworth(<gyroaid_core::biquad::Sos<f64> as RateFilter<f64>>::State),
    Pt1(<gyroaid_core::pt1::Pt1<f64> as RateFilter<f64>>::State),
    Kalman(<gyroaid_core::kalman::RateKalman<f64> as RateFilter<f64>>::State),
    SteadyKalman(<gyroaid_core::kalman::SteadyStateRate<f64> as RateFilter<f64>>::State),
    BiasAware(<gyroaid_core::bias::BiasAwareKalman<f64> as RateFilter<f64>>::State),
    Chain(ChainState),
}

/// Evaluates `$body` with `$f` the filter and `$s` its state (of the same kind).
macro_rules! with_state {
    ($filter:expr, $state:expr, $f:ident, $s:ident => $body:expr) => {
        match ($filter, $state) {
            (AxisFilter::Raw($f), State::Raw($s)) => $body,
            (AxisFilter::Butterworth($f), State::Butterworth($s)) => $body,
            (AxisFilter::Pt1($f), State::Pt1($s)) => $body,
            (AxisFilter::Kalman($f), State::Kalman($s)) => $body,
            (AxisFilter::SteadyKalman($f), State::SteadyKalman($s)) => $body,
            (AxisFilter::BiasAware($f), State::BiasAware($s)) => $body,
            _ => unreachable!("a state is made by its own filter"),
        }
    };
}

/// The filter of one axis: one of [`AxisFilter`], or a chain of static gyro stages.
enum Runner {
    Axis(AxisFilter),
    Chain(GyroChain),
}

impl Runner {
    fn uses_acceleration(&self) -> bool {
        match self {
            Runner::Axis(f) => f.uses_acceleration(),
            Runner::Chain(_) => false,
        }
    }
}

fn start_state(filter: &Runner, first_rad_s: f64) -> State {
    let filter = match filter {
        Runner::Axis(f) => f,
        Runner::Chain(c) => {
            return State::Chain(
                c.start(first_rad_s)
                    .expect("StreamedFilter::start takes the chains that stream only"),
            );
        }
    };
    match filter {
        // The pass-through has no state.
        AxisFilter::Raw(_) => State::Raw(()),
        AxisFilter::Butterworth(f) => State::Butterworth(f.start(first_rad_s)),
        AxisFilter::Pt1(f) => State::Pt1(f.start(first_rad_s)),
        AxisFilter::Kalman(f) => State::Kalman(f.start(first_rad_s)),
        AxisFilter::SteadyKalman(f) => State::SteadyKalman(f.start(first_rad_s)),
        AxisFilter::BiasAware(f) => State::BiasAware(f.start(first_rad_s)),
    }
}

/// One axis: its filter and state, the rows held back before its first finite gyro sample,
/// its counts and the moments of its levels.
struct AxisRun {
    filter: Runner,
    state: Option<State>,
    /// Gyro and angular acceleration held back until the first finite gyro sample.
    waiting: (Vec<f64>, Vec<f64>),
    nan_gyro: u64,
    non_finite_gyro: u64,
    nan_accel: u64,
    input: Settled,
    output: Settled,
}

/// Streams the samples after the start-up into the moments of
/// [`levels::summary`] and [`stationarity::detrended_rms`] (module docs).
struct Settled {
    /// The first `4·fs` samples (with their gaps), until the log is known to be longer.
    head: Vec<f64>,
    head_len: usize,
    skip: usize,
    /// Whether `head` went into the moments (the log is at least `head_len` long).
    streaming: bool,
    moments: Moments,
}

impl Settled {
    fn new(fs: f64) -> Self {
        let skip = fs as usize;
        Settled {
            head: Vec::new(),
            head_len: 4 * skip,
            skip,
            streaming: false,
            moments: Moments::default(),
        }
    }

    fn push(&mut self, x: &[f64]) {
        let mut rest = x;
        if !self.streaming {
            let take = (self.head_len - self.head.len()).min(rest.len());
            self.head.extend_from_slice(&rest[..take]);
            rest = &rest[take..];
            if self.head.len() < self.head_len {
                return;
            }
            // Long enough that the skip is `fs`: the head after it goes in, then everything.
            self.streaming = true;
            let head = std::mem::take(&mut self.head);
            self.moments.add_block(&head[self.skip..]);
        }
        self.moments.add_block(rest);
    }
}

/// Count, mean and second moments of the finite samples `x_k`, `k` their count before them.
#[derive(Clone, Copy, Debug, Default)]
struct Moments {
    n: f64,
    mean_x: f64,
    mean_k: f64,
    m2_x: f64,
    m2_k: f64,
    c_kx: f64,
}

impl Moments {
    /// Adds a block's finite samples: two passes over the block, then Chan's merge.
    fn add_block(&mut self, x: &[f64]) {
        let k0 = self.n;
        let (mut nb, mut sum_x, mut sum_k) = (0.0, 0.0, 0.0);
        for v in x.iter().filter(|v| v.is_finite()) {
            sum_x += v;
            sum_k += k0 + nb;
            nb += 1.0;
        }
        if nb == 0.0 {
            return;
        }
        let (mx, mk) = (sum_x / nb, sum_k / nb);
        let (mut m2x, mut m2k, mut ckx) = (0.0, 0.0, 0.0);
        let mut k = k0;
        for v in x.iter().filter(|v| v.is_finite()) {
            let (dx, dk) = (v - mx, k - mk);
            m2x += dx * dx;
            m2k += dk * dk;
            ckx += dk * dx;
            k += 1.0;
        }
        let na = self.n;
        let n = na + nb;
        let (dx, dk) = (mx - self.mean_x, mk - self.mean_k);
        let w = na * nb / n;
        self.m2_x += m2x + dx * dx * w;
        self.m2_k += m2k + dk * dk * w;
        self.c_kx += ckx + dk * dx * w;
        self.mean_x += dx * nb / n;
        self.mean_k += dk * nb / n;
        self.n = n;
    }
}

impl Settled {
    /// `(mean, RMS about the mean)` (`None` for fewer than 2 samples, as
    /// [`levels::summary`] refuses) and the RMS about the least-squares line.
    fn result(&self) -> (Option<(f64, f64)>, f64) {
        if !self.streaming {
            let skip = self.skip.min(self.head.len() / 4);
            let finite: Vec<f64> = self.head[skip..]
                .iter()
                .copied()
                .filter(|v| v.is_finite())
                .collect();
            let level = levels::summary(&finite, 1.0).ok().map(|s| (s.mean, s.rms));
            return (level, stationarity::detrended_rms(&finite));
        }
        let m = &self.moments;
        if m.n < 2.0 {
            return (None, 0.0);
        }
        let level = Some((m.mean_x, (m.m2_x / m.n).sqrt()));
        let residual = if m.m2_k > 0.0 {
            m.m2_x - m.c_kx * m.c_kx / m.m2_k
        } else {
            m.m2_x
        };
        (level, (residual.max(0.0) / m.n).sqrt())
    }
}

impl StreamedFilter {
    /// Whether `spec` streams: the raw gyro, one of the paper's Kalman filters (`kalman`,
    /// `bias-aware`), or low-passes and static notches alone or chained (`butterworth`, `pt1`,
    /// `pt2`, `pt3`, `notch`); [`StreamedFilter::start`] gives `None` for every other spec.
    /// Lets a caller choose its path before reading anything.
    pub fn streams(spec: &crate::filter_spec::FilterSpec) -> bool {
        use crate::filter_spec::Stage;
        match spec.stages() {
            [Stage::Raw | Stage::Kalman | Stage::BiasAware] => true,
            stages => stages.iter().all(|s| {
                matches!(
                    s,
                    Stage::Butterworth { .. }
                        | Stage::Pt1 { .. }
                        | Stage::Pt2 { .. }
                        | Stage::Pt3 { .. }
                        | Stage::Notch { .. }
                )
            }),
        }
    }

    /// Designs the filters of `first` (the first block, as [`super::filter_log`] would on it)
    /// and gets ready for the blocks; `None` when the filter does not stream (a chain with
    /// a dynamic or RPM notch, a model filter, the smoother: run them with
    /// [`super::filter_log`]). Give `first` to [`StreamedFilter::push`] too.
    pub fn start(first: &LogFilterInput<'_>) -> Result<Option<Self>, LogFilterError> {
        let input = LogFilterInput {
            figures: false,
            throttle: None,
            ..first.clone()
        };
        let (log, built) = filter_log_built(&input)?;
        let mut filters = Vec::new();
        for b in built {
            match b {
                Built::Axis(f) => filters.push(Runner::Axis(f)),
                Built::Chain(c) if c.streams() => filters.push(Runner::Chain(c)),
                _ => return Ok(None),
            }
        }
        let fs = first.platform.sample_rate_hz;
        let kalman = filters.iter().any(Runner::uses_acceleration);
        let from_array = kalman && matches!(first.acceleration, Acceleration::Array { .. });
        let axes = filters
            .into_iter()
            .map(|filter| AxisRun {
                filter,
                state: None,
                waiting: (Vec::new(), Vec::new()),
                nan_gyro: 0,
                non_finite_gyro: 0,
                nan_accel: 0,
                input: Settled::new(fs),
                output: Settled::new(fs),
            })
            .collect();
        Ok(Some(StreamedFilter {
            log: FilteredLog {
                outputs_rad_s: Vec::new(),
                alpha_from_array_rad_s2: Vec::new(),
                ..log
            },
            axes,
            platform: first.platform.clone(),
            kalman,
            from_array,
        }))
    }

    /// The summary as designed on the first block: the spec, the output stem, the axes and
    /// their settings (the counts and levels are the whole log's only in
    /// [`StreamedFilter::finish`]'s).
    pub fn design(&self) -> &FilteredLog {
        &self.log
    }

    /// Filters the next block: `gyros` in the order of [`LogFilterInput::gyros`], the
    /// angular acceleration as there, every record one row per block row.
    pub fn push(
        &mut self,
        gyros: &[&[f64]],
        acceleration: &Acceleration<'_>,
    ) -> Result<FilteredBlock, LogFilterError> {
        let axes: Vec<_> = self.log.axes.iter().map(|a| a.axis).collect();
        let gyro_cols: Vec<_> = axes.iter().copied().zip(gyros.iter().copied()).collect();
        let mut block = FilteredBlock::default();
        if self.from_array {
            if let Acceleration::Array { accel_m_s2, .. } = acceleration {
                block.alpha_from_array_rad_s2 =
                    rate_filter::angular_acceleration(&self.platform, accel_m_s2, &gyro_cols)
                        .map_err(|source| LogFilterError::Array {
                            platform: self.platform.name.clone(),
                            source,
                        })?;
            }
        }
        let ready = self
            .axes
            .iter()
            .zip(gyros)
            .all(|(run, g)| run.state.is_some() || g.iter().any(|v| v.is_finite()));
        for ((run, &axis), gyro) in self.axes.iter_mut().zip(&axes).zip(gyros) {
            let alpha: &[f64] = if !self.kalman {
                &[]
            } else {
                match acceleration {
                    Acceleration::Records(r) => r
                        .iter()
                        .find(|r| r.axis == axis)
                        .map_or(&[], |r| r.alpha_rad_s2),
                    _ => block
                        .alpha_from_array_rad_s2
                        .iter()
                        .find(|(a, _)| *a == axis)
                        .map_or(&[], |(_, v)| v.as_slice()),
                }
            };
            run.count(gyro, alpha);
            run.input.push(gyro);
            if ready {
                let out = run.push(gyro, alpha);
                run.output.push(&out);
                block.outputs_rad_s.push(out);
            } else {
                run.waiting.0.extend_from_slice(gyro);
                extend_alpha(&mut run.waiting.1, alpha, gyro.len());
                block.outputs_rad_s.push(Vec::new());
            }
        }
        Ok(block)
    }

    /// Ends the log: the rows still held back (a log without a finite gyro sample so far) and
    /// the summary of the whole log, without its records.
    pub fn finish(mut self) -> (FilteredLog, FilteredBlock) {
        let mut rest = FilteredBlock::default();
        let fs = self.log.sample_rate_hz;
        for (run, a) in self.axes.iter_mut().zip(self.log.axes.iter_mut()) {
            let out = run.flush();
            run.output.push(&out);
            rest.outputs_rad_s.push(out);
            run.summarize(a, &self.platform, fs, self.kalman);
        }
        self.log.static_ish = self.log.axes.iter().all(|a| a.static_ish);
        let model_alone = false;
        self.log.notes = summary_notes(&self.log.axes, fs, model_alone);
        (self.log, rest)
    }
}

impl AxisRun {
    /// The missing samples of a block (the filters that count them are not asked for them).
    fn count(&mut self, gyro: &[f64], alpha: &[f64]) {
        self.nan_gyro += gyro.iter().filter(|v| v.is_nan()).count() as u64;
        self.non_finite_gyro += gyro.iter().filter(|v| !v.is_finite()).count() as u64;
        if self.filter.uses_acceleration() {
            self.nan_accel += alpha.iter().filter(|v| v.is_nan()).count() as u64;
            self.nan_accel += gyro.len().saturating_sub(alpha.len()) as u64;
        }
    }

    /// The filter over one block, the rows held back first (the filter starts at the first
    /// finite gyro sample of the rows held back and the block's, as the in-memory run does).
    fn push(&mut self, gyro: &[f64], alpha: &[f64]) -> Vec<f64> {
        if self.state.is_none() {
            let first = self
                .waiting
                .0
                .iter()
                .chain(gyro)
                .copied()
                .find(|v| v.is_finite())
                .unwrap_or(0.0);
            self.state = Some(start_state(&self.filter, first));
        }
        let (mut g, mut a) = std::mem::take(&mut self.waiting);
        let (gyro, alpha) = if g.is_empty() {
            (gyro, alpha)
        } else {
            g.extend_from_slice(gyro);
            extend_alpha(&mut a, alpha, gyro.len());
            (&g[..], &a[..])
        };
        self.step(gyro, alpha)
    }

    fn step(&mut self, gyro: &[f64], alpha: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; gyro.len()];
        let state = self.state.as_mut().expect("started");
        match (&self.filter, state) {
            (Runner::Chain(c), State::Chain(s)) => c.step_slice(s, gyro, &mut out),
            (Runner::Axis(filter), state) => {
                with_state!(filter, state, f, s => f.step_slice(s, gyro, alpha, &mut out));
            }
            (Runner::Chain(_), _) => unreachable!("a state is made by its own filter"),
        }
        out
    }

    /// The rows held back when the log ended before a finite gyro sample of every axis.
    fn flush(&mut self) -> Vec<f64> {
        if self.state.is_some() {
            return Vec::new();
        }
        self.push(&[], &[])
    }

    /// The counts and levels of the whole log into `a` (as [`super::filter_log`] sets them).
    fn summarize(
        &self,
        a: &mut AxisFiltered,
        platform: &crate::platform::Platform,
        fs: f64,
        kalman: bool,
    ) {
        let counts = self.state.as_ref().and_then(|state| match &self.filter {
            Runner::Axis(filter) => with_state!(filter, state, f, s => f.counts(s)),
            Runner::Chain(_) => None,
        });
        let sat = |v: u64| u32::try_from(v).unwrap_or(u32::MAX);
        let run_missing_gyro = counts.map_or(sat(self.nan_gyro), |c| c.missing_gyro);
        a.missing_gyro = if kalman {
            run_missing_gyro
        } else {
            sat(self.non_finite_gyro)
        };
        a.missing_accel = counts.map_or(sat(self.nan_accel), |c| c.missing_accel);
        a.rejected = counts.map_or(0, |c| c.rejected);
        if let (Runner::Axis(AxisFilter::BiasAware(_)), Some(State::BiasAware(s))) =
            (&self.filter, &self.state)
        {
            a.final_bias_deg_s2 = Some(s.bias * DEG_PER_RAD);
        }
        let (li, ri) = self.input.result();
        let (lo, _) = self.output.result();
        let level = |rms: f64| rms / (fs / 2.0).sqrt();
        let sigma = platform
            .gyro_on(a.axis)
            .map(|g| g.white_noise_variance_rad2_s2(fs).sqrt())
            .unwrap_or(0.0);
        a.static_ish = sigma > 0.0 && ri <= stationarity::STATIC_FACTOR * sigma;
        a.input_level_deg_s_rt_hz = li.map(|(_, rms)| level(rms) * DEG_PER_RAD);
        a.output_level_deg_s_rt_hz = lo.map(|(_, rms)| level(rms) * DEG_PER_RAD);
        a.level_ratio = li.zip(lo).map(|((_, i), (_, o))| level(o) / level(i));
        a.input_rms_deg_s = li.map(|(_, rms)| rms * DEG_PER_RAD);
        a.output_rms_deg_s = lo.map(|(_, rms)| rms * DEG_PER_RAD);
    }
}

/// Appends a block's angular acceleration, padded with missing samples to `rows`.
fn extend_alpha(held: &mut Vec<f64>, alpha: &[f64], rows: usize) {
    held.extend_from_slice(&alpha[..alpha.len().min(rows)]);
    held.resize(held.len() + rows.saturating_sub(alpha.len()), f64::NAN);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::filter_spec::FilterSpec;
    use crate::log_filter::{AlphaRecord, NoiseOrigin, filter_log};
    use crate::platform::Platform;
    use crate::tune::GyroRecord;

    /// A static-ish record with a slow drift, a gap at the start and gaps inside.
    fn record(n: usize, seed: f64, gap_at_start: usize) -> Vec<f64> {
        (0..n)
            .map(|k| {
                if k < gap_at_start || k % 997 == 13 {
                    f64::NAN
                } else {
                    let t = k as f64;
                    1e-3 * (0.37 * t * seed).sin() + 2e-4 * (1.91 * t + seed).cos() + 1e-8 * t
                }
            })
            .collect()
    }

    /// The streamed path against the in-memory one: the same bits for the records, the same
    /// counts, the levels within 1e-12 relative (the module's stated tolerance).
    fn compare(spec: &str, n: usize, block: usize, gap_at_start: usize) {
        let platform = Platform::paper_default();
        let gyros: Vec<Vec<f64>> = platform
            .axes
            .iter()
            .enumerate()
            .map(|(i, _)| record(n, 1.0 + i as f64, gap_at_start * i))
            .collect();
        let alphas: Vec<Vec<f64>> = (0..platform.axes.len())
            .map(|i| record(n, 3.0 + i as f64, 0))
            .collect();
        let names: Vec<String> = platform.axes.iter().map(|a| format!("g{a}")).collect();
        let input_of =
            |range: std::ops::Range<usize>| -> (Vec<GyroRecord<'_>>, Vec<AlphaRecord<'_>>) {
                let g = platform
                    .axes
                    .iter()
                    .zip(&gyros)
                    .zip(&names)
                    .map(|((&axis, v), name)| GyroRecord {
                        axis,
                        column: name,
                        rate_rad_s: &v[range.clone()],
                    })
                    .collect();
                let a = platform
                    .axes
                    .iter()
                    .zip(&alphas)
                    .map(|(&axis, v)| AlphaRecord {
                        axis,
                        column: "alpha",
                        alpha_rad_s2: &v[range.clone()],
                    })
                    .collect();
                (g, a)
            };
        fn make<'a>(
            platform: &'a Platform,
            spec: &str,
            g: &'a [GyroRecord<'a>],
            a: Vec<AlphaRecord<'a>>,
        ) -> LogFilterInput<'a> {
            LogFilterInput {
                platform,
                filter: spec.parse::<FilterSpec>().unwrap(),
                jerk_density_rad_s3_rt_hz: None,
                low_pass_from_platform: false,
                gyros: g,
                acceleration: Acceleration::Records(a),
                noise: NoiseOrigin::Platform(platform.filter.noise),
                figures: false,
                throttle: None,
                motors: &[],
            }
        }
        let (g, a) = input_of(0..n);
        let whole = filter_log(&make(&platform, spec, &g, a)).unwrap();
        let (g, a) = input_of(0..block.min(n));
        let mut stream = StreamedFilter::start(&make(&platform, spec, &g, a))
            .unwrap()
            .unwrap();
        let mut outputs = vec![Vec::new(); platform.axes.len()];
        let mut start = 0;
        while start < n {
            let end = (start + block).min(n);
            let (g, a) = input_of(start..end);
            let rates: Vec<&[f64]> = g.iter().map(|g| g.rate_rad_s).collect();
            let out = stream.push(&rates, &Acceleration::Records(a)).unwrap();
            for (o, v) in outputs.iter_mut().zip(out.outputs_rad_s) {
                o.extend(v);
            }
            start = end;
        }
        let (log, rest) = stream.finish();
        for (o, v) in outputs.iter_mut().zip(rest.outputs_rad_s) {
            o.extend(v);
        }
        for (o, w) in outputs.iter().zip(&whole.outputs_rad_s) {
            assert_eq!(o.len(), w.len());
            assert!(
                o.iter().zip(w).all(|(a, b)| a.to_bits() == b.to_bits()),
                "{spec}: records differ"
            );
        }
        assert_eq!(log.static_ish, whole.static_ish, "{spec}");
        assert_eq!(log.notes, whole.notes, "{spec}");
        for (s, w) in log.axes.iter().zip(&whole.axes) {
            assert_eq!(s.missing_gyro, w.missing_gyro, "{spec}");
            assert_eq!(s.missing_accel, w.missing_accel, "{spec}");
            assert_eq!(s.rejected, w.rejected, "{spec}");
            assert_eq!(s.output_column, w.output_column, "{spec}");
            assert_eq!(s.filter, w.filter, "{spec}");
            let close = |a: Option<f64>, b: Option<f64>| match (a, b) {
                (Some(a), Some(b)) => (a - b).abs() <= 1e-12 * b.abs(),
                (a, b) => a == b,
            };
            for (a, b) in [
                (s.input_level_deg_s_rt_hz, w.input_level_deg_s_rt_hz),
                (s.output_level_deg_s_rt_hz, w.output_level_deg_s_rt_hz),
                (s.input_rms_deg_s, w.input_rms_deg_s),
                (s.output_rms_deg_s, w.output_rms_deg_s),
                (s.level_ratio, w.level_ratio),
                (s.final_bias_deg_s2, w.final_bias_deg_s2),
            ] {
                assert!(close(a, b), "{spec}: {a:?} vs {b:?}");
            }
        }
    }

    /// Every kind of spec that streams: each filter alone, and chains of static stages.
    const STREAMED_SPECS: [&str; 10] = [
        "butterworth:2:50",
        "pt1:80",
        "kalman",
        "bias-aware",
        "raw",
        "pt1:80+notch:220:40",
        "pt2:90",
        "pt3:120+bw:2:200",
        "notch:50:10",
        "pt1:80+notch:220:40+bw:4:300",
    ];

    #[test]
    fn blocks_give_the_in_memory_result() {
        for spec in STREAMED_SPECS {
            // Long (the moments), short (the held head), a leading gap longer than a block.
            compare(spec, 20_000, 337, 0);
            compare(spec, 1_000, 64, 0);
            compare(spec, 20_000, 100, 450);
        }
    }

    #[test]
    fn moving_notches_and_the_model_filters_do_not_stream() {
        let platform = Platform::paper_default();
        let g = vec![0.0; 100];
        let gyros: Vec<GyroRecord<'_>> = platform
            .axes
            .iter()
            .map(|&axis| GyroRecord {
                axis,
                column: "g",
                rate_rad_s: &g,
            })
            .collect();
        // Designed, then declined: a model filter, and a chain with a dynamic notch (800 Hz).
        for spec in ["optimal", "pt1:80+dyn-notch:1:60:300"] {
            let input = LogFilterInput {
                platform: &platform,
                filter: spec.parse().unwrap(),
                jerk_density_rad_s3_rt_hz: None,
                low_pass_from_platform: false,
                gyros: &gyros,
                acceleration: Acceleration::None,
                noise: NoiseOrigin::Platform(platform.filter.noise),
                figures: false,
                throttle: None,
                motors: &[],
            };
            assert!(StreamedFilter::start(&input).unwrap().is_none(), "{spec}");
            assert!(!StreamedFilter::streams(&input.filter), "{spec}");
        }
        for spec in STREAMED_SPECS {
            assert!(StreamedFilter::streams(&spec.parse().unwrap()), "{spec}");
        }
        for spec in [
            "optimal",
            "smoother",
            "dyn-notch",
            "rpm",
            "pt1:80+dyn-notch",
            "raw+pt1:80",
        ] {
            assert!(!StreamedFilter::streams(&spec.parse().unwrap()), "{spec}");
        }
    }
}
