//! The OpenCL backend (placeholder until the pipeline lands).

use crate::backend::{Backend, IterationTimes};
use crate::cpu::eye::EyeSample;
use crate::scene::Scene;
use crate::settings::RenderSettings;
use crate::types::Hitpoint;
use ppmlab_clustering::WorkgroupLayout;
use std::sync::Arc;

/// True when an OpenCL platform with at least one device is present.
pub fn device_available() -> bool {
    false
}

/// The OpenCL backend.
pub struct OpenClBackend;

const MISSING: &str = "the OpenCL backend is not built yet; use --backend cpu";

impl OpenClBackend {
    /// Creates the backend.
    pub fn new(_scene: Arc<Scene>, _s: &RenderSettings) -> anyhow::Result<Self> {
        anyhow::bail!(MISSING)
    }
}

impl Backend for OpenClBackend {
    fn name(&self) -> &str {
        "opencl"
    }
    fn device(&self) -> String {
        String::new()
    }
    fn eye_pass(&mut self) -> anyhow::Result<(Vec<EyeSample>, f64)> {
        anyhow::bail!(MISSING)
    }
    fn prepare(&mut self, _h: &[Hitpoint], _l: &WorkgroupLayout) -> anyhow::Result<()> {
        anyhow::bail!(MISSING)
    }
    fn iterate(&mut self, _i: u32) -> anyhow::Result<IterationTimes> {
        anyhow::bail!(MISSING)
    }
    fn hitpoints(&mut self) -> anyhow::Result<Vec<Hitpoint>> {
        anyhow::bail!(MISSING)
    }
    fn synthesize(&mut self, _e: u64) -> anyhow::Result<(Vec<[f32; 3]>, f64)> {
        anyhow::bail!(MISSING)
    }
}
