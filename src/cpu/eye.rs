//! The CPU eye pass (paper block 1): one hitpoint per pixel at the first diffuse surface after
//! specular bounces; directly seen emission is kept per pixel. Mirrored by `kernels/eye.cl`.

use crate::geometry::{trace, v3, Ray};
use crate::rng::{random_f32, EYE_STREAM};
use crate::sampling::{dielectric, reflect};
use crate::scene::{camera::primary_direction, Scene};
use crate::types::{material_kind, Hitpoint};
use glam::Vec3;
use rayon::prelude::*;

/// Maximum specular bounces followed from the eye.
pub const MAX_EYE_DEPTH: u32 = 10;

/// What the eye pass produces for one pixel.
#[derive(Clone, Copy, Debug, Default)]
pub struct EyeSample {
    /// The hitpoint (valid = 0 when the path found no diffuse surface).
    pub hitpoint: Hitpoint,
    /// Emission seen directly (through specular bounces), rgb.
    pub direct: [f32; 3],
    /// Distance travelled from the eye to the hitpoint (for the pixel footprint).
    pub distance: f32,
}

/// Traces pixel `(x, y)`'s eye path.
pub fn eye_sample(scene: &Scene, x: u32, y: u32, width: u32, height: u32, seed: u32) -> EyeSample {
    let cam = scene.camera.data(width, height);
    let pixel = y * width + x;
    let mut ray = Ray { origin: v3(cam.eye), dir: primary_direction(&cam, x, y, width, height) };
    let mut throughput = Vec3::ONE;
    let mut out = EyeSample::default();
    let eps = scene.epsilon();
    let mut travelled = 0.0;
    for depth in 0..MAX_EYE_DEPTH {
        let Some(hit) = trace(&scene.bvh, &scene.triangles, &ray, eps) else { break };
        let tri = &scene.triangles[hit.triangle as usize];
        let mat = &scene.materials[tri.material as usize];
        let x_hit = ray.origin + ray.dir * hit.t;
        travelled += hit.t;
        let ng = v3(tri.normal);
        let front = ray.dir.dot(ng) < 0.0;
        let n = if front { ng } else { -ng };
        if front && mat.is_emitter() {
            let e = throughput * v3(mat.emission);
            out.direct = [out.direct[0] + e.x, out.direct[1] + e.y, out.direct[2] + e.z];
        }
        match mat.kind {
            material_kind::DIFFUSE => {
                let w = throughput * v3(mat.albedo) * std::f32::consts::FRAC_1_PI;
                out.hitpoint =
                    Hitpoint { pos_r2: [x_hit.x, x_hit.y, x_hit.z, 0.0], normal_n: [n.x, n.y, n.z, 0.0], weight: [w.x, w.y, w.z, 0.0], tau: [0.0; 4], pixel, object: tri.object, valid: 1, _pad: 0 };
                out.distance = travelled;
                break;
            }
            material_kind::MIRROR => {
                throughput *= v3(mat.albedo);
                ray = Ray { origin: x_hit + n * eps, dir: reflect(ray.dir, n) };
            }
            _ => {
                let d = dielectric(ray.dir, ng, mat.ior);
                let u = random_f32(seed, EYE_STREAM, pixel, depth);
                ray = match d.refracted {
                    Some(t) if u >= d.reflectance => Ray { origin: x_hit - n * eps, dir: t },
                    _ => Ray { origin: x_hit + n * eps, dir: reflect(ray.dir, n) },
                };
            }
        }
    }
    out
}

/// The whole eye pass, in pixel order.
pub fn eye_pass(scene: &Scene, width: u32, height: u32, seed: u32) -> Vec<EyeSample> {
    (0..width * height).into_par_iter().map(|p| eye_sample(scene, p % width, p / width, width, height, seed)).collect()
}
