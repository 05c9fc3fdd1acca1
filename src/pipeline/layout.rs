//! From the eye pass to the layout: the initial radius, the partitioners' view of the hitpoints,
//! the per-object grids (paper §4) and the workgroup layout with its statistics.

use super::EyePass;
use crate::ppm;
use crate::scene::Scene;
use crate::settings::RenderSettings;
use crate::stats::median;
use crate::types::Hitpoint;
use ppmlab_clustering::{
    HitpointSite, LayoutStats, ObjectGrid, PartitionerConfig, Registry, WorkgroupLayout,
};
use std::time::Instant;

/// The median pixel footprint at the hitpoints (the width a pixel covers at its hitpoint's
/// distance); the scene's diagonal over the image height when the camera sees no hitpoint.
pub fn median_footprint(scene: &Scene, s: &RenderSettings, eye: &EyePass) -> f32 {
    let tan = (scene.camera.fov.to_radians() * 0.5).tan();
    let mut fp: Vec<f64> = eye
        .distances
        .iter()
        .map(|&d| (d * 2.0 * tan / s.height as f32) as f64)
        .collect();
    if fp.is_empty() {
        fp.push(scene.diagonal() as f64 / s.height as f64);
    }
    median(&fp) as f32
}

/// The initial radius: the setting, or automatic from the pixel footprint and scene area.
pub fn initial_radius(scene: &Scene, s: &RenderSettings, eye: &EyePass) -> f32 {
    if let Some(r) = s.radius {
        return r;
    }
    ppm::auto_radius(
        median_footprint(scene, s, eye),
        scene.diffuse_area(),
        s.photons,
    )
}

/// Partitioner inputs for the hitpoints.
pub fn sites(hitpoints: &[Hitpoint]) -> Vec<HitpointSite> {
    hitpoints
        .iter()
        .map(|h| HitpointSite {
            position: h.position(),
            object: h.object(),
            radius: h.radius(),
            normal: [h.normal_n[0], h.normal_n[1], h.normal_n[2]],
        })
        .collect()
}

/// The per-object uniform grids (paper §4) over the objects' bounding boxes.
pub fn object_grids(scene: &Scene, divisions: u32) -> Vec<ObjectGrid> {
    scene
        .objects
        .iter()
        .map(|o| ObjectGrid::new(o.min, o.max, divisions))
        .collect()
}

/// Builds the workgroup layout with the configured partitioner, and its statistics.
pub fn build_layout(
    scene: &Scene,
    s: &RenderSettings,
    hitpoints: &[Hitpoint],
    registry: &Registry,
) -> anyhow::Result<(WorkgroupLayout, LayoutStats, serde_json::Value)> {
    let cfg = PartitionerConfig {
        workgroup: s.workgroup,
        seed: s.seed as u64,
        grid_divisions: s.grid_divisions,
        ..Default::default()
    };
    let p = registry
        .build(&s.partitioner, &cfg)
        .map_err(|e| anyhow::anyhow!("--partitioner {}: {e}", s.partitioner))?;
    let site_list = sites(hitpoints);
    let t = Instant::now();
    let layout = if site_list.is_empty() {
        WorkgroupLayout::from_groups(s.workgroup, Vec::new())
    } else {
        p.partition(&site_list)
            .map_err(|e| anyhow::anyhow!("partitioner {}: {e}", s.partitioner))?
    };
    let build_ms = t.elapsed().as_secs_f64() * 1e3;
    let stats = LayoutStats::compute(
        &layout,
        &site_list,
        &object_grids(scene, s.grid_divisions),
        None,
        build_ms,
        p.name(),
    );
    Ok((
        layout,
        stats,
        serde_json::to_value(p.params()).unwrap_or_default(),
    ))
}
