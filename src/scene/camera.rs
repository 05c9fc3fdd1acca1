//! The pinhole camera: eye, look-at, up and vertical field of view.

use crate::types::CameraData;
use glam::Vec3;
use serde::{Deserialize, Serialize};

/// A pinhole camera as a scene file states it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Camera {
    /// Eye position.
    pub eye: [f32; 3],
    /// Point looked at.
    pub look_at: [f32; 3],
    /// Up direction.
    #[serde(default = "default_up")]
    pub up: [f32; 3],
    /// Vertical field of view in degrees.
    #[serde(default = "default_fov")]
    pub fov: f32,
}

fn default_up() -> [f32; 3] {
    [0.0, 1.0, 0.0]
}
fn default_fov() -> f32 {
    40.0
}

impl Camera {
    /// Checks the camera is usable, naming the offending field.
    // `!(x > 0.0)` is deliberate: it also rejects NaN.
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    pub fn validate(&self) -> Result<(), String> {
        let all = self
            .eye
            .iter()
            .chain(&self.look_at)
            .chain(&self.up)
            .chain(std::iter::once(&self.fov));
        if all.into_iter().any(|v| !v.is_finite()) {
            return Err("camera values must be finite numbers".into());
        }
        // Relative tests: a camera 1e-9 across is as good as one 1e9 across.
        let (eye, look) = (Vec3::from(self.eye), Vec3::from(self.look_at));
        let f = look - eye;
        let size = eye.abs().max(look.abs()).max_element();
        if !(f.length() > 8.0 * f32::EPSILON * size) || !f.normalize().is_finite() {
            return Err("camera.eye and camera.look_at must differ".into());
        }
        let up = Vec3::from(self.up);
        if !up.normalize().is_finite() {
            return Err("camera.up must not be zero".into());
        }
        if f.normalize().cross(up.normalize()).length() < 1e-6 {
            return Err("camera.up must not be parallel to the viewing direction".into());
        }
        if !(self.fov > 0.0 && self.fov < 180.0) {
            return Err(format!(
                "camera.fov must lie in (0, 180) degrees, got {}",
                self.fov
            ));
        }
        Ok(())
    }

    /// A camera looking down −z at a bounding box so that it fills the view.
    pub fn framing(min: Vec3, max: Vec3) -> Self {
        let center = (min + max) * 0.5;
        // A box of no extent (one point) is framed as if it were a few ulps of its position
        // across: relative, so a tiny scene is framed as tightly as a large one.
        let size = center.abs().max_element().max(f32::MIN_POSITIVE);
        let radius = ((max - min).length() * 0.5).max(size * 1e-6);
        let fov: f32 = 40.0;
        let dist = radius / (fov.to_radians() * 0.5).tan() * 1.1;
        Camera {
            eye: (center + Vec3::Z * dist).into(),
            look_at: center.into(),
            up: default_up(),
            fov,
        }
    }

    /// The kernel-side basis for an image of `width`×`height` pixels.
    pub fn data(&self, width: u32, height: u32) -> CameraData {
        let eye = Vec3::from(self.eye);
        let forward = (Vec3::from(self.look_at) - eye).normalize();
        let right = forward.cross(Vec3::from(self.up)).normalize();
        let up = right.cross(forward);
        let tan = (self.fov.to_radians() * 0.5).tan();
        let aspect = width as f32 / height as f32;
        CameraData {
            eye: eye.extend(0.0).into(),
            forward: forward.extend(0.0).into(),
            right: (right * tan * aspect).extend(0.0).into(),
            up: (up * tan).extend(0.0).into(),
        }
    }
}

/// The primary ray direction through the centre of pixel (x, y); mirrored in `kernels/eye.cl`.
#[inline]
pub fn primary_direction(cam: &CameraData, x: u32, y: u32, width: u32, height: u32) -> Vec3 {
    let u = 2.0 * (x as f32 + 0.5) / width as f32 - 1.0;
    let v = 1.0 - 2.0 * (y as f32 + 0.5) / height as f32;
    let f = Vec3::new(cam.forward[0], cam.forward[1], cam.forward[2]);
    let r = Vec3::new(cam.right[0], cam.right[1], cam.right[2]);
    let up = Vec3::new(cam.up[0], cam.up[1], cam.up[2]);
    (f + r * u + up * v).normalize()
}
