//! What runs of one sweep share: the loaded scenes and the path-traced references, each
//! rendered once and cached on disk beside the results.

use crate::image::Image;
use crate::scene::Scene;
use crate::stats::version_string;
use ppmlab_clustering::Registry;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Scenes and references shared across runs.
pub struct Context<'a> {
    /// Output directory.
    pub dir: PathBuf,
    /// Folder of the spec (relative scene paths resolve against it).
    pub spec_dir: PathBuf,
    /// Partitioner registry.
    pub registry: &'a Registry,
    /// Wall-clock limit of one run (s).
    pub timeout_s: Option<f64>,
    scenes: HashMap<String, Arc<Scene>>,
    references: HashMap<(String, u32, u32), Arc<Reference>>,
}

impl<'a> Context<'a> {
    /// A context writing into `dir`.
    pub fn new(dir: &Path, spec_dir: &Path, registry: &'a Registry) -> Self {
        Context {
            dir: dir.to_path_buf(),
            spec_dir: spec_dir.to_path_buf(),
            registry,
            timeout_s: None,
            scenes: HashMap::new(),
            references: HashMap::new(),
        }
    }

    /// The path a scene spec resolves to: built-in names as they are, relative paths against
    /// the spec's folder when the file is there.
    pub fn resolve_scene(&self, scene: &str) -> String {
        if crate::scene::builtin::NAMES.contains(&scene) || Path::new(scene).is_absolute() {
            return scene.to_string();
        }
        let p = self.spec_dir.join(scene);
        if p.exists() {
            p.display().to_string()
        } else {
            scene.to_string()
        }
    }

    pub(super) fn scene(&mut self, scene: &str) -> anyhow::Result<Arc<Scene>> {
        if let Some(s) = self.scenes.get(scene) {
            return Ok(s.clone());
        }
        let s = Arc::new(crate::scene::file::load_scene(&self.resolve_scene(scene))?);
        self.scenes.insert(scene.to_string(), s.clone());
        Ok(s)
    }

    /// The path-traced reference of `scene` at `w`×`h` with at least `spp` samples and its
    /// per-pixel variance, rendered once and cached in DIR/reference_<scene>_<w>x<h>.exr and
    /// …_variance.exr (its spp in a .json beside them). A cache without the variance (written
    /// by an older version) is rendered again.
    pub fn reference(
        &mut self,
        scene: &str,
        w: u32,
        h: u32,
        spp: u32,
    ) -> anyhow::Result<Arc<Reference>> {
        let k = (scene.to_string(), w, h);
        if let Some(r) = self.references.get(&k) {
            return Ok(r.clone());
        }
        let path = reference_path(&self.dir, scene, w, h);
        let var_path = variance_path(&path);
        let meta = path.with_extension("json");
        let cached_spp = std::fs::read_to_string(&meta)
            .ok()
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
            .and_then(|v| v["spp"].as_u64())
            .unwrap_or(0);
        let r = if path.exists() && var_path.exists() && cached_spp >= spp as u64 {
            Reference {
                mean: Image::read_exr(&path)?,
                variance: Image::read_exr(&var_path)?,
            }
        } else {
            let sc = self.scene(scene)?;
            eprintln!("rendering the reference of {scene} at {w}×{h}, {spp} spp …");
            let t = std::time::Instant::now();
            let (mean, variance) = crate::reference::render_with_variance(&sc, w, h, spp, 0x5eed);
            mean.write_exr(&path)?;
            variance.write_exr(&var_path)?;
            let info = serde_json::json!({ "scene": scene, "width": w, "height": h, "spp": spp, "seconds": t.elapsed().as_secs_f64(), "version": version_string() });
            std::fs::write(&meta, serde_json::to_string_pretty(&info)?)?;
            Reference { mean, variance }
        };
        let r = Arc::new(r);
        self.references.insert(k, r.clone());
        Ok(r)
    }
}

/// A path-traced reference image and the variance of each of its pixels' means.
pub struct Reference {
    /// The reference image.
    pub mean: Image,
    /// Per pixel and channel: sample variance / spp.
    pub variance: Image,
}

/// The variance image beside a reference EXR.
pub fn variance_path(reference: &Path) -> PathBuf {
    let stem = reference
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    reference.with_file_name(format!("{stem}_variance.exr"))
}

/// File-name-safe form of a scene spec (a path's file stem).
pub fn scene_label(scene: &str) -> String {
    let stem = Path::new(scene)
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| scene.to_string());
    stem.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// DIR/reference_<scene>_<w>x<h>.exr.
pub fn reference_path(dir: &Path, scene: &str, w: u32, h: u32) -> PathBuf {
    dir.join(format!("reference_{}_{w}x{h}.exr", scene_label(scene)))
}
