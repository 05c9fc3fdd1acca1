//! The photons of every object in the order the device's photon sort leaves them: by linear cell
//! index on that object's grid, each cell a range of one array (kernels/sort.cl, the grid's
//! `cell_start`). A walk over rows of cells reads one range per row ([`ObjectGrid::rows`]), as
//! kernels/grid.h `FOR_CELL_ROWS` does; what grid-packet's box keeps of them is counted here
//! ([`PhotonRows::count_in_box`]).
//!
//! ```
//! use ppmlab_clustering::photon_rows::PhotonRows;
//! use ppmlab_clustering::{ObjectGrid, PhotonSite};
//! let grid = ObjectGrid::with_cell_width([0.0; 3], [4.0, 4.0, 0.0], 1.0);
//! let at = |x: f32, y: f32| PhotonSite { position: [x, y, 0.0], object: 0, side: 0 };
//! let rows = PhotonRows::new(&[at(0.5, 0.5), at(1.9, 0.5), at(3.5, 3.5)], &[grid]);
//! // Cells (0, 0) to (1, 1) hold two photons; the box [0, 1] × [0, 1] keeps one of them.
//! let (lo, hi) = ([0, 0, 0], [1, 1, 0]);
//! assert_eq!(rows.count_in_box(0, lo, hi, [-1.0; 3], [1.0, 1.0, 1.0]), 1);
//! assert_eq!(rows.count_in_box(0, lo, hi, [f32::NEG_INFINITY; 3], [f32::INFINITY; 3]), 2);
//! ```

use crate::gpu_model::state::exclusive_scan;
use crate::stats::PhotonSite;
use crate::ObjectGrid;

/// One object's photons sorted by cell, with each cell's range.
#[derive(Clone, Debug)]
struct ObjectRows {
    /// `start[c]..start[c + 1]`: the photons of cell c (linear index) in `positions`.
    start: Vec<u32>,
    positions: Vec<[f32; 3]>,
}

/// Every object's photons sorted by cell on its grid (indexed by object id).
#[derive(Clone, Debug)]
pub struct PhotonRows {
    grids: Vec<ObjectGrid>,
    objects: Vec<Option<ObjectRows>>,
}

impl PhotonRows {
    /// Sorts `photons` into the cells of `grids` (indexed by object id; photons of other objects
    /// are ignored).
    pub fn new(photons: &[PhotonSite], grids: &[ObjectGrid]) -> Self {
        let mut keyed: Vec<Vec<(u32, [f32; 3])>> = vec![Vec::new(); grids.len()];
        for p in photons {
            if let Some(g) = grids.get(p.object as usize) {
                let c = g.linear_index(g.cell_of(p.position));
                keyed[p.object as usize].push((c, p.position));
            }
        }
        let objects = keyed
            .into_iter()
            .zip(grids)
            .map(|(k, g)| {
                if k.is_empty() {
                    return None;
                }
                // The device sort's ranges (the model's, `PhotonTables::with_cells`): a histogram
                // of the cells, scanned; then a stable counting sort into them.
                let mut hist = vec![0u32; g.cell_count() as usize];
                for &(c, _) in &k {
                    hist[c as usize] += 1;
                }
                let start = exclusive_scan(&hist);
                let mut next = start.clone();
                let mut positions = vec![[0.0f32; 3]; k.len()];
                for (c, p) in k {
                    positions[next[c as usize] as usize] = p;
                    next[c as usize] += 1;
                }
                Some(ObjectRows { start, positions })
            })
            .collect();
        PhotonRows {
            grids: grids.to_vec(),
            objects,
        }
    }

    /// The grid of `object`, if it has one.
    pub fn grid(&self, object: u32) -> Option<&ObjectGrid> {
        self.grids.get(object as usize)
    }

    /// The photons of `object` in the rows of the inclusive cell range `[lo, hi]`.
    pub fn count_in(&self, object: u32, lo: [u32; 3], hi: [u32; 3]) -> u64 {
        let Some((o, g)) = self.rows_of(object) else {
            return 0;
        };
        g.rows(lo, hi)
            .map(|(first, last)| (o.start[last as usize + 1] - o.start[first as usize]) as u64)
            .sum()
    }

    /// The photons of `object` in the rows of the inclusive cell range `[lo, hi]` that lie in
    /// the box `[box_lo, box_hi]` (bounds included, compared in f32 as the kernel compares).
    pub fn count_in_box(
        &self,
        object: u32,
        lo: [u32; 3],
        hi: [u32; 3],
        box_lo: [f32; 3],
        box_hi: [f32; 3],
    ) -> u64 {
        let Some((o, g)) = self.rows_of(object) else {
            return 0;
        };
        let inside = |p: &[f32; 3]| (0..3).all(|a| p[a] >= box_lo[a] && p[a] <= box_hi[a]);
        g.rows(lo, hi)
            .map(|(first, last)| {
                let (a, b) = (o.start[first as usize], o.start[last as usize + 1]);
                o.positions[a as usize..b as usize]
                    .iter()
                    .filter(|p| inside(p))
                    .count() as u64
            })
            .sum()
    }

    fn rows_of(&self, object: u32) -> Option<(&ObjectRows, &ObjectGrid)> {
        match (self.objects.get(object as usize), self.grid(object)) {
            (Some(Some(o)), Some(g)) => Some((o, g)),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// `count_in` and `count_in_box` against their definitions photon by photon (the photons
    /// whose cell lies in the range; those of them inside the box), on grids with rows along
    /// each axis, split or not, and flat.
    #[test]
    fn row_counts_are_their_definitions_photon_by_photon() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(12);
        let grids = [
            ObjectGrid::with_cell_width([0.0; 3], [10.0, 8.0, 6.0], 1.0),
            ObjectGrid::with_cell_width([0.0; 3], [10.0, 8.0, 6.0], 1.0).with_rows(1, 4),
            ObjectGrid::with_cell_width([0.0; 3], [10.0, 0.0, 6.0], 0.7).with_rows(2, 3),
        ];
        for g in grids {
            let photons: Vec<PhotonSite> = (0..3000)
                .map(|_| PhotonSite {
                    position: [0, 1, 2].map(|a| rng.gen_range(0.0..=g.max[a])),
                    object: 0,
                    side: 0,
                })
                .collect();
            let rows = PhotonRows::new(&photons, &[g]);
            let mut some_culled = false;
            for _ in 0..200 {
                let c = [0, 1, 2].map(|a| rng.gen_range(0.0..=g.max[a]));
                let r = rng.gen_range(0.2f32..3.0);
                let (blo, bhi) = (c.map(|x| x - r), c.map(|x| x + r));
                let (lo, hi) = g.cells_overlapping(blo, bhi);
                let inside = |p: [f32; 3]| (0..3).all(|a| p[a] >= blo[a] && p[a] <= bhi[a]);
                let (mut kept, mut read) = (0u64, 0u64);
                for p in &photons {
                    let cell = g.cell_of(p.position);
                    if (0..3).all(|a| cell[a] >= lo[a] && cell[a] <= hi[a]) {
                        read += 1;
                        kept += inside(p.position) as u64;
                    }
                }
                assert_eq!(rows.count_in(0, lo, hi), read);
                assert_eq!(rows.count_in_box(0, lo, hi, blo, bhi), kept);
                some_culled |= kept < read;
            }
            assert!(some_culled, "no box kept fewer photons than its rows hold");
        }
        // An object without photons or grid counts none.
        let rows = PhotonRows::new(&[], &grids[..1]);
        assert_eq!(rows.count_in(0, [0; 3], [1; 3]), 0);
        assert_eq!(rows.count_in(3, [0; 3], [1; 3]), 0);
    }
}
