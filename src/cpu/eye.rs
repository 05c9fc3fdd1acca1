//! The CPU eye pass (paper block 1): each pixel's eye path is followed through specular bounces
//! to the first diffuse surface, where it stores a hitpoint; directly seen emission is kept per
//! pixel. At glass the path splits into its reflected and refracted branches (weights R and
//! 1 − R) while the pixel has fewer than [`eye_slots`] branches, so the hitpoints of a pixel
//! behind glass estimate the Fresnel-weighted sum of both sides instead of freezing one random
//! choice for the whole render; past that, one branch is chosen with probability R (unbiased,
//! but fixed per pixel). Mirrored by `kernels/eye.cl`.

use crate::geometry::{trace, v3, Ray};
use crate::rng::{random_f32, EYE_STREAM};
use crate::sampling::{dielectric, reflect};
use crate::scene::{camera::primary_direction, Scene};
use crate::types::{material_kind, Hitpoint};
use glam::Vec3;
use rayon::prelude::*;

/// Maximum specular bounces followed from the eye along one branch.
pub const MAX_EYE_DEPTH: u32 = 10;

/// Hitpoint slots per pixel in a scene with glass (most branches an eye path splits into).
pub const EYE_SPLIT_SLOTS: u32 = 4;

/// Hitpoint slots per pixel: [`EYE_SPLIT_SLOTS`] when a triangle of the scene is glass, else 1.
pub fn eye_slots(scene: &Scene) -> u32 {
    if scene.triangles.iter().any(|t| scene.materials[t.material as usize].kind == material_kind::GLASS) {
        EYE_SPLIT_SLOTS
    } else {
        1
    }
}

/// What the eye pass produces for one hitpoint slot (`eye_slots` per pixel, pixel-major).
#[derive(Clone, Copy, Debug, Default)]
pub struct EyeSample {
    /// The hitpoint (valid = 0 when the slot's branch found no diffuse surface or is unused).
    pub hitpoint: Hitpoint,
    /// Emission seen directly (through specular bounces) by all of the pixel's branches, rgb;
    /// held by the pixel's first slot only (zero in the others).
    pub direct: [f32; 3],
    /// Distance travelled from the eye to the hitpoint (for the pixel footprint).
    pub distance: f32,
}

/// One pending eye branch.
#[derive(Clone, Copy)]
struct Branch {
    ray: Ray,
    throughput: Vec3,
    depth: u32,
    travelled: f32,
    slot: u32,
}

/// Traces pixel `(x, y)`'s eye paths into `out` (its `eye_slots` slots, all overwritten).
pub fn eye_pixel(scene: &Scene, x: u32, y: u32, width: u32, height: u32, seed: u32, out: &mut [EyeSample]) {
    let cam = scene.camera.data(width, height);
    let pixel = y * width + x;
    let slots = out.len() as u32;
    out.fill(EyeSample::default());
    let eps = scene.epsilon();
    let mut direct = Vec3::ZERO;
    let mut stack = [None::<Branch>; EYE_SPLIT_SLOTS as usize];
    let mut pending = 1usize;
    stack[0] = Some(Branch { ray: Ray { origin: v3(cam.eye), dir: primary_direction(&cam, x, y, width, height) }, throughput: Vec3::ONE, depth: 0, travelled: 0.0, slot: 0 });
    let mut started = 1u32;
    while pending > 0 {
        pending -= 1;
        let Some(Branch { mut ray, mut throughput, depth: first, mut travelled, slot }) = stack[pending].take() else { break };
        for depth in first..MAX_EYE_DEPTH {
            let Some(hit) = trace(&scene.bvh, &scene.triangles, &ray, eps) else { break };
            let tri = &scene.triangles[hit.triangle as usize];
            let mat = &scene.materials[tri.material as usize];
            let x_hit = ray.origin + ray.dir * hit.t;
            travelled += hit.t;
            let ng = v3(tri.normal);
            let front = ray.dir.dot(ng) < 0.0;
            let n = if front { ng } else { -ng };
            if front && mat.is_emitter() {
                direct += throughput * v3(mat.emission);
            }
            match mat.kind {
                material_kind::DIFFUSE => {
                    let w = throughput * v3(mat.albedo) * std::f32::consts::FRAC_1_PI;
                    let o = &mut out[slot as usize];
                    o.hitpoint = Hitpoint {
                        pos_r2: [x_hit.x, x_hit.y, x_hit.z, 0.0],
                        normal_n: [n.x, n.y, n.z, 0.0],
                        weight: [w.x, w.y, w.z, 0.0],
                        tau: [0.0; 4],
                        pixel,
                        object: tri.object,
                        valid: 1,
                        _pad: 0,
                    };
                    o.distance = travelled;
                    break;
                }
                material_kind::MIRROR => {
                    throughput *= v3(mat.albedo);
                    ray = Ray { origin: x_hit + n * eps, dir: reflect(ray.dir, n) };
                }
                _ => {
                    let d = dielectric(ray.dir, ng, mat.ior);
                    let reflected = Ray { origin: x_hit + n * eps, dir: reflect(ray.dir, n) };
                    ray = match d.refracted {
                        Some(t) if started < slots => {
                            // Split: the reflected branch waits on the stack with weight R.
                            stack[pending] = Some(Branch { ray: reflected, throughput: throughput * d.reflectance, depth: depth + 1, travelled, slot: started });
                            pending += 1;
                            started += 1;
                            throughput *= 1.0 - d.reflectance;
                            Ray { origin: x_hit - n * eps, dir: t }
                        }
                        Some(t) if random_f32(seed, EYE_STREAM, pixel, slot * MAX_EYE_DEPTH + depth) >= d.reflectance => Ray { origin: x_hit - n * eps, dir: t },
                        _ => reflected,
                    };
                }
            }
        }
    }
    out[0].direct = direct.to_array();
}

/// The whole eye pass: `eye_slots(scene)` samples per pixel, pixel-major.
pub fn eye_pass(scene: &Scene, width: u32, height: u32, seed: u32) -> Vec<EyeSample> {
    let k = eye_slots(scene) as usize;
    let mut v = vec![EyeSample::default(); width as usize * height as usize * k];
    v.par_chunks_mut(k).enumerate().for_each(|(p, out)| eye_pixel(scene, p as u32 % width, p as u32 / width, width, height, seed, out));
    v
}

/// Directly seen emission per pixel from an eye pass's samples (`pixels` of them).
pub fn direct_per_pixel(samples: &[EyeSample], pixels: usize) -> Vec<[f32; 3]> {
    let k = (samples.len() / pixels.max(1)).max(1);
    samples.chunks(k).map(|c| c[0].direct).collect()
}
