//! Scenes: triangles with materials and object ids, emitters, a camera and a BVH.
//!
//! Model no more than a scene needs: triangles from OBJ/MTL, diffuse, mirror and glass
//! materials, area emitters (Ke) and point lights. Nothing else.

mod assemble;
pub mod builtin;
pub mod bvh;
pub mod bvh4;
pub mod camera;
pub mod file;
pub mod mtl;
pub mod obj;
pub mod polygon;
pub mod text;

pub use assemble::area_normal;

use crate::types::{Bvh4Node, Emitter, Material, PointLight, Triangle};
pub use camera::Camera;
use glam::Vec3;
use serde::{Deserialize, Serialize};

/// Where a material came from, for messages: its name, `file:line` of its `newmtl` and of its
/// `Ke`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MaterialInfo {
    /// Material name.
    pub name: String,
    /// `file:line` of its definition.
    pub origin: String,
    /// `file:line` of its `Ke`, if any.
    pub emission_at: Option<String>,
}

impl MaterialInfo {
    /// How a message names the material's emission: `file:line: material 'name' Ke`.
    pub fn emission_key(&self) -> String {
        let at = self.emission_at.as_deref().unwrap_or(&self.origin);
        format!("{at}: material '{}' Ke", self.name)
    }
}

/// `e` with the warnings gathered before it, so that a failing load still shows them.
pub fn with_warnings(e: anyhow::Error, warnings: &[String]) -> anyhow::Error {
    if warnings.is_empty() {
        return e;
    }
    let lines: Vec<String> = warnings.iter().map(|w| format!("  warning: {w}")).collect();
    anyhow::anyhow!(
        "{e:#}\n  (warnings while loading, before the error:)\n{}",
        lines.join("\n")
    )
}

/// One object of the scene (an OBJ object or group): its name and bounding box.
#[derive(Clone, Debug, Serialize)]
pub struct ObjectInfo {
    /// Name from the OBJ file.
    pub name: String,
    /// Bounding-box minimum of its triangles.
    pub min: [f32; 3],
    /// Bounding-box maximum of its triangles.
    pub max: [f32; 3],
    /// Triangle count.
    pub triangles: usize,
}

/// Render settings a scene may suggest; command-line flags override them.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RenderDefaults {
    /// Image width in pixels.
    pub width: Option<u32>,
    /// Image height in pixels.
    pub height: Option<u32>,
    /// Photons emitted per iteration.
    pub photons: Option<u32>,
    /// Iterations.
    pub iterations: Option<u32>,
    /// PPM's α.
    pub alpha: Option<f32>,
    /// Initial radius R0.
    pub radius: Option<f32>,
}

/// A mesh object before the scene is assembled.
#[derive(Clone, Debug, Default)]
pub struct MeshObject {
    /// Object name.
    pub name: String,
    /// Vertex positions.
    pub positions: Vec<Vec3>,
    /// Triangles as vertex indices.
    pub faces: Vec<[u32; 3]>,
    /// Material index per face.
    pub face_materials: Vec<u32>,
}

/// Everything a scene is assembled from (OBJ + scene file, or a built-in).
#[derive(Clone, Debug, Default)]
pub struct SceneDesc {
    /// Scene name for reports.
    pub name: String,
    /// Mesh objects; their order gives the object ids.
    pub objects: Vec<MeshObject>,
    /// Material table.
    pub materials: Vec<Material>,
    /// Where each material came from (same indices; may be shorter for hand-built scenes).
    pub material_info: Vec<MaterialInfo>,
    /// Point lights.
    pub point_lights: Vec<PointLight>,
    /// Camera, or None to frame the bounding box.
    pub camera: Option<Camera>,
    /// Suggested render settings.
    pub defaults: RenderDefaults,
    /// Warnings collected while loading.
    pub warnings: Vec<String>,
}

/// An assembled scene, ready for either backend.
#[derive(Clone, Debug)]
pub struct Scene {
    /// Scene name.
    pub name: String,
    /// Triangles in BVH leaf order.
    pub triangles: Vec<Triangle>,
    /// The 4-wide BVH (`bvh4`), root at 0.
    pub bvh: Vec<Bvh4Node>,
    /// Materials.
    pub materials: Vec<Material>,
    /// Where each material came from (same indices; may be shorter for hand-built scenes).
    pub material_info: Vec<MaterialInfo>,
    /// Objects (index = object id).
    pub objects: Vec<ObjectInfo>,
    /// Point lights.
    pub point_lights: Vec<PointLight>,
    /// Emitter distribution (area triangles and point lights, sampled by power).
    pub emitters: Vec<Emitter>,
    /// Total emitted power (rgb).
    pub total_power: Vec3,
    /// Camera.
    pub camera: Camera,
    /// Scene bounding box.
    pub bounds: (Vec3, Vec3),
    /// Suggested render settings.
    pub defaults: RenderDefaults,
    /// Warnings collected while loading and assembling.
    pub warnings: Vec<String>,
}

impl Scene {
    /// Assembles a scene: validates coordinates, skips zero-area triangles (counted in a
    /// warning), builds the BVH and the emitter distribution, refuses emitted powers that
    /// overflow f32. `origin` names the source in errors; an error carries the warnings
    /// gathered before it.
    pub fn build(desc: SceneDesc, origin: &str) -> anyhow::Result<Scene> {
        assemble::build(desc, origin)
    }

    /// Length of the scene's bounding-box diagonal.
    pub fn diagonal(&self) -> f32 {
        (self.bounds.1 - self.bounds.0).length()
    }

    /// A length far below any feature of the scene: 1e-4 of its diagonal (relative, so the
    /// same at every scale; at least the smallest normal f32). Handed to the eye and photon
    /// kernels' `eps` argument, which no longer use it: ray offsets are per triangle, in ulps of
    /// its coordinates (`crate::geometry::spawn_origin`), on both backends.
    pub fn epsilon(&self) -> f32 {
        (1e-4 * self.diagonal()).max(f32::MIN_POSITIVE)
    }

    /// Total surface area of diffuse triangles.
    pub fn diffuse_area(&self) -> f32 {
        self.triangles
            .iter()
            .filter(|t| self.materials[t.material as usize].is_diffuse())
            .map(|t| t.normal[3])
            .sum()
    }
}
