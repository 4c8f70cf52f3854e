//! Long runs: 10⁹ samples through each filter in f32 and f64, streamed in blocks (flat memory),
//! checked for boundedness and against the f64 run of the same filter on the same input.
//!
//! Run: `cargo run --release -p gyroaid-core --example long_run [samples]` (default 10⁹).
//! Prints, per filter: samples/s, the largest |output| (bounded by the input's), the largest
//! |f32 − f64| relative to the signal amplitude, and the resident memory before and after.

use gyroaid_core::RateFilter;
use gyroaid_core::bias::{BiasAwareConfig, BiasAwareKalman, Sym2};
use gyroaid_core::biquad::SosState;
use gyroaid_core::butterworth;
use gyroaid_core::guard::{GuardConfig, GuardedRate};
use gyroaid_core::kalman::{RateKalman, RateKalmanConfig, SteadyRateState, SteadyStateRate};
use std::time::Instant;

const BLOCK: usize = 1 << 16;

fn rss_kb() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmRSS:"))
                .and_then(|l| l.split_whitespace().nth(1).and_then(|v| v.parse().ok()))
        })
        .unwrap_or(0)
}

/// Deterministic input: a 2 Hz, 1 rad/s sine plus uniform noise (rate), its derivative plus noise.
fn fill(start: u64, gyro: &mut [f64], accel: &mut [f64], state: &mut u64) {
    let w = std::f64::consts::TAU * 2.0 / 800.0;
    for (i, (g, a)) in gyro.iter_mut().zip(accel.iter_mut()).enumerate() {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let u = ((*state >> 11) as f64 / (1u64 << 53) as f64) - 0.5;
        // Keep the phase argument small: the sine repeats every 400 samples.
        let k = ((start + i as u64) % 400) as f64;
        *g = (w * k).sin() + 0.01 * u;
        *a = 800.0 * w * (w * k).cos() + 0.1 * u;
    }
}

fn main() {
    let n: u64 = std::env::args()
        .nth(1)
        .and_then(|v| v.parse().ok())
        .unwrap_or(1_000_000_000);
    let cfg = RateKalmanConfig::physical(1.0 / 800.0, 3.05e-6, 1.73e-3);
    let rss0 = rss_kb();
    println!(
        "| filter | samples | f32 samples/s | max |out| | max |f32 − f64| / amplitude | RSS before → after [kB] |"
    );
    println!("| --- | --- | --- | --- | --- | --- |");
    for name in [
        "time-varying Kalman",
        "steady-state Kalman",
        "bias-aware Kalman",
        "guarded Kalman",
        "Butterworth 2nd order",
    ] {
        let k64 = RateKalman::<f64>::new(cfg).unwrap();
        let k32 = RateKalman::<f32>::new(cfg).unwrap();
        let s64f = SteadyStateRate::<f64>::new(cfg).unwrap();
        let s32f = SteadyStateRate::<f32>::new(cfg).unwrap();
        let bcfg = BiasAwareConfig {
            rate: cfg,
            bias_q_per_step: 1e-9,
        };
        let b64 = BiasAwareKalman::<f64>::new(bcfg).unwrap();
        let b32 = BiasAwareKalman::<f32>::new(bcfg).unwrap();
        let g64 = GuardedRate::<f64>::new(GuardConfig::new(cfg)).unwrap();
        let g32 = GuardedRate::<f32>::new(GuardConfig::new(cfg)).unwrap();
        let bw64 = butterworth::lowpass::<f64>(2, 50.0, 800.0).unwrap();
        let bw32 = butterworth::lowpass::<f32>(2, 50.0, 800.0).unwrap();
        let mut st64 = (
            k64.state(0.0, 1e-2),
            SteadyRateState::default(),
            b64.state(
                0.0,
                0.0,
                Sym2 {
                    p00: 1e-2,
                    p01: 0.0,
                    p11: 1.0,
                },
            ),
            g64.state(0.0),
            SosState::new(),
        );
        let mut st32 = (
            k32.state(0.0, 1e-2),
            SteadyRateState::default(),
            b32.state(
                0.0,
                0.0,
                Sym2 {
                    p00: 1e-2,
                    p01: 0.0,
                    p11: 1.0,
                },
            ),
            g32.state(0.0),
            SosState::new(),
        );
        let (mut gyro, mut accel) = (vec![0.0f64; BLOCK], vec![0.0f64; BLOCK]);
        let (mut g32v, mut a32v) = (vec![0.0f32; BLOCK], vec![0.0f32; BLOCK]);
        let (mut o64, mut o32) = (vec![0.0f64; BLOCK], vec![0.0f32; BLOCK]);
        let mut rng = 1u64;
        let mut done = 0u64;
        let (mut max_out, mut max_diff) = (0.0f64, 0.0f64);
        let mut t32 = 0.0f64;
        while done < n {
            fill(done, &mut gyro, &mut accel, &mut rng);
            for i in 0..BLOCK {
                g32v[i] = gyro[i] as f32;
                a32v[i] = accel[i] as f32;
            }
            let t = Instant::now();
            match name {
                "time-varying Kalman" => k32.step_slice(&mut st32.0, &g32v, &a32v, &mut o32),
                "steady-state Kalman" => s32f.step_slice(&mut st32.1, &g32v, &a32v, &mut o32),
                "bias-aware Kalman" => b32.step_slice(&mut st32.2, &g32v, &a32v, &mut o32),
                "guarded Kalman" => {
                    for i in 0..BLOCK {
                        o32[i] = g32.step(&mut st32.3, g32v[i], a32v[i], true);
                    }
                }
                _ => bw32.process_slice(&mut st32.4, &g32v, &mut o32),
            }
            t32 += t.elapsed().as_secs_f64();
            match name {
                "time-varying Kalman" => k64.step_slice(&mut st64.0, &gyro, &accel, &mut o64),
                "steady-state Kalman" => s64f.step_slice(&mut st64.1, &gyro, &accel, &mut o64),
                "bias-aware Kalman" => b64.step_slice(&mut st64.2, &gyro, &accel, &mut o64),
                "guarded Kalman" => {
                    for i in 0..BLOCK {
                        o64[i] = g64.step(&mut st64.3, gyro[i], accel[i], true);
                    }
                }
                _ => bw64.process_slice(&mut st64.4, &gyro, &mut o64),
            }
            for i in 0..BLOCK {
                assert!(
                    o64[i].is_finite() && o32[i].is_finite(),
                    "{name}: non-finite output at {}",
                    done + i as u64
                );
                max_out = max_out.max(o64[i].abs());
                max_diff = max_diff.max((f64::from(o32[i]) - o64[i]).abs());
            }
            done += BLOCK as u64;
        }
        println!(
            "| {name} | {done} | {:.3e} | {max_out:.4} | {max_diff:.2e} | {rss0} → {} |",
            done as f64 / t32,
            rss_kb()
        );
    }
}
