//! Ray–triangle intersection, BVH traversal and the origins of rays that leave a surface,
//! mirrored in `kernels/geometry.h` (same operation order).
//!
//! Closed surfaces stay closed, with no scene-sized epsilon and no minimum t:
//! - the triangle test is watertight (Woop, Benthin, Wald 2013, "Watertight Ray/Triangle
//!   Intersection", as pbrt-v4's `IntersectTriangle` without its double-precision fallback):
//!   two triangles that share an edge decide a ray through it with the same edge function of
//!   opposite sign, so no ray passes between them (an edge or vertex hit counts for both);
//! - the slab test widens each box's exit distance by 1 + 2γ₃ (pbrt), so rounding never culls
//!   the box of a flat leaf (an axis-aligned face) that the ray does hit;
//! - a ray that leaves a surface starts at [`spawn_origin`]: on the triangle, moved inside it
//!   away from its edges and off its plane along the normal by a few dozen ulps of the
//!   triangle's coordinates (far above the test's rounding, far below any modelled feature).
//!   It starts on the side it leaves on, also at a concave edge or corner where another face
//!   meets the triangle, so traversal accepts every hit at t > 0 and a face just beyond the
//!   origin is never skipped.
//!
//! The test reads the stored vertices themselves: rebuilt from edges as v0 + (v1 − v0), a corner
//! can differ from the neighbour's by an ulp and open a crack.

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

/// The unit roundoff of f32 (half its machine epsilon).
pub const UNIT_ROUNDOFF: f32 = f32::EPSILON * 0.5;

/// γₙ = n·u / (1 − n·u): pbrt's bound on the relative error of n rounded operations.
pub const fn gamma(n: u32) -> f32 {
    let nu = n as f32 * UNIT_ROUNDOFF;
    nu / (1.0 - nu)
}

/// The slab test's widening of a box's exit distance (pbrt: 1 + 2γ₃).
const BOX_SLACK: f32 = 1.0 + 2.0 * gamma(3);

/// The offset of [`spawn_origin`] off the plane, in units of u × the triangle's coordinate
/// magnitude (64 ulps: the test's rounding is a few).
pub const SPAWN_ULPS: f32 = 64.0;

/// Takes the xyz of a float4.
#[inline]
pub fn v3(a: [f32; 4]) -> Vec3 {
    Vec3::new(a[0], a[1], a[2])
}

/// A ray prepared for the watertight test: the axis of its largest direction component becomes
/// z (`k`: the permutation x, y, z), and the shear (sx, sy, sz) maps the direction to +z.
#[derive(Clone, Copy, Debug)]
pub struct RayFrame {
    origin: Vec3,
    k: [usize; 3],
    shear: Vec3,
}

impl RayFrame {
    /// The frame of `ray`.
    #[inline]
    pub fn new(ray: &Ray) -> Self {
        let a = ray.dir.abs();
        let kz = if a.x > a.y {
            if a.x > a.z {
                0
            } else {
                2
            }
        } else if a.y > a.z {
            1
        } else {
            2
        };
        let kx = if kz == 2 { 0 } else { kz + 1 };
        let ky = if kx == 2 { 0 } else { kx + 1 };
        let d = ray.dir;
        let shear = Vec3::new(-d[kx] / d[kz], -d[ky] / d[kz], 1.0 / d[kz]);
        RayFrame {
            origin: ray.origin,
            k: [kx, ky, kz],
            shear,
        }
    }
}

/// The watertight test of `tri` against a prepared ray; returns t in (t_min, t_max) or None.
#[inline]
pub fn intersect_frame(f: &RayFrame, tri: &Triangle, t_min: f32, t_max: f32) -> Option<f32> {
    let p0 = v3(tri.v0) - f.origin;
    let p1 = v3(tri.v1) - f.origin;
    let p2 = v3(tri.v2) - f.origin;
    let [kx, ky, kz] = f.k;
    let (sx, sy, sz) = (f.shear.x, f.shear.y, f.shear.z);
    let (z0, z1, z2) = (p0[kz], p1[kz], p2[kz]);
    let (x0, y0) = (p0[kx] + sx * z0, p0[ky] + sy * z0);
    let (x1, y1) = (p1[kx] + sx * z1, p1[ky] + sy * z1);
    let (x2, y2) = (p2[kx] + sx * z2, p2[ky] + sy * z2);
    let e0 = x1 * y2 - y1 * x2;
    let e1 = x2 * y0 - y2 * x0;
    let e2 = x0 * y1 - y0 * x1;
    if (e0 < 0.0 || e1 < 0.0 || e2 < 0.0) && (e0 > 0.0 || e1 > 0.0 || e2 > 0.0) {
        return None;
    }
    let det = e0 + e1 + e2;
    if det == 0.0 {
        return None;
    }
    let (z0, z1, z2) = (z0 * sz, z1 * sz, z2 * sz);
    let t_scaled = e0 * z0 + e1 * z1 + e2 * z2;
    if det < 0.0 && (t_scaled >= 0.0 || t_scaled < t_max * det) {
        return None;
    }
    if det > 0.0 && (t_scaled <= 0.0 || t_scaled > t_max * det) {
        return None;
    }
    let t = t_scaled * (1.0 / det);
    (t > t_min && t < t_max).then_some(t)
}

/// The watertight ray–triangle test; returns t in (t_min, t_max) or None.
#[inline]
pub fn intersect_triangle(ray: &Ray, tri: &Triangle, t_min: f32, t_max: f32) -> Option<f32> {
    intersect_frame(&RayFrame::new(ray), tri, t_min, t_max)
}

/// Slab test of a ray against a node's box, its exit distance widened by 1 + 2γ₃; returns the
/// entry distance when hit within t_max.
#[inline]
fn intersect_box(node: &BvhNode, origin: Vec3, inv_dir: Vec3, t_max: f32) -> Option<f32> {
    let t0 = (Vec3::new(node.min_x, node.min_y, node.min_z) - origin) * inv_dir;
    let t1 = (Vec3::new(node.max_x, node.max_y, node.max_z) - origin) * inv_dir;
    let tmin = max_element3(fmin3(t0, t1)).max(0.0);
    let tmax = (min_element3(fmax3(t0, t1)) * BOX_SLACK).min(t_max);
    (tmin <= tmax).then_some(tmin)
}

// The slab test's min and max are f32::min/max, which drop a NaN (0 × ∞ when the origin lies in
// a face plane and the direction is parallel to it) as OpenCL's fmin/fmax do; glam's Vec3
// min/max/…_element compare instead and would keep it.
#[inline]
fn fmin3(a: Vec3, b: Vec3) -> Vec3 {
    Vec3::new(a.x.min(b.x), a.y.min(b.y), a.z.min(b.z))
}

#[inline]
fn fmax3(a: Vec3, b: Vec3) -> Vec3 {
    Vec3::new(a.x.max(b.x), a.y.max(b.y), a.z.max(b.z))
}

#[inline]
fn max_element3(a: Vec3) -> f32 {
    a.x.max(a.y.max(a.z))
}

#[inline]
fn min_element3(a: Vec3) -> f32 {
    a.x.min(a.y.min(a.z))
}

/// Maximum BVH depth supported by the fixed traversal stack (also in `kernels/geometry.h`).
pub const BVH_STACK: usize = 64;

/// Nearest hit of `ray` in the flattened BVH with t > t_min (0 for a ray from
/// [`spawn_origin`] or a camera), iterative with a small stack, front to back: an inner node
/// tests both children's boxes and pushes the farther first, each with its entry distance, and
/// a popped node whose entry lies beyond the nearest hit so far is skipped (the same boxes as
/// testing each node when popped, in an order that finds near hits first). Equal entries visit
/// the left child first. Mirrored in `kernels/geometry.h`.
pub fn trace(nodes: &[BvhNode], tris: &[Triangle], ray: &Ray, t_min: f32) -> Option<Hit> {
    if nodes.is_empty() {
        return None;
    }
    let frame = RayFrame::new(ray);
    let inv_dir = Vec3::ONE / ray.dir;
    let mut best: Option<Hit> = None;
    let mut t_max = f32::INFINITY;
    let t_root = intersect_box(&nodes[0], ray.origin, inv_dir, t_max)?;
    let mut stack = [(0u32, 0.0f32); BVH_STACK];
    stack[0] = (0, t_root);
    let mut sp = 1usize;
    while sp > 0 {
        sp -= 1;
        let (index, t_enter) = stack[sp];
        if t_enter > t_max {
            continue;
        }
        let node = &nodes[index as usize];
        if node.count > 0 {
            for i in node.left_first..node.left_first + node.count {
                if let Some(t) = intersect_frame(&frame, &tris[i as usize], t_min, t_max) {
                    t_max = t;
                    best = Some(Hit { t, triangle: i });
                }
            }
            continue;
        }
        let (l, r) = (node.left_first, node.left_first + 1);
        let tl = intersect_box(&nodes[l as usize], ray.origin, inv_dir, t_max);
        let tr = intersect_box(&nodes[r as usize], ray.origin, inv_dir, t_max);
        match (tl, tr) {
            (Some(a), Some(b)) if sp + 2 <= BVH_STACK => {
                let (near, far) = if b < a {
                    ((r, b), (l, a))
                } else {
                    ((l, a), (r, b))
                };
                stack[sp] = far;
                stack[sp + 1] = near;
                sp += 2;
            }
            (Some(a), None) if sp < BVH_STACK => {
                stack[sp] = (l, a);
                sp += 1;
            }
            (None, Some(b)) if sp < BVH_STACK => {
                stack[sp] = (r, b);
                sp += 1;
            }
            _ => {}
        }
    }
    best
}

/// True when some triangle crosses `ray` at 0 < t < t_max (any hit, for shadow rays).
pub fn occluded(nodes: &[BvhNode], tris: &[Triangle], ray: &Ray, t_max: f32) -> bool {
    if nodes.is_empty() {
        return false;
    }
    let frame = RayFrame::new(ray);
    let inv_dir = Vec3::ONE / ray.dir;
    let mut stack = [0u32; BVH_STACK];
    let mut sp = 1usize;
    while sp > 0 {
        sp -= 1;
        let node = &nodes[stack[sp] as usize];
        if intersect_box(node, ray.origin, inv_dir, t_max).is_none() {
            continue;
        }
        if node.count > 0 {
            let leaf = node.left_first..node.left_first + node.count;
            if leaf
                .into_iter()
                .any(|i| intersect_frame(&frame, &tris[i as usize], 0.0, t_max).is_some())
            {
                return true;
            }
        } else if sp + 2 <= BVH_STACK {
            stack[sp] = node.left_first;
            stack[sp + 1] = node.left_first + 1;
            sp += 2;
        }
    }
    false
}

/// True when nothing blocks the segment from `from` to `to`: points given by [`spawn_origin`]
/// (on the side of their surfaces that faces the other end) or a point light.
pub fn unoccluded(nodes: &[BvhNode], tris: &[Triangle], from: Vec3, to: Vec3) -> bool {
    let d = to - from;
    let dist = d.length();
    !occluded(
        nodes,
        tris,
        &Ray {
            origin: from,
            dir: d / dist,
        },
        dist,
    )
}

/// The origin of a ray that leaves triangle `tri` at (or near) `p` on the side of `n`, the
/// triangle's unit geometric normal or its opposite.
///
/// With e1 = v1 − v0, e2 = v2 − v0, m the largest coordinate of |v0| + |e1| + |e2| and
/// δ = 64·u·m ([`SPAWN_ULPS`]), the point of the triangle nearest p is moved inside it until it
/// lies 4δ from every edge that is not flat (see [`mark_flat_edges`]; to the centroid if the
/// triangle is narrower), then off the plane along n by δ. Rounding moves a point of the
/// triangle by a few u·m, so the origin is strictly on n's side of the plane (a ray leaving
/// from δ off it hit its own quad 1 time in 3 million at 4·u·m, never at 8·u·m, directions down
/// to 10⁻⁴ from grazing), and strictly inside a closed surface at a concave crease where another
/// face meets `tri` (at any angle above 14°, where 4δ·sin α > δ·cos α). Across a flat edge (a
/// quad's diagonal) it is not moved, so it does not cross another object standing there.
pub fn spawn_origin(tri: &Triangle, p: Vec3, n: Vec3) -> Vec3 {
    let v0 = v3(tri.v0);
    let e1 = v3(tri.v1) - v0;
    let e2 = v3(tri.v2) - v0;
    let ng = v3(tri.normal);
    let two_area = 2.0 * tri.normal[3];
    // Barycentric coordinates of p's projection on the plane.
    let w = p - v0;
    let b1 = w.cross(e2).dot(ng) / two_area;
    let b2 = e1.cross(w).dot(ng) / two_area;
    let b0 = 1.0 - b1 - b2;
    let delta = SPAWN_ULPS * UNIT_ROUNDOFF * (v0.abs() + e1.abs() + e2.abs()).max_element();
    // Coordinate i at least beta_i puts the point 4δ from the edge opposite vertex i (whose
    // height is 2A / |edge|); 0 across a flat edge.
    let s = 4.0 * delta / two_area;
    let beta0 = s * (e2 - e1).length() * (1.0 - tri.v0[3]);
    let beta1 = s * e2.length() * (1.0 - tri.v1[3]);
    let beta2 = s * e1.length() * (1.0 - tri.v2[3]);
    let room = 1.0 - (beta0 + beta1 + beta2);
    let (c0, c1, c2) = (
        (b0 - beta0).max(0.0),
        (b1 - beta1).max(0.0),
        (b2 - beta2).max(0.0),
    );
    let sum = c0 + c1 + c2;
    let (b1, b2) = if room > 0.0 && sum > 0.0 {
        let k = room / sum;
        (beta1 + c1 * k, beta2 + c2 * k)
    } else {
        (1.0 / 3.0, 1.0 / 3.0)
    };
    let q = v0 + e1 * b1 + e2 * b2;
    q + n * delta
}

/// Cosine above which two triangles sharing an edge count as coplanar and facing the same way.
const FLAT_COS: f32 = 1.0 - 1e-6;

/// Marks each triangle's flat edges in the w of the opposite vertex (1.0; else 0.0): an edge is
/// flat when exactly one other triangle has both its endpoints (bit-identical positions) and the
/// two unit normals agree within [`FLAT_COS`]. [`spawn_origin`] moves origins away from every
/// other edge (creases, boundaries, non-manifold edges) only.
pub fn mark_flat_edges(tris: &mut [Triangle]) {
    use std::collections::HashMap;
    let key = |a: [f32; 4], b: [f32; 4]| {
        let (a, b) = (
            [a[0], a[1], a[2]].map(f32::to_bits),
            [b[0], b[1], b[2]].map(f32::to_bits),
        );
        if a <= b {
            (a, b)
        } else {
            (b, a)
        }
    };
    // Edge opposite vertex k of triangle i.
    let edge = |t: &Triangle, k: usize| match k {
        0 => key(t.v1, t.v2),
        1 => key(t.v0, t.v2),
        _ => key(t.v0, t.v1),
    };
    let mut edges: HashMap<_, Vec<(usize, usize)>> = HashMap::new();
    for (i, t) in tris.iter().enumerate() {
        for k in 0..3 {
            edges.entry(edge(t, k)).or_default().push((i, k));
        }
    }
    let mut flat = vec![[0.0f32; 3]; tris.len()];
    for sides in edges.values() {
        if let [(i, k), (j, l)] = sides[..] {
            if v3(tris[i].normal).dot(v3(tris[j].normal)) >= FLAT_COS {
                flat[i][k] = 1.0;
                flat[j][l] = 1.0;
            }
        }
    }
    for (t, f) in tris.iter_mut().zip(flat) {
        t.v0[3] = f[0];
        t.v1[3] = f[1];
        t.v2[3] = f[2];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A ray in the box's max-x plane, parallel to it: (max_x − o_x) × ∞ is NaN. The kernel's
    /// fmin/fmax drop it and miss the box; glam's comparing Vec3 min/max would keep the NaN
    /// and hit, so the CPU slab test must not use them.
    #[test]
    fn slab_test_drops_nan_as_opencl_fmin_fmax() {
        let node = BvhNode {
            max_x: 1.0,
            max_y: 1.0,
            max_z: 1.0,
            ..Default::default()
        };
        let (origin, dir) = (Vec3::new(1.0, 0.5, 2.0), Vec3::new(0.0, 0.0, -1.0));
        let inv_dir = Vec3::ONE / dir;
        assert_eq!(intersect_box(&node, origin, inv_dir, f32::INFINITY), None);
        let t0 = (Vec3::ZERO - origin) * inv_dir;
        let t1 = (Vec3::ONE - origin) * inv_dir;
        let glam_tmin = t0.min(t1).max_element().max(0.0);
        let glam_tmax = (t0.max(t1).min_element() * BOX_SLACK).min(f32::INFINITY);
        assert!(
            glam_tmin <= glam_tmax,
            "glam's min/max no longer keep the NaN"
        );
    }
}
