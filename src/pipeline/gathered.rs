//! What a gather yields per hitpoint, on either backend (the exactness tests compare them).

use crate::types::{Hitpoint, Photon};

/// The photons a hitpoint gathered in one iteration: count M and BRDF-weighted flux Σ f·ΔΦ
/// (the sum of paper eq. 1, before normalisation).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Gathered {
    /// Photons within R on the same object.
    pub m: u32,
    /// Σ weight · power over those photons.
    pub flux: [f32; 3],
}

impl Gathered {
    /// Adds photon `p`'s contribution for hitpoint `h`: one term of paper eq. 1's sum.
    #[inline]
    pub fn add(&mut self, h: &Hitpoint, p: &Photon) {
        self.m += 1;
        for c in 0..3 {
            self.flux[c] += h.weight[c] * p.power[c];
        }
    }
}
