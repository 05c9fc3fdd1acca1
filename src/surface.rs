//! Where a ray meets a surface, the step every tracer takes (the eye pass, the photon pass and
//! the path tracer): the triangle and its material, the hit point, the geometric normal and the
//! normal oriented toward the side the ray arrived from, and the rays that leave it (a mirror
//! reflection or a diffuse bounce on the arrival side, a refraction through it). Mirrored by
//! `surface_hit` and its helpers in kernels/surface.h, in the same operation order, so the
//! OpenCL eye and photon passes reproduce the CPU's.

use crate::geometry::{spawn_origin, v3, Hit, Ray};
use crate::sampling::{dielectric, reflect, Dielectric};
use crate::scene::Scene;
use crate::types::{Material, Triangle};
use glam::Vec3;

/// A ray's hit, seen from the ray.
#[derive(Clone, Copy, Debug)]
pub struct SurfaceHit<'a> {
    /// The triangle hit.
    pub tri: &'a Triangle,
    /// Its material.
    pub mat: &'a Material,
    /// The hit point, origin + t · direction.
    pub x: Vec3,
    /// The triangle's geometric normal.
    pub ng: Vec3,
    /// The geometric normal oriented toward the side the ray came from.
    pub n: Vec3,
    /// True when the ray arrived on the side the geometric normal points to.
    pub front: bool,
}

/// The surface `hit` of `ray` in `scene`.
#[inline]
pub fn surface_hit<'a>(scene: &'a Scene, ray: &Ray, hit: Hit) -> SurfaceHit<'a> {
    let tri = &scene.triangles[hit.triangle as usize];
    let mat = &scene.materials[tri.material as usize];
    let x = ray.origin + ray.dir * hit.t;
    let ng = v3(tri.normal);
    let front = ray.dir.dot(ng) < 0.0;
    let n = if front { ng } else { -ng };
    SurfaceHit {
        tri,
        mat,
        x,
        ng,
        n,
        front,
    }
}

impl SurfaceHit<'_> {
    /// A ray leaving on the arrival side in direction `dir` (a diffuse bounce).
    #[inline]
    pub fn leave(&self, dir: Vec3) -> Ray {
        Ray {
            origin: spawn_origin(self.tri, self.x, self.n),
            dir,
        }
    }
    /// The mirror reflection of the arriving direction `d`.
    #[inline]
    pub fn reflect(&self, d: Vec3) -> Ray {
        self.leave(reflect(d, self.n))
    }
    /// A ray continuing through the surface in direction `dir` (a refraction).
    #[inline]
    pub fn transmit(&self, dir: Vec3) -> Ray {
        Ray {
            origin: spawn_origin(self.tri, self.x, -self.n),
            dir,
        }
    }
    /// Fresnel reflectance and refraction of the arriving direction `d` at this glass.
    #[inline]
    pub fn dielectric(&self, d: Vec3) -> Dielectric {
        dielectric(d, self.ng, self.mat.ior)
    }
}
