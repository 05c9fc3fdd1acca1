//! The unbiased reference path tracer (next-event estimation, Russian roulette), independent
//! of PPM: PPM's accuracy is measured against it. It traces through pixel centres, as the eye
//! pass does, so both estimate the same pixel values.

use crate::cpu::photon::pick_emitter;
use crate::geometry::{spawn_origin, trace, unoccluded, v3, Ray};
use crate::image::Image;
use crate::rng::{Sampler, PATH_STREAM_BASE};
use crate::sampling::{cosine_hemisphere, triangle_point};
use crate::scene::{camera::primary_direction, Scene};
use crate::surface::{surface_hit, SurfaceHit};
use crate::types::{material_kind, Triangle};
use glam::Vec3;
use rayon::prelude::*;
use std::f32::consts::{FRAC_1_PI, PI};

/// Bounces before Russian roulette starts.
const RR_START: u32 = 3;
/// Hard cap on path length (only reached with vanishing probability).
const MAX_DEPTH: u32 = 256;

/// Direct light at diffuse point `x` of triangle `tri`, on the side of its normal `n`, from one
/// emitter sample (NEE). The shadow ray runs between [`spawn_origin`]s: from `x` on `n`'s side
/// to the light point on its emitting side (or to the point light), blocked by any hit between.
fn next_event(scene: &Scene, x: Vec3, n: Vec3, tri: &Triangle, s: &mut Sampler) -> Vec3 {
    let (u0, u1, u2) = (s.next(), s.next(), s.next());
    let e = &scene.emitters[pick_emitter(|i| scene.emitters[i].cdf, scene.emitters.len(), u0)];
    let pdf_e = e.power_pdf[3];
    if e.triangle != u32::MAX {
        let t = &scene.triangles[e.triangle as usize];
        let v0 = v3(t.v0);
        let p = triangle_point(v0, v3(t.v1) - v0, v3(t.v2) - v0, u1, u2);
        let nl = v3(t.normal);
        let d = p - x;
        let dist2 = d.length_squared();
        let dist = dist2.sqrt();
        let w = d / dist;
        let (cos_x, cos_l) = (n.dot(w), -nl.dot(w));
        if cos_x <= 0.0
            || cos_l <= 0.0
            || !unoccluded(
                &scene.bvh,
                &scene.triangles,
                spawn_origin(tri, x, n),
                spawn_origin(t, p, nl),
            )
        {
            return Vec3::ZERO;
        }
        let le = v3(scene.materials[t.material as usize].emission);
        le * (cos_x * cos_l / dist2) * (t.normal[3] / pdf_e)
    } else {
        let l = &scene.point_lights[e.light as usize];
        let d = v3(l.position) - x;
        let dist2 = d.length_squared();
        let dist = dist2.sqrt();
        let w = d / dist;
        let cos_x = n.dot(w);
        if cos_x <= 0.0
            || !unoccluded(
                &scene.bvh,
                &scene.triangles,
                spawn_origin(tri, x, n),
                v3(l.position),
            )
        {
            return Vec3::ZERO;
        }
        v3(l.power) * (cos_x / (4.0 * PI * dist2 * pdf_e))
    }
}

/// One path's radiance estimate through pixel (x, y).
pub fn radiance(
    scene: &Scene,
    x: u32,
    y: u32,
    width: u32,
    height: u32,
    seed: u32,
    sample: u32,
) -> Vec3 {
    let cam = scene.camera.data(width, height);
    let mut s = Sampler::new(seed, PATH_STREAM_BASE.wrapping_add(sample), y * width + x);
    let mut ray = Ray {
        origin: v3(cam.eye),
        dir: primary_direction(&cam, x, y, width, height),
    };
    let (mut l, mut beta) = (Vec3::ZERO, Vec3::ONE);
    let mut count_emission = true;
    for depth in 0..MAX_DEPTH {
        let Some(hit) = trace(&scene.bvh, &scene.triangles, &ray, 0.0) else {
            break;
        };
        let sh = surface_hit(scene, &ray, hit);
        let SurfaceHit {
            tri,
            mat,
            x: p,
            n,
            front,
            ..
        } = sh;
        if count_emission && front && mat.is_emitter() {
            l += beta * v3(mat.emission);
        }
        match mat.kind {
            material_kind::DIFFUSE => {
                let f = v3(mat.albedo) * FRAC_1_PI;
                l += beta * f * next_event(scene, p, n, tri, &mut s);
                beta *= v3(mat.albedo); // f·cos/pdf with cosine sampling
                ray = sh.leave(cosine_hemisphere(n, s.next(), s.next()));
                count_emission = false;
            }
            material_kind::MIRROR => {
                beta *= v3(mat.albedo);
                ray = sh.reflect(ray.dir);
                count_emission = true;
            }
            _ => {
                let d = sh.dielectric(ray.dir);
                ray = match d.refracted {
                    Some(t) if s.next() >= d.reflectance => sh.transmit(t),
                    _ => sh.reflect(ray.dir),
                };
                count_emission = true;
            }
        }
        if depth >= RR_START {
            let q = beta.max_element().min(0.95);
            if s.next() >= q {
                break;
            }
            beta /= q;
        }
    }
    l
}

/// Renders `spp` paths per pixel.
pub fn render(scene: &Scene, width: u32, height: u32, spp: u32, seed: u32) -> Image {
    render_with_variance(scene, width, height, spp, seed).0
}

/// Renders `spp` paths per pixel; also returns, per pixel and channel, the variance of that
/// mean (sample variance / spp), the reference's own noise that error metrics can remove.
pub fn render_with_variance(
    scene: &Scene,
    width: u32,
    height: u32,
    spp: u32,
    seed: u32,
) -> (Image, Image) {
    let mut acc = Accumulator::new(width, height, seed);
    acc.add(scene, spp);
    acc.images()
}

/// Per-pixel sums of a reference render that grows pass by pass (`ppmlab reference` shows
/// progress and stops on Ctrl-C between passes). Each pixel adds its paths in path order, so any
/// split into passes gives the bits of one pass of the same total.
pub struct Accumulator {
    width: u32,
    height: u32,
    seed: u32,
    /// Per pixel: sum and sum of squares of its path radiances.
    sums: Vec<([f64; 3], [f64; 3])>,
    /// Paths per pixel so far.
    done: u32,
}

impl Accumulator {
    /// An empty render.
    pub fn new(width: u32, height: u32, seed: u32) -> Self {
        Accumulator {
            width,
            height,
            seed,
            sums: vec![([0.0; 3], [0.0; 3]); width as usize * height as usize],
            done: 0,
        }
    }

    /// Paths per pixel so far.
    pub fn done(&self) -> u32 {
        self.done
    }

    /// Adds `spp` paths to every pixel (paths `done..done + spp`).
    pub fn add(&mut self, scene: &Scene, spp: u32) {
        let (width, height, seed, first) = (self.width, self.height, self.seed, self.done);
        self.sums
            .par_iter_mut()
            .enumerate()
            .for_each(|(p, (s, s2))| {
                let p = p as u32;
                let (x, y) = (p % width, p / width);
                for k in first..first + spp {
                    let l = radiance(scene, x, y, width, height, seed, k);
                    for (c, v) in l.to_array().into_iter().enumerate() {
                        s[c] += v as f64;
                        s2[c] += v as f64 * v as f64;
                    }
                }
            });
        self.done += spp;
    }

    /// The mean image and the variance of each pixel's mean (zero with fewer than two paths).
    pub fn images(&self) -> (Image, Image) {
        let spp = self.done;
        let n = spp.max(1) as f64;
        let (mean, var): (Vec<[f32; 3]>, Vec<[f32; 3]>) = self
            .sums
            .iter()
            .map(|(s, s2)| {
                let m = s.map(|v| v / n);
                let var = if spp > 1 {
                    [0, 1, 2].map(|c| ((s2[c] - n * m[c] * m[c]).max(0.0) / (n - 1.0) / n) as f32)
                } else {
                    [0.0; 3]
                };
                (m.map(|v| v as f32), var)
            })
            .unzip();
        let (width, height) = (self.width, self.height);
        (
            Image {
                width,
                height,
                data: mean,
            },
            Image {
                width,
                height,
                data: var,
            },
        )
    }
}
