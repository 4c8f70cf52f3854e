//! The caller-owned storage behind the C structs: a filter configuration and its state written
//! into the struct's words, and a tag that says the words hold one.
//!
//! Every exported struct is `#[repr(C)] { u32 tag; u32 reserved; u64 words[N] }`. A successful
//! init writes a [`Slot`] (the core filter and its [`RateFilter::State`]) into `words` and sets
//! the tag; an init that fails clears the tag first, so a step on a filter whose init failed
//! returns NaN instead of running on garbage. The core types are plain `Copy` data (floats and
//! counters, no pointers), so C may copy the struct bitwise.
//!
//! All the unsafe code of the crate is here: the exported functions take raw pointers from C.

use core::ffi::c_int;

use gyroaid_core::{Error, RateFilter, Real};
use num_traits::Float;

use crate::error::{
    GYROAID_ERR_NOT_INITIALIZED, GYROAID_ERR_NULL, GYROAID_ERR_X0, GYROAID_OK, code,
};

/// The tag of a struct that holds a filter ("gyro").
const TAG: u32 = 0x6779_726f;

/// A filter and its state, as stored in a struct's words.
#[derive(Clone, Copy)]
pub(crate) struct Slot<F, S> {
    pub(crate) filter: F,
    pub(crate) state: S,
}

/// The slot a handle stores.
pub(crate) type SlotOf<H> = Slot<<H as Handle>::F, StateOf<H>>;
/// The state of the filter a handle stores.
pub(crate) type StateOf<H> = <<H as Handle>::F as RateFilter<<H as Handle>::T>>::State;

/// A C struct holding one filter of type `F` over the scalar `T`.
///
/// # Safety
///
/// `tag` and `words` must return pointers into `*this` (the struct's tag and words), and the
/// words must be large and aligned enough for a [`SlotOf<Self>`] (checked at compile time by
/// [`handle!`](crate::handle)).
pub(crate) unsafe trait Handle {
    /// The scalar of the filter.
    type T: Real;
    /// The core filter.
    type F: RateFilter<Self::T> + Copy;
    /// The tag field of `*this` (`this` is valid).
    fn tag(this: *mut Self) -> *mut u32;
    /// The start of the words of `*this` (`this` is valid).
    fn words(this: *mut Self) -> *mut SlotOf<Self>;
}

/// Implements [`Handle`] for a C struct with fields `tag`, `reserved`, `words`, checks at
/// compile time that the words hold the filter and its state, and gives the struct the
/// `check_size` the tests print. Every struct's Rust-side items come from here; the exported
/// functions and the struct itself are written out, because cbindgen reads the source as
/// written and does not expand macros.
#[macro_export]
#[doc(hidden)]
macro_rules! handle {
    ($c:ident, $words:ident, $t:ty, $f:ty) => {
        // SAFETY: the pointers are to the struct's own fields; the assertions below check size
        // and alignment of the words.
        unsafe impl $crate::handle::Handle for $c {
            type T = $t;
            type F = $f;
            fn tag(this: *mut Self) -> *mut u32 {
                // SAFETY: `this` is valid (the trait's contract); no reference is made.
                unsafe { &raw mut (*this).tag }
            }
            fn words(this: *mut Self) -> *mut $crate::handle::SlotOf<Self> {
                // SAFETY: as above.
                unsafe { (&raw mut (*this).words).cast() }
            }
        }
        const _: () = {
            type S = $crate::handle::SlotOf<$c>;
            assert!(core::mem::size_of::<S>() <= 8 * $words);
            assert!(core::mem::align_of::<S>() <= core::mem::align_of::<u64>());
        };
        impl $c {
            /// The slot's size in bytes and the words it has, for the Rust tests.
            #[cfg(test)]
            pub(crate) fn check_size() -> (usize, usize) {
                (core::mem::size_of::<$crate::handle::SlotOf<Self>>(), $words)
            }
        }
    };
}

/// Initializes `*this` with `filter` started at `x0`: the tag is cleared first, set only when
/// every check passed. Returns `GYROAID_OK` or the error code.
///
/// # Safety
///
/// `this` is NULL or points to writable memory for a `H`, aligned as `H`.
pub(crate) unsafe fn init<H: Handle>(this: *mut H, filter: Result<H::F, Error>, x0: H::T) -> c_int {
    // SAFETY: the caller's contract is init_with's.
    unsafe { init_with(this, filter.map_err(code), x0) }
}

/// [`init`] with the error already a code (for parameters the core's names do not map to).
///
/// # Safety
///
/// As [`init`].
pub(crate) unsafe fn init_with<H: Handle>(
    this: *mut H,
    filter: Result<H::F, c_int>,
    x0: H::T,
) -> c_int {
    if this.is_null() {
        return GYROAID_ERR_NULL;
    }
    // SAFETY: `this` is non-null, writable and aligned (the caller's contract).
    unsafe { H::tag(this).write(0) };
    let filter = match filter {
        Ok(f) => f,
        Err(e) => return e,
    };
    if !x0.is_finite() {
        return GYROAID_ERR_X0;
    }
    let slot = Slot {
        filter,
        state: filter.start(x0),
    };
    // SAFETY: the words are large and aligned enough for the slot (Handle's contract); `write`
    // does not read the old, possibly uninitialized, contents.
    unsafe {
        H::words(this).write(slot);
        H::tag(this).write(TAG);
    }
    GYROAID_OK
}

/// The slot of an initialized `*this`; `None` when `this` is NULL or not initialized.
///
/// # Safety
///
/// `this` is NULL or points to a `H` that is zeroed, was passed to [`init`], or is a bitwise
/// copy of one that was; no other reference to it is live for `'a`.
pub(crate) unsafe fn slot<'a, H: Handle>(this: *mut H) -> Option<&'a mut SlotOf<H>> {
    if this.is_null() {
        return None;
    }
    // SAFETY: `this` is valid and its tag initialized (the caller's contract).
    if unsafe { H::tag(this).read() } != TAG {
        return None;
    }
    // SAFETY: the tag is set only after `init` wrote a slot into the words, and nothing but
    // this module writes them.
    Some(unsafe { &mut *H::words(this) })
}

/// One step of the filter in `*this`; NaN when `this` is NULL or not initialized.
///
/// # Safety
///
/// As [`slot`].
#[inline(always)]
pub(crate) unsafe fn step<H: Handle>(this: *mut H, gyro_rad_s: H::T, accel_rad_s2: H::T) -> H::T {
    // SAFETY: the caller's contract is slot's.
    match unsafe { slot(this) } {
        Some(s) => s.filter.step(&mut s.state, gyro_rad_s, accel_rad_s2),
        None => H::T::nan(),
    }
}

/// Restarts the filter in `*this` at `x0` (as init did), keeping its configuration.
///
/// # Safety
///
/// As [`slot`].
pub(crate) unsafe fn reset<H: Handle>(this: *mut H, x0: H::T) -> c_int {
    if this.is_null() {
        return GYROAID_ERR_NULL;
    }
    // SAFETY: the caller's contract is slot's.
    let Some(s) = (unsafe { slot(this) }) else {
        return GYROAID_ERR_NOT_INITIALIZED;
    };
    if !x0.is_finite() {
        return GYROAID_ERR_X0;
    }
    s.state = s.filter.start(x0);
    GYROAID_OK
}

/// Reads the state of the filter in `*this`; `None` when NULL or not initialized.
///
/// # Safety
///
/// As [`slot`] (read-only access).
pub(crate) unsafe fn state<H: Handle>(this: *const H) -> Option<StateOf<H>> {
    // SAFETY: the caller's contract is slot's; the slot is only read.
    unsafe { slot(this.cast_mut()) }.map(|s| s.state.clone())
}

/// The filter configuration in `*this`; `None` when NULL or not initialized.
///
/// # Safety
///
/// As [`slot`] (read-only access).
pub(crate) unsafe fn filter<'a, H: Handle>(this: *const H) -> Option<&'a H::F> {
    // SAFETY: the caller's contract is slot's; the slot is only read.
    unsafe { slot::<H>(this.cast_mut()) }.map(|s| &s.filter)
}

/// Runs `n` samples through the filter in `*this`: `out[k]` from `gyro[k]` and `alpha[k]`
/// (`alpha` NULL: every angular acceleration missing). Each sample is read before its output is
/// written, so `out` may be `gyro` or `alpha` (filtering in place). Returns `GYROAID_OK`,
/// `GYROAID_ERR_NULL` (`this`, or with `n > 0` `gyro` or `out`, NULL) or
/// `GYROAID_ERR_NOT_INITIALIZED`; on an error nothing is written.
///
/// # Safety
///
/// As [`slot`]; `gyro` and `out` (and `alpha` unless NULL) point to `n` readable (`out`:
/// writable) values of `H::T`.
pub(crate) unsafe fn step_slice<H: Handle>(
    this: *mut H,
    gyro: *const H::T,
    alpha: *const H::T,
    out: *mut H::T,
    n: usize,
) -> c_int {
    if this.is_null() || (n > 0 && (gyro.is_null() || out.is_null())) {
        return GYROAID_ERR_NULL;
    }
    // SAFETY: the caller's contract is slot's.
    let Some(s) = (unsafe { slot(this) }) else {
        return GYROAID_ERR_NOT_INITIALIZED;
    };
    // A local copy stays in registers across the loop (as the core's step_slice does).
    let mut state = s.state.clone();
    for k in 0..n {
        // SAFETY: `k < n` and the pointers hold `n` values (the caller's contract); raw reads
        // and writes, no references, so `out` may alias an input.
        unsafe {
            let z = gyro.add(k).read();
            let a = if alpha.is_null() {
                H::T::nan()
            } else {
                alpha.add(k).read()
            };
            out.add(k).write(s.filter.step(&mut state, z, a));
        }
    }
    s.state = state;
    GYROAID_OK
}

/// A `R × C` array read from `p` (row-major `R · C` doubles); `None` when `p` is NULL.
///
/// # Safety
///
/// `p` is NULL or points to `R · C` readable doubles.
pub(crate) unsafe fn matrix<const R: usize, const C: usize>(
    p: *const f64,
) -> Option<[[f64; C]; R]> {
    if p.is_null() {
        return None;
    }
    // SAFETY: `[[f64; C]; R]` is `R · C` doubles without padding; `p` points to as many (the
    // caller's contract); an unaligned read asks nothing of the caller's alignment.
    Some(unsafe { p.cast::<[[f64; C]; R]>().read_unaligned() })
}
