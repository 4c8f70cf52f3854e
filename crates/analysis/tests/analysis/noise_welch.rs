//! Welch PSD and periodogram against scipy.signal (goldens in reference/noise/welch_golden.json,
//! made by reference/noise/gen_welch.py with SciPy 1.17.1).
//!
//! Tolerance: 1e-10 relative to the largest bin of each case. Bins far below the peak are
//! rounding noise in both implementations, so they are held to the same absolute tolerance.

use gyroaid_analysis::progress::NoProgress;
use gyroaid_analysis::psd::{
    self, Average, Detrend, PeriodogramConfig, Scaling, WelchConfig, Window,
};
use gyroaid_testkit::golden::floats;
use serde_json::Value;

fn golden() -> Value {
    gyroaid_testkit::golden::json("noise/welch_golden.json")
}

fn window(name: &str) -> Window {
    match name {
        "hann" => Window::Hann,
        "hamming" => Window::Hamming,
        "blackman" => Window::Blackman,
        "boxcar" => Window::Boxcar,
        "flattop" => Window::Flattop,
        "bartlett" => Window::Bartlett,
        other => panic!("unknown window {other}"),
    }
}

fn detrend(v: Option<&Value>) -> Detrend {
    match v {
        None => Detrend::Constant,
        Some(Value::Bool(false)) => Detrend::None,
        Some(Value::String(s)) if s == "constant" => Detrend::Constant,
        Some(Value::String(s)) if s == "linear" => Detrend::Linear,
        Some(other) => panic!("detrend {other}"),
    }
}

fn scaling(v: Option<&Value>) -> Scaling {
    match v.and_then(Value::as_str) {
        None | Some("density") => Scaling::Density,
        Some("spectrum") => Scaling::Spectrum,
        Some(other) => panic!("scaling {other}"),
    }
}

#[test]
fn welch_and_periodogram_match_scipy() {
    let g = golden();
    let mut checked = 0;
    for case in g["cases"].as_array().unwrap() {
        let name = case["name"].as_str().unwrap();
        let rec = &g["records"][case["record"].as_str().unwrap()];
        let x = floats(&rec["x"]);
        let fs = rec["sample_rate_hz"].as_f64().unwrap();
        let args = &case["args"];
        let usize_arg = |k: &str| args.get(k).and_then(Value::as_u64).map(|v| v as usize);
        let spec = if case["kind"] == "welch" {
            let cfg = WelchConfig {
                window: args
                    .get("window")
                    .and_then(Value::as_str)
                    .map(window)
                    .unwrap_or(Window::Hann),
                nperseg: usize_arg("nperseg"),
                noverlap: usize_arg("noverlap"),
                nfft: usize_arg("nfft"),
                detrend: detrend(args.get("detrend")),
                scaling: scaling(args.get("scaling")),
                average: match args.get("average").and_then(Value::as_str) {
                    Some("median") => Average::Median,
                    _ => Average::Mean,
                },
            };
            psd::welch(&x, fs, &cfg, &NoProgress).unwrap()
        } else {
            let cfg = PeriodogramConfig {
                window: args
                    .get("window")
                    .and_then(Value::as_str)
                    .map(window)
                    .unwrap_or(Window::Boxcar),
                nfft: usize_arg("nfft"),
                detrend: detrend(args.get("detrend")),
                scaling: scaling(args.get("scaling")),
            };
            psd::periodogram(&x, fs, &cfg).unwrap()
        };
        let f_want = floats(&case["frequency_hz"]);
        let p_want = floats(&case["power"]);
        assert_eq!(spec.frequency_hz.len(), f_want.len(), "{name}: bin count");
        let peak = p_want.iter().cloned().fold(0.0, f64::max);
        for (k, (got, want)) in spec.power.iter().zip(&p_want).enumerate() {
            assert!(
                (got - want).abs() <= 1e-10 * peak,
                "{name}: bin {k}: {got} vs scipy {want}"
            );
        }
        for (got, want) in spec.frequency_hz.iter().zip(&f_want) {
            assert!(
                (got - want).abs() <= 1e-12 * fs,
                "{name}: frequency {got} vs {want}"
            );
        }
        checked += 1;
    }
    assert_eq!(checked, 21);
}

#[test]
fn density_integrates_to_variance_and_flattop_reads_amplitude() {
    // Parseval for the one-sided density (mean of Welch ≈ variance for white noise) and the
    // flat-top spectrum reading a tone's A²/2: closed forms, not scipy.
    let fs = 1000.0;
    let n = 200_000;
    let mut state = 0x2545_f491_4f6c_dd1d_u64;
    let mut uniform = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    // White noise with variance 1 (sum of 12 uniforms − 6).
    let x: Vec<f64> = (0..n)
        .map(|_| (0..12).map(|_| uniform()).sum::<f64>() - 6.0)
        .collect();
    let s = psd::welch(
        &x,
        fs,
        &WelchConfig {
            nperseg: Some(1024),
            ..Default::default()
        },
        &NoProgress,
    )
    .unwrap();
    let var: f64 = s.power.iter().sum::<f64>() * s.resolution_hz();
    assert!((var - 1.0).abs() < 0.02, "integrated density {var}");
    // One-sided density of unit-variance white noise at fs: 2/fs.
    let mean_density = s.power[10..500].iter().sum::<f64>() / 490.0;
    assert!(
        (mean_density / (2.0 / fs) - 1.0).abs() < 0.02,
        "density {mean_density}"
    );

    let a = 0.7;
    let tone: Vec<f64> = (0..8192)
        .map(|k| a * (2.0 * std::f64::consts::PI * 123.4 * k as f64 / fs).sin())
        .collect();
    let cfg = WelchConfig {
        window: Window::Flattop,
        nperseg: Some(2048),
        scaling: Scaling::Spectrum,
        ..Default::default()
    };
    let s = psd::welch(&tone, fs, &cfg, &NoProgress).unwrap();
    let peak = s.power.iter().cloned().fold(0.0, f64::max);
    assert!(
        (peak / (a * a / 2.0) - 1.0).abs() < 0.002,
        "flat-top peak {peak}"
    );
}

#[test]
fn bad_parameters_are_errors() {
    let x = vec![1.0; 100];
    let e = psd::welch(
        &x,
        10.0,
        &WelchConfig {
            noverlap: Some(300),
            ..Default::default()
        },
        &NoProgress,
    );
    assert_eq!(
        e.unwrap_err(),
        psd::PsdError::OverlapTooLarge {
            noverlap: 300,
            nperseg: 100
        }
    );
    assert!(matches!(
        psd::welch(&x, 0.0, &WelchConfig::default(), &NoProgress),
        Err(psd::PsdError::BadSampleRate { .. })
    ));
    assert!(matches!(
        psd::welch(&[], 1.0, &WelchConfig::default(), &NoProgress),
        Err(psd::PsdError::EmptyRecord)
    ));
    let mut y = x.clone();
    y[7] = f64::NAN;
    assert_eq!(
        psd::welch(&y, 1.0, &WelchConfig::default(), &NoProgress).unwrap_err(),
        psd::PsdError::NonFinite { index: 7 }
    );
}
