//! The data of the filter report's views (`log_filter::FilterFigures`): the spectrograms
//! against scipy.signal.spectrogram 1.17.1 (`reference/views/spectrogram.json`, tolerances of
//! reference/views/README.md), the throttle maps' binning, the excerpt where the signal moves,
//! and the measured delay against the closed-form group delay of a PT1.

use gyroaid_analysis::log_filter::{self, Acceleration, LogFilterInput, NoiseOrigin};
use gyroaid_analysis::platform::Platform;
use gyroaid_analysis::tune::GyroRecord;
use gyroaid_core::Axis;
use gyroaid_core::units::DEG_PER_RAD;
use gyroaid_testkit::close::assert_close;
use gyroaid_testkit::golden::{float, floats, json};

fn platform(fs: f64, kind: &str) -> Platform {
    Platform::from_toml_str(&format!(
        "name = \"one-gyro\"\nsample_rate_hz = {fs}\naxes = [\"x\"]\n\n[[gyro]]\naxis = \"x\"\ncolumn = \"g\"\n\n[filter]\nkind = \"{kind}\"\npt1_cutoff_hz = 20.0\n"
    ))
    .unwrap()
}

/// The figures of `p`'s own filter (its `[filter]` table) on one gyro.
fn figures(
    p: &Platform,
    rate_rad_s: &[f64],
    throttle: Option<&[f64]>,
) -> log_filter::FilterFigures {
    let gyros = [GyroRecord {
        axis: Axis::X,
        column: "g",
        rate_rad_s,
    }];
    log_filter::filter_log(&LogFilterInput {
        platform: p,
        filter: log_filter::platform_spec(p),
        jerk_density_rad_s3_rt_hz: None,
        low_pass_from_platform: true,
        gyros: &gyros,
        acceleration: Acceleration::None,
        noise: NoiseOrigin::given(1.0, 1.0),
        figures: true,
        throttle: throttle.map(|t| ("throttle", t)),
        motors: &[],
    })
    .unwrap()
    .figures
    .unwrap()
}

#[test]
fn the_reports_spectrograms_are_scipys_in_degrees() {
    let g = json("views/spectrogram.json");
    let (x, throttle) = (floats(&g["input"]), floats(&g["throttle"]));
    let fs = float(&g["sample_rate_hz"]);
    let case = &g["cases"][0];
    assert_eq!(case["name"], "defaults");
    let f = figures(&platform(fs, "none"), &x, Some(&throttle));
    let s = &f.spectrograms[0];
    let (freq, time) = (floats(&case["frequency_hz"]), floats(&case["time_s"]));
    assert_eq!(
        (s.input.n_freq(), s.input.n_time()),
        (freq.len(), time.len())
    );
    let theirs = floats(&case["power_time_major"]);
    let deg2 = DEG_PER_RAD * DEG_PER_RAD;
    for k in 0..time.len() {
        let row = &theirs[k * freq.len()..(k + 1) * freq.len()];
        let peak = row.iter().fold(0.0f64, |m, v| m.max(*v)) * deg2;
        for (j, b) in row.iter().enumerate() {
            let ctx = format!("segment {k}, bin {j}");
            assert_close(s.input.row(k)[j], b * deg2, 1e-9, 1e-12 * peak, &ctx);
            // No filter: the output is the input.
            assert_close(s.output.row(k)[j], b * deg2, 1e-9, 1e-12 * peak, &ctx);
        }
    }
    // The throttle map spans the column's range in 20 bins and holds every segment once.
    let (name, lo, hi) = f.throttle.clone().unwrap();
    let t_lo = throttle.iter().fold(f64::INFINITY, |a, &b| a.min(b));
    let t_hi = throttle.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b));
    assert_eq!((name.as_str(), lo, hi), ("throttle", t_lo, t_hi));
    let m = &f.throttle_maps[0].input;
    assert_eq!(m.throttle_edges.len(), 21);
    assert_eq!(m.segments.iter().sum::<usize>() + m.left_out, time.len());
    assert_eq!(m.left_out, 0);
}

/// A slow random motion (sines of 0.3–2 Hz) with a burst of fast motion at 6–8 s.
fn motion(fs: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| {
            let t = i as f64 / fs;
            let slow = [(0.3, 0.2, 0.1), (0.7, 0.15, 1.3), (1.9, 0.1, 2.2)]
                .iter()
                .map(|(f, a, p)| a * (std::f64::consts::TAU * f * t + p).sin())
                .sum::<f64>();
            let burst = if (6.0..8.0).contains(&t) {
                0.8 * (std::f64::consts::TAU * 1.5 * (t - 6.0)).sin()
            } else {
                0.0
            };
            slow + burst
        })
        .collect()
}

#[test]
fn the_excerpt_is_where_the_signal_moves() {
    let fs = 1000.0;
    let x = motion(fs, 12_000);
    let f = figures(&platform(fs, "none"), &x, None);
    let w = f.window.unwrap();
    // The burst holds exactly one period of 1.5 Hz in 6–8 s... the busiest 2 s lie on it.
    assert!((w.start_s - 6.0).abs() < 0.3, "{w:?}");
    assert_eq!(w.end - w.start, 2000);
    assert_close(f.excerpt_time_s[0], w.start_s, 1e-12, 0.0, "excerpt start");
    assert!(f.throttle.is_none() && f.throttle_maps.is_empty());
}

#[test]
fn the_measured_delay_of_a_pt1_is_its_group_delay() {
    // PT1 at 20 Hz: H = k / (1 − (1 − k) z⁻¹), k = ω/(ω + 1), ω = 2π f_c T, whose DC group delay
    // is (1 − k)/k = 1/ω samples = 1/(2π f_c) s = 7.958 ms exactly.
    let fs = 1000.0;
    let x = motion(fs, 12_000);
    let f = figures(&platform(fs, "pt1"), &x, None);
    let d = f.delays[0];
    let closed_form_ms = 1e3 / (std::f64::consts::TAU * 20.0);
    // At fs/10⁴ = 0.1 Hz the group delay is the DC value within (ωτ)² ≈ 2.5·10⁻⁵.
    assert_close(d.gyro_path_ms, closed_form_ms, 1e-4, 0.0, "analytic");
    assert_eq!(d.at_hz, 0.1);
    assert!(d.with_acceleration_ms.is_none());
    // Slow motion dominates the window: the cross-correlation peak sits at the group delay,
    // within 2 % (the burst's 1.5 Hz is 0.2 % of the way to the cutoff, the parabola's
    // sub-sample refinement is good to a few % of a sample).
    let measured = d.measured_ms.unwrap();
    assert_close(measured, closed_form_ms, 0.02, 0.0, "measured");
}
