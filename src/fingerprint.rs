//! A scene's fingerprint: FNV-1a hashes of everything in a scene that a render's result
//! depends on, in four parts (geometry, materials, lights, camera), so that a checkpoint can
//! refuse a resume whose scene changed and say what changed. The settings that change the
//! result are stored whole beside it (`Checkpoint::check_settings`).

use crate::hash::{fnv1a, fnv1a_from, FNV_OFFSET};
use crate::scene::Scene;
use serde::{Deserialize, Serialize};

/// Hashes of a scene's parts.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct SceneFingerprint {
    /// The triangles (vertices, normals, areas, material and object ids, in BVH order).
    pub geometry: u64,
    /// The material table (albedo, emission, kind, index of refraction).
    pub materials: u64,
    /// The light sources: point lights (position, power) and the emission of every emitting
    /// material (an MTL's Ke).
    pub lights: u64,
    /// The camera (eye, look-at, up, field of view).
    pub camera: u64,
}

impl SceneFingerprint {
    /// The fingerprint of a built scene.
    pub fn of(scene: &Scene) -> SceneFingerprint {
        let mut lights = fnv1a(bytemuck::cast_slice(&scene.point_lights));
        for (i, m) in scene.materials.iter().enumerate() {
            if m.is_emitter() {
                lights = fnv1a_from(lights, &(i as u64).to_le_bytes());
                lights = fnv1a_from(lights, bytemuck::cast_slice(&m.emission));
            }
        }
        let c = &scene.camera;
        let camera_bits: Vec<u32> = c
            .eye
            .iter()
            .chain(&c.look_at)
            .chain(&c.up)
            .chain(std::iter::once(&c.fov))
            .map(|v| v.to_bits())
            .collect();
        SceneFingerprint {
            geometry: fnv1a(bytemuck::cast_slice(&scene.triangles)),
            materials: fnv1a(bytemuck::cast_slice(&scene.materials)),
            lights,
            camera: fnv1a_from(FNV_OFFSET, bytemuck::cast_slice(&camera_bits)),
        }
    }

    /// The parts that differ from `other`, by name ("geometry", "materials", "lights",
    /// "camera").
    pub fn differences(&self, other: &SceneFingerprint) -> Vec<&'static str> {
        let mut d = Vec::new();
        if self.geometry != other.geometry {
            d.push("geometry");
        }
        if self.materials != other.materials {
            d.push("materials");
        }
        if self.lights != other.lights {
            d.push("lights");
        }
        if self.camera != other.camera {
            d.push("camera");
        }
        d
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_part_answers_to_its_own_change() {
        let base = crate::scene::file::load_scene("cornell").unwrap();
        let fp = SceneFingerprint::of(&base);
        assert_eq!(fp, SceneFingerprint::of(&base.clone()), "deterministic");
        assert_ne!(
            fp,
            SceneFingerprint::of(&crate::scene::file::load_scene("furnace").unwrap())
        );
        let mut s = base.clone();
        s.triangles[3].v1[0] += 1e-3;
        assert_eq!(fp.differences(&SceneFingerprint::of(&s)), ["geometry"]);
        let mut s = base.clone();
        let diffuse = s.materials.iter().position(|m| !m.is_emitter()).unwrap();
        s.materials[diffuse].albedo[1] *= 0.5;
        assert_eq!(fp.differences(&SceneFingerprint::of(&s)), ["materials"]);
        let mut s = base.clone();
        let emitter = s.materials.iter().position(|m| m.is_emitter()).unwrap();
        s.materials[emitter].emission[0] *= 2.0;
        assert_eq!(
            fp.differences(&SceneFingerprint::of(&s)),
            ["materials", "lights"]
        );
        let mut s = base.clone();
        s.camera.fov += 1.0;
        assert_eq!(fp.differences(&SceneFingerprint::of(&s)), ["camera"]);
        let mut s = base.clone();
        s.point_lights.push(crate::types::PointLight {
            position: [0.0, 1.0, 0.0, 0.0],
            power: [1.0; 4],
        });
        assert_eq!(fp.differences(&SceneFingerprint::of(&s)), ["lights"]);
    }
}
