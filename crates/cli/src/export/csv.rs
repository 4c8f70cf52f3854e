//! The CSV files of every command, from the result models only, through
//! [`crate::io::csv_out`] (units in the header, shortest round-trip numbers).

use std::io::{self, Write};

use gyroaid_analysis::filter_response::Responses;
use gyroaid_analysis::log_filter::{FilteredLog, output_name};

use super::results::{DelayResult, NoiseResult};

use crate::io::OutputError;
use crate::io::atomic::OutputDir;
use crate::io::csv_out::{CsvColumn, check_columns, format_f64, write_csv};
use crate::io::{Quantity, Table, Unit};

/// `gyroaid filter`'s log: `t[s]`, every column read (rates in deg/s, angular accelerations in
/// deg/s², accelerations in m/s²), the angular acceleration solved from the array
/// (`alpha_array_<axis>[deg/s^2]`) and the filtered rates (`rate_<filter>_<axis>[deg/s]`).
pub fn filtered_log(w: &mut dyn Write, table: &Table, log: &FilteredLog) -> io::Result<()> {
    let times = table.times_s();
    let alpha_names: Vec<String> = log
        .alpha_from_array_rad_s2
        .iter()
        .map(|(a, _)| format!("alpha_array_{a}"))
        .collect();
    let out_names: Vec<String> = log
        .axes
        .iter()
        .map(|a| output_name(log.kind, a.axis))
        .collect();
    let mut csv: Vec<CsvColumn<'_>> = vec![CsvColumn::new("t", Unit::Second, &times)];
    for c in &table.columns {
        let unit = match c.quantity {
            Quantity::AngularRate => Unit::DegPerSecond,
            Quantity::AngularAcceleration => Unit::DegPerSecond2,
            Quantity::Acceleration => Unit::MeterPerSecond2,
            _ => c.unit,
        };
        csv.push(CsvColumn::new(&c.name, unit, &c.values));
    }
    for (name, (_, v)) in alpha_names.iter().zip(&log.alpha_from_array_rad_s2) {
        csv.push(CsvColumn::new(name, Unit::DegPerSecond2, v));
    }
    for (name, v) in out_names.iter().zip(&log.outputs_rad_s) {
        csv.push(CsvColumn::new(name, Unit::DegPerSecond, v));
    }
    check_columns(&csv).map_err(io::Error::other)?;
    write_csv(w, &csv)
}

/// `"gyro_x[deg/s]"` → `"gyro_x"` for CSV column names (letters, digits, `_`).
fn ident(name: &str) -> String {
    let s: String = name
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    s.trim_matches('_').to_string()
}

/// `gyroaid noise`'s `psd.csv`: `frequency[Hz]`, then `psd_<col>[deg^2/s^2/Hz]` and
/// `asd_<col>[deg/s/rtHz]` per column.
pub fn noise_psd(out: &mut OutputDir, r: &NoiseResult) -> Result<(), OutputError> {
    let first = &r.columns[0].spectrum;
    let mut headers = vec!["frequency[Hz]".to_string()];
    let mut cols: Vec<&[f64]> = vec![&first.frequency_hz];
    for c in &r.columns {
        headers.push(format!("psd_{}[deg^2/s^2/Hz]", ident(&c.column)));
        cols.push(&c.spectrum.psd_deg2_s2_hz);
        headers.push(format!("asd_{}[deg/s/rtHz]", ident(&c.column)));
        cols.push(&c.spectrum.asd_deg_s_rt_hz);
    }
    out.write_columns("psd.csv", &headers, &cols)?;
    Ok(())
}

/// `gyroaid noise`'s `adev.csv`: `tau[s],m,n`, then per column the deviation, its interval
/// and its EDF.
pub fn noise_deviation(out: &mut OutputDir, r: &NoiseResult) -> Result<(), OutputError> {
    let name = r.settings.kind.name();
    let pts = &r.columns[0].deviation;
    let tau: Vec<f64> = pts.iter().map(|p| p.tau_s).collect();
    let m: Vec<f64> = pts.iter().map(|p| p.m as f64).collect();
    let n: Vec<f64> = pts.iter().map(|p| p.n as f64).collect();
    let mut owned: Vec<Vec<f64>> = Vec::new();
    let mut headers = vec!["tau[s]".to_string(), "m".into(), "n".into()];
    for c in &r.columns {
        let id = ident(&c.column);
        let nan = f64::NAN;
        owned.push(c.deviation.iter().map(|p| p.deviation_deg_s).collect());
        owned.push(
            c.deviation
                .iter()
                .map(|p| p.ci_low_deg_s.unwrap_or(nan))
                .collect(),
        );
        owned.push(
            c.deviation
                .iter()
                .map(|p| p.ci_high_deg_s.unwrap_or(nan))
                .collect(),
        );
        owned.push(c.deviation.iter().map(|p| p.edf.unwrap_or(nan)).collect());
        headers.push(format!("{id}_{name}[deg/s]"));
        headers.push(format!("{id}_ci_low[deg/s]"));
        headers.push(format!("{id}_ci_high[deg/s]"));
        headers.push(format!("{id}_edf"));
    }
    let mut cols: Vec<&[f64]> = vec![&tau, &m, &n];
    cols.extend(owned.iter().map(|v| v.as_slice()));
    out.write_columns("adev.csv", &headers, &cols)?;
    Ok(())
}

/// `gyroaid delay`'s `delay.csv`: one row per signal and frequency.
pub fn delay(out: &mut OutputDir, r: &DelayResult) -> Result<(), OutputError> {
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
                    line.push_str(format_f64(&mut buf, v));
                }
                writeln!(w, "{line}")?;
            }
        }
        Ok(())
    })?;
    Ok(())
}

/// `gyroaid response`'s `response.csv` (long form) and `bode.csv` (one gain and one phase
/// column per filter and path).
pub fn response(out: &mut OutputDir, r: &Responses) -> Result<(), OutputError> {
    out.write("response.csv", |w| {
        writeln!(
            w,
            "filter,path,frequency[Hz],gain,gain[dB],phase[deg],phase_delay[ms],group_delay[ms],accel_gain[s]"
        )?;
        let mut buf = ryu::Buffer::new();
        for f in &r.filters {
            for p in &f.paths {
                for pt in &p.points {
                    let mut line = format!("\"{}\",{}", f.spec.replace('"', "\"\""), p.path);
                    for v in [
                        pt.freq_hz,
                        pt.gain,
                        pt.gain_db,
                        pt.phase_deg,
                        pt.phase_delay_ms,
                        pt.group_delay_ms,
                        pt.accel_gain_s.unwrap_or(f64::NAN),
                    ] {
                        line.push(',');
                        line.push_str(format_f64(&mut buf, v));
                    }
                    writeln!(w, "{line}")?;
                }
            }
        }
        Ok(())
    })?;
    // Also a wide table of the frequencies and each path's gain and phase for plotting tools.
    let freqs: Vec<f64> = r.filters[0].paths[0]
        .points
        .iter()
        .map(|p| p.freq_hz)
        .collect();
    let mut headers = vec!["frequency[Hz]".to_string()];
    let mut owned = Vec::new();
    for (i, f) in r.filters.iter().enumerate() {
        for p in &f.paths {
            headers.push(format!("f{}_{}_gain[dB]", i + 1, p.path));
            owned.push(p.points.iter().map(|x| x.gain_db).collect::<Vec<f64>>());
            headers.push(format!("f{}_{}_phase[deg]", i + 1, p.path));
            owned.push(p.points.iter().map(|x| x.phase_deg).collect::<Vec<f64>>());
        }
    }
    let mut cols: Vec<&[f64]> = vec![&freqs];
    cols.extend(owned.iter().map(|v| v.as_slice()));
    out.write_columns("bode.csv", &headers, &cols)?;
    Ok(())
}
