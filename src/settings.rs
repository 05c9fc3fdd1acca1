//! Render settings: every knob of a render, validated with messages that name the flag.

use crate::gather_method::{DistanceMode, GatherMethod};
use serde::{Deserialize, Serialize};

/// Which backend renders.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum BackendKind {
    /// OpenCL when a platform with a device exists, else the CPU.
    #[serde(rename = "auto")]
    Auto,
    /// The CPU reference.
    #[serde(rename = "cpu")]
    Cpu,
    /// OpenCL.
    #[serde(rename = "opencl")]
    OpenCl,
}

impl BackendKind {
    /// Parses "auto", "cpu" or "opencl".
    pub fn parse(s: &str) -> Result<Self, String> {
        match s {
            "auto" => Ok(Self::Auto),
            "cpu" => Ok(Self::Cpu),
            "opencl" => Ok(Self::OpenCl),
            _ => Err(format!(
                "unknown backend '{s}'; expected one of: auto, cpu, opencl"
            )),
        }
    }
    /// The command-line name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Auto => "auto",
            Self::Cpu => "cpu",
            Self::OpenCl => "opencl",
        }
    }
}

impl std::fmt::Display for BackendKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Everything that defines a render: the one settings type, with the one set of defaults
/// ([`Default`]). The command line takes its flags' defaults from here, a checkpoint and an
/// experiment plan embed it, and the CSV row converts from it (`Row::for_run`). Missing fields
/// deserialise to their defaults; unknown ones are refused.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RenderSettings {
    /// Scene: built-in name or path.
    pub scene: String,
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// Photon paths emitted per iteration.
    pub photons: u32,
    /// Iterations.
    pub iterations: u32,
    /// PPM's α (paper eqs. 2–3).
    pub alpha: f32,
    /// Initial radius; None = automatic.
    pub radius: Option<f32>,
    /// Random seed.
    pub seed: u32,
    /// Backend.
    pub backend: BackendKind,
    /// OpenCL device index (over all platforms).
    pub device: usize,
    /// Gather variant (OpenCL).
    pub gather: GatherMethod,
    /// Distance computation (OpenCL).
    pub distance: DistanceMode,
    /// Partitioner name.
    pub partitioner: String,
    /// Workgroup size W.
    pub workgroup: usize,
    /// Grid division factor n (cell width = longest side / n).
    pub grid_divisions: u32,
    /// grid-adaptive and scatter: cell width in mean current radii of the object's hitpoints.
    pub cell_radii: f32,
    /// grid-packet: hitpoint slots per packet, one of `PACKET_LANE_WIDTHS` (4, 8, 16).
    pub packet_lanes: usize,
    /// grid-packet: test only the photons inside the box of the packet's spheres (the packet
    /// box, `--packet-box`), compacted without branches; fewer tests, more work per photon read.
    pub packet_box: bool,
    /// Iterations at which snapshots are written.
    pub snapshots: Vec<u32>,
    /// Write a checkpoint every K iterations.
    pub checkpoint_every: Option<u32>,
    /// Count distance tests on the device (slower; for work-efficiency figures).
    pub count_tests: bool,
}

impl Default for RenderSettings {
    fn default() -> Self {
        RenderSettings {
            scene: "cornell".into(),
            width: 320,
            height: 280,
            photons: 100_000,
            iterations: 64,
            alpha: 0.7,
            radius: None,
            seed: 1,
            backend: BackendKind::Auto,
            device: 0,
            gather: GatherMethod::GridThread,
            distance: DistanceMode::Manual,
            partitioner: "hilbert".into(),
            workgroup: 64,
            grid_divisions: 40,
            cell_radii: ppmlab_clustering::adaptive_grid::DEFAULT_CELL_RADII,
            packet_lanes: ppmlab_clustering::gather_method::PACKET_LANES,
            packet_box: false,
            snapshots: Vec::new(),
            checkpoint_every: None,
            count_tests: false,
        }
    }
}

pub use crate::pipeline::memory::{BYTES_PER_PIXEL, MAX_RENDER_BYTES};

/// The largest radius whose square f32 holds (R² overflows above about 1.8e19).
pub const MAX_RADIUS: f32 = 1.8e19;
/// The smallest radius whose square is a normal f32 (R² underflows below about 1.1e-19).
pub const MIN_RADIUS: f32 = 1.1e-19;

/// How validation names a setting: `--photons` on the command line, or a scene file's
/// `[render]` key.
pub type Namer<'a> = &'a dyn Fn(&str) -> String;

/// The command-line flag of a settings field (`grid_divisions` → `--grid-divisions`).
pub fn flag_name(field: &str) -> String {
    format!("--{}", field.replace('_', "-"))
}

impl RenderSettings {
    /// Checks every value, naming the flag and what was expected.
    pub fn validate(&self) -> Result<(), String> {
        self.validate_named(&flag_name)
    }

    /// [`RenderSettings::validate`], naming each setting with `name` (given the field name).
    // `!(x > 0.0)` is deliberate: it also rejects NaN.
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    pub fn validate_named(&self, name: Namer) -> Result<(), String> {
        if self.width == 0 || self.height == 0 {
            return Err(format!(
                "{} and {} must be at least 1, got {}×{}",
                name("width"),
                name("height"),
                self.width,
                self.height
            ));
        }
        let need = crate::pipeline::memory::pixel_bytes(self);
        if need > MAX_RENDER_BYTES as u128 {
            return Err(format!(
                "{} {} {} {} would need about {:.1} GiB for hitpoints and images, above the {} GiB limit; expected a smaller image",
                name("width"),
                self.width,
                name("height"),
                self.height,
                need as f64 / (1u64 << 30) as f64,
                MAX_RENDER_BYTES >> 30
            ));
        }
        if self.photons == 0 {
            return Err(format!("{} must be at least 1", name("photons")));
        }
        if self.iterations == 0 {
            return Err(format!("{} must be at least 1", name("iterations")));
        }
        if !(self.alpha > 0.0 && self.alpha <= 1.0) {
            return Err(format!(
                "{} must lie in (0, 1], got {}",
                name("alpha"),
                self.alpha
            ));
        }
        if let Some(r) = self.radius {
            if !(r > 0.0 && r.is_finite()) {
                return Err(format!(
                    "{} must be a positive finite number, got {r:?}",
                    name("radius")
                ));
            }
            if !(MIN_RADIUS..=MAX_RADIUS).contains(&r) {
                return Err(format!(
                    "{} {r:?}: R² = {:e} does not fit f32 as a normal number; expected a radius in [{MIN_RADIUS:e}, {MAX_RADIUS:e}] (the scene's size is the natural scale)",
                    name("radius"),
                    r as f64 * r as f64
                ));
            }
        }
        if self.workgroup == 0 || !self.workgroup.is_power_of_two() {
            return Err(format!(
                "{} must be a power of two (1, 2, 4, … 1024), got {}",
                name("workgroup"),
                self.workgroup
            ));
        }
        let widths = ppmlab_clustering::gather_method::PACKET_LANE_WIDTHS;
        if !widths.contains(&self.packet_lanes) {
            return Err(format!(
                "{} must be one of {widths:?} (the packet widths grid-packet's kernel is built \
                 for), got {}",
                name("packet_lanes"),
                self.packet_lanes
            ));
        }
        if self.packet_box && !self.gather.packets() {
            return Err(format!(
                "{}: the packet box is grid-packet's; the gather is {}",
                name("packet_box"),
                self.gather
            ));
        }
        packet_workgroup_rule(self.gather, self.workgroup, self.packet_lanes)
            .map_err(|e| format!("{} {}: {e}", name("workgroup"), self.workgroup))?;
        if self.grid_divisions == 0 {
            return Err(format!("{} must be at least 1", name("grid_divisions")));
        }
        let max_div = ppmlab_clustering::grid::MAX_DIVISIONS;
        if self.grid_divisions > max_div {
            return Err(format!(
                "{} {}: the object grids allow at most {max_div} divisions per axis (a grid of \
                 {max_div}³ cells already takes 4 GiB of sort ranges per object); expected 1..={max_div}",
                name("grid_divisions"),
                self.grid_divisions
            ));
        }
        if !(self.cell_radii.is_finite() && self.cell_radii >= 0.125 && self.cell_radii <= 64.0) {
            return Err(format!(
                "{} {}: expected a cell width of 0.125 to 64 mean radii",
                name("cell_radii"),
                self.cell_radii
            ));
        }
        if let Some(0) = self.checkpoint_every {
            return Err(format!("{} must be at least 1", name("checkpoint_every")));
        }
        if let Some(&bad) = self
            .snapshots
            .iter()
            .find(|&&k| k == 0 || k > self.iterations)
        {
            return Err(format!(
                "{} {bad}: snapshot iterations must lie in 1..={} (the iterations)",
                name("snapshots"),
                self.iterations
            ));
        }
        Ok(())
    }

    /// [`RenderSettings::validate`], then what depends on the scene as well: the photon sums
    /// must fit f32 ([`crate::pipeline::limits::check_flux`]) and, when the CPU backend will
    /// run, its host memory must fit the budget ([`crate::pipeline::memory`]; the OpenCL
    /// backend checks its device when it starts).
    pub fn validate_for(&self, scene: &crate::scene::Scene) -> Result<(), String> {
        self.validate_for_named(scene, &flag_name)
    }

    /// [`RenderSettings::validate_for`], naming each setting with `name`.
    pub fn validate_for_named(
        &self,
        scene: &crate::scene::Scene,
        name: Namer,
    ) -> Result<(), String> {
        use crate::pipeline::memory;
        self.validate_named(name)?;
        crate::pipeline::limits::check_flux(scene, self, name)?;
        let cpu = match self.backend {
            BackendKind::Cpu => true,
            BackendKind::OpenCl => false,
            BackendKind::Auto => !crate::opencl::device_available(),
        };
        let e = memory::host_estimate(scene, self, cpu);
        let what = if cpu {
            "the CPU backend's host memory"
        } else {
            "the host side of the render"
        };
        memory::check(&e, &memory::host_budget()?, what, self, name)
    }
}

/// The packet rung's rule (checked by [`RenderSettings::validate`] and again at launch, since a
/// bench switches rungs on one backend): a workgroup of `workgroup` slots holds whole packets of
/// `lanes`.
pub fn packet_workgroup_rule(
    gather: GatherMethod,
    workgroup: usize,
    lanes: usize,
) -> Result<(), String> {
    if gather.packets() && !workgroup.is_multiple_of(lanes.max(1)) {
        return Err(format!(
            "{gather} gathers packets of {lanes} slots of one workgroup; expected a workgroup of \
             {lanes} or more"
        ));
    }
    Ok(())
}
