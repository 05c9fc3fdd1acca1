//! Scene files (TOML): the OBJ to load, the camera, point lights and render defaults.
//!
//! ```toml
//! obj = "room.obj"            # relative to this file
//! [camera]
//! eye = [278, 273, -800]
//! look_at = [278, 273, 0]
//! up = [0, 1, 0]
//! fov = 39.3
//! [[point_light]]
//! position = [278, 500, 280]
//! power = [1e5, 1e5, 1e5]
//! [render]
//! width = 320
//! height = 280
//! ```

use super::{builtin, camera::Camera, obj, RenderDefaults, Scene, SceneDesc};
use crate::types::PointLight;
use anyhow::Context;
use serde::Deserialize;
use std::path::Path;

/// A point light as written in a scene file.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointLightSpec {
    /// Position.
    pub position: [f32; 3],
    /// Power Φ (rgb).
    pub power: [f32; 3],
}

/// The scene file's contents.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// Name used in reports (defaults to the file stem).
    pub name: Option<String>,
    /// The OBJ file, relative to the scene file.
    pub obj: String,
    /// The camera; omitted, it frames the bounding box.
    pub camera: Option<Camera>,
    /// Point lights.
    #[serde(default)]
    pub point_light: Vec<PointLightSpec>,
    /// Render defaults.
    #[serde(default)]
    pub render: RenderDefaults,
}

/// Parses scene-file text; errors name the file, line and the valid keys.
pub fn parse(text: &str, origin: &str) -> anyhow::Result<SceneFile> {
    toml::from_str(text).map_err(|e| anyhow::anyhow!("{origin}: invalid scene file: {e}"))
}

/// Loads a scene file and the OBJ it names.
pub fn load_file(path: &Path) -> anyhow::Result<SceneDesc> {
    let origin = path.display().to_string();
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("{origin}: cannot read the scene file"))?;
    let spec = parse(&text, &origin)?;
    let obj_path = path.parent().unwrap_or(Path::new(".")).join(&spec.obj);
    let mut desc = obj::load_file(&obj_path)
        .with_context(|| format!("{origin}: loading obj = \"{}\"", spec.obj))?;
    desc.name = spec.name.unwrap_or_else(|| {
        path.file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default()
    });
    desc.camera = spec.camera;
    desc.point_lights = spec
        .point_light
        .iter()
        .map(|l| PointLight {
            position: [l.position[0], l.position[1], l.position[2], 0.0],
            power: [l.power[0], l.power[1], l.power[2], 0.0],
        })
        .collect();
    desc.defaults = spec.render;
    Ok(desc)
}

/// Loads a scene from a built-in name, an `.obj` path or a `.toml` scene file.
pub fn load_scene(spec: &str) -> anyhow::Result<Scene> {
    let path = Path::new(spec);
    let lower = spec.to_ascii_lowercase();
    let desc = if builtin::NAMES.contains(&spec) {
        builtin::load(spec)?
    } else if lower.ends_with(".obj") {
        obj::load_file(path)?
    } else if lower.ends_with(".toml") {
        load_file(path)?
    } else {
        anyhow::bail!("unknown scene '{spec}'; expected a built-in name ({}) or a path ending in .obj or .toml", builtin::NAMES.join(", "));
    };
    Scene::build(desc, spec)
}
