//! Photons the `grid` rung stages per workgroup: those in the cells its hitpoints' box, grown
//! by their largest radius, overlaps (kernels/gather_grid.cl). This is the one definition of
//! LayoutStats' predicted tests (Σ_g W·staged_g / real): the device's `staged` counter, and
//! what `count` reports as `Counters::staged` for the grid rung.

use crate::grid::ObjectGrid;
use crate::layout::{HitpointSite, WorkgroupLayout};
use crate::stats::{group_cell_range, PhotonCellCounts, PhotonSite};
use rayon::prelude::*;

/// Photons staged by each workgroup of `layout` (0 for a group whose object has no grid).
pub fn grid_staged(
    layout: &WorkgroupLayout,
    sites: &[HitpointSite],
    counts: &PhotonCellCounts,
) -> Vec<u64> {
    (0..layout.groups.len())
        .into_par_iter()
        .map(|g| {
            let obj = layout.groups[g].object;
            let Some(grid) = counts.grid(obj) else {
                return 0;
            };
            let (lo, hi) = group_cell_range(grid, sites, layout.members(g));
            counts.count_in(obj, lo, hi)
        })
        .collect()
}

/// Σ_g W·staged_g / real hitpoints: the distance tests per real hitpoint the `grid` rung's
/// staging implies when every lane (fillers included) tests every staged photon — LayoutStats'
/// `predicted_tests_per_hitpoint`, and the device's `staged` counter over its hitpoints.
pub fn predicted_grid_tests(
    layout: &WorkgroupLayout,
    sites: &[HitpointSite],
    grids: &[ObjectGrid],
    photons: &[PhotonSite],
) -> f64 {
    let counts = PhotonCellCounts::new(photons, grids);
    let real: usize = layout.groups.iter().map(|g| g.real).sum();
    let staged: u64 = grid_staged(layout, sites, &counts).iter().sum();
    staged as f64 * layout.workgroup as f64 / real.max(1) as f64
}
