//! Sampling and scattering helpers shared by the eye pass, photon pass and path tracer,
//! mirrored in `kernels/sampling.h`.

use glam::Vec3;

/// An orthonormal basis around `n` (Duff et al. 2017, "Building an Orthonormal Basis, Revisited").
#[inline]
pub fn basis(n: Vec3) -> (Vec3, Vec3) {
    let sign = if n.z >= 0.0 { 1.0 } else { -1.0 };
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    (
        Vec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x),
        Vec3::new(b, sign + n.y * n.y * a, -n.y),
    )
}

/// cos 2πu and sin 2πu for u in [0, 1): the quadrant q from 4u and its fraction, both exact,
/// then Taylor polynomials of the angle a = (4u − q)·π/2 in [0, π/2) (sin to a¹¹, cos to a¹²),
/// rotated by q quarter turns. Absolute error below 2.0·10⁻⁷ (the test; libm's functions of the
/// rounded angle 2π·u: ≈ 4·10⁻⁷), the same bits in the kernels (`kernels/sampling.h`), and
/// cheaper there than PoCL's `sin` and `cos`.
#[inline]
pub fn cos_sin_2pi(u: f32) -> (f32, f32) {
    let t = u * 4.0;
    let q = (t as i32) & 3;
    let k = |bits: u32| f32::from_bits(bits);
    let a = (t - q as f32) * k(0x3FC9_0FDB); // π/2
    let a2 = a * a;
    let mut p = -k(0x32D7_322B); // 1/11!
    p = p * a2 + k(0x3638_EF1D); // 1/9!
    p = p * a2 - k(0x3950_0D01); // 1/7!
    p = p * a2 + k(0x3C08_8889); // 1/5!
    p = p * a2 - k(0x3E2A_AAAB); // 1/3!
    p *= a2;
    let s = a * p + a;
    let mut c = k(0x310F_76C7); // 1/12!
    c = c * a2 - k(0x3493_F27E); // 1/10!
    c = c * a2 + k(0x37D0_0D01); // 1/8!
    c = c * a2 - k(0x3AB6_0B61); // 1/6!
    c = c * a2 + k(0x3D2A_AAAB); // 1/4!
    c = c * a2 - 0.5;
    c = c * a2 + 1.0;
    // Quarter turns by selects, not a branch on q (a random quadrant mispredicts).
    let (x, y) = if q & 1 != 0 { (-s, c) } else { (c, s) };
    let flip = if q & 2 != 0 { -1.0 } else { 1.0 };
    (x * flip, y * flip)
}

/// Cosine-weighted direction around `n` from two uniforms (Malley's method). Not renormalised:
/// the sum is a unit vector to a few ulps (a sqrt and a division less per bounce, in both
/// backends), and the trace and `oct_encode` take any length.
#[inline]
pub fn cosine_hemisphere(n: Vec3, u1: f32, u2: f32) -> Vec3 {
    let r = u1.sqrt();
    let (cos, sin) = cos_sin_2pi(u2);
    let (t, b) = basis(n);
    let z = (1.0 - u1).max(0.0).sqrt();
    t * (r * cos) + b * (r * sin) + n * z
}

/// Uniform direction on the sphere.
#[inline]
pub fn uniform_sphere(u1: f32, u2: f32) -> Vec3 {
    let z = 1.0 - 2.0 * u1;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let (cos, sin) = cos_sin_2pi(u2);
    Vec3::new(r * cos, r * sin, z)
}

/// Uniform point on a triangle (v0, e1, e2) from two uniforms.
#[inline]
pub fn triangle_point(v0: Vec3, e1: Vec3, e2: Vec3, u1: f32, u2: f32) -> Vec3 {
    let su = u1.sqrt();
    let b0 = 1.0 - su;
    let b1 = u2 * su;
    v0 + e1 * b0 + e2 * b1
}

/// Mirror reflection of `d` about `n`.
#[inline]
pub fn reflect(d: Vec3, n: Vec3) -> Vec3 {
    d - n * (2.0 * d.dot(n))
}

/// Outcome of a smooth dielectric interaction.
pub struct Dielectric {
    /// Fresnel reflectance.
    pub reflectance: f32,
    /// Refracted direction, None under total internal reflection.
    pub refracted: Option<Vec3>,
}

/// Fresnel (Schlick's approximation) and Snell refraction for direction `d` hitting a surface
/// with geometric normal `n` (either side) and index `ior` inside.
pub fn dielectric(d: Vec3, n: Vec3, ior: f32) -> Dielectric {
    let entering = d.dot(n) < 0.0;
    let (nn, eta) = if entering { (n, 1.0 / ior) } else { (-n, ior) };
    let cos_i = -d.dot(nn);
    let sin2_t = eta * eta * (1.0 - cos_i * cos_i).max(0.0);
    if sin2_t >= 1.0 {
        return Dielectric {
            reflectance: 1.0,
            refracted: None,
        };
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    let r0 = ((1.0 - ior) / (1.0 + ior)).powi(2);
    let c = if entering { cos_i } else { cos_t };
    let reflectance = r0 + (1.0 - r0) * (1.0 - c).powi(5);
    let refracted = (d * eta + nn * (eta * cos_i - cos_t)).normalize();
    Dielectric {
        reflectance,
        refracted: Some(refracted),
    }
}

/// Rec. 709 luminance of an rgb triple.
#[inline]
pub fn luminance(c: Vec3) -> f32 {
    0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Within 2.0e-7 of cos/sin (in f64) of 2πu at every 7th u the sampler can draw (24 bits).
    #[test]
    fn cos_sin_2pi_is_accurate() {
        let mut worst = 0.0f64;
        for i in (0u32..1 << 24).step_by(7) {
            let u = i as f32 / 16_777_216.0;
            let (c, s) = cos_sin_2pi(u);
            let phi = std::f64::consts::TAU * u as f64;
            worst = worst.max(
                (c as f64 - phi.cos())
                    .abs()
                    .max((s as f64 - phi.sin()).abs()),
            );
        }
        assert!(worst < 2.0e-7, "worst absolute error {worst:e}");
    }

    #[test]
    fn cosine_samples_lie_in_hemisphere() {
        let n = Vec3::new(0.3, -0.5, 0.8).normalize();
        for i in 0..100 {
            let d = cosine_hemisphere(n, (i as f32 + 0.5) / 100.0, ((i * 37) % 100) as f32 / 100.0);
            assert!(d.dot(n) >= -1e-5);
            assert!((d.length() - 1.0).abs() < 1e-4);
        }
    }

    #[test]
    fn fresnel_is_r0_at_normal_incidence_and_refraction_bends_toward_normal() {
        let n = Vec3::Y;
        let r = dielectric(-Vec3::Y, n, 1.5);
        assert!((r.reflectance - 0.04).abs() < 1e-4);
        let d = Vec3::new(1.0, -1.0, 0.0).normalize();
        let t = dielectric(d, n, 1.5).refracted.unwrap();
        assert!(t.x < d.x && t.y < 0.0);
    }

    #[test]
    fn total_internal_reflection_from_inside() {
        let d = Vec3::new(0.9, 0.1, 0.0).normalize();
        // Travelling along the normal means leaving the denser medium.
        assert!(dielectric(d, Vec3::Y, 1.5).refracted.is_none());
    }
}
