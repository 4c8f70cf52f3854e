//! Analytic frequency response: gain, phase, phase delay and group delay.
//!
//! Every filter of the core is a rational function of `w = z⁻¹ = e^{−jωT}`, evaluated here as a
//! product of factors `N_i(w) / D_i(w)` with polynomials of degree ≤ 2 (a biquad cascade is one
//! factor per section). Conventions:
//!
//! * `ω = 2π f / fs`, rad/sample; `f` in Hz.
//! * **Phase** is the continuous (unwrapped) phase, rad, starting from the phase at `f → 0⁺`
//!   (0 for a low-pass, `+n·π/2` for an n-th order high-pass whose zeros sit at `z = 1`).
//!   It is the sum over the roots `r` of every factor of `arg(1 − r e^{−jω})`: the principal
//!   value for `|r| ≤ 1`, and the continuous branch `arg(−r) − ω + arg(1 − e^{jω}/r)` for
//!   `|r| > 1`. That is what `numpy.unwrap(angle(h))` gives on a fine grid from 0.
//! * **Phase delay** `−φ / (2πf)`, s. **Group delay** `−dφ/d(2πf)`, s, from the closed form
//!   `Re(Σ k c_k w^k / Σ c_k w^k)` per polynomial (numerator minus denominator), as in
//!   `scipy.signal.group_delay`. Positive numbers are delays.

use num_complex::Complex;

use crate::real::Real;

/// The response of a filter at one frequency.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Response<T> {
    /// Frequency, Hz.
    pub freq_hz: T,
    /// Complex response `H(e^{jω})`.
    pub h: Complex<T>,
    /// `|H|`, in the filter's output unit per input unit (1 for a rate filter's passband).
    pub gain: T,
    /// Continuous phase, rad (see the module docs).
    pub phase_rad: T,
    /// Phase delay `−φ/(2πf)`, s.
    pub phase_delay_s: T,
    /// Group delay `−dφ/d(2πf)`, s.
    pub group_delay_s: T,
}

impl<T: Real> Response<T> {
    /// Gain in dB, `20 log10 |H|`.
    pub fn gain_db(&self) -> T {
        T::from_f64(20.0) * self.gain.log10()
    }

    /// The response of this filter followed by `next` at the same frequency: the complex
    /// responses and gains multiply, phases and delays add.
    pub fn then(self, next: Response<T>) -> Response<T> {
        Response {
            freq_hz: self.freq_hz,
            h: self.h * next.h,
            gain: self.gain * next.gain,
            phase_rad: self.phase_rad + next.phase_rad,
            phase_delay_s: self.phase_delay_s + next.phase_delay_s,
            group_delay_s: self.group_delay_s + next.group_delay_s,
        }
    }
}

/// Anything with an analytic frequency response.
pub trait FrequencyResponse<T: Real> {
    /// The response at `freq_hz` (Hz). Frequencies at or above Nyquist give the response of the
    /// discrete filter there (it is periodic); negative frequencies are allowed.
    fn response(&self, freq_hz: T) -> Response<T>;
}

/// A polynomial in `w = z⁻¹` of degree ≤ 2: `c0 + c1 w + c2 w²`.
pub(crate) type Poly2<T> = [T; 3];

/// Accumulates the factors of a rational response at one frequency.
pub(crate) struct Evaluator<T> {
    omega_rad: T,
    w: Complex<T>,
    h: Complex<T>,
    phase_rad: T,
    group_delay_samples: T,
}

impl<T: Real> Evaluator<T> {
    /// Starts at `freq_hz` for a filter sampled at `sample_rate_hz`.
    pub(crate) fn new(freq_hz: T, sample_rate_hz: T) -> Self {
        let omega_rad = T::TAU() * freq_hz / sample_rate_hz;
        Self {
            omega_rad,
            w: Complex::new(omega_rad.cos(), -omega_rad.sin()),
            h: Complex::new(T::one(), T::zero()),
            phase_rad: T::zero(),
            group_delay_samples: T::zero(),
        }
    }

    /// Multiplies by `num(w) / den(w)`.
    pub(crate) fn factor(&mut self, num: Poly2<T>, den: Poly2<T>) {
        self.poly(num, T::one());
        self.poly(den, -T::one());
    }

    /// Multiplies (`sign = 1`) or divides (`sign = −1`) by the polynomial `c`.
    ///
    /// The polynomial is evaluated around the nearer of `w = ±1` as `P(±1) + P'(±1) d + c2 d²`,
    /// with `d = w ∓ 1` from half-angle forms (`w − 1 = −2 sin²(ω/2) − j sin ω`,
    /// `w + 1 = 2 cos²(ω/2) − j sin ω`), so roots near `z = ±1` (high-pass and low-pass zeros,
    /// low-cutoff poles) keep their relative accuracy where the direct sum would cancel.
    fn poly(&mut self, c: Poly2<T>, sign: T) {
        let w = self.w;
        let half = T::from_f64(0.5) * self.omega_rad;
        let sin_omega = self.omega_rad.sin();
        let two_c2 = c[2] + c[2];
        let (d, p_at, dp_at) = if self.omega_rad.abs() <= T::FRAC_PI_2() {
            let sh = half.sin();
            let d = Complex::new(-(sh * sh + sh * sh), -sin_omega);
            (d, sum3(c[0], c[1], c[2]), c[1] + two_c2)
        } else {
            let ch = half.cos();
            let d = Complex::new(ch * ch + ch * ch, -sin_omega);
            (d, sum3(c[0], -c[1], c[2]), c[1] - two_c2)
        };
        let value = Complex::new(p_at, T::zero()) + d * dp_at + d * d * c[2];
        let derivative = Complex::new(dp_at, T::zero()) + d * two_c2;
        if sign > T::zero() {
            self.h = self.h * value;
        } else {
            self.h = self.h / value;
        }
        // Group delay: Re(w P'(w) / P(w)) per polynomial, numerator minus denominator.
        let gd = (w * derivative / value).re;
        self.group_delay_samples = self.group_delay_samples + sign * gd;
        // The branch from the roots, the value from the accurate evaluation.
        let estimate = continuous_phase(c, self.omega_rad, w);
        let principal = value.arg();
        let turns = ((estimate - principal) / T::TAU()).round();
        self.phase_rad = self.phase_rad + sign * (principal + turns * T::TAU());
    }

    /// Finishes: the response at the frequency, for a filter sampled at `sample_rate_hz`.
    pub(crate) fn finish(self, freq_hz: T, sample_rate_hz: T) -> Response<T> {
        let phase_delay_s = if freq_hz == T::zero() {
            self.group_delay_samples / sample_rate_hz
        } else {
            -self.phase_rad / (T::TAU() * freq_hz)
        };
        Response {
            freq_hz,
            h: self.h,
            gain: self.h.norm(),
            phase_rad: self.phase_rad,
            phase_delay_s,
            group_delay_s: self.group_delay_samples / sample_rate_hz,
        }
    }
}

/// Continuous phase of `c0 + c1 w + c2 w²` at `w = e^{−jω}` from its roots (module docs).
fn continuous_phase<T: Real>(c: Poly2<T>, omega_rad: T, w: Complex<T>) -> T {
    let zero = T::zero();
    // Strip leading zero coefficients: each is a factor w (one sample of delay).
    let (lead, rest, shift) = if c[0] != zero {
        (c[0], [c[1], c[2]], 0u8)
    } else if c[1] != zero {
        (c[1], [c[2], zero], 1)
    } else {
        (c[2], [zero, zero], 2)
    };
    let mut phase = if lead < zero { T::PI() } else { zero };
    phase = phase - T::from_f64(f64::from(shift)) * omega_rad;
    // Roots r of the factorization lead·Π(1 − r w): the r are the roots of
    // x² + (rest0/lead) x + rest1/lead (so 1 − r w terms multiply out to the polynomial).
    let p = rest[0] / lead;
    let q = rest[1] / lead;
    let roots: [Complex<T>; 2] = if q == zero {
        [Complex::new(-p, zero), Complex::new(zero, zero)]
    } else {
        let disc = Complex::new(p * p - T::from_f64(4.0) * q, zero).sqrt();
        let half = T::from_f64(0.5);
        let r1 = (Complex::new(-p, zero) + disc) * half;
        let r2 = (Complex::new(-p, zero) - disc) * half;
        [r1, r2]
    };
    for r in roots {
        if r.re == zero && r.im == zero {
            continue;
        }
        if r.norm() <= T::one() {
            phase = phase + (Complex::new(T::one(), zero) - r * w).arg();
        } else {
            let inv = Complex::new(T::one(), zero) / r;
            phase = phase + (-r).arg() - omega_rad + (Complex::new(T::one(), zero) - inv / w).arg();
        }
    }
    phase
}

/// `a + b + c` with one rounding error fewer (Neumaier's compensated sum).
fn sum3<T: Real>(a: T, b: T, c: T) -> T {
    let (s1, e1) = two_sum(a, b);
    let (s2, e2) = two_sum(s1, c);
    s2 + (e1 + e2)
}

/// Knuth's error-free sum: `s + e == a + b` exactly.
fn two_sum<T: Real>(a: T, b: T) -> (T, T) {
    let s = a + b;
    let bb = s - a;
    let e = (a - (s - bb)) + (b - bb);
    (s, e)
}
