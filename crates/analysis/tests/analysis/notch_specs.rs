//! The tracking notches of the filter specs (`rpm:…`, `dyn-notch:…`): spellings, defaults and
//! errors; the RPM notches at constant motor frequencies against scipy's `iirnotch` cascade
//! (reference/filter_spec); the chain's per-motor, per-harmonic decomposition against the
//! core's `RpmNotch<_, M, H>` (a second route); the dynamic notch on a sine whose frequency
//! steps, against closed forms.

use gyroaid_analysis::filter_spec::{FilterSpec, FilterSpecError, Stage};
use gyroaid_core::rpm::{RpmNotch, RpmNotchConfig};
use gyroaid_core::{FrequencyResponse, RateFilter, notch};
use gyroaid_testkit::close::sine_amplitude as amplitude;
use gyroaid_testkit::golden::{float, floats, json};
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};

fn parse(s: &str) -> Result<FilterSpec, FilterSpecError> {
    s.parse()
}

#[test]
fn spellings_defaults_and_round_trips() {
    for (given, canonical) in [
        ("dyn-notch", "dyn-notch:3:100:600:3"),
        ("DYN_NOTCH:1", "dyn-notch:1:100:600:3"),
        ("dyn-notch:2:80Hz:500", "dyn-notch:2:80:500:3"),
        ("dyn-notch:4:90:700:2.5", "dyn-notch:4:90:700:2.5"),
        ("rpm", "rpm:3:100:5"),
        ("rpm:1", "rpm:1:100:5"),
        ("rpm:2:80", "rpm:2:80:5"),
        ("rpm:3:120:6.5", "rpm:3:120:6.5"),
        (
            "rpm:3 + dyn-notch:1:100:600 + pt1:100",
            "rpm:3:100:5+dyn-notch:1:100:600:3+pt1:100",
        ),
    ] {
        let spec = parse(given).unwrap_or_else(|e| panic!("{given}: {e}"));
        assert_eq!(spec.to_string(), canonical, "{given}");
        assert_eq!(parse(canonical).unwrap(), spec, "{canonical} round trip");
    }
    let chain = parse("rpm:3+dyn-notch:1:100:600+pt1:100").unwrap();
    assert!(chain.needs_motors());
    assert!(!parse("dyn-notch+pt1:100").unwrap().needs_motors());
    assert_eq!(
        chain.stages()[0],
        Stage::Rpm {
            harmonics: 3,
            min_hz: 100.0,
            q: 5.0
        }
    );
    assert_eq!(
        chain.summary(),
        "RPM notches on 3 harmonics of each motor's frequency, Q 5, off below 100 Hz and faded in \
         over 50 Hz, motor frequencies through a 150 Hz PT1, then dynamic notch, 1 notch \
         following the gyro spectrum's peaks in 100–600 Hz, Q 3, then PT1 low-pass, cutoff 100 Hz"
    );
}

#[test]
fn bad_values_name_the_parameter() {
    let cases: [(&str, &[&str]); 10] = [
        ("dyn-notch:0", &["count \"0\"", "1 to 7"]),
        ("dyn-notch:8:100:600", &["count \"8\""]),
        ("dyn-notch:3:100", &["dyn-notch:COUNT:MIN_HZ:MAX_HZ"]),
        ("dyn-notch:3:600:100", &["max_hz \"100\"", "above min_hz"]),
        (
            "dyn-notch:3:100:600:300",
            &["q \"300\"", "dyn_notch_q = 300 is Q 3"],
        ),
        ("dyn-notch:3:-1:600", &["min_hz \"-1\"", "positive"]),
        ("rpm:7", &["harmonics \"7\"", "1 to 6"]),
        ("rpm:3:100:500", &["q \"500\"", "rpm_filter_q = 500 is Q 5"]),
        ("rpm:3:fast", &["min_hz \"fast\""]),
        ("rpm:3:100:5:1", &["rpm:HARMONICS:MIN_HZ:Q"]),
    ];
    for (spec, parts) in cases {
        let m = parse(spec).unwrap_err().to_string();
        assert!(m.contains(&format!("{spec:?}")), "{spec}: {m}");
        for p in parts {
            assert!(m.contains(p), "{spec}: {m:?} lacks {p:?}");
        }
    }
    // Values the sample rate cannot take name the core's parameter.
    let why = |s: &str, fs: f64| parse(s).unwrap().build_gyro(fs).unwrap_err().to_string();
    let m = why("dyn-notch", 1000.0);
    assert!(m.contains("max_hz") && m.contains("1000 Hz"), "{m}");
    let m = why("rpm:3:600", 1000.0);
    assert!(m.contains("min_hz"), "{m}");
    // Without motor frequencies the RPM notches do not run.
    let chain = parse("rpm").unwrap().build_gyro(4000.0).unwrap();
    let e = chain.run_with_motors(&[0.0; 10], &[]).unwrap_err();
    assert!(e.to_string().contains("motor frequencies"), "{e}");
    let e = chain
        .run_with_motors(&[0.0; 10], &[&[150.0; 9]])
        .unwrap_err();
    assert!(e.to_string().contains("9 samples"), "{e}");
}

#[test]
fn rpm_notches_at_constant_motor_frequencies_are_scipys_iirnotch_cascade() {
    let golden = json("filter_spec/rpm_static.json");
    for case in golden["cases"].as_array().unwrap() {
        let name = case["name"].as_str().unwrap();
        let fs = float(&case["sample_rate_hz"]);
        let x = floats(&case["input"]);
        let want = floats(&case["output"]);
        let motors: Vec<Vec<f64>> = floats(&case["motor_hz"])
            .iter()
            .map(|&f| vec![f; x.len()])
            .collect();
        let motor_refs: Vec<&[f64]> = motors.iter().map(Vec::as_slice).collect();
        let chain = parse(case["spec"].as_str().unwrap())
            .unwrap()
            .build_gyro(fs)
            .unwrap();
        let got = chain.run_with_motors(&x, &motor_refs).unwrap().rate_rad_s;
        let rms = (want.iter().map(|v| v * v).sum::<f64>() / want.len() as f64).sqrt();
        let worst = got
            .iter()
            .zip(&want)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(worst <= 1e-10 * rms, "{name}: worst {worst:e}, rms {rms}");
        // And the harmonics with their notch fully in are gone from the output's second half.
        let weights = floats(&case["weights"]);
        for (c, _) in floats(&case["centres_hz"])
            .into_iter()
            .zip(weights)
            .filter(|(_, w)| *w == 1.0)
        {
            let half = x.len() / 2;
            let a = amplitude(&got[half..], c, fs, half);
            assert!(a < 0.02, "{name}: {c} Hz left at {a}");
        }
    }
}

#[test]
fn the_chain_is_the_cores_rpm_notch_with_moving_motors() {
    let fs = 4000.0;
    let n = 6000;
    // Four motors ramping through the fade band and up, telemetry with holes.
    let motors: Vec<Vec<f64>> = (0..4)
        .map(|m| {
            (0..n)
                .map(|i| {
                    if i % 97 == 13 {
                        f64::NAN
                    } else {
                        90.0 + 15.0 * m as f64 + 0.05 * i as f64
                    }
                })
                .collect()
        })
        .collect();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1517);
    let noise = Normal::new(0.0, 0.2).unwrap();
    let x: Vec<f64> = (0..n).map(|_| 0.1 + noise.sample(&mut rng)).collect();
    let refs: Vec<&[f64]> = motors.iter().map(Vec::as_slice).collect();
    let got = parse("rpm:3:100:5")
        .unwrap()
        .build_gyro(fs)
        .unwrap()
        .run_with_motors(&x, &refs)
        .unwrap()
        .rate_rad_s;
    let core = RpmNotch::<f64, 4, 3>::new(RpmNotchConfig::betaflight(fs)).unwrap();
    let start: [f64; 4] = std::array::from_fn(|m| motors[m][0]);
    let mut s = core.start_at(x[0], &start);
    for i in 0..n {
        let hz: [f64; 4] = std::array::from_fn(|m| motors[m][i]);
        let want = core.step_rpm(&mut s, x[i], &hz);
        // h·PT1(f) against PT1(h·f): the same in exact arithmetic.
        assert!(
            (got[i] - want).abs() < 1e-11,
            "sample {i}: {} vs {want}",
            got[i]
        );
    }
}

#[test]
fn dynamic_notch_follows_a_frequency_step() {
    let fs = 4000.0;
    let spec = parse("dyn-notch:1:100:600:3").unwrap();
    let chain = spec.build_gyro(fs).unwrap();
    let (f1, f2) = (210.0, 430.0);
    let step_at = 12_000; // 3 s
    let n = 24_000;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(15);
    let noise = Normal::new(0.0, 0.02).unwrap();
    // Phase-continuous at the step.
    let mut phase = 0.0;
    let x: Vec<f64> = (0..n)
        .map(|i| {
            let f = if i < step_at { f1 } else { f2 };
            phase += std::f64::consts::TAU * f / fs;
            0.5 * phase.sin() + noise.sample(&mut rng)
        })
        .collect();
    for (end, tone) in [(step_at, f1), (n, f2)] {
        let run = chain.run_with_motors(&x[..end], &[]).unwrap();
        let centre = run.dyn_notch_end_hz[0][0];
        // Betaflight's analysis: samples averaged by ⌊(fs/2)/max_hz⌋ = 3, 72 bins.
        let bin = run.dyn_notch_resolution_hz[0];
        assert!((bin - fs / 3.0 / 72.0).abs() < 1e-12, "{bin}");
        assert!(
            (centre - tone).abs() <= bin,
            "tracked {centre} Hz for {tone} Hz"
        );
        // The last second: the tone's amplitude is |H| of the notch where it stands (the
        // notch has settled: it moves by under 0.1 Hz over that second), and ≥ 20 dB down.
        let from = end - 4000;
        let got = amplitude(&run.rate_rad_s[from..end], tone, fs, from);
        let h = notch::with_q::<f64>(centre, 3.0, fs)
            .unwrap()
            .response(tone)
            .gain;
        assert!(
            (got / 0.5 - h).abs() < 0.01,
            "{tone} Hz: {got} vs 0.5 × {h}"
        );
        let db = 20.0 * (got / 0.5).log10();
        assert!(db <= -20.0, "{tone} Hz attenuated by only {db:.1} dB");
    }
    // Before it found the tone the notch was where Betaflight starts it: mid-range.
    let first = chain.run_with_motors(&x[..1], &[]).unwrap();
    assert!((first.dyn_notch_end_hz[0][0] - 350.0).abs() < 1e-9);
    // The tracking stages have no analytic response of their own: the chain's is the rest.
    let r = parse("dyn-notch+pt1:100").unwrap().build_gyro(fs).unwrap();
    let p = gyroaid_core::pt1::Pt1::<f64>::new(100.0, fs).unwrap();
    assert!((r.response(210.0).h - p.gyro_response(210.0).h).norm() < 1e-15);
}
