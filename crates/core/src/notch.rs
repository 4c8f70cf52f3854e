//! The biquad notch: scipy's `iirnotch`, static or retuned sample by sample.
//!
//! A notch at `f0` with −3 dB bandwidth `Δf` (the distance between the two frequencies where the
//! gain is 1/√2) at sample rate `fs` is the second-order section
//!
//! ```text
//! w0 = 2π f0 / fs,   β = tan(π Δf / fs),   g = 1 / (1 + β)
//! b = g · [1, −2 cos w0, 1],   a = [1, −2 g cos w0, 2g − 1]
//! ```
//!
//! which is `scipy.signal.iirnotch(f0, Q = f0/Δf, fs)`: the bilinear transform of the analog
//! notch with the bandwidth prewarped, so the −3 dB edges of the digital filter lie exactly `Δf`
//! apart. The gain is exactly 0 at `f0` and exactly 1 at DC and Nyquist.
//!
//! Betaflight designs its notches from the cookbook formula `α = sin w0 / (2Q)` instead of
//! `β = tan(w0 / (2Q))`; the two agree to first order in `w0/Q` and differ by a few per cent
//! of the bandwidth for wide notches high in the band. The static notch here follows scipy, so a
//! spec `notch:220:40` means the same filter in gyroaid and in a notebook; the tracking notches
//! ([`dyn_notch`](crate::dyn_notch), [`rpm`](crate::rpm)) use the same design at their `Q`.

use crate::biquad::{Biquad, Sos};
use crate::error::{Error, below, positive};
use crate::real::Real;

/// The section of a notch at `centre_hz` with quality `q = centre / bandwidth`, for a filter
/// running at `sample_rate_hz`, computed in `T` (for notches retuned at run time).
///
/// No validation: the callers keep `0 < centre_hz < fs/2` and `q > 0` (a tracking notch clamps
/// its centre to its range before calling).
#[inline]
pub(crate) fn section<T: Real>(centre_hz: T, q: T, sample_rate_hz: T) -> Biquad<T> {
    let w0 = T::TAU() * centre_hz / sample_rate_hz;
    let beta = (T::from_f64(0.5) * w0 / q).tan();
    let g = T::one() / (T::one() + beta);
    let c = -(w0.cos() + w0.cos());
    Biquad {
        b: [g, g * c, g],
        a: [g * c, g + g - T::one()],
    }
}

/// A static notch at `centre_hz` with −3 dB bandwidth `bandwidth_hz`, for `sample_rate_hz`:
/// `scipy.signal.iirnotch(centre_hz, centre_hz / bandwidth_hz, fs=sample_rate_hz)` (module
/// docs), designed in `f64` and rounded to `T`.
///
/// `centre_hz` must lie strictly between 0 and the Nyquist frequency, `bandwidth_hz` must be
/// positive and below the Nyquist frequency.
pub fn design<T: Real>(
    centre_hz: f64,
    bandwidth_hz: f64,
    sample_rate_hz: f64,
) -> Result<Sos<T>, Error> {
    let fs = positive("sample_rate_hz", sample_rate_hz)?;
    let nyquist_hz = fs / 2.0;
    let f0 = below("centre_hz", positive("centre_hz", centre_hz)?, nyquist_hz)?;
    let bw = below(
        "bandwidth_hz",
        positive("bandwidth_hz", bandwidth_hz)?,
        nyquist_hz,
    )?;
    let s = section::<f64>(f0, f0 / bw, fs);
    let row = [s.b[0], s.b[1], s.b[2], 1.0, s.a[0], s.a[1]];
    Sos::new(&[Biquad::from_sos_row(row)?], fs)
}

/// A static notch given by its quality factor `q = centre / bandwidth` (scipy's `Q`).
pub fn with_q<T: Real>(centre_hz: f64, q: f64, sample_rate_hz: f64) -> Result<Sos<T>, Error> {
    let q = positive("q", q)?;
    let f0 = positive("centre_hz", centre_hz)?;
    design(f0, f0 / q, sample_rate_hz)
}

/// Checks a tracking notch's quality factor and frequency range against the sample rate; returns
/// `(q, min_hz, max_hz)`.
pub(crate) fn check_range(
    q: f64,
    min_hz: f64,
    max_hz: f64,
    sample_rate_hz: f64,
) -> Result<(f64, f64, f64), Error> {
    let q = positive("q", q)?;
    let nyquist_hz = positive("sample_rate_hz", sample_rate_hz)? / 2.0;
    let min_hz = positive("min_hz", min_hz)?;
    let max_hz = below("max_hz", positive("max_hz", max_hz)?, nyquist_hz)?;
    if min_hz > max_hz {
        return Err(Error::OutOfRange {
            parameter: "min_hz",
            value: min_hz,
            min: 0.0,
            max: max_hz,
        });
    }
    Ok((q, min_hz, max_hz))
}
