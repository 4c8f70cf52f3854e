//! What the simulator is given is what the analysis measures back: white density (Welch PSD),
//! the exact PSD of noise through a bandwidth, accelerometer RMS over its bandwidth, the
//! −3 dB bandwidth (sine response), and the IEEE 952 terms (Allan deviation fit).

use gyroaid_analysis::allan::{self, AllanKind, TauSpec};
use gyroaid_analysis::ieee952;
use gyroaid_analysis::levels;
use gyroaid_analysis::platform::{AxisName, FilterKind, Platform, PlatformFile, ResponseKind};
use gyroaid_analysis::progress::NoProgress;
use gyroaid_analysis::psd::{Spectrum, WelchConfig, welch};
use gyroaid_analysis::sim::motion::{Motion, Tone, Waveform};
use gyroaid_analysis::sim::{SimOptions, SimOutput, simulate};
use gyroaid_core::units::{DEG_PER_RAD, RAD_PER_DEG, STANDARD_GRAVITY_M_S2};
use std::f64::consts::PI;

fn run(p: &Platform, m: &Motion, duration_s: f64, seed: u64) -> SimOutput {
    let opts = SimOptions {
        duration_s,
        seed,
        accel_truth: false,
    };
    simulate(p, m, &opts, &NoProgress).unwrap()
}

fn psd(x: &[f64], fs: f64, nperseg: usize) -> Spectrum {
    let cfg = WelchConfig {
        nperseg: Some(nperseg),
        ..WelchConfig::default()
    };
    welch(x, fs, &cfg, &NoProgress).unwrap()
}

/// Mean of `model(f) / measured(f)`-style band ratio: sqrt(mean measured PSD / mean model PSD).
fn band_ratio(s: &Spectrum, lo: f64, hi: f64, model: impl Fn(f64) -> f64) -> f64 {
    let (mut got, mut want) = (0.0, 0.0);
    for (f, p) in s.frequency_hz.iter().zip(&s.power) {
        if *f >= lo && *f <= hi {
            got += p;
            want += model(*f);
        }
    }
    (got / want).sqrt()
}

/// The default gyro (white noise added at the output): its Welch density is flat at
/// 0.005 °/s/√Hz, within 2 %, and the paper's level RMS/√(fs/2) reads the same.
#[test]
fn gyro_white_density_within_2_percent() {
    let p = Platform::paper_default();
    let out = run(&p, &Motion::stationary(), 300.0, 11);
    for g in &out.gyros {
        let s = psd(&g.values, 800.0, 4096);
        let density = levels::band_density(&s, 5.0, 395.0).unwrap() * DEG_PER_RAD;
        let level = levels::paper_level(&g.values, 800.0).unwrap() * DEG_PER_RAD;
        println!(
            "{}: band density {density:.6} °/s/√Hz, paper level {level:.6}",
            g.column
        );
        // Statistical spread of the band mean: ~0.1 % (117 segments × 1850 bins); 2 % is the
        // issue's bar.
        assert!((density / 0.005 - 1.0).abs() < 0.02, "density {density}");
        assert!((level / 0.005 - 1.0).abs() < 0.02, "level {level}");
    }
}

/// Noise that passes through a first-order 50 Hz bandwidth, sampled at 800 Hz: the measured PSD
/// follows the exact PSD of the sampled process, `2T σ_w² / |1 − φ e^{−j2πfT}|²`, within 2 % in
/// every band from 1 Hz to Nyquist, and below the bandwidth it is the given density (within 2 %;
/// aliasing of the first-order tail raises it by 1.3 % at DC, which the model includes).
#[test]
fn filtered_noise_has_the_exact_sampled_psd() {
    let mut f = PlatformFile::paper_default();
    f.gyro[0].noise_filtered = Some(true);
    f.gyro[0].bias_instability_deg_h = None;
    let p = Platform::from_file(&f).unwrap();
    let out = run(&p, &Motion::stationary(), 1200.0, 12);
    let x = &out.gyros[0].values;
    let s = psd(x, 800.0, 4096);
    let n = 0.005 * RAD_PER_DEG;
    let (t, a) = (1.0 / 800.0, 2.0 * PI * 50.0);
    let phi = (-a * t).exp();
    let var_x = n * n * a / 4.0;
    let var_w = var_x * (1.0 - phi * phi);
    let model = |f: f64| {
        let w = 2.0 * PI * f * t;
        2.0 * t * var_w / (1.0 - 2.0 * phi * w.cos() + phi * phi)
    };
    for (lo, hi) in [
        (1.0, 10.0),
        (10.0, 40.0),
        (40.0, 100.0),
        (100.0, 200.0),
        (200.0, 399.0),
    ] {
        let r = band_ratio(&s, lo, hi, model);
        println!("{lo}-{hi} Hz: measured / exact sampled PSD = {r:.4} (amplitude)");
        assert!((r - 1.0).abs() < 0.02, "{lo}-{hi} Hz: {r}");
    }
    let low = levels::band_density(&s, 1.0, 10.0).unwrap() / n;
    println!(
        "1-10 Hz density / N = {low:.4} (exact model: {:.4})",
        (model(5.0) / (n * n)).sqrt()
    );
    assert!((low - 1.0).abs() < 0.02, "low-band density ratio {low}");
    // Per-sample variance: the continuous process's, N² π f_c / 2.
    let rms = levels::mean_rms(x).1;
    assert!(
        (rms / var_x.sqrt() - 1.0).abs() < 0.02,
        "rms {rms} vs {}",
        var_x.sqrt()
    );
}

/// The default CF-1-class accelerometer, "300 µg RMS over a 100 Hz bandwidth": the sampled
/// record's standard deviation, and the RMS integrated from its Welch PSD over 0 … fs/2, are
/// 300 µg within 3 %.
#[test]
fn accelerometer_rms_over_its_bandwidth_within_3_percent() {
    let p = Platform::paper_default();
    let out = run(&p, &Motion::stationary(), 120.0, 13);
    let ug = 1e-6 * STANDARD_GRAVITY_M_S2;
    for a in &out.accelerometers {
        let (mean, _) = levels::mean_rms(&a.values);
        let dev: Vec<f64> = a.values.iter().map(|v| v - mean).collect();
        let std_ug = levels::mean_rms(&dev).1 / ug;
        let s = psd(&dev, 800.0, 4096);
        let band_ug = levels::band_rms(&s, 0.0, 400.0).unwrap() / ug;
        println!(
            "{}: mean {mean:.6} m/s², std {std_ug:.1} µg, PSD-integrated {band_ug:.1} µg",
            a.column
        );
        assert!(
            (mean - STANDARD_GRAVITY_M_S2).abs() < 1e-4,
            "a level accelerometer reads +1 g"
        );
        assert!((std_ug / 300.0 - 1.0).abs() < 0.03, "std {std_ug} µg");
        assert!((band_ug / 300.0 - 1.0).abs() < 0.03, "PSD RMS {band_ug} µg");
    }
}

/// Least-squares amplitude of the tone at `freq` (in-phase and quadrature, plus a constant).
fn tone_gain(y: &[f64], fs: f64, freq: f64) -> (f64, f64) {
    // Records hold an integer number of periods of every tone, so the regressors are
    // orthogonal and the fit is a projection.
    let n = y.len() as f64;
    let mean = gyroaid_testkit::oracle::mean(y);
    let (mut s, mut c) = (0.0, 0.0);
    for (k, v) in y.iter().enumerate() {
        let w = 2.0 * PI * freq * k as f64 / fs;
        s += (v - mean) * w.sin();
        c += (v - mean) * w.cos();
    }
    (2.0 * s / n, 2.0 * c / n)
}

/// The frequency where a measured gain curve crosses 1/√2 (log-log interpolation).
fn minus_3db(freqs: &[f64], gains: &[f64]) -> f64 {
    let target = 0.5f64.sqrt();
    for i in 1..freqs.len() {
        if gains[i - 1] >= target && gains[i] < target {
            let (f0, f1) = (freqs[i - 1].ln(), freqs[i].ln());
            let (g0, g1) = (gains[i - 1].ln(), gains[i].ln());
            return (f0 + (target.ln() - g0) * (f1 - f0) / (g1 - g0)).exp();
        }
    }
    panic!("no −3 dB crossing in {gains:?}");
}

/// Gyro (default: first order 50 Hz, with its noise) and second-order 100 Hz gyro, and the
/// default accelerometer (first order 100 Hz): the −3 dB point measured from the sine response
/// of the noisy sensor is the given bandwidth within 2 %.
#[test]
fn bandwidth_minus_3db_point_within_2_percent() {
    let fs = 800.0;
    let duration_s = 20.0;
    let make_tones = |freqs: &[f64], amp: f64| Waveform::MultiSine {
        tones: freqs
            .iter()
            .map(|&f| Tone {
                amplitude: amp,
                frequency_hz: f,
                phase_rad: 0.0,
            })
            .collect(),
        offset: 0.0,
    };
    // Gyros: the default one (x) and a second-order 100 Hz one (y).
    let mut f = PlatformFile::paper_default();
    f.gyro[1].bandwidth_hz = Some(100.0);
    f.gyro[1].response = Some(ResponseKind::SecondOrder);
    let p = Platform::from_file(&f).unwrap();
    let fx = [30.0, 40.0, 45.0, 48.0, 50.5, 53.0, 56.0, 60.0, 70.0];
    let fy = [70.0, 85.0, 95.0, 98.0, 101.5, 104.0, 110.0, 120.0];
    let amp = 5.0 * RAD_PER_DEG;
    let mut m = Motion::stationary();
    m.rate_rad_s[0] = make_tones(&fx, amp);
    m.rate_rad_s[1] = make_tones(&fy, amp);
    // The accelerometers: translation along z (their sensitive axis).
    let fa = [60.0, 80.0, 90.0, 97.0, 102.0, 110.0, 125.0];
    m.translation_m_s2[2] = make_tones(&fa, 0.05);
    let out = run(&p, &m, duration_s, 14);
    for (ch, freqs, want, amp) in [
        (&out.gyros[0].values, &fx[..], 50.0, amp),
        (&out.gyros[1].values, &fy[..], 100.0, amp),
        (&out.accelerometers[1].values, &fa[..], 100.0, 0.05),
    ] {
        let gains: Vec<f64> = freqs
            .iter()
            .map(|&f| {
                let (s, c) = tone_gain(ch, fs, f);
                (s * s + c * c).sqrt() / amp
            })
            .collect();
        let f3 = minus_3db(freqs, &gains);
        println!("measured −3 dB point {f3:.3} Hz (given {want} Hz)");
        assert!((f3 / want - 1.0).abs() < 0.02, "{f3} vs {want}");
    }
}

/// IEEE 952 terms from the overlapping Allan deviation of a simulated static gyro with known
/// N, B, K: within 5 % for N and K and 15 % for B (the noise-analysis issue's tolerances).
#[test]
fn allan_terms_come_back() {
    let (n_deg, b_deg_h, k_deg_h_rt_h) = (0.005, 10.0, 100.0);
    let text = format!(
        "sample_rate_hz = 100.0\naxes = [\"x\"]\n[[gyro]]\naxis = \"x\"\n\
         noise_density_deg_s_rt_hz = {n_deg}\nbias_instability_deg_h = {b_deg_h}\n\
         rate_random_walk_deg_h_rt_h = {k_deg_h_rt_h}\n[filter]\nkind = \"none\"\n"
    );
    let p = Platform::from_toml_str(&text).unwrap();
    assert_eq!(p.filter.kind, FilterKind::None);
    let out = run(&p, &Motion::stationary(), 6.0 * 3600.0, 15);
    let x = &out.gyros[0].values;
    let pts = allan::deviation(
        x,
        100.0,
        AllanKind::Overlapping,
        &TauSpec::PerDecade(8),
        &NoProgress,
    )
    .unwrap();
    let fit = ieee952::fit(&pts).unwrap();
    let t = &fit.terms;
    // One-sided density N ↔ IEEE 952 angle random walk N/√2 (AVAR N²/(2τ)).
    let arw_want = n_deg * RAD_PER_DEG / 2f64.sqrt();
    let b_want = b_deg_h * RAD_PER_DEG / 3600.0;
    let k_want = k_deg_h_rt_h * RAD_PER_DEG / (3600.0 * 60.0);
    let arw = t.angle_random_walk.expect("ARW").value;
    let b = t.bias_instability.expect("B").value;
    let k = t.rate_random_walk.expect("K").value;
    println!(
        "ARW {:.4} (want {:.4}), B {:.4} (want {:.4}), K {:.4} (want {:.4}) [ratios {:.3} {:.3} {:.3}]",
        arw,
        arw_want,
        b,
        b_want,
        k,
        k_want,
        arw / arw_want,
        b / b_want,
        k / k_want
    );
    assert!(
        (arw / arw_want - 1.0).abs() < 0.05,
        "ARW {arw} vs {arw_want}"
    );
    assert!((b / b_want - 1.0).abs() < 0.15, "B {b} vs {b_want}");
    assert!((k / k_want - 1.0).abs() < 0.05, "K {k} vs {k_want}");
}

/// Random motion with a tabulated PSD: the true rate's Welch PSD follows the table, and the
/// true angular acceleration is its derivative (PSD × (2πf)²).
#[test]
fn random_motion_has_the_given_psd() {
    let mut f = PlatformFile::paper_default();
    f.axes = vec![AxisName::X];
    f.gyro.truncate(1);
    let p = Platform::from_file(&f).unwrap();
    let table = vec![(0.5, 1e-4), (10.0, 1e-4), (100.0, 1e-6)];
    let mut m = Motion::stationary();
    m.rate_rad_s[0] = Waveform::Random { psd: table.clone() };
    let out = run(&p, &m, 600.0, 16);
    let rate = &out.rate_true_rad_s[0].values;
    let alpha = &out.accel_true_rad_s2[0].values;
    let s = psd(rate, 800.0, 4096);
    let sa = psd(alpha, 800.0, 4096);
    for (lo, hi) in [(1.0, 10.0), (10.0, 30.0), (30.0, 60.0), (60.0, 95.0)] {
        let r = band_ratio(&s, lo, hi, |f| Waveform::psd_at(&table, f));
        let ra = band_ratio(&sa, lo, hi, |f| {
            Waveform::psd_at(&table, f) * (2.0 * PI * f).powi(2)
        });
        println!("{lo}-{hi} Hz: rate PSD ratio {r:.4}, α PSD ratio {ra:.4} (amplitude)");
        assert!((r - 1.0).abs() < 0.03, "rate {lo}-{hi}: {r}");
        assert!((ra - 1.0).abs() < 0.03, "alpha {lo}-{hi}: {ra}");
    }
    // Above the table the signal is empty (leakage of the Hann window only).
    let above = band_ratio(&s, 150.0, 390.0, |_| 1e-6);
    assert!(above < 0.05, "content above the table: {above}");
    // α is the derivative of the rate: a fourth-order central difference agrees to
    // O((ωT)⁴/30), 1.3 % at 100 Hz, less on average over the spectrum.
    let (mut err2, mut a2) = (0.0, 0.0);
    for k in 2..rate.len() - 2 {
        let d = (-rate[k + 2] + 8.0 * rate[k + 1] - 8.0 * rate[k - 1] + rate[k - 2]) * 800.0 / 12.0;
        err2 += (d - alpha[k]).powi(2);
        a2 += alpha[k] * alpha[k];
    }
    let rel = (err2 / a2).sqrt();
    println!("4th-order difference vs α: relative RMS error {rel:.2e}");
    assert!(rel < 0.01, "{rel}");
}
