//! The CSV files of every command, from the result models only, through
//! [`crate::io::csv_out`] (units in the header, shortest round-trip numbers).

use std::io::{self, Write};

use gyroaid_analysis::array_eval::ArrayEvaluation;
use gyroaid_analysis::filter_response::Responses;
use gyroaid_analysis::log_filter::FilteredLog;
use gyroaid_analysis::reproduce::Reproduction;
use gyroaid_analysis::sim::{ColumnData, SimOutput};
use gyroaid_analysis::stabilize::StabilizeReport;
use gyroaid_core::Axis;
use gyroaid_core::units::DEG_PER_RAD;

use super::results::{DelayResult, NoiseResult};

use crate::io::OutputError;
use crate::io::atomic::OutputDir;
use crate::io::columnar_out::write_in_blocks;
use crate::io::csv_out::{CsvColumn, check_columns, format_f64, write_csv};
use crate::io::sink::TableSink;
use crate::io::{Column, Quantity, Table, Unit};

/// `gyroaid filter`'s log: `t[s]`, every column read (rates in deg/s, angular accelerations in
/// deg/s², accelerations in m/s²), the angular acceleration solved from the array
/// (`alpha_array_<axis>[deg/s^2]`) and the filtered rates (`rate_<filter>_<axis>[deg/s]`).
pub fn filtered_log(w: &mut dyn Write, table: &Table, log: &FilteredLog) -> io::Result<()> {
    with_filtered_columns(table, log, |csv| {
        check_columns(csv).map_err(io::Error::other)?;
        write_csv(w, csv)
    })
}

/// [`filtered_log`]'s columns written to a table sink (a columnar `--out`), in blocks.
pub fn filtered_log_table(
    sink: &mut dyn TableSink,
    table: &Table,
    log: &FilteredLog,
) -> Result<(), OutputError> {
    with_filtered_columns(table, log, |columns| write_in_blocks(sink, columns))
}

/// Calls `use_columns` with the columns of [`filtered_log`].
fn with_filtered_columns<R>(
    table: &Table,
    log: &FilteredLog,
    use_columns: impl FnOnce(&[CsvColumn<'_>]) -> R,
) -> R {
    let times = table.times_s();
    let rows = FilteredRows {
        times_s: &times,
        read: table
            .columns
            .iter()
            .map(|c| (c, c.values.as_slice()))
            .collect(),
        alpha_from_array_rad_s2: &log.alpha_from_array_rad_s2,
        outputs_rad_s: &log.outputs_rad_s,
    };
    let axes: Vec<Axis> = log.axes.iter().map(|a| a.axis).collect();
    with_filtered_rows(&rows, &log.stem, &axes, use_columns)
}

/// Rows of [`filtered_log`]: the whole log, or one block of a streamed run.
pub struct FilteredRows<'a> {
    /// The time of every row, s.
    pub times_s: &'a [f64],
    /// The columns read (names, units and quantities) and their values in these rows, SI.
    pub read: Vec<(&'a Column, &'a [f64])>,
    /// The angular acceleration solved from the array, rad/s², per axis (or none).
    pub alpha_from_array_rad_s2: &'a [(Axis, Vec<f64>)],
    /// The filtered rate of every axis, rad/s.
    pub outputs_rad_s: &'a [Vec<f64>],
}

/// The rows of a streamed `filter` run written to `sink`: the columns of [`filtered_log`],
/// the output columns named by `stem` and `axes` ([`FilteredLog::stem`], the axes filtered).
pub fn filtered_block(
    sink: &mut dyn TableSink,
    rows: &FilteredRows<'_>,
    stem: &str,
    axes: &[Axis],
) -> Result<(), OutputError> {
    with_filtered_rows(rows, stem, axes, |columns| sink.write_block(columns))
}

/// Calls `use_columns` with the columns of [`filtered_log`] for `rows`.
fn with_filtered_rows<R>(
    rows: &FilteredRows<'_>,
    stem: &str,
    axes: &[Axis],
    use_columns: impl FnOnce(&[CsvColumn<'_>]) -> R,
) -> R {
    let alpha_names: Vec<String> = rows
        .alpha_from_array_rad_s2
        .iter()
        .map(|(a, _)| format!("alpha_array_{a}"))
        .collect();
    let out_names: Vec<String> = axes.iter().map(|a| format!("rate_{stem}_{a}")).collect();
    let mut csv: Vec<CsvColumn<'_>> = vec![CsvColumn::new("t", Unit::Second, rows.times_s)];
    for (c, values) in &rows.read {
        let unit = match c.quantity {
            Quantity::AngularRate => Unit::DegPerSecond,
            Quantity::AngularAcceleration => Unit::DegPerSecond2,
            Quantity::Acceleration => Unit::MeterPerSecond2,
            _ => c.unit,
        };
        csv.push(CsvColumn::new(&c.name, unit, values));
    }
    for (name, (_, v)) in alpha_names.iter().zip(rows.alpha_from_array_rad_s2) {
        csv.push(CsvColumn::new(name, Unit::DegPerSecond2, v));
    }
    for (name, v) in out_names.iter().zip(rows.outputs_rad_s) {
        csv.push(CsvColumn::new(name, Unit::DegPerSecond, v));
    }
    use_columns(&csv)
}

/// `"gyro_x[deg/s]"` → `"gyro_x"` for CSV column names (letters, digits, `_`).
fn ident(name: &str) -> String {
    let s: String = name
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    s.trim_matches('_').to_string()
}

/// `gyroaid noise`'s `psd.csv` (rate data): `frequency[Hz]`, then `psd_<col>[deg^2/s^2/Hz]`
/// and `asd_<col>[deg/s/rtHz]` per column.
pub fn noise_psd(out: &mut OutputDir, r: &NoiseResult) -> Result<(), OutputError> {
    let Some(first) = r.columns[0].rate.as_ref().map(|g| &g.spectrum) else {
        return Ok(());
    };
    let mut headers = vec!["frequency[Hz]".to_string()];
    let mut cols: Vec<&[f64]> = vec![&first.frequency_hz];
    for c in &r.columns {
        let Some(g) = &c.rate else { continue };
        headers.push(format!("psd_{}[deg^2/s^2/Hz]", ident(&c.column)));
        cols.push(&g.spectrum.psd_deg2_s2_hz);
        headers.push(format!("asd_{}[deg/s/rtHz]", ident(&c.column)));
        cols.push(&g.spectrum.asd_deg_s_rt_hz);
    }
    out.write_columns("psd.csv", &headers, &cols)?;
    Ok(())
}

/// `gyroaid noise`'s deviation files: the first estimator in `adev.csv`, each further one in
/// `<kind>.csv`. Each: `tau[s],m,n`, then per column the deviation, its interval and its EDF
/// (`<col>_<kind>[unit]`, `<col>_ci_low[unit]`, `<col>_ci_high[unit]`, `<col>_edf`; unit `1`
/// is a fractional frequency). The columns share one record, so one τ set.
pub fn noise_deviations(out: &mut OutputDir, r: &NoiseResult) -> Result<(), OutputError> {
    for (k, kind) in r.settings.kinds.iter().enumerate() {
        let file = if k == 0 {
            "adev.csv".to_string()
        } else {
            format!("{kind}.csv")
        };
        let pts = &r.columns[0].deviations[k].points;
        let tau: Vec<f64> = pts.iter().map(|p| p.tau_s).collect();
        let m: Vec<f64> = pts.iter().map(|p| p.m as f64).collect();
        let n: Vec<f64> = pts.iter().map(|p| p.n as f64).collect();
        let mut owned: Vec<Vec<f64>> = Vec::new();
        let mut headers = vec!["tau[s]".to_string(), "m".into(), "n".into()];
        for c in &r.columns {
            let run = &c.deviations[k];
            let (id, unit, nan) = (ident(&c.column), run.unit, f64::NAN);
            owned.push(run.points.iter().map(|p| p.deviation).collect());
            owned.push(run.points.iter().map(|p| p.ci_low.unwrap_or(nan)).collect());
            owned.push(
                run.points
                    .iter()
                    .map(|p| p.ci_high.unwrap_or(nan))
                    .collect(),
            );
            owned.push(run.points.iter().map(|p| p.edf.unwrap_or(nan)).collect());
            headers.push(format!("{id}_{kind}[{unit}]"));
            headers.push(format!("{id}_ci_low[{unit}]"));
            headers.push(format!("{id}_ci_high[{unit}]"));
            headers.push(format!("{id}_edf"));
        }
        let mut cols: Vec<&[f64]> = vec![&tau, &m, &n];
        cols.extend(owned.iter().map(|v| v.as_slice()));
        out.write_columns(&file, &headers, &cols)?;
    }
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

/// `gyroaid stabilize`'s `jitter.csv` and `margins.csv`: per filter, axis and operating point.
pub fn stabilize(out: &mut OutputDir, r: &StabilizeReport) -> Result<(), OutputError> {
    out.write("jitter.csv", |w| {
        writeln!(
            w,
            "filter,axis,operating_point,crossover[Hz],noise_predicted[urad],disturbance_predicted[urad],total_predicted[urad],noise_simulated[urad],disturbance_simulated[urad],total_simulated[urad]"
        )?;
        for f in &r.filters {
            for a in &f.axes {
                for (name, p) in [("same-gain", Some(&a.same_gain)), ("max-crossover", a.max_crossover.as_ref())] {
                    let Some(p) = p else { continue };
                    let s = p.jitter_simulated.as_ref();
                    let v = |x: Option<f64>| x.map(|v| v.to_string()).unwrap_or_else(|| "NaN".into());
                    writeln!(
                        w,
                        "\"{}\",{},{name},{},{},{},{},{},{},{}",
                        f.label,
                        a.axis,
                        p.analytic.crossover_hz,
                        p.jitter_predicted.noise_jitter_rms_urad,
                        p.jitter_predicted.disturbance_jitter_rms_urad,
                        p.jitter_predicted.total_jitter_rms_urad,
                        v(s.map(|j| j.noise_jitter_rms_urad)),
                        v(s.map(|j| j.disturbance_jitter_rms_urad)),
                        v(s.map(|j| j.total_jitter_rms_urad)),
                    )?;
                }
            }
        }
        Ok(())
    })?;
    out.write("margins.csv", |w| {
        writeln!(
            w,
            "filter,axis,operating_point,gain_scale,crossover[Hz],phase_margin[deg],gain_margin[dB],measured_crossover[Hz],measured_phase_margin[deg]"
        )?;
        for f in &r.filters {
            for a in &f.axes {
                for (name, p) in [("same-gain", Some(&a.same_gain)), ("max-crossover", a.max_crossover.as_ref())] {
                    let Some(p) = p else { continue };
                    let m = p.measured.as_ref();
                    let opt = |x: Option<f64>| x.map(|v| v.to_string()).unwrap_or_else(|| "NaN".into());
                    writeln!(
                        w,
                        "\"{}\",{},{name},{},{},{},{},{},{}",
                        f.label,
                        a.axis,
                        p.gain_scale,
                        p.analytic.crossover_hz,
                        p.analytic.phase_margin_deg,
                        opt(p.analytic.gain_margin_db),
                        opt(m.map(|m| m.crossover_hz)),
                        opt(m.map(|m| m.phase_margin_deg)),
                    )?;
                }
            }
        }
        Ok(())
    })?;
    Ok(())
}

/// `gyroaid reproduce`'s CSV behind every figure.
pub fn reproduce(out: &mut OutputDir, r: &Reproduction) -> Result<(), OutputError> {
    let z = &r.zero_position;
    let mut headers = vec!["t[s]".to_string()];
    let mut cols: Vec<&[f64]> = vec![&z.excerpt.time_s];
    for (name, v) in &z.excerpt.series {
        headers.push(format!("{}[deg/s]", slug(name)));
        cols.push(v);
    }
    out.write_columns("zero_position_timeseries.csv", &headers, &cols)?;

    if let Some(first) = z.spectra.first() {
        let mut headers = vec!["frequency[Hz]".to_string()];
        let mut cols: Vec<&[f64]> = vec![&first.frequency_hz];
        for s in &z.spectra {
            headers.push(format!("{}_asd[deg/s/rtHz]", slug(&s.label)));
            cols.push(&s.asd_deg_s_rt_hz);
        }
        out.write_columns("zero_position_asd.csv", &headers, &cols)?;
    }

    let levels: Vec<f64> = z.rows.iter().map(|r| r.level_deg_s_rt_hz).collect();
    let paper: Vec<f64> = z
        .rows
        .iter()
        .map(|r| r.paper_deg_s_rt_hz.unwrap_or(f64::NAN))
        .collect();
    let ratio: Vec<f64> = z.rows.iter().map(|r| r.ratio_to_raw).collect();
    out.write("noise_levels.csv", |w| {
        writeln!(
            w,
            "filter,reading,level[deg/s/rtHz],paper[deg/s/rtHz],ratio_to_raw"
        )?;
        for (i, row) in z.rows.iter().enumerate() {
            writeln!(
                w,
                "{},{},{},{},{}",
                csv_text(&row.filter),
                csv_text(&row.reading),
                levels[i],
                paper[i],
                ratio[i]
            )?;
        }
        Ok(())
    })?;

    for o in &r.open_loop {
        let mut headers = vec!["t[s]".to_string()];
        let mut cols: Vec<&[f64]> = vec![&o.excerpt.time_s];
        for (name, v) in &o.excerpt.series {
            headers.push(format!("{}[deg/s]", slug(name)));
            cols.push(v);
        }
        out.write_columns(&format!("open_loop_{}hz.csv", o.freq_hz), &headers, &cols)?;
    }
    out.write("open_loop_delays.csv", |w| {
        writeln!(
            w,
            "frequency[Hz],filter,delay[ms],delay_std_error[ms],analytic_delay[ms],gain"
        )?;
        for o in &r.open_loop {
            for d in &o.delays {
                writeln!(
                    w,
                    "{},{},{},{},{},{}",
                    o.freq_hz,
                    csv_text(&d.filter),
                    d.delay_ms,
                    d.delay_std_error_ms,
                    d.analytic_delay_ms,
                    d.gain
                )?;
            }
        }
        Ok(())
    })?;

    let a = &r.analytic;
    let mut headers = vec!["frequency[Hz]".to_string()];
    let mut cols: Vec<&[f64]> = vec![&a.freq_hz];
    for c in &a.curves {
        headers.push(format!("{}_delay[ms]", slug(&c.filter)));
        cols.push(&c.delay_ms);
        headers.push(format!("{}_gain", slug(&c.filter)));
        cols.push(&c.gain);
    }
    out.write_columns("analytic_delay.csv", &headers, &cols)?;

    for s in &r.sweeps {
        let value: Vec<f64> = s.points.iter().map(|p| p.value).collect();
        let k: Vec<f64> = s
            .points
            .iter()
            .map(|p| p.kalman_level_deg_s_rt_hz)
            .collect();
        let kc: Vec<f64> = s
            .points
            .iter()
            .map(|p| p.kalman_closed_form_deg_s_rt_hz)
            .collect();
        let raw: Vec<f64> = s.points.iter().map(|p| p.raw_level_deg_s_rt_hz).collect();
        let bw: Vec<f64> = s
            .points
            .iter()
            .map(|p| p.butterworth_level_deg_s_rt_hz)
            .collect();
        let gain: Vec<f64> = s.points.iter().map(|p| p.steady_gain).collect();
        let fc: Vec<f64> = s.points.iter().map(|p| p.crossover_hz).collect();
        let unit = s.unit.replace('µ', "u").replace(' ', "_");
        let headers = [
            format!("{}[{unit}]", slug(&s.parameter)),
            "kalman_level[deg/s/rtHz]".into(),
            "kalman_closed_form[deg/s/rtHz]".into(),
            "raw_level[deg/s/rtHz]".into(),
            "butterworth_level[deg/s/rtHz]".into(),
            "steady_gain".into(),
            "crossover[Hz]".into(),
        ];
        out.write_columns(
            &format!("sweep_{}.csv", slug(&s.parameter)),
            &headers,
            &[&value, &k, &kc, &raw, &bw, &gain, &fc],
        )?;
    }
    Ok(())
}

/// `"Butterworth 50 Hz"` → `"butterworth_50_hz"`.
fn slug(s: &str) -> String {
    let mut out = String::new();
    for c in s.chars() {
        if c.is_ascii_alphanumeric() {
            out.push(c.to_ascii_lowercase());
        } else if !out.ends_with('_') && !out.is_empty() {
            out.push('_');
        }
    }
    out.trim_end_matches('_').to_string()
}

fn csv_text(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// `gyroaid array-eval`'s `metrics.csv`: per unit, axis and filter.
pub fn array_metrics(out: &mut OutputDir, e: &ArrayEvaluation) -> Result<(), OutputError> {
    out.write("metrics.csv", |w| {
        writeln!(
            w,
            "unit,axis,gyro,filter,steady_gain,still_held_out_error_rms[deg/s],still_error_rms[deg/s],still_error_mean[deg/s],\
             still_output_noise_level[deg/s/rtHz],moving_error_rms[deg/s],moving_error_level[deg/s/rtHz],chosen,fallback"
        )?;
        for u in &e.units {
            for a in &u.axes {
                for f in &a.filters {
                    writeln!(
                        w,
                        "{},{},{},{},{},{},{},{},{},{},{},{},{}",
                        u.unit,
                        a.axis.name(),
                        a.gyro,
                        f.filter,
                        f.steady_gain.unwrap_or(1.0),
                        deg(f.still_held_out.error_rms_rad_s),
                        deg(f.still.error_rms_rad_s),
                        deg(f.still.error_mean_rad_s),
                        deg(f.still.output_noise_level_rad_s_rt_hz),
                        deg(f.moving.error_rms_rad_s),
                        deg(f.moving.error_level_rad_s_rt_hz),
                        a.chosen,
                        a.fallback
                    )?;
                }
            }
        }
        Ok(())
    })?;
    Ok(())
}

/// `gyroaid array-eval`'s `timeseries.csv` (one unit): the angular acceleration and every
/// filter's output against the reference.
pub fn array_timeseries(out: &mut OutputDir, e: &ArrayEvaluation) -> Result<(), OutputError> {
    let n = e.samples;
    let t: Vec<f64> = (0..n).map(|k| k as f64 / e.sample_rate_hz).collect();
    let excluded: Vec<f64> = e
        .excluded_rows
        .iter()
        .map(|&x| f64::from(u8::from(x)))
        .collect();
    let mut headers = vec!["t[s]".to_string(), "excluded".to_string()];
    let mut cols: Vec<Vec<f64>> = Vec::new();
    for (i, a) in ["x", "y", "z"].iter().enumerate() {
        headers.push(format!("alpha_{a}[rad/s^2]"));
        cols.push(e.alpha_rad_s2[i].clone());
    }
    for u in &e.units {
        for a in &u.axes {
            for (name, v) in &a.series {
                headers.push(format!(
                    "{}_{}[deg/s]",
                    name.replace([' ', '-'], "_"),
                    a.axis.name()
                ));
                cols.push(v.iter().map(|&x| deg(x)).collect());
            }
        }
    }
    let mut refs: Vec<&[f64]> = vec![&t, &excluded];
    refs.extend(cols.iter().map(Vec::as_slice));
    out.write_columns("timeseries.csv", &headers, &refs)?;
    Ok(())
}

/// rad → deg.
fn deg(v: f64) -> f64 {
    v * DEG_PER_RAD
}

/// `gyroaid simulate`'s log: every column of the simulation, in the unit its header names.
/// [`simulated_log`]'s columns written to a table sink (a columnar `--out`), in blocks; the
/// values are handed over in SI and written in each column's unit.
pub fn simulated_log_table(
    sink: &mut dyn TableSink,
    output: &SimOutput,
) -> Result<(), OutputError> {
    let columns = output.columns();
    let times: Vec<f64> = (0..output.len()).map(|k| output.time_s(k)).collect();
    let mut table = Vec::with_capacity(columns.len());
    for c in &columns {
        let unit = Unit::parse(c.unit).ok_or_else(|| OutputError::BadName {
            name: format!("{} (a simulated column in an unknown unit)", c.header()),
        })?;
        let values = match c.data {
            ColumnData::Time { .. } => &times[..],
            ColumnData::Samples(d) => d,
        };
        table.push(CsvColumn::new(&c.name, unit, values));
    }
    write_in_blocks(sink, &table)
}

/// `gyroaid simulate`'s log, as CSV.
pub fn simulated_log(w: &mut dyn Write, output: &SimOutput) -> io::Result<()> {
    simulated_log_header(w, output)?;
    simulated_log_rows(w, output)
}

/// The header line of [`simulated_log`].
pub fn simulated_log_header(w: &mut dyn Write, output: &SimOutput) -> io::Result<()> {
    let headers: Vec<String> = output.columns().iter().map(|c| c.header()).collect();
    w.write_all(headers.join(",").as_bytes())?;
    w.write_all(b"\n")
}

/// The rows of [`simulated_log`] (those of one block of a run in blocks).
pub fn simulated_log_rows(w: &mut dyn Write, output: &SimOutput) -> io::Result<()> {
    let columns = output.columns();
    let mut buf = ryu::Buffer::new();
    let mut line = String::with_capacity(24 * columns.len());
    for k in 0..output.len() {
        line.clear();
        for (i, c) in columns.iter().enumerate() {
            if i > 0 {
                line.push(',');
            }
            line.push_str(format_f64(&mut buf, c.value(k)));
        }
        line.push('\n');
        w.write_all(line.as_bytes())?;
    }
    Ok(())
}
