//! Checkpoints of a progressive render: the whole hitpoint array (N, R², τ and the fixed eye-pass
//! data, as raw `bytemuck` bytes), the iteration done, the settings, seed and scene name, the
//! scene's fingerprint ([`SceneFingerprint`]), a format version and a checksum, so that
//! `ppmlab render --resume DIR` continues exactly where a render stopped, and
//! `--resume DIR --iterations N` extends a finished one. A checkpoint is *finished* when it holds
//! all the iterations its settings ask for ([`Checkpoint::is_finished`]); `ppmlab render` keeps
//! one at the end of every render (64 bytes per hitpoint, at most one hitpoint per pixel: at most
//! 133 MB at 1920×1080), so that a render can be extended.
//!
//! File layout of `checkpoint.bin` (little-endian):
//!
//! | bytes | field |
//! |-------|-------|
//! | 8     | magic `PPMLABCK` |
//! | 4     | format version ([`FORMAT_VERSION`]) |
//! | 4     | header length H |
//! | 8     | payload length P |
//! | 8     | FNV-1a 64 checksum of bytes 0..24 and of everything after byte 32 |
//! | H     | JSON header (`CheckpointHeader` in format.rs) |
//! | P     | the hitpoints, `size_of::<Hitpoint>()` bytes each |
//!
//! The byte layout and version live in `format.rs`, the checks a resume must pass in
//! `checks.rs`.
//!
//! Files are written atomically: to a temporary file in the same directory, synced, then renamed
//! over `checkpoint.bin`.

mod checks;
mod format;
#[cfg(test)]
mod tests;

pub use format::FORMAT_VERSION;

use crate::backend::IterationTimes;
use crate::fingerprint::SceneFingerprint;
use crate::settings::RenderSettings;
use crate::types::Hitpoint;
use anyhow::Context;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The file name of a checkpoint inside an output directory.
pub const FILE_NAME: &str = "checkpoint.bin";

/// The checkpoint path inside an output directory.
pub fn path_in(dir: &Path) -> PathBuf {
    dir.join(FILE_NAME)
}
/// The progressive state of a render after some iterations.
#[derive(Clone, Debug)]
pub struct Checkpoint {
    /// The settings of the render (what a resumed render continues with).
    pub settings: RenderSettings,
    /// The scene's name (as reported by the scene).
    pub scene_name: String,
    /// The backend that rendered it ("cpu", "opencl").
    pub backend: String,
    /// Iterations completed.
    pub iterations_done: u32,
    /// The initial radius R0.
    pub initial_radius: f32,
    /// The hitpoint state after `iterations_done` iterations, in eye-pass order.
    pub hitpoints: Vec<Hitpoint>,
    /// Stage times of the iterations done.
    pub series: Vec<IterationTimes>,
    /// Wall time spent so far (s), over all sessions.
    pub wall_s: f64,
    /// The fingerprint of the scene rendered.
    pub fingerprint: SceneFingerprint,
}

/// What a checkpoint file says about its render without reading its hitpoints
/// ([`Checkpoint::status`]).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Status {
    /// Iterations completed.
    pub iterations_done: u32,
    /// Iterations the render asks for.
    pub iterations: u32,
}

impl Status {
    /// True when the render holds all its iterations.
    pub fn is_finished(&self) -> bool {
        self.iterations_done >= self.iterations
    }
}
impl Checkpoint {
    /// True when the checkpoint holds all the iterations its settings ask for: the render is
    /// finished (and can only be extended, with more iterations).
    pub fn is_finished(&self) -> bool {
        self.iterations_done >= self.settings.iterations
    }

    /// Reads a checkpoint file.
    pub fn read(path: &Path) -> anyhow::Result<Checkpoint> {
        let origin = path.display().to_string();
        let bytes =
            std::fs::read(path).with_context(|| format!("{origin}: cannot read the checkpoint"))?;
        Self::from_bytes(&bytes, &origin)
    }

    /// Writes the checkpoint atomically to `path` (temporary file in the same directory, synced,
    /// renamed over `path`).
    pub fn write(&self, path: &Path) -> anyhow::Result<()> {
        let bytes = self.to_bytes()?;
        let dir = path
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| FILE_NAME.into());
        let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
        let result = (|| -> std::io::Result<()> {
            let mut f = std::fs::File::create(&tmp)?;
            f.write_all(&bytes)?;
            f.sync_all()?;
            drop(f);
            std::fs::rename(&tmp, path)
        })();
        if result.is_err() {
            let _ = std::fs::remove_file(&tmp);
        }
        result.with_context(|| format!("{}: cannot write the checkpoint", path.display()))
    }
}
