//! The stabilization loop: analytic margins and jitter against the simulated loop, and the
//! orderings of the Fig. 10 comparison. Every simulation is deterministic (seeded).

use gyroaid_analysis::stabilize::{
    FilterCase, GimbalAxis, LoopAnalysis, Sources, StabilizeConfig, StabilizeError, base_tones,
    measure_open_loop, simulate, simulate_jitter,
};
use gyroaid_core::Axis;

fn cases() -> Vec<FilterCase> {
    FilterCase::fig10()
}

fn analyses(cfg: &StabilizeConfig, case: &FilterCase) -> Vec<LoopAnalysis> {
    cfg.axes
        .iter()
        .map(|&a| LoopAnalysis::new(cfg, case, a).unwrap())
        .collect()
}

/// The tolerance: measured crossover within 5 %, phase margin within 3°. The model is
/// exact for the sampled loop (pulse transfer functions), so the agreement is far better; the
/// tighter bounds (1 %, 1°, 0.5 dB) catch a model that is merely close.
#[test]
fn measured_margins_agree_with_analytic() {
    let cfg = StabilizeConfig::paper_default();
    for case in cases() {
        let an = analyses(&cfg, &case);
        let mut scales = vec![vec![1.0; an.len()]];
        scales.push(
            an.iter()
                .map(|a| a.max_scale_for_phase_margin(45.0).unwrap())
                .collect(),
        );
        for s in scales {
            let measured = measure_open_loop(&cfg, &case, &s, &an).unwrap();
            for ((a, m), &g) in an.iter().zip(&measured).zip(&s) {
                let p = a.margins(g).unwrap();
                let rel = (m.crossover_hz / p.crossover_hz - 1.0).abs();
                let dpm = (m.phase_margin_deg - p.phase_margin_deg).abs();
                println!(
                    "{:<44} g={g:.3}: fc {:.3}/{:.3} Hz, PM {:.2}/{:.2}°, GM {:?}/{:?}",
                    case.label,
                    m.crossover_hz,
                    p.crossover_hz,
                    m.phase_margin_deg,
                    p.phase_margin_deg,
                    m.gain_margin_db,
                    p.gain_margin_db
                );
                assert!(rel < 0.05 && dpm < 3.0, "{}: issue tolerance", case.label);
                assert!(rel < 0.01 && dpm < 1.0, "{}: model tolerance", case.label);
                if let (Some(gm), Some(gp)) = (m.gain_margin_db, p.gain_margin_db) {
                    assert!((gm - gp).abs() < 0.5, "{}: GM {gm} vs {gp}", case.label);
                }
                // Point by point: the sensor models interpolate the payload's motion
                // quadratically within a sample while the command steps at the sample
                // instants (a kink in the angular acceleration), an error that grows with
                // frequency: about 0.2° at the crossover, 1° near 95 Hz for the Kalman filter.
                for pt in &m.points {
                    assert!(
                        (pt.measured_gain_db - pt.analytic_gain_db).abs() < 0.2
                            && (pt.measured_phase_deg - pt.analytic_phase_deg).abs() < 2.0,
                        "{}: {pt:?}",
                        case.label
                    );
                }
            }
        }
    }
}

/// Predicted jitter (transfer functions × spectra) against the simulated loop. Noise: 60 s of a
/// signal whose power sits mostly in 1–15 Hz has a few hundred independent cycles, so its RMS
/// scatters by about 4 %; 10 % is 2.5 of those. Disturbance: the realized spectrum has fixed
/// amplitudes, so only the model matters: 3 %. The total of a run with both sources is the
/// quadrature sum within the noise's scatter (the loop is linear).
#[test]
fn predicted_jitter_matches_simulation() {
    let cfg = StabilizeConfig::paper_default();
    for case in [&cases()[0], &cases()[2], &cases()[3]] {
        let an = analyses(&cfg, case);
        let sim = simulate_jitter(&cfg, case, &[1.0, 1.0]).unwrap();
        for ((a, j), &axis) in an.iter().zip(&sim).zip(&cfg.axes) {
            let n = a.noise_jitter_rms_urad(1.0);
            let d = a.disturbance_jitter_rms_urad(1.0, &base_tones(&cfg, axis));
            println!(
                "{} {axis}: noise {n:.2}/{:.2}, disturbance {d:.2}/{:.2}, total {:.2}",
                case.label,
                j.noise_jitter_rms_urad,
                j.disturbance_jitter_rms_urad,
                j.total_jitter_rms_urad
            );
            assert!(
                (j.noise_jitter_rms_urad / n - 1.0).abs() < 0.10,
                "{}",
                case.label
            );
            assert!(
                (j.disturbance_jitter_rms_urad / d - 1.0).abs() < 0.03,
                "{}",
                case.label
            );
            let quad = j.noise_jitter_rms_urad.hypot(j.disturbance_jitter_rms_urad);
            assert!(
                (j.total_jitter_rms_urad / quad - 1.0).abs() < 0.08,
                "{}",
                case.label
            );
        }
    }
}

/// Paper Fig. 10 at the same loop gain. A better accelerometer lowers the noise-driven jitter
/// below both the raw gyro and the CF-1 Kalman filter. The CF-1 Kalman filter lowers the
/// jitter above its own crossover (about 3.7 Hz): with the jitter band above it (10 Hz high-pass)
/// the full ordering raw > Kalman CF-1 > Kalman better holds. With the default 1 Hz band it does
/// not: below its crossover the filter passes the gyro and adds the integrated accelerometer
/// noise (the complementary filter's low-frequency noise is `N_g² + N_α²/ω_K²`), and the LOS
/// angle weights low frequencies by 1/f². That finding is asserted too, so a change that flips
/// it is noticed (docs/stabilization.md discusses it).
#[test]
fn fig10_ordering_at_the_same_gain() {
    let mut cfg = StabilizeConfig::paper_default();
    let c = cases();
    let noise = |cfg: &StabilizeConfig, case: &FilterCase| -> (f64, f64) {
        let pred = LoopAnalysis::new(cfg, case, Axis::X)
            .unwrap()
            .noise_jitter_rms_urad(1.0);
        let tr = simulate(
            cfg,
            case,
            &[1.0, 1.0],
            Sources {
                sensor_noise: true,
                base_motion: false,
            },
            &[],
            cfg.duration_s,
        )
        .unwrap();
        let sim = gyroaid_analysis::stabilize::jitter_rms_urad(cfg, &tr.axes[0]).unwrap();
        (pred, sim)
    };
    for hp in [1.0, 10.0] {
        cfg.jitter_highpass_hz = hp;
        let raw = noise(&cfg, &c[0]);
        let cf1 = noise(&cfg, &c[2]);
        let better = noise(&cfg, &c[3]);
        println!(
            "HP {hp} Hz: raw {raw:?}, Kalman CF-1 {cf1:?}, better {better:?} (pred, sim) µrad"
        );
        for (r, k, b) in [(raw.0, cf1.0, better.0), (raw.1, cf1.1, better.1)] {
            assert!(b < 0.7 * r && b < 0.7 * k);
            if hp >= 10.0 {
                assert!(k < 0.8 * r, "Kalman CF-1 {k} vs raw {r} above 10 Hz");
            } else {
                assert!(k > r, "the documented low-frequency excess: {k} vs {r}");
            }
        }
    }
}

/// At equal phase margin (45°) the Kalman filter's small lag allows a far higher crossover than
/// the Butterworth filter's, and the disturbance-driven jitter falls with it (predicted and
/// simulated).
#[test]
fn kalman_allows_higher_crossover_at_equal_phase_margin() {
    let cfg = StabilizeConfig::paper_default();
    let c = cases();
    let at_max = |case: &FilterCase| {
        let an = LoopAnalysis::new(&cfg, case, Axis::X).unwrap();
        let g = an.max_scale_for_phase_margin(45.0).unwrap();
        let m = an.margins(g).unwrap();
        assert!((m.phase_margin_deg - 45.0).abs() < 0.01 && m.stable);
        let pred = an.disturbance_jitter_rms_urad(g, &base_tones(&cfg, Axis::X));
        let sim = simulate_jitter(&cfg, case, &[g, g]).unwrap()[0].disturbance_jitter_rms_urad;
        (m.crossover_hz, pred, sim)
    };
    let bw = at_max(&c[1]);
    let kf = at_max(&c[2]);
    let raw = at_max(&c[0]);
    println!("45° PM: Butterworth {bw:?}, raw {raw:?}, Kalman {kf:?} (fc Hz, pred, sim µrad)");
    assert!(kf.0 > 2.0 * bw.0 && kf.0 > raw.0 && raw.0 > bw.0);
    assert!(kf.1 < 0.5 * bw.1 && kf.2 < 0.5 * bw.2);
    assert!(kf.1 < raw.1 && raw.1 < bw.1);
}

#[test]
fn runs_are_deterministic() {
    let mut cfg = StabilizeConfig::paper_default();
    cfg.duration_s = 3.0;
    let all = Sources {
        sensor_noise: true,
        base_motion: true,
    };
    let case = &cases()[2];
    let a = simulate(&cfg, case, &[1.0, 1.0], all, &[], 3.0).unwrap();
    let b = simulate(&cfg, case, &[1.0, 1.0], all, &[], 3.0).unwrap();
    assert_eq!(a, b);
    cfg.seed = 2;
    let c = simulate(&cfg, case, &[1.0, 1.0], all, &[], 3.0).unwrap();
    assert_ne!(a.axes[0].los_rad, c.axes[0].los_rad);
}

#[test]
fn bad_parameters_are_named() {
    let mut cfg = StabilizeConfig::paper_default();
    cfg.gimbal = GimbalAxis {
        inertia_kg_m2: -1.0,
        ..GimbalAxis::small_eo_pod()
    };
    match LoopAnalysis::new(&cfg, &cases()[0], Axis::X) {
        Err(StabilizeError::OutOfRange { parameter, .. }) => assert_eq!(parameter, "inertia_kg_m2"),
        other => panic!("{other:?}"),
    }
    let mut cfg = StabilizeConfig::paper_default();
    cfg.axes = vec![Axis::Z];
    assert!(matches!(
        LoopAnalysis::new(&cfg, &cases()[0], Axis::Z),
        Err(StabilizeError::AxisNotOnPlatform { axis: Axis::Z })
    ));
    let mut cfg = StabilizeConfig::paper_default();
    cfg.gimbal.coulomb_friction_n_m = 1.0;
    cfg.gimbal.coulomb_smoothing_rad_s = 1e-6;
    match cfg.validate() {
        Err(StabilizeError::OutOfRange { parameter, .. }) => {
            assert_eq!(parameter, "coulomb_smoothing_rad_s")
        }
        other => panic!("{other:?}"),
    }
}

/// The model's position loop and lead against the simulation: an outer loop at 2 Hz
/// (`K_θ = 4π /s`) and a lead 20–60 Hz on the Kalman loop; jitter within the tolerances above,
/// margins of the (lead-compensated) rate loop within 1 % and 1°.
#[test]
fn position_loop_and_lead_match_simulation() {
    use gyroaid_analysis::stabilize::Lead;
    let mut cfg = StabilizeConfig::paper_default();
    cfg.controller.position_gain_per_s = Some(4.0 * std::f64::consts::PI);
    cfg.controller.lead = Some(Lead {
        zero_hz: 20.0,
        pole_hz: 60.0,
    });
    let case = &cases()[2];
    let an = analyses(&cfg, case);
    let sim = simulate_jitter(&cfg, case, &[1.0, 1.0]).unwrap();
    let a = &an[0];
    let n = a.noise_jitter_rms_urad(1.0);
    let d = a.disturbance_jitter_rms_urad(1.0, &base_tones(&cfg, Axis::X));
    println!(
        "position loop + lead: noise {n:.2}/{:.2}, disturbance {d:.2}/{:.2}",
        sim[0].noise_jitter_rms_urad, sim[0].disturbance_jitter_rms_urad
    );
    assert!((sim[0].noise_jitter_rms_urad / n - 1.0).abs() < 0.10);
    assert!((sim[0].disturbance_jitter_rms_urad / d - 1.0).abs() < 0.03);
    let m = measure_open_loop(&cfg, case, &[1.0, 1.0], &an).unwrap();
    let p = a.margins(1.0).unwrap();
    println!(
        "lead: fc {:.3}/{:.3}, PM {:.2}/{:.2}",
        m[0].crossover_hz, p.crossover_hz, m[0].phase_margin_deg, p.phase_margin_deg
    );
    assert!((m[0].crossover_hz / p.crossover_hz - 1.0).abs() < 0.01);
    assert!((m[0].phase_margin_deg - p.phase_margin_deg).abs() < 1.0);
}

/// Coulomb friction (smoothed over 5 mrad/s) makes the loop nonlinear: the prediction leaves
/// it out, the simulation has it. Friction is a torque disturbance driven by the base's relative
/// rate, so the disturbance-driven jitter grows with the friction torque (0, 2, 20 mN·m) and the
/// loop stays stable.
#[test]
fn coulomb_friction_adds_disturbance_jitter() {
    let mut cfg = StabilizeConfig::paper_default();
    cfg.duration_s = 20.0;
    cfg.gimbal.coulomb_smoothing_rad_s = 5e-3;
    let case = &cases()[2];
    let mut last = 0.0;
    for t_c in [0.0, 0.002, 0.02] {
        cfg.gimbal.coulomb_friction_n_m = t_c;
        let j = simulate_jitter(&cfg, case, &[1.0, 1.0]).unwrap()[0].disturbance_jitter_rms_urad;
        println!("Coulomb {t_c} N·m: disturbance jitter {j:.2} µrad");
        assert!(j > 1.2 * last, "{j} vs {last}");
        last = j;
    }
}
