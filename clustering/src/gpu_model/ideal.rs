//! The ideal: photons that count for each hitpoint by the photon rule
//! ([`crate::lit_side::photon_counts`]: same object, |x_p − x_h|² ≤ R², lit side), found by
//! brute force among the photons in the cells of the hitpoint's sphere box. Every rung finds
//! exactly these (a photon within R lies in that box), so they are the in-radius pairs a
//! perfect gather would test and nothing else.

use crate::grid::ObjectGrid;
use crate::layout::HitpointSite;
use crate::lit_side::photon_counts;
use crate::stats::PhotonSite;
use rayon::prelude::*;

/// Photons bucketed by (object, linear cell) of their object's grid, for range queries.
pub struct CellBuckets<'a> {
    photons: &'a [PhotonSite],
    grids: &'a [ObjectGrid],
    /// Photon indices sorted by (object, cell), ties in photon order.
    order: Vec<u32>,
    /// The (object, cell) key of each entry of `order`.
    keys: Vec<(u32, u32)>,
}

impl<'a> CellBuckets<'a> {
    /// Buckets `photons` into `grids` (indexed by object id; photons of objects without a grid
    /// are left out).
    pub fn new(photons: &'a [PhotonSite], grids: &'a [ObjectGrid]) -> Self {
        let mut keyed: Vec<((u32, u32), u32)> = photons
            .iter()
            .enumerate()
            .filter_map(|(i, p)| {
                grids
                    .get(p.object as usize)
                    .map(|g| ((p.object, g.linear_index(g.cell_of(p.position))), i as u32))
            })
            .collect();
        keyed.par_sort_unstable();
        CellBuckets {
            photons,
            grids,
            order: keyed.iter().map(|k| k.1).collect(),
            keys: keyed.iter().map(|k| k.0).collect(),
        }
    }

    /// Photon indices in cell `cell` of `object`.
    pub fn cell(&self, object: u32, cell: u32) -> &[u32] {
        let a = self.keys.partition_point(|&k| k < (object, cell));
        let b = a + self.keys[a..].partition_point(|&k| k <= (object, cell));
        &self.order[a..b]
    }

    /// Photons that count for the hitpoint `h` with squared radius `r2` (cells of the box of
    /// the sphere of radius `h.radius`).
    pub fn lit_pairs(&self, h: &HitpointSite, r2: f32) -> u32 {
        let Some(g) = self.grids.get(h.object as usize) else {
            return 0;
        };
        let (lo, hi) = g.cell_range(h.position, h.radius);
        let mut n = 0u32;
        // One row of cells is one contiguous run of keys.
        for (first, last) in g.rows(lo, hi) {
            let a = self.keys.partition_point(|&k| k < (h.object, first));
            let b = a + self.keys[a..].partition_point(|&k| k <= (h.object, last));
            for &i in &self.order[a..b] {
                let p = &self.photons[i as usize];
                n += photon_counts(
                    h.position, r2, h.normal, h.object, p.position, p.object, p.side,
                ) as u32;
            }
        }
        n
    }
}

/// Photons that count for each hitpoint (index = site index), with squared radii `radius2`.
pub fn lit_pairs_per_site(
    sites: &[HitpointSite],
    radius2: &[f32],
    photons: &[PhotonSite],
    grids: &[ObjectGrid],
) -> Vec<u32> {
    let b = CellBuckets::new(photons, grids);
    sites
        .par_iter()
        .zip(radius2.par_iter())
        .map(|(h, &r2)| b.lit_pairs(h, r2))
        .collect()
}
