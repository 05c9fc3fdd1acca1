//! stats.json: every setting, the backend and device, counts, per-stage medians and series.

use crate::backend::{Effective, IterationTimes};
use crate::pipeline::CountSummary;
use crate::settings::RenderSettings;
use ppmlab_clustering::LayoutStats;
use serde::Serialize;

/// Smallest and largest value of a series of positive figures ((∞, 0) for an empty one).
pub fn min_max(v: &[f64]) -> (f64, f64) {
    v.iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)))
}

/// Median of a series (0 for an empty one).
pub fn median(v: &[f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    let mut s = v.to_vec();
    s.sort_by(|a, b| a.total_cmp(b));
    let n = s.len();
    if n % 2 == 1 {
        s[n / 2]
    } else {
        0.5 * (s[n / 2 - 1] + s[n / 2])
    }
}

/// Median milliseconds per stage.
#[derive(Clone, Debug, Default, Serialize)]
pub struct StageMedians {
    /// Eye pass (once).
    pub eye_ms: f64,
    /// Photon pass per iteration.
    pub photon_ms: f64,
    /// Photon sort and grid build per iteration.
    pub sort_ms: f64,
    /// Gather and update per iteration.
    pub gather_ms: f64,
    /// Synthesis.
    pub synthesis_ms: f64,
}

/// Everything a render reports.
#[derive(Clone, Debug, Serialize)]
pub struct RenderStats {
    /// ppmlab version and commit.
    pub version: String,
    /// The settings used.
    pub settings: RenderSettings,
    /// Scene name.
    pub scene_name: String,
    /// Backend name.
    pub backend: String,
    /// Device description.
    pub device: String,
    /// Pixels.
    pub pixels: u64,
    /// Real hitpoints.
    pub hitpoints: u64,
    /// Initial radius used.
    pub initial_radius: f32,
    /// Iterations completed.
    pub iterations_done: u32,
    /// Photon paths emitted in total.
    pub photons_emitted: u64,
    /// Photons stored in total.
    pub photons_stored: u64,
    /// Per-stage medians.
    pub median: StageMedians,
    /// What ran where the backend could not honour a setting (the CPU backend's gather is the
    /// kd-tree whatever --gather says; the grid division factor after its clamp).
    pub effective: Effective,
    /// Device counters with `--count-tests` on OpenCL: tests, staged photons and the ideal per
    /// real hitpoint and iteration (last iteration and mean over iterations); per-iteration
    /// sums are in `series[].counts`.
    pub counts: Option<CountSummary>,
    /// Per-iteration stage times.
    pub series: Vec<IterationTimes>,
    /// The workgroup layout's statistics.
    pub layout: Option<LayoutStats>,
    /// Partitioner parameters.
    pub partitioner_params: serde_json::Value,
    /// Device memory allocated (bytes).
    pub device_memory_bytes: u64,
    /// Device bytes of the photon, sort and sort-range buffers per photon stored by the last
    /// photon pass (OpenCL; null on the CPU backend).
    pub photon_bytes_per_stored: Option<f64>,
    /// Peak resident memory of the process (bytes), from /proc/self/status.
    pub peak_resident_bytes: u64,
    /// Wall time of the whole render (s).
    pub wall_s: f64,
    /// Warnings.
    pub warnings: Vec<String>,
}

/// The process's peak resident set size (VmHWM), or 0 where unknown.
pub fn peak_resident_bytes() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1)?.parse::<u64>().ok())
        })
        .map(|kb| kb * 1024)
        .unwrap_or(0)
}

/// "ppmlab VERSION (COMMIT)".
pub fn version_string() -> String {
    format!(
        "ppmlab {} ({})",
        env!("CARGO_PKG_VERSION"),
        option_env!("PPMLAB_COMMIT").unwrap_or("unknown commit")
    )
}
