//! Render settings: every knob of a render, validated with messages that name the flag.

use crate::gather_method::{DistanceMode, GatherMethod};
use serde::{Deserialize, Serialize};

/// Which backend renders.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum BackendKind {
    /// OpenCL when a platform with a device exists, else the CPU.
    #[serde(rename = "auto")]
    Auto,
    /// The CPU reference.
    #[serde(rename = "cpu")]
    Cpu,
    /// OpenCL.
    #[serde(rename = "opencl")]
    OpenCl,
}

impl BackendKind {
    /// Parses "auto", "cpu" or "opencl".
    pub fn parse(s: &str) -> Result<Self, String> {
        match s {
            "auto" => Ok(Self::Auto),
            "cpu" => Ok(Self::Cpu),
            "opencl" => Ok(Self::OpenCl),
            _ => Err(format!(
                "unknown backend '{s}'; expected one of: auto, cpu, opencl"
            )),
        }
    }
    /// The command-line name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Auto => "auto",
            Self::Cpu => "cpu",
            Self::OpenCl => "opencl",
        }
    }
}

impl std::fmt::Display for BackendKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Everything that defines a render: the one settings type, with the one set of defaults
/// ([`Default`]). The command line takes its flags' defaults from here, a checkpoint and an
/// experiment plan embed it, and the CSV row converts from it (`Row::for_run`). Missing fields
/// deserialise to their defaults; unknown ones are refused.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RenderSettings {
    /// Scene: built-in name or path.
    pub scene: String,
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// Photon paths emitted per iteration.
    pub photons: u32,
    /// Iterations.
    pub iterations: u32,
    /// PPM's α (paper eqs. 2–3).
    pub alpha: f32,
    /// Initial radius; None = automatic.
    pub radius: Option<f32>,
    /// Random seed.
    pub seed: u32,
    /// Backend.
    pub backend: BackendKind,
    /// OpenCL device index (over all platforms).
    pub device: usize,
    /// Gather variant (OpenCL).
    pub gather: GatherMethod,
    /// Distance computation (OpenCL).
    pub distance: DistanceMode,
    /// Partitioner name.
    pub partitioner: String,
    /// Workgroup size W.
    pub workgroup: usize,
    /// Grid division factor n (cell width = longest side / n).
    pub grid_divisions: u32,
    /// Iterations at which snapshots are written.
    pub snapshots: Vec<u32>,
    /// Write a checkpoint every K iterations.
    pub checkpoint_every: Option<u32>,
    /// Count distance tests on the device (slower; for work-efficiency figures).
    pub count_tests: bool,
}

impl Default for RenderSettings {
    fn default() -> Self {
        RenderSettings {
            scene: "cornell".into(),
            width: 320,
            height: 280,
            photons: 100_000,
            iterations: 64,
            alpha: 0.7,
            radius: None,
            seed: 1,
            backend: BackendKind::Auto,
            device: 0,
            gather: GatherMethod::GridThread,
            distance: DistanceMode::Manual,
            partitioner: "hilbert".into(),
            workgroup: 64,
            grid_divisions: 40,
            snapshots: Vec::new(),
            checkpoint_every: None,
            count_tests: false,
        }
    }
}

/// Bytes per pixel the renderer needs at most (hitpoint, eye sample, image, layout slot, sites).
pub const BYTES_PER_PIXEL: u64 = 80 + 112 + 12 + 8 + 24 + 64;
/// The most host memory a render may plan for before it is refused.
pub const MAX_RENDER_BYTES: u64 = 16 << 30;

impl RenderSettings {
    /// Checks every value, naming the flag and what was expected.
    pub fn validate(&self) -> Result<(), String> {
        if self.width == 0 || self.height == 0 {
            return Err(format!(
                "--width and --height must be at least 1, got {}×{}",
                self.width, self.height
            ));
        }
        // u128: width × height × bytes cannot overflow (u32::MAX² × 300 < 2^128).
        let need = self.width as u128 * self.height as u128 * BYTES_PER_PIXEL as u128;
        if need > MAX_RENDER_BYTES as u128 {
            return Err(format!(
                "--width {} --height {} would need about {:.1} GiB for hitpoints and images, above the {} GiB limit; expected a smaller image",
                self.width,
                self.height,
                need as f64 / (1u64 << 30) as f64,
                MAX_RENDER_BYTES >> 30
            ));
        }
        if self.photons == 0 {
            return Err("--photons must be at least 1".into());
        }
        if self.iterations == 0 {
            return Err("--iterations must be at least 1".into());
        }
        if !(self.alpha > 0.0 && self.alpha <= 1.0) {
            return Err(format!("--alpha must lie in (0, 1], got {}", self.alpha));
        }
        if let Some(r) = self.radius {
            if !(r > 0.0 && r.is_finite()) {
                return Err(format!(
                    "--radius must be a positive finite number, got {r}"
                ));
            }
        }
        if self.workgroup == 0 || !self.workgroup.is_power_of_two() {
            return Err(format!(
                "--workgroup must be a power of two (1, 2, 4, … 1024), got {}",
                self.workgroup
            ));
        }
        if self.grid_divisions == 0 {
            return Err("--grid-divisions must be at least 1".into());
        }
        if let Some(0) = self.checkpoint_every {
            return Err("--checkpoint-every must be at least 1".into());
        }
        if let Some(&bad) = self
            .snapshots
            .iter()
            .find(|&&k| k == 0 || k > self.iterations)
        {
            return Err(format!(
                "--snapshots {bad}: snapshot iterations must lie in 1..={} (the iterations)",
                self.iterations
            ));
        }
        Ok(())
    }
}
