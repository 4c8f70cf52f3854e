//! The README's "From C" section: its build commands run and its example prints what the README
//! shows.

use std::process::Command;

use gyroaid_testkit::workspace_root;

use crate::{NATIVE_LIBS, crate_dir, static_lib};

/// The body of the first fenced block with `lang` after the heading `heading` in the README.
fn block(readme: &str, heading: &str, lang: &str) -> String {
    let section = &readme[readme
        .find(heading)
        .unwrap_or_else(|| panic!("no {heading}"))..];
    let fence = format!("```{lang}\n");
    let start = section
        .find(&fence)
        .unwrap_or_else(|| panic!("no {lang} block"))
        + fence.len();
    let end = start + section[start..].find("```").unwrap();
    section[start..end].to_string()
}

#[test]
fn readme_from_c_builds_and_prints_what_it_shows() {
    let readme = std::fs::read_to_string(workspace_root().join("README.md")).unwrap();
    let source = block(&readme, "## From C", "c");
    let shell = block(&readme, "## From C", "sh");
    let shown = block(&readme, "## From C", "text");
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("main.c"), source).unwrap();
    let lines: Vec<&str> = shell.lines().filter(|l| !l.trim().is_empty()).collect();
    // The library this test runs against is the one the first command builds.
    assert_eq!(lines[0], "cargo build --release -p gyroaid-ffi", "{shell}");
    let lib = static_lib();
    for line in &lines[1..] {
        let words: Vec<String> = line
            .split_whitespace()
            .map(|w| match w {
                "target/release/libgyroaid_ffi.a" => lib.display().to_string(),
                "crates/ffi/include" => crate_dir().join("include").display().to_string(),
                w => w.to_string(),
            })
            .collect();
        let out = Command::new(&words[0])
            .args(&words[1..])
            .current_dir(dir.path())
            .output()
            .unwrap_or_else(|e| panic!("{line}: {e}"));
        assert!(
            out.status.success(),
            "{line}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        if words[0] == "./main" {
            assert_eq!(String::from_utf8_lossy(&out.stdout), shown, "{line}");
        }
    }
    assert!(lines.iter().any(|l| l.starts_with("./main")), "{shell}");
    assert!(
        lines
            .iter()
            .any(|l| l.contains("libgyroaid_ffi.a") && NATIVE_LIBS.iter().all(|n| l.contains(n))),
        "the cc line links the static library with {NATIVE_LIBS:?}"
    );
}
