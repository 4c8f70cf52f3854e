//! Comparisons with a stated tolerance.

/// Relative difference `|a − b| / |b|`.
pub fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// Relative difference with a floor on the reference, `|a − b| / max(|b|, floor)`, for
/// references that pass through zero.
pub fn rel_floor(a: f64, b: f64, floor: f64) -> f64 {
    (a - b).abs() / b.abs().max(floor)
}

/// Asserts `rel_floor(a, b, floor) ≤ tol`, naming the quantity.
#[track_caller]
pub fn assert_close(a: f64, b: f64, tol: f64, floor: f64, what: &str) {
    let r = rel_floor(a, b, floor);
    assert!(
        r <= tol,
        "{what}: got {a:e}, reference {b:e}, relative difference {r:e} > {tol:e}"
    );
}
