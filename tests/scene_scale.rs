//! The same room at every scale from 1e-6 to 1e9 renders the same: the Cornell box with every
//! vertex and the camera multiplied by s (Ke is a radiance, so the image does not depend on s),
//! rendered on the CPU with the same seed; the mean radiance of the image must agree with the
//! scale-1 render within the noise. Ray offsets (src/geometry.rs `spawn_origin`), triangle areas
//! (src/scene/assemble.rs), the BVH's split test and the automatic radius are all relative to the
//! scene's coordinates, so nothing here depends on s but rounding.

mod common;

use ppmlab::clustering::Registry;
use ppmlab::render::{render, RenderOptions};
use ppmlab::scene::{builtin, Scene};
use ppmlab::settings::{BackendKind, RenderSettings};
use std::sync::Arc;

/// The Cornell box scaled by `s`.
fn scaled_cornell(s: f32) -> Scene {
    try_scaled_cornell(s).unwrap()
}

/// The Cornell box scaled by `s`, or the error of its assembly.
fn try_scaled_cornell(s: f32) -> anyhow::Result<Scene> {
    let mut desc = builtin::load("cornell").unwrap();
    for o in &mut desc.objects {
        for p in &mut o.positions {
            *p *= s;
        }
    }
    let cam = desc.camera.as_mut().unwrap();
    cam.eye = cam.eye.map(|x| x * s);
    cam.look_at = cam.look_at.map(|x| x * s);
    Scene::build(desc, &format!("cornell × {s:e}"))
}

/// Mean radiance (rgb averaged) of a small CPU render of `scene`.
fn mean_radiance(scene: Scene, backend: BackendKind) -> f64 {
    let scene = Arc::new(scene);
    let st = RenderSettings {
        scene: scene.name.clone(),
        width: 48,
        height: 40,
        photons: 20_000,
        iterations: 4,
        backend,
        ..Default::default()
    };
    let registry = Registry::with_builtins();
    let opts = RenderOptions {
        out: None,
        registry: &registry,
        progress: false,
        keep_last_gather_input: false,
    };
    let out = render(scene, &st, &opts).expect("render succeeds");
    let d = &out.image.data;
    d.iter()
        .map(|p| (p[0] + p[1] + p[2]) as f64 / 3.0)
        .sum::<f64>()
        / d.len() as f64
}

/// Mean radiance at scale 1 and the largest relative difference of the other scales from it.
fn worst_over_scales(backend: BackendKind, scales: &[f32]) -> f64 {
    let base = mean_radiance(scaled_cornell(1.0), backend);
    assert!(base > 0.0);
    let mut worst = 0.0f64;
    for &s in scales {
        let m = mean_radiance(scaled_cornell(s), backend);
        let rel = (m - base).abs() / base;
        println!(
            "{backend:?} scale {s:e}: mean radiance {m:.6} (scale 1: {base:.6}, relative difference {rel:.2e})"
        );
        worst = worst.max(rel);
    }
    println!("{backend:?}: worst relative difference {worst:.2e}");
    worst
}

#[test]
fn the_room_renders_the_same_at_every_scale() {
    // Same seed at every scale, so only rounding differs: measured worst 5.5e-6 (scale 1e3).
    let worst = worst_over_scales(BackendKind::Cpu, &[1e-15, 1e-6, 1e-3, 1e3, 1e6, 1e9]);
    assert!(worst < 2e-5, "worst relative difference {worst:.2e}");
}

#[cfg(feature = "opencl")]
#[test]
fn the_room_renders_the_same_at_every_scale_on_opencl() {
    if !common::opencl() {
        return;
    }
    // Measured worst on PoCL 1.3e-6 (scale 1e-6); the tolerance is that of the CPU test.
    let worst = worst_over_scales(BackendKind::OpenCl, &[1e-6, 1e9]);
    assert!(worst < 2e-5, "worst relative difference {worst:.2e}");
}

#[test]
fn scales_beyond_f32s_ray_test_are_refused() {
    for s in [1e10f32, 1e-16] {
        let Err(e) = try_scaled_cornell(s) else {
            panic!("scale {s:e} was not refused");
        };
        let e = format!("{e:#}");
        assert!(
            e.contains(&format!("cornell × {s:e}: the scene spans")),
            "{e}"
        );
        assert!(
            e.contains("expected the scene's coordinates scaled by"),
            "{e}"
        );
    }
}
