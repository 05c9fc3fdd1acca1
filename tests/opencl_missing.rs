//! With the OpenCL loader installed but no driver registered, the CLI answers at once: ocl's
//! `get_platform_ids` used to retry for 10 s (5 × 2 s) per probe, so `ppmlab devices` took 10 s
//! and an `--backend auto` render recorded wall_s ≈ 10 s. The 3 s bounds below are a behaviour
//! check (no retry loop, probe time outside wall_s), far above the ≈ 0.01 s measured, and no
//! speed target.

mod common;

use std::process::Command;
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_ppmlab");
const QUICK: Duration = Duration::from_secs(3);

/// Runs the CLI with no ICD registered: (success, stdout, stderr, elapsed).
fn no_icd(tag: &str, args: &[&str]) -> (bool, String, String, Duration) {
    let empty = common::empty_icd_dir(tag);
    let mut cmd = Command::new(BIN);
    cmd.args(args);
    common::without_icd(&mut cmd, &empty);
    let t = Instant::now();
    let o = cmd.output().expect("ppmlab runs");
    let dt = t.elapsed();
    (
        o.status.success(),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
        dt,
    )
}

#[test]
fn devices_opencl_without_a_driver_fails_at_once() {
    let (ok, _, err, dt) = no_icd("devices-opencl", &["devices", "--backend", "opencl"]);
    assert!(!ok, "no driver: `devices --backend opencl` should fail");
    // Built without the `opencl` feature the answer is the not-built error instead.
    let expected: &[&str] = if cfg!(feature = "opencl") {
        &["no OpenCL platform found", "pocl-opencl-icd"]
    } else {
        &["built without OpenCL", "--backend cpu"]
    };
    assert!(
        expected.iter().all(|e| err.contains(e)),
        "the no-platform error should name {expected:?}:\n{err}"
    );
    assert!(
        dt < QUICK,
        "the no-platform answer took {dt:?} (no retry loop expected)"
    );
}

#[test]
fn devices_auto_without_a_driver_falls_back_at_once() {
    let (ok, out, err, dt) = no_icd("devices-auto", &["devices"]);
    assert!(ok, "`devices` (auto) should fall back to the CPU:\n{err}");
    let fallback = if cfg!(feature = "opencl") {
        "no OpenCL device found"
    } else {
        "OpenCL was not built into this ppmlab"
    };
    assert!(out.contains(fallback) && out.contains("cpu:"), "{out}");
    assert!(dt < QUICK, "`devices` took {dt:?} (no retry loop expected)");
}

#[test]
fn auto_render_without_a_driver_records_no_probe_time() {
    let dir = std::env::temp_dir().join(format!("ppmlab-no-icd-render-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let (ok, _, err, _) = no_icd(
        "render",
        &[
            "render",
            "--scene",
            "cornell",
            "--width",
            "16",
            "--height",
            "16",
            "--photons",
            "500",
            "--iterations",
            "1",
            "--out",
            dir.to_str().unwrap(),
        ],
    );
    assert!(
        ok,
        "an auto render without a driver runs on the CPU:\n{err}"
    );
    let stats: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("stats.json")).unwrap()).unwrap();
    assert_eq!(stats["backend"], "cpu");
    let wall = stats["wall_s"].as_f64().expect("wall_s");
    assert!(
        wall < QUICK.as_secs_f64(),
        "wall_s {wall} s for a 16×16 CPU render: probe time recorded as render time?"
    );
}
