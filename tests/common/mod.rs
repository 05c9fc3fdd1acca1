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
