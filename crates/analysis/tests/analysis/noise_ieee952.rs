//! IEEE-952 terms, noise levels and conversions on simulated gyros with known terms (closed
//! forms, no peer tool). The generator is self-contained (ChaCha8, seeded):
//!
//! * angle random walk: white rate noise, per-sample σ = `N·√fs` (IEEE `N`, `AVAR = N²/τ`);
//! * bias instability: FFT-shaped flicker rate noise with one-sided PSD `B²/(π f)` (IEEE-952's
//!   two-sided `B²/(2π f)`), flat AVAR `(2 ln2/π)·B²`;
//! * rate random walk: a random walk of the rate with per-sample increments `K·√T`
//!   (`AVAR = K²τ/3`).

use gyroaid_analysis::allan::{self, AllanKind, TauSpec};
use gyroaid_analysis::convert;
use gyroaid_analysis::ieee952;
use gyroaid_analysis::levels;
use gyroaid_analysis::progress::NoProgress;
use gyroaid_analysis::psd::{self, WelchConfig};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use realfft::RealFftPlanner;
use realfft::num_complex::Complex;

struct Gyro {
    arw_rad_rt_s: f64,
    bias_instability_rad_s: f64,
    rrw_rad_s_rt_s: f64,
}

fn simulate(g: &Gyro, fs: f64, n: usize, seed: u64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut normal = || -> f64 { StandardNormal.sample(&mut rng) };
    let t = 1.0 / fs;
    let sigma_white = g.arw_rad_rt_s * fs.sqrt();
    let sigma_step = g.rrw_rad_s_rt_s * t.sqrt();
    // Flicker by FFT shaping: X_j = sqrt(S(f_j) Δf)/2 · (g1 + i g2) gives bin variance S Δf.
    let mut flick = vec![0.0; n];
    if g.bias_instability_rad_s > 0.0 {
        let fft = RealFftPlanner::<f64>::new().plan_fft_inverse(n);
        let mut spec = fft.make_input_vec();
        let df = fs / n as f64;
        let bins = spec.len();
        for (j, c) in spec.iter_mut().enumerate() {
            if j == 0 || (n % 2 == 0 && j == bins - 1) {
                *c = Complex::new(0.0, 0.0);
                continue;
            }
            let f = j as f64 * df;
            let s =
                (g.bias_instability_rad_s.powi(2) / (std::f64::consts::PI * f) * df).sqrt() / 2.0;
            *c = Complex::new(s * normal(), s * normal());
        }
        let mut out = fft.make_output_vec();
        fft.process(&mut spec, &mut out).unwrap();
        flick = out;
    }
    let mut walk = 0.0;
    (0..n)
        .map(|k| {
            walk += sigma_step * normal();
            0.01 + sigma_white * normal() + flick[k] + walk // 0.01 rad/s bias on top
        })
        .collect()
}

/// White noise: every convention in one place, against closed forms.
/// One-sided density N₁ → per-sample σ = N₁√(fs/2), ADEV(τ) = N₁/√(2τ), IEEE N = N₁/√2,
/// Welch density N₁², paper level N₁.
#[test]
fn white_noise_conventions_closed_form() {
    let fs: f64 = 200.0;
    let n1: f64 = 0.01; // rad/s/√Hz, one-sided
    let n = 1_000_000;
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let sigma = n1 * (fs / 2.0).sqrt();
    assert!((sigma * sigma - convert::per_sample_variance(n1, fs)).abs() < 1e-15);
    let x: Vec<f64> = (0..n)
        .map(|_| {
            let g: f64 = StandardNormal.sample(&mut rng);
            sigma * g
        })
        .collect();

    let pts = allan::deviation(
        &x,
        fs,
        AllanKind::Overlapping,
        &TauSpec::Octave,
        &NoProgress,
    )
    .unwrap();
    for p in pts.iter().filter(|p| p.tau_s <= 10.0) {
        let want = convert::white_adev(n1, p.tau_s);
        // EDF ≥ ~1e4 at these taus: 1-σ scatter < 1 %; 3 % allows 3 σ.
        assert!(
            (p.deviation / want - 1.0).abs() < 0.03,
            "tau {}: {} vs {}",
            p.tau_s,
            p.deviation,
            want
        );
        assert_eq!(p.alpha, Some(0), "white FM identified at tau {}", p.tau_s);
        assert!(p.ci_low.unwrap() < p.deviation && p.deviation < p.ci_high.unwrap());
    }
    let at1 = pts.iter().find(|p| (p.tau_s - 1.28).abs() < 1e-9).unwrap();
    assert!((at1.deviation * at1.tau_s.sqrt() / (n1 / 2f64.sqrt()) - 1.0).abs() < 0.01);

    let fit = ieee952::fit(&pts).unwrap();
    let n_fit = fit.terms.angle_random_walk.unwrap();
    assert!(
        (n_fit.value / convert::arw_from_density(n1) - 1.0).abs() < 0.01,
        "IEEE N {}",
        n_fit.value
    );
    let slope = ieee952::slope_readings(&pts).unwrap();
    let n_slope = slope.angle_random_walk.unwrap();
    assert!(
        (n_slope.value / (n1 / 2f64.sqrt()) - 1.0).abs() < 0.01,
        "slope-line N {}",
        n_slope.value
    );

    let s = psd::welch(
        &x,
        fs,
        &WelchConfig {
            nperseg: Some(4096),
            ..Default::default()
        },
        &NoProgress,
    )
    .unwrap();
    let d = levels::band_density(&s, 1.0, 90.0).unwrap();
    assert!((d / n1 - 1.0).abs() < 0.01, "Welch density {d}");
    let level = levels::paper_level(&x, fs).unwrap();
    assert!((level / n1 - 1.0).abs() < 0.005, "paper level {level}");
}

/// A three-hour 200 Hz gyro with known N, B, K: the weighted NNLS fit returns N and K within
/// 5 % and B within 15 % (the acceptance bounds). Over seeds 1–8 and 952 the fit's
/// errors were N ≤ 1.1 %, B ≤ 0.8 %, K ≤ 4 % except one seed at −6.3 % (K rests on the few
/// long-τ averages of a 3-hour record). The slope-line readings are biased high where the terms
/// overlap (here N +10 %, B +12 %, K +3…17 %): that is the reason for the fit, and they are held
/// to 15 % / 15 % / 25 %.
#[test]
fn simulated_gyro_terms_are_recovered() {
    let fs = 200.0;
    let n = 3 * 3600 * 200;
    // Crossovers: N→B at τ₁ = 0.05 s, B→K at τ₂ = 3 s (K must dominate over a wide τ range for
    // a 3-hour record to pin it to 5 %: with τ₂ = 60 s its seed-to-seed scatter was ~15 %, with 10 s ~7 %).
    let (tau1, tau2) = (0.05, 3.0);
    let arw = 2e-4; // rad/√s (0.69 °/√h)
    let b = arw / (ieee952::BIAS_INSTABILITY_FACTOR * f64::sqrt(tau1)); // rad/s (279 °/h)
    let k = (3.0 * (ieee952::BIAS_INSTABILITY_FACTOR * b).powi(2) / tau2).sqrt(); // rad/s/√s
    let g = Gyro {
        arw_rad_rt_s: arw,
        bias_instability_rad_s: b,
        rrw_rad_s_rt_s: k,
    };
    let x = simulate(&g, fs, n, 952);
    let pts = allan::deviation(
        &x,
        fs,
        AllanKind::Overlapping,
        &TauSpec::PerDecade(8),
        &NoProgress,
    )
    .unwrap();
    let fit = ieee952::fit(&pts).unwrap();
    let t = &fit.terms;
    let rel = |got: Option<ieee952::TermEstimate>, want: f64| {
        got.map(|e| e.value / want - 1.0).unwrap_or(f64::INFINITY)
    };
    let (en, eb, ek) = (
        rel(t.angle_random_walk, arw),
        rel(t.bias_instability, b),
        rel(t.rate_random_walk, k),
    );
    println!(
        "fit: N {en:+.3}, B {eb:+.3}, K {ek:+.3} (relative errors), reduced chi2 {:.2}",
        fit.reduced_chi2
    );
    println!("fit display: {:?}", t.display());
    assert!(en.abs() < 0.05, "N error {en}");
    assert!(eb.abs() < 0.15, "B error {eb}");
    assert!(ek.abs() < 0.05, "K error {ek}");
    // Each term reports a tau range and an uncertainty.
    let nn = t.angle_random_walk.unwrap();
    assert!(nn.tau_min_s < 1.0 && nn.uncertainty > 0.0 && nn.uncertainty < 0.05 * nn.value);

    let s = ieee952::slope_readings(&pts).unwrap();
    let (sn, sb, sk) = (
        rel(s.angle_random_walk, arw),
        rel(s.bias_instability, b),
        rel(s.rate_random_walk, k),
    );
    println!("slope lines: N {sn:+.3}, B {sb:+.3}, K {sk:+.3}");
    assert!(sn.abs() < 0.15, "slope N error {sn}");
    assert!(sb.abs() < 0.15, "slope B error {sb}");
    assert!(sk.abs() < 0.25, "slope K error {sk}");
}

#[test]
fn display_units_follow_the_documented_factors() {
    let pts_n = 1e-4;
    let terms = ieee952::Ieee952Terms {
        quantization: None,
        angle_random_walk: Some(ieee952::TermEstimate {
            term: ieee952::Term::AngleRandomWalk,
            value: pts_n,
            uncertainty: 0.0,
            tau_min_s: 0.1,
            tau_max_s: 1.0,
            points: 3,
        }),
        bias_instability: None,
        rate_random_walk: None,
        rate_ramp: None,
    };
    let d = terms.display();
    // 1e-4 rad/√s = 1e-4 · 57.29578 · 60 °/√h; one-sided density √2 · 1e-4 · 57.29578 °/s/√Hz.
    assert!(
        (d.angle_random_walk_deg_rt_h.unwrap() - 1e-4 * 180.0 / std::f64::consts::PI * 60.0).abs()
            < 1e-12
    );
    assert!(
        (d.angle_random_walk_density_deg_s_rt_hz.unwrap()
            - 2f64.sqrt() * 1e-4 * 180.0 / std::f64::consts::PI)
            .abs()
            < 1e-12
    );
}

/// Quantization and rate ramp, the two terms the gyro above lacks: the angle is quantized to
/// steps of `q` (IEEE-952: `Q = q/√12`, `AVAR = 3Q²/τ²`) on top of angle random walk, and a rate
/// ramp `R` (`AVAR = R²τ²/2`) is added. The fit returns Q within 10 %, N within 5 %, R within 5 %.
#[test]
fn quantization_and_rate_ramp_are_recovered() {
    let fs: f64 = 100.0;
    let n = 1_000_000;
    let t = 1.0 / fs;
    let arw = 1e-3; // rad/√s
    let q_step = 2e-4; // rad
    let q = q_step / 12f64.sqrt();
    let ramp = 1e-6; // rad/s² (dominates from τ ≈ 27 s)
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let sigma = arw * fs.sqrt();
    let mut angle = 0.0;
    let mut prev_q = 0.0;
    let x: Vec<f64> = (0..n)
        .map(|k| {
            let g: f64 = StandardNormal.sample(&mut rng);
            angle += (sigma * g + ramp * k as f64 * t) * t;
            let quantized = (angle / q_step).round() * q_step;
            let rate = (quantized - prev_q) / t;
            prev_q = quantized;
            rate
        })
        .collect();
    let pts = allan::deviation(
        &x,
        fs,
        AllanKind::Overlapping,
        &TauSpec::PerDecade(8),
        &NoProgress,
    )
    .unwrap();
    let fit = ieee952::fit(&pts).unwrap();
    let tm = &fit.terms;
    let rel = |got: Option<ieee952::TermEstimate>, want: f64| {
        got.map(|e| e.value / want - 1.0).unwrap_or(f64::INFINITY)
    };
    let (eq, en, er) = (
        rel(tm.quantization, q),
        rel(tm.angle_random_walk, arw),
        rel(tm.rate_ramp, ramp),
    );
    println!("fit: Q {eq:+.3}, N {en:+.3}, R {er:+.3}");
    assert!(eq.abs() < 0.10, "Q error {eq}");
    assert!(en.abs() < 0.05, "N error {en}");
    assert!(er.abs() < 0.05, "R error {er}");
}
