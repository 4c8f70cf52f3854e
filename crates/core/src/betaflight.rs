//! Betaflight's default gyro filtering, composed from the filters of this crate.
//!
//! Betaflight 4.3 and later filter the gyro, by default, with two PT1 low-passes in series:
//! `gyro_lpf1` at 250 Hz (`gyro_lpf1_static_hz`; with the dynamic low-pass on, its cutoff rises
//! with throttle from `gyro_lpf1_dyn_min_hz` = 250 Hz to `gyro_lpf1_dyn_max_hz` = 500 Hz) and
//! `gyro_lpf2` at 500 Hz (`gyro_lpf2_static_hz`); then the dynamic notch
//! ([`DynamicNotchConfig::betaflight`](crate::dyn_notch::DynamicNotchConfig::betaflight)) and,
//! with motor telemetry, the RPM notches
//! ([`RpmNotchConfig::betaflight`](crate::rpm::RpmNotchConfig::betaflight)).
//! [`gyro_lowpass`] is the low-pass pair at its resting (zero-throttle) cutoffs.

use crate::chain::Chain;
use crate::error::Error;
use crate::pt1::Pt1;
use crate::real::Real;

/// `gyro_lpf1_static_hz` (and `gyro_lpf1_dyn_min_hz`), Hz.
pub const GYRO_LPF1_HZ: f64 = 250.0;
/// `gyro_lpf1_dyn_max_hz`, Hz.
pub const GYRO_LPF1_DYN_MAX_HZ: f64 = 500.0;
/// `gyro_lpf2_static_hz`, Hz.
pub const GYRO_LPF2_HZ: f64 = 500.0;

/// Betaflight's default gyro low-pass chain at `sample_rate_hz`: PT1 at 250 Hz, then PT1 at
/// 500 Hz. Needs a sample rate above 1 kHz (the second cutoff below Nyquist); Betaflight runs it
/// at the loop rate, 2–8 kHz.
pub fn gyro_lowpass<T: Real>(sample_rate_hz: f64) -> Result<Chain<Pt1<T>, Pt1<T>>, Error> {
    Chain::new(
        Pt1::new(GYRO_LPF1_HZ, sample_rate_hz)?,
        Pt1::new(GYRO_LPF2_HZ, sample_rate_hz)?,
    )
}
