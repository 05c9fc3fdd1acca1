//! The photon rule every gather applies, in one place: a photon counts for a hitpoint when it
//! lies on the hitpoint's object, within the hitpoint's radius, and on the lit side — it arrived
//! from the side of the surface the hitpoint is seen from, on a surface that faces that side.
//! Mirrored by `photon_counts` and `lit_side` in kernels/gather_common.h and kernels/lit_side.h.
//!
//! A diffuse BRDF is zero between opposite hemispheres (pbrt's SPPM gets this from
//! `SameHemisphere` in the BSDF), so without a side test light leaks through every surface
//! thinner than R: the back of a lit wall, the outside of a closed lit box. With n_h the
//! hitpoint's normal oriented toward the eye, ω_p the photon's direction of travel and n_p the
//! normal of the surface the photon landed on, oriented toward the side it arrived from, the
//! photon counts only when
//!
//! - dot(n_h, −ω_p) > 0: it arrived from the hitpoint's hemisphere (the BRDF's condition), and
//! - dot(n_h, n_p) > [`SURFACE_COS_MIN`]: it lies on a surface that faces the same way.
//!
//! The direction test alone is not enough where one object's faces meet: near a convex edge of a
//! closed box lit from inside, a photon on the inside of face B travelling away from face A
//! passes dot(n_A, −ω_p) > 0 for a hitpoint on A's outside (measured: 14 088 such photons
//! counted on the outside of `tests/scenes/box_light_inside`). The surface test rejects it,
//! since the inside of B faces away from A's outside. At a concave corner of one object (a room
//! modelled as one mesh), photons of a perpendicular face no longer count for the other either:
//! like the same-object rule, the disc gathers only from the surface it lies on.
//!
//! Photons carry both vectors in one 32-bit word: each an octahedral map (Meyer et al. 2010;
//! Cigolle et al. 2014, "A survey of efficient representations for independent unit vectors")
//! quantised to two signed 8-bit integers, ω_p in the low 16 bits, n_p in the high 16. The
//! rule decodes them in integer units exactly (no division, no normalisation), so CPU and
//! OpenCL disagree only where a dot product rounds to the other side of its threshold. One
//! quantisation step is ≤ 0.94° (unit test), so the direction test may misjudge photons within
//! about a degree of grazing (≈ 10⁻⁴ of a cosine-distributed flux) and the surface threshold
//! sits above it.

/// Quantisation steps per unit of the octahedral coordinates (signed 8-bit integers).
pub const OCT_STEPS: i32 = 127;

/// The surface test's threshold on cos(n_h, n_p): above one quantisation step (0.94°, so faces
/// at right angles never pass), so photons on surfaces within ≈ 88.8° of the hitpoint's count.
pub const SURFACE_COS_MIN: f32 = 0.02;

#[inline]
fn sign_not_zero(x: f32) -> f32 {
    if x >= 0.0 {
        1.0
    } else {
        -1.0
    }
}

/// Encodes a direction (any length > 0) into 16 bits: the octahedral x in the low byte, y in
/// the high byte, each a signed 8-bit integer. The operation order is that of `oct_encode` in
/// kernels/lit_side.h, so both backends store the same bits.
#[inline]
pub fn oct_encode(d: [f32; 3]) -> u32 {
    let l1 = d[0].abs() + d[1].abs() + d[2].abs();
    let il = 1.0 / l1;
    let (mut u, mut v) = (d[0] * il, d[1] * il);
    if d[2] < 0.0 {
        let (au, av) = (u.abs(), v.abs());
        u = (1.0 - av) * sign_not_zero(u);
        v = (1.0 - au) * sign_not_zero(v);
    }
    let q = |x: f32| (x.clamp(-1.0, 1.0) * OCT_STEPS as f32).round() as i32 as i8 as u8 as u32;
    q(u) | (q(v) << 8)
}

/// Decodes 16 bits of [`oct_encode`] into an unnormalised vector in quantisation units: every
/// component an integer in [−127, 127], computed exactly.
#[inline]
pub fn oct_decode_units(w: u32) -> [f32; 3] {
    let (u, v) = (
        (w & 0xff) as u8 as i8 as i32,
        ((w >> 8) & 0xff) as u8 as i8 as i32,
    );
    let (au, av) = (u.abs(), v.abs());
    let z = OCT_STEPS - au - av;
    let s = |x: i32| if x >= 0 { 1 } else { -1 };
    let (u, v) = if z < 0 {
        ((OCT_STEPS - av) * s(u), (OCT_STEPS - au) * s(v))
    } else {
        (u, v)
    };
    [u as f32, v as f32, z as f32]
}

/// Decodes 16 bits of [`oct_encode`] into a unit vector.
pub fn oct_decode(w: u32) -> [f32; 3] {
    let d = oct_decode_units(w);
    let l = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    [d[0] / l, d[1] / l, d[2] / l]
}

/// A photon's side word: its direction of travel (low 16 bits) and the normal of the surface it
/// landed on, oriented toward the side it arrived from (high 16 bits).
#[inline]
pub fn pack_side(direction: [f32; 3], surface_normal: [f32; 3]) -> u32 {
    oct_encode(direction) | (oct_encode(surface_normal) << 16)
}

/// The surface halves of the side words of photons stored on a surface of unit normal `n`: the
/// code of n (low 16 bits, photons arriving on n's side) and of −n (high 16 bits), for
/// `Triangle::normal_codes`.
pub fn normal_codes(n: [f32; 3]) -> u32 {
    oct_encode(n) | (oct_encode(n.map(|c| -c)) << 16)
}

/// [`pack_side`] of a photon travelling along `direction` that landed on the side `front` (the
/// side the normal points to, else the opposite) of a surface of [`normal_codes`] `codes`.
pub fn pack_side_coded(direction: [f32; 3], codes: u32, front: bool) -> u32 {
    let surface = if front { codes & 0xFFFF } else { codes >> 16 };
    oct_encode(direction) | (surface << 16)
}

/// The direction of travel of a side word, as a unit vector.
pub fn side_direction(side: u32) -> [f32; 3] {
    oct_decode(side & 0xffff)
}

/// The oriented surface normal of a side word, as a unit vector.
pub fn side_normal(side: u32) -> [f32; 3] {
    oct_decode(side >> 16)
}

/// The lit-side test for a hitpoint with eye-facing unit normal `normal` and a photon's side
/// word: dot(n_h, −ω_p) > 0 and dot(n_h, n_p) > [`SURFACE_COS_MIN`]. The products and sums are
/// in the order of `lit_side` in kernels/lit_side.h.
#[inline]
pub fn lit_side(normal: [f32; 3], side: u32) -> bool {
    let d = oct_decode_units(side & 0xffff);
    let p = oct_decode_units(side >> 16);
    let towards = normal[0] * d[0] + normal[1] * d[1] + normal[2] * d[2];
    let facing = normal[0] * p[0] + normal[1] * p[1] + normal[2] * p[2];
    let len2 = p[0] * p[0] + p[1] * p[1] + p[2] * p[2];
    let min2 = SURFACE_COS_MIN * SURFACE_COS_MIN;
    towards < 0.0 && facing > 0.0 && facing * facing > min2 * len2
}

/// Squared distance as every gather computes it (x, y, z in order, no fused multiply-add).
#[inline]
pub fn dist2(a: [f32; 3], b: [f32; 3]) -> f32 {
    let (dx, dy, dz) = (a[0] - b[0], a[1] - b[1], a[2] - b[2]);
    dx * dx + dy * dy + dz * dz
}

/// The whole photon rule: same object, |x_p − x_h|² ≤ R², and the lit side.
#[inline]
#[allow(clippy::too_many_arguments)]
pub fn photon_counts(
    h_position: [f32; 3],
    h_r2: f32,
    h_normal: [f32; 3],
    h_object: u32,
    p_position: [f32; 3],
    p_object: u32,
    p_side: u32,
) -> bool {
    p_object == h_object && dist2(h_position, p_position) <= h_r2 && lit_side(h_normal, p_side)
}

/// The angle between two unit vectors in radians, in f64 from the cross product (exact near
/// zero): how far a packed direction or normal is from the one it encodes.
pub fn angle_between(a: [f32; 3], b: [f32; 3]) -> f64 {
    let (a, b) = (a.map(|x| x as f64), b.map(|x| x as f64));
    let c = [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ];
    let dot = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt().atan2(dot)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit(d: [f32; 3]) -> [f32; 3] {
        let l = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        d.map(|x| x / l)
    }

    fn angle(a: [f32; 3], b: [f32; 3]) -> f64 {
        angle_between(a, b)
    }

    /// The stored codes give the side word of the oriented normal, front and back.
    #[test]
    fn coded_side_equals_the_side_of_the_oriented_normal() {
        for n in [
            [0.0, 0.0, 1.0],
            [0.6, -0.8, 0.0],
            [-0.48, 0.6, -0.64],
            [0.0, -1.0, 0.0],
        ] {
            let codes = normal_codes(n);
            for d in [[0.3f32, -0.5, 0.81], [-0.9, 0.1, -0.42]] {
                assert_eq!(pack_side_coded(d, codes, true), pack_side(d, n));
                assert_eq!(
                    pack_side_coded(d, codes, false),
                    pack_side(d, n.map(|c| -c))
                );
            }
        }
    }

    #[test]
    fn round_trip_error_is_below_0_95_degrees() {
        let mut worst = 0.0f64;
        for i in 0..200 {
            for j in 0..200 {
                let th = std::f32::consts::PI * i as f32 / 199.0;
                let ph = std::f32::consts::TAU * j as f32 / 200.0;
                let d = [th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos()];
                worst = worst.max(angle(d, oct_decode(oct_encode(d))));
            }
        }
        println!("worst angular error {:.3}°", worst.to_degrees());
        // Measured: 0.937° worst over the 40 000 directions.
        assert!(
            worst.to_degrees() < 0.95,
            "worst angular error {}°",
            worst.to_degrees()
        );
        // The surface threshold lies above one step, so right angles never pass.
        assert!(SURFACE_COS_MIN as f64 > worst.sin());
    }

    #[test]
    fn axes_decode_exactly() {
        for d in [
            [1.0, 0.0, 0.0],
            [0.0, -1.0, 0.0],
            [0.0, 0.0, 1.0],
            [0.0, 0.0, -1.0],
        ] {
            assert_eq!(oct_decode(oct_encode(d)), d);
        }
    }

    #[test]
    fn lit_side_is_the_hemisphere_the_normal_faces() {
        let n = [0.0, 1.0, 0.0];
        let side = |d: [f32; 3], s: [f32; 3]| pack_side(unit(d), s);
        // Travelling down onto an upward-facing surface: lit.
        assert!(lit_side(n, side([0.3, -1.0, 0.2], n)));
        // Travelling up onto the surface's underside: not lit.
        assert!(!lit_side(n, side([0.3, 1.0, 0.2], [0.0, -1.0, 0.0])));
        // Grazing exactly along the surface: not counted.
        assert!(!lit_side(n, side([1.0, 0.0, 0.0], n)));
        // On a face at right angles (a box's edge), whatever the direction: not counted.
        for d in [[0.5, -1.0, 0.0], [-0.5, -1.0, 0.3], [-1.0, -0.1, 0.0]] {
            assert!(!lit_side(n, side(d, [-1.0, 0.0, 0.0])), "{d:?}");
            assert!(!lit_side(n, side(d, [0.0, 0.0, 1.0])), "{d:?}");
        }
        // On a face tilted by 45°, arriving from the hitpoint's side: counted.
        assert!(lit_side(n, side([0.0, -1.0, 0.0], unit([1.0, 1.0, 0.0]))));
        // Every direction and surface is lit from one side at most.
        for i in 0..1000 {
            let t = i as f32 * 0.7;
            let d = unit([t.sin(), (1.3 * t).cos(), (0.7 * t).sin() - 0.2]);
            let s = pack_side(d, d.map(|x| -x));
            let m = [-n[0], -n[1], -n[2]];
            assert!(
                !(lit_side(n, s) && lit_side(m, s)),
                "both sides lit by {d:?}"
            );
        }
    }

    #[test]
    fn the_rule_needs_object_radius_and_side() {
        let (h, n) = ([0.0, 0.0, 0.0], [0.0, 1.0, 0.0]);
        let down = pack_side([0.0, -1.0, 0.0], n);
        assert!(photon_counts(h, 1.0, n, 3, [0.5, 0.0, 0.5], 3, down));
        assert!(
            !photon_counts(h, 1.0, n, 3, [0.5, 0.0, 0.5], 4, down),
            "other object"
        );
        assert!(
            !photon_counts(h, 1.0, n, 3, [1.0, 0.0, 0.5], 3, down),
            "outside R"
        );
        let up = pack_side([0.0, 1.0, 0.0], [0.0, -1.0, 0.0]);
        assert!(
            !photon_counts(h, 1.0, n, 3, [0.5, 0.0, 0.5], 3, up),
            "from behind"
        );
        assert!(
            photon_counts(h, 1.0, n, 3, [1.0, 0.0, 0.0], 3, down),
            "on the circle counts"
        );
    }
}
