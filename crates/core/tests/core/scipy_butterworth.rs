//! Butterworth design, response and filtering against scipy.signal 1.17.1
//! (`reference/core/butterworth*.json`, made by `reference/core/make_core_goldens.py`).
//!
//! Tolerances (reference/core/README.md): coefficients 1e-12 relative to the section's largest
//! coefficient; responses 1e-12 relative against the accurately evaluated reference (scipy's own
//! `sosfreqz` loses up to 1e-9 near the high-pass zeros at z = 1); `sosfilt` outputs 1e-10
//! relative to the output RMS.

use crate::common::{assert_close, float, floats, golden};
use gyroaid_core::FrequencyResponse;
use gyroaid_core::biquad::{Biquad, Sos, SosState};
use gyroaid_core::butterworth::{PassBand, design};

fn band(case: &serde_json::Value) -> PassBand {
    match case["btype"].as_str().unwrap() {
        "lowpass" => PassBand::LowPass,
        "highpass" => PassBand::HighPass,
        other => panic!("unknown btype {other}"),
    }
}

fn describe(case: &serde_json::Value) -> String {
    format!(
        "{} order {} at {} Hz, fs {} Hz",
        case["btype"], case["order"], case["cutoff_hz"], case["sample_rate_hz"]
    )
}

fn designed(case: &serde_json::Value) -> Sos<f64> {
    design(
        band(case),
        case["order"].as_u64().unwrap() as usize,
        float(&case["cutoff_hz"]),
        float(&case["sample_rate_hz"]),
    )
    .unwrap()
}

#[test]
fn sections_match_scipy_butter() {
    let g = golden("butterworth.json");
    let cases = g["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 80);
    for case in cases {
        let sos = designed(case);
        let rows = case["sos"].as_array().unwrap();
        assert_eq!(sos.sections().len(), rows.len(), "{}", describe(case));
        for (s, row) in sos.sections().iter().zip(rows) {
            let row = floats(row);
            let scale = row.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for (k, (ours, theirs)) in s.to_sos_row().iter().zip(&row).enumerate() {
                assert!(
                    (ours - theirs).abs() <= 1e-12 * scale,
                    "{}: coefficient {k}: {ours:e} vs {theirs:e}",
                    describe(case)
                );
            }
        }
    }
}

#[test]
fn responses_match_accurate_reference() {
    let g = golden("butterworth.json");
    for case in g["cases"].as_array().unwrap() {
        let sos = designed(case);
        let what = describe(case);
        let freqs = floats(&case["freqs_hz"]);
        let h_re = floats(&case["h_re_accurate"]);
        let h_im = floats(&case["h_im_accurate"]);
        let gain = floats(&case["gain_accurate"]);
        let phase = floats(&case["phase_rad"]);
        let gd = floats(&case["group_delay_samples_accurate"]);
        let pd = floats(&case["phase_delay_s"]);
        let fs = float(&case["sample_rate_hz"]);
        for i in 0..freqs.len() {
            let r = sos.response(freqs[i]);
            let at = format!("{what}, f = {} Hz", freqs[i]);
            let h_abs = gain[i];
            assert!(
                ((r.h.re - h_re[i]).powi(2) + (r.h.im - h_im[i]).powi(2)).sqrt() <= 1e-12 * h_abs,
                "{at}: h = {} vs {} + {}j",
                r.h,
                h_re[i],
                h_im[i]
            );
            assert_close(r.gain, gain[i], 1e-12, 0.0, &format!("{at}: gain"));
            assert_close(r.phase_rad, phase[i], 1e-12, 1e-3, &format!("{at}: phase"));
            assert_close(
                r.group_delay_s * fs,
                gd[i],
                1e-12,
                1e-3,
                &format!("{at}: group delay"),
            );
            assert_close(
                r.phase_delay_s,
                pd[i],
                1e-12,
                1e-6,
                &format!("{at}: phase delay"),
            );
        }
    }
}

#[test]
fn cascade_matches_sosfilt() {
    for file in [
        "butterworth_sosfilt_lowpass.json",
        "butterworth_sosfilt_highpass.json",
    ] {
        let g = golden(file);
        let input = floats(&g["input"]["samples"]);
        for case in g["cases"].as_array().unwrap() {
            // Filter with scipy's own coefficients so this tests the cascade, not the design.
            let rows: Vec<Biquad<f64>> = case["sos"]
                .as_array()
                .unwrap()
                .iter()
                .map(|r| {
                    let r = floats(r);
                    Biquad::from_sos_row([r[0], r[1], r[2], r[3], r[4], r[5]]).unwrap()
                })
                .collect();
            let sos = Sos::new(&rows, float(&case["sample_rate_hz"])).unwrap();
            let expected = floats(&case["output"]);
            let rms = (expected.iter().map(|v| v * v).sum::<f64>() / expected.len() as f64).sqrt();
            let mut out = vec![0.0; input.len()];
            sos.process_slice(&mut SosState::new(), &input, &mut out);
            let mut state = SosState::new();
            for i in 0..input.len() {
                let one = sos.process(&mut state, input[i]);
                assert_eq!(
                    one.to_bits(),
                    out[i].to_bits(),
                    "block and sample paths differ"
                );
                assert!(
                    (out[i] - expected[i]).abs() <= 1e-10 * rms,
                    "{}: sample {i}: {} vs {}",
                    describe(case),
                    out[i],
                    expected[i]
                );
            }
        }
    }
}

#[test]
fn f32_design_matches_f64_to_f32_precision() {
    let g = golden("butterworth.json");
    for case in g["cases"].as_array().unwrap() {
        let s64 = designed(case);
        let s32: Sos<f32> = design(
            band(case),
            case["order"].as_u64().unwrap() as usize,
            float(&case["cutoff_hz"]),
            float(&case["sample_rate_hz"]),
        )
        .unwrap();
        for (a, b) in s32.sections().iter().zip(s64.sections()) {
            for (x, y) in a.to_sos_row().iter().zip(b.to_sos_row()) {
                assert!(
                    (f64::from(*x) - y).abs() <= 6e-8 * y.abs().max(1e-30),
                    "{}",
                    describe(case)
                );
            }
        }
    }
}
