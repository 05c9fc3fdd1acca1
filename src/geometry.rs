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

use crate::types::{bvh4_ref, Bvh4Node, Triangle};
use glam::{Vec3, Vec4};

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

/// Slab test of a ray against a node's four boxes, each exit distance widened by 1 + 2γ₃: the
/// entry distance of each lane hit within t_max (an unused lane never is). Each axis's near
/// plane is chosen by the sign of 1/d (Williams et al. 2005), so no min or max of the two planes
/// is taken: for every ray whose distances are numbers the entry and exit are those of the
/// two-plane form (`two_plane_slab_test` in the tests). A NaN distance (0 × ∞: the origin in a
/// face plane, the direction parallel to it) fails its comparison and leaves that axis
/// unbounded, so a ray that touches the box in a face plane visits it. Mirrored in
/// `kernels/geometry.h` (lanes_entry).
#[inline(always)]
fn intersect_lanes(node: &Bvh4Node, origin: Vec3, inv_dir: Vec3, t_max: f32) -> [Option<f32>; 4] {
    // The four lanes in one SSE vector per row, as the kernel does (each lane's operations and
    // their order are the scalar test's, so its bits are too); the near and far planes of each
    // axis are chosen once per node.
    let axis = |lo: &[f32; 4], hi: &[f32; 4], o: f32, inv: f32| {
        let (near, far) = if inv < 0.0 { (hi, lo) } else { (lo, hi) };
        let (o, inv) = (Vec4::splat(o), Vec4::splat(inv));
        (
            (Vec4::from_array(*near) - o) * inv,
            (Vec4::from_array(*far) - o) * inv,
        )
    };
    let mut enter = Vec4::ZERO;
    let mut exit = Vec4::INFINITY;
    for (tn, tf) in [
        axis(&node.min_x, &node.max_x, origin.x, inv_dir.x),
        axis(&node.min_y, &node.max_y, origin.y, inv_dir.y),
        axis(&node.min_z, &node.max_z, origin.z, inv_dir.z),
    ] {
        enter = Vec4::select(tn.cmpgt(enter), tn, enter);
        exit = Vec4::select(tf.cmplt(exit), tf, exit);
    }
    let exit = exit * BOX_SLACK;
    let t_max = Vec4::splat(t_max);
    let exit = Vec4::select(exit.cmplt(t_max), exit, t_max);
    let hit = enter.cmple(exit).bitmask();
    let enter = enter.to_array();
    std::array::from_fn(|k| {
        (hit & (1 << k) != 0 && node.child[k] != bvh4_ref::EMPTY).then_some(enter[k])
    })
}

/// The triangles of a leaf reference (`types::bvh4_ref`).
pub(crate) fn leaf_range(r: u32) -> std::ops::Range<u32> {
    let first = r & (bvh4_ref::MAX_FIRST - 1);
    first..first + ((r & !bvh4_ref::LEAF) >> bvh4_ref::LEAF_COUNT_SHIFT)
}

/// Triangles of a leaf the kernels test at once (`kernels/geometry.h` `intersect_leaf4`): every
/// leaf's, as the BVH caps its leaves there; [`trace`] decides among them as the kernels do.
pub const LEAF_LANES: usize = 4;
const _: () = assert!(LEAF_LANES as u32 == bvh4_ref::MAX_LEAF_COUNT);

/// Maximum traversal stack (also in `kernels/geometry.h`); `scene::bvh4::stack_bound` of every
/// assembled scene is checked against it.
pub const BVH_STACK: usize = 64;

/// Nearest hit of `ray` in the 4-wide BVH with t > t_min (0 for a ray from [`spawn_origin`] or a
/// camera), iterative with a small stack, front to back: a popped inner node tests its four boxes
/// and pushes the lanes hit, farthest first, each with its entry distance (equal entries: the lower
/// lane is nearer); a popped leaf (at most [`LEAF_LANES`] triangles) tests them all against the
/// nearest hit before it (the kernels' one vector test), its nearest winning, equal t the lower
/// triangle; a popped entry whose entry lies beyond the nearest hit so far is skipped. Mirrored in
/// `kernels/geometry.h`, which goes on with the nearest lane at once instead of pushing and popping
/// it (the same sequence) and writes the missed lanes above the new top (unread), hence its guard
/// of four free entries.
pub fn trace(nodes: &[Bvh4Node], tris: &[Triangle], ray: &Ray, t_min: f32) -> Option<Hit> {
    if nodes.is_empty() {
        return None;
    }
    let frame = RayFrame::new(ray);
    let inv_dir = Vec3::ONE / ray.dir;
    let mut best: Option<Hit> = None;
    let mut t_max = f32::INFINITY;
    let mut stack = [(0u32, 0.0f32); BVH_STACK];
    let mut sp = 1usize;
    while sp > 0 {
        sp -= 1;
        let (r, t_enter) = stack[sp];
        if t_enter > t_max {
            continue;
        }
        if r & bvh4_ref::LEAF != 0 {
            // The kernel's one vector test of the leaf (at most LEAF_LANES triangles), against
            // the nearest hit before it: the leaf's nearest hit wins, equal t the lower one.
            let t_leaf = t_max;
            for i in leaf_range(r) {
                match intersect_frame(&frame, &tris[i as usize], t_min, t_leaf) {
                    Some(t) if t < t_max => {
                        t_max = t;
                        best = Some(Hit { t, triangle: i });
                    }
                    _ => {}
                }
            }
            continue;
        }
        let node = &nodes[r as usize];
        let enter = intersect_lanes(node, ray.origin, inv_dir, t_max);
        if sp + 4 > BVH_STACK {
            continue;
        }
        let n_hit = enter.iter().flatten().count();
        for (k, e) in enter.iter().enumerate() {
            let Some(e) = *e else { continue };
            let nearer = (0..4)
                .filter(|&j| enter[j].is_some_and(|f| f < e || (f == e && j < k)))
                .count();
            stack[sp + n_hit - 1 - nearer] = (node.child[k], e);
        }
        sp += n_hit;
    }
    best
}

/// True when some triangle crosses `ray` at 0 < t < t_max (any hit, for shadow rays).
pub fn occluded(nodes: &[Bvh4Node], tris: &[Triangle], ray: &Ray, t_max: f32) -> bool {
    if nodes.is_empty() {
        return false;
    }
    let frame = RayFrame::new(ray);
    let inv_dir = Vec3::ONE / ray.dir;
    let mut stack = [0u32; BVH_STACK];
    let mut sp = 1usize;
    while sp > 0 {
        sp -= 1;
        let r = stack[sp];
        if r & bvh4_ref::LEAF != 0 {
            if leaf_range(r)
                .any(|i| intersect_frame(&frame, &tris[i as usize], 0.0, t_max).is_some())
            {
                return true;
            }
            continue;
        }
        let node = &nodes[r as usize];
        let enter = intersect_lanes(node, ray.origin, inv_dir, t_max);
        for (k, e) in enter.iter().enumerate() {
            if e.is_some() && sp < BVH_STACK {
                stack[sp] = node.child[k];
                sp += 1;
            }
        }
    }
    false
}

/// True when nothing blocks the segment from `from` to `to`: points given by [`spawn_origin`]
/// (on the side of their surfaces that faces the other end) or a point light.
pub fn unoccluded(nodes: &[Bvh4Node], tris: &[Triangle], from: Vec3, to: Vec3) -> bool {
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
/// lies 4δ from every edge that is not flat (see [`spawn_constants`], which stores δ and the
/// insets; to the centroid if the triangle is narrower), then off the plane along n by δ.
/// Rounding moves a point of the triangle by a few u·m, so the origin is strictly on n's side
/// of the plane (a ray leaving from δ off it hit its own quad 1 time in 3 million at 4·u·m,
/// never at 8·u·m, directions down to 10⁻⁴ from grazing), and strictly inside a closed surface
/// at a concave crease where another face meets `tri` (at any angle above 14°, where
/// 4δ·sin α > δ·cos α). Across a flat edge (a quad's diagonal) it is not moved, so it does not
/// cross another object standing there.
pub fn spawn_origin(tri: &Triangle, p: Vec3, n: Vec3) -> Vec3 {
    let v0 = v3(tri.v0);
    let e1 = v3(tri.v1) - v0;
    let e2 = v3(tri.v2) - v0;
    let ng = v3(tri.normal);
    let two_area = 2.0 * tri.normal[3];
    // Barycentric coordinates of p's projection on the plane.
    let w = p - v0;
    let ia = 1.0 / two_area;
    let b1 = w.cross(e2).dot(ng) * ia;
    let b2 = e1.cross(w).dot(ng) * ia;
    let b0 = 1.0 - b1 - b2;
    let (beta0, beta1, beta2) = (tri.v0[3], tri.v1[3], tri.v2[3]);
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
    q + n * tri.spawn_delta
}

/// Stores [`spawn_origin`]'s constants in each triangle: δ = 64·u·m (`spawn_delta`) and, in the
/// w of each vertex, the inset β_i = 4δ·|edge opposite i| / 2A, the barycentric coordinate at
/// which a point lies 4δ from that edge (whose height is 2A / |edge|), or 0 when the edge is
/// flat ([`flat_edges`]).
pub fn spawn_constants(tris: &mut [Triangle]) {
    let flat = flat_edges(tris);
    for (tri, f) in tris.iter_mut().zip(flat) {
        let v0 = v3(tri.v0);
        let e1 = v3(tri.v1) - v0;
        let e2 = v3(tri.v2) - v0;
        let two_area = 2.0 * tri.normal[3];
        let delta = SPAWN_ULPS * UNIT_ROUNDOFF * (v0.abs() + e1.abs() + e2.abs()).max_element();
        let s = 4.0 * delta / two_area;
        let inset = |flat: bool, edge: Vec3| if flat { 0.0 } else { s * edge.length() };
        tri.v0[3] = inset(f[0], e2 - e1);
        tri.v1[3] = inset(f[1], e2);
        tri.v2[3] = inset(f[2], e1);
        tri.spawn_delta = delta;
    }
}

/// Cosine above which two triangles sharing an edge count as coplanar and facing the same way.
const FLAT_COS: f32 = 1.0 - 1e-6;

/// Each triangle's flat edges, by the opposite vertex: an edge is flat when exactly one other
/// triangle has both its endpoints (bit-identical positions) and the two unit normals agree
/// within [`FLAT_COS`]. [`spawn_origin`] moves origins away from every other edge (creases,
/// boundaries, non-manifold edges) only.
pub fn flat_edges(tris: &[Triangle]) -> Vec<[bool; 3]> {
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
    let mut flat = vec![[false; 3]; tris.len()];
    for sides in edges.values() {
        if let [(i, k), (j, l)] = sides[..] {
            if v3(tris[i].normal).dot(v3(tris[j].normal)) >= FLAT_COS {
                flat[i][k] = true;
                flat[j][l] = true;
            }
        }
    }
    flat
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A node with box lo..hi in lane 0, its other lanes unused.
    fn node_of(lo: Vec3, hi: Vec3) -> Bvh4Node {
        let lane = |v: f32, unused: f32| [v, unused, unused, unused];
        let (inf, ninf) = (f32::INFINITY, f32::NEG_INFINITY);
        Bvh4Node {
            min_x: lane(lo.x, inf),
            min_y: lane(lo.y, inf),
            min_z: lane(lo.z, inf),
            max_x: lane(hi.x, ninf),
            max_y: lane(hi.y, ninf),
            max_z: lane(hi.z, ninf),
            child: [0, bvh4_ref::EMPTY, bvh4_ref::EMPTY, bvh4_ref::EMPTY],
        }
    }

    /// Lane 0's slab test; the unused lanes must miss.
    fn intersect_box(node: &Bvh4Node, o: Vec3, inv: Vec3, t_max: f32) -> Option<f32> {
        let [hit, rest @ ..] = intersect_lanes(node, o, inv, t_max);
        assert!(rest.iter().all(Option::is_none), "an unused lane was hit");
        hit
    }

    /// The slab test before the sign-selected planes: fmin/fmax of both planes per axis.
    fn two_plane_slab_test(lo: Vec3, hi: Vec3, o: Vec3, inv: Vec3, t_max: f32) -> Option<f32> {
        let t0 = (lo - o) * inv;
        let t1 = (hi - o) * inv;
        let lo = [0, 1, 2].map(|a| t0[a].min(t1[a]));
        let hi = [0, 1, 2].map(|a| t0[a].max(t1[a]));
        let tmin = lo[0].max(lo[1].max(lo[2])).max(0.0);
        let tmax = (hi[0].min(hi[1].min(hi[2])) * BOX_SLACK).min(t_max);
        (tmin <= tmax).then_some(tmin)
    }

    /// A ray in the box's max-x plane, parallel to it: (max_x − o_x) × ∞ is NaN. The slab test
    /// leaves that axis unbounded and visits the box the ray touches (the two-plane form with
    /// fmin/fmax missed it).
    #[test]
    fn a_ray_in_a_face_plane_visits_the_box() {
        let node = node_of(Vec3::ZERO, Vec3::ONE);
        let (origin, dir) = (Vec3::new(1.0, 0.5, 2.0), Vec3::new(0.0, 0.0, -1.0));
        let inv_dir = Vec3::ONE / dir;
        assert_eq!(
            intersect_box(&node, origin, inv_dir, f32::INFINITY),
            Some(1.0)
        );
        assert_eq!(
            two_plane_slab_test(Vec3::ZERO, Vec3::ONE, origin, inv_dir, f32::INFINITY),
            None
        );
        // Outside the slab, parallel to it: missed either way.
        let outside = Vec3::new(1.5, 0.5, 2.0);
        assert_eq!(intersect_box(&node, outside, inv_dir, f32::INFINITY), None);
    }

    /// Wherever no distance is NaN the sign-selected slab test gives the two-plane form's hit
    /// and entry, bit for bit: random boxes and rays, a quarter of the direction components
    /// ±0 (inverse ±∞, origin inside or outside the slab), some t_max finite.
    #[test]
    fn the_slab_test_equals_the_two_plane_form_without_nan() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand::rngs::StdRng::seed_from_u64(7);
        let (mut hits, mut checked) = (0, 0);
        for _ in 0..200_000 {
            let mut c = || rng.gen_range(-4.0f32..4.0);
            let (a, b) = (Vec3::new(c(), c(), c()), Vec3::new(c(), c(), c()));
            let (lo, hi) = (a.min(b), a.max(b));
            let node = node_of(lo, hi);
            let o = Vec3::new(c(), c(), c());
            let mut d = Vec3::new(c(), c(), c());
            for k in 0..3 {
                match rng.gen_range(0..8) {
                    0 => d[k] = 0.0,
                    1 => d[k] = -0.0,
                    _ => {}
                }
            }
            let inv = Vec3::ONE / d;
            let t_max = if rng.gen_bool(0.5) {
                f32::INFINITY
            } else {
                rng.gen_range(0.0..8.0)
            };
            let nan = (0..3)
                .any(|k| ((lo[k] - o[k]) * inv[k]).is_nan() || ((hi[k] - o[k]) * inv[k]).is_nan());
            if nan {
                continue;
            }
            checked += 1;
            let (new, old) = (
                intersect_box(&node, o, inv, t_max),
                two_plane_slab_test(lo, hi, o, inv, t_max),
            );
            hits += new.is_some() as u32;
            // Bit for bit up to the sign of a zero entry, which every comparison treats alike.
            assert_eq!(
                new.map(f32::to_bits).map(|b| b & 0x7FFF_FFFF),
                old.map(|t| t.to_bits() & 0x7FFF_FFFF),
                "box {lo}..{hi}, o {o}, d {d}, t_max {t_max}"
            );
        }
        assert!(
            checked > 150_000 && hits > 10_000,
            "{checked} checked, {hits} hits"
        );
    }
}
