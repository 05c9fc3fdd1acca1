//! The progressive photon-mapping estimator: paper eqs. 2–4, and the initial radius.

use crate::types::Hitpoint;

/// One hitpoint's progressive state update for an iteration that found `m` new photons with
/// BRDF-weighted flux sum `flux` (paper eqs. 2 and 3):
/// R̂² = R² (N + αM)/(N + M), τ̂ = (τ + Φ_M)(N + αM)/(N + M), N̂ = N + αM.
/// With M = 0 nothing changes.
#[inline]
pub fn progressive_update(
    n: f32,
    r2: f32,
    tau: [f32; 3],
    m: u32,
    flux: [f32; 3],
    alpha: f32,
) -> (f32, f32, [f32; 3]) {
    if m == 0 {
        return (n, r2, tau);
    }
    let m = m as f32;
    let ratio = (n + alpha * m) / (n + m); // paper eqs. 2–3
    (
        n + alpha * m,
        r2 * ratio,
        [
            (tau[0] + flux[0]) * ratio,
            (tau[1] + flux[1]) * ratio,
            (tau[2] + flux[2]) * ratio,
        ],
    )
}

/// Applies [`progressive_update`] to a hitpoint in place.
#[inline]
pub fn update_hitpoint(h: &mut Hitpoint, m: u32, flux: [f32; 3], alpha: f32) {
    let (n, r2, tau) = progressive_update(h.normal_n[3], h.pos_r2[3], h.tau, m, flux, alpha);
    h.normal_n[3] = n;
    h.pos_r2[3] = r2;
    h.tau = tau;
}

/// Radiance estimate of a hitpoint after `emitted` photon paths in total (paper eq. 4):
/// L = τ / (π R² N_emitted).
#[inline]
pub fn radiance(h: &Hitpoint, emitted: u64) -> [f32; 3] {
    if !h.is_valid() || emitted == 0 || h.pos_r2[3] <= 0.0 {
        return [0.0; 3];
    }
    let k = 1.0 / (std::f64::consts::PI * h.pos_r2[3] as f64 * emitted as f64);
    [
        (h.tau[0] as f64 * k) as f32,
        (h.tau[1] as f64 * k) as f32,
        (h.tau[2] as f64 * k) as f32,
    ]
}

/// Expected stored photons inside the initial radius in the first iteration (auto radius).
pub const AUTO_RADIUS_PHOTONS: f32 = 8.0;

/// The automatic initial radius: the larger of two pixel footprints (median, at the hitpoints)
/// and the radius whose disc holds [`AUTO_RADIUS_PHOTONS`] photons when one iteration's photons
/// spread evenly over the diffuse area: R0 = max(2·footprint, sqrt(k·A / (π·N))).
pub fn auto_radius(median_footprint: f32, diffuse_area: f32, photons_per_iteration: u32) -> f32 {
    let density = (AUTO_RADIUS_PHOTONS * diffuse_area
        / (std::f32::consts::PI * photons_per_iteration.max(1) as f32))
        .sqrt();
    (2.0 * median_footprint).max(density).max(f32::MIN_POSITIVE)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn alpha_one_keeps_radius_and_adds_all_photons() {
        let (n, r2, tau) = progressive_update(10.0, 4.0, [1.0; 3], 5, [2.0; 3], 1.0);
        assert_eq!(r2, 4.0);
        assert_eq!(n, 15.0);
        assert_eq!(tau, [3.0; 3]);
    }

    #[test]
    fn radius_never_grows_and_n_grows_by_alpha_m() {
        for &alpha in &[0.1f32, 0.5, 0.7, 0.99] {
            let (mut n, mut r2) = (0.0f32, 1.0f32);
            for m in [0u32, 1, 7, 100, 3, 0, 12] {
                let (n2, r2b, _) = progressive_update(n, r2, [0.0; 3], m, [0.0; 3], alpha);
                assert!(r2b <= r2, "radius grew at alpha {alpha}");
                assert!((n2 - (n + alpha * m as f32)).abs() < 1e-4);
                n = n2;
                r2 = r2b;
            }
            assert!(r2 < 1.0);
        }
    }

    #[test]
    fn tau_scales_by_the_radius_ratio() {
        let (n, r2, tau) = (3.0f32, 2.0f32, [1.0f32, 2.0, 3.0]);
        let (m, alpha) = (4u32, 0.7f32);
        let ratio = (n + alpha * m as f32) / (n + m as f32);
        let (_, r2b, tau2) = progressive_update(n, r2, tau, m, [0.5, 0.5, 0.5], alpha);
        assert!((r2b / r2 - ratio).abs() < 1e-6);
        for c in 0..3 {
            assert!((tau2[c] - (tau[c] + 0.5) * ratio).abs() < 1e-6);
        }
        // τ / R² (the density estimate's numerator per area) is preserved by the rescaling.
        assert!(((tau2[0] / r2b) - (tau[0] + 0.5) / r2).abs() < 1e-5);
    }

    #[test]
    fn no_photons_changes_nothing() {
        assert_eq!(
            progressive_update(2.0, 3.0, [1.0; 3], 0, [9.0; 3], 0.7),
            (2.0, 3.0, [1.0; 3])
        );
    }
}
