//! The paper's experiments on a simulated platform (Lin et al. 2011, §§2–4).
//!
//! [`reproduce`] runs, on the default platform of docs/design.md §2 (or any platform):
//!
//! 1. **Zero-position test** (paper Figs. 1–3 and 7): the platform at rest; the raw gyro, the
//!    2nd-order 50 Hz Butterworth output and the Kalman output, with their noise levels in the
//!    paper's sense (`RMS / √(fs/2)`, [`crate::levels::paper_level`]) beside the paper's
//!    0.005, 0.002 and 0.00125 °/s/√Hz, and Welch spectra. The Kalman filter runs in both
//!    readings of `R` and `Q` (physical `T²·Q` from the sensor specifications; the paper's
//!    `R = 35`, `Q = 0.3` per step with `Γ = 1`).
//! 2. **Open-loop sine tests** (Figs. 8–9): the platform turning with a 2 Hz and a 15 Hz sine;
//!    the delay of each output behind the true rate and the Kalman output's lead over the
//!    Butterworth output, measured from the signals by sine fits
//!    ([`crate::delay::delay_at`]), beside the analytic value from the filters' and sensors'
//!    responses and the paper's 3 ms and 8 ms.
//! 3. **Sweeps** of the Kalman noise level against the accelerometer baseline `L`, the
//!    accelerometer noise and the sample rate, measured on simulated static records, beside the
//!    white-noise closed form.
//!
//! Every number is measured from simulated signals; nothing is copied from the paper except the
//! reference values shown beside ours.

use gyroaid_core::Axis;
use gyroaid_core::filter::crossover_hz;
use gyroaid_core::units::{DEG_PER_RAD, RAD_PER_DEG};
use num_complex::Complex64;
use rayon::prelude::*;
use serde::Serialize;

use crate::delay::{self, DelayError};
use crate::levels;
use crate::platform::{Platform, PlatformError, PlatformFile, Response as SensorResponse};
use crate::progress::Progress;
use crate::psd::{self, WelchConfig};
use crate::rate_filter::{self, AxisFilter, AxisNoise, RateFilterError, RateFilterSpec, Reading};
use crate::sim::motion::Motion;
use crate::sim::{self, SimError, SimOptions, SimOutput};

/// The paper's noise levels, °/s/√Hz: raw gyro, 50 Hz Butterworth, Kalman.
pub const PAPER_LEVELS_DEG_S_RT_HZ: [f64; 3] = [0.005, 0.002, 0.00125];
/// The paper's lead of the Kalman output over the Butterworth output: (Hz, ms).
pub const PAPER_LEADS_MS: [(f64, f64); 2] = [(2.0, 3.0), (15.0, 8.0)];

/// What went wrong in a reproduction run.
#[derive(Debug, thiserror::Error)]
pub enum ReproduceError {
    /// The platform (or a swept variant) is invalid.
    #[error("platform: {0}")]
    Platform(#[from] PlatformError),
    /// The simulation refused its input.
    #[error("simulation: {0}")]
    Sim(#[from] SimError),
    /// A filter could not be built.
    #[error(transparent)]
    Filter(#[from] RateFilterError),
    /// A delay could not be measured.
    #[error("delay measurement: {0}")]
    Delay(#[from] DelayError),
    /// A level or spectrum could not be computed.
    #[error("noise level: {0}")]
    Level(#[from] levels::LevelError),
    /// A spectrum could not be computed.
    #[error("spectrum: {0}")]
    Psd(#[from] psd::PsdError),
    /// The platform lacks something the experiments need.
    #[error("{0}")]
    Setup(String),
}

/// Settings of a reproduction run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ReproduceConfig {
    /// Seed of every simulation.
    pub seed: u64,
    /// Length of the zero-position record, s.
    pub zero_position_s: f64,
    /// Length of each open-loop sine record, s.
    pub open_loop_s: f64,
    /// Amplitude of the open-loop sines, °/s.
    pub sine_amplitude_deg_s: f64,
    /// Frequencies of the open-loop tests, Hz.
    pub open_loop_freqs_hz: Vec<f64>,
    /// Length of each static record of the sweeps, s.
    pub sweep_s: f64,
    /// Accelerometer baselines swept, m.
    pub sweep_baseline_m: Vec<f64>,
    /// Accelerometer noise swept, µg RMS over the accelerometer's bandwidth.
    pub sweep_accel_noise_ug: Vec<f64>,
    /// Sample rates swept, Hz.
    pub sweep_sample_rate_hz: Vec<f64>,
    /// The axis the single-axis results are reported for.
    pub axis: Axis,
}

impl Default for ReproduceConfig {
    fn default() -> Self {
        Self {
            seed: 2011,
            zero_position_s: 60.0,
            open_loop_s: 20.0,
            sine_amplitude_deg_s: 2.0,
            open_loop_freqs_hz: vec![2.0, 15.0],
            sweep_s: 20.0,
            sweep_baseline_m: vec![0.02, 0.05, 0.1, 0.2, 0.5],
            sweep_accel_noise_ug: vec![10.0, 30.0, 100.0, 300.0, 1000.0, 3000.0],
            sweep_sample_rate_hz: vec![400.0, 800.0, 1600.0, 3200.0, 8000.0],
            axis: Axis::X,
        }
    }
}

/// One row of the zero-position table.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct NoiseRow {
    /// The filter.
    pub filter: String,
    /// Which reading of `R` and `Q` the row used ("—" for filters without them).
    pub reading: String,
    /// The paper's noise level `RMS/√(fs/2)`, °/s/√Hz.
    pub level_deg_s_rt_hz: f64,
    /// The paper's value for the same row, °/s/√Hz, where it gives one.
    pub paper_deg_s_rt_hz: Option<f64>,
    /// Level relative to the raw gyro's.
    pub ratio_to_raw: f64,
    /// RMS about the mean, °/s.
    pub rms_deg_s: f64,
    /// Mean one-sided density over 1–10 Hz (Welch), °/s/√Hz.
    pub density_1_10_hz_deg_s_rt_hz: f64,
    /// Steady-state Kalman gain, where the filter has one.
    pub steady_gain: Option<f64>,
}

/// A spectrum for a figure.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct NamedSpectrum {
    /// Legend label.
    pub label: String,
    /// Frequencies, Hz.
    pub frequency_hz: Vec<f64>,
    /// Amplitude spectral density, °/s/√Hz.
    pub asd_deg_s_rt_hz: Vec<f64>,
}

/// Named time series sharing one time axis.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TimeSeries {
    /// Time, s.
    pub time_s: Vec<f64>,
    /// `(label, values in °/s)`.
    pub series: Vec<(String, Vec<f64>)>,
}

/// The zero-position test.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ZeroPosition {
    /// Record length, s.
    pub duration_s: f64,
    /// Table rows: raw, Butterworth, Kalman (physical), Kalman (paper-literal).
    pub rows: Vec<NoiseRow>,
    /// Welch spectra of the same signals.
    pub spectra: Vec<NamedSpectrum>,
    /// The first second of every signal.
    pub excerpt: TimeSeries,
}

/// Delay of one filter's output behind the true rate in a sine test.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FilterDelay {
    /// The filter.
    pub filter: String,
    /// Measured delay behind the true rate, ms.
    pub delay_ms: f64,
    /// Its standard error over whole-cycle segments, ms.
    pub delay_std_error_ms: f64,
    /// Delay predicted from the filter and sensor responses, ms.
    pub analytic_delay_ms: f64,
    /// Measured amplitude ratio to the true rate.
    pub gain: f64,
}

/// One open-loop sine test.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct OpenLoop {
    /// Frequency, Hz.
    pub freq_hz: f64,
    /// Amplitude of the true rate, °/s.
    pub amplitude_deg_s: f64,
    /// Delay of each output.
    pub delays: Vec<FilterDelay>,
    /// Lead of the Kalman output over the Butterworth output, measured between the two
    /// signals, ms.
    pub kalman_lead_ms: f64,
    /// Its standard error, ms.
    pub kalman_lead_std_error_ms: f64,
    /// The lead predicted from the responses, ms.
    pub analytic_lead_ms: f64,
    /// The paper's lead, ms, where it gives one.
    pub paper_lead_ms: Option<f64>,
    /// Two periods of the true rate and the outputs.
    pub excerpt: TimeSeries,
}

/// One point of a sweep.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SweepPoint {
    /// The swept value, in the sweep's unit.
    pub value: f64,
    /// Kalman noise level, measured, °/s/√Hz.
    pub kalman_level_deg_s_rt_hz: f64,
    /// Kalman noise level from the white-noise closed form, °/s/√Hz.
    pub kalman_closed_form_deg_s_rt_hz: f64,
    /// Raw gyro level, measured, °/s/√Hz.
    pub raw_level_deg_s_rt_hz: f64,
    /// Butterworth level, measured, °/s/√Hz.
    pub butterworth_level_deg_s_rt_hz: f64,
    /// Steady-state gain.
    pub steady_gain: f64,
    /// Crossover of the complementary filter, Hz.
    pub crossover_hz: f64,
}

/// A sweep of one platform parameter.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Sweep {
    /// The parameter (`"baseline"`, `"accelerometer noise"`, `"sample rate"`).
    pub parameter: String,
    /// Its unit.
    pub unit: String,
    /// The points.
    pub points: Vec<SweepPoint>,
}

/// Analytic responses to the true rate (sensor dynamics and filter), for the delay figure.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AnalyticCurves {
    /// Frequencies, Hz (log-spaced).
    pub freq_hz: Vec<f64>,
    /// `(filter, delay behind the true rate in ms, gain)` per frequency.
    pub curves: Vec<AnalyticCurve>,
}

/// One filter's analytic response to the true rate.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AnalyticCurve {
    /// The filter.
    pub filter: String,
    /// Delay behind the true rate, ms.
    pub delay_ms: Vec<f64>,
    /// Gain from the true rate.
    pub gain: Vec<f64>,
}

/// One assumption of the default platform.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Assumption {
    /// The part.
    pub part: String,
    /// The value used.
    pub value: String,
    /// Where it comes from ("paper" or "assumed").
    pub source: String,
}

/// Everything a reproduction run measured.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Reproduction {
    /// Settings.
    pub config: ReproduceConfig,
    /// Platform name.
    pub platform: String,
    /// Sample rate, Hz.
    pub sample_rate_hz: f64,
    /// The platform's parts and where each value comes from.
    pub assumptions: Vec<Assumption>,
    /// `R` and `Q` of the reported axis from the specifications.
    pub noise: AxisNoise,
    /// Steady-state gain in the physical reading.
    pub kalman_gain_physical: f64,
    /// Steady-state gain in the paper-literal reading.
    pub kalman_gain_paper_literal: f64,
    /// Zero-position test.
    pub zero_position: ZeroPosition,
    /// Open-loop tests.
    pub open_loop: Vec<OpenLoop>,
    /// Sweeps.
    pub sweeps: Vec<Sweep>,
    /// Analytic delay and gain of each output against frequency.
    pub analytic: AnalyticCurves,
    /// Fault injection into the guarded filter (`crate::faults`).
    pub faults: Vec<crate::faults::FaultRow>,
    /// Where and why our numbers differ from the paper's.
    pub notes: Vec<String>,
}

/// Filters of the comparison, in table order.
struct Lineup {
    butterworth: RateFilterSpec,
    kalman: RateFilterSpec,
    literal: RateFilterSpec,
}

fn lineup(platform: &Platform, noise: &AxisNoise) -> Lineup {
    let f = &platform.filter;
    Lineup {
        butterworth: RateFilterSpec::Butterworth {
            order: f.butterworth_order as usize,
            cutoff_hz: f.butterworth_cutoff_hz,
        },
        kalman: RateFilterSpec::SteadyKalman {
            r: noise.r_rad2_s2,
            q: noise.q_rad2_s4,
            reading: Reading::Physical,
        },
        literal: RateFilterSpec::SteadyKalman {
            r: crate::platform::NoiseSource::PAPER_R,
            q: crate::platform::NoiseSource::PAPER_Q,
            reading: Reading::PaperLiteral,
        },
    }
}

/// Signals of one axis of a simulated record.
struct AxisSignals {
    gyro: Vec<f64>,
    alpha: Vec<f64>,
    truth: Vec<f64>,
}

fn axis_signals(
    platform: &Platform,
    out: &SimOutput,
    axis: Axis,
) -> Result<AxisSignals, ReproduceError> {
    let gyro_index = platform
        .gyros
        .iter()
        .position(|g| g.axis == axis)
        .ok_or(RateFilterError::NoGyro(axis))?;
    let accel: Vec<&[f64]> = out
        .accelerometers
        .iter()
        .map(|c| c.values.as_slice())
        .collect();
    let gyros: Vec<(Axis, &[f64])> = platform
        .gyros
        .iter()
        .zip(&out.gyros)
        .map(|(g, c)| (g.axis, c.values.as_slice()))
        .collect();
    let alpha = rate_filter::angular_acceleration(platform, &accel, &gyros)?
        .into_iter()
        .find(|(a, _)| *a == axis)
        .map(|(_, v)| v)
        .ok_or_else(|| {
            ReproduceError::Setup(format!("the accelerometers do not resolve the {axis} axis"))
        })?;
    let truth = out
        .rate_true_rad_s
        .iter()
        .find(|c| c.axis == axis)
        .map(|c| c.values.clone())
        .unwrap_or_else(|| vec![0.0; out.len()]);
    Ok(AxisSignals {
        gyro: out.gyros[gyro_index].values.clone(),
        alpha,
        truth,
    })
}

fn run(
    spec: &RateFilterSpec,
    fs: f64,
    s: &AxisSignals,
) -> Result<(AxisFilter, Vec<f64>), ReproduceError> {
    let f = spec.build(fs)?;
    let out = f.run(&s.gyro, &s.alpha).rate_rad_s;
    Ok((f, out))
}

fn welch_config(fs: f64, n: usize) -> WelchConfig {
    let nperseg = (fs as usize * 4)
        .next_power_of_two()
        .min(n.next_power_of_two() / 2)
        .max(64);
    WelchConfig {
        nperseg: Some(nperseg),
        ..WelchConfig::default()
    }
}

fn to_deg(v: &[f64]) -> Vec<f64> {
    v.iter().map(|x| x * DEG_PER_RAD).collect()
}

/// Steady-state white-noise closed form of the Kalman output's standard deviation, rad/s:
/// `σ² = R K/(2 − K) + (1 − K)² T² Q / (1 − (1 − K)²)`.
pub fn closed_form_sigma(r: f64, q: f64, k: f64, sample_period_s: f64) -> f64 {
    let c = 1.0 - k;
    (r * k / (2.0 - k) + c * c * sample_period_s * sample_period_s * q / (1.0 - c * c)).sqrt()
}

/// Complex response of a sensor's bandwidth model at `f` Hz.
fn sensor_response(r: &SensorResponse, f: f64) -> Complex64 {
    r.complex_response(f).0
}

/// Delay of `h` (a response to a sine of the true rate), s: `−arg(h)/(2πf)`.
fn delay_of(h: Complex64, f: f64) -> f64 {
    -h.arg() / (std::f64::consts::TAU * f)
}

/// Analytic response of a filter's output to the true rate: gyro path through the gyro's
/// dynamics, acceleration path through `jω` and the accelerometers' dynamics (the reported
/// axis's accelerometers are assumed alike).
fn analytic_total(filter: &AxisFilter, platform: &Platform, axis: Axis, f: f64) -> Complex64 {
    let gyro = platform
        .gyro_on(axis)
        .map(|g| sensor_response(&g.response, f))
        .unwrap_or(Complex64::new(1.0, 0.0));
    let mut h = filter.gyro_response(f).h * gyro;
    if let Some(a) = filter.accel_response(f) {
        let acc = platform
            .accelerometers
            .first()
            .map(|a| sensor_response(&a.response, f))
            .unwrap_or(Complex64::new(1.0, 0.0));
        h += a.h * Complex64::new(0.0, std::f64::consts::TAU * f) * acc;
    }
    h
}

fn describe_assumptions(p: &Platform) -> Vec<Assumption> {
    let mut a = vec![Assumption {
        part: "sample rate".into(),
        value: format!(
            "{} Hz (T = {} ms)",
            p.sample_rate_hz,
            1e3 / p.sample_rate_hz
        ),
        source: "paper".into(),
    }];
    if let Some(g) = p.gyros.first() {
        a.push(Assumption {
            part: "gyro white noise".into(),
            value: format!("{:.4} °/s/√Hz", g.noise_density_rad_s_rt_hz * DEG_PER_RAD),
            source: "paper".into(),
        });
        a.push(Assumption {
            part: "gyro bias instability".into(),
            value: format!("{:.2} °/h", g.bias_instability_rad_s * DEG_PER_RAD * 3600.0),
            source: "assumed (paper: PSD rises at low frequency)".into(),
        });
        a.push(Assumption {
            part: "gyro bandwidth".into(),
            value: match g.response.bandwidth_hz() {
                Some(b) => format!("{b} Hz, {}", response_name(&g.response)),
                None => "ideal".into(),
            },
            source: "assumed (typical piezo gyro)".into(),
        });
    }
    if let Some(acc) = p.accelerometers.first() {
        let fs = p.sample_rate_hz;
        a.push(Assumption {
            part: "accelerometers".into(),
            value: format!(
                "{} × {:.0} µg RMS per sample, {} bandwidth",
                p.accelerometers.len(),
                acc.noise_variance_m2_s4(fs).sqrt() / gyroaid_core::units::STANDARD_GRAVITY_M_S2
                    * 1e6,
                acc.response
                    .bandwidth_hz()
                    .map(|b| format!("{b} Hz"))
                    .unwrap_or_else(|| "ideal".into())
            ),
            source: "paper (CF-1: 300 µg RMS, 100 Hz)".into(),
        });
        let positions: Vec<String> = p
            .accelerometers
            .iter()
            .map(|a| {
                format!(
                    "{} ({:.3}, {:.3}, {:.3}) m",
                    a.name, a.position_m[0], a.position_m[1], a.position_m[2]
                )
            })
            .collect();
        a.push(Assumption {
            part: "accelerometer layout".into(),
            value: positions.join("; "),
            source: "assumed (small inner frame; paper eqs. 13–14 geometry)".into(),
        });
    }
    a.push(Assumption {
        part: "baseline filter".into(),
        value: format!(
            "Butterworth low-pass, order {}, {} Hz",
            p.filter.butterworth_order, p.filter.butterworth_cutoff_hz
        ),
        source: "paper".into(),
    });
    a
}

fn response_name(r: &SensorResponse) -> &'static str {
    match r {
        SensorResponse::Ideal => "ideal",
        SensorResponse::FirstOrder { .. } => "first-order",
        SensorResponse::SecondOrder { .. } => "second-order",
    }
}

fn level(x: &[f64], fs: f64) -> Result<f64, ReproduceError> {
    Ok(levels::paper_level(x, fs)? * DEG_PER_RAD)
}

fn zero_position(
    platform: &Platform,
    config: &ReproduceConfig,
    noise: &AxisNoise,
    progress: &dyn Progress,
) -> Result<ZeroPosition, ReproduceError> {
    let fs = platform.sample_rate_hz;
    let opts = SimOptions {
        duration_s: config.zero_position_s,
        seed: config.seed,
        accel_truth: false,
    };
    let out = sim::simulate(platform, &Motion::stationary(), &opts, progress)?;
    let s = axis_signals(platform, &out, config.axis)?;
    let l = lineup(platform, noise);
    let (_, bw) = run(&l.butterworth, fs, &s)?;
    let (kf, kalman) = run(&l.kalman, fs, &s)?;
    let (kl, literal) = run(&l.literal, fs, &s)?;
    // Skip the first second: filter start-up.
    let skip = (fs as usize).min(s.gyro.len() / 4);
    // (filter, reading, signal, paper level, steady gain)
    type Row<'a> = (&'a str, &'a str, &'a [f64], Option<f64>, Option<f64>);
    let signals: [Row<'_>; 4] = [
        (
            "raw gyro",
            "—",
            &s.gyro,
            Some(PAPER_LEVELS_DEG_S_RT_HZ[0]),
            None,
        ),
        (
            "Butterworth 50 Hz",
            "—",
            &bw,
            Some(PAPER_LEVELS_DEG_S_RT_HZ[1]),
            None,
        ),
        (
            "Kalman",
            "physical: R, Q from the specifications, process noise T²·Q",
            &kalman,
            Some(PAPER_LEVELS_DEG_S_RT_HZ[2]),
            kf.steady_gain().map(|g| g[0]),
        ),
        (
            "Kalman (paper-literal)",
            "paper-literal: R = 35, Q = 0.3 per step, Γ = 1",
            &literal,
            Some(PAPER_LEVELS_DEG_S_RT_HZ[2]),
            kl.steady_gain().map(|g| g[0]),
        ),
    ];
    let raw_level = level(&s.gyro[skip..], fs)?;
    let mut rows = Vec::new();
    let mut spectra = Vec::new();
    let cfg = welch_config(fs, s.gyro.len() - skip);
    for (name, reading, x, paper, gain) in signals {
        let x = &x[skip..];
        let lv = level(x, fs)?;
        let spec = psd::welch(x, fs, &cfg, &crate::progress::NoProgress)?;
        let band = levels::band_density(&spec, 1.0, 10.0)? * DEG_PER_RAD;
        rows.push(NoiseRow {
            filter: name.into(),
            reading: reading.into(),
            level_deg_s_rt_hz: lv,
            paper_deg_s_rt_hz: paper,
            ratio_to_raw: lv / raw_level,
            rms_deg_s: levels::mean_rms(x).1 * DEG_PER_RAD,
            density_1_10_hz_deg_s_rt_hz: band,
            steady_gain: gain,
        });
        spectra.push(NamedSpectrum {
            label: name.into(),
            frequency_hz: spec.frequency_hz.iter().skip(1).copied().collect(),
            asd_deg_s_rt_hz: spec
                .power
                .iter()
                .skip(1)
                .map(|p| p.sqrt() * DEG_PER_RAD)
                .collect(),
        });
    }
    let m = (fs as usize).min(s.gyro.len());
    let excerpt = TimeSeries {
        time_s: (0..m).map(|k| (skip + k) as f64 / fs).collect(),
        series: vec![
            ("raw gyro".into(), to_deg(&s.gyro[skip..skip + m])),
            ("Butterworth 50 Hz".into(), to_deg(&bw[skip..skip + m])),
            ("Kalman".into(), to_deg(&kalman[skip..skip + m])),
        ],
    };
    Ok(ZeroPosition {
        duration_s: config.zero_position_s,
        rows,
        spectra,
        excerpt,
    })
}

fn open_loop(
    platform: &Platform,
    config: &ReproduceConfig,
    noise: &AxisNoise,
    freq_hz: f64,
    progress: &dyn Progress,
) -> Result<OpenLoop, ReproduceError> {
    let fs = platform.sample_rate_hz;
    let amp = config.sine_amplitude_deg_s * RAD_PER_DEG;
    let motion = Motion::sine_rate(&platform.axes, amp, freq_hz);
    let opts = SimOptions {
        duration_s: config.open_loop_s,
        seed: config.seed.wrapping_add(freq_hz.to_bits()),
        accel_truth: false,
    };
    let out = sim::simulate(platform, &motion, &opts, progress)?;
    let s = axis_signals(platform, &out, config.axis)?;
    let l = lineup(platform, noise);
    let raw = RateFilterSpec::Raw;
    let (raw_f, raw_out) = run(&raw, fs, &s)?;
    let (bw_f, bw) = run(&l.butterworth, fs, &s)?;
    let (kf_f, kalman) = run(&l.kalman, fs, &s)?;
    // Drop one second of start-up, keep whole periods.
    let skip = (fs as usize).min(s.gyro.len() / 4);
    let period = fs / freq_hz;
    let periods = ((s.gyro.len() - skip) as f64 / period).floor();
    let end = skip + (periods * period).floor() as usize;
    let seg = 8usize.min(periods as usize).max(2);
    let truth = &s.truth[skip..end];
    let mut delays = Vec::new();
    for (name, f, y) in [
        ("raw gyro", &raw_f, &raw_out),
        ("Butterworth 50 Hz", &bw_f, &bw),
        ("Kalman", &kf_f, &kalman),
    ] {
        let d = delay::delay_at(truth, &y[skip..end], fs, freq_hz, seg)?;
        delays.push(FilterDelay {
            filter: name.into(),
            delay_ms: d.delay_s * 1e3,
            delay_std_error_ms: d.delay_std_error_s * 1e3,
            analytic_delay_ms: delay_of(analytic_total(f, platform, config.axis, freq_hz), freq_hz)
                * 1e3,
            gain: d.gain,
        });
    }
    // The lead of the Kalman output: the delay of the Butterworth output behind it.
    let lead = delay::delay_at(&kalman[skip..end], &bw[skip..end], fs, freq_hz, seg)?;
    let analytic_lead = delays[1].analytic_delay_ms - delays[2].analytic_delay_ms;
    let m = ((2.0 * period) as usize).min(end - skip);
    let excerpt = TimeSeries {
        time_s: (0..m).map(|k| (skip + k) as f64 / fs).collect(),
        series: vec![
            ("true rate".into(), to_deg(&s.truth[skip..skip + m])),
            ("raw gyro".into(), to_deg(&s.gyro[skip..skip + m])),
            ("Butterworth 50 Hz".into(), to_deg(&bw[skip..skip + m])),
            ("Kalman".into(), to_deg(&kalman[skip..skip + m])),
        ],
    };
    Ok(OpenLoop {
        freq_hz,
        amplitude_deg_s: config.sine_amplitude_deg_s,
        delays,
        kalman_lead_ms: lead.delay_s * 1e3,
        kalman_lead_std_error_ms: lead.delay_std_error_s * 1e3,
        analytic_lead_ms: analytic_lead,
        paper_lead_ms: PAPER_LEADS_MS
            .iter()
            .find(|(f, _)| (*f - freq_hz).abs() < 1e-9)
            .map(|(_, l)| *l),
        excerpt,
    })
}

/// Which platform parameter a sweep varies.
#[derive(Clone, Copy, Debug)]
enum SweepKind {
    Baseline,
    AccelNoise,
    SampleRate,
}

fn variant(base: &PlatformFile, kind: SweepKind, value: f64) -> Result<Platform, ReproduceError> {
    let mut f = base.clone();
    match kind {
        SweepKind::Baseline => {
            // Scale the layout about the origin so every baseline becomes `value`.
            let current = f
                .accelerometer
                .iter()
                .flat_map(|a| a.position_m.iter().map(|v| v.abs()))
                .fold(0.0f64, f64::max);
            if current == 0.0 {
                return Err(ReproduceError::Setup(
                    "the accelerometers all sit at the origin".into(),
                ));
            }
            for a in &mut f.accelerometer {
                a.position_m = a.position_m.map(|v| v * value / current);
            }
        }
        SweepKind::AccelNoise => {
            for a in &mut f.accelerometer {
                a.noise_rms_ug = Some(value);
                a.noise_density_ug_rt_hz = None;
            }
        }
        SweepKind::SampleRate => f.sample_rate_hz = value,
    }
    Ok(Platform::from_file(&f)?)
}

fn sweep_point(
    platform: &Platform,
    config: &ReproduceConfig,
    value: f64,
) -> Result<SweepPoint, ReproduceError> {
    let fs = platform.sample_rate_hz;
    let noise = rate_filter::spec_noise(platform)?
        .into_iter()
        .find(|n| n.axis == config.axis)
        .ok_or(RateFilterError::NoGyro(config.axis))?;
    let opts = SimOptions {
        duration_s: config.sweep_s,
        seed: config.seed.wrapping_add(value.to_bits()),
        accel_truth: false,
    };
    let out = sim::simulate(
        platform,
        &Motion::stationary(),
        &opts,
        &crate::progress::NoProgress,
    )?;
    let s = axis_signals(platform, &out, config.axis)?;
    let l = lineup(platform, &noise);
    let (kf, kalman) = run(&l.kalman, fs, &s)?;
    let (_, bw) = run(&l.butterworth, fs, &s)?;
    let skip = (fs as usize).min(s.gyro.len() / 4);
    let k = kf.steady_gain().map(|g| g[0]).unwrap_or(1.0);
    let sigma = closed_form_sigma(noise.r_rad2_s2, noise.q_rad2_s4, k, 1.0 / fs);
    Ok(SweepPoint {
        value,
        kalman_level_deg_s_rt_hz: level(&kalman[skip..], fs)?,
        kalman_closed_form_deg_s_rt_hz: sigma / (fs / 2.0).sqrt() * DEG_PER_RAD,
        raw_level_deg_s_rt_hz: level(&s.gyro[skip..], fs)?,
        butterworth_level_deg_s_rt_hz: level(&bw[skip..], fs)?,
        steady_gain: k,
        crossover_hz: crossover_hz(k, fs),
    })
}

fn sweeps(
    base: &PlatformFile,
    config: &ReproduceConfig,
    progress: &dyn Progress,
) -> Result<Vec<Sweep>, ReproduceError> {
    let plan: [(SweepKind, &str, &str, &[f64]); 3] = [
        (
            SweepKind::Baseline,
            "accelerometer baseline L",
            "m",
            &config.sweep_baseline_m,
        ),
        (
            SweepKind::AccelNoise,
            "accelerometer noise",
            "µg RMS",
            &config.sweep_accel_noise_ug,
        ),
        (
            SweepKind::SampleRate,
            "sample rate",
            "Hz",
            &config.sweep_sample_rate_hz,
        ),
    ];
    let mut out = Vec::new();
    for (kind, name, unit, values) in plan {
        let points: Result<Vec<SweepPoint>, ReproduceError> = values
            .par_iter()
            .map(|&v| {
                let p = variant(base, kind, v)?;
                let r = sweep_point(&p, config, v);
                progress.advance(1);
                r
            })
            .collect();
        out.push(Sweep {
            parameter: name.into(),
            unit: unit.into(),
            points: points?,
        });
    }
    Ok(out)
}

/// Runs the paper's experiments on `platform` (its file form `file` is used for the sweeps'
/// variants). Progress counts the experiments: 1 + open-loop tests + sweep points.
pub fn reproduce(
    file: &PlatformFile,
    config: &ReproduceConfig,
    progress: &dyn Progress,
) -> Result<Reproduction, ReproduceError> {
    let platform = Platform::from_file(file)?;
    let noise = rate_filter::spec_noise(&platform)?
        .into_iter()
        .find(|n| n.axis == config.axis)
        .ok_or(RateFilterError::NoGyro(config.axis))?;
    let total = 1
        + config.open_loop_freqs_hz.len()
        + config.sweep_baseline_m.len()
        + config.sweep_accel_noise_ug.len()
        + config.sweep_sample_rate_hz.len();
    progress.start(total as u64, "reproducing Lin et al. (2011)");
    let quiet = crate::progress::NoProgress;
    let zero = zero_position(&platform, config, &noise, &quiet)?;
    progress.advance(1);
    let open: Result<Vec<OpenLoop>, ReproduceError> = config
        .open_loop_freqs_hz
        .par_iter()
        .map(|&f| {
            let r = open_loop(&platform, config, &noise, f, &quiet);
            progress.advance(1);
            r
        })
        .collect();
    let open = open?;
    let sw = sweeps(file, config, progress)?;
    progress.finish();
    let l = lineup(&platform, &noise);
    let gain = |spec: &RateFilterSpec| -> Result<f64, ReproduceError> {
        Ok(spec
            .build(platform.sample_rate_hz)?
            .steady_gain()
            .map(|g| g[0])
            .unwrap_or(f64::NAN))
    };
    let kalman_gain_physical = gain(&l.kalman)?;
    let kalman_gain_paper_literal = gain(&l.literal)?;
    let analytic = analytic_curves(&platform, &l, config.axis)?;
    let notes = explain(
        &zero,
        &open,
        kalman_gain_physical,
        kalman_gain_paper_literal,
        platform.sample_rate_hz,
    );
    Ok(Reproduction {
        config: config.clone(),
        platform: platform.name.clone(),
        sample_rate_hz: platform.sample_rate_hz,
        assumptions: describe_assumptions(&platform),
        noise,
        kalman_gain_physical,
        kalman_gain_paper_literal,
        zero_position: zero,
        open_loop: open,
        sweeps: sw,
        analytic,
        faults: crate::faults::injection_table(config.seed),
        notes,
    })
}

fn analytic_curves(
    platform: &Platform,
    l: &Lineup,
    axis: Axis,
) -> Result<AnalyticCurves, ReproduceError> {
    let fs = platform.sample_rate_hz;
    let top = (0.45 * fs).min(200.0);
    let n = 60;
    let freq_hz: Vec<f64> = (0..n)
        .map(|i| 0.5 * (top / 0.5f64).powf(i as f64 / (n - 1) as f64))
        .collect();
    let mut curves = Vec::new();
    for (name, spec) in [
        ("raw gyro", RateFilterSpec::Raw),
        ("Butterworth 50 Hz", l.butterworth),
        ("Kalman", l.kalman),
    ] {
        let f = spec.build(fs)?;
        let h: Vec<Complex64> = freq_hz
            .iter()
            .map(|&fr| analytic_total(&f, platform, axis, fr))
            .collect();
        // Unwrap the phase along the grid (it starts near 0 at 0.5 Hz).
        let mut phase = Vec::with_capacity(h.len());
        let mut prev = 0.0f64;
        for z in &h {
            let mut p = z.arg();
            while p - prev > std::f64::consts::PI {
                p -= std::f64::consts::TAU;
            }
            while p - prev < -std::f64::consts::PI {
                p += std::f64::consts::TAU;
            }
            phase.push(p);
            prev = p;
        }
        curves.push(AnalyticCurve {
            filter: name.into(),
            delay_ms: phase
                .iter()
                .zip(&freq_hz)
                .map(|(p, &fr)| -p / (std::f64::consts::TAU * fr) * 1e3)
                .collect(),
            gain: h.iter().map(|h| h.norm()).collect(),
        });
    }
    Ok(AnalyticCurves { freq_hz, curves })
}

/// Where the numbers differ from the paper's, and why (computed from the results).
fn explain(
    zero: &ZeroPosition,
    open: &[OpenLoop],
    k_phys: f64,
    k_lit: f64,
    fs: f64,
) -> Vec<String> {
    let mut notes = Vec::new();
    let crossover = |k: f64| crossover_hz(k, fs);
    notes.push(format!(
        "The paper's R = 35 and Q = 0.3 are in raw units it does not state; read per step with Γ = 1 they give a \
         steady gain K = {k_lit:.4} (crossover {:.1} Hz). From the sensor specifications in physical units \
         (process noise T²·Q) the optimal gain is K = {k_phys:.4} (crossover {:.1} Hz).",
        crossover(k_lit),
        crossover(k_phys)
    ));
    if let (Some(raw), Some(bw)) = (zero.rows.first(), zero.rows.get(1)) {
        notes.push(format!(
            "The Butterworth level {:.5} °/s/√Hz is the raw level times √(noise bandwidth / (fs/2)); the paper rounds \
             its value to 0.002 (ours is {:.0} % of raw).",
            bw.level_deg_s_rt_hz,
            100.0 * bw.level_deg_s_rt_hz / raw.level_deg_s_rt_hz
        ));
    }
    if let Some(k) = zero.rows.iter().find(|r| r.filter == "Kalman") {
        notes.push(format!(
            "The Kalman level {:.5} °/s/√Hz is {:.0} % of the raw gyro's (paper: 25 %). It sits above the white-noise \
             closed form because the accelerometer noise is not white: its {} bandwidth concentrates the noise at low \
             frequency, where the acceleration path integrates it.",
            k.level_deg_s_rt_hz,
            100.0 * k.ratio_to_raw,
            "100 Hz"
        ));
    }
    for o in open {
        let Some(p) = o.paper_lead_ms else { continue };
        let bw = o
            .delays
            .iter()
            .find(|d| d.filter.starts_with("Butterworth"))
            .map(|d| d.delay_ms)
            .unwrap_or(f64::NAN);
        let mut note = format!(
            "At {} Hz the Kalman output leads the Butterworth output by {:.2} ± {:.2} ms (analytic {:.2} ms; paper {p} ms). \
             The Butterworth output trails the true rate by {bw:.2} ms: the filter's phase delay plus the gyro's own \
             bandwidth lag, most of which the Kalman filter's acceleration path bypasses.",
            o.freq_hz, o.kalman_lead_ms, o.kalman_lead_std_error_ms, o.analytic_lead_ms,
        );
        if p > bw {
            note.push_str(&format!(
                " The paper's {p} ms exceeds that whole delay, so it cannot come from these filters alone: the paper read \
                 its leads from the peaks of noisy curves, and its gyro may lag more than the assumed 50 Hz bandwidth."
            ));
        } else if p < o.kalman_lead_ms {
            note.push_str(&format!(
                " The paper's smaller {p} ms fits a gyro with a wider bandwidth than the assumed 50 Hz, or a lead read \
                 from the peaks of noisy curves."
            ));
        }
        notes.push(note);
    }
    notes
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closed_form_is_the_raw_variance_at_unit_gain() {
        assert!((closed_form_sigma(4.0, 9.0, 1.0, 0.01) - 2.0).abs() < 1e-12);
    }
}
