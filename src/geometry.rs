//! Ray–triangle intersection and iterative BVH traversal, mirrored in `kernels/trace.h`.

use crate::types::{BvhNode, Triangle};
use glam::Vec3;

/// A ray with origin and (unit) direction.
#[derive(Clone, Copy, Debug)]
pub struct Ray {
    /// Origin.
    pub origin: Vec3,
    /// Unit direction.
    pub dir: Vec3,
}

/// The nearest intersection along a ray.
#[derive(Clone, Copy, Debug)]
pub struct Hit {
    /// Ray parameter.
    pub t: f32,
    /// Index of the triangle hit (into the BVH-ordered triangle array).
    pub triangle: u32,
}

/// Smallest ray parameter accepted, relative to scene scale (set by the caller via `t_min`).
pub const RAY_EPSILON: f32 = 1e-4;

/// Takes the xyz of a float4.
#[inline]
pub fn v3(a: [f32; 4]) -> Vec3 {
    Vec3::new(a[0], a[1], a[2])
}

/// Möller–Trumbore ray–triangle test; returns t in (t_min, t_max) or None.
#[inline]
pub fn intersect_triangle(ray: &Ray, tri: &Triangle, t_min: f32, t_max: f32) -> Option<f32> {
    let e1 = v3(tri.e1);
    let e2 = v3(tri.e2);
    let p = ray.dir.cross(e2);
    let det = e1.dot(p);
    if det.abs() < 1e-12 {
        return None;
    }
    let inv = 1.0 / det;
    let s = ray.origin - v3(tri.v0);
    let u = s.dot(p) * inv;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let v = ray.dir.dot(q) * inv;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    let t = e2.dot(q) * inv;
    (t > t_min && t < t_max).then_some(t)
}

/// Slab test of a ray against a node's box; returns the entry distance when hit within t_max.
#[inline]
fn intersect_box(node: &BvhNode, origin: Vec3, inv_dir: Vec3, t_max: f32) -> Option<f32> {
    let t0 = (Vec3::new(node.min_x, node.min_y, node.min_z) - origin) * inv_dir;
    let t1 = (Vec3::new(node.max_x, node.max_y, node.max_z) - origin) * inv_dir;
    let tmin = t0.min(t1).max_element().max(0.0);
    let tmax = t0.max(t1).min_element().min(t_max);
    (tmin <= tmax).then_some(tmin)
}

/// Maximum BVH depth supported by the fixed traversal stack (also in `kernels/trace.h`).
pub const BVH_STACK: usize = 64;

/// Nearest hit of `ray` in the flattened BVH, iterative with a small stack.
pub fn trace(nodes: &[BvhNode], tris: &[Triangle], ray: &Ray, t_min: f32) -> Option<Hit> {
    if nodes.is_empty() {
        return None;
    }
    let inv_dir = Vec3::ONE / ray.dir;
    let mut best: Option<Hit> = None;
    let mut t_max = f32::INFINITY;
    let mut stack = [0u32; BVH_STACK];
    let mut sp = 1usize;
    while sp > 0 {
        sp -= 1;
        let node = &nodes[stack[sp] as usize];
        if intersect_box(node, ray.origin, inv_dir, t_max).is_none() {
            continue;
        }
        if node.count > 0 {
            for i in node.left_first..node.left_first + node.count {
                if let Some(t) = intersect_triangle(ray, &tris[i as usize], t_min, t_max) {
                    t_max = t;
                    best = Some(Hit { t, triangle: i });
                }
            }
        } else if sp + 2 <= BVH_STACK {
            stack[sp] = node.left_first;
            stack[sp + 1] = node.left_first + 1;
            sp += 2;
        }
    }
    best
}

/// True when nothing blocks the segment from `origin` along `dir` up to `dist`.
pub fn visible(
    nodes: &[BvhNode],
    tris: &[Triangle],
    origin: Vec3,
    dir: Vec3,
    dist: f32,
    eps: f32,
) -> bool {
    match trace(nodes, tris, &Ray { origin, dir }, eps) {
        Some(h) => h.t >= dist - eps,
        None => true,
    }
}
