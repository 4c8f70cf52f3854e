//! The `gyroaid` binary as a command, for end-to-end tests.

use assert_cmd::Command;
use serde_json::Value;

/// The `gyroaid` binary (built by cargo for the cli package's tests), run in the cli package
/// folder so that relative input paths (`tests/data/...`) and the messages naming them are
/// those of `crates/cli`.
pub fn gyroaid() -> Command {
    let mut c = Command::cargo_bin("gyroaid").expect("the gyroaid binary is built");
    c.current_dir(crate::workspace_root().join("crates/cli"));
    c
}

/// Parses a command's standard output as JSON.
pub fn json(stdout: &[u8]) -> Value {
    serde_json::from_slice(stdout).unwrap_or_else(|e| {
        panic!(
            "stdout is not JSON ({e}): {}",
            String::from_utf8_lossy(stdout)
        )
    })
}
