//! CPU gathers (paper block 3): the kd-tree gather of the CPU baseline, and the brute-force
//! oracle every other gather is tested against. A photon counts for a hitpoint when it lies on
//! the hitpoint's object and |x_p − x_h|² ≤ R² (the paper's rule).

use crate::types::{Hitpoint, Photon};
use kiddo::{ImmutableKdTree, SquaredEuclidean};
use rayon::prelude::*;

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
    #[inline]
    fn add(&mut self, h: &Hitpoint, p: &Photon) {
        self.m += 1;
        for c in 0..3 {
            self.flux[c] += h.weight[c] * p.power[c];
        }
    }
}

/// Squared distance as every gather computes it.
#[inline]
pub fn dist2(a: [f32; 3], b: [f32; 3]) -> f32 {
    let (dx, dy, dz) = (a[0] - b[0], a[1] - b[1], a[2] - b[2]);
    dx * dx + dy * dy + dz * dz
}

/// Brute force over every photon: the oracle.
pub fn brute_force(hitpoints: &[Hitpoint], photons: &[Photon]) -> Vec<Gathered> {
    hitpoints
        .par_iter()
        .map(|h| {
            let mut g = Gathered::default();
            if h.valid == 0 {
                return g;
            }
            for p in photons {
                if p.object == h.object && dist2(h.position(), p.pos3()) <= h.pos_r2[3] {
                    g.add(h, p);
                }
            }
            g
        })
        .collect()
}

/// Photon maps sorted by object: one kd-tree per object (kiddo's immutable tree, which copes
/// with the many equal coordinates of planar walls).
pub struct PhotonMaps {
    trees: Vec<Option<(ImmutableKdTree<f32, 3>, Vec<u32>)>>,
}

impl PhotonMaps {
    /// Sorts photons by object and builds each object's tree.
    pub fn build(photons: &[Photon], objects: usize) -> Self {
        let mut by_object: Vec<Vec<u32>> = vec![Vec::new(); objects];
        for (i, p) in photons.iter().enumerate() {
            if let Some(v) = by_object.get_mut(p.object as usize) {
                v.push(i as u32);
            }
        }
        let trees = by_object
            .into_par_iter()
            .map(|idx| {
                if idx.is_empty() {
                    return None;
                }
                let pts: Vec<[f32; 3]> = idx.iter().map(|&i| photons[i as usize].pos3()).collect();
                Some((ImmutableKdTree::new_from_slice(&pts), idx))
            })
            .collect();
        PhotonMaps { trees }
    }

    /// Gathers for every hitpoint.
    pub fn gather(&self, hitpoints: &[Hitpoint], photons: &[Photon]) -> Vec<Gathered> {
        hitpoints
            .par_iter()
            .map(|h| self.gather_one(h, photons))
            .collect()
    }

    /// Gathers for one hitpoint.
    pub fn gather_one(&self, h: &Hitpoint, photons: &[Photon]) -> Gathered {
        let mut g = Gathered::default();
        if h.valid == 0 {
            return g;
        }
        let Some(Some((tree, idx))) = self.trees.get(h.object as usize) else {
            return g;
        };
        let q = h.position();
        for nb in tree.within_unsorted::<SquaredEuclidean>(&q, h.pos_r2[3]) {
            let p = &photons[idx[nb.item as usize] as usize];
            // Re-test with the shared distance so every gather applies the same rule.
            if dist2(q, p.pos3()) <= h.pos_r2[3] {
                g.add(h, p);
            }
        }
        g
    }
}
