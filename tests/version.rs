//! `ppmlab --version` names the package version and the commit it was built from.

use std::process::Command;

#[test]
fn version_names_the_commit() {
    let o = Command::new(env!("CARGO_BIN_EXE_ppmlab"))
        .arg("--version")
        .output()
        .expect("the ppmlab binary runs");
    assert!(o.status.success());
    let out = String::from_utf8(o.stdout).unwrap();
    let inner = out
        .trim_end()
        .strip_prefix(concat!("ppmlab ", env!("CARGO_PKG_VERSION"), " ("))
        .and_then(|s| s.strip_suffix(')'))
        .unwrap_or_else(|| panic!("expected 'ppmlab VERSION (COMMIT)', got {out:?}"));
    let commit = inner.strip_suffix("-dirty").unwrap_or(inner);
    // Where git can name HEAD (a checkout, as in CI), the binary names that commit.
    let head = Command::new("git")
        .args(["rev-parse", "--short=12", "HEAD"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string());
    match head {
        Some(head) => assert_eq!(commit, head, "--version printed {out:?}"),
        None => assert_eq!(commit, "unknown", "--version printed {out:?}"),
    }
}
