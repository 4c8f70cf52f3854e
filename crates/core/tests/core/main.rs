//! The integration tests of `gyroaid-core`, one module per feature, in one test binary (one link
//! instead of one per file). Shared helpers come from `gyroaid-testkit`.

mod array_solver; // the least-squares accelerometer-array solver against the rigid-body model
mod fc_tracking; // dynamic and RPM notches, chains, Betaflight's low-pass pair (closed forms)
mod filter_behaviour; // the filters' behaviour against closed forms (noise, lag, bias offset)
mod filter_trait; // the RateFilter interface on every filter; the crossover against bisection
mod filterpy_kalman; // the Kalman filters step by step against filterpy
mod model_kalman; // the model filter against scipy's DARE and filterpy
mod properties; // invariants under random parameters (proptest)
mod pt1_betaflight; // PT1 against Betaflight's recursion
mod scipy_butterworth; // Butterworth design and responses against scipy.signal
mod scipy_notch_ptn; // the notch against iirnotch, PT2/PT3 against Betaflight's recursion

/// The goldens of `reference/core/` and the tolerance check every golden test uses.
mod common {
    pub use gyroaid_testkit::close::assert_close;
    pub use gyroaid_testkit::golden::{float, floats};

    /// Loads `reference/core/<name>` (committed goldens; see reference/core/README.md).
    pub fn golden(name: &str) -> serde_json::Value {
        gyroaid_testkit::golden::json(&format!("core/{name}"))
    }
}
