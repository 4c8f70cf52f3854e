//! # gyroaid-testkit
//!
//! What the tests of `gyroaid-core`, `gyroaid-analysis` and `gyroaid` share, so that no test
//! file grows its own copy: where the external datasets and the golden files are ([`data`],
//! [`golden`]), a reader for the MIMU4444 array recording ([`mimu`]), the `gyroaid` binary as a
//! command ([`cmd`]), comparisons with a stated tolerance ([`close`]) and slow, obviously right
//! references to test fast code against ([`oracle`]).
//!
//! It depends on none of the gyroaid crates, so each of them can use it without a cycle.

pub mod close;
pub mod cmd;
pub mod data;
pub mod golden;
pub mod mimu;
pub mod oracle;

use std::path::PathBuf;

/// The workspace root (the folder holding `crates/`, `docs/` and `reference/`).
pub fn workspace_root() -> PathBuf {
    let here = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    here.join("../..")
        .canonicalize()
        .unwrap_or_else(|e| panic!("{}/../..: {e}", here.display()))
}
