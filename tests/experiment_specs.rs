//! Every shipped experiment spec (experiments/*.toml) loads and plans, in full and in its quick
//! form, and experiments/README.md documents it under a heading of its file name.

use ppmlab::experiment::{plan, spec::Spec};
use std::path::Path;

#[test]
fn every_shipped_spec_plans_and_is_documented() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments");
    let readme = std::fs::read_to_string(dir.join("README.md")).unwrap();
    let mut names = Vec::new();
    for e in std::fs::read_dir(&dir).unwrap().flatten() {
        let p = e.path();
        if p.extension().and_then(|x| x.to_str()) != Some("toml") {
            continue;
        }
        let file = p.file_name().unwrap().to_string_lossy().to_string();
        let spec = Spec::load(&p).unwrap_or_else(|e| panic!("{file}: {e}"));
        for quick in [false, true] {
            let runs = plan::expand(&spec, quick).unwrap_or_else(|e| panic!("{file}: {e}"));
            assert!(!runs.is_empty(), "{file} (quick {quick}) plans no run");
        }
        assert!(
            readme.contains(&format!("### {file}")),
            "experiments/README.md has no section `### {file}`"
        );
        names.push(file);
    }
    names.sort();
    println!("{} specs: {}", names.len(), names.join(", "));
    assert!(names.len() >= 6, "{names:?}");
}
