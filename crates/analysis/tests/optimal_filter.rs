//! The sensor-aware model filter on the default platform: the targets, analytically.

use gyroaid_analysis::optimal::{Estimator, ModelFilter, Objective, Scenario};
use gyroaid_analysis::platform::Platform;
use gyroaid_core::Axis;
use gyroaid_core::units::DEG_PER_RAD;

#[test]
fn print_table() {
    let p = Platform::paper_default();
    let sc = Scenario::new(&p, Axis::X).unwrap();
    let fs = p.sample_rate_hz;
    let mut ests = vec![
        Estimator::raw(fs),
        Estimator::butterworth(2, 50.0, fs).unwrap(),
        Estimator::paper(&p, Axis::X).unwrap(),
    ];
    for o in [Objective::Rate, Objective::Noise, Objective::Los] {
        let t = std::time::Instant::now();
        let f = ModelFilter::for_objective(&sc, o, None).unwrap();
        eprintln!(
            "{o:?}: {:?} s_a {} in {:?}",
            f.prior,
            f.accel_noise_scale,
            t.elapsed()
        );
        ests.push(f.estimator());
    }
    for e in &ests {
        let m = sc.evaluate(e).unwrap();
        eprintln!(
            "{:50} lvl {:.6} rate {:.5} s2 {:+.4}% {:.4}ms s15 {:+.4}% {:.4}ms |H-1| {:.3}% LOS {:?} fc {:?}",
            m.label,
            m.static_level_rad_s_rt_hz * DEG_PER_RAD,
            m.rate_error_rms_rad_s * DEG_PER_RAD,
            m.sines[0].amplitude_error * 100.0,
            m.sines[0].delay_s * 1e3,
            m.sines[1].amplitude_error * 100.0,
            m.sines[1].delay_s * 1e3,
            m.sines[1].vector_error * 100.0,
            m.los_noise_jitter_urad,
            m.crossover_hz
        );
    }
}

#[test]
fn time_los_eval() {
    let p = Platform::paper_default();
    let sc = Scenario::new(&p, Axis::X).unwrap();
    let f = ModelFilter::for_objective(&sc, Objective::Rate, None).unwrap();
    let e = f.estimator();
    let t = std::time::Instant::now();
    for _ in 0..5 {
        sc.los_noise_jitter_urad(&e).unwrap();
    }
    eprintln!("los eval {:?}", t.elapsed() / 5);
    let t = std::time::Instant::now();
    for _ in 0..10 {
        sc.los_noise_jitter_urad(&e).unwrap();
    }
    eprintln!("los eval cached {:?}", t.elapsed() / 10);
    let t = std::time::Instant::now();
    for _ in 0..10 {
        std::hint::black_box(sc.noise_variance(&e));
    }
    eprintln!("noise fine {:?}", t.elapsed() / 10);
    let t = std::time::Instant::now();
    for _ in 0..100000 {
        std::hint::black_box(e.paths(std::hint::black_box(3.0)));
    }
    eprintln!("paths {:?}", t.elapsed() / 100000);
    let t = std::time::Instant::now();
    for _ in 0..50 {
        std::hint::black_box(ModelFilter::design(&sc.sensors, f.prior, 2.0).unwrap());
    }
    eprintln!("design {:?}", t.elapsed() / 50);
    let t = std::time::Instant::now();
    sc.evaluate(&e).unwrap();
    eprintln!("evaluate {:?}", t.elapsed());
}
