//! Helpers shared by the integration tests.
#![allow(dead_code)]

use ppmlab::clustering::Registry;
use ppmlab::image::Image;
use ppmlab::render::{render, RenderOptions, RenderOutput};
use ppmlab::scene::{file::load_scene, Scene};
use ppmlab::settings::{BackendKind, RenderSettings};
use std::sync::Arc;

/// A CPU render of a built-in scene.
pub fn cpu_render(
    scene: &str,
    width: u32,
    height: u32,
    photons: u32,
    iterations: u32,
) -> (Arc<Scene>, RenderOutput) {
    let scene = Arc::new(load_scene(scene).expect("built-in scene loads"));
    let s = RenderSettings {
        scene: scene.name.clone(),
        width,
        height,
        photons,
        iterations,
        backend: BackendKind::Cpu,
        ..Default::default()
    };
    let registry = Registry::with_builtins();
    let opts = RenderOptions {
        out: None,
        registry: &registry,
        progress: false,
    };
    let out = render(scene.clone(), &s, &opts).expect("render succeeds");
    (scene, out)
}

/// Mean of the given pixels.
pub fn mean_rgb(img: &Image, pixels: impl Iterator<Item = u32>) -> [f64; 3] {
    let (mut s, mut n) = ([0.0f64; 3], 0usize);
    for p in pixels {
        let v = img.data[p as usize];
        for c in 0..3 {
            s[c] += v[c] as f64;
        }
        n += 1;
    }
    assert!(n > 0, "no pixels selected");
    s.map(|x| x / n as f64)
}

/// The environment variable that makes a missing OpenCL device a failure.
pub const REQUIRE_OPENCL: &str = "PPMLAB_REQUIRE_OPENCL";

/// Why a missing OpenCL device must fail the suite: `CI` set to a non-empty value other than
/// "false" or "0" (as CI services set it), or `PPMLAB_REQUIRE_OPENCL=1`. None: it may skip.
pub fn opencl_required() -> Option<String> {
    let ci = std::env::var("CI").unwrap_or_default();
    if !ci.is_empty() && ci != "false" && ci != "0" {
        return Some(format!("CI={ci}"));
    }
    if std::env::var(REQUIRE_OPENCL).is_ok_and(|v| v == "1") {
        return Some(format!("{REQUIRE_OPENCL}=1"));
    }
    None
}

/// The gate of every OpenCL test: true when an OpenCL device exists. Without one, it panics
/// when [`opencl_required`] says so (naming the variable and how to install PoCL), and
/// otherwise prints a visible SKIPPED line and returns false.
pub fn opencl() -> bool {
    if ppmlab::cl::device_available() {
        return true;
    }
    if let Some(why) = opencl_required() {
        panic!(
            "no OpenCL device, and {why} makes a missing device a failure: install an OpenCL \
             driver, for example PoCL on the CPU (`apt-get install ocl-icd-opencl-dev \
             pocl-opencl-icd`; `clinfo -l` then lists it), or run without {why} to skip the \
             OpenCL tests"
        );
    }
    println!("SKIPPED: no OpenCL device (set {REQUIRE_OPENCL}=1 to make this a failure)");
    false
}

/// A fresh empty directory: with `OCL_ICD_VENDORS` pointing at it, the ICD loader finds no
/// driver (ocl-icd and the Khronos loader read the .icd files of that directory instead of
/// /etc/OpenCL/vendors).
pub fn empty_icd_dir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("ppmlab-no-icd-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

/// `cmd` with no ICD registered: `OCL_ICD_VENDORS` at an empty directory, and the variables
/// that add drivers besides it (`OCL_ICD_FILENAMES`, `OPENCL_VENDOR_PATH`) removed.
pub fn without_icd(cmd: &mut std::process::Command, empty: &std::path::Path) {
    cmd.env("OCL_ICD_VENDORS", empty)
        .env_remove("OCL_ICD_FILENAMES")
        .env_remove("OPENCL_VENDOR_PATH");
}
