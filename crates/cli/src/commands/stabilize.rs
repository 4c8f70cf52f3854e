//! `gyroaid stabilize`: what the filter buys in line-of-sight accuracy (paper Fig. 10).
//!
//! Runs the stabilization-loop comparison of `gyroaid_analysis::stabilize` — raw gyro,
//! Butterworth 50 Hz, Kalman with CF-1-class accelerometers, Kalman with a better accelerometer,
//! bias-aware Kalman — on the platform's sensors, and writes `results.json`, `jitter.csv`,
//! `margins.csv` and `report.html` into `--out` as one transaction.

use std::io::Write;
use std::path::PathBuf;

use anyhow::Context as _;
use gyroaid_analysis::stabilize::{FilterCase, StabilizeConfig, StabilizeReport, compare};

use super::Context;
use crate::io::atomic::OutputDir;
use crate::io::exit::UsageError;
use crate::report::{Axis, Cell, Figure, Report, Table, format_sig};

/// Flags of `gyroaid stabilize`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Output folder.
    #[arg(long, default_value = "gyroaid-out/stabilize")]
    pub out: PathBuf,
    /// A platform file for the sensors and the loop rate (default: the built-in platform).
    #[arg(long)]
    pub platform: Option<PathBuf>,
    /// Simulated record length per run, s (the first 2 s are left out).
    #[arg(long, default_value_t = 62.0)]
    pub duration: f64,
    /// Corner of the high-pass that separates jitter from drift, Hz.
    #[arg(long, default_value_t = 1.0)]
    pub jitter_highpass_hz: f64,
    /// Target phase margin of the highest-crossover search, deg.
    #[arg(long, default_value_t = 45.0)]
    pub phase_margin: f64,
    /// Seed of the simulations.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

/// Runs the comparison and writes its outputs.
pub fn run(args: &Args, ctx: &Context) -> anyhow::Result<()> {
    let platform = super::simulate::load_platform(args.platform.as_deref())?;
    if !(args.duration.is_finite() && args.duration > 4.0) {
        return Err(UsageError(format!(
            "--duration must be more than 4 s, got {}",
            args.duration
        ))
        .into());
    }
    let mut cfg = StabilizeConfig::paper_default();
    cfg.axes = platform.axes.clone();
    cfg.platform = platform;
    cfg.duration_s = args.duration;
    cfg.jitter_highpass_hz = args.jitter_highpass_hz;
    cfg.target_phase_margin_deg = args.phase_margin;
    cfg.seed = args.seed;
    cfg.validate().map_err(|e| UsageError(e.to_string()))?;
    let progress = ctx.progress();
    let result = compare(&cfg, &FilterCase::fig10(), progress.as_ref())
        .context("running the stabilization loop")?;
    drop(progress);

    let mut out = OutputDir::begin(&args.out)?;
    out.write_json("results.json", &result)?;
    write_tables(&mut out, &result)?;
    let mut report = Report::new("Stabilization accuracy with each gyro filter");
    report.subtitle("One axis of an inertially stabilized gimbal, rate loop closed on the filtered gyro (paper Fig. 10)");
    report.command_line(ctx.command_line.iter().cloned());
    add_section(&mut report, &result);
    out.write_bytes("report.html", report.render().as_bytes())?;
    out.commit()?;
    if ctx.json {
        crate::io::json::print_json(&result)?;
    } else {
        print_table(&result)?;
    }
    ctx.say(&format!(
        "wrote results.json, jitter.csv, margins.csv and report.html into {}",
        args.out.display()
    ));
    Ok(())
}

fn print_table(r: &StabilizeReport) -> anyhow::Result<()> {
    let mut s = format!(
        "Stabilization loop at {} Hz, jitter above {} Hz (µrad RMS, simulated), first axis\n\n",
        r.sample_rate_hz, r.jitter_highpass_hz
    );
    s.push_str(&format!(
        "  {:<46} {:>9} {:>7} {:>7} {:>8} {:>8} | {:>10} {:>7} {:>8}\n",
        "filter", "fc [Hz]", "PM [°]", "noise", "disturb", "total", "max fc", "noise", "disturb"
    ));
    for f in &r.filters {
        let Some(a) = f.axes.first() else { continue };
        let sim = a
            .same_gain
            .jitter_simulated
            .as_ref()
            .unwrap_or(&a.same_gain.jitter_predicted);
        let (mfc, mn, md) = match &a.max_crossover {
            Some(m) => {
                let j = m.jitter_simulated.as_ref().unwrap_or(&m.jitter_predicted);
                (
                    m.analytic.crossover_hz,
                    j.noise_jitter_rms_urad,
                    j.disturbance_jitter_rms_urad,
                )
            }
            None => (f64::NAN, f64::NAN, f64::NAN),
        };
        s.push_str(&format!(
            "  {:<46} {:>9.2} {:>7.1} {:>7.1} {:>8.1} {:>8.1} | {:>10.2} {:>7.1} {:>8.1}\n",
            f.label,
            a.same_gain.analytic.crossover_hz,
            a.same_gain.analytic.phase_margin_deg,
            sim.noise_jitter_rms_urad,
            sim.disturbance_jitter_rms_urad,
            sim.total_jitter_rms_urad,
            mfc,
            mn,
            md
        ));
    }
    std::io::stdout().write_all(s.as_bytes())?;
    Ok(())
}

fn write_tables(out: &mut OutputDir, r: &StabilizeReport) -> anyhow::Result<()> {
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

/// The Fig. 10 section of a report, built from the result model only.
pub fn add_section(report: &mut Report, r: &StabilizeReport) {
    let s = report.section("Stabilization accuracy (paper Fig. 10)");
    s.paragraph(format!(
        "One gimbal axis (J = {} kg·m², suspension {:.2} Hz) with a PI rate loop at {} Hz and one sample of \
         computation delay, closed on the filtered gyro. Base motion: {:.2} °/s RMS. Line-of-sight jitter is the RMS \
         angle above {} Hz, split into the part driven by sensor noise (still base) and the part driven by base motion \
         (noise-free sensors); both are predicted from the loop's transfer functions and confirmed by simulation.",
        format_sig(r.gimbal.inertia_kg_m2, 3),
        r.suspension_frequency_hz,
        r.sample_rate_hz,
        r.base_rate_rms_deg_s,
        r.jitter_highpass_hz
    ));
    let mut same = Table::new("At the same loop gain");
    same.column("Filter", "")
        .column("Crossover", "Hz")
        .column("Phase margin", "°")
        .column("Gain margin", "dB")
        .column("Noise jitter", "µrad")
        .column("Disturbance jitter", "µrad")
        .column("Total jitter", "µrad");
    let mut best = Table::new("At the highest crossover with the target phase margin");
    best.column("Filter", "")
        .column("Crossover", "Hz")
        .column("Measured crossover", "Hz")
        .column("Phase margin", "°")
        .column("Measured PM", "°")
        .column("Noise jitter", "µrad")
        .column("Disturbance jitter", "µrad")
        .column("Total jitter", "µrad");
    let mut labels = Vec::new();
    let (mut noise_same, mut dist_same, mut noise_best, mut dist_best, mut fc_best) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for f in &r.filters {
        let Some(a) = f.axes.first() else { continue };
        let p = &a.same_gain;
        let j = p.jitter_simulated.as_ref().unwrap_or(&p.jitter_predicted);
        same.row([
            Cell::text(&f.label),
            Cell::fixed(p.analytic.crossover_hz, 2),
            Cell::fixed(p.analytic.phase_margin_deg, 1),
            p.analytic
                .gain_margin_db
                .map(|g| Cell::fixed(g, 1))
                .unwrap_or_else(Cell::empty),
            Cell::fixed(j.noise_jitter_rms_urad, 1),
            Cell::fixed(j.disturbance_jitter_rms_urad, 1),
            Cell::fixed(j.total_jitter_rms_urad, 1),
        ]);
        labels.push(f.label.clone());
        noise_same.push(j.noise_jitter_rms_urad);
        dist_same.push(j.disturbance_jitter_rms_urad);
        match &a.max_crossover {
            Some(m) => {
                let j = m.jitter_simulated.as_ref().unwrap_or(&m.jitter_predicted);
                let meas = m.measured.as_ref();
                best.row([
                    Cell::text(&f.label),
                    Cell::fixed(m.analytic.crossover_hz, 2),
                    meas.map(|x| Cell::fixed(x.crossover_hz, 2))
                        .unwrap_or_else(Cell::empty),
                    Cell::fixed(m.analytic.phase_margin_deg, 1),
                    meas.map(|x| Cell::fixed(x.phase_margin_deg, 1))
                        .unwrap_or_else(Cell::empty),
                    Cell::fixed(j.noise_jitter_rms_urad, 1),
                    Cell::fixed(j.disturbance_jitter_rms_urad, 1),
                    Cell::fixed(j.total_jitter_rms_urad, 1),
                ]);
                noise_best.push(j.noise_jitter_rms_urad);
                dist_best.push(j.disturbance_jitter_rms_urad);
                fc_best.push(m.analytic.crossover_hz);
            }
            None => {
                noise_best.push(f64::NAN);
                dist_best.push(f64::NAN);
                fc_best.push(f64::NAN);
            }
        }
    }
    same.footnote(
        "Jitter from the simulated loop (first axis); margins from the analytic responses.",
    );
    best.footnote(format!(
        "Loop gain raised until the phase margin reaches {}°. Measured: injected sines in the simulated loop.",
        r.target_phase_margin_deg
    ));
    s.table(same);
    s.table(best);
    let mut fig = Figure::bars(
        "Line-of-sight jitter, at the same loop gain and at the highest crossover",
        &labels,
        Axis::linear("Jitter", "µrad"),
    );
    fig.plot()
        .bar_group("noise-driven, same gain", &noise_same)
        .bar_group("disturbance-driven, same gain", &dist_same)
        .bar_group("noise-driven, highest crossover", &noise_best)
        .bar_group("disturbance-driven, highest crossover", &dist_best)
        .bar_values(3);
    fig.caption("Simulated jitter of the first axis, µrad RMS.");
    s.figure(fig);
    let mut fc = Figure::bars(
        "Highest crossover at the target phase margin",
        &labels,
        Axis::linear("Crossover", "Hz"),
    );
    fc.plot().bar_group("crossover", &fc_best).bar_values(3);
    s.figure(fc);
    // Say in numbers whether the paper's ordering holds in this jitter band, and why.
    let noise_of = |prefix: &str| {
        r.filters
            .iter()
            .find(|f| f.label.starts_with(prefix))
            .and_then(|f| {
                f.axes.first().map(|a| {
                    let j = a
                        .same_gain
                        .jitter_simulated
                        .as_ref()
                        .unwrap_or(&a.same_gain.jitter_predicted);
                    (j.noise_jitter_rms_urad, a.kalman_gain)
                })
            })
    };
    if let (Some((raw, _)), Some((kalman, Some(k)))) = (noise_of("raw"), noise_of("Kalman, CF-1")) {
        let crossover_hz = gyroaid_core::filter::crossover_hz(k, r.sample_rate_hz);
        if kalman > raw {
            s.warning(format!(
                "In this jitter band (above {} Hz) the Kalman filter with CF-1-class accelerometers raises the \
                 noise-driven jitter ({kalman:.1} µrad against {raw:.1} µrad for the raw gyro). Below its crossover \
                 ({crossover_hz:.1} Hz, K = {k:.4}) the filter passes the gyro's noise plus the integrated accelerometer \
                 noise, and the line-of-sight angle weights low frequencies by 1/f². The paper's ordering (Fig. 10) \
                 holds for jitter counted from well above the crossover, and for the better accelerometer in any band.",
                r.jitter_highpass_hz
            ));
        } else {
            s.paragraph(format!(
                "The Kalman filter with CF-1-class accelerometers lowers the noise-driven jitter from {raw:.1} to \
                 {kalman:.1} µrad (crossover {crossover_hz:.1} Hz, K = {k:.4}), the paper's Fig. 10 ordering."
            ));
        }
    }
    for n in &r.notes {
        s.note(n);
    }
}
