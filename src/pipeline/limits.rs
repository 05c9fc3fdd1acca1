//! Values f32 arithmetic cannot carry through a render, refused before the work, and radii that
//! change the result, warned about.
//!
//! Each photon carries flux Φ_e / p_e (its emitter's power over the probability of choosing
//! it); a hitpoint sums weight × flux over the photons in its disc (weight ≤ 1/π for a diffuse
//! surface), iteration after iteration (the progressive update only shrinks the sum). So no sum
//! can exceed max flux × paths × [`MAX_PHOTON_BOUNCES`] × iterations / π; where that bound
//! passes f32::MAX the image could hold infinities, and the render is refused, naming the
//! emitter (the MTL file and line of its Ke, or the scene file's point light).

use crate::pipeline::MAX_PHOTON_BOUNCES;
use crate::scene::Scene;
use crate::settings::{Namer, RenderSettings};

/// The largest flux one photon can carry, and how a message names its emitter.
// `!(x > 0.0)` is deliberate: it also rejects NaN.
#[allow(clippy::neg_cmp_op_on_partial_ord)]
pub fn max_photon_flux(scene: &Scene, spec: &str) -> (f64, String) {
    let mut best = (0.0f64, String::new());
    for e in &scene.emitters {
        let pdf = e.power_pdf[3] as f64;
        if !(pdf > 0.0) {
            continue;
        }
        let flux = e.power_pdf[..3]
            .iter()
            .map(|&p| p as f64 / pdf)
            .fold(0.0, f64::max);
        if flux > best.0 {
            let key = if e.triangle != u32::MAX {
                let t = &scene.triangles[e.triangle as usize];
                let m = &scene.materials[t.material as usize].emission;
                let key = scene.material_info.get(t.material as usize).map_or_else(
                    || format!("{spec}: material {} Ke", t.material),
                    |i| i.emission_key(),
                );
                format!("{key} {:?} {:?} {:?}", m[0], m[1], m[2])
            } else {
                let p = &scene.point_lights[e.light as usize].power;
                format!(
                    "{spec}: [[point_light]] {} power [{:?}, {:?}, {:?}]",
                    e.light + 1,
                    p[0],
                    p[1],
                    p[2]
                )
            };
            best = (flux, key);
        }
    }
    best
}

/// Refuses settings under which a hitpoint's photon sum could overflow f32 (see the module
/// documentation), naming the emitter, the settings (with `name`: the flag or the scene file's
/// key) and how much smaller the power must be.
pub fn check_flux(scene: &Scene, s: &RenderSettings, name: Namer) -> Result<(), String> {
    let (flux, key) = max_photon_flux(scene, &s.scene);
    let count = s.photons as f64 * MAX_PHOTON_BOUNCES as f64 * s.iterations as f64;
    let bound = flux * count / std::f64::consts::PI;
    if bound <= f32::MAX as f64 {
        return Ok(());
    }
    Err(format!(
        "{key}: a photon carries up to {flux:.3e} W, and a hitpoint's sum over {} {} × {} {} (up to {MAX_PHOTON_BOUNCES} stored per path) could reach {bound:.3e}, beyond f32 ({:.3e}); expected emitted powers {:.1e} times smaller (or fewer photons and iterations)",
        name("photons"),
        s.photons,
        name("iterations"),
        s.iterations,
        f32::MAX,
        bound / f32::MAX as f64
    ))
}

/// Warnings about the initial radius `r0` when it changes the result: below the pixel footprint
/// `footprint` (the median at the hitpoints) a disc holds fewer photons than the pixel
/// receives, and when it expects under one photon per hitpoint in the whole render the image
/// comes out (nearly) black; above the scene's diagonal every photon on a hitpoint's object
/// counts and the image is a blur. Only for a radius that was asked for (`s.radius`).
pub fn radius_warnings(scene: &Scene, s: &RenderSettings, footprint: f32, r0: f32) -> Vec<String> {
    let mut w = Vec::new();
    let Some(r) = s.radius else {
        return w;
    };
    let name = "the initial radius (--radius, or the scene file's [render] radius)";
    let area = scene.diffuse_area() as f64;
    let expected = if area > 0.0 {
        std::f64::consts::PI * (r0 as f64).powi(2) / area * s.photons as f64 * s.iterations as f64
    } else {
        f64::INFINITY
    };
    if expected < 1.0 {
        w.push(format!(
            "{name} {r:?} expects {expected:.1e} photons per hitpoint over the whole render (πR²/A × photons × iterations): the image will be black or nearly; expected a radius near the pixel footprint {footprint:.3e} or the automatic one (omit --radius)"
        ));
    } else if footprint > 0.0 && r < footprint {
        w.push(format!(
            "{name} {r:?} is below the pixel footprint {footprint:.3e} (median at the hitpoints): each disc gathers less than its pixel sees, so the image is noisier than the photons allow"
        ));
    }
    let diag = scene.diagonal();
    if r > diag {
        w.push(format!(
            "{name} {r:?} exceeds the scene's diagonal {diag:.3e}: every photon on a hitpoint's object counts and the image is a blur"
        ));
    }
    w
}
