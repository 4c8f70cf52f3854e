//! The model filter on simulated logs: the simulator's sensors (`gyroaid_analysis::sim`,
//! exact discretization of the bandwidths, noise inside or after them, flicker bias) driven by
//! the paper's static test, its sines and the random motion M1; the analytic metrics of
//! `optimal::metrics` must come out of the logs within their statistical scatter, and the
//! issue's targets must hold on them.
//!
//! Tolerances: RMS values over 120 s of 800 Hz samples scatter by about 1.5 % (the error's
//! correlation time is a few tens of ms): 5 %. Ratios of two filters on the same log share
//! the realization. Sines of 30 °/s: least-squares fits over 20 s, within four standard errors
//! of the fit over eight segments (at 2 Hz the integrated accelerometer noise leaves 4 µs).

use std::sync::Arc;

use gyroaid_analysis::delay::delay_at;
use gyroaid_analysis::optimal::filter::{ModelFilter, Objective};
use gyroaid_analysis::optimal::identify::{Channel, ModelOrder, estimate_bandwidth};
use gyroaid_analysis::optimal::metrics::{Estimator, Scenario};
use gyroaid_analysis::optimal::model::RateSpectrum;
use gyroaid_analysis::optimal::optimum::rate_optimum;
use gyroaid_analysis::optimal::smoother::FixedLagSmoother;
use gyroaid_analysis::platform::{Platform, PlatformFile, ResponseKind};
use gyroaid_analysis::progress::NoProgress;
use gyroaid_analysis::rate_filter::{angular_acceleration, spec_noise};
use gyroaid_analysis::sim::motion::{Motion, Waveform};
use gyroaid_analysis::sim::{SimOptions, SimOutput, simulate};
use gyroaid_core::Axis;
use gyroaid_core::kalman::{RateKalmanConfig, SteadyRateState, SteadyStateRate};
use gyroaid_core::units::RAD_PER_DEG;

const FS: f64 = 800.0;
/// Samples left out at the start (filter and motion transients), 5 s.
const SKIP: usize = 4000;

fn sim(p: &Platform, m: &Motion, duration_s: f64, seed: u64) -> SimOutput {
    let opts = SimOptions {
        duration_s,
        seed,
        accel_truth: false,
    };
    simulate(p, m, &opts, &NoProgress).unwrap()
}

/// `(gyro_x, α_x, rate_true_x)`.
fn channels(p: &Platform, out: &SimOutput) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let acc: Vec<&[f64]> = out
        .accelerometers
        .iter()
        .map(|c| c.values.as_slice())
        .collect();
    let gyros: Vec<(Axis, &[f64])> = p
        .gyros
        .iter()
        .zip(&out.gyros)
        .map(|(g, c)| (g.axis, c.values.as_slice()))
        .collect();
    let alpha = angular_acceleration(p, &acc, &gyros).unwrap();
    let ax = alpha.into_iter().find(|(a, _)| *a == Axis::X).unwrap().1;
    let truth = out
        .rate_true_rad_s
        .iter()
        .find(|c| c.axis == Axis::X)
        .unwrap()
        .values
        .clone();
    (out.gyros[0].values.clone(), ax, truth)
}

fn paper_run(p: &Platform, gyro: &[f64], alpha: &[f64]) -> Vec<f64> {
    let n = spec_noise(p).unwrap()[0];
    let f = SteadyStateRate::<f64>::new(RateKalmanConfig::physical(
        1.0 / FS,
        n.r_rad2_s2,
        n.q_rad2_s4,
    ))
    .unwrap();
    let mut s = SteadyRateState { x: gyro[0] };
    gyro.iter()
        .zip(alpha)
        .map(|(&g, &a)| f.step(&mut s, g, a))
        .collect()
}

fn rms(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len() as f64;
    (a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>() / n).sqrt()
}

fn rms_about_mean(a: &[f64]) -> f64 {
    let m = a.iter().sum::<f64>() / a.len() as f64;
    (a.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / a.len() as f64).sqrt()
}

fn within(got: f64, want: f64, tol: f64, what: &str) {
    assert!(
        (got / want - 1.0).abs() <= tol,
        "{what}: simulated {got:e}, analytic {want:e}"
    );
}

#[test]
fn static_level_from_a_simulated_static_log() {
    let p = Platform::paper_default();
    let sc = Scenario::new(&p, Axis::X).unwrap();
    let f = ModelFilter::for_objective(&sc, Objective::Rate, None).unwrap();
    // 480 s: the two filters' levels differ by 0.8 %, and on 120 s records their ratio
    // scatters by about 1 % from seed to seed.
    let out = sim(&p, &Motion::stationary(), 480.0, 3);
    let (g, a, _) = channels(&p, &out);
    let model = f.run(&g, Some(&a)).unwrap();
    let paper = paper_run(&p, &g, &a);
    let level = |x: &[f64]| rms_about_mean(&x[SKIP..]) / (0.5 * FS).sqrt();
    let (lm, lp) = (level(&model), level(&paper));
    within(
        lm,
        sc.evaluate(&f.estimator())
            .unwrap()
            .static_level_rad_s_rt_hz,
        0.05,
        "model filter level",
    );
    within(
        lp,
        sc.evaluate(&Estimator::paper(&p, Axis::X).unwrap())
            .unwrap()
            .static_level_rad_s_rt_hz,
        0.05,
        "paper level",
    );
    eprintln!(
        "static log: model {:.6}, paper {:.6} °/s/√Hz",
        lm / RAD_PER_DEG,
        lp / RAD_PER_DEG
    );
    // The target on the same log: static level within 1.02 × the paper filter's.
    assert!(lm <= 1.02 * lp, "{lm:e} vs paper {lp:e}");
}

fn m1_motion() -> Motion {
    let table = RateSpectrum::m1().psd_table(FS, 400);
    let mut m = Motion::stationary();
    m.rate_rad_s[0] = Waveform::Random { psd: table.clone() };
    m.rate_rad_s[1] = Waveform::Random { psd: table };
    m
}

#[test]
fn rate_error_under_m1_from_a_simulated_log() {
    let p = Platform::paper_default();
    let sc = Scenario::new(&p, Axis::X).unwrap();
    let out = sim(&p, &m1_motion(), 120.0, 5);
    let (g, a, truth) = channels(&p, &out);
    // The realized motion: 0.447 °/s RMS.
    within(
        rms_about_mean(&truth[SKIP..]),
        RateSpectrum::m1().rms_rad_s(),
        0.08,
        "M1 RMS",
    );
    let rate = ModelFilter::for_objective(&sc, Objective::Rate, None).unwrap();
    let opt = rate_optimum(&sc).unwrap();
    let smoother = FixedLagSmoother::new(&rate, 32).unwrap();
    let err = |x: &[f64]| rms(&x[SKIP..], &truth[SKIP..]);
    let e_model = err(&rate.run(&g, Some(&a)).unwrap());
    let e_opt = err(&opt.filter.run(&g, Some(&a)).unwrap());
    let e_smooth = err(&smoother.run(&g, Some(&a)).unwrap());
    let e_paper = err(&paper_run(&p, &g, &a));
    let analytic = |e: &Estimator| sc.evaluate(e).unwrap().rate_error_rms_rad_s;
    within(e_model, analytic(&rate.estimator()), 0.05, "model filter");
    within(e_opt, opt.rate_error_rms_rad_s, 0.05, "optimum");
    within(
        e_smooth,
        analytic(&Estimator::smoother("s", Arc::new(smoother.clone()), FS)),
        0.05,
        "smoother",
    );
    within(
        e_paper,
        analytic(&Estimator::paper(&p, Axis::X).unwrap()),
        0.05,
        "paper",
    );
    eprintln!(
        "M1 log, rate error °/s: model {:.5}, optimum {:.5}, smoother 40 ms {:.5}, paper {:.5}",
        e_model / RAD_PER_DEG,
        e_opt / RAD_PER_DEG,
        e_smooth / RAD_PER_DEG,
        e_paper / RAD_PER_DEG
    );
    // The targets on the same log: ≤ 1.05 × the optimum; the smoother ≤ 0.018 °/s at 40 ms.
    assert!(e_model <= 1.05 * e_opt, "{e_model:e} vs optimum {e_opt:e}");
    assert!(e_smooth <= 0.018 * RAD_PER_DEG * 1.05, "{e_smooth:e}");
    assert!(e_model < 0.6 * e_paper);
}

#[test]
fn sines_from_simulated_logs() {
    let p = Platform::paper_default();
    let sc = Scenario::new(&p, Axis::X).unwrap();
    let rate = ModelFilter::for_objective(&sc, Objective::Rate, None).unwrap();
    let e = rate.estimator();
    for f in [2.0, 15.0] {
        let amp = 30.0 * RAD_PER_DEG;
        let out = sim(&p, &Motion::sine_rate(&[Axis::X], amp, f), 25.0, 7);
        let (g, a, truth) = channels(&p, &out);
        let y = rate.run(&g, Some(&a)).unwrap();
        let d = delay_at(&truth[SKIP..], &y[SKIP..], FS, f, 8).unwrap();
        let want = sc
            .evaluate(&e)
            .unwrap()
            .sines
            .into_iter()
            .find(|s| s.freq_hz == f)
            .unwrap();
        eprintln!(
            "{f} Hz log: amplitude {:+.4} % ± {:.4}, delay {:+.2} ± {:.2} µs",
            (d.gain - 1.0) * 100.0,
            d.gain_std_error * 100.0,
            d.delay_s * 1e6,
            d.delay_std_error_s * 1e6
        );
        // Within four standard errors of the fit over its segments (noise and flicker bias).
        let (tg, td) = (
            4.0 * d.gain_std_error + 1e-5,
            4.0 * d.delay_std_error_s + 1e-7,
        );
        assert!(
            (d.gain - 1.0 - want.amplitude_error).abs() < tg,
            "{f} Hz: {d:?} vs {want:?}"
        );
        assert!(
            (d.delay_s - want.delay_s).abs() < td,
            "{f} Hz: {d:?} vs {want:?}"
        );
        assert!(
            td < 3e-5 && tg < 5e-4,
            "{f} Hz: the fit resolves the targets: {d:?}"
        );
        assert!(
            (d.gain - 1.0).abs() <= 0.005 && d.delay_s.abs() <= 1e-4,
            "{f} Hz: {d:?}"
        );
    }
}

/// The default platform without accelerometers: a single-IMU log.
fn gyro_only() -> Platform {
    let mut f = PlatformFile::paper_default();
    f.accelerometer.clear();
    f.filter.kind = Some(gyroaid_analysis::platform::FilterKind::Butterworth);
    Platform::from_file(&f).unwrap()
}

#[test]
fn gyro_only_filter_runs_on_a_single_imu_log() {
    let p = gyro_only();
    let sc = Scenario::new(&p, Axis::X).unwrap();
    let f = ModelFilter::for_objective(&sc, Objective::Rate, Some(1000.0 * RAD_PER_DEG)).unwrap();
    assert_eq!(
        (f.states(), f.measurements(), f.multiply_adds_per_sample()),
        (3, 1, 12)
    );
    let out = sim(&p, &m1_motion(), 120.0, 9);
    let g = out.gyros[0].values.clone();
    let truth = out.rate_true_rad_s[0].values.clone();
    let y = f.run(&g, None).unwrap();
    let e = rms(&y[SKIP..], &truth[SKIP..]);
    within(
        e,
        sc.evaluate(&f.estimator()).unwrap().rate_error_rms_rad_s,
        0.05,
        "gyro-only model filter",
    );
    // It undoes the gyro's lag: better than the raw gyro under M1.
    assert!(e < rms(&g[SKIP..], &truth[SKIP..]));
}

#[test]
fn missing_samples_do_not_derail_the_filter() {
    let p = Platform::paper_default();
    let sc = Scenario::new(&p, Axis::X).unwrap();
    let rate = ModelFilter::for_objective(&sc, Objective::Rate, None).unwrap();
    let out = sim(&p, &m1_motion(), 30.0, 11);
    let (mut g, mut a, truth) = channels(&p, &out);
    let clean = rms(&rate.run(&g, Some(&a)).unwrap()[SKIP..], &truth[SKIP..]);
    // One gyro sample in 50 missing, one acceleration in 70, both at times.
    for k in (SKIP..g.len()).step_by(50) {
        g[k] = f64::NAN;
    }
    for k in (SKIP..a.len()).step_by(70) {
        a[k] = f64::NAN;
    }
    let y = rate.run(&g, Some(&a)).unwrap();
    assert!(y.iter().all(|v| v.is_finite()));
    let gappy = rms(&y[SKIP..], &truth[SKIP..]);
    assert!(gappy < 1.1 * clean, "{gappy:e} vs {clean:e}");
}

#[test]
fn bandwidths_from_a_log_with_known_excitation() {
    // A rate table drives the platform with broadband motion (flat to 300 Hz); the gyro's and
    // the accelerometer channel's bandwidths come back from the log with the table's rate.
    let mut pf = PlatformFile::paper_default();
    pf.gyro[0].bandwidth_hz = Some(80.0);
    pf.gyro[0].response = Some(ResponseKind::SecondOrder);
    pf.gyro[0].damping = Some(0.5);
    let p = Platform::from_file(&pf).unwrap();
    let mut m = Motion::stationary();
    let s0 = (1.0 * RAD_PER_DEG).powi(2);
    m.rate_rad_s[0] = Waveform::Random {
        psd: vec![(1.0, s0), (300.0, s0)],
    };
    let out = sim(&p, &m, 60.0, 13);
    let (g, a, truth) = channels(&p, &out);
    let fit = estimate_bandwidth(Channel::Gyro, &g, Some(&truth), FS, ModelOrder::Second).unwrap();
    assert!(
        (fit.response.bandwidth_hz / 80.0 - 1.0).abs() < 0.02,
        "{fit:?}"
    );
    assert!(
        (fit.response.damping.unwrap() / 0.5 - 1.0).abs() < 0.05,
        "{fit:?}"
    );
    assert!((fit.gain - 1.0).abs() < 0.01, "{fit:?}");
    let fit = estimate_bandwidth(
        Channel::AngularAcceleration,
        &a,
        Some(&truth),
        FS,
        ModelOrder::First,
    )
    .unwrap();
    assert!(
        (fit.response.bandwidth_hz / 100.0 - 1.0).abs() < 0.03,
        "{fit:?}"
    );
    // Without the table's rate it says why it cannot.
    let e = estimate_bandwidth(Channel::Gyro, &g, None, FS, ModelOrder::First).unwrap_err();
    assert!(e.to_string().contains("known excitation"), "{e}");
}
