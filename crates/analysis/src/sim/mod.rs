//! Sensor and platform simulation.
//!
//! [`simulate`] runs a [`Platform`] through a [`Motion`](motion::Motion) for a duration and
//! returns every sensor channel and the truth beside it, in SI units ([`SimOutput`]);
//! [`SimOutput::columns`] gives the same data as named columns in the units of docs/design.md §4
//! (`t[s]`, `gyro_x[deg/s]`, `acc_1[m/s^2]`, `rate_true_x[deg/s]`, `alpha_true_x[deg/s^2]`), for
//! the command-line tool to write as CSV.
//!
//! # How a record is made
//!
//! 1. The motion is realized on the half-sample grid `t_j = j T/2` ([`motion::Trajectory`]):
//!    body rate, angular acceleration and the specific force at the origin, analytic (random
//!    motion: exact trigonometric sums), gravity following the attitude.
//! 2. Every sensor integrates its bandwidth model exactly over each step with its input at the
//!    step's start, middle and end ([`dynamics`]), and adds its noise terms ([`noise`]): see
//!    the [`gyro`] and [`accel`] models for the equations.
//! 3. Sample `k` is taken at `t_k = k/fs`, `k = 0 … n−1`, `n = round(duration · fs)`.
//!
//! # Determinism
//!
//! The same platform, motion, duration and seed give the same bits on every machine: every
//! random number comes from ChaCha12 streams (one per sensor, one per random motion channel)
//! through operations whose results IEEE-754 fixes, and every transcendental function is the
//! pure-Rust `libm` ([`noise`] explains). Adding or removing a sensor leaves the noise of the
//! others unchanged (streams are numbered by the sensor's kind and index).

pub mod accel;
pub mod dynamics;
mod fft;
pub mod gyro;
pub mod motion;
pub mod noise;

use gyroaid_core::Axis;
use gyroaid_core::units::DEG_PER_RAD;

use crate::platform::Platform;
use crate::progress::Progress;
use crate::vec3::dot;
use motion::{Kinematics, Motion, Trajectory};

/// What went wrong setting up a simulation.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum SimError {
    /// A motion parameter is out of range.
    #[error("motion `{key}` = {value} is out of range: allowed {allowed}")]
    Motion {
        /// The key (`rate.x.frequency_hz`).
        key: String,
        /// The value given.
        value: f64,
        /// The allowed range.
        allowed: String,
    },
    /// A motion file does not parse.
    #[error("motion file{}: {message}", line_column.map(|(l, c)| format!(", line {l}, column {c}")).unwrap_or_default())]
    MotionFile {
        /// The parser's message.
        message: String,
        /// 1-based line and column.
        line_column: Option<(usize, usize)>,
    },
    /// A motion component at or above the Nyquist frequency.
    #[error(
        "motion `{key}` reaches {frequency_hz} Hz, at or above the Nyquist frequency {nyquist_hz} Hz"
    )]
    MotionAboveNyquist {
        /// The key.
        key: String,
        /// The frequency, Hz.
        frequency_hz: f64,
        /// Nyquist, Hz.
        nyquist_hz: f64,
    },
    /// The duration is not positive and finite, or too long.
    #[error("duration_s = {duration_s} is out of range: allowed 0 < duration ≤ {max_s} s")]
    Duration {
        /// The duration given, s.
        duration_s: f64,
        /// The longest duration accepted, s.
        max_s: f64,
    },
}

/// Options of one simulation run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimOptions {
    /// Record length, s (`round(duration · fs)` samples).
    pub duration_s: f64,
    /// Seed of every random stream.
    pub seed: u64,
    /// Also record each accelerometer's noise-free ideal reading `u · f(r)` (nominal axis, no
    /// dynamics), as `acc_true_<n>` columns.
    pub accel_truth: bool,
}

impl Default for SimOptions {
    fn default() -> Self {
        Self {
            duration_s: 10.0,
            seed: 1,
            accel_truth: false,
        }
    }
}

/// Longest record accepted, samples (2³¹: about 31 days at 800 Hz).
pub const MAX_SAMPLES: usize = 1 << 31;

/// One recorded sensor channel, SI.
#[derive(Clone, Debug, PartialEq)]
pub struct SensorChannel {
    /// The sensor's name in the platform.
    pub name: String,
    /// The column name (`gyro_x`, `acc_1`).
    pub column: String,
    /// Samples, rad/s (gyro) or m/s² (accelerometer).
    pub values: Vec<f64>,
}

/// One truth channel about an axis, SI.
#[derive(Clone, Debug, PartialEq)]
pub struct AxisChannel {
    /// The axis.
    pub axis: Axis,
    /// Samples, rad/s (rate) or rad/s² (angular acceleration).
    pub values: Vec<f64>,
}

/// A simulated record, SI units.
#[derive(Clone, Debug, PartialEq)]
pub struct SimOutput {
    /// Sample rate, Hz.
    pub sample_rate_hz: f64,
    /// Index of the first sample: 0, or the block's first in a [`Simulation`] run in blocks.
    pub first_sample: usize,
    /// The options used.
    pub options: SimOptions,
    /// Gyro channels in platform order, rad/s.
    pub gyros: Vec<SensorChannel>,
    /// Accelerometer channels in platform order, m/s².
    pub accelerometers: Vec<SensorChannel>,
    /// True body rate about each platform axis, rad/s.
    pub rate_true_rad_s: Vec<AxisChannel>,
    /// True angular acceleration about each platform axis, rad/s².
    pub accel_true_rad_s2: Vec<AxisChannel>,
    /// Noise-free ideal accelerometer readings (empty unless `accel_truth`), m/s².
    pub accel_reading_true_m_s2: Vec<SensorChannel>,
}

impl SimOutput {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.gyros
            .first()
            .map(|c| c.values.len())
            .or_else(|| self.rate_true_rad_s.first().map(|c| c.values.len()))
            .unwrap_or(0)
    }

    /// True when the record has no samples.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Time of sample `k` of this output, s: `(first_sample + k) / fs`.
    pub fn time_s(&self, k: usize) -> f64 {
        (self.first_sample + k) as f64 / self.sample_rate_hz
    }

    /// The record as named columns in the file units of docs/design.md §4, in order: `t[s]`, the
    /// gyros (`deg/s`), the accelerometers (`m/s^2`), `rate_true_<axis>[deg/s]`,
    /// `alpha_true_<axis>[deg/s^2]`, then `acc_true_<n>[m/s^2]` if recorded.
    pub fn columns(&self) -> Vec<Column<'_>> {
        let mut cols = vec![Column {
            name: "t".into(),
            unit: "s",
            scale: 1.0,
            data: ColumnData::Time {
                sample_rate_hz: self.sample_rate_hz,
                first: self.first_sample,
                len: self.len(),
            },
        }];
        for g in &self.gyros {
            cols.push(Column::samples(&g.column, "deg/s", DEG_PER_RAD, &g.values));
        }
        for a in &self.accelerometers {
            cols.push(Column::samples(&a.column, "m/s^2", 1.0, &a.values));
        }
        for r in &self.rate_true_rad_s {
            cols.push(Column::samples(
                &format!("rate_true_{}", r.axis),
                "deg/s",
                DEG_PER_RAD,
                &r.values,
            ));
        }
        for r in &self.accel_true_rad_s2 {
            cols.push(Column::samples(
                &format!("alpha_true_{}", r.axis),
                "deg/s^2",
                DEG_PER_RAD,
                &r.values,
            ));
        }
        for a in &self.accel_reading_true_m_s2 {
            cols.push(Column::samples(&a.column, "m/s^2", 1.0, &a.values));
        }
        cols
    }
}

/// Where a column's values come from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ColumnData<'a> {
    /// `t_k = (first + k) / fs`.
    Time {
        /// Sample rate, Hz.
        sample_rate_hz: f64,
        /// Index of the first sample in the record.
        first: usize,
        /// Number of samples.
        len: usize,
    },
    /// Stored samples (SI).
    Samples(&'a [f64]),
}

/// A named column view: `value(k) = data[k] · scale` in `unit`.
#[derive(Clone, Debug, PartialEq)]
pub struct Column<'a> {
    /// Column name without unit (`gyro_x`).
    pub name: String,
    /// Unit as written in the header bracket (`deg/s`).
    pub unit: &'static str,
    /// Factor from the SI data to `unit`.
    pub scale: f64,
    /// The data.
    pub data: ColumnData<'a>,
}

impl<'a> Column<'a> {
    fn samples(name: &str, unit: &'static str, scale: f64, data: &'a [f64]) -> Self {
        Self {
            name: name.to_string(),
            unit,
            scale,
            data: ColumnData::Samples(data),
        }
    }

    /// The header cell, `name[unit]`.
    pub fn header(&self) -> String {
        format!("{}[{}]", self.name, self.unit)
    }

    /// Number of values.
    pub fn len(&self) -> usize {
        match self.data {
            ColumnData::Time { len, .. } => len,
            ColumnData::Samples(d) => d.len(),
        }
    }

    /// True when the column is empty.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Value `k` in the column's unit.
    #[inline]
    pub fn value(&self, k: usize) -> f64 {
        match self.data {
            ColumnData::Time {
                sample_rate_hz,
                first,
                ..
            } => (first + k) as f64 / sample_rate_hz,
            ColumnData::Samples(d) => d[k] * self.scale,
        }
    }
}

/// Stream numbers: gyros `i`, accelerometers `ACCEL_STREAM_BASE + i`.
const ACCEL_STREAM_BASE: u64 = 1 << 20;

/// Samples between progress reports.
const PROGRESS_CHUNK: usize = 1 << 14;

/// Simulates `platform` through `motion`: the whole record in memory (a [`Simulation`] of
/// one block).
///
/// Errors: a duration out of range, a motion out of range or at/above Nyquist.
pub fn simulate(
    platform: &Platform,
    motion: &Motion,
    options: &SimOptions,
    progress: &dyn Progress,
) -> Result<SimOutput, SimError> {
    let mut sim = Simulation::new(platform, motion, options)?;
    progress.start(sim.len() as u64, "simulating");
    let output = sim.next_block(sim.len(), progress);
    progress.finish();
    Ok(output)
}

/// A simulation run in blocks of samples, so that a record of any length is written in the
/// memory of a block: the blocks of [`Simulation::next_block`], one after the other, hold the
/// bits [`simulate`] gives for the whole record (the same steps; only where they are stored
/// differs). A random motion is realized for the whole record first
/// ([`motion::Trajectory`]: two tables of `2n + 1` points per random channel), so its memory
/// grows with the record; the other motions take none.
pub struct Simulation<'p> {
    platform: &'p Platform,
    options: SimOptions,
    fs: f64,
    /// Samples in the record, and the index of the next one.
    n: usize,
    next: usize,
    traj: Trajectory,
    /// The kinematics at the last sample taken.
    k0: Kinematics,
    gyros: Vec<gyro::GyroSim>,
    accels: Vec<accel::AccelSim>,
    axis_idx: Vec<usize>,
}

impl<'p> Simulation<'p> {
    /// Sets up the run: the motion realized, every sensor started.
    ///
    /// Errors: a duration out of range, a motion out of range or at/above Nyquist.
    pub fn new(
        platform: &'p Platform,
        motion: &Motion,
        options: &SimOptions,
    ) -> Result<Self, SimError> {
        let fs = platform.sample_rate_hz;
        let max_s = MAX_SAMPLES as f64 / fs;
        if !(options.duration_s > 0.0 && options.duration_s <= max_s) {
            return Err(SimError::Duration {
                duration_s: options.duration_s,
                max_s,
            });
        }
        let n = ((options.duration_s * fs).round() as usize).max(1);
        let seed = options.seed;
        let mut traj = Trajectory::new(motion, fs, n, seed)?;
        let k0 = traj.advance();
        let gyros = platform
            .gyros
            .iter()
            .enumerate()
            .map(|(i, g)| gyro::GyroSim::new(g, fs, seed, i as u64, &k0))
            .collect();
        let accels = platform
            .accelerometers
            .iter()
            .enumerate()
            .map(|(i, a)| accel::AccelSim::new(a, fs, seed, ACCEL_STREAM_BASE + i as u64, &k0))
            .collect();
        Ok(Simulation {
            platform,
            options: *options,
            fs,
            n,
            next: 0,
            traj,
            k0,
            gyros,
            accels,
            axis_idx: platform.axes.iter().map(|a| a.index()).collect(),
        })
    }

    /// Samples in the whole record.
    pub fn len(&self) -> usize {
        self.n
    }

    /// Whether the record has no samples (never: a record has at least one).
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Samples not yet given out.
    pub fn remaining(&self) -> usize {
        self.n - self.next
    }

    /// The next `rows` samples (fewer at the end of the record, none after it), reporting
    /// each [`PROGRESS_CHUNK`] samples to `progress` (started by the caller).
    pub fn next_block(&mut self, rows: usize, progress: &dyn Progress) -> SimOutput {
        let rows = rows.min(self.remaining());
        let first = self.next;
        let platform = self.platform;
        let with_rows = |count: usize| -> Vec<Vec<f64>> {
            (0..count).map(|_| Vec::with_capacity(rows)).collect()
        };
        let mut gyro_out = with_rows(self.gyros.len());
        let mut acc_out = with_rows(self.accels.len());
        let mut rate_out = with_rows(self.axis_idx.len());
        let mut alpha_out = with_rows(self.axis_idx.len());
        let mut acc_true = with_rows(if self.options.accel_truth {
            self.accels.len()
        } else {
            0
        });
        let axis_idx = &self.axis_idx;
        let record_truth = |k: &Kinematics,
                            rate_out: &mut Vec<Vec<f64>>,
                            alpha_out: &mut Vec<Vec<f64>>,
                            acc_true: &mut Vec<Vec<f64>>| {
            for (j, &ax) in axis_idx.iter().enumerate() {
                rate_out[j].push(k.rate_rad_s[ax]);
                alpha_out[j].push(k.accel_rad_s2[ax]);
            }
            for (j, a) in platform
                .accelerometers
                .iter()
                .enumerate()
                .take(acc_true.len())
            {
                acc_true[j].push(dot(&a.axis, &k.specific_force_at(&a.position_m)));
            }
        };
        let mut unreported = 0usize;
        for k in first..first + rows {
            if k == 0 {
                // The first sample: the sensors' outputs at rest in the initial motion.
                for (g, out) in self.gyros.iter_mut().zip(gyro_out.iter_mut()) {
                    out.push(g.first());
                }
                for (a, out) in self.accels.iter_mut().zip(acc_out.iter_mut()) {
                    out.push(a.first());
                }
                record_truth(&self.k0, &mut rate_out, &mut alpha_out, &mut acc_true);
            } else {
                let km = self.traj.advance();
                let k1 = self.traj.advance();
                for (g, out) in self.gyros.iter_mut().zip(gyro_out.iter_mut()) {
                    out.push(g.step(&self.k0, &km, &k1));
                }
                for (a, out) in self.accels.iter_mut().zip(acc_out.iter_mut()) {
                    out.push(a.step(&self.k0, &km, &k1));
                }
                record_truth(&k1, &mut rate_out, &mut alpha_out, &mut acc_true);
                self.k0 = k1;
            }
            unreported += 1;
            if unreported == PROGRESS_CHUNK {
                progress.advance(PROGRESS_CHUNK as u64);
                unreported = 0;
            }
        }
        progress.advance(unreported as u64);
        self.next += rows;

        let channel = |name: &str, column: &str, values: Vec<f64>| SensorChannel {
            name: name.to_string(),
            column: column.to_string(),
            values,
        };
        SimOutput {
            sample_rate_hz: self.fs,
            first_sample: first,
            options: self.options,
            gyros: platform
                .gyros
                .iter()
                .zip(gyro_out)
                .map(|(g, v)| channel(&g.name, &g.column, v))
                .collect(),
            accelerometers: platform
                .accelerometers
                .iter()
                .zip(acc_out)
                .map(|(a, v)| channel(&a.name, &a.column, v))
                .collect(),
            rate_true_rad_s: platform
                .axes
                .iter()
                .zip(rate_out)
                .map(|(a, values)| AxisChannel { axis: *a, values })
                .collect(),
            accel_true_rad_s2: platform
                .axes
                .iter()
                .zip(alpha_out)
                .map(|(a, values)| AxisChannel { axis: *a, values })
                .collect(),
            accel_reading_true_m_s2: platform
                .accelerometers
                .iter()
                .zip(acc_true)
                .map(|(a, v)| channel(&a.name, &truth_column(&a.column), v))
                .collect(),
        }
    }
}

/// Column name of an accelerometer's noise-free reading: `acc_1` → `acc_true_1`, else
/// `<column>_true`.
pub fn truth_column(column: &str) -> String {
    match column.strip_prefix("acc_") {
        Some(rest) => format!("acc_true_{rest}"),
        None => format!("{column}_true"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::progress::NoProgress;
    use motion::{Tone, Waveform};

    /// Bitwise equality of two records' samples (NaN-safe), channel by channel.
    fn same_bits(a: &SimOutput, b: &SimOutput) {
        let chans = |o: &SimOutput| -> Vec<Vec<u64>> {
            o.gyros
                .iter()
                .chain(&o.accelerometers)
                .chain(&o.accel_reading_true_m_s2)
                .map(|c| c.values.iter().map(|v| v.to_bits()).collect())
                .chain(
                    o.rate_true_rad_s
                        .iter()
                        .chain(&o.accel_true_rad_s2)
                        .map(|c| c.values.iter().map(|v| v.to_bits()).collect()),
                )
                .collect()
        };
        assert_eq!(chans(a), chans(b));
        let times =
            |o: &SimOutput| -> Vec<u64> { (0..o.len()).map(|k| o.time_s(k).to_bits()).collect() };
        assert_eq!(times(a), times(b));
    }

    /// Blocks of `rows` samples put end to end.
    fn in_blocks(
        platform: &Platform,
        motion: &Motion,
        options: &SimOptions,
        rows: usize,
    ) -> SimOutput {
        let mut sim = Simulation::new(platform, motion, options).unwrap();
        let mut whole = sim.next_block(rows, &NoProgress);
        assert_eq!(whole.first_sample, 0);
        while sim.remaining() > 0 {
            let block = sim.next_block(rows, &NoProgress);
            assert_eq!(block.first_sample, whole.len());
            assert_eq!(block.len(), rows.min(sim.len() - whole.len()));
            let append = |to: &mut Vec<SensorChannel>, from: Vec<SensorChannel>| {
                for (t, f) in to.iter_mut().zip(from) {
                    t.values.extend(f.values);
                }
            };
            append(&mut whole.gyros, block.gyros);
            append(&mut whole.accelerometers, block.accelerometers);
            append(
                &mut whole.accel_reading_true_m_s2,
                block.accel_reading_true_m_s2,
            );
            for (t, f) in whole.rate_true_rad_s.iter_mut().zip(block.rate_true_rad_s) {
                t.values.extend(f.values);
            }
            for (t, f) in whole
                .accel_true_rad_s2
                .iter_mut()
                .zip(block.accel_true_rad_s2)
            {
                t.values.extend(f.values);
            }
        }
        assert!(sim.next_block(rows, &NoProgress).is_empty());
        whole
    }

    /// The blocks of a run give the whole record's bits, whatever the block length (the
    /// sensors' states, the noise streams and the motion carry over), for an analytic motion,
    /// a random one and the accelerometers' truth.
    #[test]
    fn blocks_give_the_bits_of_the_whole_record() {
        let platform = Platform::paper_default();
        let mut sine = Motion::stationary();
        sine.rate_rad_s[0] = Waveform::MultiSine {
            tones: vec![Tone {
                amplitude: 0.03,
                frequency_hz: 15.0,
                phase_rad: 0.0,
            }],
            offset: 0.0,
        };
        let mut random = Motion::stationary();
        random.rate_rad_s[1] = Waveform::Random {
            psd: vec![(0.1, 1e-4), (50.0, 1e-6)],
        };
        for motion in [Motion::stationary(), sine, random] {
            let options = SimOptions {
                duration_s: 3.0,
                seed: 9,
                accel_truth: true,
            };
            let whole = simulate(&platform, &motion, &options, &NoProgress).unwrap();
            assert_eq!(whole.len(), 2400);
            for rows in [1, 37, 1000, 2400, 5000] {
                same_bits(&in_blocks(&platform, &motion, &options, rows), &whole);
            }
        }
    }
}
