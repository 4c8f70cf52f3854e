//! `gyroaid reproduce`: the paper's experiments on the default platform, end to end.
//!
//! Writes into `--out` (default `gyroaid-out/reproduce`), as one transaction (a failed run
//! leaves nothing behind): `results.json` (the whole result model), `stabilize.json` (the
//! stabilization loop of paper Fig. 10, as `gyroaid stabilize` computes it), the CSV behind
//! every figure, and `report.html`. Prints the comparison table beside the paper's numbers.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::Context as _;
use gyroaid_analysis::platform::Platform;
use gyroaid_analysis::reproduce::{self, ReproduceConfig, Reproduction};
use gyroaid_analysis::stabilize::{self, FilterCase, StabilizeConfig};

use super::{Context, write_columns_csv};
use crate::io::atomic::OutputDir;
use crate::report::{Axis, Cell, Dash, Density, Figure, Marker, Report, Series, Table, format_sig};

/// Flags of `gyroaid reproduce`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Output folder.
    #[arg(long, default_value = "gyroaid-out/reproduce")]
    pub out: PathBuf,
    /// A platform file instead of the built-in default platform (see `gyroaid platform`).
    #[arg(long)]
    pub platform: Option<PathBuf>,
    /// Seed of the simulations.
    #[arg(long, default_value_t = 2011)]
    pub seed: u64,
    /// Length of the zero-position record, s.
    #[arg(long, default_value_t = 60.0)]
    pub duration: f64,
}

/// Runs the reproduction and writes its outputs.
pub fn run(args: &Args, ctx: &Context) -> anyhow::Result<()> {
    let file = super::read_platform_file(args.platform.as_deref())?;
    // Validate early so a bad platform file fails before any work.
    Platform::from_file(&file)?;
    if !(args.duration.is_finite() && args.duration >= 5.0) {
        return Err(crate::io::exit::UsageError(format!(
            "--duration must be at least 5 s, got {}",
            args.duration
        ))
        .into());
    }
    let config = ReproduceConfig {
        seed: args.seed,
        zero_position_s: args.duration,
        ..ReproduceConfig::default()
    };
    let progress = ctx.progress();
    let result =
        reproduce::reproduce(&file, &config, progress.as_ref()).context("reproducing the paper")?;
    // The stabilization loop (paper Fig. 10) on the same platform.
    let mut stab_cfg = StabilizeConfig::paper_default();
    stab_cfg.platform = Platform::from_file(&file)?;
    stab_cfg.axes = stab_cfg.platform.axes.clone();
    stab_cfg.seed = args.seed;
    let stab = stabilize::compare(&stab_cfg, &FilterCase::fig10(), progress.as_ref())
        .context("running the stabilization loop")?;
    drop(progress);

    let mut out = OutputDir::begin(&args.out)?;
    out.write_json("results.json", &result)?;
    write_figure_data(&mut out, &result)?;
    out.write_json("stabilize.json", &stab)?;
    let mut report = build_report(&result, &ctx.command_line);
    super::stabilize::add_section(&mut report, &stab);
    out.write_bytes("report.html", report.render().as_bytes())?;
    let written = out.commit()?;

    if ctx.json {
        crate::io::json::print_json(&result)?;
    } else {
        print_table(&result, &args.out)?;
    }
    ctx.say(&format!(
        "wrote {} files into {}",
        written.len(),
        args.out.display()
    ));
    Ok(())
}

fn print_table(r: &Reproduction, out: &Path) -> anyhow::Result<()> {
    let mut s = String::new();
    s.push_str(&format!(
        "Reproduction of Lin et al. (2011) on platform `{}` ({} Hz)\n\n",
        r.platform, r.sample_rate_hz
    ));
    s.push_str("Zero-position test: noise level RMS/sqrt(fs/2), deg/s/sqrt(Hz)\n");
    s.push_str(&format!(
        "  {:<24} {:>10} {:>8} {:>9}  {}\n",
        "filter", "gyroaid", "paper", "vs raw", "reading of R, Q"
    ));
    for row in &r.zero_position.rows {
        s.push_str(&format!(
            "  {:<24} {:>10.5} {:>8} {:>8.0}%  {}\n",
            row.filter,
            row.level_deg_s_rt_hz,
            row.paper_deg_s_rt_hz
                .map(|p| format!("{p}"))
                .unwrap_or_default(),
            100.0 * row.ratio_to_raw,
            row.reading
        ));
    }
    s.push_str(
        "\nOpen-loop sine tests: lead of the Kalman output over the Butterworth output, ms\n",
    );
    s.push_str(&format!(
        "  {:>6}  {:>16} {:>9} {:>6}\n",
        "f [Hz]", "gyroaid", "analytic", "paper"
    ));
    for o in &r.open_loop {
        s.push_str(&format!(
            "  {:>6}  {:>8.2} ± {:<5.2} {:>9.2} {:>6}\n",
            o.freq_hz,
            o.kalman_lead_ms,
            o.kalman_lead_std_error_ms,
            o.analytic_lead_ms,
            o.paper_lead_ms.map(|p| format!("{p}")).unwrap_or_default()
        ));
    }
    s.push_str(&format!(
        "\nSteady-state gain K: {:.4} (physical), {:.4} (paper-literal)\n",
        r.kalman_gain_physical, r.kalman_gain_paper_literal
    ));
    s.push_str(&format!("Report: {}\n", out.join("report.html").display()));
    std::io::stdout().write_all(s.as_bytes())?;
    Ok(())
}

fn write_figure_data(out: &mut OutputDir, r: &Reproduction) -> anyhow::Result<()> {
    let z = &r.zero_position;
    let mut headers = vec!["t[s]".to_string()];
    let mut cols: Vec<&[f64]> = vec![&z.excerpt.time_s];
    for (name, v) in &z.excerpt.series {
        headers.push(format!("{}[deg/s]", slug(name)));
        cols.push(v);
    }
    write_columns_csv(out, "zero_position_timeseries.csv", &headers, &cols)?;

    if let Some(first) = z.spectra.first() {
        let mut headers = vec!["frequency[Hz]".to_string()];
        let mut cols: Vec<&[f64]> = vec![&first.frequency_hz];
        for s in &z.spectra {
            headers.push(format!("{}_asd[deg/s/rtHz]", slug(&s.label)));
            cols.push(&s.asd_deg_s_rt_hz);
        }
        write_columns_csv(out, "zero_position_asd.csv", &headers, &cols)?;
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
        write_columns_csv(
            out,
            &format!("open_loop_{}hz.csv", o.freq_hz),
            &headers,
            &cols,
        )?;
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
    write_columns_csv(out, "analytic_delay.csv", &headers, &cols)?;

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
        write_columns_csv(
            out,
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

/// The report: built from the result model only.
pub fn build_report(r: &Reproduction, command_line: &[String]) -> Report {
    let mut report = Report::new("Reproduction of Lin et al. (2011)");
    report.subtitle(format!(
        "Accelerometer-aided Kalman filtering of a rate gyro, on the simulated platform `{}` at {} Hz",
        r.platform, r.sample_rate_hz
    ));
    for a in &r.assumptions {
        report.condition_with_source(&a.part, &a.value, &a.source);
    }
    report.condition(
        "R, Q (physical)",
        format!(
            "R = {} (rad/s)², Q = {} (rad/s²)², from the specifications",
            format_sig(r.noise.r_rad2_s2, 3),
            format_sig(r.noise.q_rad2_s4, 3)
        ),
    );
    report.condition("Seed", r.config.seed.to_string());
    report.command_line(command_line.iter().cloned());

    // Summary table beside the paper.
    let z = &r.zero_position;
    let mut t = Table::new("Noise levels of the zero-position test, beside the paper");
    t.column("Signal", "")
        .column("Noise level", "°/s/√Hz")
        .column("Paper", "°/s/√Hz")
        .column("vs raw", "%")
        .column("Density 1–10 Hz", "°/s/√Hz")
        .column("Steady gain K", "")
        .column("Reading of R and Q", "");
    for row in &z.rows {
        let within = row
            .paper_deg_s_rt_hz
            .map(|p| (row.level_deg_s_rt_hz / p - 1.0).abs() <= 0.2)
            .unwrap_or(true);
        t.row([
            Cell::text(&row.filter),
            Cell::num(row.level_deg_s_rt_hz, 3).pass(within),
            row.paper_deg_s_rt_hz
                .map(|p| Cell::num(p, 3))
                .unwrap_or_else(Cell::empty),
            Cell::fixed(100.0 * row.ratio_to_raw, 0),
            Cell::num(row.density_1_10_hz_deg_s_rt_hz, 3),
            row.steady_gain
                .map(|k| Cell::num(k, 3))
                .unwrap_or_else(Cell::empty),
            Cell::text(&row.reading).dim(),
        ]);
    }
    t.footnote(
        "Noise level as the paper measures it: the flat one-sided density with the record's variance, RMS/√(fs/2). \
         Green: within 20 % of the paper's value.",
    );

    let mut lead =
        Table::new("Lead of the Kalman output over the Butterworth output (open-loop sine tests)");
    lead.column("Frequency", "Hz")
        .column("Measured lead", "ms")
        .column("± std. error", "ms")
        .column("Analytic", "ms")
        .column("Paper", "ms")
        .column("Raw gyro delay", "ms")
        .column("Butterworth delay", "ms")
        .column("Kalman delay", "ms");
    for o in &r.open_loop {
        let d = |name: &str| {
            o.delays
                .iter()
                .find(|d| d.filter.starts_with(name))
                .map(|d| Cell::fixed(d.delay_ms, 2))
                .unwrap_or_else(Cell::empty)
        };
        lead.row([
            Cell::num(o.freq_hz, 3),
            Cell::fixed(o.kalman_lead_ms, 2).pass(o.kalman_lead_ms > 0.0),
            Cell::fixed(o.kalman_lead_std_error_ms, 2),
            Cell::fixed(o.analytic_lead_ms, 2),
            o.paper_lead_ms
                .map(|p| Cell::fixed(p, 1))
                .unwrap_or_else(Cell::empty),
            d("raw"),
            d("Butterworth"),
            d("Kalman"),
        ]);
    }
    lead.footnote(
        "Delays behind the true rate, measured by least-squares sine fits over whole cycles; the standard error is the \
         spread over 8 whole-cycle segments. Analytic: the filters' responses times the sensors' bandwidth models.",
    );

    {
        let s = report.section("Summary");
        s.paragraph(
            "gyroaid simulates the paper's platform (its raw data are not public), runs the 50 Hz Butterworth filter and \
             the accelerometer-aided Kalman filter on the same signals, and measures the noise levels and the phase lead \
             from the signals. The tables put each number beside the paper's.",
        );
        s.table(t);
        s.table(lead);
    }

    // Zero-position figures.
    {
        let s = report.section("Zero-position test (paper Figs. 1–3 and 7)");
        let mut fig = Figure::time_series("Gyro output at rest", Axis::linear("Rate", "°/s"));
        for (name, v) in &z.excerpt.series {
            fig.plot().line(name, &z.excerpt.time_s, v);
        }
        fig.caption(
            "One second of the static record: raw gyro, Butterworth 50 Hz and Kalman outputs.",
        );
        s.figure(fig);
        let mut psd = Figure::psd(
            "Amplitude spectral density at rest",
            "°/s",
            Density::Amplitude,
        );
        for sp in &z.spectra {
            psd.plot()
                .line(&sp.label, &sp.frequency_hz, &sp.asd_deg_s_rt_hz);
        }
        psd.plot()
            .hline(reproduce::PAPER_LEVELS_DEG_S_RT_HZ[0], "paper raw 0.005");
        psd.caption(
            "Welch, periodic Hann, 50 % overlap. The raw gyro is flat at its white density; the Butterworth output falls \
             above 50 Hz; the Kalman output follows the gyro below the crossover and the integrated accelerometer noise \
             above it.",
        );
        s.figure(psd);
    }

    // Open-loop figures.
    {
        let s = report.section("Open-loop sine tests (paper Figs. 8–9)");
        for o in &r.open_loop {
            let mut fig = Figure::time_series(
                format!("{} Hz, {} °/s sine", o.freq_hz, o.amplitude_deg_s),
                Axis::linear("Rate", "°/s"),
            );
            for (name, v) in &o.excerpt.series {
                if name == "raw gyro" {
                    fig.plot()
                        .add(Series::line(name, &o.excerpt.time_s, v).opacity(0.35));
                } else {
                    fig.plot().line(name, &o.excerpt.time_s, v);
                }
            }
            fig.caption(format!(
                "Two periods. The Kalman output leads the Butterworth output by {:.2} ± {:.2} ms.",
                o.kalman_lead_ms, o.kalman_lead_std_error_ms
            ));
            s.figure(fig);
        }
        let a = &r.analytic;
        let mut fig = Figure::xy(
            "Delay behind the true rate",
            Axis::frequency_hz_log(),
            Axis::linear("Delay", "ms"),
        );
        for c in &a.curves {
            fig.plot()
                .line(format!("{} (analytic)", c.filter), &a.freq_hz, &c.delay_ms);
        }
        for (i, name) in ["raw gyro", "Butterworth 50 Hz", "Kalman"]
            .iter()
            .enumerate()
        {
            let f: Vec<f64> = r.open_loop.iter().map(|o| o.freq_hz).collect();
            let d: Vec<f64> = r.open_loop.iter().map(|o| o.delays[i].delay_ms).collect();
            let e: Vec<f64> = r
                .open_loop
                .iter()
                .map(|o| o.delays[i].delay_std_error_ms)
                .collect();
            fig.plot().add(
                Series::points(format!("{name} (measured)"), &f, &d)
                    .errors_sym(&e)
                    .marker(Marker::Circle),
            );
        }
        fig.caption("Lines: analytic responses (sensor dynamics × filter). Points: measured from the simulated signals.");
        s.figure(fig);
    }

    // Sweeps.
    {
        let s = report.section("How the Kalman noise level moves");
        s.paragraph(
            "Each point is a simulated static record of the default platform with one parameter changed; R and Q follow \
             from the specifications, so the gain is re-tuned at every point.",
        );
        for sw in &r.sweeps {
            let x: Vec<f64> = sw.points.iter().map(|p| p.value).collect();
            let get = |f: fn(&reproduce::SweepPoint) -> f64| {
                sw.points.iter().map(f).collect::<Vec<f64>>()
            };
            let mut fig = Figure::xy(
                format!("Noise level against {}", sw.parameter),
                Axis::log(capitalize(&sw.parameter), &sw.unit),
                Axis::log("Noise level", "°/s/√Hz"),
            );
            fig.plot()
                .add(Series::line_points(
                    "Kalman (measured)",
                    &x,
                    &get(|p| p.kalman_level_deg_s_rt_hz),
                ))
                .add(
                    Series::line(
                        "Kalman (white-noise closed form)",
                        &x,
                        &get(|p| p.kalman_closed_form_deg_s_rt_hz),
                    )
                    .dash(Dash::Dashed),
                )
                .add(Series::line_points(
                    "Butterworth 50 Hz",
                    &x,
                    &get(|p| p.butterworth_level_deg_s_rt_hz),
                ))
                .add(Series::line_points(
                    "raw gyro",
                    &x,
                    &get(|p| p.raw_level_deg_s_rt_hz),
                ));
            fig.caption(format!(
                "Swept: {} [{}]. The closed form assumes white acceleration noise; the simulated accelerometers are \
                 band-limited, which puts more of their noise at low frequency.",
                sw.parameter, sw.unit
            ));
            s.figure(fig);
        }
    }

    {
        let s = report.section("Sensor faults: detection, fallback and recovery");
        s.paragraph(
            "The guarded filter (gyroaid_core::guard) watches the Kalman innovations and the consistency of the \
             acceleration with the gyro's own increments; on a fault it outputs the gyro (no step larger than the gyro's \
             noise), keeps the Kalman filter converging in the shadow, and takes the accelerometers back once they have \
             been healthy for 0.5 s. Each fault lasts from 20 s to 30 s of a 45 s record on a 2 Hz sine.",
        );
        let mut t =
            Table::new("Fault injection (generated by crates/analysis/tests/analysis/faults.rs)");
        t.column("Fault", "")
            .column("Detection", "s")
            .column("Largest error", "σ gyro")
            .column("Recovery", "s")
            .column("Faults counted", "")
            .column("Gyro events", "");
        let opt = |v: Option<f64>| {
            v.map(|v| Cell::fixed(v, 3))
                .unwrap_or_else(|| Cell::text("—"))
        };
        for f in &r.faults {
            t.row([
                Cell::text(&f.description),
                opt(f.detection_s),
                Cell::fixed(f.max_error_sigma, 2).pass(f.max_error_sigma < 6.0),
                opt(f.recovery_s),
                Cell::num(f64::from(f.faults), 3),
                Cell::num(f64::from(f.gyro_events), 6),
            ]);
        }
        if let Some(f) = r.faults.first() {
            t.footnote(format!(
                "σ gyro = {} °/s, the per-sample noise of the gyro: while the accelerometers are out the output is the \
                 gyro, whose largest sample over a 10 s fault is about 4σ.",
                format_sig(f.sigma_gyro_deg_s, 3)
            ));
        }
        s.table(t);
    }

    {
        let s = report.section("Where the numbers differ from the paper's, and why");
        for n in &r.notes {
            s.paragraph(n);
        }
    }
    report
}

fn capitalize(s: &str) -> String {
    let mut c = s.chars();
    match c.next() {
        Some(f) => f.to_uppercase().collect::<String>() + c.as_str(),
        None => String::new(),
    }
}
