//! Synthetic Cornell-box-like hitpoint clouds for tests, benches and examples: a unit room
//! (floor, ceiling, back, left and right walls) with two axis-aligned boxes, seen by a
//! pinhole camera through the open front; one hitpoint per pixel, in pixel order.

use crate::layout::HitpointSite;
use crate::stats::PhotonSite;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A planar rectangle `origin + s·u + t·v`, `s, t ∈ [0, 1]`, on one object.
#[derive(Clone, Copy, Debug)]
pub struct Rect {
    /// Object id.
    pub object: u32,
    /// Corner.
    pub origin: [f32; 3],
    /// First edge.
    pub u: [f32; 3],
    /// Second edge.
    pub v: [f32; 3],
}

fn sub(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn dot(a: [f32; 3], b: [f32; 3]) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
/// `n` flipped to point to the side of `toward`.
fn facing(n: [f32; 3], toward: [f32; 3]) -> [f32; 3] {
    if dot(n, toward) >= 0.0 {
        n
    } else {
        [-n[0], -n[1], -n[2]]
    }
}
fn cross(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn aabb_faces(object: u32, lo: [f32; 3], hi: [f32; 3], out: &mut Vec<Rect>) {
    let (dx, dy, dz) = (
        [hi[0] - lo[0], 0.0, 0.0],
        [0.0, hi[1] - lo[1], 0.0],
        [0.0, 0.0, hi[2] - lo[2]],
    );
    out.push(Rect {
        object,
        origin: [lo[0], hi[1], lo[2]],
        u: dx,
        v: dz,
    }); // top
    out.push(Rect {
        object,
        origin: lo,
        u: dx,
        v: dy,
    }); // front
    out.push(Rect {
        object,
        origin: [lo[0], lo[1], hi[2]],
        u: dx,
        v: dy,
    }); // back
    out.push(Rect {
        object,
        origin: lo,
        u: dz,
        v: dy,
    }); // left
    out.push(Rect {
        object,
        origin: [hi[0], lo[1], lo[2]],
        u: dz,
        v: dy,
    }); // right
}

/// The scene's rectangles: objects 0–4 are the floor, ceiling, back, left and right walls,
/// 5 the short box, 6 the tall box.
pub fn cornell_rects() -> Vec<Rect> {
    let mut r = vec![
        Rect {
            object: 0,
            origin: [0.0, 0.0, 0.0],
            u: [1.0, 0.0, 0.0],
            v: [0.0, 0.0, 1.0],
        },
        Rect {
            object: 1,
            origin: [0.0, 1.0, 0.0],
            u: [1.0, 0.0, 0.0],
            v: [0.0, 0.0, 1.0],
        },
        Rect {
            object: 2,
            origin: [0.0, 0.0, 1.0],
            u: [1.0, 0.0, 0.0],
            v: [0.0, 1.0, 0.0],
        },
        Rect {
            object: 3,
            origin: [0.0, 0.0, 0.0],
            u: [0.0, 0.0, 1.0],
            v: [0.0, 1.0, 0.0],
        },
        Rect {
            object: 4,
            origin: [1.0, 0.0, 0.0],
            u: [0.0, 0.0, 1.0],
            v: [0.0, 1.0, 0.0],
        },
    ];
    aabb_faces(5, [0.55, 0.0, 0.15], [0.85, 0.3, 0.45], &mut r);
    aabb_faces(6, [0.15, 0.0, 0.5], [0.45, 0.6, 0.8], &mut r);
    r
}

/// One hitpoint per pixel of a `width × height` image (row-major pixel order); the radius
/// is `radius_px` pixel footprints at the hit distance.
pub fn cornell_hitpoints(width: usize, height: usize, radius_px: f32) -> Vec<HitpointSite> {
    let rects = cornell_rects();
    let eye = [0.5f32, 0.5, -1.4];
    let tan_half = 0.5 / 1.4 * 0.999;
    let aspect = height as f32 / width as f32;
    let footprint = 2.0 * tan_half / width as f32;
    let mut out = Vec::with_capacity(width * height);
    for py in 0..height {
        for px in 0..width {
            let sx = ((px as f32 + 0.5) / width as f32 * 2.0 - 1.0) * tan_half;
            let sy = (1.0 - (py as f32 + 0.5) / height as f32 * 2.0) * tan_half * aspect;
            let d = [sx, sy, 1.0];
            let mut best = (f32::INFINITY, 0u32, [0.0f32; 3]);
            for r in &rects {
                let n = cross(r.u, r.v);
                let den = dot(n, d);
                if den.abs() < 1e-12 {
                    continue;
                }
                let t = dot(n, sub(r.origin, eye)) / den;
                if t <= 1e-4 || t >= best.0 {
                    continue;
                }
                let q = sub(
                    [eye[0] + t * d[0], eye[1] + t * d[1], eye[2] + t * d[2]],
                    r.origin,
                );
                let (s, w) = (dot(q, r.u) / dot(r.u, r.u), dot(q, r.v) / dot(r.v, r.v));
                if (-1e-6..=1.0 + 1e-6).contains(&s) && (-1e-6..=1.0 + 1e-6).contains(&w) {
                    // The normal oriented toward the eye (against the viewing ray).
                    let k = if den < 0.0 { 1.0 } else { -1.0 };
                    best = (t, r.object, n.map(|c| c * k));
                }
            }
            let t = if best.0.is_finite() { best.0 } else { 1.0 };
            let position = [eye[0] + t * d[0], eye[1] + t * d[1], eye[2] + t * d[2]];
            let l = dot(best.2, best.2).sqrt().max(f32::MIN_POSITIVE);
            out.push(HitpointSite {
                position,
                object: best.1,
                radius: radius_px * footprint * t,
                normal: best.2.map(|c| c / l),
            });
        }
    }
    out
}

/// Where the synthetic photons come from: each travels in a straight line from here to where
/// it lands (its direction decides the lit side, [`crate::lit_side`]).
pub const CORNELL_LIGHT: [f32; 3] = [0.5, 0.95, 0.5];

/// `n` photons spread uniformly (by area) over the scene's rectangles, each arriving from
/// [`CORNELL_LIGHT`].
pub fn cornell_photons(n: usize, seed: u64) -> Vec<PhotonSite> {
    let rects = cornell_rects();
    let areas: Vec<f32> = rects
        .iter()
        .map(|r| {
            let c = cross(r.u, r.v);
            dot(c, c).sqrt()
        })
        .collect();
    let total: f32 = areas.iter().sum();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            let mut x = rng.gen::<f32>() * total;
            let mut k = 0;
            while k + 1 < rects.len() && x > areas[k] {
                x -= areas[k];
                k += 1;
            }
            let r = &rects[k];
            let (s, t) = (rng.gen::<f32>(), rng.gen::<f32>());
            let position = [0, 1, 2].map(|a| r.origin[a] + s * r.u[a] + t * r.v[a]);
            PhotonSite {
                position,
                object: r.object,
                side: crate::lit_side::pack_side(
                    sub(position, CORNELL_LIGHT),
                    facing(cross(r.u, r.v), sub(CORNELL_LIGHT, position)),
                ),
            }
        })
        .collect()
}
