//! The OpenCL backend: eye pass, photon pass with compaction, photon sort by object or by grid
//! cell (histogram, prefix sum, scatter on the device), the seven gather rungs with the
//! progressive update, and synthesis. Kernels live in `kernels/` (one file per stage and rung);
//! stage times come from OpenCL event profiling.
//!
//! Files by concern: this one holds the backend's state and the [`Backend`] impl; `setup`
//! builds it (limits, memory budget in `budget`, programs, scene upload); `launch` allocates
//! buffers and launches kernels; `iteration` runs an iteration (photons, sort, gather) and
//! frames it (hitpoint slots, read-backs, synthesis); `eye`, `photons`, `gather`, `frozen` are
//! the stages.

mod adaptive;
mod budget;
mod counters;
pub mod device;
mod eye;
mod frozen;
pub mod gather;
pub mod grid;
mod iteration;
mod launch;
mod pair_floor;
mod photon_buffers;
mod photons;
pub mod probe;
pub mod program;
mod scatter;
mod setup;
mod triangle_lanes;
mod util;

use crate::backend::{Backend, Effective, IterationTimes};
use crate::gather_method::GatherMethod;
use crate::pipeline::EyePass;
use crate::pipeline::Gathered;
use crate::pipeline::{FreezeTimes, GatherState};
use crate::scene::Scene;
use crate::settings::RenderSettings;
use crate::types::{Bvh4Node, Emitter, Hitpoint, Material, PointLight, Triangle};
use grid::GridHeader;
use ocl::{Buffer, Device, Program, Queue};
use ppmlab_clustering::WorkgroupLayout;
use std::sync::Arc;

pub use crate::pipeline::TestCounts;
pub use device::device_available;
pub use pair_floor::{ListsDoNotFit, PairFloor};
use photon_buffers::PhotonBuffers;
pub(crate) use util::ClResult;
pub use util::{event_ms, F4};

/// The OpenCL backend's state.
pub struct OpenClBackend {
    scene: Arc<Scene>,
    s: RenderSettings,
    device: Device,
    device_desc: String,
    max_wg: usize,
    max_alloc: u64,
    local_mem: u64,
    queue: Queue,
    program: Program,
    gather_program: Program,
    tris: Buffer<Triangle>,
    /// The triangles' vertices in rows for the leaf test (triangle_lanes.rs) and their stride.
    tri_lanes: Buffer<f32>,
    lane_stride: u32,
    nodes: Buffer<Bvh4Node>,
    n_nodes: u32,
    mats: Buffer<Material>,
    emitters: Buffer<Emitter>,
    lights: Buffer<PointLight>,
    grids: Buffer<GridHeader>,
    /// Per object, the normal of its first triangle (gather::object_normals; grid-packet).
    object_normals: Buffer<F4>,
    /// The fixed per-object grids of the division factor (headers in `grids` unless
    /// grid-adaptive has replaced them: `adaptive`).
    object_grids: Vec<ppmlab_clustering::ObjectGrid>,
    adaptive: Option<adaptive::AdaptiveGrids>,
    /// scatter's hitpoint listing and sums (scatter.rs).
    scatter: Option<scatter::ScatterState>,
    /// Host milliseconds of the last pass's binning (scatter's listing), reported with the sort.
    host_bin_ms: f64,
    /// Each workgroup's object (a layout's), for grid-adaptive's mean radii.
    group_objects: Vec<u32>,
    total_cells: usize,
    scene_bytes: u64,
    /// Device slot → index into the hitpoints given to `prepare`, or FILLER.
    slots: Vec<u32>,
    host_len: usize,
    hp: Option<Buffer<Hitpoint>>,
    photons: Option<PhotonBuffers>,
    gathered: Option<(Buffer<u32>, Buffer<F4>)>,
    tests: Option<Buffer<u32>>,
    dummy_u32: Buffer<u32>,
    dummy_f4: Buffer<F4>,
    eye_bytes: u64,
    peak: u64,
    last_tests: Option<TestCounts>,
    last_photons: usize,
    /// Rays traced by the last photon pass.
    last_photon_rays: u64,
    /// The iteration whose photons the photon buffers hold (stochastic-hash's seed).
    photon_iteration: u32,
    /// Whether the next photon pass reads its photons back (the tests' `photon_pass`,
    /// `gather_only`), and the photons the last such pass read.
    keep_photons: bool,
    kept_photons: Option<Vec<crate::types::Photon>>,
    /// What the device may hold (budget::check), for the photon buffers' growth.
    device_budget: crate::pipeline::memory::Budget,
    frozen: Option<frozen::Frozen>,
}

impl OpenClBackend {
    /// Creates the backend on device `settings.device`, builds the kernels and uploads the scene.
    pub fn new(scene: Arc<Scene>, settings: &RenderSettings) -> anyhow::Result<Self> {
        Self::with_gather_defines(scene, settings, "")
    }

    /// The settings in force.
    pub fn settings(&self) -> &RenderSettings {
        &self.s
    }

    /// Switches the gather rung; call `prepare` again afterwards (the hitpoint layout may change).
    pub fn set_gather(&mut self, g: GatherMethod) {
        self.s.gather = g;
        self.scatter = None;
    }

    /// Rays the last photon pass traced.
    pub fn last_photon_rays(&self) -> u64 {
        self.last_photon_rays
    }

    /// Distance tests of the last gather (only with `count_tests`).
    pub fn last_tests(&self) -> Option<TestCounts> {
        self.last_tests
    }

    /// Device limits: maximum workgroup size, local memory bytes, maximum allocation bytes.
    pub fn limits(&self) -> (usize, u64, u64) {
        (self.max_wg, self.local_mem, self.max_alloc)
    }

    /// Device slots of the current layout (index into the prepared hitpoints, or FILLER).
    pub fn slots(&self) -> &[u32] {
        &self.slots
    }

    /// Number of device hitpoint slots.
    pub(crate) fn n_slots(&self) -> usize {
        self.slots.len()
    }
}

impl Backend for OpenClBackend {
    fn name(&self) -> &str {
        "opencl"
    }
    fn device(&self) -> String {
        self.device_desc.clone()
    }
    fn effective(&self) -> Effective {
        Effective {
            gather: self.s.gather.name().into(),
            distance: self.s.distance.name().into(),
            count_tests: self.s.count_tests,
            grid_divisions: self
                .s
                .grid_divisions
                .clamp(1, ppmlab_clustering::grid::MAX_DIVISIONS),
            layout_used: self.s.gather.needs_layout(),
        }
    }
    fn freeze(
        &mut self,
        state: &GatherState,
        layout: &WorkgroupLayout,
    ) -> anyhow::Result<FreezeTimes> {
        self.freeze_state(state, layout)
    }
    fn gather_frozen(&mut self) -> anyhow::Result<f64> {
        self.gather_frozen_ms()
    }
    fn frozen_result(&mut self) -> anyhow::Result<Vec<Gathered>> {
        self.frozen_gathered()
    }
    fn last_counts(&self) -> Option<crate::pipeline::TestCounts> {
        self.last_tests
    }
    fn eye_pass(&mut self) -> anyhow::Result<(EyePass, f64)> {
        self.run_eye_pass()
    }
    fn prepare(&mut self, hitpoints: &[Hitpoint], layout: &WorkgroupLayout) -> anyhow::Result<()> {
        self.prepare_slots(hitpoints, layout)
    }

    fn iterate(&mut self, iteration: u32) -> anyhow::Result<IterationTimes> {
        let (photon_ms, sort_ms, gather_ms, n) = self.run_iteration(iteration, 0)?;
        Ok(IterationTimes {
            photon_ms,
            sort_ms,
            gather_ms,
            photons_stored: n as u64,
            counts: if self.s.count_tests {
                self.last_tests
            } else {
                None
            },
        })
    }
    fn hitpoints(&mut self) -> anyhow::Result<Vec<Hitpoint>> {
        self.read_hitpoints()
    }

    fn synthesize(&mut self, emitted: u64) -> anyhow::Result<(Vec<[f32; 3]>, f64)> {
        self.run_synthesis(emitted)
    }

    fn device_memory(&self) -> u64 {
        self.peak.max(self.live_bytes())
    }
    fn photon_bytes_per_stored(&self) -> Option<f64> {
        let pb = self.photons.as_ref()?;
        (self.last_photons > 0).then(|| pb.bytes() as f64 / self.last_photons as f64)
    }
}
