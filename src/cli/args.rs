//! Flags shared by several subcommands.

use crate::gather_method::{DistanceMode, GatherMethod};
use crate::scene::{RenderDefaults, Scene};
use crate::settings::{BackendKind, RenderSettings};
use anyhow::Context;
use std::path::{Path, PathBuf};

/// Scene and image-size flags.
#[derive(clap::Args, Debug, Clone)]
pub struct SceneArgs {
    /// Built-in scene name (cornell, cornell-caustics, furnace), an .obj or a .toml scene file.
    #[arg(long, default_value_t = RenderSettings::default().scene)]
    pub scene: String,
    /// Image width in pixels (default: the scene's, else RenderSettings::default()).
    #[arg(long)]
    pub width: Option<u32>,
    /// Image height in pixels (default: the scene's, else RenderSettings::default()).
    #[arg(long)]
    pub height: Option<u32>,
}

/// The layout flags (partitioner, W, grid) and the seed, shared by `render` and `partition`.
#[derive(clap::Args, Debug, Clone)]
pub struct LayoutArgs {
    /// Hitpoint partitioner (see the clustering crate's registry).
    #[arg(long, default_value_t = RenderSettings::default().partitioner)]
    pub partitioner: String,
    /// Workgroup size W (a power of two).
    #[arg(long, default_value_t = RenderSettings::default().workgroup)]
    pub workgroup: usize,
    /// Grid division factor n: cell width = the object's longest side / n (40 gives cells of
    /// about 2·R0 on `cornell` with 100k photons per iteration).
    #[arg(long, default_value_t = RenderSettings::default().grid_divisions)]
    pub grid_divisions: u32,
    /// grid-adaptive and scatter: cell width in mean current radii of each object's hitpoints.
    #[arg(long, default_value_t = RenderSettings::default().cell_radii)]
    pub cell_radii: f32,
    /// grid-packet: hitpoint slots per packet (4, 8 or 16 vector lanes).
    #[arg(long, default_value_t = RenderSettings::default().packet_lanes)]
    pub packet_lanes: usize,
    /// grid-packet: test only the photons inside the box of each packet's spheres.
    #[arg(long)]
    pub packet_box: bool,
    /// Random seed.
    #[arg(long, default_value_t = RenderSettings::default().seed)]
    pub seed: u32,
}

/// Every render flag.
#[derive(clap::Args, Debug, Clone)]
pub struct RenderFlags {
    /// Scene and size.
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Photon paths emitted per iteration.
    #[arg(long)]
    pub photons: Option<u32>,
    /// Iterations.
    #[arg(long)]
    pub iterations: Option<u32>,
    /// PPM's α in (0, 1] (paper eqs. 2–3).
    #[arg(long, allow_negative_numbers = true)]
    pub alpha: Option<f32>,
    /// Initial radius R0 (default: automatic from the pixel footprint and scene area).
    #[arg(long, allow_negative_numbers = true)]
    pub radius: Option<f32>,
    /// Backend: auto (OpenCL when a device exists), cpu or opencl.
    #[arg(long, default_value_t = RenderSettings::default().backend, value_parser = BackendKind::parse)]
    pub backend: BackendKind,
    /// OpenCL device index, as `ppmlab devices` lists them.
    #[arg(long, default_value_t = RenderSettings::default().device)]
    pub device: usize,
    /// Gather variant: naive, local, photon-sorted, hitpoint-sorted, hitpoint-sorted-local, grid, grid-thread, grid-adaptive, grid-packet, stochastic-hash, scatter.
    #[arg(long, default_value_t = RenderSettings::default().gather, value_parser = GatherMethod::parse)]
    pub gather: GatherMethod,
    /// Distance computation in the kernels: builtin (OpenCL distance()) or manual (squared).
    #[arg(long, default_value_t = RenderSettings::default().distance, value_parser = DistanceMode::parse)]
    pub distance: DistanceMode,
    /// Layout and seed.
    #[command(flatten)]
    pub layout: LayoutArgs,
    /// Iterations at which to write snapshots, comma-separated (e.g. 1,10,100).
    #[arg(long, value_delimiter = ',')]
    pub snapshots: Vec<u32>,
    /// Write a checkpoint every K iterations.
    #[arg(long)]
    pub checkpoint_every: Option<u32>,
    /// Count distance tests on the device (slower; for work-efficiency figures).
    #[arg(long)]
    pub count_tests: bool,
}

impl RenderFlags {
    /// Loads the scene and resolves the settings (flags over scene defaults over built-in
    /// defaults), validated.
    pub fn resolve(&self) -> anyhow::Result<(Scene, RenderSettings)> {
        let scene = crate::scene::file::load_scene(&self.scene.scene)?;
        let d = &scene.defaults;
        let base = RenderSettings::default();
        let s = RenderSettings {
            scene: self.scene.scene.clone(),
            width: self.scene.width.or(d.width).unwrap_or(base.width),
            height: self.scene.height.or(d.height).unwrap_or(base.height),
            photons: self.photons.or(d.photons).unwrap_or(base.photons),
            iterations: self.iterations.or(d.iterations).unwrap_or(base.iterations),
            alpha: self.alpha.or(d.alpha).unwrap_or(base.alpha),
            radius: self.radius.or(d.radius),
            seed: self.layout.seed,
            backend: self.backend,
            device: self.device,
            gather: self.gather,
            distance: self.distance,
            partitioner: self.layout.partitioner.clone(),
            workgroup: self.layout.workgroup,
            grid_divisions: self.layout.grid_divisions,
            cell_radii: self.layout.cell_radii,
            packet_lanes: self.layout.packet_lanes,
            packet_box: self.layout.packet_box,
            snapshots: self.snapshots.clone(),
            checkpoint_every: self.checkpoint_every,
            count_tests: self.count_tests,
        };
        let given = |field: &str| match field {
            "width" => self.scene.width.is_some(),
            "height" => self.scene.height.is_some(),
            "photons" => self.photons.is_some(),
            "iterations" => self.iterations.is_some(),
            "alpha" => self.alpha.is_some(),
            "radius" => self.radius.is_some(),
            _ => true,
        };
        let name = scene_namer(&self.scene.scene, d, &given);
        let checked = s.validate_for_named(&scene, &name);
        drop(name);
        checked.map_err(anyhow::Error::msg)?;
        Ok((scene, s))
    }
}

/// How validation names a setting resolved from flags over a scene file's `[render]` table: the
/// scene file and key (`room.toml: [render] photons`) when the value came from there, else the
/// flag. `given(field)`: whether its flag was given.
pub fn scene_namer<'a>(
    spec: &'a str,
    defaults: &'a RenderDefaults,
    given: &'a dyn Fn(&str) -> bool,
) -> impl Fn(&str) -> String + 'a {
    move |field: &str| {
        let from_scene = match field {
            "width" => defaults.width.is_some(),
            "height" => defaults.height.is_some(),
            "photons" => defaults.photons.is_some(),
            "iterations" => defaults.iterations.is_some(),
            "alpha" => defaults.alpha.is_some(),
            "radius" => defaults.radius.is_some(),
            _ => false,
        };
        if from_scene && !given(field) {
            format!("{spec}: [render] {field}")
        } else {
            crate::settings::flag_name(field)
        }
    }
}

/// Creates the output directory (and checks it can be written), naming the flag on failure.
pub fn prepare_out_dir(dir: &Path) -> anyhow::Result<PathBuf> {
    std::fs::create_dir_all(dir).with_context(|| {
        format!(
            "--out {}: cannot create the output directory",
            dir.display()
        )
    })?;
    let probe = dir.join(".ppmlab-write-test");
    std::fs::write(&probe, b"").with_context(|| {
        format!(
            "--out {}: the output directory cannot be written",
            dir.display()
        )
    })?;
    let _ = std::fs::remove_file(probe);
    Ok(dir.to_path_buf())
}

/// Prints the scene's warnings to stderr.
pub fn print_warnings(warnings: &[String]) {
    for w in warnings {
        eprintln!("warning: {w}");
    }
}
