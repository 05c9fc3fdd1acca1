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

/// [`predicted_grid_tests`] without count tables (for grids too fine to tabulate): each group
/// checks its object's photons' cells against its cell range. None when that would take more
/// than 4·10⁹ checks.
pub fn predicted_grid_tests_sparse(
    layout: &WorkgroupLayout,
    sites: &[HitpointSite],
    grids: &[ObjectGrid],
    photons: &[PhotonSite],
) -> Option<f64> {
    let mut cells: Vec<Vec<[u32; 3]>> = vec![Vec::new(); grids.len()];
    for p in photons {
        if let Some(g) = grids.get(p.object as usize) {
            cells[p.object as usize].push(g.cell_of(p.position));
        }
    }
    let work: f64 = layout
        .groups
        .iter()
        .map(|g| cells.get(g.object as usize).map_or(0, |c| c.len()) as f64)
        .sum();
    if work > 4e9 {
        return None;
    }
    let real: usize = layout.groups.iter().map(|g| g.real).sum();
    let total: f64 = (0..layout.groups.len())
        .into_par_iter()
        .map(|g| {
            let obj = layout.groups[g].object as usize;
            let Some(grid) = grids.get(obj) else {
                return 0.0;
            };
            let (lo, hi) = group_cell_range(grid, sites, layout.members(g));
            cells[obj]
                .iter()
                .filter(|c| (0..3).all(|a| c[a] >= lo[a] && c[a] <= hi[a]))
                .count() as f64
        })
        .sum();
    Some(total * layout.workgroup as f64 / real.max(1) as f64)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::ObjectGrid;
    use crate::layout::{HitpointSite, WorkgroupLayout};
    use crate::stats::PhotonSite;

    #[test]
    fn sparse_and_table_predictions_agree() {
        let sites: Vec<HitpointSite> = (0..200)
            .map(|i| HitpointSite {
                position: [(i % 20) as f32, (i / 20) as f32, 0.5],
                object: 0,
                radius: 0.7,
                normal: [0.0, 0.0, 1.0],
            })
            .collect();
        let groups: Vec<(u32, Vec<u32>)> = (0..200u32)
            .collect::<Vec<_>>()
            .chunks(32)
            .map(|c| (0, c.to_vec()))
            .collect();
        let layout = WorkgroupLayout::from_groups(32, groups);
        let grids = vec![ObjectGrid::new([0.0; 3], [20.0, 10.0, 1.0], 16)];
        let photons: Vec<PhotonSite> = (0..5000)
            .map(|i| PhotonSite {
                position: [
                    (i * 7 % 200) as f32 / 10.0,
                    (i * 13 % 100) as f32 / 10.0,
                    0.5,
                ],
                object: 0,
                side: 0,
            })
            .collect();
        let a = predicted_grid_tests(&layout, &sites, &grids, &photons);
        let b = predicted_grid_tests_sparse(&layout, &sites, &grids, &photons).unwrap();
        assert!((a - b).abs() < 1e-9 && a > 0.0, "{a} vs {b}");
    }
}
