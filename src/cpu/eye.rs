//! The CPU eye pass (paper block 1): each pixel's eye path is followed through specular bounces
//! to the first diffuse surface, where it stores a hitpoint; directly seen emission is kept per
//! pixel. At glass the path splits into its reflected and refracted branches (weights R and
//! 1 − R) while the pixel has fewer than [`max_eye_branches`](crate::pipeline::max_eye_branches) branches, so the hitpoints of a pixel
//! behind glass estimate the Fresnel-weighted sum of both sides instead of freezing one random
//! choice for the whole render; past that, one branch is chosen with probability R (unbiased,
//! but fixed per pixel). Mirrored by `kernels/eye.cl`.

use crate::geometry::{trace, v3, Ray};
use crate::pipeline::{max_eye_branches, EyePass, MAX_EYE_BRANCHES};
use crate::rng::{random_f32, EYE_STREAM};
use crate::scene::{camera::primary_direction, Scene};
use crate::surface::{surface_hit, SurfaceHit};
use crate::types::{material_kind, Hitpoint};
use glam::Vec3;
use rayon::prelude::*;

/// Maximum specular bounces followed from the eye along one branch.
pub const MAX_EYE_DEPTH: u32 = 10;

/// One pending eye branch.
#[derive(Clone, Copy)]
struct Branch {
    ray: Ray,
    throughput: Vec3,
    depth: u32,
    travelled: f32,
    /// Index of the branch (its random dimensions: branch · MAX_EYE_DEPTH + depth).
    branch: u32,
}

/// Traces pixel `pixel` (= y · width + x)'s eye paths with at most `slots` branches, calling `emit(hitpoint,
/// distance)` for each branch that ends on a diffuse surface, in the order they end; returns
/// the directly seen emission.
pub fn eye_pixel(
    scene: &Scene,
    pixel: u32,
    width: u32,
    height: u32,
    seed: u32,
    slots: u32,
    mut emit: impl FnMut(Hitpoint, f32),
) -> ([f32; 3], u32) {
    let cam = scene.camera.data(width, height);
    let mut rays = 0u32;
    let (x, y) = (pixel % width, pixel / width);
    let slots = slots.clamp(1, MAX_EYE_BRANCHES);
    let mut direct = Vec3::ZERO;
    let mut stack = [None::<Branch>; MAX_EYE_BRANCHES as usize];
    let mut pending = 1usize;
    stack[0] = Some(Branch {
        ray: Ray {
            origin: v3(cam.eye),
            dir: primary_direction(&cam, x, y, width, height),
        },
        throughput: Vec3::ONE,
        depth: 0,
        travelled: 0.0,
        branch: 0,
    });
    let mut started = 1u32;
    while pending > 0 {
        pending -= 1;
        let Some(Branch {
            mut ray,
            mut throughput,
            depth: first,
            mut travelled,
            branch,
        }) = stack[pending].take()
        else {
            break;
        };
        for depth in first..MAX_EYE_DEPTH {
            rays += 1;
            let Some(hit) = trace(&scene.bvh, &scene.triangles, &ray, 0.0) else {
                break;
            };
            let sh = surface_hit(scene, &ray, hit);
            let SurfaceHit {
                tri,
                mat,
                x: x_hit,
                n,
                front,
                ..
            } = sh;
            travelled += hit.t;
            if front && mat.is_emitter() {
                direct += throughput * v3(mat.emission);
            }
            match mat.kind {
                material_kind::DIFFUSE => {
                    let w = throughput * v3(mat.albedo) * std::f32::consts::FRAC_1_PI;
                    let mut h = Hitpoint {
                        pos_r2: [x_hit.x, x_hit.y, x_hit.z, 0.0],
                        normal_n: [n.x, n.y, n.z, 0.0],
                        weight: [w.x, w.y, w.z],
                        ..Default::default()
                    };
                    h.set_object(tri.object);
                    h.set_pixel(pixel, true);
                    emit(h, travelled);
                    break;
                }
                material_kind::MIRROR => {
                    throughput *= v3(mat.albedo);
                    ray = sh.reflect(ray.dir);
                }
                _ => {
                    let d = sh.dielectric(ray.dir);
                    let reflected = sh.reflect(ray.dir);
                    ray = match d.refracted {
                        Some(t) if started < slots => {
                            // Split: the reflected branch waits on the stack with weight R.
                            stack[pending] = Some(Branch {
                                ray: reflected,
                                throughput: throughput * d.reflectance,
                                depth: depth + 1,
                                travelled,
                                branch: started,
                            });
                            pending += 1;
                            started += 1;
                            throughput *= 1.0 - d.reflectance;
                            sh.transmit(t)
                        }
                        Some(t)
                            if random_f32(
                                seed,
                                EYE_STREAM,
                                pixel,
                                branch * MAX_EYE_DEPTH + depth,
                            ) >= d.reflectance =>
                        {
                            sh.transmit(t)
                        }
                        _ => reflected,
                    };
                }
            }
        }
    }
    (direct.to_array(), rays)
}

/// Pixels traced per parallel task of the eye pass (each task fills its own compact lists).
const EYE_CHUNK: u32 = 4096;

/// The whole eye pass, `max_eye_branches(scene)` branches at most per pixel.
pub fn eye_pass(scene: &Scene, width: u32, height: u32, seed: u32) -> EyePass {
    let k = max_eye_branches(scene);
    let n = width * height;
    let parts: Vec<EyePass> = (0..n.div_ceil(EYE_CHUNK))
        .into_par_iter()
        .map(|c| {
            let mut part = EyePass::default();
            for p in c * EYE_CHUNK..((c + 1) * EYE_CHUNK).min(n) {
                let (d, rays) = eye_pixel(scene, p, width, height, seed, k, |h, t| {
                    part.hitpoints.push(h);
                    part.distances.push(t);
                });
                part.direct.push(d);
                part.rays += rays as u64;
            }
            part
        })
        .collect();
    let total: usize = parts.iter().map(|p| p.hitpoints.len()).sum();
    let mut out = EyePass {
        hitpoints: Vec::with_capacity(total),
        distances: Vec::with_capacity(total),
        direct: Vec::with_capacity(n as usize),
        rays: parts.iter().map(|p| p.rays).sum(),
    };
    for p in parts {
        out.hitpoints.extend_from_slice(&p.hitpoints);
        out.distances.extend_from_slice(&p.distances);
        out.direct.extend_from_slice(&p.direct);
    }
    out
}
