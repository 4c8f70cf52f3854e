//! The filter-spec parser: the spellings, canonical printing, errors that name the bad part,
//! and the built chain against the core filters run one after the other (a second route).

use gyroaid_analysis::filter_spec::{FilterSpec, FilterSpecError, Stage};
use gyroaid_core::pt1::Pt1;
use gyroaid_core::{FrequencyResponse, RateFilter, notch};

fn parse(s: &str) -> Result<FilterSpec, FilterSpecError> {
    s.parse()
}

#[test]
fn spellings_parse_and_print_back_canonically() {
    for (given, canonical) in [
        ("butterworth:2:90", "butterworth:2:90"), // the spelling of `gyroaid response`
        ("BW:2:90Hz", "butterworth:2:90"),
        ("pt1:80", "pt1:80"),
        ("pt2:120.5 Hz", "pt2:120.5"),
        ("pt3:200", "pt3:200"),
        ("notch:220:40", "notch:220:40"),
        ("kalman", "kalman"),
        ("bias_aware", "bias-aware"),
        ("optimal", "optimal"),
        ("none", "raw"),
        (" pt1:80 + notch : 220 : 40 ", "pt1:80+notch:220:40"),
        ("butterworth:4:0.5+pt1:1e2", "butterworth:4:0.5+pt1:100"),
    ] {
        let spec = parse(given).unwrap_or_else(|e| panic!("{given}: {e}"));
        assert_eq!(spec.to_string(), canonical, "{given}");
        assert_eq!(parse(canonical).unwrap(), spec, "{canonical} round trip");
    }
    let chain = parse("pt1:80+notch:220:40").unwrap();
    assert_eq!(
        chain.stages(),
        [
            Stage::Pt1 { cutoff_hz: 80.0 },
            Stage::Notch {
                centre_hz: 220.0,
                bandwidth_hz: 40.0
            }
        ]
    );
    assert_eq!(
        chain.summary(),
        "PT1 low-pass, cutoff 80 Hz, then notch at 220 Hz, −3 dB bandwidth 40 Hz"
    );
    assert!(parse("pt1:80+kalman").unwrap().uses_acceleration());
}

#[test]
fn errors_quote_the_spec_and_name_the_bad_part() {
    let message = |s: &str| parse(s).unwrap_err().to_string();
    let cases: [(&str, &[&str]); 9] = [
        (
            "notch:220",
            &["stage 1 \"notch:220\"", "notch:CENTRE_HZ:BANDWIDTH_HZ"],
        ),
        (
            "pt1:80+pt1:-5",
            &["stage 2 \"pt1:-5\"", "cutoff_hz \"-5\"", "positive"],
        ),
        ("butterworth:9:50", &["order \"9\"", "1 to 8"]),
        ("butterworth:2:fast", &["cutoff_hz \"fast\""]),
        (
            "lowpass:50",
            &["unknown filter \"lowpass\"", "butterworth:ORDER:CUTOFF_HZ"],
        ),
        ("pt1:80,notch:220:40", &["`+`, not `,`"]),
        ("pt1:80+", &["stage 2 is empty"]),
        ("", &["stage 1 is empty"]),
        (
            "kalman:3",
            &["stage 1 \"kalman:3\"", "R and Q come from the platform"],
        ),
    ];
    for (spec, parts) in cases {
        let m = message(spec);
        assert!(m.contains(&format!("{spec:?}")), "{spec}: {m}");
        for p in parts {
            assert!(m.contains(p), "{spec}: {m:?} lacks {p:?}");
        }
    }
    assert!(matches!(
        parse("pt1:nan"),
        Err(FilterSpecError::BadValue {
            field: "cutoff_hz",
            ..
        })
    ));
}

#[test]
fn built_chain_is_the_core_filters_in_series() {
    let fs = 1000.0;
    let chain = parse("pt1:80+notch:220:40")
        .unwrap()
        .build_gyro(fs)
        .unwrap();
    let pt1 = Pt1::<f64>::new(80.0, fs).unwrap();
    let notch = notch::design::<f64>(220.0, 40.0, fs).unwrap();
    let x: Vec<f64> = (0..2000)
        .map(|i| {
            let t = i as f64 / fs;
            0.2 + (std::f64::consts::TAU * 220.0 * t).sin() + 0.3 * (7.0 * t).sin()
        })
        .collect();
    let mut gapped = x.clone();
    gapped[700] = f64::NAN;
    let y = chain.run(&gapped);
    let (mut s1, mut s2) = (pt1.start(x[0]), notch.start(x[0]));
    for (i, &v) in gapped.iter().enumerate() {
        let want = notch.step(&mut s2, pt1.step(&mut s1, v, f64::NAN), f64::NAN);
        if i == 700 {
            assert!(y[i].is_nan() && want.is_nan());
        } else {
            assert_eq!(y[i], want, "sample {i}");
        }
    }
    for f in [1.0, 80.0, 219.0, 220.0, 400.0] {
        let (r, a, b) = (chain.response(f), pt1.response(f), notch.response(f));
        assert!((r.h - a.h * b.h).norm() <= 1e-15);
        assert!((r.group_delay_s - a.group_delay_s - b.group_delay_s).abs() <= 1e-15);
    }
    assert!(chain.response(220.0).gain < 1e-12);
    assert_eq!(parse("raw").unwrap().build_gyro(fs).unwrap().run(&x), x);
}

#[test]
fn model_filters_take_an_objective_and_a_lag() {
    use gyroaid_analysis::optimal::Objective;
    assert_eq!(
        parse("optimal:LOS").unwrap().stages(),
        [Stage::Optimal {
            objective: Some(Objective::Los)
        }]
    );
    assert_eq!(
        parse("smoother:40ms").unwrap().stages(),
        [Stage::Smoother { lag_ms: Some(40.0) }]
    );
    assert_eq!(parse("smoother:20").unwrap().to_string(), "smoother:20");
    assert_eq!(parse("optimal:noise").unwrap().to_string(), "optimal:noise");
    for (bad, needle) in [
        ("optimal:speed", "objective"),
        ("smoother:-3", "lag_ms"),
        ("optimal:rate:1", "optimal or optimal:OBJECTIVE"),
    ] {
        let e = parse(bad).unwrap_err().to_string();
        assert!(e.contains(needle), "{bad}: {e}");
    }
    assert!(!parse("optimal").unwrap().uses_acceleration());
    assert!(parse("optimal").unwrap().stages()[0].is_model());
}

#[test]
fn build_refuses_what_it_cannot_run() {
    let why = |s: &str, fs: f64| parse(s).unwrap().build_gyro(fs).unwrap_err().to_string();
    let m = why("pt1:80+notch:600:40", 1000.0);
    assert!(
        m.starts_with("filter notch:600:40:") && m.contains("centre_hz"),
        "{m}"
    );
    assert!(why("pt2:500", 1000.0).contains("Nyquist"));
    assert!(why("optimal", 1000.0).contains("sensor models"));
    assert!(why("pt1:80+smoother:40", 1000.0).contains("not in a chain"));
    assert!(why("kalman", 1000.0).contains("accelerometers"));
}
