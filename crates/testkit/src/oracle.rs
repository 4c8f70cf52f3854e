//! Slow, obviously right references, written for clarity rather than speed, to test the
//! libraries' fast code against. None of them shares code with the crates under test.

/// The dot product of two 3-vectors.
pub fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// The cross product `a × b` of two 3-vectors (right-handed).
pub fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// The arithmetic mean (NaN for no samples).
pub fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len() as f64
}

/// Residuals of `x` about its least-squares straight line over the sample index, from the
/// normal equations of `x_k ≈ a + b·k` solved by Cramer's rule (no centring, a different route
/// from the libraries' centred sums).
pub fn line_residuals(x: &[f64]) -> Vec<f64> {
    let n = x.len() as f64;
    let (mut sk, mut skk, mut sx, mut skx) = (0.0, 0.0, 0.0, 0.0);
    for (k, &v) in x.iter().enumerate() {
        let k = k as f64;
        sk += k;
        skk += k * k;
        sx += v;
        skx += k * v;
    }
    let det = n * skk - sk * sk;
    let a = (skk * sx - sk * skx) / det;
    let b = (n * skx - sk * sx) / det;
    x.iter()
        .enumerate()
        .map(|(k, &v)| v - a - b * k as f64)
        .collect()
}

/// The population variance `Σ (x − mean)² / n`.
pub fn variance(x: &[f64]) -> f64 {
    let m = mean(x);
    x.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / x.len() as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vector_products_of_the_basis() {
        let (x, y, z) = ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]);
        assert_eq!(cross(x, y), z);
        assert_eq!(cross(y, z), x);
        assert_eq!(cross(z, x), y);
        assert_eq!(dot([1.0, 2.0, 3.0], [4.0, -5.0, 6.0]), 12.0);
    }

    /// The residuals of a line plus a known zero-mean, zero-slope pattern are that pattern;
    /// a pure line leaves nothing.
    #[test]
    fn line_residuals_remove_exactly_a_line() {
        let pattern = [1.0, -1.0, -1.0, 1.0];
        let x: Vec<f64> = (0..4).map(|k| 3.0 - 0.5 * k as f64 + pattern[k]).collect();
        for (r, p) in line_residuals(&x).iter().zip(pattern) {
            assert!((r - p).abs() < 1e-12, "{r} vs {p}");
        }
        let line: Vec<f64> = (0..1000).map(|k| 1e3 + 2e-3 * k as f64).collect();
        assert!(line_residuals(&line).iter().all(|r| r.abs() < 1e-9));
        assert_eq!(variance(&[1.0, 3.0]), 1.0);
        assert_eq!(mean(&[1.0, 2.0, 6.0]), 3.0);
    }
}
