//! The static notch against `scipy.signal.iirnotch` and PT2/PT3 against Betaflight's recursion
//! run through scipy (`reference/core/notch.json`, `pt_n.json`, made by
//! `reference/core/make_fc_goldens.py`, scipy 1.17.1).
//!
//! Tolerances (reference/core/README.md): coefficients 1e-12 relative to the largest; `h` 1e-12
//! absolute (|h| ≤ 1); group delay 1e-12 relative to a 40-digit evaluation (mpmath) and 1e-6
//! to scipy's `group_delay`, which loses accuracy next to poles near the unit circle; outputs 1e-10 of the
//! output RMS (direct form I against scipy's transposed direct form II); the −3 dB edges of the
//! notch `Δf` apart to 1e-9 Hz, the closed form of the prewarped design.

use crate::common::{assert_close, float, floats, golden};
use gyroaid_core::biquad::SosState;
use gyroaid_core::pt_n::{Pt2, Pt3, PtN, cutoff_correction};
use gyroaid_core::{Error, FrequencyResponse, RateFilter, notch};

fn rms(v: &[f64]) -> f64 {
    (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
}

#[test]
fn notch_matches_iirnotch() {
    let g = golden("notch.json");
    let input = floats(&g["input"]["samples"]);
    let cases = g["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 7);
    for case in cases {
        let (f0, bw, fs) = (
            float(&case["centre_hz"]),
            float(&case["bandwidth_hz"]),
            float(&case["sample_rate_hz"]),
        );
        let what = format!("notch {f0}/{bw} Hz at {fs} Hz");
        let sos = notch::design::<f64>(f0, bw, fs).unwrap();
        let row = sos.sections()[0].to_sos_row();
        let (b, a) = (floats(&case["b"]), floats(&case["a"]));
        let theirs = [b[0], b[1], b[2], a[0], a[1], a[2]];
        let scale = theirs.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for k in 0..6 {
            assert!(
                (row[k] - theirs[k]).abs() <= 1e-12 * scale,
                "{what}: coefficient {k}: {} vs {}",
                row[k],
                theirs[k]
            );
        }
        let q_form = notch::with_q::<f64>(f0, f0 / bw, fs).unwrap();
        assert_eq!(q_form.sections()[0].to_sos_row(), row, "{what}: with_q");

        let freqs = floats(&case["freqs_hz"]);
        let (h_re, h_im) = (floats(&case["h_re"]), floats(&case["h_im"]));
        for i in 0..freqs.len() {
            let r = sos.response(freqs[i]);
            let err = ((r.h.re - h_re[i]).powi(2) + (r.h.im - h_im[i]).powi(2)).sqrt();
            assert!(err <= 1e-12, "{what}, f = {} Hz: h error {err:e}", freqs[i]);
        }
        let gd_freqs = floats(&case["group_delay_freqs_hz"]);
        let gd = floats(&case["group_delay_samples"]);
        let exact = floats(&case["group_delay_samples_exact"]);
        for i in 0..gd_freqs.len() {
            let ours = sos.response(gd_freqs[i]).group_delay_s * fs;
            let at = format!("{what}, f = {} Hz: group delay", gd_freqs[i]);
            assert_close(ours, exact[i], 1e-12, 1e-9, &at);
            assert_close(ours, gd[i], 1e-6, 1e-6, &at);
        }
        let edges = floats(&case["edges_hz"]);
        for e in &edges {
            assert_close(sos.response(*e).gain, 0.5f64.sqrt(), 1e-12, 0.0, &what);
        }
        assert!(
            (edges[1] - edges[0] - bw).abs() <= 1e-9 * bw.max(1.0),
            "{what}: width"
        );
        assert!(sos.response(f0).gain < 1e-12, "{what}: zero at centre");

        let expected = floats(&case["output"]);
        let mut out = vec![0.0; input.len()];
        sos.process_slice(&mut SosState::new(), &input, &mut out);
        let tol = 1e-10 * rms(&expected);
        for (i, (o, e)) in out.iter().zip(&expected).enumerate() {
            assert!((o - e).abs() <= tol, "{what}: sample {i}: {o} vs {e}");
        }
    }
}

#[test]
fn notch_rejects_bad_parameters_by_name() {
    let name = |e: Error| match e {
        Error::OutOfRange { parameter, .. }
        | Error::NotPositive { parameter, .. }
        | Error::NonFinite { parameter } => parameter,
        other => panic!("unexpected {other:?}"),
    };
    assert_eq!(
        name(notch::design::<f32>(500.0, 40.0, 1000.0).unwrap_err()),
        "centre_hz"
    );
    assert_eq!(
        name(notch::design::<f32>(0.0, 40.0, 1000.0).unwrap_err()),
        "centre_hz"
    );
    assert_eq!(
        name(notch::design::<f32>(200.0, 600.0, 1000.0).unwrap_err()),
        "bandwidth_hz"
    );
    assert_eq!(
        name(notch::design::<f32>(200.0, f64::NAN, 1000.0).unwrap_err()),
        "bandwidth_hz"
    );
    assert_eq!(
        name(notch::design::<f32>(200.0, 40.0, -1.0).unwrap_err()),
        "sample_rate_hz"
    );
    assert_eq!(
        name(notch::with_q::<f32>(200.0, 0.0, 1000.0).unwrap_err()),
        "q"
    );
}

fn check_pt_n<const N: usize>(case: &serde_json::Value, input: &[f64]) {
    let (fc, fs) = (float(&case["cutoff_hz"]), float(&case["sample_rate_hz"]));
    let what = format!("PT{N} {fc} Hz at {fs} Hz");
    let f = PtN::<f64, N>::new(fc, fs).unwrap();
    assert_close(
        cutoff_correction(N),
        float(&case["correction"]),
        1e-15,
        0.0,
        &what,
    );
    assert_close(f.gain(), float(&case["k"]), 1e-14, 0.0, &what);
    let freqs = floats(&case["freqs_hz"]);
    let (h_re, h_im) = (floats(&case["h_re"]), floats(&case["h_im"]));
    let gd = floats(&case["group_delay_samples"]);
    for i in 0..freqs.len() {
        let r = f.response(freqs[i]);
        let err = ((r.h.re - h_re[i]).powi(2) + (r.h.im - h_im[i]).powi(2)).sqrt();
        assert!(err <= 1e-12, "{what}, f = {} Hz: h error {err:e}", freqs[i]);
        assert_close(r.group_delay_s * fs, gd[i], 1e-9, 1e-6, &what);
    }
    let edge = float(&case["minus_3db_hz"]);
    assert_close(f.response(edge).gain, 0.5f64.sqrt(), 1e-10, 0.0, &what);
    let expected = floats(&case["output"]);
    let mut state = f.start(0.0); // zero state, as lfilter's
    let tol = 1e-10 * rms(&expected);
    for (i, (&x, e)) in input.iter().zip(&expected).enumerate() {
        let o = f.step(&mut state, x, f64::NAN);
        assert!((o - e).abs() <= tol, "{what}: sample {i}: {o} vs {e}");
    }
    // f32: the same gain rounded once.
    let f32_filter = PtN::<f32, N>::new(fc, fs).unwrap();
    assert_close(f64::from(f32_filter.gain()), f.gain(), 6e-8, 0.0, &what);
}

#[test]
fn pt2_pt3_match_betaflight_through_lfilter() {
    let g = golden("pt_n.json");
    let input = floats(&g["input"]["samples"]);
    let cases = g["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 8);
    for case in cases {
        match case["order"].as_u64().unwrap() {
            2 => check_pt_n::<2>(case, &input),
            3 => check_pt_n::<3>(case, &input),
            o => panic!("order {o}"),
        }
    }
    // The continuous-time model the correction is made for: −3 dB at the cutoff exactly.
    for n in 2..=3usize {
        let c = cutoff_correction(n);
        let g2 = (1.0 + 1.0 / (c * c)).powi(-(n as i32));
        assert_close(g2, 0.5, 1e-15, 0.0, "analog cascade −3 dB at the cutoff");
    }
    assert!(Pt2::<f32>::new(500.0, 1000.0).is_err());
    assert!(matches!(
        Pt3::<f32>::new(f64::INFINITY, 1000.0),
        Err(Error::NonFinite {
            parameter: "cutoff_hz"
        })
    ));
}
