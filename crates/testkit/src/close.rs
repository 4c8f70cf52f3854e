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

/// The amplitude of the `freq_hz` sine in `y`, sample `k` taken at `(t0 + k) / fs`: least
/// squares on `[sin, cos, 1]` (the mean removed first), so a record of whole cycles of several
/// tones gives each one's amplitude exactly.
pub fn sine_amplitude(y: &[f64], freq_hz: f64, fs: f64, t0: usize) -> f64 {
    let (mut ss, mut cc, mut sc, mut ys, mut yc) = (0.0, 0.0, 0.0, 0.0, 0.0);
    let mean = y.iter().sum::<f64>() / y.len() as f64;
    for (i, v) in y.iter().enumerate() {
        let (s, c) = (std::f64::consts::TAU * freq_hz * (t0 + i) as f64 / fs).sin_cos();
        ss += s * s;
        cc += c * c;
        sc += s * c;
        ys += (v - mean) * s;
        yc += (v - mean) * c;
    }
    let det = ss * cc - sc * sc;
    ((ys * cc - yc * sc) / det).hypot((yc * ss - ys * sc) / det)
}
