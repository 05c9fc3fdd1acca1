//! A long progressive run stays finite: after 10 000 iterations at 8×8 every hitpoint has a
//! positive finite radius, finite τ and N, and the image is finite.

use ppmlab::clustering::Registry;
use ppmlab::render::{render, RenderOptions};
use ppmlab::scene::file::load_scene;
use ppmlab::settings::{BackendKind, RenderSettings};
use std::sync::Arc;

fn long_run(scene: &str, alpha: f32, iterations: u32, photons: u32) {
    let t = std::time::Instant::now();
    let sc = Arc::new(load_scene(scene).unwrap());
    let s = RenderSettings {
        scene: scene.into(),
        width: 8,
        height: 8,
        photons,
        iterations,
        alpha,
        backend: BackendKind::Cpu,
        ..Default::default()
    };
    let registry = Registry::with_builtins();
    let out = render(sc, &s, &RenderOptions::new(&registry)).unwrap();
    assert_eq!(out.stats.iterations_done, iterations);
    let hp = &out.hitpoints;
    assert!(!hp.is_empty(), "no hitpoints");
    let (mut rmin, mut rmax, mut tmax, mut nmin, mut nmax) =
        (f32::INFINITY, 0.0f32, 0.0f32, f32::INFINITY, 0.0f32);
    for (i, h) in hp.iter().enumerate() {
        let (r2, n) = (h.pos_r2[3], h.normal_n[3]);
        assert!(r2.is_finite() && r2 > 0.0, "hitpoint {i}: R² = {r2}");
        assert!(
            h.radius().is_normal(),
            "hitpoint {i}: R = {} is not a normal float",
            h.radius()
        );
        assert!(n.is_finite() && n >= 0.0, "hitpoint {i}: N = {n}");
        assert!(
            h.tau[..3].iter().all(|v| v.is_finite() && *v >= 0.0),
            "hitpoint {i}: τ = {:?}",
            h.tau
        );
        assert!(
            h.pos_r2[..3].iter().all(|v| v.is_finite()),
            "hitpoint {i}: position {:?}",
            h.pos_r2
        );
        rmin = rmin.min(h.radius());
        rmax = rmax.max(h.radius());
        tmax = tmax.max(h.tau[0].max(h.tau[1]).max(h.tau[2]));
        nmin = nmin.min(n);
        nmax = nmax.max(n);
    }
    assert!(
        rmax <= out.stats.initial_radius * (1.0 + 1e-6),
        "a radius grew: {rmax} > R0 {}",
        out.stats.initial_radius
    );
    assert!(out.image.is_finite(), "the image holds NaN or inf");
    println!(
        "long run {scene} α {alpha}: {iterations} iterations × {photons} photons, {} hitpoints: R0 {:.4}, R min {:.6} max {:.6}, τ max {:.6e}, N min {:.1} max {:.1}, {:.1} s",
        hp.len(),
        out.stats.initial_radius,
        rmin,
        rmax,
        tmax,
        nmin,
        nmax,
        t.elapsed().as_secs_f64()
    );
}

#[test]
fn ten_thousand_iterations_stay_finite() {
    long_run("cornell", 0.7, 10_000, 100);
}

#[test]
fn ten_thousand_iterations_with_caustics_and_small_alpha_stay_finite() {
    long_run("cornell-caustics", 0.3, 10_000, 50);
}
