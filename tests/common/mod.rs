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
        keep_last_gather_input: false,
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

/// The gate of every OpenCL test: true when an OpenCL device exists. In a build without the
/// `opencl` feature it skips visibly (the tests that need OpenCL types are compiled out too).
/// Without a device, it panics
/// when [`opencl_required`] says so (naming the variable and how to install PoCL), and
/// otherwise prints a visible SKIPPED line and returns false.
pub fn opencl() -> bool {
    if !ppmlab::opencl::BUILT {
        // A build without the `opencl` feature has no OpenCL by choice, not by accident.
        println!("SKIPPED: this build has no OpenCL (cargo feature `opencl` off)");
        return false;
    }
    if ppmlab::opencl::device_available() {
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

/// Writes a scene with many objects into `dir` and returns its TOML path: a floor, a back wall
/// and a 6 × 6 array of boxes (one OBJ object each, 38 objects), lit by a point light, seen from
/// above at an angle.
pub fn many_objects_scene(dir: &std::path::Path) -> std::path::PathBuf {
    use std::fmt::Write as _;
    std::fs::create_dir_all(dir).unwrap();
    let mut obj = String::from("mtllib many.mtl\n");
    let mut v = 0usize;
    let mut quad = |obj: &mut String, name: &str, p: [[f32; 3]; 4]| {
        let _ = writeln!(obj, "o {name}\nusemtl grey");
        for q in p {
            let _ = writeln!(obj, "v {} {} {}", q[0], q[1], q[2]);
        }
        let _ = writeln!(obj, "f {} {} {} {}", v + 1, v + 2, v + 3, v + 4);
        v += 4;
    };
    quad(
        &mut obj,
        "floor",
        [
            [0.0, 0.0, 0.0],
            [0.0, 0.0, 12.0],
            [12.0, 0.0, 12.0],
            [12.0, 0.0, 0.0],
        ],
    );
    quad(
        &mut obj,
        "back",
        [
            [0.0, 0.0, 12.0],
            [0.0, 8.0, 12.0],
            [12.0, 8.0, 12.0],
            [12.0, 0.0, 12.0],
        ],
    );
    for i in 0..6 {
        for j in 0..6 {
            let (x0, z0, h) = (
                1.0 + 1.8 * i as f32,
                1.0 + 1.8 * j as f32,
                0.5 + 0.3 * ((i + j) % 4) as f32,
            );
            let (x1, z1) = (x0 + 1.0, z0 + 1.0);
            let _ = writeln!(obj, "o box_{i}_{j}\nusemtl grey");
            for (x, y, z) in [
                (x0, 0.0, z0),
                (x1, 0.0, z0),
                (x1, 0.0, z1),
                (x0, 0.0, z1),
                (x0, h, z0),
                (x1, h, z0),
                (x1, h, z1),
                (x0, h, z1),
            ] {
                let _ = writeln!(obj, "v {x} {y} {z}");
            }
            for f in [
                [5, 6, 7, 8],
                [1, 2, 6, 5],
                [2, 3, 7, 6],
                [3, 4, 8, 7],
                [4, 1, 5, 8],
            ] {
                let _ = writeln!(obj, "f {} {} {} {}", v + f[0], v + f[1], v + f[2], v + f[3]);
            }
            v += 8;
        }
    }
    std::fs::write(dir.join("many.obj"), obj).unwrap();
    std::fs::write(dir.join("many.mtl"), "newmtl grey\nKd 0.7 0.7 0.7\n").unwrap();
    let toml =
        "obj = \"many.obj\"\n[camera]\neye = [6, 9, -6]\nlook_at = [6, 0, 6]\nup = [0, 1, 0]\n\
                fov = 50\n[[point_light]]\nposition = [6, 6, 4]\npower = [2000, 2000, 2000]\n";
    std::fs::write(dir.join("many.toml"), toml).unwrap();
    dir.join("many.toml")
}

/// A fresh directory under the system temp dir, unique per process and call.
pub fn temp_dir(tag: &str) -> std::path::PathBuf {
    use std::sync::atomic::{AtomicUsize, Ordering};
    static N: AtomicUsize = AtomicUsize::new(0);
    let d = std::env::temp_dir().join(format!(
        "ppmlab-test-{}-{tag}-{}",
        std::process::id(),
        N.fetch_add(1, Ordering::SeqCst)
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs the `ppmlab` binary of this build with `args`.
pub fn run(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_ppmlab"))
        .args(args)
        .output()
        .expect("the ppmlab binary runs")
}

/// A command's standard error as text.
pub fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The device is PoCL (a CPU device), where PPMLAB_MEMORY_LIMIT sets the device budget (said on
/// stderr when it is not: the caller skips).
pub fn cpu_device() -> bool {
    let o = run(&["devices"]);
    let cpu = String::from_utf8_lossy(&o.stdout).contains("| CPU |");
    if !cpu {
        eprintln!("skipped: the OpenCL device is not a CPU device, so PPMLAB_MEMORY_LIMIT does not set its budget");
    }
    cpu
}

/// The frozen `cornell` state the device-counter tests share: 64×56 OpenCL settings (W = 32,
/// n = 24, 20k photons, `count_tests`), the scene, and the eye pass's hitpoints with radii that
/// differ per hitpoint (0.6–1.0 × 2 % of the scene's diagonal, as after some iterations, so a
/// group box's largest radius matters).
pub fn counter_state() -> (Arc<Scene>, RenderSettings, Vec<ppmlab::types::Hitpoint>) {
    let scene = Arc::new(load_scene("cornell").unwrap());
    let settings = RenderSettings {
        scene: "cornell".into(),
        width: 64,
        height: 56,
        photons: 20_000,
        backend: BackendKind::OpenCl,
        workgroup: 32,
        grid_divisions: 24,
        count_tests: true,
        ..Default::default()
    };
    let eye = ppmlab::cpu::eye::eye_pass(&scene, settings.width, settings.height, settings.seed);
    let mut hitpoints = eye.hitpoints;
    let r = 0.02 * scene.diagonal();
    for (i, h) in hitpoints.iter_mut().enumerate() {
        let k = 0.6 + 0.4 * ((i * 7919) % 101) as f32 / 100.0;
        h.pos_r2[3] = (r * k) * (r * k);
    }
    (scene, settings, hitpoints)
}

/// [`counter_state`] ready to freeze for timing: its settings without test counting, the scene,
/// the layout of its hitpoints under those settings and the gather state holding them (the
/// radii counter_state gave them).
pub fn counter_frozen() -> (
    Arc<Scene>,
    RenderSettings,
    ppmlab::clustering::WorkgroupLayout,
    ppmlab::pipeline::GatherState,
) {
    let (scene, base, hitpoints) = counter_state();
    let s = RenderSettings {
        count_tests: false,
        ..base
    };
    let registry = Registry::with_builtins();
    let (layout, _, _) = ppmlab::pipeline::build_layout(&scene, &s, &hitpoints, &registry).unwrap();
    let mut state = ppmlab::pipeline::GatherState::initial(&hitpoints, 1.0);
    state.hitpoints = hitpoints;
    (scene, s, layout, state)
}

/// True when two frozen gathers gave every hitpoint the same M and flux, bit for bit.
pub fn same_gather(a: &[ppmlab::pipeline::Gathered], b: &[ppmlab::pipeline::Gathered]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.m == y.m && x.flux == y.flux)
}
