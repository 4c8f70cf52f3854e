//! The filter a platform runs (the `[filter] kind` key).

use serde::{Deserialize, Serialize};

/// Which filter the platform runs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FilterKind {
    /// The paper's one-state Kalman filter (eqs. 1–10).
    #[default]
    Kalman,
    /// The two-state filter `[ω, b_α]` that removes an accelerometer bias.
    BiasAware,
    /// A Butterworth low-pass on the gyro alone.
    Butterworth,
    /// A first-order (PT1) low-pass on the gyro alone.
    Pt1,
    /// The raw gyro.
    None,
}
