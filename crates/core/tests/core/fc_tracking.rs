//! The tracking notches (dynamic and RPM), the chain and Betaflight's default low-pass pair,
//! against closed forms: the response of the notches where they stand (a sine's steady
//! amplitude through a linear filter is |H|), a zero of the notch at its centre, the product of
//! the stages' responses.

use gyroaid_core::betaflight;
use gyroaid_core::chain::Chain;
use gyroaid_core::dyn_notch::{DynamicNotch, DynamicNotchConfig};
use gyroaid_core::pt1::Pt1;
use gyroaid_core::rpm::{RpmNotch, RpmNotchConfig};
use gyroaid_core::{Error, FrequencyResponse, RateFilter, notch};
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};

/// The amplitude of the `freq_hz` sine in `y` (sampled at `fs`, from sample 0).
fn amplitude(y: &[f64], freq_hz: f64, fs: f64) -> f64 {
    gyroaid_testkit::close::sine_amplitude(y, freq_hz, fs, 0)
}

type BfNotch = DynamicNotch<f64, 72, 3>;

#[test]
fn dynamic_notch_finds_a_tone_and_removes_it() {
    let fs = 8000.0;
    let f = BfNotch::new(DynamicNotchConfig::betaflight(fs)).unwrap();
    assert_eq!(f.decimation(), 6); // ⌊4000/600⌋
    assert!((f.resolution_hz() - 8000.0 / 6.0 / 72.0).abs() < 1e-12);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(15);
    let noise = Normal::new(0.0, 0.01).unwrap();
    let tone_hz = 237.0;
    let n = 16000;
    let x: Vec<f64> = (0..n)
        .map(|i| (std::f64::consts::TAU * tone_hz * i as f64 / fs).sin() + noise.sample(&mut rng))
        .collect();
    let mut s = f.start(0.0);
    let y: Vec<f64> = x.iter().map(|&v| f.step(&mut s, v, f64::NAN)).collect();
    let nearest = s
        .centres_hz()
        .iter()
        .map(|c| (c - tone_hz).abs())
        .fold(f64::INFINITY, f64::min);
    // Parabolic interpolation on Hann-windowed bins of 18.5 Hz: within a quarter bin.
    assert!(
        nearest < f.resolution_hz() / 4.0,
        "centres {:?}",
        s.centres_hz()
    );
    // The last second: the tone's amplitude is |H| of the notches where they stand.
    let tail = &y[n - 8000..];
    let h = f.response_in(&s, tone_hz).gain;
    let got = amplitude(tail, tone_hz, fs);
    assert!(h < 0.1, "notch gain {h} at the tone");
    assert!((got - h).abs() < 0.01, "amplitude {got} vs |H| {h}");
}

#[test]
fn dynamic_notch_follows_a_frequency_step_in_f32() {
    let fs = 4000.0;
    let f = DynamicNotch::<f32, 72, 2>::new(DynamicNotchConfig::betaflight(fs)).unwrap();
    let mut s = f.start(0.0);
    let tone = |f_hz: f64, i: usize| (std::f64::consts::TAU * f_hz * i as f64 / fs).sin() as f32;
    for i in 0..4000 {
        f.step(&mut s, tone(180.0, i), f32::NAN);
    }
    assert!(
        s.centres_hz()
            .iter()
            .any(|c| (f64::from(*c) - 180.0).abs() < 6.0)
    );
    for i in 4000..8000 {
        f.step(&mut s, tone(420.0, i), f32::NAN);
    }
    let c = s.centres_hz();
    assert!(
        c.iter().any(|c| (f64::from(*c) - 420.0).abs() < 6.0),
        "centres {c:?} after the step to 420 Hz"
    );
    // A missing sample: NaN out, the state untouched.
    let before = s;
    assert!(f.step(&mut s, f32::NAN, 0.0).is_nan());
    assert_eq!(before, s);
}

#[test]
fn dynamic_notch_passes_a_constant_rate_and_names_bad_parameters() {
    let f = BfNotch::new(DynamicNotchConfig::betaflight(2000.0)).unwrap();
    let mut s = f.start(0.3);
    for _ in 0..5000 {
        let y = f.step(&mut s, 0.3, f64::NAN);
        assert!((y - 0.3).abs() < 1e-12, "{y}");
    }
    let bad = |c: DynamicNotchConfig| match BfNotch::new(c).unwrap_err() {
        Error::OutOfRange { parameter, .. } | Error::NotPositive { parameter, .. } => parameter,
        e => panic!("{e:?}"),
    };
    let base = DynamicNotchConfig::betaflight(8000.0);
    assert_eq!(
        bad(DynamicNotchConfig {
            max_hz: 4000.0,
            ..base
        }),
        "max_hz"
    );
    assert_eq!(
        bad(DynamicNotchConfig {
            min_hz: 700.0,
            ..base
        }),
        "min_hz"
    );
    assert_eq!(bad(DynamicNotchConfig { q: 0.0, ..base }), "q");
    assert_eq!(
        bad(DynamicNotchConfig {
            min_hz: 580.0,
            ..base
        }),
        "max_hz"
    ); // under 3 bins
    assert!(matches!(
        DynamicNotch::<f32, 4, 1>::new(base),
        Err(Error::OutOfRange {
            parameter: "WINDOW",
            ..
        })
    ));
}

#[test]
fn rpm_notches_remove_the_harmonics_and_fade() {
    let fs = 4000.0;
    let config = RpmNotchConfig {
        motor_lpf_hz: None,
        ..RpmNotchConfig::betaflight(fs)
    };
    let f = RpmNotch::<f64, 1, 3>::new(config).unwrap();
    let motor = 160.0;
    let n = 8000;
    let x: Vec<f64> = (0..n)
        .map(|i| {
            let t = i as f64 / fs;
            (1..=3)
                .map(|h| (std::f64::consts::TAU * motor * h as f64 * t).sin())
                .sum::<f64>()
        })
        .collect();
    let mut s = f.start(0.0);
    let y: Vec<f64> = x.iter().map(|&v| f.step_rpm(&mut s, v, &[motor])).collect();
    assert_eq!(s.weights()[0], [1.0, 1.0, 1.0]);
    // The same notches built statically, run on the same input: the same output.
    let statics: Vec<_> = (1..=3)
        .map(|h| notch::with_q::<f64>(motor * h as f64, 5.0, fs).unwrap())
        .collect();
    let mut states: Vec<_> = statics.iter().map(|n| n.start(0.0)).collect();
    for (i, &v) in x.iter().enumerate() {
        let mut w = v;
        for (n, st) in statics.iter().zip(states.iter_mut()) {
            w = n.step(st, w, f64::NAN);
        }
        assert!((w - y[i]).abs() < 1e-9, "sample {i}: {w} vs {}", y[i]);
    }
    for h in 1..=3 {
        let fh = motor * h as f64;
        assert!(f.response_in(&s, fh).gain < 1e-9);
        assert!(amplitude(&y[n - 4000..], fh, fs) < 1e-3, "harmonic {h}");
    }

    // 120 Hz: the first harmonic 20 Hz into the 50 Hz fade, weight 0.4; the gain there is
    // 0.6 times the other two notches' gain at 120 Hz.
    let mut s = f.start(0.0);
    let slow = 120.0;
    let x: Vec<f64> = (0..n)
        .map(|i| (std::f64::consts::TAU * slow * i as f64 / fs).sin())
        .collect();
    let y: Vec<f64> = x.iter().map(|&v| f.step_rpm(&mut s, v, &[slow])).collect();
    assert!((s.weights()[0][0] - 0.4).abs() < 1e-12);
    let others: f64 = (2..=3)
        .map(|h| {
            notch::with_q::<f64>(slow * h as f64, 5.0, fs)
                .unwrap()
                .response(slow)
                .gain
        })
        .product();
    let h = f.response_in(&s, slow).gain;
    assert!((h - 0.6 * others).abs() < 1e-9, "{h} vs {}", 0.6 * others);
    assert!((amplitude(&y[n - 4000..], slow, fs) - h).abs() < 1e-6);

    // Above 0.48 fs a harmonic is off; a missing motor frequency holds the notches.
    let mut s = f.start(0.0);
    f.step_rpm(&mut s, 0.0, &[700.0]);
    assert_eq!(s.weights()[0], [1.0, 1.0, 0.0]);
    let before = *s.weights();
    f.step_rpm(&mut s, 0.0, &[f64::NAN]);
    assert_eq!(*s.weights(), before);
    assert_eq!(s.motor_hz()[0], 700.0);
    assert!(f.step_rpm(&mut s, f64::NAN, &[700.0]).is_nan());
    // Through the trait, at rest: every notch off, the gain 1.
    assert!((f.gyro_response(300.0).gain - 1.0).abs() < 1e-15);
}

#[test]
fn rpm_motor_lowpass_and_bad_parameters() {
    let fs = 8000.0;
    let f = RpmNotch::<f32, 4, 3>::new(RpmNotchConfig::betaflight(fs)).unwrap();
    let mut s = f.start(0.0);
    // A step of the motor frequency through the 150 Hz PT1: 1 − (1 − k)^n after n samples.
    let omega = std::f64::consts::TAU * 150.0 / fs;
    let k = omega / (omega + 1.0);
    for _ in 0..10 {
        f.step_rpm(&mut s, 0.0, &[200.0; 4]);
    }
    let expected = 200.0 * (1.0 - (1.0 - k).powi(10));
    assert!((f64::from(s.motor_hz()[0]) - expected).abs() < 1e-3);
    let bad = |c: RpmNotchConfig| match RpmNotch::<f64, 4, 3>::new(c).unwrap_err() {
        Error::OutOfRange { parameter, .. }
        | Error::NotPositive { parameter, .. }
        | Error::Negative { parameter, .. } => parameter,
        e => panic!("{e:?}"),
    };
    let base = RpmNotchConfig::betaflight(fs);
    assert_eq!(bad(RpmNotchConfig { q: -1.0, ..base }), "q");
    assert_eq!(
        bad(RpmNotchConfig {
            min_hz: 4000.0,
            ..base
        }),
        "min_hz"
    );
    assert_eq!(
        bad(RpmNotchConfig {
            fade_range_hz: -1.0,
            ..base
        }),
        "fade_range_hz"
    );
    assert_eq!(
        bad(RpmNotchConfig {
            motor_lpf_hz: Some(0.0),
            ..base
        }),
        "motor_lpf_hz"
    );
    assert!(matches!(
        RpmNotch::<f64, 9, 3>::new(base),
        Err(Error::OutOfRange {
            parameter: "MOTORS",
            ..
        })
    ));
}

#[test]
fn betaflight_lowpass_is_the_two_pt1_in_series() {
    let fs = 8000.0;
    let chain = betaflight::gyro_lowpass::<f64>(fs).unwrap();
    let (a, b) = (
        Pt1::<f64>::new(250.0, fs).unwrap(),
        Pt1::<f64>::new(500.0, fs).unwrap(),
    );
    for f in [1.0, 50.0, 250.0, 500.0, 1000.0, 3900.0] {
        let (r, ra, rb) = (chain.gyro_response(f), a.response(f), b.response(f));
        let h = ra.h * rb.h;
        assert!((r.h - h).norm() <= 1e-15 * h.norm().max(1e-300));
        assert!((r.group_delay_s - ra.group_delay_s - rb.group_delay_s).abs() < 1e-18);
    }
    let (mut s, mut sa, mut sb) = (chain.start(0.1), a.start(0.1), b.start(0.1));
    for i in 0..1000 {
        let x = ((i * 7919) % 101) as f64 / 100.0;
        let want = b.step(&mut sb, a.step(&mut sa, x, 0.0), 0.0);
        assert_eq!(chain.step(&mut s, x, 0.0), want);
    }
    assert!(chain.crossover_hz().is_none() && !chain.uses_acceleration());
    assert!(betaflight::gyro_lowpass::<f32>(1000.0).is_err()); // 500 Hz at Nyquist
    assert!(matches!(
        Chain::new(a, Pt1::<f64>::new(100.0, 4000.0).unwrap()),
        Err(Error::OutOfRange {
            parameter: "sample_rate_hz",
            ..
        })
    ));
}
