//! PT1 against Betaflight's formula run through scipy.signal.lfilter
//! (`reference/core/pt1.json`). Tolerances: gain and response 1e-12 relative, output 1e-10.

use crate::common::{assert_close, float, floats, golden};
use gyroaid_core::FrequencyResponse;
use gyroaid_core::pt1::{Pt1, Pt1State};

#[test]
fn pt1_matches_lfilter_and_response() {
    let g = golden("pt1.json");
    let input = floats(&g["input"]["samples"]);
    for case in g["cases"].as_array().unwrap() {
        let fc = float(&case["cutoff_hz"]);
        let fs = float(&case["sample_rate_hz"]);
        let f = Pt1::<f64>::new(fc, fs).unwrap();
        assert_close(f.gain(), float(&case["k"]), 1e-14, 0.0, "k");
        let freqs = floats(&case["freqs_hz"]);
        let gain = floats(&case["gain"]);
        let phase = floats(&case["phase_rad"]);
        let gd = floats(&case["group_delay_s"]);
        for i in 0..freqs.len() {
            let r = f.response(freqs[i]);
            assert_close(r.gain, gain[i], 1e-12, 0.0, "gain");
            assert_close(r.phase_rad, phase[i], 1e-12, 1e-3, "phase");
            assert_close(r.group_delay_s, gd[i], 1e-12, 0.0, "group delay");
        }
        let expected = floats(&case["output"]);
        let mut out = vec![0.0; input.len()];
        f.process_slice(&mut Pt1State::default(), &input, &mut out);
        for (o, e) in out.iter().zip(&expected) {
            assert!((o - e).abs() <= 1e-10 * e.abs().max(1.0), "{o} vs {e}");
        }
    }
}
