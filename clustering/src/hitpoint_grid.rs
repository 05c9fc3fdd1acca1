//! The scatter rung's hitpoint grid (beyond the paper; the smallppm / pbrt-v3 SPPM design):
//! per object a uniform grid over the object's box, every hitpoint listed in each cell its
//! ±R box overlaps. A photon lies in one cell of its object's grid and finds in that one
//! cell's list every hitpoint it may count for, meeting each at most once: the photon-driven
//! dual of grid-thread's walk. Radii only shrink, so a grid listed at radii R stays exact for
//! every later, smaller radius; the backend lists again when the radii have shrunk below
//! [`RELIST_SHRINK`] of the listing's (the cells then also follow the new mean radii,
//! `adaptive_grid::follow_radius`).
//!
//! ```
//! use ppmlab_clustering::hitpoint_grid::{HitpointGrid, ListedHitpoint};
//! use ppmlab_clustering::ObjectGrid;
//! // One wall in cells of 1; a hitpoint of radius 0.5 at a cell corner is in 4 cells.
//! let grids = vec![ObjectGrid::with_cell_width([0.0; 3], [4.0, 4.0, 0.0], 1.0)];
//! let h = ListedHitpoint { slot: 7, object: 0, position: [2.0, 2.0, 0.0], radius: 0.5 };
//! let g = HitpointGrid::list(grids, &[h]).unwrap();
//! assert_eq!(g.entries, vec![7; 4]);
//! assert_eq!(g.listed_in(0, [1.9, 2.4, 0.0]), &[7]);
//! assert!(g.listed_in(0, [0.5, 0.5, 0.0]).is_empty());
//! ```

use crate::grid::ObjectGrid;

/// The backend lists the hitpoints again once the sum of their radii has fallen below this
/// fraction of the sum at the last listing. Measured (`render --gather scatter` at 1920×1080,
/// 16 iterations, two renders per value, README gather ladder): a listing costs ≈ 225–480 ms of
/// host time there, more than a gather, and sort + listing + gather summed 6815 / 6961 ms for
/// 1.0 (every iteration), 3837 / 4201 for 0.9, 2834 / 3052 for 0.75 and 2915 / 2889 for 0.5:
/// 0.75 and 0.5 tie; 0.75 over-lists less as R keeps shrinking.
pub const RELIST_SHRINK: f64 = 0.75;

/// Most entries a listing may hold (u32 indices into it; 4 bytes each on the device).
pub const MAX_ENTRIES: u64 = u32::MAX as u64 / 2;

/// A hitpoint as the grid lists it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ListedHitpoint {
    /// Its device slot (what the grid's entries hold).
    pub slot: u32,
    /// Its object (whose grid lists it).
    pub object: u32,
    /// Its position.
    pub position: [f32; 3],
    /// Its radius at the listing.
    pub radius: f32,
}

/// Hitpoints listed by the cells of per-object grids (one global cell numbering, objects in
/// order, as the photon sort numbers cells).
#[derive(Clone, Debug, PartialEq)]
pub struct HitpointGrid {
    /// The grids' geometry.
    pub grids: Vec<ObjectGrid>,
    /// Each object's first cell in the global numbering.
    pub cell_base: Vec<u32>,
    /// Each global cell's first entry (cells + 1 values).
    pub cell_start: Vec<u32>,
    /// Slots, cell by cell, in the order the hitpoints were given within a cell.
    pub entries: Vec<u32>,
}

/// Why a listing cannot be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ListError {
    /// A hitpoint names an object without a grid.
    #[error("hitpoint in slot {slot} lies on object {object}, but only {grids} grids were given")]
    UnknownObject {
        /// Its slot.
        slot: u32,
        /// Its object.
        object: u32,
        /// Grids given.
        grids: usize,
    },
    /// Cell starts that do not match the grids' cells ([`HitpointGrid::from_lists`]).
    #[error("{starts} cell starts for {cells} cells; expected one per cell and one more")]
    Mismatch {
        /// Cells of the grids.
        cells: u64,
        /// Cell starts given.
        starts: usize,
    },
    /// More entries or cells than u32 indices allow.
    #[error("the hitpoint grid needs {needed} {what}; expected at most {MAX_ENTRIES} (use a larger --cell-radii)")]
    TooLarge {
        /// "entries" or "cells".
        what: &'static str,
        /// How many.
        needed: u64,
    },
}

impl HitpointGrid {
    /// Lists `hitpoints` in the cells of `grids` their ±radius boxes overlap (a counting sort
    /// by cell, stable: within a cell the hitpoints keep the order given).
    pub fn list(grids: Vec<ObjectGrid>, hitpoints: &[ListedHitpoint]) -> Result<Self, ListError> {
        let (cell_base, cells) = cell_bases(&grids)?;
        let boxes: Vec<_> = hitpoints
            .iter()
            .map(|h| {
                let g = grids
                    .get(h.object as usize)
                    .ok_or(ListError::UnknownObject {
                        slot: h.slot,
                        object: h.object,
                        grids: grids.len(),
                    })?;
                let (lo, hi) = g.cell_range(h.position, h.radius);
                Ok((h.object as usize, lo, hi))
            })
            .collect::<Result<_, ListError>>()?;
        let needed: u64 = boxes
            .iter()
            .map(|&(_, lo, hi)| ObjectGrid::range_len(lo, hi))
            .sum();
        if needed > MAX_ENTRIES {
            return Err(ListError::TooLarge {
                what: "entries",
                needed,
            });
        }
        let mut count = vec![0u32; cells as usize + 1];
        for &(o, lo, hi) in &boxes {
            each_cell(&grids[o], cell_base[o], lo, hi, |c| count[c] += 1);
        }
        let mut cell_start = Vec::with_capacity(count.len());
        let mut acc = 0u32;
        for &k in &count {
            cell_start.push(acc);
            acc += k;
        }
        let mut next = cell_start.clone();
        let mut entries = vec![0u32; needed as usize];
        for (h, &(o, lo, hi)) in hitpoints.iter().zip(&boxes) {
            each_cell(&grids[o], cell_base[o], lo, hi, |c| {
                entries[next[c] as usize] = h.slot;
                next[c] += 1;
            });
        }
        Ok(HitpointGrid {
            grids,
            cell_base,
            cell_start,
            entries,
        })
    }

    /// A listing from its parts as [`Self::list`] made them (the device's copies read back):
    /// `cell_start` must hold one value per cell of `grids` and one more.
    pub fn from_lists(
        grids: Vec<ObjectGrid>,
        cell_start: Vec<u32>,
        entries: Vec<u32>,
    ) -> Result<Self, ListError> {
        let (cell_base, cells) = cell_bases(&grids)?;
        if cell_start.len() as u64 != cells + 1 {
            return Err(ListError::Mismatch {
                cells,
                starts: cell_start.len(),
            });
        }
        Ok(HitpointGrid {
            grids,
            cell_base,
            cell_start,
            entries,
        })
    }

    /// Cells of all objects.
    pub fn cells(&self) -> usize {
        self.cell_start.len() - 1
    }

    /// The slots listed in the cell of `object`'s grid that holds `p` (kernels/scatter.cl).
    pub fn listed_in(&self, object: u32, p: [f32; 3]) -> &[u32] {
        let o = object as usize;
        let Some(g) = self.grids.get(o) else {
            return &[];
        };
        let c = self.cell_base[o] as usize + g.linear_index(g.cell_of(p)) as usize;
        &self.entries[self.cell_start[c] as usize..self.cell_start[c + 1] as usize]
    }

    /// Distance tests per slot (`slots` entries) when each photon `(object, position)` tests
    /// every hitpoint listed in its cell: what the scatter kernel counts.
    pub fn tests_per_slot(&self, photons: &[(u32, [f32; 3])], slots: usize) -> Vec<u32> {
        let mut t = vec![0u32; slots];
        for &(o, p) in photons {
            for &s in self.listed_in(o, p) {
                t[s as usize] += 1;
            }
        }
        t
    }

    /// Bytes the device holds for the listing: cell starts and entries, 4 each.
    pub fn device_bytes(&self) -> u64 {
        4 * (self.cell_start.len() + self.entries.len()) as u64
    }
}

/// Each grid's first cell in the global numbering, and the cells of all.
fn cell_bases(grids: &[ObjectGrid]) -> Result<(Vec<u32>, u64), ListError> {
    let mut cell_base = Vec::with_capacity(grids.len());
    let mut cells = 0u64;
    for g in grids {
        cell_base.push(cells as u32);
        cells += g.cell_count() as u64;
        if cells > MAX_ENTRIES {
            return Err(ListError::TooLarge {
                what: "cells",
                needed: cells,
            });
        }
    }
    Ok((cell_base, cells))
}

/// Calls `f` with the global index of every cell of `g` (first cell `base`) in the inclusive
/// range `lo..=hi`, row by row ([`ObjectGrid::rows`]).
#[inline]
fn each_cell(g: &ObjectGrid, base: u32, lo: [u32; 3], hi: [u32; 3], mut f: impl FnMut(usize)) {
    for (first, last) in g.rows(lo, hi) {
        for i in first..=last {
            f(base as usize + i as usize);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn random_hitpoints(rng: &mut rand::rngs::StdRng, n: usize) -> Vec<ListedHitpoint> {
        (0..n)
            .map(|i| ListedHitpoint {
                slot: i as u32,
                object: (i % 2) as u32,
                position: [rng.gen_range(0.0..10.0), rng.gen_range(0.0..10.0), 0.0],
                radius: rng.gen_range(0.05..0.8),
            })
            .collect()
    }

    fn two_walls(width: f32) -> Vec<ObjectGrid> {
        vec![
            ObjectGrid::with_cell_width([0.0; 3], [10.0, 10.0, 0.0], width),
            ObjectGrid::with_cell_width([0.0; 3], [10.0, 10.0, 0.0], width * 1.7),
        ]
    }

    #[test]
    fn every_photon_within_r_finds_its_hitpoint_in_its_one_cell() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(12);
        let hp = random_hitpoints(&mut rng, 400);
        for width in [0.3f32, 0.5, 1.0, 3.0] {
            let g = HitpointGrid::list(two_walls(width), &hp).unwrap();
            let mut pairs = 0;
            for _ in 0..4000 {
                let o = rng.gen_range(0..2u32);
                let p = [rng.gen_range(-0.5..10.5), rng.gen_range(-0.5..10.5), 0.0];
                let listed = g.listed_in(o, p);
                for h in hp.iter().filter(|h| h.object == o) {
                    let d2: f32 = (0..3).map(|a| (p[a] - h.position[a]).powi(2)).sum();
                    let n = listed.iter().filter(|&&s| s == h.slot).count();
                    if d2 <= h.radius * h.radius {
                        pairs += 1;
                        assert_eq!(n, 1, "width {width}: photon {p:?}, hitpoint {h:?}");
                    } else {
                        assert!(n <= 1);
                    }
                }
            }
            assert!(pairs > 1000, "width {width}: only {pairs} pairs within R");
        }
    }

    #[test]
    fn entries_keep_the_given_order_within_a_cell_and_count_tests() {
        let grids = vec![ObjectGrid::with_cell_width([0.0; 3], [2.0, 1.0, 0.0], 1.0)];
        let at = |slot, x| ListedHitpoint {
            slot,
            object: 0,
            position: [x, 0.5, 0.0],
            radius: 0.2,
        };
        let g = HitpointGrid::list(grids, &[at(5, 0.5), at(2, 0.9), at(9, 1.5)]).unwrap();
        assert_eq!(g.cell_start, vec![0, 2, 4]);
        assert_eq!(g.entries, vec![5, 2, 2, 9]);
        let photons = [(0, [0.1, 0.5, 0.0]), (0, [1.2, 0.5, 0.0])];
        assert_eq!(
            g.tests_per_slot(&photons, 10),
            vec![0, 0, 2, 0, 0, 1, 0, 0, 0, 1]
        );
        let back =
            HitpointGrid::from_lists(g.grids.clone(), g.cell_start.clone(), g.entries.clone());
        assert_eq!(back.unwrap(), g);
    }

    #[test]
    fn unknown_objects_and_oversized_listings_are_refused() {
        let grids = vec![ObjectGrid::with_cell_width([0.0; 3], [1.0, 1.0, 0.0], 1.0)];
        let h = ListedHitpoint {
            slot: 3,
            object: 4,
            position: [0.5; 3],
            radius: 0.1,
        };
        let e = HitpointGrid::list(grids, &[h]).unwrap_err();
        assert!(e.to_string().contains("slot 3 lies on object 4"), "{e}");
        let fine = vec![ObjectGrid::with_cell_width([0.0; 3], [1.0, 1.0, 1.0], 1e-3)];
        let big = ListedHitpoint {
            object: 0,
            radius: 1.0,
            ..h
        };
        let e = HitpointGrid::list(fine, &[big; 3000]).unwrap_err();
        assert!(e.to_string().contains("entries"), "{e}");
    }
}
