//! The OpenCL backend against the CPU reference: the eye pass reproduces the CPU hitpoints
//! (split at glass, compacted, in the same order), the photon pass reproduces the CPU photons, and a whole
//! render matches the CPU render.
#![cfg(feature = "opencl")]

mod common;

use ppmlab::backend::Backend;
use ppmlab::cl::OpenClBackend;
use ppmlab::image::compare;
use ppmlab::render::{render, RenderOptions};
use ppmlab::settings::{BackendKind, RenderSettings};
use ppmlab_clustering::lit_side::{angle_between, side_direction, side_normal};
use ppmlab_clustering::Registry;
use std::collections::HashMap;
use std::sync::Arc;

/// One OpenCL test at a time (concurrent contexts on PoCL were seen to fail buffer creation).
static LOCK: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn available() -> bool {
    common::opencl()
}

#[test]
fn eye_pass_reproduces_cpu_hitpoints() {
    let _guard = LOCK.lock().unwrap_or_else(|e| e.into_inner());
    if !available() {
        return;
    }
    for name in ["cornell", "cornell-caustics"] {
        let scene = Arc::new(ppmlab::scene::file::load_scene(name).unwrap());
        let s = RenderSettings {
            scene: name.into(),
            width: 96,
            height: 84,
            backend: BackendKind::OpenCl,
            ..Default::default()
        };
        let mut b = OpenClBackend::new(scene.clone(), &s).unwrap();
        let (gpu, _) = b.eye_pass().unwrap();
        let cpu = ppmlab::cpu::eye::eye_pass(&scene, s.width, s.height, s.seed);
        assert_eq!(gpu.direct.len(), cpu.direct.len(), "{name}: pixels");
        // The same paths: the same rays (counted by both passes for rays per second).
        assert_eq!(gpu.rays, cpu.rays, "{name}: eye rays");
        assert!(
            gpu.rays >= gpu.direct.len() as u64,
            "{name}: at least one ray per pixel"
        );
        println!("{name}: eye pass {} rays on both backends", gpu.rays);
        assert_eq!(
            gpu.hitpoints.len(),
            cpu.hitpoints.len(),
            "{name}: hitpoint count"
        );
        // Measured on PoCL 3.1 (CPU): every hitpoint bit-identical to the CPU's (position,
        // normal, weight, distance); the eye pass calls no libm function besides sqrt, so the
        // bounds sit a few ulps above that: 1e-6 × diagonal and 1e-6 relative.
        let tol = 1e-6 * scene.diagonal();
        let close = |a: f32, b: f32| (a - b).abs() <= 1e-6 * b.abs() + 1e-12;
        let mut bad = Vec::new();
        let mut identical = 0usize;
        for (i, ((g, c), (dg, dc))) in gpu
            .hitpoints
            .iter()
            .zip(&cpu.hitpoints)
            .zip(gpu.distances.iter().zip(&cpu.distances))
            .enumerate()
        {
            let same = g.is_valid()
                && g.pixel_code == c.pixel_code
                && g.object_code == c.object_code
                && ppmlab::cpu::gather::dist2(g.position(), c.position()).sqrt() <= tol
                && (0..3).all(|k| close(g.weight[k], c.weight[k]))
                && (0..3).all(|k| (g.normal_n[k] - c.normal_n[k]).abs() <= 1e-6)
                && (*dg - *dc).abs() <= tol;
            if !same {
                bad.push(format!("#{i}: OpenCL {g:?} at {dg}, CPU {c:?} at {dc}"));
            }
            if g.pos_r2 == c.pos_r2 && g.normal_n == c.normal_n && g.weight == c.weight && dg == dc
            {
                identical += 1;
            }
        }
        let mut per_pixel = vec![0u32; cpu.direct.len()];
        for h in &cpu.hitpoints {
            per_pixel[h.pixel() as usize] += 1;
        }
        let split = per_pixel.iter().filter(|&&c| c > 1).count();
        let n = cpu.hitpoints.len();
        println!("{name}: {n} hitpoints, {} match in order on OpenCL ({identical} bit-identical); {split} pixels hold more than one", n - bad.len());
        assert!(
            bad.is_empty(),
            "{name}: {} of {n} hitpoints differ from the CPU's; first:\n{}",
            bad.len(),
            bad[..bad.len().min(5)].join("\n")
        );
        if name == "cornell-caustics" {
            assert!(
                split > 0,
                "the glass sphere should split some pixels' eye paths"
            );
        } else {
            assert_eq!(split, 0, "no glass, no split");
        }
        // Measured on PoCL 3.1: every pixel's direct emission bit-identical.
        let worst = gpu
            .direct
            .iter()
            .zip(&cpu.direct)
            .flat_map(|(g, c)| (0..3).map(move |k| (g[k] - c[k]).abs() / c[k].abs().max(1e-6)))
            .fold(0.0f32, f32::max);
        assert!(
            worst <= 1e-6,
            "{name}: direct emission differs by {worst:e} relative in some pixel"
        );
    }
}

#[test]
fn photon_pass_reproduces_cpu_photons() {
    let _guard = LOCK.lock().unwrap_or_else(|e| e.into_inner());
    if !available() {
        return;
    }
    for name in ["cornell", "cornell-caustics"] {
        let scene = Arc::new(ppmlab::scene::file::load_scene(name).unwrap());
        // cornell's 70 000 paths take two chunks of the photon pass (65 536 + 4 464 paths).
        let photons = if name == "cornell" { 70_000 } else { 20_000 };
        let s = RenderSettings {
            scene: name.into(),
            photons,
            backend: BackendKind::OpenCl,
            ..Default::default()
        };
        let mut b = OpenClBackend::new(scene.clone(), &s).unwrap();
        for it in [0u32, 3] {
            let gpu = b.photon_pass(it).unwrap();
            let (cpu, cpu_rays) =
                ppmlab::cpu::photon::photon_pass_with_rays(&scene, s.seed, it, s.photons);
            assert_eq!(
                b.last_photon_rays(),
                cpu_rays,
                "{name} iteration {it}: photon rays"
            );
            assert!(
                cpu_rays >= s.photons as u64,
                "{name}: at least one ray per path"
            );
            println!("{name} iteration {it}: photon pass {cpu_rays} rays on both backends");
            let by_key: HashMap<(u32, u32), &ppmlab::types::Photon> =
                gpu.iter().map(|p| ((p.path, p.bounce), p)).collect();
            // Every CPU photon has its OpenCL twin (same path and bounce) on the same object,
            // within 3e-5 × diagonal × (bounce + 1), its side word's vectors within one
            // quantisation step (0.94° = 0.0164 rad; measured: bit-identical words), with the
            // same flux; equal counts make the match one to one. Measured on PoCL 3.1
            // (iterations 0 to 11, both scenes, 835k photons): no photon missing, ≈ 69 %
            // bit-identical; the sampling's sin/cos differ by ulps and the difference grows with
            // each bounce, at most 1.2e-6 × diagonal at bounce 0 and 1.95e-5 × diagonal ×
            // (bounce + 1) at bounce 7 (cornell, iteration 0, path 8891); flux bit-identical
            // (bound 1e-6).
            let tol = |bounce: u32| 3e-5 * scene.diagonal() * (bounce + 1) as f32;
            let mut bad = Vec::new();
            let mut worst = 0.0f32;
            for c in &cpu {
                let Some(g) = by_key.get(&(c.path, c.bounce)) else {
                    bad.push(format!(
                        "path {} bounce {}: no OpenCL photon",
                        c.path, c.bounce
                    ));
                    continue;
                };
                let d = ppmlab::cpu::gather::dist2(c.pos3(), g.pos3()).sqrt();
                worst = worst.max(d);
                let angle = angle_between(side_direction(c.side), side_direction(g.side))
                    .max(angle_between(side_normal(c.side), side_normal(g.side)));

                let flux = (0..3)
                    .all(|k| (g.power[k] - c.power[k]).abs() <= 1e-6 * c.power[k].abs() + 1e-12);
                if d > tol(c.bounce) || angle > 0.017 || g.object != c.object || !flux {
                    bad.push(format!(
                        "path {} bounce {}: OpenCL {g:?}, CPU {c:?}",
                        c.path, c.bounce
                    ));
                }
            }
            println!(
                "{name} iteration {it}: CPU {} photons, OpenCL {}; {} match, farthest {:.2e} × diagonal",
                cpu.len(),
                gpu.len(),
                cpu.len() - bad.len(),
                worst / scene.diagonal()
            );
            assert_eq!(gpu.len(), cpu.len(), "{name} iteration {it}: photon count");
            assert!(
                bad.is_empty(),
                "{name} iteration {it}: {} of {} photons do not match; first:\n{}",
                bad.len(),
                cpu.len(),
                bad[..bad.len().min(5)].join("\n")
            );
        }
    }
}

#[test]
fn opencl_render_matches_cpu_render() {
    let _guard = LOCK.lock().unwrap_or_else(|e| e.into_inner());
    if !available() {
        return;
    }
    let registry = Registry::with_builtins();
    let opts = RenderOptions {
        out: None,
        registry: &registry,
        progress: false,
        keep_last_gather_input: false,
    };
    let scene = Arc::new(ppmlab::scene::file::load_scene("cornell").unwrap());
    let base = RenderSettings {
        width: 64,
        height: 64,
        iterations: 8,
        photons: 20_000,
        ..Default::default()
    };
    let cpu = render(
        scene.clone(),
        &RenderSettings {
            backend: BackendKind::Cpu,
            ..base.clone()
        },
        &opts,
    )
    .unwrap();
    for g in [
        ppmlab::gather_method::GatherMethod::GridThread,
        ppmlab::gather_method::GatherMethod::Grid,
        ppmlab::gather_method::GatherMethod::GridAdaptive,
        ppmlab::gather_method::GatherMethod::GridPacket,
        ppmlab::gather_method::GatherMethod::Scatter,
    ] {
        let s = RenderSettings {
            backend: BackendKind::OpenCl,
            gather: g,
            ..base.clone()
        };
        let cl = render(scene.clone(), &s, &opts).unwrap();
        assert_eq!(cl.stats.backend, "opencl");
        let m = compare(&cl.image, &cpu.image).unwrap();
        println!(
            "{g}: relative RMSE {:e} against the CPU render ({} hitpoints)",
            m.relative_rmse,
            cl.hitpoints.len()
        );
        // Measured on PoCL 3.1 at 0d2e0ce: 2.26e-8 for both rungs (1.75e-5 at d08cff7, before the
        // stable photon sort and the shared surface step); the bound leaves room for another CPU's
        // vector width reassociating the gather build's relaxed sums. The README quotes 1e-6.
        assert!(
            m.relative_rmse <= 1e-6,
            "{g}: relative RMSE {:e} against the CPU render, above the README's 1e-6",
            m.relative_rmse
        );
    }
}
