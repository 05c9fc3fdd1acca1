//! Checkpoints of a progressive render: the whole hitpoint array (N, R², τ and the fixed eye-pass
//! data, as raw `bytemuck` bytes), the iteration done, the settings, seed and scene name, the
//! scene's fingerprint ([`SceneFingerprint`]), a format version and a checksum, so that
//! `ppmlab render --resume DIR` continues exactly where a render stopped, and
//! `--resume DIR --iterations N` extends a finished one. A checkpoint is *finished* when it holds
//! all the iterations its settings ask for ([`Checkpoint::is_finished`]); `ppmlab render` keeps
//! one at the end of every render (80 bytes per hitpoint), so that a render can be extended.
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
//! | H     | JSON header ([`CheckpointHeader`]) |
//! | P     | the hitpoints, `size_of::<Hitpoint>()` bytes each |
//!
//! Files are written atomically: to a temporary file in the same directory, synced, then renamed
//! over `checkpoint.bin`.

use crate::backend::IterationTimes;
use crate::fingerprint::SceneFingerprint;
use crate::hash::{fnv1a_from, FNV_OFFSET};
use crate::settings::RenderSettings;
use crate::types::Hitpoint;
use anyhow::{bail, Context};
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};

/// The checkpoint format version; files of another version are refused. Version 2 added the
/// scene fingerprint.
pub const FORMAT_VERSION: u32 = 2;
/// The file name of a checkpoint inside an output directory.
pub const FILE_NAME: &str = "checkpoint.bin";
const MAGIC: &[u8; 8] = b"PPMLABCK";
const PREFIX: usize = 32;

/// Settings a resumed render may change: they do not change the result up to the iterations
/// done (`iterations` only upward, checked by [`Checkpoint::check_extension`]).
const MAY_DIFFER: &[&str] = &[
    "device",
    "snapshots",
    "checkpoint_every",
    "count_tests",
    "iterations",
];

/// The checkpoint path inside an output directory.
pub fn path_in(dir: &Path) -> PathBuf {
    dir.join(FILE_NAME)
}

/// One iteration's stage times as stored (so stats.json of a resumed render is complete).
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
struct StoredTimes(f64, f64, f64, u64);

/// The JSON header of a checkpoint file.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct CheckpointHeader {
    format_version: u32,
    ppmlab_version: String,
    scene_name: String,
    backend: String,
    seed: u32,
    iterations_done: u32,
    hitpoints: u64,
    hitpoint_size: u32,
    initial_radius: f32,
    wall_s: f64,
    scene_fingerprint: SceneFingerprint,
    settings: RenderSettings,
    series: Vec<StoredTimes>,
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

/// The error for a checkpoint of another format version, naming both versions and, where the
/// header says so, the ppmlab that wrote it.
fn other_version(bytes: &[u8], version: u32, origin: &str) -> String {
    let hlen = bytes.get(12..16).map_or(0, |b| {
        u32::from_le_bytes(b.try_into().expect("4 bytes")) as usize
    });
    let writer = bytes
        .get(PREFIX..PREFIX.saturating_add(hlen))
        .and_then(|j| serde_json::from_slice::<serde_json::Value>(j).ok())
        .and_then(|v| v["ppmlab_version"].as_str().map(String::from))
        .map_or(String::new(), |w| format!(", written by ppmlab {w}"));
    let age = if version < FORMAT_VERSION {
        "an older"
    } else {
        "a newer"
    };
    format!(
        "{origin}: checkpoint format version {version}{writer} ({age} format); this ppmlab ({}) \
         reads format version {FORMAT_VERSION} only: resume it with the ppmlab that wrote it, or \
         start the render again",
        env!("CARGO_PKG_VERSION")
    )
}

fn checksum(prefix: &[u8], rest: &[u8]) -> u64 {
    fnv1a_from(fnv1a_from(FNV_OFFSET, &prefix[..24]), rest)
}

impl Checkpoint {
    /// Serialises the checkpoint into the file format described in the module docs.
    pub fn to_bytes(&self) -> anyhow::Result<Vec<u8>> {
        let header = CheckpointHeader {
            format_version: FORMAT_VERSION,
            ppmlab_version: env!("CARGO_PKG_VERSION").into(),
            scene_name: self.scene_name.clone(),
            backend: self.backend.clone(),
            seed: self.settings.seed,
            iterations_done: self.iterations_done,
            hitpoints: self.hitpoints.len() as u64,
            hitpoint_size: std::mem::size_of::<Hitpoint>() as u32,
            initial_radius: self.initial_radius,
            wall_s: self.wall_s,
            scene_fingerprint: self.fingerprint,
            settings: self.settings.clone(),
            series: self
                .series
                .iter()
                .map(|t| StoredTimes(t.photon_ms, t.sort_ms, t.gather_ms, t.photons_stored))
                .collect(),
        };
        let json = serde_json::to_vec(&header)?;
        let payload: &[u8] = bytemuck::cast_slice(&self.hitpoints);
        let mut out = Vec::with_capacity(PREFIX + json.len() + payload.len());
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        out.extend_from_slice(&(json.len() as u32).to_le_bytes());
        out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
        out.extend_from_slice(&[0u8; 8]);
        out.extend_from_slice(&json);
        out.extend_from_slice(payload);
        let sum = checksum(&out[..PREFIX], &out[PREFIX..]);
        out[24..32].copy_from_slice(&sum.to_le_bytes());
        Ok(out)
    }

    /// Parses a checkpoint; `origin` (the file) is named in every error.
    pub fn from_bytes(bytes: &[u8], origin: &str) -> anyhow::Result<Checkpoint> {
        if bytes.len() < PREFIX {
            bail!("{origin}: not a ppmlab checkpoint or truncated: {} bytes, expected at least {PREFIX}", bytes.len());
        }
        if &bytes[..8] != MAGIC {
            bail!("{origin}: not a ppmlab checkpoint (bad magic bytes)");
        }
        let u32_at = |i: usize| u32::from_le_bytes(bytes[i..i + 4].try_into().expect("4 bytes"));
        let u64_at = |i: usize| u64::from_le_bytes(bytes[i..i + 8].try_into().expect("8 bytes"));
        let version = u32_at(8);
        if version != FORMAT_VERSION {
            bail!("{}", other_version(bytes, version, origin));
        }
        let (hlen, plen, stored_sum) = (u32_at(12) as u64, u64_at(16), u64_at(24));
        let expected = (PREFIX as u64)
            .checked_add(hlen)
            .and_then(|v| v.checked_add(plen));
        if expected != Some(bytes.len() as u64) {
            bail!(
                "{origin}: truncated or corrupt checkpoint: the file holds {} bytes, its header says {}",
                bytes.len(),
                expected.map_or_else(|| "an impossible size".to_string(), |e| format!("{e} bytes"))
            );
        }
        let sum = checksum(&bytes[..PREFIX], &bytes[PREFIX..]);
        if sum != stored_sum {
            bail!("{origin}: corrupt checkpoint: checksum {sum:016x} does not match the stored {stored_sum:016x}");
        }
        let (json, payload) = bytes[PREFIX..].split_at(hlen as usize);
        let header: CheckpointHeader = serde_json::from_slice(json)
            .with_context(|| format!("{origin}: corrupt checkpoint header"))?;
        let size = std::mem::size_of::<Hitpoint>();
        if header.hitpoint_size as usize != size {
            bail!(
                "{origin}: checkpoint hitpoints are {} bytes each; this ppmlab uses {size}",
                header.hitpoint_size
            );
        }
        if payload.len() as u64 != header.hitpoints * size as u64 {
            bail!(
                "{origin}: corrupt checkpoint: {} payload bytes for {} hitpoints of {size} bytes",
                payload.len(),
                header.hitpoints
            );
        }
        let settings = header.settings;
        settings
            .validate()
            .map_err(|e| anyhow::anyhow!("{origin}: checkpoint settings are invalid: {e}"))?;
        if header.seed != settings.seed {
            bail!(
                "{origin}: corrupt checkpoint: seed {} differs from the settings' seed {}",
                header.seed,
                settings.seed
            );
        }
        if header.iterations_done > settings.iterations {
            bail!(
                "{origin}: corrupt checkpoint: {} iterations done of {}",
                header.iterations_done,
                settings.iterations
            );
        }
        let hitpoints: Vec<Hitpoint> = bytemuck::pod_collect_to_vec(payload);
        Ok(Checkpoint {
            settings,
            scene_name: header.scene_name,
            backend: header.backend,
            iterations_done: header.iterations_done,
            initial_radius: header.initial_radius,
            hitpoints,
            series: header
                .series
                .iter()
                .map(|t| IterationTimes {
                    photon_ms: t.0,
                    sort_ms: t.1,
                    gather_ms: t.2,
                    photons_stored: t.3,
                    counts: None,
                })
                .collect(),
            wall_s: header.wall_s,
            fingerprint: header.scene_fingerprint,
        })
    }

    /// True when the checkpoint holds all the iterations its settings ask for: the render is
    /// finished (and can only be extended, with more iterations).
    pub fn is_finished(&self) -> bool {
        self.iterations_done >= self.settings.iterations
    }

    /// Reads the prefix and header of a checkpoint file (not its hitpoints): Ok(None) when
    /// there is no file; an error when it is no checkpoint of this format.
    pub fn status(path: &Path) -> anyhow::Result<Option<Status>> {
        use std::io::Read;
        let origin = path.display().to_string();
        let mut f = match std::fs::File::open(path) {
            Ok(f) => f,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(e).with_context(|| format!("{origin}: cannot read")),
        };
        let mut prefix = [0u8; PREFIX];
        f.read_exact(&mut prefix)
            .map_err(|_| anyhow::anyhow!("{origin}: not a ppmlab checkpoint or truncated"))?;
        if &prefix[..8] != MAGIC {
            bail!("{origin}: not a ppmlab checkpoint (bad magic bytes)");
        }
        let version = u32::from_le_bytes(prefix[8..12].try_into().expect("4 bytes"));
        let hlen = u32::from_le_bytes(prefix[12..16].try_into().expect("4 bytes")) as usize;
        let mut json = vec![0u8; hlen.min(64 << 20)];
        f.read_exact(&mut json)
            .map_err(|_| anyhow::anyhow!("{origin}: truncated checkpoint header"))?;
        if version != FORMAT_VERSION {
            let mut b = prefix.to_vec();
            b.extend_from_slice(&json);
            bail!("{}", other_version(&b, version, &origin));
        }
        let h: CheckpointHeader = serde_json::from_slice(&json)
            .with_context(|| format!("{origin}: corrupt checkpoint header"))?;
        Ok(Some(Status {
            iterations_done: h.iterations_done,
            iterations: h.settings.iterations,
        }))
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

    /// Refuses a scene other than the checkpoint's, naming the parts that changed.
    pub fn check_scene(&self, now: &SceneFingerprint, origin: &str) -> anyhow::Result<()> {
        let d = self.fingerprint.differences(now);
        if !d.is_empty() {
            bail!(
                "{origin}: the scene '{}' changed since the checkpoint was written (changed: {}); \
                 resume with the scene as it was, or start a new render",
                self.settings.scene,
                d.join(", ")
            );
        }
        Ok(())
    }

    /// Refuses to continue to fewer iterations than are done (`iterations` of a resumed render
    /// may only grow: `--resume DIR --iterations N` extends a render to N).
    pub fn check_extension(&self, iterations: u32, origin: &str) -> anyhow::Result<()> {
        if iterations < self.iterations_done {
            bail!(
                "{origin}: the checkpoint holds {} iterations; --iterations {iterations} would \
                 go back; expected more than {}",
                self.iterations_done,
                self.iterations_done
            );
        }
        Ok(())
    }

    /// Refuses settings that would give a different result than continuing this checkpoint
    /// (everything but the device, snapshots, checkpoint interval, test counting and the
    /// iterations must match).
    pub fn check_settings(&self, s: &RenderSettings, origin: &str) -> anyhow::Result<()> {
        let (a, b) = (
            serde_json::to_value(&self.settings)?,
            serde_json::to_value(s)?,
        );
        let mut diffs = Vec::new();
        if let (Some(a), Some(b)) = (a.as_object(), b.as_object()) {
            for (key, x) in a {
                if MAY_DIFFER.contains(&key.as_str()) {
                    continue;
                }
                let y = &b[key];
                if x != y {
                    let show = |v: &serde_json::Value| match v {
                        serde_json::Value::String(t) => t.clone(),
                        serde_json::Value::Null => "auto".into(),
                        other => other.to_string(),
                    };
                    diffs.push(format!(
                        "--{} {} (this run: {})",
                        key.replace('_', "-"),
                        show(x),
                        show(y)
                    ));
                }
            }
        }
        if !diffs.is_empty() {
            bail!("{origin}: the checkpoint was written with other settings: {}; resume with the checkpoint's settings", diffs.join(", "));
        }
        Ok(())
    }

    /// Checks the checkpoint's hitpoints against a fresh eye pass of the same scene and settings
    /// (`initial`: the real hitpoints with R0 set): same count, pixels, objects and positions.
    pub fn check_hitpoints(
        &self,
        initial: &[Hitpoint],
        initial_radius: f32,
        origin: &str,
    ) -> anyhow::Result<()> {
        if self.hitpoints.len() != initial.len() {
            bail!(
                "{origin}: the checkpoint holds {} hitpoints but the eye pass of scene '{}' at {}×{} gives {}; the scene or settings changed since it was written",
                self.hitpoints.len(),
                self.settings.scene,
                self.settings.width,
                self.settings.height,
                initial.len()
            );
        }
        if self.initial_radius.to_bits() != initial_radius.to_bits()
            && (self.initial_radius - initial_radius).abs() > 1e-5 * initial_radius.abs()
        {
            bail!("{origin}: the checkpoint's initial radius {} differs from this run's {}; the scene changed since it was written", self.initial_radius, initial_radius);
        }
        let pixels = self.settings.width as u64 * self.settings.height as u64;
        for (i, (c, h)) in self.hitpoints.iter().zip(initial).enumerate() {
            let moved = (0..3)
                .any(|k| (c.pos_r2[k] - h.pos_r2[k]).abs() > 1e-4 * (1.0 + h.pos_r2[k].abs()));
            if c.pixel != h.pixel
                || c.object != h.object
                || c.valid != h.valid
                || c.pixel as u64 >= pixels
                || moved
            {
                bail!("{origin}: hitpoint {i} (pixel {}) does not match this run's eye pass; the scene changed since the checkpoint was written", c.pixel);
            }
            let state = [c.pos_r2[3], c.normal_n[3], c.tau[0], c.tau[1], c.tau[2]];
            if state.iter().any(|v| !v.is_finite()) || c.pos_r2[3] <= 0.0 || c.normal_n[3] < 0.0 {
                bail!("{origin}: hitpoint {i} has an invalid state (R² {}, N {}, τ {:?}); the checkpoint is corrupt", c.pos_r2[3], c.normal_n[3], &c.tau[..3]);
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Checkpoint {
        let mut h = Hitpoint {
            pos_r2: [1.0, 2.0, 3.0, 0.25],
            normal_n: [0.0, 1.0, 0.0, 3.5],
            tau: [0.1, 0.2, 0.3, 0.0],
            valid: 1,
            pixel: 7,
            ..Default::default()
        };
        let mut hitpoints = vec![h];
        h.pixel = 9;
        hitpoints.push(h);
        Checkpoint {
            settings: RenderSettings {
                width: 4,
                height: 4,
                iterations: 10,
                ..Default::default()
            },
            scene_name: "cornell".into(),
            backend: "cpu".into(),
            iterations_done: 3,
            initial_radius: 0.5,
            hitpoints,
            series: vec![
                IterationTimes {
                    photon_ms: 1.0,
                    sort_ms: 2.0,
                    gather_ms: 3.0,
                    photons_stored: 4,
                    counts: None
                };
                3
            ],
            wall_s: 1.5,
            fingerprint: SceneFingerprint {
                geometry: 1,
                materials: 2,
                lights: 3,
                camera: 4,
            },
        }
    }

    #[test]
    fn round_trip() {
        let c = sample();
        let back = Checkpoint::from_bytes(&c.to_bytes().unwrap(), "x").unwrap();
        assert_eq!(back.hitpoints, c.hitpoints);
        assert_eq!(back.iterations_done, 3);
        assert_eq!(back.series.len(), 3);
        assert_eq!(back.settings.gather, c.settings.gather);
        c.check_settings(&back.settings, "x").unwrap();
    }

    #[test]
    fn corruption_and_truncation_are_refused() {
        let bytes = sample().to_bytes().unwrap();
        for i in [0, 9, 13, 20, 26, PREFIX + 3, bytes.len() - 1] {
            let mut b = bytes.clone();
            b[i] ^= 0x40;
            assert!(Checkpoint::from_bytes(&b, "f.bin")
                .unwrap_err()
                .to_string()
                .contains("f.bin"));
        }
        for n in [0, 10, PREFIX, bytes.len() - 1] {
            let e = Checkpoint::from_bytes(&bytes[..n], "f.bin")
                .unwrap_err()
                .to_string();
            assert!(
                e.contains("f.bin") && (e.contains("truncated") || e.contains("corrupt")),
                "{e}"
            );
        }
    }

    #[test]
    fn other_settings_are_refused() {
        let c = sample();
        let s = RenderSettings {
            photons: 5,
            ..c.settings.clone()
        };
        let e = c.check_settings(&s, "f.bin").unwrap_err().to_string();
        assert!(e.contains("--photons"), "{e}");
    }

    #[test]
    fn other_format_versions_name_both_versions() {
        let bytes = sample().to_bytes().unwrap();
        for (v, age) in [(1u32, "older"), (FORMAT_VERSION + 1, "newer")] {
            let mut b = bytes.clone();
            b[8..12].copy_from_slice(&v.to_le_bytes());
            let e = Checkpoint::from_bytes(&b, "f.bin").unwrap_err().to_string();
            assert!(
                e.contains("f.bin")
                    && e.contains(&format!("format version {v}"))
                    && e.contains(&format!("reads format version {FORMAT_VERSION}"))
                    && e.contains(age)
                    && e.contains(&format!("written by ppmlab {}", env!("CARGO_PKG_VERSION"))),
                "{e}"
            );
        }
    }

    #[test]
    fn status_reads_the_header_alone() {
        let d = std::env::temp_dir().join(format!("ppmlab-ck-status-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        let p = d.join(FILE_NAME);
        let _ = std::fs::remove_file(&p);
        assert_eq!(Checkpoint::status(&p).unwrap(), None, "no file");
        let mut c = sample();
        c.write(&p).unwrap();
        let st = Checkpoint::status(&p).unwrap().unwrap();
        assert_eq!((st.iterations_done, st.iterations), (3, 10));
        assert!(!st.is_finished() && !c.is_finished());
        c.iterations_done = 10;
        c.write(&p).unwrap();
        assert!(Checkpoint::status(&p).unwrap().unwrap().is_finished() && c.is_finished());
        let mut b = c.to_bytes().unwrap();
        b[8..12].copy_from_slice(&1u32.to_le_bytes());
        std::fs::write(&p, &b).unwrap();
        let e = Checkpoint::status(&p).unwrap_err().to_string();
        assert!(e.contains("format version 1"), "{e}");
        std::fs::write(&p, b"PPMLAB").unwrap();
        assert!(Checkpoint::status(&p).is_err());
        std::fs::write(
            &p,
            b"not a checkpoint at all, but long enough to hold a prefix",
        )
        .unwrap();
        assert!(Checkpoint::status(&p)
            .unwrap_err()
            .to_string()
            .contains("magic"));
    }

    #[test]
    fn scene_changes_and_going_back_are_refused() {
        let c = sample();
        c.check_scene(&c.fingerprint, "f.bin").unwrap();
        let mut other = c.fingerprint;
        other.lights ^= 1;
        other.camera ^= 1;
        let e = c.check_scene(&other, "f.bin").unwrap_err().to_string();
        assert!(e.contains("f.bin") && e.contains("lights, camera"), "{e}");
        c.check_extension(3, "f.bin").unwrap();
        c.check_extension(50, "f.bin").unwrap();
        let e = c.check_extension(2, "f.bin").unwrap_err().to_string();
        assert!(e.contains("--iterations 2") && e.contains("3"), "{e}");
        let more = RenderSettings {
            iterations: 50,
            ..c.settings.clone()
        };
        c.check_settings(&more, "f.bin").unwrap();
    }
}
