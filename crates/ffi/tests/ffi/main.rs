//! The C library as C sees it: the committed header is what the source generates, a C program
//! built against the static library gives the Rust filters' results bit for bit, and the
//! README's "From C" example builds and prints what the README shows.

mod c;
mod header;
mod readme;

use std::path::PathBuf;

/// The folder holding `libgyroaid_ffi.a`: cargo builds the library's crate types next to the
/// test binaries (`target/<profile>/deps`); `cargo build` also copies them one level up, but
/// `cargo test` does not, so the copy there can be stale and `deps` is looked at first.
pub fn static_lib() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let deps = exe.parent().unwrap();
    for dir in [deps, deps.parent().unwrap()] {
        let lib = dir.join("libgyroaid_ffi.a");
        if lib.is_file() {
            return lib;
        }
    }
    panic!("libgyroaid_ffi.a not found beside {}", deps.display());
}

/// The system libraries a Rust static library needs on this host.
pub const NATIVE_LIBS: [&str; 3] = ["-lm", "-lpthread", "-ldl"];

/// The crate's folder.
pub fn crate_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}
