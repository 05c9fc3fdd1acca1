//! The interface both backends implement; the render loop in `render.rs` drives it.

use crate::cpu::eye::EyePass;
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
}

/// A PPM backend: the CPU reference or OpenCL.
pub trait Backend {
    /// Backend name ("cpu", "opencl").
    fn name(&self) -> &str;
    /// Device description.
    fn device(&self) -> String;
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
}
