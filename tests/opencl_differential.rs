//! The OpenCL backend against the CPU reference: the eye pass reproduces the CPU hitpoints
//! (split at glass, compacted, in the same order), the photon pass reproduces the CPU photons, and a whole
//! render matches the CPU render.

mod common;

use ppmlab::backend::Backend;
use ppmlab::cl::OpenClBackend;
use ppmlab::image::compare;
use ppmlab::render::{render, RenderOptions};
use ppmlab::settings::{BackendKind, RenderSettings};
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
        let tol = 1e-4 * scene.diagonal();
        let valid = cpu.hitpoints.len().max(gpu.hitpoints.len());
        let same = gpu
            .hitpoints
            .iter()
            .zip(&cpu.hitpoints)
            .zip(gpu.distances.iter().zip(&cpu.distances))
            .filter(|((g, c), (dg, dc))| {
                g.valid == 1
                    && g.pixel == c.pixel
                    && ppmlab::cpu::gather::dist2(g.position(), c.position()).sqrt() <= tol
                    && (0..3).all(|k| {
                        (g.weight[k] - c.weight[k]).abs() <= 1e-4 * c.weight[k].abs() + 1e-7
                    })
                    && (*dg - *dc).abs() <= tol
            })
            .count();
        let mut per_pixel = vec![0u32; cpu.direct.len()];
        for h in &cpu.hitpoints {
            per_pixel[h.pixel as usize] += 1;
        }
        let split = per_pixel.iter().filter(|&&c| c > 1).count();
        let frac = same as f64 / valid.max(1) as f64;
        println!("{name}: {valid} hitpoints (CPU {}, OpenCL {}), {:.4} % equal in order on OpenCL; {split} pixels hold more than one", cpu.hitpoints.len(), gpu.hitpoints.len(), 100.0 * frac);
        assert!(
            frac >= 0.999,
            "{name}: only {:.4} % of hitpoints match",
            100.0 * frac
        );
        if name == "cornell-caustics" {
            assert!(
                split > 0,
                "the glass sphere should split some pixels' eye paths"
            );
        } else {
            assert_eq!(split, 0, "no glass, no split");
        }
        let dg: f64 = gpu.direct.iter().flatten().map(|&x| x as f64).sum();
        let dc: f64 = cpu.direct.iter().flatten().map(|&x| x as f64).sum();
        assert!(
            (dg - dc).abs() <= 1e-3 * dc.abs().max(1e-6),
            "{name}: direct emission {dg} vs {dc}"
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
        let s = RenderSettings {
            scene: name.into(),
            photons: 20_000,
            backend: BackendKind::OpenCl,
            ..Default::default()
        };
        let mut b = OpenClBackend::new(scene.clone(), &s).unwrap();
        for it in [0u32, 3] {
            let gpu = b.photon_pass(it).unwrap();
            let cpu = ppmlab::cpu::photon::photon_pass(&scene, s.seed, it, s.photons);
            let by_key: HashMap<(u32, u32), &ppmlab::types::Photon> =
                gpu.iter().map(|p| ((p.path, p.bounce), p)).collect();
            let tol = 1e-4 * scene.diagonal();
            let close = cpu
                .iter()
                .filter(|c| {
                    by_key.get(&(c.path, c.bounce)).is_some_and(|g| {
                        let d = ppmlab::cpu::gather::dist2(c.pos3(), g.pos3()).sqrt();
                        d <= tol && g.object == c.object
                    })
                })
                .count();
            let frac = close as f64 / cpu.len() as f64;
            println!("{name} iteration {it}: CPU {} photons, OpenCL {}; {:.4} % match within 1e-4 × diagonal", cpu.len(), gpu.len(), 100.0 * frac);
            assert!(
                frac >= 0.999,
                "{name}: only {:.4} % of photons match",
                100.0 * frac
            );
            assert!((gpu.len() as f64 - cpu.len() as f64).abs() <= 0.001 * cpu.len() as f64);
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
            "{g}: relative RMSE {:.5} against the CPU render ({} hitpoints)",
            m.relative_rmse,
            cl.hitpoints.len()
        );
        assert!(
            m.relative_rmse <= 0.01,
            "{g}: relative RMSE {}",
            m.relative_rmse
        );
    }
}
