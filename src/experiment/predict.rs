//! What the layout predicts for a run's last gather (the one cost model,
//! `ppmlab_clustering::gpu_model`), written into its row beside what the device counted, and
//! what the GPU model predicts for the run's rung on every profile, in long form
//! (DIR/predictions.csv: run key, profile, counters, predicted ms — a user's profile adds
//! rows, not columns).

use super::results::Row;
use crate::pipeline::{object_grids, sites};
use crate::render::RenderOutput;
use crate::scene::Scene;
use crate::settings::RenderSettings;
use ppmlab_clustering::gpu_model::{predicted_grid_tests, predicted_grid_tests_sparse};
use ppmlab_clustering::gpu_model::{predicted_ms, GpuProfile, Model, StateView};
use ppmlab_clustering::{ideal_tests_per_hitpoint, ObjectGrid, PhotonSite};
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::sync::Arc;

/// One run × profile of DIR/predictions.csv.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct PredictionRow {
    /// The run's key (results.csv `key`).
    pub key: String,
    /// Profile name.
    pub profile: String,
    /// The rung counted (the run's gather setting).
    pub rung: String,
    /// SIMD width S of the profile.
    pub simd: u64,
    /// Slots launched (fillers included).
    pub slots: u64,
    /// Real hitpoints.
    pub real: u64,
    /// Distance tests of real lanes.
    pub tests: u64,
    /// Lane-slots issued to the inner loop.
    pub issued_lane_slots: u64,
    /// tests / issued lane-slots.
    pub simd_efficiency: f64,
    /// Photons staged through local memory, summed over workgroups.
    pub staged: u64,
    /// Barriers, summed over workgroups.
    pub barriers: u64,
    /// Distinct 32-byte global-memory segments, all loads.
    pub seg32: u64,
    /// The model's predicted gather ms.
    pub predicted_ms: f64,
}

/// DIR/predictions.csv.
pub fn predictions_path(dir: &Path) -> std::path::PathBuf {
    dir.join("predictions.csv")
}

/// The rows of DIR/predictions.csv (empty when absent); a run measured twice (resumed after a
/// failure) keeps its last rows.
pub fn read_predictions(dir: &Path) -> Vec<PredictionRow> {
    let rows: Vec<PredictionRow> = super::results::read_csv(&predictions_path(dir))
        .map(|r| r.0)
        .unwrap_or_default();
    let mut last = std::collections::HashMap::new();
    for (i, r) in rows.iter().enumerate() {
        last.insert((r.key.clone(), r.profile.clone()), i);
    }
    let mut keep: Vec<usize> = last.into_values().collect();
    keep.sort_unstable();
    keep.into_iter().map(|i| rows[i].clone()).collect()
}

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
pub(super) fn predict(
    scene: &Arc<Scene>,
    s: &RenderSettings,
    out: &RenderOutput,
    row: &mut Row,
    dir: &Path,
) {
    let st = &out.stats;
    let grids = object_grids(scene, s.grid_divisions);
    let table_cells: f64 = grids
        .iter()
        .map(|g| g.dims.iter().map(|&d| d as f64 + 1.0).product::<f64>())
        .sum();
    let photons = crate::cpu::photon::photon_pass(scene, s.seed, st.iterations_done - 1, s.photons);
    let ps: Vec<PhotonSite> = photons.iter().map(|ph| ph.site()).collect();
    let gathered = out.last_gather_input.as_deref().unwrap_or(&out.hitpoints);
    let site_list = sites(gathered);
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
    if s.gather == crate::gather_method::GatherMethod::GridPacket {
        let real = site_list.len().max(1) as f64;
        let r = ppmlab_clustering::adaptive_grid::cell_radii_for(s.gather, s.cell_radii);
        let t = ppmlab_clustering::packet::work_following_r(
            &out.layout,
            &site_list,
            &grids,
            &ps,
            r,
            ppmlab_clustering::packet::PacketShape::new(s.packet_lanes, s.packet_box),
        );
        row.predicted_packet_tests_per_hitpoint = Some(t.tests as f64 / real);
        row.predicted_packet_lane_tests_per_hitpoint = Some(t.lane_tests as f64 / real);
    }
    // The ideal is a brute force over each hitpoint's own cells: only where that is cheap.
    let own_cells: f64 = site_list
        .iter()
        .map(|h| {
            let g = &grids[h.object as usize];
            let (lo, hi) = g.cell_range(h.position, h.radius);
            ObjectGrid::range_len(lo, hi) as f64
        })
        .sum();
    if own_cells <= MAX_IDEAL_WORK {
        let radius2: Vec<f32> = gathered.iter().map(|h| h.pos_r2[3]).collect();
        let state = StateView {
            sites: &site_list,
            radius2: &radius2,
            photons: &ps,
            grids: &grids,
        };
        if let Err(e) = model_predictions(state, s, out, &row.key.clone(), dir) {
            push_warning(row, &format!("GPU model predictions omitted: {e}"));
        }
    } else {
        push_warning(
            row,
            &format!(
                "GPU model predictions omitted: {:.0}M cells to search",
                own_cells / 1e6
            ),
        );
    }
    if row.ideal_tests_per_hitpoint.is_none() {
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

/// Counts the run's rung over its layout on `state` once per SIMD width and appends one row
/// per shipped profile (profiles/*.toml) to DIR/predictions.csv.
fn model_predictions(
    state: StateView,
    s: &RenderSettings,
    out: &RenderOutput,
    key: &str,
    dir: &Path,
) -> anyhow::Result<()> {
    let dirs = crate::cli::gpu_model::profile_dirs(None);
    let profiles: Vec<GpuProfile> = GpuProfile::names(&dirs)
        .iter()
        .filter_map(|n| GpuProfile::find(n, &dirs).ok())
        .collect();
    let model = Model::new(state)?;
    let manual = s.distance == crate::gather_method::DistanceMode::Manual;
    let rung = s.gather;
    let mut counted = std::collections::BTreeMap::new();
    for p in &profiles {
        let simd = p.compute.simd_width as usize;
        if let std::collections::btree_map::Entry::Vacant(e) = counted.entry(simd) {
            e.insert(model.count(rung, &out.layout, simd)?);
        }
        let c = &counted[&simd];
        let r = PredictionRow {
            key: key.to_string(),
            profile: p.name.clone(),
            rung: rung.name().to_string(),
            simd: simd as u64,
            slots: c.slots,
            real: c.real,
            tests: c.tests,
            issued_lane_slots: c.issued_lane_slots,
            simd_efficiency: c.simd_efficiency(),
            staged: c.staged,
            barriers: c.barriers,
            seg32: c.memory.total().seg32,
            predicted_ms: predicted_ms(c, rung, manual, p)?,
        };
        super::results::append_csv(&predictions_path(dir), &r)?;
    }
    Ok(())
}

pub(super) fn push_warning(row: &mut Row, w: &str) {
    if !row.warnings.is_empty() {
        row.warnings.push_str("; ");
    }
    row.warnings.push_str(w);
}
