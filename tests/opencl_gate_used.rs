//! Every integration test that builds an OpenCL backend or asks a render for one goes through the
//! gate (`common::opencl()`), so CI's rule — a missing device fails, elsewhere a visible skip —
//! holds for all of them (two files once printed their own SKIPPED line and passed under CI).
//! Files that name OpenCL without running it (settings stored as text, the no-driver tests that
//! run the CLI with no ICD on purpose) are listed with their reason.

const EXEMPT: &[(&str, &str)] = &[
    (
        "checkpoint.rs",
        "changes a stored setting to \"opencl\" as text; runs no OpenCL",
    ),
    (
        "opencl_missing.rs",
        "runs the CLI with no ICD registered on purpose",
    ),
    ("opencl_policy.rs", "tests the gate itself"),
    (
        "tool_inputs.rs",
        "checks `devices --json` against whichever answer this machine gives",
    ),
    ("opencl_gate_used.rs", "this file"),
];

#[test]
fn every_opencl_test_uses_the_gate() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests");
    let mut bypass = Vec::new();
    let mut checked = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        if path.extension().is_none_or(|e| e != "rs") || EXEMPT.iter().any(|(f, _)| *f == name) {
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        let uses_opencl = ["OpenClBackend", "BackendKind::OpenCl", "\"opencl\""]
            .iter()
            .any(|k| text.contains(k));
        if uses_opencl {
            checked += 1;
            if !text.contains("common::opencl()") {
                bypass.push(name);
            }
        }
    }
    assert!(
        checked >= 10,
        "only {checked} OpenCL test files found in {}",
        dir.display()
    );
    assert!(
        bypass.is_empty(),
        "these test files use OpenCL without `common::opencl()` (CI would not fail without a \
         device): {bypass:?}"
    );
}
