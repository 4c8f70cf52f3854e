//! The reference files of `reference/noise/` the noise modules share: its JSON goldens, the
//! one-column data files and Stable32's result tables of `stable32/`.

use serde_json::Value;

/// `reference/noise/<file>` parsed as JSON.
pub fn golden(file: &str) -> Value {
    gyroaid_testkit::golden::json(&format!("noise/{file}"))
}

/// `reference/noise/stable32/<file>` as text.
pub fn stable32_text(file: &str) -> String {
    let path = gyroaid_testkit::workspace_root()
        .join("reference/noise/stable32")
        .join(file);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The values of a one-column file of `stable32/` (`#` comment lines, CRLF or LF).
pub fn read_column(file: &str) -> Vec<f64> {
    stable32_text(file)
        .lines()
        .map(str::trim)
        .filter(|l| !l.starts_with('#') && !l.is_empty())
        .map(|l| l.parse().unwrap_or_else(|e| panic!("{file}: {l:?}: {e}")))
        .collect()
}

/// The OCXO as fractional frequency, as allantools' tests make it: `y = f/10⁷ − 1`
/// (`frequency2fractional` with `mean_frequency = 1e7`).
pub fn ocxo_y() -> Vec<f64> {
    read_column("ocxo_frequency.txt")
        .iter()
        .map(|f| f / 1.0e7 - 1.0)
        .collect()
}

/// The NBS14 1000-point frequency set from its definition: `n₀ = 1234567890`,
/// `n_{i+1} = 16807·n_i mod (2³¹ − 1)`, `y_i = n_i/(2³¹ − 1)`.
pub fn nbs14_1000() -> Vec<f64> {
    let mut n: u64 = 1_234_567_890;
    (0..1000)
        .map(|_| {
            let v = n as f64 / 2_147_483_647.0;
            n = (16807 * n) % 2_147_483_647;
            v
        })
        .collect()
}

/// One row of a Stable32 result table: `AF Tau # Alpha MinSigma Sigma MaxSigma`.
pub struct S32Row {
    pub m: usize,
    pub n: usize,
    pub alpha: i32,
    pub min: f64,
    pub sigma: f64,
    pub max: f64,
}

/// The rows of the Stable32 result table `stable32/<file>`.
pub fn read_s32(file: &str) -> Vec<S32Row> {
    stable32_text(file)
        .lines()
        .filter(|l| !l.trim_start().starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            let c: Vec<&str> = l.split_whitespace().collect();
            S32Row {
                m: c[0].parse().unwrap(),
                n: c[2].parse().unwrap(),
                alpha: c[3].parse().unwrap(),
                min: c[4].parse().unwrap(),
                sigma: c[5].parse().unwrap(),
                max: c[6].parse().unwrap(),
            }
        })
        .collect()
}

/// Half a unit in Stable32's 5th printed digit, plus 2 % of that for its own arithmetic.
pub fn s32_tolerance(printed: f64) -> f64 {
    let exp = printed.abs().log10().floor();
    0.5e-4 * 10f64.powf(exp) * 1.02
}
