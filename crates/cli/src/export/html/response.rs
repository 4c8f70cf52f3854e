//! The report of `gyroaid response`: the Bode plot, the phase delays and the table.

use gyroaid_analysis::filter_response::{FilterResponse, PathResponse, Responses};

use crate::report::{Axis as PlotAxis, Cell, Figure, Report, Series, Table as ReportTable};

fn path_label(f: &FilterResponse, p: &PathResponse) -> String {
    match p.path {
        "gyro" if f.paths.len() == 1 => f.label.clone(),
        "gyro" => format!("{}: gyro path", f.label),
        "acceleration" => format!("{}: acceleration path (×jω)", f.label),
        _ => format!("{}: total from true rate", f.label),
    }
}

/// `gyroaid response`'s report, from the result model only.
pub fn response(r: &Responses, command_line: &[String]) -> Report {
    let mut report = Report::new("Filter frequency response");
    report.subtitle(format!("Analytic responses at {} Hz", r.sample_rate_hz));
    for f in &r.filters {
        if let Some(src) = &f.noise_source {
            report.condition(format!("R, Q of {}", f.label), src.clone());
        }
    }
    report.command_line(command_line.iter().cloned());
    let mut bode = Figure::bode("Bode plot");
    let mut delay = Figure::xy(
        "Phase delay",
        PlotAxis::frequency_hz_log(),
        PlotAxis::linear("Phase delay", "ms"),
    );
    let mut table = ReportTable::new("Response at each frequency");
    table
        .column("Filter and path", "")
        .column("Frequency", "Hz")
        .column("Gain", "")
        .column("Gain", "dB")
        .column("Phase", "°")
        .column("Phase delay", "ms")
        .column("Group delay", "ms");
    for f in &r.filters {
        for p in &f.paths {
            let label = path_label(f, p);
            let x: Vec<f64> = p.points.iter().map(|q| q.freq_hz).collect();
            let g: Vec<f64> = p.points.iter().map(|q| q.gain_db).collect();
            let ph: Vec<f64> = p.points.iter().map(|q| q.phase_deg).collect();
            let d: Vec<f64> = p.points.iter().map(|q| q.phase_delay_ms).collect();
            if x.len() > 12 {
                bode.bode_line(&label, &x, &g, &ph);
                delay.plot().line(&label, &x, &d);
            } else {
                bode.bode_series(
                    Series::line_points(&label, &x, &g),
                    Series::line_points("", &x, &ph),
                );
                delay.plot().line_points(&label, &x, &d);
            }
            if p.points.len() <= 40 {
                for q in &p.points {
                    table.row([
                        Cell::text(&label),
                        Cell::num(q.freq_hz, 4),
                        Cell::num(q.gain, 5),
                        Cell::fixed(q.gain_db, 3),
                        Cell::fixed(q.phase_deg, 3),
                        Cell::fixed(q.phase_delay_ms, 4),
                        Cell::fixed(q.group_delay_ms, 4),
                    ]);
                }
            }
        }
    }
    bode.caption("Gain and continuous phase. Acceleration paths are shown as their part of the response to a rate sine (× jω).");
    delay.caption(
        "Phase delay −φ/(2πf): the time by which a sine at that frequency comes out late.",
    );
    let s = report.section("Response");
    s.figure(bode);
    s.figure(delay);
    if !table.is_empty() {
        s.table(table);
    }
    report
}
