//! Triangulation of an OBJ face with more than three vertices.
//!
//! A fan from the first vertex is right only for convex polygons; a concave one (an L, a U, a
//! star outline) comes out with triangles outside its outline. So: the polygon is projected onto
//! the plane of its Newell normal (in f64, along the normal's largest axis, oriented
//! counter-clockwise), a convex polygon is fanned (as every OBJ reader does, so the triangles of
//! convex faces are the usual ones), and any other one is cut by ear clipping (Eberly,
//! "Triangulation by Ear Clipping", 2002): repeatedly cut off a convex corner whose triangle
//! holds no other vertex. Corners on a straight line are dropped without a triangle. What
//! cannot be cut cleanly — a self-intersecting outline, or an outline too long for the O(n²)
//! search — is fanned and flagged, so the loader can warn, naming the line.

use glam::{DVec2, DVec3, Vec3};

/// Polygons longer than this are fanned without an ear search (and flagged).
pub const MAX_EAR_CLIPPED: usize = 4096;

/// Relative distance off the best-fit plane above which a polygon is flagged non-planar.
pub const NON_PLANAR: f64 = 1e-3;

/// A triangulated polygon: triangles as indices into its vertices, and what went wrong.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Triangulated {
    /// Triangles (indices into the polygon's vertex list), wound like the polygon.
    pub triangles: Vec<[usize; 3]>,
    /// The outline crosses itself (fanned; the triangles overlap or leave holes).
    pub self_intersecting: bool,
    /// Longer than [`MAX_EAR_CLIPPED`], fanned without checking.
    pub too_long: bool,
    /// Off its best-fit plane by more than [`NON_PLANAR`] of its size.
    pub non_planar: bool,
}

fn cross2(a: DVec2, b: DVec2) -> f64 {
    a.x * b.y - a.y * b.x
}

fn fan(n: usize) -> Vec<[usize; 3]> {
    (1..n - 1).map(|i| [0, i, i + 1]).collect()
}

/// True when segments p0–p1 and q0–q1 cross at a point inside both (not at an end point).
fn proper_crossing(p0: DVec2, p1: DVec2, q0: DVec2, q1: DVec2) -> bool {
    let d1 = cross2(p1 - p0, q0 - p0);
    let d2 = cross2(p1 - p0, q1 - p0);
    let d3 = cross2(q1 - q0, p0 - q0);
    let d4 = cross2(q1 - q0, p1 - q0);
    d1 * d2 < 0.0 && d3 * d4 < 0.0
}

fn self_intersects(p: &[DVec2]) -> bool {
    let n = p.len();
    (0..n).any(|i| {
        (i + 2..n).any(|j| {
            (j + 1) % n != i && proper_crossing(p[i], p[(i + 1) % n], p[j], p[(j + 1) % n])
        })
    })
}

/// Projects onto the plane of the Newell normal, counter-clockwise; None when the polygon has
/// no area (all vertices on a line or a point).
// `!(x > y)` is deliberate: it also rejects NaN.
#[allow(clippy::neg_cmp_op_on_partial_ord)]
fn project(p: &[Vec3]) -> Option<(Vec<DVec2>, bool)> {
    let q: Vec<DVec3> = p.iter().map(|v| v.as_dvec3()).collect();
    let c = q.iter().sum::<DVec3>() / q.len() as f64;
    let corner = |i: usize| (q[i] - c).cross(q[(i + 1) % q.len()] - c);
    let size = q.iter().map(|v| (*v - c).length()).fold(0.0, f64::max);
    let mut n = (0..q.len()).fold(DVec3::ZERO, |acc, i| acc + corner(i));
    // A figure eight's halves cancel in the Newell sum: take the plane of its largest corner.
    if !(n.length() > 1e-9 * size * size) {
        n = (0..q.len())
            .map(corner)
            .max_by(|a, b| a.length_squared().total_cmp(&b.length_squared()))
            .unwrap_or(DVec3::ZERO);
    }
    let len = n.length();
    if !(len > 1e-12 * size * size && len.is_finite()) {
        return None;
    }
    let unit = n / len;
    let off = q
        .iter()
        .map(|v| (*v - c).dot(unit).abs())
        .fold(0.0, f64::max);
    let a = n.abs();
    let axis = if a.x >= a.y && a.x >= a.z {
        0
    } else if a.y >= a.z {
        1
    } else {
        2
    };
    // (u, v, axis) right-handed, so the projected area has the sign of n[axis].
    let (u, v) = [(1, 2), (2, 0), (0, 1)][axis];
    let s = n[axis].signum();
    let flat = q.iter().map(|w| DVec2::new(w[u], w[v] * s)).collect();
    Some((flat, off > NON_PLANAR * size))
}

/// Triangulates polygon `p` (3 or more vertices).
pub fn triangulate(p: &[Vec3]) -> Triangulated {
    let n = p.len();
    if n <= 3 {
        return Triangulated {
            triangles: if n == 3 { vec![[0, 1, 2]] } else { Vec::new() },
            ..Default::default()
        };
    }
    let Some((q, non_planar)) = project(p) else {
        // No area at all: the fan's triangles are zero-area, and the scene builder counts them.
        return Triangulated {
            triangles: fan(n),
            ..Default::default()
        };
    };
    let mut out = Triangulated {
        non_planar,
        ..Default::default()
    };
    let turn = |i: usize| {
        let (a, b, c) = (q[(i + n - 1) % n], q[i], q[(i + 1) % n]);
        cross2(b - a, c - b)
    };
    // Convex: no right turn, and the turns add up to one revolution (a star has two).
    let convex = (0..n).all(|i| turn(i) >= 0.0) && {
        let total: f64 = (0..n)
            .map(|i| {
                let (a, b, c) = (q[(i + n - 1) % n], q[i], q[(i + 1) % n]);
                let (d0, d1) = (b - a, c - b);
                cross2(d0, d1).atan2(d0.dot(d1))
            })
            .sum();
        (total - std::f64::consts::TAU).abs() < 1e-6
    };
    if convex {
        out.triangles = fan(n)
            .into_iter()
            .filter(|t| cross2(q[t[1]] - q[t[0]], q[t[2]] - q[t[0]]) != 0.0)
            .collect();
        return out;
    }
    if n > MAX_EAR_CLIPPED {
        out.too_long = true;
        out.triangles = fan(n);
        return out;
    }
    if self_intersects(&q) {
        out.self_intersecting = true;
        out.triangles = fan(n);
        return out;
    }
    out.triangles = ear_clip(&q);
    out
}

/// Ear clipping of a simple counter-clockwise polygon.
fn ear_clip(q: &[DVec2]) -> Vec<[usize; 3]> {
    let mut v: Vec<usize> = (0..q.len()).collect();
    let mut tris = Vec::with_capacity(q.len() - 2);
    let (mut i, mut misses) = (0usize, 0usize);
    while v.len() > 3 {
        let m = v.len();
        if misses > m {
            // Only rounding can leave a simple polygon without an ear: fan what is left.
            tris.extend((1..m - 1).map(|k| [v[0], v[k], v[k + 1]]));
            return tris;
        }
        let k = i % m;
        let (a, b, c) = (v[(k + m - 1) % m], v[k], v[(k + 1) % m]);
        let t = cross2(q[b] - q[a], q[c] - q[b]);
        let is_ear = t == 0.0
            || (t > 0.0
                && !v.iter().any(|&w| {
                    let x = q[w];
                    w != a
                        && w != b
                        && w != c
                        && x != q[a]
                        && x != q[b]
                        && x != q[c]
                        && cross2(q[b] - q[a], x - q[a]) >= 0.0
                        && cross2(q[c] - q[b], x - q[b]) >= 0.0
                        && cross2(q[a] - q[c], x - q[c]) >= 0.0
                }));
        if is_ear {
            if t != 0.0 {
                tris.push([a, b, c]);
            }
            v.remove(k);
            misses = 0;
            i = k.saturating_sub(1);
        } else {
            i = k + 1;
            misses += 1;
        }
    }
    if cross2(q[v[1]] - q[v[0]], q[v[2]] - q[v[0]]) != 0.0 {
        tris.push([v[0], v[1], v[2]]);
    }
    tris
}

#[cfg(test)]
mod tests {
    use super::*;

    fn area(p: &[Vec3], t: &[[usize; 3]]) -> f64 {
        t.iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| p[i].as_dvec3());
                0.5 * (b - a).cross(c - a).length()
            })
            .sum()
    }

    fn xy(pts: &[(f32, f32)]) -> Vec<Vec3> {
        pts.iter().map(|&(x, y)| Vec3::new(x, y, 0.0)).collect()
    }

    #[test]
    fn convex_polygons_are_fanned() {
        let sq = xy(&[(0., 0.), (1., 0.), (1., 1.), (0., 1.)]);
        assert_eq!(triangulate(&sq).triangles, [[0, 1, 2], [0, 2, 3]]);
    }

    #[test]
    fn an_l_is_cut_inside_its_outline() {
        // L of area 3; a fan from vertex 0 would cover the notch and have area 3 + overlap.
        let l = xy(&[(0., 0.), (2., 0.), (2., 1.), (1., 1.), (1., 2.), (0., 2.)]);
        let t = triangulate(&l);
        assert_eq!(t.triangles.len(), 4);
        assert!((area(&l, &t.triangles) - 3.0).abs() < 1e-9);
        // Seen from −z (clockwise input) it is the same.
        let mut r = l.clone();
        r.reverse();
        assert!((area(&r, &triangulate(&r).triangles) - 3.0).abs() < 1e-9);
    }

    #[test]
    fn a_bowtie_is_flagged() {
        let b = xy(&[(0., 0.), (1., 1.), (1., 0.), (0., 1.)]);
        assert!(triangulate(&b).self_intersecting);
    }

    #[test]
    fn a_star_is_not_taken_for_convex() {
        // A pentagram drawn as five points (every turn to the left, two revolutions).
        let pts: Vec<(f32, f32)> = (0..5)
            .map(|k| {
                let a = std::f32::consts::TAU * (2 * k) as f32 / 5.0;
                (a.cos(), a.sin())
            })
            .collect();
        assert!(triangulate(&xy(&pts)).self_intersecting);
    }

    #[test]
    fn random_star_shaped_polygons_keep_their_area() {
        // Star-shaped outlines (angles increasing, radii random) are simple: ear clipping must
        // cover exactly their shoelace area with n − 2 triangles. A fixed LCG keeps it
        // reproducible.
        let mut x = 12345u64;
        let mut next = || {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (x >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut worst = 0.0f64;
        for case in 0..200 {
            let n = 4 + case % 40;
            let pts: Vec<(f32, f32)> = (0..n)
                .map(|k| {
                    let a = std::f64::consts::TAU * (k as f64 + 0.8 * next()) / n as f64;
                    let r = 0.2 + next();
                    ((r * a.cos()) as f32, (r * a.sin()) as f32)
                })
                .collect();
            let p = xy(&pts);
            let shoelace = 0.5
                * (0..n)
                    .map(|i| {
                        let (a, b) = (p[i].as_dvec3(), p[(i + 1) % n].as_dvec3());
                        a.x * b.y - a.y * b.x
                    })
                    .sum::<f64>()
                    .abs();
            let t = triangulate(&p);
            assert!(!t.self_intersecting && !t.non_planar, "case {case}");
            assert!(t.triangles.len() <= n - 2, "case {case}");
            let got = area(&p, &t.triangles);
            worst = worst.max((got - shoelace).abs() / shoelace);
        }
        println!("worst relative area difference {worst:.2e}");
        // Measured 3.7e-16 (f64 rounding): a triangle outside or a gap would be ≫ 1e-6.
        assert!(worst < 1e-14, "{worst:e}");
    }
}
