//! What the layout predicts for a run's last gather (the one cost model,
//! `ppmlab_clustering::gpu_model`), written into its row beside what the device counted.

use super::results::Row;
use crate::pipeline::{object_grids, sites};
use crate::render::RenderOutput;
use crate::scene::Scene;
use crate::settings::RenderSettings;
use ppmlab_clustering::gpu_model::{predicted_grid_tests, predicted_grid_tests_sparse};
use ppmlab_clustering::{ideal_tests_per_hitpoint, ObjectGrid, PhotonSite};
use std::sync::Arc;

/// The most summed-volume-table cells (over all objects) the predicted-test count may
/// allocate (8 bytes each); beyond it (very large n on solid objects) the column is omitted.
const MAX_TABLE_CELLS: f64 = 1e7;

/// Cells searched by the ideal count (Σ over hitpoints of the cells of its own sphere's box)
/// beyond which it is omitted.
const MAX_IDEAL_WORK: f64 = 6e7;

/// What the layout predicts for the render's last gather, on the radii that gather read
/// (`RenderOutput::last_gather_input`; the final radii when the render did not keep them) and
/// the last iteration's photons, re-traced on the CPU (the same counter-based streams both
/// backends use): the predicted tests always, and the ideal where the device did not count it
/// and the brute force is cheap.
pub(super) fn predict(scene: &Arc<Scene>, s: &RenderSettings, out: &RenderOutput, row: &mut Row) {
    let st = &out.stats;
    let grids = object_grids(scene, s.grid_divisions);
    let table_cells: f64 = grids
        .iter()
        .map(|g| g.dims.iter().map(|&d| d as f64 + 1.0).product::<f64>())
        .sum();
    let photons = crate::cpu::photon::photon_pass(scene, s.seed, st.iterations_done - 1, s.photons);
    let ps: Vec<PhotonSite> = photons.iter().map(|ph| ph.site()).collect();
    let site_list = sites(out.last_gather_input.as_deref().unwrap_or(&out.hitpoints));
    if table_cells <= MAX_TABLE_CELLS {
        row.predicted_tests_per_hitpoint =
            Some(predicted_grid_tests(&out.layout, &site_list, &grids, &ps));
    } else {
        match predicted_grid_tests_sparse(&out.layout, &site_list, &grids, &ps) {
            Some(p) => row.predicted_tests_per_hitpoint = Some(p),
            None => push_warning(
                row,
                &format!(
                    "predicted tests omitted: too large to count ({:.0}M grid cells)",
                    table_cells / 1e6
                ),
            ),
        }
    }
    // The ideal is a brute force over each hitpoint's own cells: only where that is cheap.
    if row.ideal_tests_per_hitpoint.is_none() {
        let own_cells: f64 = site_list
            .iter()
            .map(|h| {
                let g = &grids[h.object as usize];
                let (lo, hi) = g.cell_range(h.position, h.radius);
                ObjectGrid::range_len(lo, hi) as f64
            })
            .sum();
        if own_cells <= MAX_IDEAL_WORK {
            row.ideal_tests_per_hitpoint = Some(ideal_tests_per_hitpoint(
                &out.layout,
                &site_list,
                &grids,
                &ps,
            ));
        } else {
            push_warning(
                row,
                &format!(
                    "ideal tests omitted: {:.0}M cells to search",
                    own_cells / 1e6
                ),
            );
        }
    }
}

pub(super) fn push_warning(row: &mut Row, w: &str) {
    if !row.warnings.is_empty() {
        row.warnings.push_str("; ");
    }
    row.warnings.push_str(w);
}
