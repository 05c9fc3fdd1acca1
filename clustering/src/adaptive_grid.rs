//! Grids that follow R (beyond the paper; the `grid-adaptive` rung). The paper's grid divides
//! every object's box by one factor n when the backend is created, so small objects get tiny
//! cells and large ones coarse cells, and as R shrinks the cells stay as they were. Here each
//! iteration re-divides each object's box into cells of `cell_radii` × the mean current radius
//! of that object's hitpoints; an object flat along an axis keeps one cell along it (a plane's
//! grid is 2-D, [`ObjectGrid::with_cell_width`]), objects without hitpoints get one cell, and
//! the cells of all objects stay under a cap that grows with the photons stored.
//!
//! The mean is computed as the device computes it (kernels/grid_adapt.cl): an f32 sum of the
//! radii of each workgroup's real hitpoints in slot order, then per object an f64 sum of its
//! workgroups' sums in workgroup order. Host, device and the GPU model therefore derive the
//! same grids bit for bit.
//!
//! ```
//! use ppmlab_clustering::adaptive_grid::{follow_radius, mean_radius, group_radius_sums};
//! use ppmlab_clustering::{ObjectGrid, WorkgroupLayout};
//! // One 100 × 100 wall; four hitpoints of radius 2 in one workgroup of 8.
//! let fixed = [ObjectGrid::new([0.0; 3], [100.0, 100.0, 0.0], 10)];
//! let layout = WorkgroupLayout::from_groups(8, vec![(0, vec![0, 1, 2, 3])]);
//! let sums = group_radius_sums(&layout, &[2.0; 4]);
//! let objects: Vec<u32> = layout.groups.iter().map(|g| g.object).collect();
//! let mean = mean_radius(&objects, &sums, 1);
//! assert_eq!(mean, vec![Some(2.0)]);
//! let g = follow_radius(&fixed, &mean, 1.0, 1 << 20);
//! assert_eq!((g[0].cell_width, g[0].dims), (2.0, [50, 50, 1]));
//! ```

use crate::grid::ObjectGrid;
use crate::layout::{WorkgroupLayout, FILLER};

/// Cell width in mean radii: 1.0 (measured: bench-gather's `--cell-radii` sweep, README ladder).
pub const DEFAULT_CELL_RADII: f32 = 1.0;

/// stochastic-hash's cell width in mean radii: 2, so that a hitpoint's ±R box covers at most
/// two cells per axis (Hachisuka & Jensen 2010's cells of 2 R, 8 lookups).
pub const HASH_CELL_RADII: f32 = 2.0;

/// The cell width in mean radii that `rung` gathers on, given the configured `--cell-radii`.
pub fn cell_radii_for(rung: crate::gather_method::GatherMethod, configured: f32) -> f32 {
    if rung == crate::gather_method::GatherMethod::StochasticHash {
        HASH_CELL_RADII
    } else {
        configured
    }
}

/// The cell cap never falls below this many cells (4 MiB of range starts).
pub const MIN_CELL_CAP: u64 = 1 << 20;

/// Cells allowed per photon stored above [`MIN_CELL_CAP`] (4 bytes of range start each).
pub const CELLS_PER_PHOTON: u64 = 4;

/// Most cells the grids of a pass that stores `photons` photons may have.
pub fn cell_cap(photons: usize) -> u64 {
    (CELLS_PER_PHOTON * photons as u64).clamp(MIN_CELL_CAP, u32::MAX as u64 / 2)
}

/// Per workgroup of `layout`: the f32 sum, in slot order, of `radius[i]` over its real
/// hitpoints i, and their count (kernels/grid_adapt.cl `group_radius_sums`).
pub fn group_radius_sums(layout: &WorkgroupLayout, radius: &[f32]) -> Vec<(f32, u32)> {
    layout
        .slots
        .chunks(layout.workgroup)
        .map(|g| {
            let mut s = 0.0f32;
            let mut c = 0u32;
            for &i in g.iter().filter(|&&i| i != FILLER) {
                s += radius[i as usize];
                c += 1;
            }
            (s, c)
        })
        .collect()
}

/// Mean radius per object (`n_objects` entries, None for an object without hitpoints) from the
/// workgroup sums of [`group_radius_sums`] and each workgroup's object: f64 sums in workgroup
/// order.
pub fn mean_radius(
    group_objects: &[u32],
    sums: &[(f32, u32)],
    n_objects: usize,
) -> Vec<Option<f32>> {
    let mut acc = vec![(0.0f64, 0u64); n_objects];
    for (&o, &(s, c)) in group_objects.iter().zip(sums) {
        if let Some(a) = acc.get_mut(o as usize) {
            a.0 += s as f64;
            a.1 += c as u64;
        }
    }
    acc.iter()
        .map(|&(s, c)| (c > 0).then(|| (s / c as f64) as f32))
        .collect()
}

/// The grids that follow R: each object's box of `fixed` (its `min`, `max`) divided into cells
/// of `cell_radii` × its mean radius, one cell for an object without hitpoints; when the cells
/// of all objects exceed `cap`, every gathered object's cells are widened by one common factor
/// until they fit.
pub fn follow_radius(
    fixed: &[ObjectGrid],
    mean_r: &[Option<f32>],
    cell_radii: f32,
    cap: u64,
) -> Vec<ObjectGrid> {
    let build = |scale: f32| -> Vec<ObjectGrid> {
        fixed
            .iter()
            .enumerate()
            .map(|(o, g)| match mean_r.get(o).copied().flatten() {
                Some(r) if r > 0.0 => {
                    ObjectGrid::with_cell_width(g.min, g.max, cell_radii * r * scale)
                }
                _ => ObjectGrid::with_cell_width(g.min, g.max, f32::INFINITY),
            })
            .collect()
    };
    let cells = |gs: &[ObjectGrid]| gs.iter().map(|g| g.cell_count() as u64).sum::<u64>();
    let mut scale = 1.0f32;
    let mut grids = build(scale);
    for _ in 0..256 {
        let total = cells(&grids);
        if total <= cap {
            break;
        }
        scale *= ((total as f64 / cap as f64).cbrt() as f32).max(1.01);
        grids = build(scale);
    }
    grids
}

/// The grids `rung` gathers on, from the grids that follow R (`grids`, within `cap` cells):
/// for grid-adaptive and grid-packet, rows along each object's longest side (a plane's rows lie
/// in its plane) with each cell cut along the row into as many pieces as keep all cells within
/// `cap`, at most [`crate::grid::MAX_ROW_SPLIT`] — a sphere box's (or a packet's) rows are as
/// many as with cubic cells, the photons they hold fewer (the cut trims them to the box along
/// the row), and a wall flat in x no longer has rows of one cell. Both walk kernels/grid.h
/// `FOR_CELL_ROWS`, which follows the row axis. Other rungs' grids stay as they are
/// (stochastic-hash's walk and its GPU-model count read rows along x).
pub fn shape_rows_for(
    rung: crate::gather_method::GatherMethod,
    grids: Vec<ObjectGrid>,
    cap: u64,
) -> Vec<ObjectGrid> {
    use crate::gather_method::GatherMethod;
    if !matches!(rung, GatherMethod::GridAdaptive | GatherMethod::GridPacket) {
        return grids;
    }
    let cells: u64 = grids.iter().map(|g| g.cell_count() as u64).sum();
    let split = (cap / cells.max(1)).clamp(1, crate::grid::MAX_ROW_SPLIT as u64) as u32;
    grids
        .into_iter()
        .map(|g| {
            let axis = g.longest_axis();
            g.with_rows(axis, split)
        })
        .collect()
}

/// The grids `rung` (one that follows R) gathers on over `layout`, derived on the host from the
/// sites' radii as the device derives them from its reduction: [`group_radius_sums`],
/// [`mean_radius`] per object, then [`rung_grids`]. The GPU model and grid-packet's cost
/// (crate::packet) use it.
pub fn layout_grids_for(
    rung: crate::gather_method::GatherMethod,
    grids: &[ObjectGrid],
    layout: &WorkgroupLayout,
    sites: &[crate::HitpointSite],
    cell_radii: f32,
    photons: usize,
) -> Vec<ObjectGrid> {
    let radius: Vec<f32> = sites.iter().map(|s| s.radius).collect();
    let sums = group_radius_sums(layout, &radius);
    let objects: Vec<u32> = layout.groups.iter().map(|g| g.object).collect();
    let mean = mean_radius(&objects, &sums, grids.len());
    rung_grids(rung, grids, &mean, cell_radii, photons)
}

/// The grids `rung` (one that follows R) gathers on, from each object's mean radius `mean_r`
/// ([`mean_radius`]): [`follow_radius`] of the fixed `grids` with `rung`'s cells
/// ([`cell_radii_for`] of `cell_radii` mean radii), capped for `photons` stored ([`cell_cap`]),
/// then their rows shaped for `rung` ([`shape_rows_for`]). The backend calls it with the means of
/// its device reduction, [`layout_grids_for`] with the host's, so both derive the same grids.
pub fn rung_grids(
    rung: crate::gather_method::GatherMethod,
    grids: &[ObjectGrid],
    mean_r: &[Option<f32>],
    cell_radii: f32,
    photons: usize,
) -> Vec<ObjectGrid> {
    let cap = cell_cap(photons);
    let follow = follow_radius(grids, mean_r, cell_radii_for(rung, cell_radii), cap);
    shape_rows_for(rung, follow, cap)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wall_and_box() -> Vec<ObjectGrid> {
        vec![
            ObjectGrid::new([0.0; 3], [100.0, 100.0, 0.0], 10),
            ObjectGrid::new([0.0; 3], [10.0, 20.0, 10.0], 10),
            ObjectGrid::new([5.0; 3], [6.0; 3], 10),
        ]
    }

    #[test]
    fn cells_follow_each_objects_mean_radius() {
        let g = follow_radius(&wall_and_box(), &[Some(4.0), Some(0.5), None], 1.0, 1 << 20);
        assert_eq!((g[0].cell_width, g[0].dims), (4.0, [25, 25, 1]));
        assert_eq!((g[1].cell_width, g[1].dims), (0.5, [20, 40, 20]));
        // No hitpoints: one cell.
        assert_eq!(g[2].dims, [1, 1, 1]);
        let half = follow_radius(&wall_and_box(), &[Some(4.0), Some(0.5), None], 0.5, 1 << 20);
        assert_eq!(half[0].dims, [50, 50, 1]);
    }

    #[test]
    fn the_cap_widens_every_gathered_object_alike() {
        let mean = [Some(0.01), Some(0.01), None];
        let free = follow_radius(&wall_and_box(), &mean, 1.0, u64::MAX);
        let total = |gs: &[ObjectGrid]| gs.iter().map(|g| g.cell_count() as u64).sum::<u64>();
        assert!(total(&free) > 100_000, "{}", total(&free));
        let capped = follow_radius(&wall_and_box(), &mean, 1.0, 100_000);
        assert!(total(&capped) <= 100_000, "{}", total(&capped));
        assert!(
            total(&capped) > 50_000,
            "{}: widened more than needed",
            total(&capped)
        );
        assert_eq!(capped[0].cell_width, capped[1].cell_width);
    }

    /// grid-adaptive's and grid-packet's rows run along each object's longest side, cut as
    /// finely as the cap allows (at most MAX_ROW_SPLIT); the cells stay within the cap; other
    /// rungs keep rows along x.
    #[test]
    fn rows_follow_the_longest_side_within_the_cap() {
        use crate::gather_method::GatherMethod;
        let mean = [Some(4.0), Some(0.5), None];
        let g = follow_radius(&wall_and_box(), &mean, 1.0, 1 << 20);
        let total = |gs: &[ObjectGrid]| gs.iter().map(|g| g.cell_count() as u64).sum::<u64>();
        let before = total(&g); // 625 + 16000 + 1
        for other in [
            GatherMethod::GridThread,
            GatherMethod::StochasticHash,
            GatherMethod::Scatter,
        ] {
            assert_eq!(shape_rows_for(other, g.clone(), 1 << 20), g, "{other:?}");
        }
        let free = shape_rows_for(GatherMethod::GridPacket, g.clone(), 1 << 20);
        assert_eq!(
            shape_rows_for(GatherMethod::GridAdaptive, g.clone(), 1 << 20),
            free
        );
        // The wall (100 × 100 × 0): rows along x; the box (10 × 20 × 10): along y.
        assert_eq!((free[0].row_axis, free[1].row_axis), (0, 1));
        assert_eq!((free[0].dims, free[0].row_width), ([200, 25, 1], 0.5));
        assert_eq!((free[1].dims, free[1].row_width), ([20, 320, 20], 0.0625));
        let cap = 3 * before + 10;
        let capped = shape_rows_for(GatherMethod::GridPacket, g.clone(), cap);
        assert_eq!(capped[0].dims, [75, 25, 1], "cut in 3");
        assert!(total(&capped) <= cap, "{} cells", total(&capped));
        let tight = shape_rows_for(GatherMethod::GridPacket, g.clone(), before);
        assert_eq!(tight[1].dims, g[1].dims, "no cut fits: rows only turn");
        assert_eq!(tight[1].row_axis, 1);
    }

    #[test]
    fn sums_skip_fillers_and_means_weigh_by_hitpoints() {
        // Object 0: one full group of 4; object 1: one group of 2 and 2 fillers.
        let layout = WorkgroupLayout::from_groups(4, vec![(0, vec![0, 1, 2, 3]), (1, vec![4, 5])]);
        let r = [1.0, 2.0, 3.0, 6.0, 5.0, 7.0];
        let sums = group_radius_sums(&layout, &r);
        assert_eq!(sums, vec![(12.0, 4), (12.0, 2)]);
        let objects: Vec<u32> = layout.groups.iter().map(|g| g.object).collect();
        assert_eq!(
            mean_radius(&objects, &sums, 3),
            vec![Some(3.0), Some(6.0), None]
        );
    }

    #[test]
    fn cap_grows_with_photons() {
        assert_eq!(cell_cap(10), MIN_CELL_CAP);
        assert_eq!(cell_cap(1_000_000), 4_000_000);
    }
}
