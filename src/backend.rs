//! The interface both backends implement; the render loop in `render.rs` drives it, and the
//! benchmarks time gathers on a frozen state through it.

use crate::pipeline::EyePass;
use crate::pipeline::Gathered;
use crate::pipeline::{FreezeTimes, GatherState, TestCounts};
use crate::types::Hitpoint;
use ppmlab_clustering::WorkgroupLayout;

/// Milliseconds spent in each stage of one iteration.
#[derive(Clone, Copy, Debug, Default, serde::Serialize)]
pub struct IterationTimes {
    /// Photon tracing.
    pub photon_ms: f64,
    /// Photon sort by object and grid build.
    pub sort_ms: f64,
    /// Gather and progressive update.
    pub gather_ms: f64,
    /// Photons stored this iteration.
    pub photons_stored: u64,
    /// The gather's device counters (OpenCL with `--count-tests`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub counts: Option<TestCounts>,
}

/// What a backend actually ran, where it differs from what was asked: recorded in stats.json
/// and results.csv instead of the settings it could not honour.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Effective {
    /// The gather that ran: a rung name, or "kd-tree" for the CPU backend.
    pub gather: String,
    /// The distance arithmetic: "builtin", "manual", or "f32 squared" (CPU).
    pub distance: String,
    /// Whether the gather counted its tests.
    pub count_tests: bool,
    /// Grid division factor the grids were built with (after the clamp to 1..=1024).
    pub grid_divisions: u32,
    /// Whether the gather's work depends on the workgroup layout.
    pub layout_used: bool,
}

/// A PPM backend: the CPU reference or OpenCL.
pub trait Backend {
    /// Backend name ("cpu", "opencl").
    fn name(&self) -> &str;
    /// Device description.
    fn device(&self) -> String;
    /// What this backend runs for the settings it was made with.
    fn effective(&self) -> Effective;
    /// The eye pass over all pixels (hitpoints pixel-major) and its time in ms.
    fn eye_pass(&mut self) -> anyhow::Result<(EyePass, f64)>;
    /// Takes the real hitpoints (with their initial radius set) and the workgroup layout.
    fn prepare(&mut self, hitpoints: &[Hitpoint], layout: &WorkgroupLayout) -> anyhow::Result<()>;
    /// One progressive iteration (photon pass, sort, gather with update of N, R, τ).
    fn iterate(&mut self, iteration: u32) -> anyhow::Result<IterationTimes>;
    /// The current hitpoint state, in the order given to `prepare`.
    fn hitpoints(&mut self) -> anyhow::Result<Vec<Hitpoint>>;
    /// Synthesis (paper eq. 4): radiance per real hitpoint after `emitted` paths, and its ms.
    fn synthesize(&mut self, emitted: u64) -> anyhow::Result<(Vec<[f32; 3]>, f64)>;
    /// Device memory allocated in bytes (0 for the CPU).
    fn device_memory(&self) -> u64 {
        0
    }
    /// Device bytes of the photon, sort and sort-range buffers per photon stored by the last
    /// photon pass (OpenCL; None on the CPU or before a pass stored any).
    fn photon_bytes_per_stored(&self) -> Option<f64> {
        None
    }
    /// Loads a frozen gather state: its hitpoints in `layout` (as `prepare`), and the photons of
    /// its iteration traced and sorted (or put in kd-trees) once.
    fn freeze(
        &mut self,
        state: &GatherState,
        layout: &WorkgroupLayout,
    ) -> anyhow::Result<FreezeTimes>;
    /// One gather with the progressive update on the frozen state, timed alone (device time on
    /// OpenCL, wall time on the CPU), after which the state is as it was: neither R shrinks nor
    /// are photons traced. Returns the gather's milliseconds.
    fn gather_frozen(&mut self) -> anyhow::Result<f64>;
    /// (M, Φ) per hitpoint of the frozen state, in the order of its hitpoints.
    fn frozen_result(&mut self) -> anyhow::Result<Vec<Gathered>>;
    /// The counters of the last gather (OpenCL with `count_tests`; None elsewhere).
    fn last_counts(&self) -> Option<TestCounts> {
        None
    }
}
