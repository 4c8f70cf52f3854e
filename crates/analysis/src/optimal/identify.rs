//! Estimating a sensor's bandwidth from a log with a known excitation.
//!
//! With the true rate `ω` known (a rate table, a reference gyro, a simulation's
//! `rate_true_<axis>` column), a channel `y` (the gyro, or the accelerometer channel's angular
//! acceleration) has the frequency response `H(f) = S_ωy(f) / S_ωω(f)` (the H1 estimate from
//! Welch averages: Hann windows, half overlap; the noise of `y` is uncorrelated with `ω`, so it
//! averages out of `S_ωy`). For the angular-acceleration channel the response to `α` is
//! `H(f) / (j2πf)`. A first-order model `g/(1 + jf/f_c)` (or second order,
//! `g ω_n²/(s² + 2ζω_n s + ω_n²)`) is fitted to `H` by least squares over the bins whose
//! coherence `|S_ωy|²/(S_ωω S_yy)` is at least 0.9, weighted by `γ²/(1 − γ²)` (the inverse
//! variance of the H1 estimate): gain, bandwidth (and damping).
//!
//! **Without a known excitation the bandwidths cannot be estimated**: the motion is unknown, so
//! from the gyro and the accelerometers alone only the *ratio* of their responses,
//! `j2πf G_a(f)/G_g(f)`, is observable (`S_gy,a / S_gy,gy` with the noise of both), and any
//! common lag is indistinguishable from the motion itself. [`estimate_bandwidth`] then returns
//! [`OptimalError::OutOfRange`] with that explanation; the bandwidths must come from the data
//! sheet or a rate-table test.

use core::f64::consts::TAU;

use num_complex::Complex64 as C64;
use realfft::RealFftPlanner;
use serde::Serialize;

use super::OptimalError;
use crate::sim::dynamics::Response;
use crate::stabilize::model::sensor_response;

/// Which channel is identified.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Channel {
    /// A gyro: `y` in rad/s, response to the rate.
    Gyro,
    /// The accelerometer channel: `y` in rad/s², response to the angular acceleration.
    AngularAcceleration,
}

/// Order of the fitted bandwidth model.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ModelOrder {
    /// `g/(1 + jf/f_c)`.
    First,
    /// `g ω_n²/(s² + 2ζω_n s + ω_n²)`.
    Second,
}

/// A fitted bandwidth.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct BandwidthFit {
    /// The fitted model (its −3 dB bandwidth, and damping for second order).
    pub response: ResponseFit,
    /// The fitted DC gain (1 + scale-factor error).
    pub gain: f64,
    /// RMS of the complex residual `|H − model|` over the bins used (relative to the gain).
    pub residual_rms: f64,
    /// Bins used (coherence ≥ 0.9).
    pub bins: usize,
    /// Frequency range of the bins used, Hz.
    pub band_hz: [f64; 2],
}

/// The fitted response, as the platform file states it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ResponseFit {
    /// −3 dB bandwidth, Hz.
    pub bandwidth_hz: f64,
    /// Damping ratio (second order only).
    pub damping: Option<f64>,
}

impl ResponseFit {
    /// As the simulator's bandwidth model.
    pub fn response(&self) -> Response {
        match self.damping {
            None => Response::FirstOrder {
                bandwidth_hz: self.bandwidth_hz,
            },
            Some(damping) => Response::SecondOrder {
                bandwidth_hz: self.bandwidth_hz,
                damping,
            },
        }
    }
}

/// Segment length of the spectral estimate, samples (1.28 s at 800 Hz: 0.8 Hz bins).
const SEGMENT: usize = 1024;
/// Coherence a bin needs to enter the fit.
const MIN_COHERENCE: f64 = 0.9;

/// Fits the bandwidth of `channel` from `y` (rad/s or rad/s²) against the known true rate
/// `rate_true_rad_s` (`None`: there is no known excitation, and the function says why it cannot
/// proceed; module docs).
pub fn estimate_bandwidth(
    channel: Channel,
    y: &[f64],
    rate_true_rad_s: Option<&[f64]>,
    sample_rate_hz: f64,
    order: ModelOrder,
) -> Result<BandwidthFit, OptimalError> {
    let Some(x) = rate_true_rad_s else {
        return Err(OptimalError::OutOfRange {
            parameter: "rate_true_rad_s",
            value: f64::NAN,
            allowed: "a known excitation: without the true rate only the ratio of the gyro's and \
                      the accelerometers' responses is observable, and a lag common to both is \
                      indistinguishable from the motion; take the bandwidths from the data sheet \
                      or a rate-table test"
                .into(),
        });
    };
    if x.len() != y.len() {
        return Err(OptimalError::OutOfRange {
            parameter: "rate_true_rad_s",
            value: x.len() as f64,
            allowed: format!("one sample per channel sample ({})", y.len()),
        });
    }
    if x.len() < 4 * SEGMENT {
        return Err(OptimalError::OutOfRange {
            parameter: "samples",
            value: x.len() as f64,
            allowed: format!("at least {} samples", 4 * SEGMENT),
        });
    }
    if x.iter().chain(y).any(|v| !v.is_finite()) {
        return Err(OptimalError::OutOfRange {
            parameter: "samples",
            value: f64::NAN,
            allowed: "finite samples (cut out the gaps first)".into(),
        });
    }
    let (freq, h, coherence) = h1_estimate(x, y, sample_rate_hz);
    let mut bins = Vec::new();
    for k in 1..freq.len() {
        if coherence[k] >= MIN_COHERENCE && freq[k] < 0.45 * sample_rate_hz {
            let s = C64::new(0.0, TAU * freq[k]);
            let hk = match channel {
                Channel::Gyro => h[k],
                Channel::AngularAcceleration => h[k] / s,
            };
            let weight = coherence[k] / (1.0 - coherence[k]).max(1e-6);
            bins.push((freq[k], hk, weight));
        }
    }
    if bins.len() < 4 {
        return Err(OptimalError::OutOfRange {
            parameter: "rate_true_rad_s",
            value: bins.len() as f64,
            allowed: "an excitation with coherent content in at least 4 frequency bins".into(),
        });
    }
    let band_hz = [bins[0].0, bins[bins.len() - 1].0];
    // For a model shape m(f) the best gain is real: g = Σ w Re(conj(m) H) / Σ w |m|².
    let residual = |r: &Response| -> (f64, f64) {
        let (mut num, mut den) = (0.0, 0.0);
        for &(f, hk, w) in &bins {
            let m = sensor_response(r, C64::new(0.0, TAU * f));
            num += w * (m.conj() * hk).re;
            den += w * m.norm_sqr();
        }
        let g = num / den;
        let (mut e, mut wsum) = (0.0, 0.0);
        for &(f, hk, w) in &bins {
            let m = sensor_response(r, C64::new(0.0, TAU * f));
            e += w * (hk - m * g).norm_sqr();
            wsum += w;
        }
        (g, (e / wsum).sqrt())
    };
    let nyquist = 0.5 * sample_rate_hz;
    let fit_bw = |damping: Option<f64>| -> f64 {
        // Golden section in ln f_c over [band/100, 10 Nyquist].
        let model = |lf: f64| ResponseFit {
            bandwidth_hz: lf.exp(),
            damping,
        };
        let (mut a, mut b) = ((0.01 * band_hz[0]).ln(), (10.0 * nyquist).ln());
        let g = 0.5 * (5f64.sqrt() - 1.0);
        for _ in 0..80 {
            let c = b - g * (b - a);
            let d = a + g * (b - a);
            if residual(&model(c).response()).1 < residual(&model(d).response()).1 {
                b = d;
            } else {
                a = c;
            }
        }
        (0.5 * (a + b)).exp()
    };
    let fit = match order {
        ModelOrder::First => ResponseFit {
            bandwidth_hz: fit_bw(None),
            damping: None,
        },
        ModelOrder::Second => {
            // Coordinate descent on (ln f_c, ln ζ).
            let mut zeta: f64 = core::f64::consts::FRAC_1_SQRT_2;
            let mut bw = fit_bw(Some(zeta));
            for _ in 0..6 {
                let (mut a, mut b) = (0.05f64.ln(), 5f64.ln());
                let g = 0.5 * (5f64.sqrt() - 1.0);
                for _ in 0..60 {
                    let c = b - g * (b - a);
                    let d = a + g * (b - a);
                    let rc = residual(&Response::SecondOrder {
                        bandwidth_hz: bw,
                        damping: c.exp(),
                    })
                    .1;
                    let rd = residual(&Response::SecondOrder {
                        bandwidth_hz: bw,
                        damping: d.exp(),
                    })
                    .1;
                    if rc < rd {
                        b = d;
                    } else {
                        a = c;
                    }
                }
                zeta = (0.5 * (a + b)).exp();
                bw = fit_bw(Some(zeta));
            }
            ResponseFit {
                bandwidth_hz: bw,
                damping: Some(zeta),
            }
        }
    };
    let (gain, res) = residual(&fit.response());
    Ok(BandwidthFit {
        response: fit,
        gain,
        residual_rms: res / gain.abs().max(f64::MIN_POSITIVE),
        bins: bins.len(),
        band_hz,
    })
}

/// `(f, H1 = S_xy/S_xx, coherence)` from Hann-windowed segments of [`SEGMENT`] samples with
/// half overlap (means removed per segment).
fn h1_estimate(x: &[f64], y: &[f64], sample_rate_hz: f64) -> (Vec<f64>, Vec<C64>, Vec<f64>) {
    let n = SEGMENT;
    let window: Vec<f64> = (0..n)
        .map(|i| 0.5 - 0.5 * (TAU * i as f64 / n as f64).cos())
        .collect();
    let mut planner = RealFftPlanner::<f64>::new();
    let fft = planner.plan_fft_forward(n);
    let bins = n / 2 + 1;
    let (mut sxx, mut syy) = (vec![0.0; bins], vec![0.0; bins]);
    let mut sxy = vec![C64::new(0.0, 0.0); bins];
    let mut bx = fft.make_output_vec();
    let mut by = fft.make_output_vec();
    let mut start = 0;
    while start + n <= x.len() {
        let seg = |v: &[f64]| -> Vec<f64> {
            let s = &v[start..start + n];
            let mean = s.iter().sum::<f64>() / n as f64;
            s.iter().zip(&window).map(|(a, w)| (a - mean) * w).collect()
        };
        let (mut sx, mut sy) = (seg(x), seg(y));
        let _ = fft.process(&mut sx, &mut bx);
        let _ = fft.process(&mut sy, &mut by);
        for k in 0..bins {
            let (a, b) = (C64::new(bx[k].re, bx[k].im), C64::new(by[k].re, by[k].im));
            sxx[k] += a.norm_sqr();
            syy[k] += b.norm_sqr();
            sxy[k] += a.conj() * b;
        }
        start += n / 2;
    }
    let freq = (0..bins)
        .map(|k| k as f64 * sample_rate_hz / n as f64)
        .collect();
    let h = (0..bins)
        .map(|k| {
            if sxx[k] > 0.0 {
                sxy[k] / sxx[k]
            } else {
                C64::new(0.0, 0.0)
            }
        })
        .collect();
    let coh = (0..bins)
        .map(|k| {
            let d = sxx[k] * syy[k];
            if d > 0.0 { sxy[k].norm_sqr() / d } else { 0.0 }
        })
        .collect();
    (freq, h, coh)
}
