//! results.csv (one row per run, typed columns with units in their names), snapshots.csv
//! (error at checkpoints) and results.json.

use crate::settings::RenderSettings;
use anyhow::Context;
use serde::{Deserialize, Serialize};
use std::fs::OpenOptions;
use std::path::Path;

/// One finished (or failed) run.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct Row {
    /// Stable key of the parameters.
    pub key: String,
    /// Groups containing the run, joined by '+'.
    pub groups: String,
    /// "ok" or "failed".
    pub status: String,
    /// Error text of a failed run.
    pub error: String,
    /// Scene as written in the spec.
    pub scene: String,
    /// Image width (px).
    pub width: u32,
    /// Image height (px).
    pub height: u32,
    /// Photon paths per iteration.
    pub photons: u32,
    /// Iterations asked for.
    pub iterations: u32,
    /// Requested backend.
    pub backend: String,
    /// Backend that ran.
    pub backend_used: String,
    /// Device description.
    pub device: String,
    /// Gather variant asked for.
    pub gather: String,
    /// Gather that ran: the rung, or "kd-tree" on the CPU backend.
    pub gather_used: String,
    /// Distance mode asked for.
    pub distance: String,
    /// Distance arithmetic that ran ("f32 squared" on the CPU backend).
    pub distance_used: String,
    /// Partitioner.
    pub partitioner: String,
    /// Workgroup size W.
    pub workgroup: usize,
    /// Grid division factor n asked for.
    pub grid_divisions: u32,
    /// grid-packet's packet box (`--packet-box`).
    #[serde(default)]
    pub packet_box: bool,
    /// Grid division factor the grids used (after the clamp to 1..=1024).
    pub grid_divisions_used: Option<u32>,
    /// α.
    pub alpha: f32,
    /// Seed.
    pub seed: u32,
    /// Repetition index.
    pub repetition: u32,
    /// Initial radius used (scene units).
    pub initial_radius: Option<f32>,
    /// Real hitpoints.
    pub hitpoints: Option<u64>,
    /// Filler slots / all slots.
    pub filler_ratio: Option<f64>,
    /// Workgroups in the layout.
    pub workgroups: Option<u64>,
    /// Layout build time (ms).
    pub build_ms: Option<f64>,
    /// Grid cells scanned per real hitpoint.
    pub mean_cells_per_hitpoint: Option<f64>,
    /// Predicted distance tests per real hitpoint (last iteration's photons).
    pub predicted_tests_per_hitpoint: Option<f64>,
    /// grid-packet rows: the distance tests per real hitpoint its packets' boxes imply on the
    /// grids that follow R (ppmlab_clustering::packet), for the last gather.
    pub predicted_packet_tests_per_hitpoint: Option<f64>,
    /// grid-packet rows: the lane tests its packets issue per real hitpoint, fillers' lanes
    /// included (ppmlab_clustering::packet::PacketWork).
    pub predicted_packet_lane_tests_per_hitpoint: Option<f64>,
    /// Photons within a hitpoint's own radius (the least work any gather must do).
    pub ideal_tests_per_hitpoint: Option<f64>,
    /// Distance tests per real hitpoint counted by the device, where the backend reports them.
    pub measured_tests_per_hitpoint: Option<f64>,
    /// Photons staged through local memory per workgroup × W, per real hitpoint, counted by the
    /// device: what `predicted_tests_per_hitpoint` models (local-memory rungs only).
    pub staged_tests_per_hitpoint: Option<f64>,
    /// Eye pass (ms).
    pub eye_ms: Option<f64>,
    /// Median photon pass per iteration (ms).
    pub photon_ms: Option<f64>,
    /// Median photon sort and grid build per iteration (ms).
    pub sort_ms: Option<f64>,
    /// Median gather per iteration (ms).
    pub gather_ms: Option<f64>,
    /// Synthesis (ms).
    pub synthesis_ms: Option<f64>,
    /// Wall time of the render (s).
    pub wall_s: Option<f64>,
    /// Iterations completed.
    pub iterations_done: Option<u32>,
    /// Photons stored over all iterations.
    pub photons_stored: Option<u64>,
    /// Device memory allocated (bytes).
    pub device_memory_bytes: Option<u64>,
    /// Peak resident memory during the run (bytes).
    pub peak_rss_bytes: Option<u64>,
    /// Reference samples per pixel (0 = no reference).
    pub reference_spp: u32,
    /// RMSE against the reference (radiance units).
    pub rmse: Option<f64>,
    /// RMSE with the reference's own noise removed: √max(MSE − mean reference variance, 0).
    pub corrected_rmse: Option<f64>,
    /// The reference's own noise: √(mean variance of its pixels' means).
    pub reference_noise_rmse: Option<f64>,
    /// RMSE / RMS of the reference.
    pub relative_rmse: Option<f64>,
    /// |mean luminance − reference's| / reference's.
    pub mean_relative_luminance_difference: Option<f64>,
    /// Warnings of the render, joined by "; ".
    pub warnings: String,
    /// ppmlab version and commit that produced the row.
    pub version: String,
}

impl Row {
    /// The row of a run with these settings (the flat columns the csv crate can write: it
    /// cannot write nested structs or lists), everything measured still empty.
    pub fn for_run(s: &RenderSettings, repetition: u32, reference_spp: u32) -> Row {
        Row {
            scene: s.scene.clone(),
            width: s.width,
            height: s.height,
            photons: s.photons,
            iterations: s.iterations,
            backend: s.backend.name().into(),
            gather: s.gather.name().into(),
            distance: s.distance.name().into(),
            partitioner: s.partitioner.clone(),
            workgroup: s.workgroup,
            grid_divisions: s.grid_divisions,
            packet_box: s.packet_box,
            alpha: s.alpha,
            seed: s.seed,
            repetition,
            reference_spp,
            ..Default::default()
        }
    }

    /// True for a successful run.
    pub fn ok(&self) -> bool {
        self.status == "ok"
    }
    /// True when the run belongs to group `label`, or to a sub-group `label:…`.
    pub fn in_group(&self, label: &str) -> bool {
        self.groups.split('+').any(|g| {
            g == label
                || g.strip_prefix(label)
                    .is_some_and(|rest| rest.starts_with(':'))
        })
    }
}

/// Error of one run at one checkpoint.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct SnapshotRow {
    /// Key of the run.
    pub key: String,
    /// Iterations done at the checkpoint.
    pub iteration: u32,
    /// Photon paths emitted so far.
    pub photons_emitted: u64,
    /// Render time up to the checkpoint (s): eye pass, layout and the iterations so far.
    pub time_s: f64,
    /// RMSE against the reference.
    pub rmse: f64,
    /// RMSE with the reference's own noise removed (√max(MSE − mean reference variance, 0)).
    pub corrected_rmse: Option<f64>,
    /// Relative RMSE.
    pub relative_rmse: f64,
    /// Mean relative luminance difference.
    pub mean_relative_luminance_difference: f64,
}

/// Reads a CSV of `T`; malformed rows are dropped and counted, and so is a last line without
/// its line end: every row is written whole with its '\n' ([`append_csv`]), so a missing one
/// means the write was cut (an interruption), even where the cut fell inside the last column and
/// the line still parses. A missing file reads as empty.
pub fn read_csv<T: for<'de> Deserialize<'de>>(path: &Path) -> anyhow::Result<(Vec<T>, usize)> {
    if !path.exists() {
        return Ok((Vec::new(), 0));
    }
    let bytes = std::fs::read(path).with_context(|| format!("{}: cannot read", path.display()))?;
    let (whole, cut) = match bytes.iter().rposition(|&b| b == b'\n') {
        _ if bytes.is_empty() => (&bytes[..], 0),
        Some(i) if i + 1 == bytes.len() => (&bytes[..], 0),
        // A cut header (no line end at all) reads as an empty file.
        None => (&bytes[..0], 0),
        Some(i) => (&bytes[..=i], 1),
    };
    let mut r = csv::ReaderBuilder::new().flexible(true).from_reader(whole);
    let (mut rows, mut bad) = (Vec::new(), cut);
    for rec in r.deserialize() {
        match rec {
            Ok(v) => rows.push(v),
            Err(_) => bad += 1,
        }
    }
    Ok((rows, bad))
}

/// Rewrites a CSV with exactly `rows` (header included).
pub fn write_csv<T: Serialize>(path: &Path, rows: &[T]) -> anyhow::Result<()> {
    let tmp = path.with_extension("csv.tmp");
    {
        let mut w = csv::Writer::from_path(&tmp)
            .with_context(|| format!("{}: cannot write", tmp.display()))?;
        for r in rows {
            w.serialize(r)?;
        }
        w.flush()?;
    }
    std::fs::rename(&tmp, path).with_context(|| format!("{}: cannot write", path.display()))
}

/// Appends one row to a CSV (writing the header when the file is new or empty) and flushes.
pub fn append_csv<T: Serialize>(path: &Path, row: &T) -> anyhow::Result<()> {
    let fresh = std::fs::metadata(path)
        .map(|m| m.len() == 0)
        .unwrap_or(true);
    let f = OpenOptions::new()
        .create(true)
        .append(true)
        .open(path)
        .with_context(|| format!("{}: cannot append", path.display()))?;
    let mut w = csv::WriterBuilder::new().has_headers(fresh).from_writer(f);
    w.serialize(row)?;
    w.flush()?;
    w.into_inner()
        .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?
        .sync_data()
        .ok();
    Ok(())
}

/// The CSV header of `T` (results.csv: `Row`, snapshots.csv: `SnapshotRow`).
pub fn csv_header<T: Serialize + Default>() -> Vec<String> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.serialize(T::default()).ok();
    let bytes = w.into_inner().unwrap_or_default();
    String::from_utf8_lossy(&bytes)
        .lines()
        .next()
        .unwrap_or("")
        .split(',')
        .map(String::from)
        .collect()
}
