//! The checkpoint file format: the 32-byte prefix (magic, version, lengths, checksum), the JSON
//! header and the raw hitpoint payload (layout in the module docs of `checkpoint`), with the
//! error for a file of another format version.

use super::{Checkpoint, Status};
use crate::backend::IterationTimes;
use crate::fingerprint::SceneFingerprint;
use crate::hash::{fnv1a_from, FNV_OFFSET};
use crate::settings::RenderSettings;
use crate::types::Hitpoint;
use anyhow::{bail, Context};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The checkpoint format version; files of another version are refused. Version 2 added the
/// scene fingerprint, version 3 the 64-byte hitpoints (object and pixel in the w words).
pub const FORMAT_VERSION: u32 = 3;
pub(super) const MAGIC: &[u8; 8] = b"PPMLABCK";
pub(super) const PREFIX: usize = 32;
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
}
