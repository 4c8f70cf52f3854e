//! The external datasets: public recordings that are not part of the repository (some may not
//! be redistributed). A test that needs one asks [`data`] for it and returns early, after a
//! skip notice on standard error, when it is absent.

use std::path::{Path, PathBuf};

/// The environment variable that names the datasets folder.
pub const DATA_ENV: &str = "GYROAID_DATA";

/// Where the datasets sit, relative to the folder that holds the checkout, when
/// `$GYROAID_DATA` is not set (the layout CI uses).
pub const DATA_BESIDE_CHECKOUT: &str = "shared/data";

/// The datasets folder: `$GYROAID_DATA` when set, else [`DATA_BESIDE_CHECKOUT`] in the folder
/// that holds the workspace.
pub fn data_dir() -> PathBuf {
    match std::env::var_os(DATA_ENV) {
        Some(dir) if !dir.is_empty() => PathBuf::from(dir),
        _ => {
            // crates/testkit → the workspace → the folder holding it.
            let workspace = Path::new(env!("CARGO_MANIFEST_DIR")).ancestors().nth(2);
            let beside = workspace.and_then(Path::parent).unwrap_or(Path::new("."));
            beside.join(DATA_BESIDE_CHECKOUT)
        }
    }
}

/// `rel` (a file or folder) inside the datasets folder, or `None` after a skip notice.
pub fn data(rel: &str) -> Option<PathBuf> {
    let path = data_dir().join(rel);
    if path.exists() {
        Some(path)
    } else {
        skip(&format!(
            "{} not found (the datasets are not in the repository; set {DATA_ENV})",
            path.display()
        ));
        None
    }
}

/// Prints the notice of a test (or part of one) that did not run, so a green run that skipped
/// something says so.
pub fn skip(why: &str) {
    eprintln!("skip: {why}");
}
