//! `gyroaid delay`: the delay and gain of one or more columns of a log behind a reference
//! column, measured from the data — "one number for the total filter delay".
//!
//! At each frequency both signals are fitted with a sine of that frequency (least squares,
//! with offset and drift); the delay is the phase difference over `2πf` and the gain the
//! amplitude ratio, with standard errors from the spread over whole-cycle segments
//! ([`gyroaid_analysis::delay::delay_at`]). The cross-correlation delay (lag of the
//! correlation peak, sub-sample) is reported beside. `--auto` takes the frequency of the
//! reference's spectral peak, refined by maximizing the fitted sine's amplitude.

use std::io::Write;
use std::path::PathBuf;

use gyroaid_analysis::delay;
use gyroaid_analysis::progress::NoProgress;
use gyroaid_analysis::psd::{self, WelchConfig};
use serde::Serialize;

use super::Context;
use crate::io::TimeReport;
use crate::io::atomic::OutputDir;
use crate::io::exit::UsageError;
use crate::io::log::ColumnLogArgs;

/// Flags of `gyroaid delay`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The log (CSV, `.gz`, or `-` for standard input).
    pub log: String,
    /// The reference column (the input of the system measured, e.g. the true rate or the raw
    /// gyro); an angular rate, deg/s when the header names no unit.
    #[arg(long, value_name = "COLUMN")]
    pub reference: String,
    /// The signal column(s) whose delay behind the reference is measured (e.g. a filter's
    /// output), comma-separated.
    #[arg(long, required = true, value_delimiter = ',', value_name = "COLUMN")]
    pub signal: Vec<String>,
    /// Frequencies to measure at, Hz, comma-separated.
    #[arg(
        long,
        value_delimiter = ',',
        value_name = "F1,F2,...",
        conflicts_with = "auto"
    )]
    pub freqs: Vec<f64>,
    /// Measure at the reference's dominant frequency, found from its spectrum (the default
    /// when no --freqs is given).
    #[arg(long)]
    pub auto: bool,
    /// Whole-cycle segments for the standard errors.
    #[arg(long, default_value_t = 8, value_name = "N")]
    pub segments: usize,
    /// Largest lag searched by the cross-correlation, ms (default: just under half a period of
    /// the lowest frequency, at most 500 ms).
    #[arg(long, value_name = "MS")]
    pub max_lag_ms: Option<f64>,
    /// Output folder for delay.csv and results.json.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// How the log is read.
    #[command(flatten)]
    pub input: ColumnLogArgs,
}

/// The whole result: what `results.json` and `--json` hold.
#[derive(Debug, Clone, Serialize)]
pub struct DelayResult {
    /// The log as named.
    pub source: String,
    /// Samples per column.
    pub samples: usize,
    /// Sample rate used, Hz.
    pub sample_rate_hz: f64,
    /// What the time check found.
    pub time_report: TimeReport,
    /// The reference column.
    pub reference: String,
    /// The dominant frequency found with `--auto`.
    pub auto_frequency: Option<AutoFrequency>,
    /// One entry per signal column.
    pub signals: Vec<SignalDelay>,
}

/// How `--auto` found its frequency.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct AutoFrequency {
    /// The frequency used, Hz (refined by the sine fit).
    pub freq_hz: f64,
    /// The peak of the reference's Welch spectrum, Hz (parabolic interpolation).
    pub spectral_peak_hz: f64,
    /// Bin width of that spectrum, Hz.
    pub resolution_hz: f64,
    /// Amplitude of the reference's sine at `freq_hz`, in the column's SI unit (rad/s).
    pub reference_amplitude_si: f64,
}

/// The delays of one signal.
#[derive(Debug, Clone, Serialize)]
pub struct SignalDelay {
    /// The signal column.
    pub signal: String,
    /// One entry per frequency.
    pub at: Vec<DelayPoint>,
    /// Lag of the cross-correlation peak, ms (positive: the signal lags).
    pub cross_correlation_delay_ms: f64,
    /// The lag range searched, ± ms.
    pub max_lag_ms: f64,
}

/// Delay and gain at one frequency.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct DelayPoint {
    /// Frequency, Hz.
    pub freq_hz: f64,
    /// Delay of the signal behind the reference, ms (negative: it leads).
    pub delay_ms: f64,
    /// Standard error of the delay over the segments, ms.
    pub delay_std_error_ms: f64,
    /// Phase of the signal relative to the reference, deg (negative: lag).
    pub phase_deg: f64,
    /// Amplitude ratio signal / reference.
    pub gain: f64,
    /// Standard error of the gain.
    pub gain_std_error: f64,
    /// 20·log10 gain, dB.
    pub gain_db: f64,
    /// Segments behind the standard errors.
    pub segments: usize,
}

/// Runs `gyroaid delay`.
pub fn run(args: &Args, ctx: &Context) -> anyhow::Result<()> {
    if args.segments < 2 {
        return Err(UsageError(format!(
            "--segments must be at least 2, got {}",
            args.segments
        ))
        .into());
    }
    for &f in &args.freqs {
        if !(f.is_finite() && f > 0.0) {
            return Err(
                UsageError(format!("--freqs: {f} is not a positive frequency in Hz")).into(),
            );
        }
    }
    if let Some(l) = args.max_lag_ms
        && !(l.is_finite() && l > 0.0)
    {
        return Err(UsageError(format!("--max-lag-ms must be positive, got {l}")).into());
    }
    let mut names = vec![args.reference.clone()];
    names.extend(args.signal.iter().cloned());
    let progress = ctx.progress();
    let table = args
        .input
        .read_rates(&args.log, &names, progress.as_ref())?;
    drop(progress);
    let fs = table.sample_rate_hz;
    let reference = &table.columns[0];
    let check_finite = |c: &crate::io::Column| -> Result<(), UsageError> {
        match c.values.iter().position(|v| !v.is_finite()) {
            Some(i) => Err(UsageError(format!(
                "column {:?}: sample {i} (0-based) is not finite; the delay needs gap-free data (use --gaps keep instead of fill)",
                c.name
            ))),
            None => Ok(()),
        }
    };
    for c in &table.columns {
        check_finite(c)?;
    }

    let (freqs, auto_frequency) = if args.freqs.is_empty() {
        let a = dominant_frequency(&reference.values, fs).map_err(|why| {
            UsageError(format!(
                "column {:?}: cannot find a dominant frequency: {why}; give --freqs",
                reference.name
            ))
        })?;
        (vec![a.freq_hz], Some(a))
    } else {
        (args.freqs.clone(), None)
    };
    let nyquist = fs / 2.0;
    if let Some(f) = freqs.iter().find(|f| **f >= nyquist) {
        return Err(UsageError(format!(
            "--freqs: {f} Hz is not below the Nyquist frequency {nyquist} Hz"
        ))
        .into());
    }
    let f_min = freqs.iter().copied().fold(f64::INFINITY, f64::min);
    let max_lag_s = match args.max_lag_ms {
        Some(ms) => ms / 1e3,
        None => (0.49 / f_min).min(0.5),
    };

    let mut signals = Vec::new();
    for c in &table.columns[1..] {
        let mut at = Vec::new();
        for &f in &freqs {
            let d = delay::delay_at(&reference.values, &c.values, fs, f, args.segments).map_err(
                |e| {
                    UsageError(format!(
                        "{:?} behind {:?} at {f} Hz: {e}",
                        c.name, reference.name
                    ))
                },
            )?;
            at.push(DelayPoint {
                freq_hz: f,
                delay_ms: d.delay_s * 1e3,
                delay_std_error_ms: d.delay_std_error_s * 1e3,
                phase_deg: d.phase_deg,
                gain: d.gain,
                gain_std_error: d.gain_std_error,
                gain_db: 20.0 * d.gain.log10(),
                segments: d.segments,
            });
        }
        let xc = delay::cross_correlation_delay(&reference.values, &c.values, fs, max_lag_s)
            .map_err(|e| {
                UsageError(format!(
                    "cross-correlation of {:?} with {:?}: {e}",
                    c.name, reference.name
                ))
            })?;
        signals.push(SignalDelay {
            signal: c.name.clone(),
            at,
            cross_correlation_delay_ms: xc * 1e3,
            max_lag_ms: max_lag_s * 1e3,
        });
    }
    let result = DelayResult {
        source: table.source.clone(),
        samples: table.len(),
        sample_rate_hz: fs,
        time_report: table.time_report.clone(),
        reference: reference.name.clone(),
        auto_frequency,
        signals,
    };

    if let Some(dir) = &args.out {
        let mut out = OutputDir::begin(dir)?;
        write_csv(&mut out, &result)?;
        out.write_json("results.json", &result)?;
        out.commit()?;
    }
    if ctx.json {
        crate::io::json::print_json(&result)?;
    } else {
        print_table(&result)?;
    }
    Ok(())
}

/// The reference's dominant frequency: the peak of a Welch spectrum (Hann, the longest
/// power-of-two segment giving 4 segments, at most 2¹⁸ samples), interpolated by a parabola
/// through the log power of the three bins around it, then refined by a golden-section search
/// over ± one bin for the largest fitted sine amplitude.
fn dominant_frequency(x: &[f64], fs: f64) -> Result<AutoFrequency, String> {
    let n = x.len();
    if n < 64 {
        return Err(format!("{n} samples are too few"));
    }
    let mut nperseg = 64usize;
    while nperseg * 2 * 4 <= n && nperseg * 2 <= 1 << 18 {
        nperseg *= 2;
    }
    let cfg = WelchConfig {
        nperseg: Some(nperseg),
        ..WelchConfig::default()
    };
    let s = psd::welch(x, fs, &cfg, &NoProgress).map_err(|e| e.to_string())?;
    let p = &s.power;
    let k = (1..p.len().saturating_sub(1))
        .max_by(|&a, &b| p[a].total_cmp(&p[b]))
        .ok_or("the spectrum has too few bins")?;
    if p[k] <= 0.0 {
        return Err("the signal is constant".into());
    }
    let df = s.resolution_hz();
    let (a, b, c) = (p[k - 1].ln(), p[k].ln(), p[k + 1].ln());
    let denom = a - 2.0 * b + c;
    let offset = if denom.abs() > 0.0 && denom.is_finite() {
        (0.5 * (a - c) / denom).clamp(-0.5, 0.5)
    } else {
        0.0
    };
    let peak = (k as f64 + offset) * df;
    let amplitude = |f: f64| {
        delay::sine_fit(x, fs, f)
            .map(|s| s.amplitude)
            .unwrap_or(0.0)
    };
    // Golden-section search for the largest amplitude within one bin of the peak.
    let (mut lo, mut hi) = (
        (peak - df).max(df * 0.25),
        (peak + df).min(fs / 2.0 * 0.999),
    );
    let g = (5f64.sqrt() - 1.0) / 2.0;
    let mut x1 = hi - g * (hi - lo);
    let mut x2 = lo + g * (hi - lo);
    let (mut f1, mut f2) = (amplitude(x1), amplitude(x2));
    for _ in 0..40 {
        if f1 > f2 {
            hi = x2;
            x2 = x1;
            f2 = f1;
            x1 = hi - g * (hi - lo);
            f1 = amplitude(x1);
        } else {
            lo = x1;
            x1 = x2;
            f1 = f2;
            x2 = lo + g * (hi - lo);
            f2 = amplitude(x2);
        }
        if hi - lo < 1e-9 * peak.max(1e-9) {
            break;
        }
    }
    let freq_hz = 0.5 * (lo + hi);
    Ok(AutoFrequency {
        freq_hz,
        spectral_peak_hz: peak,
        resolution_hz: df,
        reference_amplitude_si: amplitude(freq_hz),
    })
}

fn write_csv(out: &mut OutputDir, r: &DelayResult) -> anyhow::Result<()> {
    out.write("delay.csv", |w| {
        writeln!(
            w,
            "signal,frequency[Hz],delay[ms],delay_std_error[ms],phase[deg],gain,gain_std_error,gain[dB],cross_correlation_delay[ms]"
        )?;
        let mut buf = ryu::Buffer::new();
        for s in &r.signals {
            for p in &s.at {
                let mut line = format!("\"{}\"", s.signal.replace('"', "\"\""));
                for v in [
                    p.freq_hz,
                    p.delay_ms,
                    p.delay_std_error_ms,
                    p.phase_deg,
                    p.gain,
                    p.gain_std_error,
                    p.gain_db,
                    s.cross_correlation_delay_ms,
                ] {
                    line.push(',');
                    line.push_str(crate::io::csv_out::format_f64(&mut buf, v));
                }
                writeln!(w, "{line}")?;
            }
        }
        Ok(())
    })?;
    Ok(())
}

fn print_table(r: &DelayResult) -> anyhow::Result<()> {
    let mut s = format!(
        "Delay behind {} in {}: {} samples at {} Hz\n",
        r.reference,
        r.source,
        r.samples,
        crate::report::format_sig(r.sample_rate_hz, 6)
    );
    if let Some(a) = &r.auto_frequency {
        s.push_str(&format!(
            "Dominant frequency of {}: {:.6} Hz (spectral peak {:.4} Hz, bins of {:.4} Hz)\n",
            r.reference, a.freq_hz, a.spectral_peak_hz, a.resolution_hz
        ));
    }
    let w = r
        .signals
        .iter()
        .map(|x| x.signal.chars().count())
        .chain([6])
        .max()
        .unwrap_or(6);
    s.push_str(&format!(
        "\n  {:<w$}  {:>10}  {:>18}  {:>10}  {:>18}\n",
        "signal", "f [Hz]", "delay [ms]", "phase [°]", "gain"
    ));
    for sig in &r.signals {
        for p in &sig.at {
            s.push_str(&format!(
                "  {:<w$}  {:>10}  {:>9.4} ± {:<6.4}  {:>10.3}  {:>8.5} ± {:<7.5}\n",
                sig.signal,
                crate::report::format_sig(p.freq_hz, 6),
                p.delay_ms,
                p.delay_std_error_ms,
                p.phase_deg,
                p.gain,
                p.gain_std_error
            ));
        }
    }
    s.push('\n');
    for sig in &r.signals {
        s.push_str(&format!(
            "  {:<w$}  cross-correlation delay {:.4} ms (lags searched ± {:.1} ms)\n",
            sig.signal, sig.cross_correlation_delay_ms, sig.max_lag_ms
        ));
    }
    s.push_str(
        "\nPositive delay: the signal comes out later than the reference. ± are standard errors over whole-cycle segments.\n",
    );
    std::io::stdout().write_all(s.as_bytes())?;
    Ok(())
}
