//! Plain-data types shared by the CPU reference and the OpenCL backend.
//!
//! Every struct here is `#[repr(C)]`, built from `[f32; 4]` (OpenCL `float4`) and scalars only,
//! and mirrored field for field in `kernels/types.h`. A test builds a kernel that reports each
//! struct's `sizeof` and field offsets and compares them with these definitions.

use bytemuck::{Pod, Zeroable};

/// Material kinds (`Material::kind`).
pub mod material_kind {
    /// Lambertian reflector with albedo `Material::albedo`.
    pub const DIFFUSE: u32 = 0;
    /// Perfect specular mirror.
    pub const MIRROR: u32 = 1;
    /// Smooth dielectric with Fresnel reflection and refraction (index `Material::ior`).
    pub const GLASS: u32 = 2;
}

/// A surface material: diffuse, mirror or glass, optionally emitting.
#[repr(C, align(16))]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct Material {
    /// Diffuse albedo (rgb, w unused); for mirrors and glass the specular tint.
    pub albedo: [f32; 4],
    /// Emitted radiance Le (rgb, w unused); zero for non-emitters.
    pub emission: [f32; 4],
    /// One of [`material_kind`].
    pub kind: u32,
    /// Index of refraction for glass.
    pub ior: f32,
    /// Padding to 16 bytes.
    pub _pad: [u32; 2],
}

impl Material {
    /// True when the material emits light.
    pub fn is_emitter(&self) -> bool {
        self.emission[..3].iter().any(|&e| e > 0.0)
    }
    /// True when photons are stored on (and hitpoints placed at) this material.
    pub fn is_diffuse(&self) -> bool {
        self.kind == material_kind::DIFFUSE
    }
}

/// A triangle with its geometric normal, material and object id, and the constants of the rays
/// that leave it and of the photons stored on it, computed once when the scene is assembled.
#[repr(C, align(16))]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct Triangle {
    /// First vertex; w: `spawn_origin`'s inset β₀, the barycentric coordinate that puts a point
    /// 4δ from the edge opposite this vertex, 0 when that edge is flat (shared with a coplanar
    /// triangle facing the same way); see `geometry::spawn_constants`.
    pub v0: [f32; 4],
    /// Second vertex (w: β₁). The vertices are stored, not edges: triangles that share an edge
    /// then see the same corners bit for bit, which the watertight test needs.
    pub v1: [f32; 4],
    /// Third vertex (w: β₂).
    pub v2: [f32; 4],
    /// Unit geometric normal (w: area).
    pub normal: [f32; 4],
    /// Index into the material table.
    pub material: u32,
    /// Object id (one per OBJ object/group).
    pub object: u32,
    /// `spawn_origin`'s offset δ off the plane (`geometry::spawn_constants`).
    pub spawn_delta: f32,
    /// The octahedral codes (`lit_side::oct_encode`) of the normal (low 16 bits) and of its
    /// opposite (high 16 bits): the surface half of the side word of a photon stored here.
    pub normal_codes: u32,
}

/// A node of the 4-wide BVH the kernels and the CPU reference traverse (`scene::bvh4`): the boxes
/// of up to four children, one lane each, and each child's reference (`child`): an inner node's
/// index; a leaf's `LEAF | count << LEAF_COUNT_SHIFT | first` (its triangles from `first` in the
/// BVH's triangle order); `EMPTY` for an unused lane (its box empty: min +inf, max -inf).
#[repr(C, align(16))]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct Bvh4Node {
    /// The children's box minima along x, one lane per child.
    pub min_x: [f32; 4],
    /// Box minima along y.
    pub min_y: [f32; 4],
    /// Box minima along z.
    pub min_z: [f32; 4],
    /// Box maxima along x.
    pub max_x: [f32; 4],
    /// Box maxima along y.
    pub max_y: [f32; 4],
    /// Box maxima along z.
    pub max_z: [f32; 4],
    /// The children's references (see the type's doc).
    pub child: [u32; 4],
}

/// How a [`Bvh4Node`] lane refers to its child (mirrored in `kernels/types.h`).
pub mod bvh4_ref {
    /// Set on a leaf's reference.
    pub const LEAF: u32 = 1 << 31;
    /// A leaf's triangle count sits in bits 26..31.
    pub const LEAF_COUNT_SHIFT: u32 = 26;
    /// The largest triangle count of a leaf: the lanes of the kernels' one leaf test
    /// (`geometry::LEAF_LANES`; `scene::bvh` caps its leaves there; the 5 bits would hold 31,
    /// and `EMPTY` reads as count 31).
    pub const MAX_LEAF_COUNT: u32 = 4;
    /// The first triangle of a leaf is below this (bits 0..26).
    pub const MAX_FIRST: u32 = 1 << LEAF_COUNT_SHIFT;
    /// An unused lane.
    pub const EMPTY: u32 = u32::MAX;
}

/// A PPM hitpoint (measurement point): one per pixel, or one per eye-path branch behind glass
/// (`cpu::eye::max_eye_branches`), fixed for the whole render.
/// 64 bytes, one cache line: at 1920×1080 the hitpoint buffer is 133 MB. The kernels see four
/// float4 (kernels/types.h): the object id is `weight`'s w and the pixel with the valid bit
/// `tau`'s w, each as a coded word ([`Hitpoint::code`]).
#[repr(C, align(16))]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct Hitpoint {
    /// Position (xyz) and squared radius R² (w).
    pub pos_r2: [f32; 4],
    /// Shading normal facing the viewer (xyz) and accumulated photon count N (w).
    pub normal_n: [f32; 4],
    /// Throughput weight: path throughput × BRDF (albedo / π), rgb.
    pub weight: [f32; 3],
    /// The object id of the surface the hitpoint lies on, coded: `object()`, `set_object()`.
    pub object_code: u32,
    /// Accumulated flux τ (rgb).
    pub tau: [f32; 3],
    /// The pixel index y·width + x, coded, and [`Hitpoint::VALID`] for a real hitpoint (clear
    /// for a filler or a pixel without diffuse surface): `pixel()`, `is_valid()`, `set_pixel()`.
    pub pixel_code: u32,
}

impl Hitpoint {
    /// The bit of `pixel_code` that marks a real hitpoint.
    pub const VALID: u32 = 1 << 31;
    /// Coded words hold values below this: pixel indices (kept below it by the render limit,
    /// pipeline/memory.rs) and object ids (checked when a scene is assembled,
    /// scene/assemble.rs).
    pub const MAX_CODED: u32 = 1 << 27;
    /// The bits of 1.0f32, the code of 0.
    const CODE_ONE: u32 = 0x3F80_0000;

    /// The coded word of `v` (below [`Hitpoint::MAX_CODED`]): the bits of 1.0f32 plus `v`, a
    /// normal float in [1, 65536). The kernels' vector arithmetic on weight and tau also runs
    /// on their w lanes, whose results it drops; an integer's own bits there would be a
    /// denormal, which x86 cores compute through a slow microcode assist (measured:
    /// grid-packet 15–25 % slower with raw bits; docs/decisions.md).
    pub fn code(v: u32) -> u32 {
        debug_assert!(v < Self::MAX_CODED);
        Self::CODE_ONE + v
    }
    /// The value of a coded word, with the valid bit ignored; a zeroed word reads 0.
    pub fn decode(word: u32) -> u32 {
        (word & !Self::VALID).saturating_sub(Self::CODE_ONE)
    }
    /// Position as a 3-vector.
    pub fn position(&self) -> [f32; 3] {
        [self.pos_r2[0], self.pos_r2[1], self.pos_r2[2]]
    }
    /// Radius R.
    pub fn radius(&self) -> f32 {
        self.pos_r2[3].sqrt()
    }
    /// Object id of the surface the hitpoint lies on.
    pub fn object(&self) -> u32 {
        Self::decode(self.object_code)
    }
    /// Sets the object id.
    pub fn set_object(&mut self, object: u32) {
        self.object_code = Self::code(object);
    }
    /// Pixel index y·width + x.
    pub fn pixel(&self) -> u32 {
        Self::decode(self.pixel_code)
    }
    /// A real hitpoint (not a filler, not a pixel without diffuse surface).
    pub fn is_valid(&self) -> bool {
        self.pixel_code & Self::VALID != 0
    }
    /// Sets the pixel index and whether the hitpoint is real.
    pub fn set_pixel(&mut self, pixel: u32, valid: bool) {
        self.pixel_code = Self::code(pixel) | if valid { Self::VALID } else { 0 };
    }
}

/// A photon stored at a diffuse surface.
#[repr(C, align(16))]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct Photon {
    /// Position (xyz); w unused.
    pub position: [f32; 4],
    /// Carried flux ΔΦ (rgb); w unused.
    pub power: [f32; 4],
    /// Object id of the surface it was stored on.
    pub object: u32,
    /// Path index within its iteration.
    pub path: u32,
    /// Bounce at which it was stored (0 = first hit after emission).
    pub bounce: u32,
    /// Its direction of travel and the normal of the surface it landed on (oriented toward
    /// the side it arrived from), packed ([`ppmlab_clustering::lit_side::pack_side`]): the
    /// lit-side rule reads it.
    pub side: u32,
}

impl Photon {
    /// Position as a 3-vector.
    pub fn pos3(&self) -> [f32; 3] {
        [self.position[0], self.position[1], self.position[2]]
    }
    /// What the partitioners' statistics and the GPU model need of it.
    pub fn site(&self) -> ppmlab_clustering::PhotonSite {
        ppmlab_clustering::PhotonSite {
            position: self.pos3(),
            object: self.object,
            side: self.side,
        }
    }
}

/// A point light (position and power Φ in watts, rgb).
#[repr(C, align(16))]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct PointLight {
    /// Position (w unused).
    pub position: [f32; 4],
    /// Power Φ (rgb; w unused).
    pub power: [f32; 4],
}

/// One entry of the emitter distribution: a triangle (index) or a point light
/// (`triangle == u32::MAX`, `light` indexes the point lights); sampled by `cdf`.
#[repr(C, align(16))]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct Emitter {
    /// Emitted power (rgb) of this emitter: π·A·Le for area lights, Φ for point lights; w: pdf.
    pub power_pdf: [f32; 4],
    /// Cumulative probability up to and including this emitter.
    pub cdf: f32,
    /// Triangle index, or u32::MAX for a point light.
    pub triangle: u32,
    /// Point-light index (when `triangle == u32::MAX`).
    pub light: u32,
    /// Padding.
    pub _pad: u32,
}

/// The pinhole camera as the kernels see it: position, and an orthonormal basis scaled so that
/// `forward + u·right + v·up` spans the image plane for u, v ∈ [-1, 1].
#[repr(C, align(16))]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct CameraData {
    /// Eye position (w unused).
    pub eye: [f32; 4],
    /// Unit viewing direction (w unused).
    pub forward: [f32; 4],
    /// Right vector scaled by tan(fov/2)·aspect (w unused).
    pub right: [f32; 4],
    /// Up vector scaled by tan(fov/2) (w unused).
    pub up: [f32; 4],
}

#[cfg(test)]
mod tests {
    use super::Hitpoint;

    #[test]
    fn coded_words_round_trip_and_are_normal_floats() {
        let top = Hitpoint::MAX_CODED - 1;
        for v in [0, 1, 7, 1 << 23, (1 << 24) + 1, top] {
            let mut h = Hitpoint::default();
            h.set_object(v);
            h.set_pixel(top - v, true);
            assert_eq!((h.object(), h.pixel(), h.is_valid()), (v, top - v, true));
            h.set_pixel(v, false);
            assert_eq!((h.pixel(), h.is_valid()), (v, false));
            // The w lanes the kernels' vector arithmetic also computes meet no denormal.
            for w in [h.object_code, h.pixel_code, h.pixel_code | Hitpoint::VALID] {
                let f = f32::from_bits(w);
                assert!(
                    f.is_normal() && (1.0..65536.0).contains(&f.abs()),
                    "{v}: {f:e}"
                );
            }
        }
    }

    #[test]
    fn a_zeroed_hitpoint_is_object_0_pixel_0_not_valid() {
        let h = Hitpoint::default();
        assert_eq!((h.object(), h.pixel(), h.is_valid()), (0, 0, false));
        assert_eq!(std::mem::size_of::<Hitpoint>(), 64);
    }

    /// The GPU model's hitpoint record (clustering/src/gpu_model: its offsets and size) is this
    /// one's.
    #[test]
    fn the_gpu_models_hitpoint_offsets_are_the_records() {
        use ppmlab_clustering::gpu_model::{count, segments::HITPOINT_BYTES};
        use std::mem::offset_of;
        let at = |o: usize| o as u64;
        assert_eq!(at(offset_of!(Hitpoint, pos_r2)), count::POS_R2);
        assert_eq!(at(offset_of!(Hitpoint, normal_n)), count::NORMAL_N);
        assert_eq!(at(offset_of!(Hitpoint, weight)), count::WEIGHT);
        assert_eq!(at(offset_of!(Hitpoint, object_code)), count::OBJECT);
        assert_eq!(at(offset_of!(Hitpoint, pixel_code)), count::VALID);
        assert_eq!(std::mem::size_of::<Hitpoint>() as u64, HITPOINT_BYTES);
    }
}
