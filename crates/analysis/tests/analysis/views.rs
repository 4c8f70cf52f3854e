//! The views against scipy.signal.spectrogram 1.17.1 and an independent numpy binning
//! (`reference/views/spectrogram.json`, `reference/views/make_views_goldens.py`), and the window
//! picker against a brute-force search.
//!
//! Tolerances (reference/views/README.md): power 1e-9 relative, floored at 1e-12 of the
//! segment's largest bin (bins in a window's sidelobes are 1e-12 of the peak and carry the FFTs'
//! absolute rounding); frequencies and times 1e-12 relative.

use gyroaid_analysis::progress::NoProgress;
use gyroaid_analysis::psd::{Detrend, Scaling, Window};
use gyroaid_analysis::views::{
    SpectrogramConfig, ThrottleMapConfig, ViewError, busiest_window, spectrogram, throttle_map,
};
use gyroaid_testkit::close::assert_close;
use gyroaid_testkit::golden::{float, floats, json};

fn config(kwargs: &serde_json::Value) -> SpectrogramConfig {
    let mut c = SpectrogramConfig::default();
    if let Some(w) = kwargs.get("window") {
        c.window = match w {
            serde_json::Value::String(s) if s == "hann" => Window::Hann,
            serde_json::Value::Array(a) if a[0] == "tukey" => Window::Tukey(float(&a[1])),
            other => panic!("window {other}"),
        };
    }
    let get = |k: &str| kwargs.get(k).map(|v| v.as_u64().unwrap() as usize);
    c.nperseg = get("nperseg");
    c.noverlap = get("noverlap");
    c.nfft = get("nfft");
    if kwargs.get("detrend").and_then(|v| v.as_str()) == Some("linear") {
        c.detrend = Detrend::Linear;
    }
    if kwargs.get("scaling").and_then(|v| v.as_str()) == Some("spectrum") {
        c.scaling = Scaling::Spectrum;
    }
    c
}

#[test]
fn spectrogram_matches_scipy() {
    let g = json("views/spectrogram.json");
    let x = floats(&g["input"]);
    let fs = float(&g["sample_rate_hz"]);
    for case in g["cases"].as_array().unwrap() {
        let name = case["name"].as_str().unwrap();
        let s = spectrogram(&x, fs, &config(&case["kwargs"]), &NoProgress).unwrap();
        let (f, t) = (floats(&case["frequency_hz"]), floats(&case["time_s"]));
        assert_eq!((s.n_freq(), s.n_time()), (f.len(), t.len()), "{name}");
        for (a, b) in s.frequency_hz.iter().zip(&f) {
            assert_close(*a, *b, 1e-12, 1e-12, name);
        }
        for (a, b) in s.time_s.iter().zip(&t) {
            assert_close(*a, *b, 1e-12, 0.0, name);
        }
        let p = floats(&case["power_time_major"]);
        for k in 0..s.n_time() {
            let theirs = &p[k * f.len()..(k + 1) * f.len()];
            let peak = theirs.iter().fold(0.0f64, |m, v| m.max(*v));
            for (j, (a, b)) in s.row(k).iter().zip(theirs).enumerate() {
                assert_close(
                    *a,
                    *b,
                    1e-9,
                    1e-12 * peak,
                    &format!("{name}: segment {k}, bin {j}"),
                );
            }
        }
        assert_eq!(s.missing_segments, 0);
    }
}

#[test]
fn throttle_map_matches_numpy_binning() {
    let g = json("views/spectrogram.json");
    let (x, throttle) = (floats(&g["input"]), floats(&g["throttle"]));
    let fs = float(&g["sample_rate_hz"]);
    let case = &g["cases"][0];
    let m = &case["throttle_map"];
    let cfg = ThrottleMapConfig {
        bins: 8,
        throttle_min: float(&m["throttle_min"]),
        throttle_max: float(&m["throttle_max"]),
        ..ThrottleMapConfig::default()
    };
    let map = throttle_map(&x, &throttle, fs, &cfg, &NoProgress).unwrap();
    let counts: Vec<usize> = m["segments"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap() as usize)
        .collect();
    assert_eq!(map.segments, counts);
    assert_eq!(map.left_out, m["left_out"].as_u64().unwrap() as usize);
    assert!(map.left_out > 0 && counts.iter().all(|&c| c > 0));
    let nf = map.frequency_hz.len();
    for (b, row) in m["power"].as_array().unwrap().iter().enumerate() {
        let theirs = floats(row);
        let peak = theirs.iter().fold(0.0f64, |a, v| a.max(*v));
        for (j, (a, t)) in map.power[b * nf..(b + 1) * nf]
            .iter()
            .zip(&theirs)
            .enumerate()
        {
            assert_close(
                *a,
                *t,
                1e-9,
                1e-12 * peak,
                &format!("bin {b}, frequency {j}"),
            );
        }
    }
    assert_eq!(map.throttle_edges.first(), Some(&20.0));
    assert_eq!(map.throttle_edges.last(), Some(&80.0));
    // The chirp climbs with throttle: the loudest frequency rises from bin to bin.
    let loudest = |b: usize| {
        let row = &map.power[b * nf..(b + 1) * nf];
        let j = (0..nf).max_by(|&i, &k| row[i].total_cmp(&row[k])).unwrap();
        map.frequency_hz[j]
    };
    assert!(loudest(7) > loudest(2) + 100.0);
    let short = throttle_map(&x, &throttle[1..], fs, &cfg, &NoProgress).unwrap_err();
    assert!(matches!(short, ViewError::Length { .. }), "{short}");
}

#[test]
fn spectrogram_marks_segments_with_gaps() {
    let fs = 1000.0;
    let mut x: Vec<f64> = (0..4000).map(|i| (i as f64 * 0.37).sin()).collect();
    x[900] = f64::NAN;
    let s = spectrogram(&x, fs, &SpectrogramConfig::default(), &NoProgress).unwrap();
    // 256-sample segments every 224: sample 900 lies in segments 3 (672..928) and 4 (896..1152).
    assert_eq!(s.missing_segments, 2);
    assert!(s.row(3).iter().chain(s.row(4)).all(|v| v.is_nan()));
    assert!(s.row(2).iter().chain(s.row(5)).all(|v| v.is_finite()));
    let db = s.power_db();
    assert_close(db[7], 10.0 * s.power[7].log10(), 1e-15, 0.0, "dB");
}

#[test]
fn busiest_window_is_the_brute_force_maximum() {
    let fs = 200.0;
    let n = 20_000;
    // Quiet noise-like rates, a manoeuvre on y from 61.0 s to 64.0 s, a gap early on.
    let mut x: Vec<f64> = (0..n)
        .map(|i| 0.01 * ((i * 7919 % 113) as f64 / 113.0 - 0.5))
        .collect();
    let mut y: Vec<f64> = (0..n)
        .map(|i| 0.01 * ((i * 104_729 % 97) as f64 / 97.0 - 0.5))
        .collect();
    for (i, v) in y.iter_mut().enumerate().take(12_800).skip(12_200) {
        *v += 0.8 * (i as f64 / 30.0).sin();
    }
    x[500] = f64::NAN;
    let w = busiest_window(&[&x, &y], fs, 2.0).unwrap();
    assert_eq!(w.end - w.start, 400);
    let len = 400;
    let mut best = (0, f64::NEG_INFINITY);
    for s in 0..=n - len {
        let e: f64 = (s..s + len).map(|i| x[i] * x[i] + y[i] * y[i]).sum();
        if e.is_finite() && e > best.1 {
            best = (s, e);
        }
    }
    assert_eq!(w.start, best.0);
    assert_close(w.rms_rad_s, (best.1 / len as f64).sqrt(), 1e-12, 0.0, "rms");
    assert!(w.start_s >= 61.0 && w.end_s <= 64.0, "{w:?}");
    assert!(matches!(
        busiest_window(&[&x], fs, -1.0),
        Err(ViewError::Setting {
            parameter: "duration_s",
            ..
        })
    ));
    let all_gaps = vec![f64::NAN; 100];
    assert!(matches!(
        busiest_window(&[&all_gaps], fs, 0.1),
        Err(ViewError::NoCompleteWindow { .. })
    ));
}
