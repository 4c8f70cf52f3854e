//! The dynamic notch: notches that follow the strongest peaks of the gyro spectrum, after
//! Betaflight's `dyn_notch_filter.c` (4.3 and later).
//!
//! # What it does per sample
//!
//! 1. **Decimate.** Gyro samples are averaged in groups of `D = max(1, ⌊(fs/2) / max_hz⌋)`
//!    (the analysis rate `fs/D` keeps `max_hz` below its Nyquist frequency and averages
//!    out some noise).
//! 2. **Sliding DFT.** Each averaged sample enters a window of the last `W` of them (`W` the
//!    const generic `WINDOW`; Betaflight uses 72). Bin `k` is kept up to date in `O(1)`:
//!    `X_k ← r e^{j2πk/W} (X_k + x_new − r^W x_old)` with the damping `r = 0.9999` that keeps
//!    the recursion stable in `f32`. Only the bins of the range (and one either side) are
//!    kept: the resolution is `fs/(D W)`, the range bins `round(min_hz/res) … round(max_hz/res)`
//!    (at least bin 1, at most `W/2 − 1`).
//! 3. **Window and power.** A Hann window applied in the frequency domain,
//!    `Y_k = X_k − (X_{k−1} + X_{k+1})/2`, and the power `|Y_k|²`.
//! 4. **Peaks.** The `NOTCHES` largest local maxima strictly inside the range (a bin larger
//!    than both neighbours; the bin after a peak is skipped), then put in ascending frequency
//!    order. The noise floor is the mean power of the range without the peaks (each peak
//!    removes itself and three quarters of each neighbour), doubled.
//! 5. **Track.** For every peak above that floor, the peak frequency from the parabola through
//!    the three bins, `k + (y₀ − y₂)/(2(y₀ − 2y₁ + y₂))` bins, clamped to the range; notch `p`
//!    (the `p`-th peak by frequency) moves towards it through a PT1 at `4 Hz · m`, where
//!    `m = clamp(peak/floor, 1, 10)` (fast towards big peaks, slow away), and is redesigned.
//!
//! Steps 2–5 run once per averaged sample; the gyro goes through the `NOTCHES` notches (direct
//! form I, which tolerates coefficients that change under it) at every sample. The work per
//! sample is bounded (`O(W + NOTCHES²)` on an analysis sample, `O(NOTCHES)` on the others) and
//! nothing is allocated: window, bins and notches live in the state, sized by the const
//! generics.
//!
//! # Where it differs from Betaflight
//!
//! Betaflight spreads steps 3–5 over twelve loop iterations (four steps for each of three axes)
//! and so moves each axis's notches every 12 loops; here a state is one axis and everything runs
//! on each analysis sample, so the PT1 of step 5 uses that period, `D/fs`. The notches use the
//! bilinear design of [`notch`](crate::notch) at `Q` (scipy's `iirnotch`), where Betaflight's
//! use `α = sin w0/(2Q)`. The notches start spread evenly over the range, as Betaflight's do.

use num_complex::Complex;

use crate::biquad::Biquad;
use crate::error::{Error, count_in, positive};
use crate::filter::RateFilter;
use crate::notch;
use crate::real::Real;
use crate::response::{Evaluator, Response};

/// The damping of the sliding DFT (Betaflight's `SDFT_R`).
pub const SDFT_DAMPING: f64 = 0.9999;
/// The corner of the centre-frequency smoothing before its peak-height boost, Hz.
pub const SMOOTH_HZ: f64 = 4.0;

/// The settings of a [`DynamicNotch`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DynamicNotchConfig {
    /// The sample rate of the gyro, Hz.
    pub sample_rate_hz: f64,
    /// The lowest notch centre, Hz.
    pub min_hz: f64,
    /// The highest notch centre, Hz (below the Nyquist frequency).
    pub max_hz: f64,
    /// Quality factor of each notch, `centre / bandwidth` (Betaflight's `dyn_notch_q / 100`).
    pub q: f64,
}

impl DynamicNotchConfig {
    /// Betaflight's defaults (4.3 and later): 100–600 Hz, `Q = 3` (`dyn_notch_q = 300`); run it
    /// with three notches and a window of 72 (`DynamicNotch<T, 72, 3>`).
    pub fn betaflight(sample_rate_hz: f64) -> Self {
        Self {
            sample_rate_hz,
            min_hz: 100.0,
            max_hz: 600.0,
            q: 3.0,
        }
    }
}

/// The dynamic notch (module docs): a window of `WINDOW` averaged samples, `NOTCHES` notches.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DynamicNotch<T, const WINDOW: usize, const NOTCHES: usize> {
    sample_rate_hz: T,
    q: T,
    min_hz: T,
    max_hz: T,
    decimation: u32,
    decimation_rcp: T,
    resolution_hz: T,
    start_bin: usize,
    end_bin: usize,
    damping_pow_w: T,
    twiddle: [Complex<T>; WINDOW],
    update_period_s: T,
}

/// The state of a [`DynamicNotch`]: the averaging, the window and its DFT, the notches.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DynamicNotchState<T, const WINDOW: usize, const NOTCHES: usize> {
    sum: T,
    summed: u32,
    window: [T; WINDOW],
    head: usize,
    bins: [Complex<T>; WINDOW],
    centre_hz: [T; NOTCHES],
    sections: [Biquad<T>; NOTCHES],
    delay: [[T; 4]; NOTCHES],
}

impl<T: Real, const W: usize, const M: usize> DynamicNotchState<T, W, M> {
    /// The notch centres, Hz, in ascending order of the peaks they follow.
    pub fn centres_hz(&self) -> &[T; M] {
        &self.centre_hz
    }
}

impl<T: Real, const W: usize, const M: usize> DynamicNotch<T, W, M> {
    /// The filter for `config`. `WINDOW` must be 8 to 256 and `NOTCHES` 1 to 8, and the range
    /// must span at least three bins of the analysis (`fs/(D·WINDOW)` wide).
    pub fn new(config: DynamicNotchConfig) -> Result<Self, Error> {
        count_in("WINDOW", W, 8, 256)?;
        count_in("NOTCHES", M, 1, 8)?;
        let fs = positive("sample_rate_hz", config.sample_rate_hz)?;
        let (q, min_hz, max_hz) = notch::check_range(config.q, config.min_hz, config.max_hz, fs)?;
        let decimation = num_traits::Float::floor(fs / 2.0 / max_hz).max(1.0);
        let resolution_hz = fs / decimation / W as f64;
        let start_bin = (num_traits::Float::round(min_hz / resolution_hz) as usize).max(1);
        let end_bin = (num_traits::Float::round(max_hz / resolution_hz) as usize).min(W / 2 - 1);
        if end_bin < start_bin.saturating_add(2) {
            return Err(Error::OutOfRange {
                parameter: "max_hz",
                value: max_hz,
                min: min_hz + 2.0 * resolution_hz,
                max: fs / 2.0,
            });
        }
        let mut twiddle = [Complex::new(T::zero(), T::zero()); W];
        for (k, t) in twiddle.iter_mut().enumerate() {
            let phi = core::f64::consts::TAU * k as f64 / W as f64;
            *t = Complex::new(
                T::from_f64(SDFT_DAMPING * num_traits::Float::cos(phi)),
                T::from_f64(SDFT_DAMPING * num_traits::Float::sin(phi)),
            );
        }
        Ok(Self {
            sample_rate_hz: T::from_f64(fs),
            q: T::from_f64(q),
            min_hz: T::from_f64(min_hz),
            max_hz: T::from_f64(max_hz),
            decimation: decimation as u32,
            decimation_rcp: T::from_f64(1.0 / decimation),
            resolution_hz: T::from_f64(resolution_hz),
            start_bin,
            end_bin,
            damping_pow_w: T::from_f64(num_traits::Float::powi(SDFT_DAMPING, W as i32)),
            twiddle,
            update_period_s: T::from_f64(decimation / fs),
        })
    }

    /// Samples averaged into one analysis sample, `D`.
    pub fn decimation(&self) -> u32 {
        self.decimation
    }

    /// The width of one analysis bin, Hz.
    pub fn resolution_hz(&self) -> T {
        self.resolution_hz
    }

    /// The first and last bin of the range.
    pub fn bins(&self) -> (usize, usize) {
        (self.start_bin, self.end_bin)
    }

    /// The centre notch `p` starts at, Hz: the range split evenly.
    fn initial_centre_hz(&self, p: usize) -> T {
        let span = self.max_hz - self.min_hz;
        self.min_hz + span * (T::from_f64(p as f64 + 0.5) / T::from_f64(M as f64))
    }

    /// The response of the notches as they stand in `state` at `freq_hz`.
    pub fn response_in(&self, state: &DynamicNotchState<T, W, M>, freq_hz: T) -> Response<T> {
        let mut e = Evaluator::new(freq_hz, self.sample_rate_hz);
        for s in &state.sections {
            e.factor(s.b, [T::one(), s.a[0], s.a[1]]);
        }
        e.finish(freq_hz, self.sample_rate_hz)
    }

    /// One averaged sample into the sliding DFT, then peak tracking (steps 2–5).
    fn analyse(&self, s: &mut DynamicNotchState<T, W, M>, sample: T) {
        let old = s.window[s.head];
        s.window[s.head] = sample;
        s.head = (s.head + 1) % W;
        let delta = Complex::new(sample - self.damping_pow_w * old, T::zero());
        for k in self.start_bin - 1..=self.end_bin + 1 {
            s.bins[k] = self.twiddle[k] * (s.bins[k] + delta);
        }

        let half = T::from_f64(0.5);
        let mut power = [T::zero(); W];
        let mut total = T::zero();
        for k in self.start_bin..=self.end_bin {
            let y = s.bins[k] - (s.bins[k - 1] + s.bins[k + 1]) * half;
            power[k] = y.norm_sqr();
            total = total + power[k];
        }

        // The M largest local maxima, largest first; bin 0 marks "none".
        let mut peaks = [(0usize, T::zero()); M];
        let mut k = self.start_bin + 1;
        while k < self.end_bin {
            if power[k] > power[k - 1] && power[k] > power[k + 1] {
                if let Some(p) = peaks.iter().position(|&(_, v)| power[k] > v) {
                    peaks.copy_within(p..M - 1, p + 1);
                    peaks[p] = (k, power[k]);
                }
                k += 1; // the next bin cannot be a peak
            }
            k += 1;
        }
        // Ascending frequency, the empty slots last.
        let found = peaks.iter().filter(|p| p.0 != 0).count();
        peaks[..found].sort_unstable_by_key(|p| p.0);

        let three_quarters = T::from_f64(0.75);
        for &(b, v) in &peaks[..found] {
            total = total - v - three_quarters * (power[b - 1] + power[b + 1]);
        }
        let bins_left = (self.end_bin - self.start_bin + 1 - found) as f64;
        let floor = T::from_f64(2.0) * total / T::from_f64(bins_left);

        // Only peaks above the floor move their notch (a NaN floor moves none).
        for (p, &(b, v)) in peaks[..found]
            .iter()
            .enumerate()
            .filter(|(_, p)| p.1 > floor)
        {
            let (y0, y1, y2) = (power[b - 1], power[b], power[b + 1]);
            let denom = T::from_f64(2.0) * (y0 - y1 - y1 + y2);
            let mut bin = T::from_f64(b as f64);
            if denom != T::zero() {
                bin = bin + (y0 - y2) / denom;
            }
            let target = (bin * self.resolution_hz).max(self.min_hz).min(self.max_hz);
            let boost = (v / floor).max(T::one()).min(T::from_f64(10.0));
            let omega = T::TAU() * T::from_f64(SMOOTH_HZ) * boost * self.update_period_s;
            let gain = omega / (omega + T::one());
            s.centre_hz[p] = s.centre_hz[p] + gain * (target - s.centre_hz[p]);
            s.sections[p] = notch::section(s.centre_hz[p], self.q, self.sample_rate_hz);
        }
    }
}

/// The dynamic notch as a gyro-only rate filter. A gyro sample that is not finite gives NaN and
/// is left out of the analysis. The analytic response is that of the notches where
/// [`start`](RateFilter::start) puts them (spread over the range); the response of a running
/// filter is [`DynamicNotch::response_in`] its state.
impl<T: Real, const W: usize, const M: usize> RateFilter<T> for DynamicNotch<T, W, M> {
    type State = DynamicNotchState<T, W, M>;

    fn step(&self, s: &mut Self::State, gyro_rad_s: T, _accel_rad_s2: T) -> T {
        if !gyro_rad_s.is_finite() {
            return T::nan();
        }
        s.sum = s.sum + gyro_rad_s;
        s.summed += 1;
        if s.summed >= self.decimation {
            let mean = s.sum * self.decimation_rcp;
            s.sum = T::zero();
            s.summed = 0;
            self.analyse(s, mean);
        }
        let mut v = gyro_rad_s;
        for (section, z) in s.sections.iter().zip(s.delay.iter_mut()) {
            v = section.step(z, v);
        }
        v
    }

    /// The window full of `rate_rad_s` and its DFT the recursion's fixed point for a constant
    /// input, `X_k = t_k (1 − r^W) x / (1 − t_k)` with `t_k = r e^{j2πk/W}`; the notches
    /// spread over the range, their delay lines at the rate (unit gain at DC).
    fn start(&self, rate_rad_s: T) -> Self::State {
        let x = Complex::new(rate_rad_s * (T::one() - self.damping_pow_w), T::zero());
        let one = Complex::new(T::one(), T::zero());
        let mut bins = [Complex::new(T::zero(), T::zero()); W];
        for (b, &t) in bins.iter_mut().zip(&self.twiddle) {
            *b = t * x / (one - t);
        }
        let mut centre_hz = [T::zero(); M];
        let mut sections = [Biquad::default(); M];
        for p in 0..M {
            centre_hz[p] = self.initial_centre_hz(p);
            sections[p] = notch::section(centre_hz[p], self.q, self.sample_rate_hz);
        }
        DynamicNotchState {
            sum: T::zero(),
            summed: 0,
            window: [rate_rad_s; W],
            head: 0,
            bins,
            centre_hz,
            sections,
            delay: [[rate_rad_s; 4]; M],
        }
    }

    fn sample_rate_hz(&self) -> T {
        self.sample_rate_hz
    }

    fn uses_acceleration(&self) -> bool {
        false
    }

    fn gyro_response(&self, freq_hz: T) -> Response<T> {
        self.response_in(&self.start(T::zero()), freq_hz)
    }
}
