//! Scenes: triangles with materials and object ids, emitters, a camera and a BVH.
//!
//! Model no more than a scene needs: triangles from OBJ/MTL, diffuse, mirror and glass
//! materials, area emitters (Ke) and point lights. Nothing else.

pub mod builtin;
pub mod bvh;
pub mod camera;
pub mod file;
pub mod obj;

use crate::geometry::v3;
use crate::sampling::luminance;
use crate::types::{BvhNode, Emitter, Material, PointLight, Triangle};
pub use camera::Camera;
use glam::Vec3;
use serde::{Deserialize, Serialize};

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
    /// Flattened BVH.
    pub bvh: Vec<BvhNode>,
    /// Materials.
    pub materials: Vec<Material>,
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
    /// warning), builds the BVH and the emitter distribution. `origin` names the source in errors.
    // `!(x > 0.0)` is deliberate: it also rejects NaN.
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    pub fn build(desc: SceneDesc, origin: &str) -> anyhow::Result<Scene> {
        let mut warnings = desc.warnings;
        let mut triangles = Vec::new();
        let mut objects = Vec::new();
        let mut degenerate = 0usize;
        for (oid, obj) in desc.objects.iter().enumerate() {
            if let Some((i, p)) = obj
                .positions
                .iter()
                .enumerate()
                .find(|(_, p)| !p.is_finite())
            {
                anyhow::bail!("{origin}: object '{}' vertex {} has a non-finite coordinate {:?}; expected finite numbers", obj.name, i + 1, p.to_array());
            }
            let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
            let mut count = 0;
            for (f, face) in obj.faces.iter().enumerate() {
                let p = face.map(|i| obj.positions[i as usize]);
                let (e1, e2) = (p[1] - p[0], p[2] - p[0]);
                let cross = e1.cross(e2);
                let area = 0.5 * cross.length();
                if !(area > 1e-12 * (e1.length_squared() + e2.length_squared()).max(1e-30))
                    || !area.is_finite()
                    || area == 0.0
                {
                    degenerate += 1;
                    continue;
                }
                for q in p {
                    lo = lo.min(q);
                    hi = hi.max(q);
                }
                count += 1;
                let n = cross.normalize();
                triangles.push(Triangle {
                    v0: p[0].extend(0.0).into(),
                    v1: p[1].extend(0.0).into(),
                    v2: p[2].extend(0.0).into(),
                    normal: n.extend(area).into(),
                    material: obj.face_materials[f],
                    object: oid as u32,
                    _pad: [0; 2],
                });
            }
            if count == 0 {
                lo = Vec3::ZERO;
                hi = Vec3::ZERO;
            }
            objects.push(ObjectInfo {
                name: obj.name.clone(),
                min: lo.into(),
                max: hi.into(),
                triangles: count,
            });
        }
        if degenerate > 0 {
            warnings.push(format!(
                "{origin}: skipped {degenerate} zero-area triangle(s)"
            ));
        }
        if triangles.is_empty() {
            anyhow::bail!("{origin}: the scene has no faces (no triangles of non-zero area); expected at least one 'f' line");
        }
        for (i, l) in desc.point_lights.iter().enumerate() {
            if l.position.iter().chain(&l.power).any(|v| !v.is_finite())
                || l.power[..3].iter().any(|&p| p < 0.0)
            {
                anyhow::bail!("{origin}: point light {} has non-finite or negative values; expected finite position and power ≥ 0", i + 1);
            }
            if l.power[..3].iter().all(|&p| p == 0.0) {
                anyhow::bail!(
                    "{origin}: point light {} has zero power; expected a power above 0",
                    i + 1
                );
            }
        }
        crate::geometry::mark_flat_edges(&mut triangles);
        let bvh = bvh::build(&mut triangles);
        let (emitters, total_power) =
            emitter_distribution(&triangles, &desc.materials, &desc.point_lights);
        if emitters.is_empty() {
            anyhow::bail!("{origin}: the scene has no emitter; expected a material with Ke > 0 or a [[point_light]]");
        }
        if !(luminance(total_power) > 0.0) {
            anyhow::bail!("{origin}: the emitters have zero total power; expected Ke or point-light power above 0");
        }
        let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
        for o in objects.iter().filter(|o| o.triangles > 0) {
            lo = lo.min(Vec3::from(o.min));
            hi = hi.max(Vec3::from(o.max));
        }
        let camera = desc.camera.unwrap_or_else(|| Camera::framing(lo, hi));
        camera
            .validate()
            .map_err(|e| anyhow::anyhow!("{origin}: {e}"))?;
        Ok(Scene {
            name: desc.name,
            triangles,
            bvh,
            materials: desc.materials,
            objects,
            point_lights: desc.point_lights,
            emitters,
            total_power,
            camera,
            bounds: (lo, hi),
            defaults: desc.defaults,
            warnings,
        })
    }

    /// Length of the scene's bounding-box diagonal.
    pub fn diagonal(&self) -> f32 {
        (self.bounds.1 - self.bounds.0).length()
    }

    /// Ray epsilon scaled to the scene.
    pub fn epsilon(&self) -> f32 {
        1e-4 * self.diagonal().max(1e-3)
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

/// Emitters sampled proportionally to their luminous power: π·A·Le for one-sided diffuse area
/// emitters, Φ for point lights.
fn emitter_distribution(
    tris: &[Triangle],
    mats: &[Material],
    lights: &[PointLight],
) -> (Vec<Emitter>, Vec3) {
    let mut out = Vec::new();
    let mut total = Vec3::ZERO;
    for (i, t) in tris.iter().enumerate() {
        let m = &mats[t.material as usize];
        if m.is_emitter() {
            let p = v3(m.emission) * (std::f32::consts::PI * t.normal[3]);
            total += p;
            out.push(Emitter {
                power_pdf: p.extend(0.0).into(),
                cdf: 0.0,
                triangle: i as u32,
                light: 0,
                _pad: 0,
            });
        }
    }
    for (i, l) in lights.iter().enumerate() {
        let p = v3(l.power);
        total += p;
        out.push(Emitter {
            power_pdf: p.extend(0.0).into(),
            cdf: 0.0,
            triangle: u32::MAX,
            light: i as u32,
            _pad: 0,
        });
    }
    out.retain(|e| luminance(v3(e.power_pdf)) > 0.0);
    let sum: f64 = out.iter().map(|e| luminance(v3(e.power_pdf)) as f64).sum();
    let mut acc = 0.0f64;
    for e in &mut out {
        let pdf = luminance(v3(e.power_pdf)) as f64 / sum;
        acc += pdf;
        e.power_pdf[3] = pdf as f32;
        e.cdf = acc as f32;
    }
    if let Some(last) = out.last_mut() {
        last.cdf = 1.0;
    }
    (out, total)
}
