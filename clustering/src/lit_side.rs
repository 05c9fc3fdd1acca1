//! The photon rule every gather applies, in one place: a photon counts for a hitpoint when it
//! lies on the hitpoint's object, within the hitpoint's radius, and arrived from the side of
//! the surface the hitpoint is seen from (the lit side). Mirrored by `photon_counts` in
//! kernels/gather_common.h.
//!
//! A diffuse BRDF is zero between opposite hemispheres (pbrt's SPPM gets this from
//! `SameHemisphere` in the BSDF), so without the side test light leaks through every surface
//! thinner than R: the back of a lit wall, the outside of a closed lit box. With n_h the
//! hitpoint's normal oriented toward the eye and ω_p the photon's direction of travel, the photon
//! counts only when dot(n_h, −ω_p) > 0.
//!
//! Photons carry ω_p as one 32-bit word: an octahedral map (Meyer et al. 2010, "On floating-point
//! normal vectors"; Cigolle et al. 2014, "A survey of efficient representations for independent
//! unit vectors") quantised to two 16-bit signed integers. The rule decodes it in integer units
//! (exact: no division, no normalisation — only the sign of the dot product matters), so the
//! CPU and OpenCL gathers disagree only where the dot product itself rounds to a different sign.

/// Quantisation steps per unit of the octahedral coordinates (16-bit signed integers).
pub const OCT_SCALE: f32 = 32767.0;

/// Encodes a direction (any length > 0) into one word: x in the low 16 bits, y in the high 16
/// bits, each a signed 16-bit integer. The operation order is that of `oct_encode` in
/// kernels/photon.cl, so both backends store the same bits.
#[inline]
pub fn oct_encode(d: [f32; 3]) -> u32 {
    let l1 = d[0].abs() + d[1].abs() + d[2].abs();
    let (mut u, mut v) = (d[0] / l1, d[1] / l1);
    if d[2] < 0.0 {
        let (au, av) = (u.abs(), v.abs());
        u = (1.0 - av) * sign_not_zero(u);
        v = (1.0 - au) * sign_not_zero(v);
    }
    let q = |x: f32| (x.clamp(-1.0, 1.0) * OCT_SCALE).round() as i32 as i16 as u16 as u32;
    q(u) | (q(v) << 16)
}

#[inline]
fn sign_not_zero(x: f32) -> f32 {
    if x >= 0.0 {
        1.0
    } else {
        -1.0
    }
}

/// Decodes a word of [`oct_encode`] into an unnormalised direction in quantisation units:
/// every component is an integer in [−32767, 32767], computed exactly.
#[inline]
pub fn oct_decode_units(w: u32) -> [f32; 3] {
    let (u, v) = (
        (w & 0xffff) as u16 as i16 as i32,
        (w >> 16) as u16 as i16 as i32,
    );
    let z = 32767 - u.abs() - v.abs();
    let (u, v) = if z < 0 {
        (
            (32767 - v.abs()) * u.signum_not_zero(),
            (32767 - u.abs()) * v.signum_not_zero(),
        )
    } else {
        (u, v)
    };
    [u as f32, v as f32, z as f32]
}

/// Decodes a word of [`oct_encode`] into a unit direction.
pub fn oct_decode(w: u32) -> [f32; 3] {
    let d = oct_decode_units(w);
    let l = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    [d[0] / l, d[1] / l, d[2] / l]
}

trait SignNotZero {
    fn signum_not_zero(self) -> i32;
}

impl SignNotZero for i32 {
    #[inline]
    fn signum_not_zero(self) -> i32 {
        if self >= 0 {
            1
        } else {
            -1
        }
    }
}

/// The lit-side test: the photon whose packed direction of travel is `direction` arrived from
/// the side `normal` (the hitpoint's normal, oriented toward the eye) points to, i.e.
/// dot(n_h, −ω_p) > 0. The products and sums are in the order of `lit_side` in
/// kernels/gather_common.h.
#[inline]
pub fn lit_side(normal: [f32; 3], direction: u32) -> bool {
    let d = oct_decode_units(direction);
    normal[0] * d[0] + normal[1] * d[1] + normal[2] * d[2] < 0.0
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
    p_direction: u32,
) -> bool {
    p_object == h_object && dist2(h_position, p_position) <= h_r2 && lit_side(h_normal, p_direction)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit(d: [f32; 3]) -> [f32; 3] {
        let l = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        d.map(|x| x / l)
    }

    #[test]
    fn round_trip_error_is_below_8e_5_rad() {
        let mut worst = 0.0f32;
        for i in 0..200 {
            for j in 0..200 {
                let (th, ph) = (
                    std::f32::consts::PI * i as f32 / 199.0,
                    std::f32::consts::TAU * j as f32 / 200.0,
                );
                let d = [th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos()];
                let e = oct_decode(oct_encode(d));
                // The angle from the cross product's length, in f64 (acos near 1 is too coarse).
                let (a, b) = (d.map(|x| x as f64), e.map(|x| x as f64));
                let c = [
                    a[1] * b[2] - a[2] * b[1],
                    a[2] * b[0] - a[0] * b[2],
                    a[0] * b[1] - a[1] * b[0],
                ];
                let dot = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
                worst =
                    worst.max((c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt().atan2(dot) as f32);
            }
        }
        // Measured: 6.2e-5 rad worst over the 40 000 directions (one quantisation step ≈ 3e-5).
        println!("worst angular error {worst} rad");
        assert!(worst < 8e-5, "worst angular error {worst} rad");
    }

    #[test]
    fn axes_and_octant_corners_decode_exactly() {
        for d in [
            [1.0, 0.0, 0.0],
            [0.0, -1.0, 0.0],
            [0.0, 0.0, 1.0],
            [0.0, 0.0, -1.0],
        ] {
            assert_eq!(oct_decode(oct_encode(d)), d);
        }
        let c = unit([-1.0, 1.0, -1.0]);
        let e = oct_decode(oct_encode(c));
        assert!((0..3).all(|a| (e[a] - c[a]).abs() < 1e-4), "{e:?} vs {c:?}");
    }

    #[test]
    fn lit_side_is_the_hemisphere_the_normal_faces() {
        let n = [0.0, 1.0, 0.0];
        // Travelling down onto an upward-facing surface: lit.
        assert!(lit_side(n, oct_encode(unit([0.3, -1.0, 0.2]))));
        // Travelling up (arrived from below): not lit.
        assert!(!lit_side(n, oct_encode(unit([0.3, 1.0, 0.2]))));
        // Grazing exactly along the surface: not counted.
        assert!(!lit_side(n, oct_encode([1.0, 0.0, 0.0])));
        // Every direction is lit from exactly one side (or neither, when grazing).
        for i in 0..1000 {
            let t = i as f32 * 0.7;
            let d = unit([t.sin(), (1.3 * t).cos(), (0.7 * t).sin() - 0.2]);
            let w = oct_encode(d);
            let m = [-n[0], -n[1], -n[2]];
            assert!(
                !(lit_side(n, w) && lit_side(m, w)),
                "both sides lit by {d:?}"
            );
        }
    }

    #[test]
    fn the_rule_needs_object_radius_and_side() {
        let down = oct_encode([0.0, -1.0, 0.0]);
        let (h, n) = ([0.0, 0.0, 0.0], [0.0, 1.0, 0.0]);
        assert!(photon_counts(h, 1.0, n, 3, [0.5, 0.0, 0.5], 3, down));
        assert!(
            !photon_counts(h, 1.0, n, 3, [0.5, 0.0, 0.5], 4, down),
            "other object"
        );
        assert!(
            !photon_counts(h, 1.0, n, 3, [1.0, 0.0, 0.5], 3, down),
            "outside R"
        );
        assert!(!photon_counts(
            h,
            1.0,
            n,
            3,
            [0.5, 0.0, 0.5],
            3,
            oct_encode([0.0, 1.0, 0.0])
        ));
        assert!(
            photon_counts(h, 1.0, n, 3, [1.0, 0.0, 0.0], 3, down),
            "on the circle counts"
        );
    }
}
