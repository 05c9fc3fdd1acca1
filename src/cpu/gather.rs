//! CPU gathers (paper block 3): the kd-tree gather of the CPU baseline, and the brute-force
//! oracle every other gather is tested against. A photon counts for a hitpoint by the one photon
//! rule, [`ppmlab_clustering::lit_side::photon_counts`]: on the hitpoint's object, |x_p − x_h|²
//! ≤ R², and arrived from the side the hitpoint is seen from.

use crate::pipeline::Gathered;
use crate::types::{Hitpoint, Photon};
use kiddo::{ImmutableKdTree, SquaredEuclidean};
use ppmlab_clustering::lit_side::photon_counts;
use rayon::prelude::*;

pub use ppmlab_clustering::lit_side::dist2;

/// The photon rule for hitpoint `h` and photon `p`.
#[inline]
pub fn counts(h: &Hitpoint, p: &Photon) -> bool {
    let n = [h.normal_n[0], h.normal_n[1], h.normal_n[2]];
    photon_counts(
        h.position(),
        h.pos_r2[3],
        n,
        h.object(),
        p.pos3(),
        p.object,
        p.side,
    )
}

/// The kd-tree is queried with R² scaled by this, so that no photon the rule accepts is lost
/// to the tree's own distance arithmetic; [`counts`] then decides.
const QUERY_MARGIN: f32 = 1.0 + 1e-4;

/// Brute force over every photon: the oracle.
pub fn brute_force(hitpoints: &[Hitpoint], photons: &[Photon]) -> Vec<Gathered> {
    hitpoints
        .par_iter()
        .map(|h| {
            let mut g = Gathered::default();
            if !h.is_valid() {
                return g;
            }
            for p in photons {
                if counts(h, p) {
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
                // Fails only when the items overflow u32, which photon indices (u32) cannot.
                let tree = ImmutableKdTree::new_from_slice(&pts).expect("photon indices fit u32");
                Some((tree, idx))
            })
            .collect();
        PhotonMaps { trees }
    }

    /// Gathers for one hitpoint.
    pub fn gather_one(&self, h: &Hitpoint, photons: &[Photon]) -> Gathered {
        let mut g = Gathered::default();
        if !h.is_valid() {
            return g;
        }
        let Some(Some((tree, idx))) = self.trees.get(h.object() as usize) else {
            return g;
        };
        let q = h.position();
        // Visiting query: each candidate is handed to the closure, no result Vec is built.
        tree.query(&q)
            .within::<SquaredEuclidean<f32>>(h.pos_r2[3] * QUERY_MARGIN)
            .unsorted()
            .visit(|nb| {
                let p = &photons[idx[nb.item as usize] as usize];
                // The shared rule decides, in the brute force's arithmetic.
                if counts(h, p) {
                    g.add(h, p);
                }
            });
        g
    }
}
