//! The optimal (model) filter: the steady-state Kalman filter of a discrete model designed on
//! the host (`gyroaid_analysis::optimal` from a platform; the Python package prints its
//! matrices), in a 4-state gyro-and-accelerometer form and a 3-state gyro-only form, each in
//! `double` and `float`.
//!
//! Written out item by item for cbindgen (which does not expand macros). Besides the pattern of
//! [`crate::filters`] each type has `_step_slice` (a block, in place allowed), `_steady_gain`
//! and `_crossover_hz`.

use core::ffi::c_int;

use gyroaid_core::RateFilter;
use gyroaid_core::Real;
use gyroaid_core::model_kalman::{DiscreteModel, ModelKalman};

use crate::error::{
    GYROAID_ERR_H, GYROAID_ERR_PHI, GYROAID_ERR_Q_PROCESS, GYROAID_ERR_R_MEASUREMENT, model_code,
};
use crate::handle;

/// States of [`gyroaid_optimal`]: rate, angular acceleration, gyro and accelerometer bandwidth
/// states (the model of a platform with first-order sensors).
pub const GYROAID_OPTIMAL_STATES: usize = 4;
/// Measurements of [`gyroaid_optimal`]: gyro, angular acceleration.
pub const GYROAID_OPTIMAL_MEASUREMENTS: usize = 2;
/// States of [`gyroaid_optimal_gyro`]: rate, angular acceleration, gyro bandwidth state.
pub const GYROAID_OPTIMAL_GYRO_STATES: usize = 3;

/// The matrices as read from C (`None`: a NULL pointer).
type Matrices<const N: usize, const M: usize> = (
    Option<[[f64; N]; N]>,
    Option<[[f64; N]; N]>,
    Option<[[f64; N]; M]>,
    Option<[[f64; M]; M]>,
);

/// The filter of the model, or the code of the parameter at fault.
fn design<T: Real, const N: usize, const M: usize>(
    sample_period_s: f64,
    (phi, q, h, r): Matrices<N, M>,
) -> Result<ModelKalman<T, N, M>, c_int> {
    let model = DiscreteModel {
        sample_period_s,
        phi: phi.ok_or(GYROAID_ERR_PHI)?,
        q: q.ok_or(GYROAID_ERR_Q_PROCESS)?,
        h: h.ok_or(GYROAID_ERR_H)?,
        r: r.ok_or(GYROAID_ERR_R_MEASUREMENT)?,
    };
    ModelKalman::new(&model).map_err(model_code)
}

/// Words (`uint64_t`) of storage in a [`gyroaid_optimal`]; its size is `8 * (GYROAID_OPTIMAL_WORDS + 1)` bytes.
pub const GYROAID_OPTIMAL_WORDS: usize = 212;

/// The optimal (model) filter of a gyro and an angular acceleration: the steady-state Kalman
/// filter of a discrete model with 4 states (state 0 the rate, rad/s) and 2 measurements
/// (`[gyro rad/s, angular acceleration rad/s²]`), `x_k = A x_{k−1} + K z_k`, 24
/// multiply-adds per step. The host designs the model (docs/c-api.md); init solves its
/// Riccati equation. A NaN measurement is missing: with one present the filter updates
/// with it alone, with none it predicts.
///
/// Double precision arithmetic; the Riccati solve and the frequency-response getters run in double. Caller-owned
/// (static or stack), no heap; initialize with [`gyroaid_optimal_init`]. The fields are private to the
/// library.
#[repr(C)]
#[allow(non_camel_case_types)]
pub struct gyroaid_optimal {
    tag: u32,
    reserved: u32,
    words: [u64; GYROAID_OPTIMAL_WORDS],
}

crate::handle!(gyroaid_optimal, GYROAID_OPTIMAL_WORDS, f64, ModelKalman<f64, 4, 2>);

/// Initializes a [`gyroaid_optimal`] from its discrete model (every matrix row-major, SI units, state 0
/// the rate), the steady Kalman filter of `x_{k+1} = Φ x_k + w_k`, `z_k = H x_k + v_k`:
///
/// * `sample_period_s`: sample period `T`, s;
/// * `phi`: `Φ`, 4 × 4 doubles;
/// * `q_process`: `Q = E[w wᵀ]`, 4 × 4 doubles (symmetric, positive semi-definite);
/// * `h`: `H`, 2 × 4 doubles (row 0 the gyro, row 1 the angular acceleration);
/// * `r_measurement`: `R = E[v vᵀ]`, 2 × 2 doubles (symmetric positive definite);
/// * `x0`: the initial rate, rad/s (the filter starts at its steady state for a constant gyro
///   `x0` and zero angular acceleration).
///
/// Solves the Riccati equation (a few hundred microseconds, no heap; a few kilobytes of stack).
/// Returns `GYROAID_OK` (0) or a negative error code naming the parameter
/// (`GYROAID_ERR_PHI`, `GYROAID_ERR_Q_PROCESS`, `GYROAID_ERR_H`, `GYROAID_ERR_R_MEASUREMENT`,
/// `GYROAID_ERR_NO_CONVERGENCE` for a model without a stable steady filter).
///
/// # Safety
///
/// `f` is NULL or points to writable, aligned memory for a `gyroaid_optimal`; each matrix pointer is NULL
/// or points to as many readable doubles as stated.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn gyroaid_optimal_init(
    f: *mut gyroaid_optimal,
    sample_period_s: f64,
    phi: *const f64,
    q_process: *const f64,
    h: *const f64,
    r_measurement: *const f64,
    x0: f64,
) -> c_int {
    // SAFETY: the pointers' contract is handle::matrix's.
    let model = unsafe {
        (
            handle::matrix(phi),
            handle::matrix(q_process),
            handle::matrix(h),
            handle::matrix(r_measurement),
        )
    };
    // SAFETY: the caller's contract is handle::init_with's.
    unsafe { handle::init_with(f, design(sample_period_s, model), x0) }
}

/// One step: the gyro rate `gyro_rad_s` (rad/s) and the angular acceleration `alpha_rad_s2`
/// (rad/s²) measured at the same instant (NaN when missing); returns the rate estimate, rad/s.
/// NaN when `f` is NULL or not initialized.
///
/// # Safety
///
/// `f` is NULL or points to a `gyroaid_optimal` that is zeroed or was passed to an init function (or is
/// a bitwise copy of one), not accessed concurrently.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn gyroaid_optimal_step(
    f: *mut gyroaid_optimal,
    gyro_rad_s: f64,
    alpha_rad_s2: f64,
) -> f64 {
    // SAFETY: the caller's contract is handle::step's.
    unsafe { handle::step(f, gyro_rad_s, alpha_rad_s2) }
}

/// Runs `n` samples: `out_rad_s[k]` from `gyro_rad_s[k]` and `alpha_rad_s2[k]` (`alpha_rad_s2` NULL: every angular acceleration missing),
/// exactly as `n` calls of [`gyroaid_optimal_step`]. `out_rad_s` may be one of the inputs (in place).
/// Returns `GYROAID_OK`, `GYROAID_ERR_NULL` (`f`, or with `n > 0` `gyro_rad_s` or
/// `out_rad_s`, NULL) or `GYROAID_ERR_NOT_INITIALIZED`; on an error nothing is written.
///
/// # Safety
///
/// As [`gyroaid_optimal_step`]; the arrays hold `n` doubles each (`alpha_rad_s2` may be NULL).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn gyroaid_optimal_step_slice(
    f: *mut gyroaid_optimal,
    gyro_rad_s: *const f64,
    alpha_rad_s2: *const f64,
    out_rad_s: *mut f64,
    n: usize,
) -> c_int {
    // SAFETY: the caller's contract is handle::step_slice's.
    unsafe { handle::step_slice(f, gyro_rad_s, alpha_rad_s2, out_rad_s, n) }
}

/// Restarts the estimate at `x0` (rad/s) as the init function did, keeping the configuration.
/// Returns `GYROAID_OK`, `GYROAID_ERR_NULL`, `GYROAID_ERR_NOT_INITIALIZED` or `GYROAID_ERR_X0`.
///
/// # Safety
///
/// As [`gyroaid_optimal_step`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn gyroaid_optimal_reset(f: *mut gyroaid_optimal, x0: f64) -> c_int {
    // SAFETY: the caller's contract is handle::reset's.
    unsafe { handle::reset(f, x0) }
}

/// The steady gain of the rate on the gyro innovation, `K[0][0]` (1); NaN when `f` is NULL or
/// not initialized.
///
/// # Safety
///
/// As [`gyroaid_optimal_step`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn gyroaid_optimal_steady_gain(f: *const gyroaid_optimal) -> f64 {
    // SAFETY: the caller's contract is handle::filter's.
    unsafe { handle::filter(f) }
        .and_then(|k| k.steady_gain())
        .unwrap_or(f64::NAN)
}

/// The gyro/accelerometer crossover, Hz: the lowest frequency at which the gyro path's gain
/// falls to 1/√2 (−3 dB); below it the gyro carries the rate, above it the accelerometers.
/// NaN when the gain stays above 1/√2 up to Nyquist, or `f` is NULL or not initialized. A
/// search over the frequency response (about a millisecond): call it at init, not per step.
///
/// # Safety
///
/// As [`gyroaid_optimal_step`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn gyroaid_optimal_crossover_hz(f: *const gyroaid_optimal) -> f64 {
    // SAFETY: the caller's contract is handle::filter's.
    unsafe { handle::filter(f) }
        .and_then(|k| k.crossover_hz())
        .unwrap_or(f64::NAN)
}

/// Words (`uint64_t`) of storage in a [`gyroaid_optimal_f32`]; its size is `8 * (GYROAID_OPTIMAL_F32_WORDS + 1)` bytes.
pub const GYROAID_OPTIMAL_F32_WORDS: usize = 178;

/// The optimal (model) filter of a gyro and an angular acceleration: the steady-state Kalman
/// filter of a discrete model with 4 states (state 0 the rate, rad/s) and 2 measurements
/// (`[gyro rad/s, angular acceleration rad/s²]`), `x_k = A x_{k−1} + K z_k`, 24
/// multiply-adds per step. The host designs the model (docs/c-api.md); init solves its
/// Riccati equation. A NaN measurement is missing: with one present the filter updates
/// with it alone, with none it predicts.
///
/// Single precision (`float`) arithmetic; the Riccati solve and the frequency-response getters run in double. Caller-owned
/// (static or stack), no heap; initialize with [`gyroaid_optimal_f32_init`]. The fields are private to the
/// library.
#[repr(C)]
#[allow(non_camel_case_types)]
pub struct gyroaid_optimal_f32 {
    tag: u32,
    reserved: u32,
    words: [u64; GYROAID_OPTIMAL_F32_WORDS],
}

crate::handle!(gyroaid_optimal_f32, GYROAID_OPTIMAL_F32_WORDS, f32, ModelKalman<f32, 4, 2>);

/// Initializes a [`gyroaid_optimal_f32`] from its discrete model (every matrix row-major, SI units, state 0
/// the rate), the steady Kalman filter of `x_{k+1} = Φ x_k + w_k`, `z_k = H x_k + v_k`:
///
/// * `sample_period_s`: sample period `T`, s;
/// * `phi`: `Φ`, 4 × 4 doubles;
/// * `q_process`: `Q = E[w wᵀ]`, 4 × 4 doubles (symmetric, positive semi-definite);
/// * `h`: `H`, 2 × 4 doubles (row 0 the gyro, row 1 the angular acceleration);
/// * `r_measurement`: `R = E[v vᵀ]`, 2 × 2 doubles (symmetric positive definite);
/// * `x0`: the initial rate, rad/s (the filter starts at its steady state for a constant gyro
///   `x0` and zero angular acceleration).
///
/// Solves the Riccati equation (a few hundred microseconds, no heap; a few kilobytes of stack).
/// Returns `GYROAID_OK` (0) or a negative error code naming the parameter
/// (`GYROAID_ERR_PHI`, `GYROAID_ERR_Q_PROCESS`, `GYROAID_ERR_H`, `GYROAID_ERR_R_MEASUREMENT`,
/// `GYROAID_ERR_NO_CONVERGENCE` for a model without a stable steady filter).
///
/// # Safety
///
/// `f` is NULL or points to writable, aligned memory for a `gyroaid_optimal_f32`; each matrix pointer is NULL
/// or points to as many readable doubles as stated.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn gyroaid_optimal_f32_init(
    f: *mut gyroaid_optimal_f32,
    sample_period_s: f64,
    phi: *const f64,
    q_process: *const f64,
    h: *const f64,
    r_measurement: *const f64,
    x0: f32,
) -> c_int {
    // SAFETY: the pointers' contract is handle::matrix's.
    let model = unsafe {
        (
            handle::matrix(phi),
            handle::matrix(q_process),
            handle::matrix(h),
            handle::matrix(r_measurement),
        )
    };
    // SAFETY: the caller's contract is handle::init_with's.
    unsafe { handle::init_with(f, design(sample_period_s, model), x0) }
}

/// One step: the gyro rate `gyro_rad_s` (rad/s) and the angular acceleration `alpha_rad_s2`
/// (rad/s²) measured at the same instant (NaN when missing); returns the rate estimate, rad/s.
/// NaN when `f` is NULL or not initialized.
///
/// # Safety
///
/// `f` is NULL or points to a `gyroaid_optimal_f32` that is zeroed or was passed to an init function (or is
/// a bitwise copy of one), not accessed concurrently.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn gyroaid_optimal_f32_step(
    f: *mut gyroaid_optimal_f32,
    gyro_rad_s: f32,
    alpha_rad_s2: f32,
) -> f32 {
    // SAFETY: the caller's contract is handle::step's.
    unsafe { handle::step(f, gyro_rad_s, alpha_rad_s2) }
}

/// Runs `n` samples: `out_rad_s[k]` from `gyro_rad_s[k]` and `alpha_rad_s2[k]` (`alpha_rad_s2` NULL: every angular acceleration missing),
/// exactly as `n` calls of [`gyroaid_optimal_f32_step`]. `out_rad_s` may be one of the inputs (in place).
/// Returns `GYROAID_OK`, `GYROAID_ERR_NULL` (`f`, or with `n > 0` `gyro_rad_s` or
/// `out_rad_s`, NULL) or `GYROAID_ERR_NOT_INITIALIZED`; on an error nothing is written.
///
/// # Safety
///
/// As [`gyroaid_optimal_f32_step`]; the arrays hold `n` floats each (`alpha_rad_s2` may be NULL).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn gyroaid_optimal_f32_step_slice(
    f: *mut gyroaid_optimal_f32,
    gyro_rad_s: *const f32,
    alpha_rad_s2: *const f32,
    out_rad_s: *mut f32,
    n: usize,
) -> c_int {
    // SAFETY: the caller's contract is handle::step_slice's.
    unsafe { handle::step_slice(f, gyro_rad_s, alpha_rad_s2, out_rad_s, n) }
}

/// Restarts the estimate at `x0` (rad/s) as the init function did, keeping the configuration.
/// Returns `GYROAID_OK`, `GYROAID_ERR_NULL`, `GYROAID_ERR_NOT_INITIALIZED` or `GYROAID_ERR_X0`.
///
/// # Safety
///
/// As [`gyroaid_optimal_f32_step`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn gyroaid_optimal_f32_reset(f: *mut gyroaid_optimal_f32, x0: f32) -> c_int {
    // SAFETY: the caller's contract is handle::reset's.
    unsafe { handle::reset(f, x0) }
}

/// The steady gain of the rate on the gyro innovation, `K[0][0]` (1); NaN when `f` is NULL or
/// not initialized.
///
/// # Safety
///
/// As [`gyroaid_optimal_f32_step`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn gyroaid_optimal_f32_steady_gain(f: *const gyroaid_optimal_f32) -> f32 {
    // SAFETY: the caller's contract is handle::filter's.
    unsafe { handle::filter(f) }
        .and_then(|k| k.steady_gain())
        .unwrap_or(f32::NAN)
}

/// The gyro/accelerometer crossover, Hz: the lowest frequency at which the gyro path's gain
/// falls to 1/√2 (−3 dB); below it the gyro carries the rate, above it the accelerometers.
/// NaN when the gain stays above 1/√2 up to Nyquist, or `f` is NULL or not initialized. A
/// search over the frequency response (about a millisecond): call it at init, not per step.
///
/// # Safety
///
/// As [`gyroaid_optimal_f32_step`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn gyroaid_optimal_f32_crossover_hz(f: *const gyroaid_optimal_f32) -> f32 {
    // SAFETY: the caller's contract is handle::filter's.
    unsafe { handle::filter(f) }
        .and_then(|k| k.crossover_hz())
        .unwrap_or(f32::NAN)
}

/// Words (`uint64_t`) of storage in a [`gyroaid_optimal_gyro`]; its size is `8 * (GYROAID_OPTIMAL_GYRO_WORDS + 1)` bytes.
pub const GYROAID_OPTIMAL_GYRO_WORDS: usize = 109;

/// The optimal (model) filter of a gyro alone: the steady-state Kalman filter of a discrete
/// model with 3 states (state 0 the rate, rad/s) and the gyro as its one measurement,
/// `x_k = A x_{k−1} + K z_k`, 12 multiply-adds per step. The host designs the model
/// (docs/c-api.md); init solves its Riccati equation. A NaN gyro sample predicts only.
///
/// Double precision arithmetic; the Riccati solve and the frequency-response getters run in double. Caller-owned
/// (static or stack), no heap; initialize with [`gyroaid_optimal_gyro_init`]. The fields are private to the
/// library.
#[repr(C)]
#[allow(non_camel_case_types)]
pub struct gyroaid_optimal_gyro {
    tag: u32,
    reserved: u32,
    words: [u64; GYROAID_OPTIMAL_GYRO_WORDS],
}

crate::handle!(gyroaid_optimal_gyro, GYROAID_OPTIMAL_GYRO_WORDS, f64, ModelKalman<f64, 3, 1>);

/// Initializes a [`gyroaid_optimal_gyro`] from its discrete model (every matrix row-major, SI units, state 0
/// the rate), the steady Kalman filter of `x_{k+1} = Φ x_k + w_k`, `z_k = H x_k + v_k`:
///
/// * `sample_period_s`: sample period `T`, s;
/// * `phi`: `Φ`, 3 × 3 doubles;
/// * `q_process`: `Q = E[w wᵀ]`, 3 × 3 doubles (symmetric, positive semi-definite);
/// * `h`: `H`, 1 × 3 doubles (row 0 the gyro);
/// * `r_measurement`: `R = E[v vᵀ]`, 1 × 1 doubles (symmetric positive definite);
/// * `x0`: the initial rate, rad/s (the filter starts at its steady state for a constant gyro
///   `x0`).
///
/// Solves the Riccati equation (a few hundred microseconds, no heap; a few kilobytes of stack).
/// Returns `GYROAID_OK` (0) or a negative error code naming the parameter
/// (`GYROAID_ERR_PHI`, `GYROAID_ERR_Q_PROCESS`, `GYROAID_ERR_H`, `GYROAID_ERR_R_MEASUREMENT`,
/// `GYROAID_ERR_NO_CONVERGENCE` for a model without a stable steady filter).
///
/// # Safety
///
/// `f` is NULL or points to writable, aligned memory for a `gyroaid_optimal_gyro`; each matrix pointer is NULL
/// or points to as many readable doubles as stated.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn gyroaid_optimal_gyro_init(
    f: *mut gyroaid_optimal_gyro,
    sample_period_s: f64,
    phi: *const f64,
    q_process: *const f64,
    h: *const f64,
    r_measurement: *const f64,
    x0: f64,
) -> c_int {
    // SAFETY: the pointers' contract is handle::matrix's.
    let model = unsafe {
        (
            handle::matrix(phi),
            handle::matrix(q_process),
            handle::matrix(h),
            handle::matrix(r_measurement),
        )
    };
    // SAFETY: the caller's contract is handle::init_with's.
    unsafe { handle::init_with(f, design(sample_period_s, model), x0) }
}

/// One step: the gyro rate `gyro_rad_s` (rad/s, NaN when missing); returns the rate
/// estimate, rad/s. NaN when `f` is NULL or not initialized.
///
/// # Safety
///
/// `f` is NULL or points to a `gyroaid_optimal_gyro` that is zeroed or was passed to an init function (or is
/// a bitwise copy of one), not accessed concurrently.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn gyroaid_optimal_gyro_step(
    f: *mut gyroaid_optimal_gyro,
    gyro_rad_s: f64,
) -> f64 {
    // SAFETY: the caller's contract is handle::step's.
    unsafe { handle::step(f, gyro_rad_s, f64::NAN) }
}

/// Runs `n` samples: `out_rad_s[k]` from `gyro_rad_s[k]`, exactly as `n` calls of
/// [`gyroaid_optimal_gyro_step`]. `out_rad_s` may be `gyro_rad_s` (in place). Returns `GYROAID_OK`,
/// `GYROAID_ERR_NULL` (`f`, or with `n > 0` an array, NULL) or `GYROAID_ERR_NOT_INITIALIZED`;
/// on an error nothing is written.
///
/// # Safety
///
/// As [`gyroaid_optimal_gyro_step`]; the arrays hold `n` doubles each.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn gyroaid_optimal_gyro_step_slice(
    f: *mut gyroaid_optimal_gyro,
    gyro_rad_s: *const f64,
    out_rad_s: *mut f64,
    n: usize,
) -> c_int {
    // SAFETY: the caller's contract is handle::step_slice's.
    unsafe { handle::step_slice(f, gyro_rad_s, core::ptr::null(), out_rad_s, n) }
}

/// Restarts the estimate at `x0` (rad/s) as the init function did, keeping the configuration.
/// Returns `GYROAID_OK`, `GYROAID_ERR_NULL`, `GYROAID_ERR_NOT_INITIALIZED` or `GYROAID_ERR_X0`.
///
/// # Safety
///
/// As [`gyroaid_optimal_gyro_step`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn gyroaid_optimal_gyro_reset(
    f: *mut gyroaid_optimal_gyro,
    x0: f64,
) -> c_int {
    // SAFETY: the caller's contract is handle::reset's.
    unsafe { handle::reset(f, x0) }
}

/// The steady gain of the rate on the gyro innovation, `K[0][0]` (1); NaN when `f` is NULL or
/// not initialized.
///
/// # Safety
///
/// As [`gyroaid_optimal_gyro_step`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn gyroaid_optimal_gyro_steady_gain(f: *const gyroaid_optimal_gyro) -> f64 {
    // SAFETY: the caller's contract is handle::filter's.
    unsafe { handle::filter(f) }
        .and_then(|k| k.steady_gain())
        .unwrap_or(f64::NAN)
}

/// The crossover, Hz: always NaN for the gyro-only filter (nothing to cross over to; kept
/// so that code written for [`gyroaid_optimal`] compiles against either).
///
/// # Safety
///
/// As [`gyroaid_optimal_gyro_step`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn gyroaid_optimal_gyro_crossover_hz(f: *const gyroaid_optimal_gyro) -> f64 {
    // SAFETY: the caller's contract is handle::filter's.
    unsafe { handle::filter(f) }
        .and_then(|k| k.crossover_hz())
        .unwrap_or(f64::NAN)
}

/// Words (`uint64_t`) of storage in a [`gyroaid_optimal_gyro_f32`]; its size is `8 * (GYROAID_OPTIMAL_GYRO_F32_WORDS + 1)` bytes.
pub const GYROAID_OPTIMAL_GYRO_F32_WORDS: usize = 92;

/// The optimal (model) filter of a gyro alone: the steady-state Kalman filter of a discrete
/// model with 3 states (state 0 the rate, rad/s) and the gyro as its one measurement,
/// `x_k = A x_{k−1} + K z_k`, 12 multiply-adds per step. The host designs the model
/// (docs/c-api.md); init solves its Riccati equation. A NaN gyro sample predicts only.
///
/// Single precision (`float`) arithmetic; the Riccati solve and the frequency-response getters run in double. Caller-owned
/// (static or stack), no heap; initialize with [`gyroaid_optimal_gyro_f32_init`]. The fields are private to the
/// library.
#[repr(C)]
#[allow(non_camel_case_types)]
pub struct gyroaid_optimal_gyro_f32 {
    tag: u32,
    reserved: u32,
    words: [u64; GYROAID_OPTIMAL_GYRO_F32_WORDS],
}

crate::handle!(gyroaid_optimal_gyro_f32, GYROAID_OPTIMAL_GYRO_F32_WORDS, f32, ModelKalman<f32, 3, 1>);

/// Initializes a [`gyroaid_optimal_gyro_f32`] from its discrete model (every matrix row-major, SI units, state 0
/// the rate), the steady Kalman filter of `x_{k+1} = Φ x_k + w_k`, `z_k = H x_k + v_k`:
///
/// * `sample_period_s`: sample period `T`, s;
/// * `phi`: `Φ`, 3 × 3 doubles;
/// * `q_process`: `Q = E[w wᵀ]`, 3 × 3 doubles (symmetric, positive semi-definite);
/// * `h`: `H`, 1 × 3 doubles (row 0 the gyro);
/// * `r_measurement`: `R = E[v vᵀ]`, 1 × 1 doubles (symmetric positive definite);
/// * `x0`: the initial rate, rad/s (the filter starts at its steady state for a constant gyro
///   `x0`).
///
/// Solves the Riccati equation (a few hundred microseconds, no heap; a few kilobytes of stack).
/// Returns `GYROAID_OK` (0) or a negative error code naming the parameter
/// (`GYROAID_ERR_PHI`, `GYROAID_ERR_Q_PROCESS`, `GYROAID_ERR_H`, `GYROAID_ERR_R_MEASUREMENT`,
/// `GYROAID_ERR_NO_CONVERGENCE` for a model without a stable steady filter).
///
/// # Safety
///
/// `f` is NULL or points to writable, aligned memory for a `gyroaid_optimal_gyro_f32`; each matrix pointer is NULL
/// or points to as many readable doubles as stated.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn gyroaid_optimal_gyro_f32_init(
    f: *mut gyroaid_optimal_gyro_f32,
    sample_period_s: f64,
    phi: *const f64,
    q_process: *const f64,
    h: *const f64,
    r_measurement: *const f64,
    x0: f32,
) -> c_int {
    // SAFETY: the pointers' contract is handle::matrix's.
    let model = unsafe {
        (
            handle::matrix(phi),
            handle::matrix(q_process),
            handle::matrix(h),
            handle::matrix(r_measurement),
        )
    };
    // SAFETY: the caller's contract is handle::init_with's.
    unsafe { handle::init_with(f, design(sample_period_s, model), x0) }
}

/// One step: the gyro rate `gyro_rad_s` (rad/s, NaN when missing); returns the rate
/// estimate, rad/s. NaN when `f` is NULL or not initialized.
///
/// # Safety
///
/// `f` is NULL or points to a `gyroaid_optimal_gyro_f32` that is zeroed or was passed to an init function (or is
/// a bitwise copy of one), not accessed concurrently.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn gyroaid_optimal_gyro_f32_step(
    f: *mut gyroaid_optimal_gyro_f32,
    gyro_rad_s: f32,
) -> f32 {
    // SAFETY: the caller's contract is handle::step's.
    unsafe { handle::step(f, gyro_rad_s, f32::NAN) }
}

/// Runs `n` samples: `out_rad_s[k]` from `gyro_rad_s[k]`, exactly as `n` calls of
/// [`gyroaid_optimal_gyro_f32_step`]. `out_rad_s` may be `gyro_rad_s` (in place). Returns `GYROAID_OK`,
/// `GYROAID_ERR_NULL` (`f`, or with `n > 0` an array, NULL) or `GYROAID_ERR_NOT_INITIALIZED`;
/// on an error nothing is written.
///
/// # Safety
///
/// As [`gyroaid_optimal_gyro_f32_step`]; the arrays hold `n` floats each.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn gyroaid_optimal_gyro_f32_step_slice(
    f: *mut gyroaid_optimal_gyro_f32,
    gyro_rad_s: *const f32,
    out_rad_s: *mut f32,
    n: usize,
) -> c_int {
    // SAFETY: the caller's contract is handle::step_slice's.
    unsafe { handle::step_slice(f, gyro_rad_s, core::ptr::null(), out_rad_s, n) }
}

/// Restarts the estimate at `x0` (rad/s) as the init function did, keeping the configuration.
/// Returns `GYROAID_OK`, `GYROAID_ERR_NULL`, `GYROAID_ERR_NOT_INITIALIZED` or `GYROAID_ERR_X0`.
///
/// # Safety
///
/// As [`gyroaid_optimal_gyro_f32_step`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn gyroaid_optimal_gyro_f32_reset(
    f: *mut gyroaid_optimal_gyro_f32,
    x0: f32,
) -> c_int {
    // SAFETY: the caller's contract is handle::reset's.
    unsafe { handle::reset(f, x0) }
}

/// The steady gain of the rate on the gyro innovation, `K[0][0]` (1); NaN when `f` is NULL or
/// not initialized.
///
/// # Safety
///
/// As [`gyroaid_optimal_gyro_f32_step`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn gyroaid_optimal_gyro_f32_steady_gain(
    f: *const gyroaid_optimal_gyro_f32,
) -> f32 {
    // SAFETY: the caller's contract is handle::filter's.
    unsafe { handle::filter(f) }
        .and_then(|k| k.steady_gain())
        .unwrap_or(f32::NAN)
}

/// The crossover, Hz: always NaN for the gyro-only filter (nothing to cross over to; kept
/// so that code written for [`gyroaid_optimal`] compiles against either).
///
/// # Safety
///
/// As [`gyroaid_optimal_gyro_f32_step`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn gyroaid_optimal_gyro_f32_crossover_hz(
    f: *const gyroaid_optimal_gyro_f32,
) -> f32 {
    // SAFETY: the caller's contract is handle::filter's.
    unsafe { handle::filter(f) }
        .and_then(|k| k.crossover_hz())
        .unwrap_or(f32::NAN)
}
