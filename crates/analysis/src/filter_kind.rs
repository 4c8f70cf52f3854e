//! Which rate filter: the one list of filter kinds that platform files (`[filter] kind`), the
//! command line and the stabilization comparison share.
//!
//! A kind names a filter family; the values that design it (the Kalman filter's `R` and `Q`, a
//! low-pass cutoff) come from the platform or the caller, and
//! [`RateFilterSpec`](crate::rate_filter::RateFilterSpec) holds them all.

use serde::{Deserialize, Serialize};

/// Which filter runs on the gyro. Spelled `kalman`, `bias-aware`, `optimal`, `smoother`,
/// `butterworth`, `pt1`, `none` in platform files and JSON.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FilterKind {
    /// The paper's one-state Kalman filter (eqs. 1–10).
    #[default]
    Kalman,
    /// The two-state filter `[ω, b_α]` that removes an accelerometer bias.
    BiasAware,
    /// The sensor-aware model filter ([`crate::optimal`]): designed from the platform's sensor
    /// models for an objective; on the gyro alone when there are no accelerometers.
    Optimal,
    /// The fixed-lag smoother of the model filter's model (offline, for logs).
    Smoother,
    /// A Butterworth low-pass on the gyro alone.
    Butterworth,
    /// A first-order (PT1) low-pass on the gyro alone.
    Pt1,
    /// The raw gyro.
    None,
}

impl FilterKind {
    /// Every kind, in the order of the docs.
    pub const ALL: [FilterKind; 7] = [
        FilterKind::Kalman,
        FilterKind::BiasAware,
        FilterKind::Optimal,
        FilterKind::Smoother,
        FilterKind::Butterworth,
        FilterKind::Pt1,
        FilterKind::None,
    ];

    /// The spelling in platform files and JSON (`"bias-aware"`).
    pub const fn name(self) -> &'static str {
        match self {
            FilterKind::Kalman => "kalman",
            FilterKind::BiasAware => "bias-aware",
            FilterKind::Optimal => "optimal",
            FilterKind::Smoother => "smoother",
            FilterKind::Butterworth => "butterworth",
            FilterKind::Pt1 => "pt1",
            FilterKind::None => "none",
        }
    }

    /// Whether the filter needs the angular acceleration from the accelerometers (the model
    /// filters use it when the platform has accelerometers and run on the gyro alone otherwise:
    /// [`is_model`](Self::is_model)).
    pub const fn uses_acceleration(self) -> bool {
        matches!(self, FilterKind::Kalman | FilterKind::BiasAware)
    }

    /// Whether the filter is designed from the sensor models ([`crate::optimal`]).
    pub const fn is_model(self) -> bool {
        matches!(self, FilterKind::Optimal | FilterKind::Smoother)
    }

    /// Whether the filter is a low-pass on the gyro alone, designed by an order and a cutoff.
    pub const fn is_low_pass(self) -> bool {
        matches!(self, FilterKind::Butterworth | FilterKind::Pt1)
    }
}

impl std::fmt::Display for FilterKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn name_is_the_serde_spelling() {
        for kind in FilterKind::ALL {
            let json = serde_json::to_string(&kind).unwrap();
            assert_eq!(json, format!("\"{}\"", kind.name()));
            let back: FilterKind = serde_json::from_str(&json).unwrap();
            assert_eq!(back, kind);
        }
    }
}
