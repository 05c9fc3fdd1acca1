//! The OpenCL photon buffers grow with the photons stored, not with paths × the bounce limit
//! (issue 12's memory target: ≤ 100 B of device memory per stored photon in the photon, sort
//! and sort-range buffers, so 4M photon paths per iteration fit in 1 GiB), growth past the
//! memory limit is refused naming --photons and a count that fits, and stats.json says what
//! they take.
#![cfg(feature = "opencl")]

mod common;

/// Renders `cornell` at 8×8 for one iteration with `photons` paths under the memory limit
/// `limit` (PPMLAB_MEMORY_LIMIT; None: the machine's); returns the output.
fn render(backend: &str, photons: u64, limit: Option<&str>) -> (std::process::Output, String) {
    let d = common::temp_dir("photon-memory");
    let out = d.join("out");
    let n = photons.to_string();
    let mut cmd = std::process::Command::new(env!("CARGO_BIN_EXE_ppmlab"));
    cmd.args([
        "render",
        "--backend",
        backend,
        "--scene",
        "cornell",
        "--width",
        "8",
        "--height",
        "8",
        "--iterations",
        "1",
        "--photons",
        &n,
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    if let Some(l) = limit {
        cmd.env("PPMLAB_MEMORY_LIMIT", l);
    }
    let o = cmd.output().expect("ppmlab runs");
    let stats = std::fs::read_to_string(out.join("stats.json")).unwrap_or_default();
    let _ = std::fs::remove_dir_all(&d);
    (o, stats)
}

/// stats.json of a render that must succeed.
fn stats(backend: &str, photons: u64, limit: Option<&str>) -> serde_json::Value {
    let (o, text) = render(backend, photons, limit);
    assert!(o.status.success(), "render failed:\n{}", common::stderr(&o));
    serde_json::from_str(&text).unwrap()
}

#[test]
fn four_million_paths_fit_in_a_gibibyte() {
    if !common::opencl() {
        return;
    }
    // Under a 1 GiB limit (on PoCL the buffers may take 64 % of it, src/pipeline/memory.rs):
    // the up-front estimate plans one photon per path and the first chunk of the first pass
    // allocates the stored arrays once, checked against the limit.
    let st = stats("opencl", 4_000_000, Some("1G"));
    let per = st["photon_bytes_per_stored"]
        .as_f64()
        .expect("photon_bytes_per_stored on OpenCL");
    let stored = st["photons_stored"].as_u64().unwrap();
    let device = st["device_memory_bytes"].as_u64().unwrap();
    println!(
        "4M paths: {stored} photons stored, {per:.1} B per stored photon, device {:.1} MiB",
        device as f64 / 1048576.0
    );
    // Before the chunked pass: ≈ 560 B per stored photon (paths × 8 slots in every buffer).
    assert!(per <= 100.0, "{per:.1} B per stored photon (target 100)");
    assert!(device <= 1 << 30, "device memory {device} B for 4M paths");
}

#[test]
fn growth_beyond_the_limit_is_refused_naming_what_fits() {
    if !common::opencl() {
        return;
    }
    // 4M paths plan 0.33 GiB up front (one photon per path), which passes a 700 MiB limit
    // (0.44 GiB for buffers on PoCL); the first pass stores 1.83 per path, 0.60 GiB, and that
    // allocation is refused before it is made.
    let (o, _) = render("opencl", 4_000_000, Some("700M"));
    let err = common::stderr(&o);
    assert!(!o.status.success(), "4M paths under 700M should be refused");
    assert!(
        err.contains("--photons 4000000: the OpenCL backend's device memory")
            && err.contains("photon buffers of the")
            && !err.contains("panicked"),
        "{err}"
    );
    let fit: u64 = err
        .split("expected --photons ")
        .nth(1)
        .and_then(|t| t.split_whitespace().next())
        .and_then(|t| t.parse().ok())
        .unwrap_or_else(|| panic!("no photon count suggested: {err}"));
    assert!(fit > 1_000_000 && fit < 4_000_000, "suggested {fit}");
    // The suggestion holds: that many paths render under the same limit.
    let st = stats("opencl", fit, Some("700M"));
    assert!(st["device_memory_bytes"].as_u64().unwrap() <= 700 << 20);
}

#[test]
fn the_cpu_backend_reports_no_device_photon_memory() {
    let st = stats("cpu", 1000, None);
    assert!(st["photon_bytes_per_stored"].is_null(), "{st}");
}
