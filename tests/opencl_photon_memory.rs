//! The OpenCL photon buffers grow with the photons stored, not with paths × the bounce limit
//! (issue 12's memory target: ≤ 100 B of device memory per stored photon in the photon, sort
//! and sort-range buffers, so 4M photon paths per iteration fit in 1 GiB), and stats.json says
//! what they take.
#![cfg(feature = "opencl")]

mod common;

/// Renders `cornell` at 8×8 for one iteration with `photons` paths; returns stats.json.
fn stats(backend: &str, photons: u32) -> serde_json::Value {
    let d = common::temp_dir("photon-memory");
    let out = d.join("out");
    let n = photons.to_string();
    let o = common::run(&[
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
    assert!(o.status.success(), "render failed:\n{}", common::stderr(&o));
    let text = std::fs::read_to_string(out.join("stats.json")).unwrap();
    let _ = std::fs::remove_dir_all(&d);
    serde_json::from_str(&text).unwrap()
}

#[test]
fn four_million_paths_fit_in_a_gibibyte() {
    if !common::opencl() {
        return;
    }
    let st = stats("opencl", 4_000_000);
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
fn the_cpu_backend_reports_no_device_photon_memory() {
    let st = stats("cpu", 1000);
    assert!(st["photon_bytes_per_stored"].is_null(), "{st}");
}
