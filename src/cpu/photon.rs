//! The CPU photon pass (paper block 2), the reference for `kernels/photon.cl`.
//!
//! Path `i` of iteration `k` draws its numbers from `Sampler(seed, k, i)`: dimensions 0–4
//! choose the emitter, the point and the direction; bounce b uses dimensions 5 + 4b … 8 + 4b
//! (Russian roulette or Fresnel choice, then two for the new direction). Photons are stored at
//! every diffuse hit; diffuse continuation uses Russian roulette on the albedo's maximum.

use crate::geometry::{spawn_origin, trace, v3, Ray};
use crate::rng::random_f32;
use crate::sampling::{cosine_hemisphere, triangle_point, uniform_sphere};
use crate::scene::Scene;
use crate::surface::{surface_hit, SurfaceHit};
use crate::types::{material_kind, Photon};
use ppmlab_clustering::lit_side;
use rayon::prelude::*;

pub use crate::pipeline::MAX_PHOTON_BOUNCES;

/// Index of the emitter whose cumulative probability first exceeds `u` (binary search).
pub fn pick_emitter(cdf: impl Fn(usize) -> f32, len: usize, u: f32) -> usize {
    let (mut lo, mut hi) = (0usize, len - 1);
    while lo < hi {
        let mid = (lo + hi) / 2;
        if u < cdf(mid) {
            hi = mid;
        } else {
            lo = mid + 1;
        }
    }
    lo
}

/// Traces photon path `path` of `iteration`, appending the photons it stores; returns the rays
/// it traced.
pub fn trace_photon(
    scene: &Scene,
    seed: u32,
    iteration: u32,
    path: u32,
    out: &mut Vec<Photon>,
) -> u32 {
    let r = |dim: u32| random_f32(seed, iteration, path, dim);
    let e = &scene.emitters[pick_emitter(|i| scene.emitters[i].cdf, scene.emitters.len(), r(0))];
    let pdf = e.power_pdf[3];
    let mut flux = v3(e.power_pdf) / pdf;
    let mut ray = if e.triangle != u32::MAX {
        let t = &scene.triangles[e.triangle as usize];
        let n = v3(t.normal);
        let p = triangle_point(
            v3(t.v0),
            v3(t.v1) - v3(t.v0),
            v3(t.v2) - v3(t.v0),
            r(1),
            r(2),
        );
        Ray {
            origin: spawn_origin(t, p, n),
            dir: cosine_hemisphere(n, r(3), r(4)),
        }
    } else {
        let l = &scene.point_lights[e.light as usize];
        Ray {
            origin: v3(l.position),
            dir: uniform_sphere(r(3), r(4)),
        }
    };
    for bounce in 0..MAX_PHOTON_BOUNCES {
        let Some(hit) = trace(&scene.bvh, &scene.triangles, &ray, 0.0) else {
            return bounce + 1;
        };
        let sh = surface_hit(scene, &ray, hit);
        let SurfaceHit {
            tri,
            mat,
            x,
            n,
            front,
            ..
        } = sh;
        let d0 = 5 + 4 * bounce;
        match mat.kind {
            material_kind::DIFFUSE => {
                out.push(Photon {
                    position: [x.x, x.y, x.z, 0.0],
                    power: flux.extend(0.0).into(),
                    object: tri.object,
                    path,
                    bounce,
                    side: lit_side::pack_side_coded(ray.dir.to_array(), tri.normal_codes, front),
                });
                let albedo = v3(mat.albedo);
                let q = albedo.max_element();
                if r(d0) >= q {
                    return bounce + 1;
                }
                flux *= albedo / q;
                ray = sh.leave(cosine_hemisphere(n, r(d0 + 1), r(d0 + 2)));
            }
            material_kind::MIRROR => {
                flux *= v3(mat.albedo);
                ray = sh.reflect(ray.dir);
            }
            _ => {
                let d = sh.dielectric(ray.dir);
                ray = match d.refracted {
                    Some(t) if r(d0) >= d.reflectance => sh.transmit(t),
                    _ => sh.reflect(ray.dir),
                };
            }
        }
    }
    MAX_PHOTON_BOUNCES
}

/// One iteration's photon pass: `count` paths, photons in (path, bounce) order.
pub fn photon_pass(scene: &Scene, seed: u32, iteration: u32, count: u32) -> Vec<Photon> {
    photon_pass_with_rays(scene, seed, iteration, count).0
}

/// [`photon_pass`] and the rays it traced.
pub fn photon_pass_with_rays(
    scene: &Scene,
    seed: u32,
    iteration: u32,
    count: u32,
) -> (Vec<Photon>, u64) {
    const CHUNK: u32 = 4096;
    let chunks: Vec<(Vec<Photon>, u64)> = (0..count.div_ceil(CHUNK))
        .into_par_iter()
        .map(|c| {
            let mut v = Vec::with_capacity(CHUNK as usize * 3);
            let mut rays = 0u64;
            for p in c * CHUNK..((c + 1) * CHUNK).min(count) {
                rays += trace_photon(scene, seed, iteration, p, &mut v) as u64;
            }
            (v, rays)
        })
        .collect();
    let rays = chunks.iter().map(|c| c.1).sum();
    (chunks.into_iter().flat_map(|c| c.0).collect(), rays)
}
