//! `include/gyroaid.h` is what cbindgen generates from the source now.

use crate::crate_dir;

#[test]
fn committed_header_matches_the_source() {
    let dir = crate_dir();
    let config = cbindgen::Config::from_file(dir.join("cbindgen.toml")).unwrap();
    let bindings = cbindgen::Builder::new()
        .with_crate(&dir)
        .with_config(config)
        .generate()
        .expect("cbindgen generates the header");
    let mut generated = Vec::new();
    bindings.write(&mut generated);
    let generated = String::from_utf8(generated).unwrap();
    let path = dir.join("include/gyroaid.h");
    if std::env::var_os("GYROAID_BLESS").is_some() {
        std::fs::write(&path, &generated).unwrap();
    }
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        committed == generated,
        "{} differs from what cbindgen generates from crates/ffi/src; regenerate it with\n  \
         GYROAID_BLESS=1 cargo test -p gyroaid-ffi --release --test ffi header",
        path.display()
    );
}
