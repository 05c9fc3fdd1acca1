//! Memory checked before the work (issue 14): the host memory of the CPU backend and the device
//! memory of the OpenCL backend are estimated from the photons, hitpoints and grid before
//! anything is allocated, and a request that does not fit is refused naming the flag (or the
//! scene file's key) and the estimate — never an abort. `PPMLAB_MEMORY_LIMIT` fixes the budget
//! so that the cases do not depend on this machine's free memory.

mod common;
mod inputs;

use inputs::{fails, fixture, obj_text, quiet, render_env, run_env, MTL};
use std::path::PathBuf;

fn floor_scene(tag: &str) -> (PathBuf, PathBuf) {
    let d = fixture(
        tag,
        &[
            ("s.obj", obj_text("s.mtl").as_bytes()),
            ("s.mtl", MTL.as_bytes()),
        ],
    );
    let p = d.join("s.obj");
    (d, p)
}

#[test]
fn a_billion_photons_on_the_cpu_are_refused_before_allocating() {
    let (d, p) = floor_scene("billion");
    let t = std::time::Instant::now();
    let err = fails(
        &render_env(
            &p,
            &d.join("out"),
            &["--photons", "1000000000"],
            &[("PPMLAB_MEMORY_LIMIT", "8G")],
        ),
        &[
            "--photons 1000000000: the CPU backend's host memory would need about",
            "GiB",
            "above the 8.00 GiB available (PPMLAB_MEMORY_LIMIT=8G)",
            "expected --photons",
        ],
    );
    // Refused at once: the estimate, not an allocation, said no.
    assert!(t.elapsed().as_secs_f64() < 30.0, "{err}");
    // And u32::MAX photons too (no overflow in the estimate).
    fails(
        &render_env(
            &p,
            &d.join("out"),
            &["--photons", "4294967295"],
            &[("PPMLAB_MEMORY_LIMIT", "8G")],
        ),
        &["--photons 4294967295: the CPU backend's host memory"],
    );
}

#[test]
fn the_refusal_names_what_fits_and_what_fits_renders() {
    let (d, p) = floor_scene("fits");
    let err = fails(
        &render_env(
            &p,
            &d.join("out"),
            &["--photons", "100000"],
            &[("PPMLAB_MEMORY_LIMIT", "16M")],
        ),
        &["--photons 100000:", "expected --photons "],
    );
    let fit: u32 = err
        .split("expected --photons ")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .and_then(|n| n.parse().ok())
        .expect("a photon count");
    assert!(fit > 0 && fit < 100_000, "{err}");
    let fit = fit.to_string();
    quiet(&render_env(
        &p,
        &d.join("out"),
        &["--photons", &fit],
        &[("PPMLAB_MEMORY_LIMIT", "16M")],
    ));
}

#[test]
fn photons_from_the_render_table_are_named_by_file_and_key() {
    let toml = "obj = \"s.obj\"\n[render]\nphotons = 1000000000\n";
    let d = fixture(
        "table-photons",
        &[
            ("s.obj", obj_text("s.mtl").as_bytes()),
            ("s.mtl", MTL.as_bytes()),
            ("p.toml", toml.as_bytes()),
        ],
    );
    let p = d.join("p.toml");
    let (scene, out) = (p.to_str().unwrap(), d.join("out"));
    let o = run_env(
        &[
            "render",
            "--backend",
            "cpu",
            "--scene",
            scene,
            "--out",
            out.to_str().unwrap(),
            "--width",
            "8",
            "--height",
            "8",
            "--iterations",
            "1",
        ],
        &[("PPMLAB_MEMORY_LIMIT", "8G")],
    );
    fails(
        &o,
        &[
            &format!(
                "{}: [render] photons 1000000000: the CPU backend's host memory",
                p.display()
            ),
            "expected",
        ],
    );
}

#[test]
fn a_malformed_memory_limit_is_named() {
    let (d, p) = floor_scene("bad-limit");
    fails(
        &render_env(&p, &d.join("out"), &[], &[("PPMLAB_MEMORY_LIMIT", "lots")]),
        &["PPMLAB_MEMORY_LIMIT=lots: not a size", "K, M, G or T"],
    );
}

#[test]
fn a_reference_image_beyond_memory_is_refused() {
    let d = inputs::temp_dir("reference-size");
    let o = run_env(
        &[
            "reference",
            "--width",
            "100000",
            "--height",
            "100000",
            "--spp",
            "1",
            "--out",
            d.to_str().unwrap(),
        ],
        &[("PPMLAB_MEMORY_LIMIT", "8G")],
    );
    fails(
        &o,
        &["--width 100000 --height 100000: the reference's host memory would need about 670.55 GiB", "expected a smaller image"],
    );
}

/// Peak resident size (KiB) of `ppmlab ARGS`, from wait4's rusage of that one child.
// wait4 reaps the child (std's wait would lose its rusage).
#[allow(clippy::zombie_processes)]
fn peak_rss_kib(args: &[&str]) -> i64 {
    let child = std::process::Command::new(env!("CARGO_BIN_EXE_ppmlab"))
        .args(args)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let mut status = 0;
    // SAFETY: rusage is plain data; wait4 reaps our own child, which std then never waits on.
    let mut ru: libc::rusage = unsafe { std::mem::zeroed() };
    let pid = unsafe { libc::wait4(child.id() as i32, &mut status, 0, &mut ru) };
    assert_eq!(pid, child.id() as i32);
    assert!(
        libc::WIFEXITED(status) && libc::WEXITSTATUS(status) == 0,
        "status {status}"
    );
    ru.ru_maxrss
}

#[test]
fn cpu_photon_memory_stays_within_the_estimate() {
    use ppmlab::pipeline::memory::host_estimate;
    use ppmlab::settings::{BackendKind, RenderSettings};
    let d = inputs::temp_dir("rss");
    let out = d.to_str().unwrap();
    let scene = ppmlab::scene::file::load_scene("cornell").unwrap();
    let (lo, hi) = (250_000u32, 1_000_000u32);
    let mut rss = Vec::new();
    let mut est = Vec::new();
    for n in [lo, hi] {
        let n_s = n.to_string();
        rss.push(peak_rss_kib(&[
            "render",
            "--backend",
            "cpu",
            "--scene",
            "cornell",
            "--width",
            "32",
            "--height",
            "32",
            "--iterations",
            "1",
            "--photons",
            &n_s,
            "--out",
            out,
        ]));
        let s = RenderSettings {
            width: 32,
            height: 32,
            photons: n,
            backend: BackendKind::Cpu,
            ..Default::default()
        };
        est.push(host_estimate(&scene, &s, true).total());
    }
    let measured = (rss[1] - rss[0]) as f64 * 1024.0 / (hi - lo) as f64;
    let estimated = (est[1] - est[0]) as f64 / (hi - lo) as f64;
    println!("host bytes per photon path on cornell: measured {measured:.0} (peak RSS), estimated {estimated:.0}");
    assert!(
        measured < estimated,
        "measured {measured:.0} B per path above the estimate {estimated:.0}"
    );
}

#[cfg(feature = "opencl")]
#[test]
fn opencl_grid_and_photons_beyond_memory_are_refused() {
    if !common::opencl() {
        return;
    }
    let (d, p) = floor_scene("cl-limits");
    // cornell's grids at n = 1000 need 4.45 GiB of sort ranges.
    let o = run_env(
        &[
            "render",
            "--backend",
            "opencl",
            "--scene",
            "cornell",
            "--width",
            "16",
            "--height",
            "16",
            "--iterations",
            "1",
            "--grid-divisions",
            "1000",
            "--out",
            d.join("o1").to_str().unwrap(),
        ],
        &[("PPMLAB_MEMORY_LIMIT", "1G")],
    );
    fails(
        &o,
        &[
            "--grid-divisions 1000: the OpenCL backend's device memory would need about",
            "sort ranges of",
            "expected a smaller --grid-divisions",
        ],
    );
    let o = render_env(
        &p,
        &d.join("o2"),
        // One stored photon per path planned: 20M paths need 1.6 GiB of photon buffers.
        &["--backend", "opencl", "--photons", "20000000"],
        &[("PPMLAB_MEMORY_LIMIT", "1G")],
    );
    fails(
        &o,
        &[
            "--photons 20000000: the OpenCL backend's device memory",
            "photon buffers",
            "expected --photons ",
        ],
    );
}
