//! Second-order sections and their cascade.
//!
//! # Convention
//!
//! A [`Biquad`] holds `b = [b0, b1, b2]` and `a = [a1, a2]` of
//!
//! ```text
//!          b0 + b1 z⁻¹ + b2 z⁻²
//! H(z) = ------------------------        y[n] = b0 x[n] + b1 x[n−1] + b2 x[n−2]
//!          1  + a1 z⁻¹ + a2 z⁻²                        − a1 y[n−1] − a2 y[n−2]
//! ```
//!
//! which is one row `[b0, b1, b2, 1, a1, a2]` of scipy's `sos` array, with the same signs.
//! A first-order section has `b2 = a2 = 0`.
//!
//! A [`Sos`] is a cascade of up to [`MAX_SECTIONS`] sections (an 8th-order filter), with the
//! sample rate it was designed for. It runs in direct form I (the state keeps the last two
//! inputs and outputs of every section): one multiply-add chain per sample through the feedback
//! term only, which is both fast and well behaved in `f32` at low cutoffs. Configuration and
//! state are separate values: one [`Sos`] drives any number of [`SosState`]s.

use crate::error::{Error, positive};
use crate::filter::RateFilter;
use crate::real::Real;
use crate::response::{Evaluator, FrequencyResponse, Response};

/// Largest number of sections in a [`Sos`] (filters up to 8th order).
pub const MAX_SECTIONS: usize = 4;

/// One second-order section, scipy's `sos` sign convention (module docs).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Biquad<T> {
    /// Numerator `[b0, b1, b2]`.
    pub b: [T; 3],
    /// Denominator `[a1, a2]` (`a0 = 1`).
    pub a: [T; 2],
}

impl<T: Real> Biquad<T> {
    /// A section from scipy's row layout `[b0, b1, b2, a0, a1, a2]`, normalized by `a0`.
    pub fn from_sos_row(row: [f64; 6]) -> Result<Self, Error> {
        for v in row {
            crate::error::finite("sos", v)?;
        }
        if row[3] == 0.0 {
            return Err(Error::NotPositive {
                parameter: "sos.a0",
                value: 0.0,
            });
        }
        let a0 = row[3];
        Ok(Self {
            b: [row[0] / a0, row[1] / a0, row[2] / a0].map(T::from_f64),
            a: [row[4] / a0, row[5] / a0].map(T::from_f64),
        })
    }

    /// The row `[b0, b1, b2, 1, a1, a2]`.
    pub fn to_sos_row(&self) -> [T; 6] {
        [
            self.b[0],
            self.b[1],
            self.b[2],
            T::one(),
            self.a[0],
            self.a[1],
        ]
    }

    /// Gain at DC, `H(1) = Σb / (1 + a1 + a2)`.
    pub fn dc_gain(&self) -> T {
        (self.b[0] + self.b[1] + self.b[2]) / (T::one() + self.a[0] + self.a[1])
    }

    /// One step of direct form I on `state = [x1, x2, y1, y2]`.
    #[inline(always)]
    pub(crate) fn step(&self, state: &mut [T; 4], x: T) -> T {
        let [x1, x2, y1, y2] = *state;
        // The feedback term on y1 comes last so the loop-carried chain is one multiply-add.
        let y = (self.b[0] * x + self.b[1] * x1 + self.b[2] * x2 - self.a[1] * y2) - self.a[0] * y1;
        *state = [x, x1, y, y1];
        y
    }
}

/// A cascade of second-order sections designed for one sample rate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sos<T> {
    sections: [Biquad<T>; MAX_SECTIONS],
    len: usize,
    sample_rate_hz: T,
}

/// The delay line of a [`Sos`]: `[x1, x2, y1, y2]` for each section.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct SosState<T> {
    z: [[T; 4]; MAX_SECTIONS],
}

impl<T: Real> SosState<T> {
    /// All delays zero.
    pub fn new() -> Self {
        Self::default()
    }
}

impl<T: Real> Sos<T> {
    /// A cascade from sections (1 to [`MAX_SECTIONS`]) and the sample rate they run at, Hz.
    pub fn new(sections: &[Biquad<T>], sample_rate_hz: f64) -> Result<Self, Error> {
        let sample_rate_hz = positive("sample_rate_hz", sample_rate_hz)?;
        if sections.is_empty() || sections.len() > MAX_SECTIONS {
            return Err(Error::OutOfRange {
                parameter: "sections",
                value: sections.len() as f64,
                min: 1.0,
                max: MAX_SECTIONS as f64,
            });
        }
        let mut s = [Biquad::default(); MAX_SECTIONS];
        s[..sections.len()].copy_from_slice(sections);
        Ok(Self {
            sections: s,
            len: sections.len(),
            sample_rate_hz: T::from_f64(sample_rate_hz),
        })
    }

    /// The sections, first applied first.
    pub fn sections(&self) -> &[Biquad<T>] {
        &self.sections[..self.len]
    }

    /// The sample rate the cascade was designed for, Hz.
    pub fn sample_rate_hz(&self) -> T {
        self.sample_rate_hz
    }

    /// Gain at DC (product of the sections' DC gains).
    pub fn dc_gain(&self) -> T {
        self.sections()
            .iter()
            .fold(T::one(), |g, s| g * s.dc_gain())
    }

    /// A state as if the input had been `x` forever (no start-up transient for a constant
    /// input): every section's inputs and outputs at their DC values.
    pub fn steady_state(&self, x: T) -> SosState<T> {
        let mut state = SosState::new();
        let mut v = x;
        for (z, s) in state.z.iter_mut().zip(self.sections()) {
            let y = v * s.dc_gain();
            *z = [v, v, y, y];
            v = y;
        }
        state
    }

    /// Filters one sample.
    #[inline]
    pub fn process(&self, state: &mut SosState<T>, x: T) -> T {
        let mut v = x;
        for (s, z) in self.sections[..self.len].iter().zip(state.z.iter_mut()) {
            v = s.step(z, v);
        }
        v
    }

    /// Filters a block: `output[i]` from `input[i]`, over the shorter of the two lengths.
    /// Runs section by section over the block, so each section's chain stays in registers.
    pub fn process_slice(&self, state: &mut SosState<T>, input: &[T], output: &mut [T]) {
        let n = input.len().min(output.len());
        let (input, output) = (&input[..n], &mut output[..n]);
        output.copy_from_slice(input);
        for (s, z) in self.sections[..self.len].iter().zip(state.z.iter_mut()) {
            let mut zz = *z;
            for v in output.iter_mut() {
                *v = s.step(&mut zz, *v);
            }
            *z = zz;
        }
    }

    /// Filters a block in place.
    pub fn process_in_place(&self, state: &mut SosState<T>, data: &mut [T]) {
        for (s, z) in self.sections[..self.len].iter().zip(state.z.iter_mut()) {
            let mut zz = *z;
            for v in data.iter_mut() {
                *v = s.step(&mut zz, *v);
            }
            *z = zz;
        }
    }
}

/// Samples per block of [`Sos`]'s [`step_slice`](RateFilter::step_slice): a block without
/// missing samples runs section by section.
const BLOCK: usize = 256;

/// The cascade as a gyro-only rate filter. A gyro sample that is not finite is missing: the
/// output is NaN and the delay line stays as it was. [`start`](RateFilter::start) is
/// [`Sos::steady_state`], which needs a unit-DC-gain design (a low-pass) to start at the rate.
impl<T: Real> RateFilter<T> for Sos<T> {
    type State = SosState<T>;

    #[inline]
    fn step(&self, state: &mut SosState<T>, gyro_rad_s: T, _accel_rad_s2: T) -> T {
        if gyro_rad_s.is_finite() {
            self.process(state, gyro_rad_s)
        } else {
            T::nan()
        }
    }

    /// Blocks of 256 finite samples run section by section ([`Sos::process_in_place`]), the
    /// others sample by sample; both do the same arithmetic, so the results are identical.
    fn step_slice(
        &self,
        state: &mut SosState<T>,
        gyro_rad_s: &[T],
        _accel_rad_s2: &[T],
        out_rad_s: &mut [T],
    ) {
        let n = gyro_rad_s.len().min(out_rad_s.len());
        for (g, o) in gyro_rad_s[..n]
            .chunks(BLOCK)
            .zip(out_rad_s[..n].chunks_mut(BLOCK))
        {
            // A fold, not `all`: without the early exit the check vectorizes.
            if g.iter().fold(true, |ok, z| ok & z.is_finite()) {
                o.copy_from_slice(g);
                self.process_in_place(state, o);
            } else {
                for (o, &z) in o.iter_mut().zip(g) {
                    *o = RateFilter::step(self, state, z, T::nan());
                }
            }
        }
    }

    fn start(&self, rate_rad_s: T) -> SosState<T> {
        self.steady_state(rate_rad_s)
    }

    fn sample_rate_hz(&self) -> T {
        self.sample_rate_hz
    }

    fn uses_acceleration(&self) -> bool {
        false
    }

    fn gyro_response(&self, freq_hz: T) -> Response<T> {
        self.response(freq_hz)
    }
}

impl<T: Real> FrequencyResponse<T> for Sos<T> {
    fn response(&self, freq_hz: T) -> Response<T> {
        let mut e = Evaluator::new(freq_hz, self.sample_rate_hz);
        for s in self.sections() {
            e.factor(s.b, [T::one(), s.a[0], s.a[1]]);
        }
        e.finish(freq_hz, self.sample_rate_hz)
    }
}
