//! Sampling and scattering helpers shared by the eye pass, photon pass and path tracer,
//! mirrored in `kernels/scatter.h`.

use glam::Vec3;
use std::f32::consts::PI;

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

/// Cosine-weighted direction around `n` from two uniforms (Malley's method).
#[inline]
pub fn cosine_hemisphere(n: Vec3, u1: f32, u2: f32) -> Vec3 {
    let r = u1.sqrt();
    let phi = 2.0 * PI * u2;
    let (t, b) = basis(n);
    let z = (1.0 - u1).max(0.0).sqrt();
    (t * (r * phi.cos()) + b * (r * phi.sin()) + n * z).normalize()
}

/// Uniform direction on the sphere.
#[inline]
pub fn uniform_sphere(u1: f32, u2: f32) -> Vec3 {
    let z = 1.0 - 2.0 * u1;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let phi = 2.0 * PI * u2;
    Vec3::new(r * phi.cos(), r * phi.sin(), z)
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
