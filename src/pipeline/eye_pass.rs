//! What the eye pass produces, on either backend: the compacted hitpoints, their eye distances
//! and the directly seen emission; and how many branches a pixel's eye path may split into.

use crate::scene::Scene;
use crate::types::{material_kind, Hitpoint};

/// Most branches a pixel's eye path splits into, in a scene with glass.
pub const MAX_EYE_BRANCHES: u32 = 4;

/// Most branches (hence hitpoints) per pixel: [`MAX_EYE_BRANCHES`] when a triangle of the scene
/// is glass, else 1.
pub fn max_eye_branches(scene: &Scene) -> u32 {
    if scene
        .triangles
        .iter()
        .any(|t| scene.materials[t.material as usize].kind == material_kind::GLASS)
    {
        MAX_EYE_BRANCHES
    } else {
        1
    }
}

/// What the eye pass produces: the real hitpoints (pixel-major; within a pixel in the order its
/// branches end), each one's eye distance, and the directly seen emission per pixel.
#[derive(Clone, Debug, Default)]
pub struct EyePass {
    /// The real hitpoints (valid = 1 all), pixel-major.
    pub hitpoints: Vec<Hitpoint>,
    /// Distance travelled from the eye to each hitpoint (for the pixel footprint).
    pub distances: Vec<f32>,
    /// Emission seen directly (through specular bounces) by each pixel's branches, rgb.
    pub direct: Vec<[f32; 3]>,
    /// Rays the pass traced (every branch's segments; the same on both backends).
    pub rays: u64,
}
