//! The OpenCL backend: eye pass, photon pass with compaction, photon sort by object or by grid
//! cell (histogram, prefix sum, scatter on the device), the seven gather rungs with the
//! progressive update, and synthesis. Kernels live in `kernels/` (one file per stage and rung);
//! stage times come from OpenCL event profiling.

mod budget;
mod counters;
pub mod device;
mod eye;
mod frozen;
pub mod gather;
pub mod grid;
mod photons;
pub mod probe;
pub mod program;
mod util;

use crate::backend::{Backend, Effective, IterationTimes};
use crate::gather_method::GatherMethod;
use crate::pipeline::EyePass;
use crate::pipeline::Gathered;
use crate::pipeline::{FreezeTimes, GatherState};
use crate::scene::Scene;
use crate::settings::RenderSettings;
use crate::types::{BvhNode, Emitter, Hitpoint, Material, Photon, PointLight, Triangle};
use grid::GridHeader;
use ocl::flags::CommandQueueProperties;
use ocl::{Buffer, Context, Device, Event, Kernel, OclPrm, Program, Queue};
use ppmlab_clustering::{WorkgroupLayout, FILLER};
use std::sync::Arc;

pub use crate::pipeline::TestCounts;
pub use device::device_available;
use photons::PhotonBuffers;
pub(crate) use util::ClResult;
pub use util::{event_ms, F4};
use util::{events_ms, make_buffer, round_up};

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
    nodes: Buffer<BvhNode>,
    n_nodes: u32,
    mats: Buffer<Material>,
    emitters: Buffer<Emitter>,
    lights: Buffer<PointLight>,
    grids: Buffer<GridHeader>,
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
    frozen: Option<frozen::Frozen>,
}

impl OpenClBackend {
    /// Creates the backend on device `settings.device`, builds the kernels and uploads the scene.
    pub fn new(scene: Arc<Scene>, settings: &RenderSettings) -> anyhow::Result<Self> {
        Self::with_gather_defines(scene, settings, "")
    }

    /// As [`OpenClBackend::new`], with extra compiler options for the gather program only. For
    /// measurements: `-D LIT_SIDE_OFF=1` drops the lit-side test (wrong results; bench-gather's
    /// `--rule-cost` times each rung with and without it to report what the rule costs).
    pub fn with_gather_defines(
        scene: Arc<Scene>,
        settings: &RenderSettings,
        gather_defines: &str,
    ) -> anyhow::Result<Self> {
        let (platform, device) = device::pick(settings.device)?;
        let (max_wg, local_mem, max_alloc) = device::limits(&device);
        let w = settings.workgroup;
        if w > max_wg {
            anyhow::bail!("--workgroup {w} exceeds the device's maximum workgroup size {max_wg} (CL_DEVICE_MAX_WORK_GROUP_SIZE); expected --workgroup {max_wg} or less");
        }
        let local_need = (w * 32 + w * 8 * 4 + 64) as u64;
        if local_need > local_mem {
            anyhow::bail!(
                "--workgroup {w}: the local-memory gathers need {local_need} bytes of local memory, above the device's {local_mem} bytes (CL_DEVICE_LOCAL_MEM_SIZE); expected a smaller workgroup"
            );
        }
        // Sizes first: refuse what cannot fit before a context or buffer exists.
        let grids_host = crate::pipeline::object_grids(&scene, settings.grid_divisions);
        let (headers, total_cells) = grid::headers(&grids_host)?;
        let (global, cpu) = device::global_memory(&device);
        budget::check(
            &scene,
            settings,
            total_cells as usize,
            headers.len(),
            (global, max_alloc, cpu),
        )?;
        let context = Context::builder()
            .platform(platform)
            .devices(device)
            .build()
            .cl()?;
        let queue = Queue::new(
            &context,
            device,
            Some(CommandQueueProperties::PROFILING_ENABLE),
        )
        .cl()?;
        let opts = program::options(
            settings.distance,
            settings.count_tests,
            device::correctly_rounded(&device),
        );
        let program = program::build_src(&context, device, &opts, program::source_of(false))?;
        let gather_program = program::build_src(
            &context,
            device,
            &format!("{opts}{}{gather_defines} ", program::GATHER_OPTIONS),
            program::source_of(true),
        )?;
        let device_desc = format!(
            "{} ({})",
            device.name().unwrap_or_default(),
            platform.name().unwrap_or_default()
        );
        let q = &queue;
        let tris = make_buffer(
            q,
            max_alloc,
            scene.triangles.len(),
            Some(&scene.triangles),
            "triangles",
        )?;
        let nodes = make_buffer(q, max_alloc, scene.bvh.len(), Some(&scene.bvh), "BVH")?;
        let mats = make_buffer(
            q,
            max_alloc,
            scene.materials.len(),
            Some(&scene.materials),
            "materials",
        )?;
        let emitters = make_buffer(
            q,
            max_alloc,
            scene.emitters.len(),
            Some(&scene.emitters),
            "emitters",
        )?;
        let lights = make_buffer(
            q,
            max_alloc,
            scene.point_lights.len(),
            Some(&scene.point_lights),
            "point lights",
        )?;
        let grids = make_buffer(q, max_alloc, headers.len(), Some(&headers), "grid headers")?;
        let scene_bytes = (scene.triangles.len() * 80
            + scene.bvh.len() * 32
            + scene.materials.len() * 48
            + scene.emitters.len() * 32
            + scene.point_lights.len() * 32
            + headers.len() * 32) as u64;
        let dummy_u32 = make_buffer::<u32>(q, max_alloc, 1, None, "dummy")?;
        let dummy_f4 = make_buffer::<F4>(q, max_alloc, 1, None, "dummy")?;
        Ok(OpenClBackend {
            n_nodes: scene.bvh.len() as u32,
            scene,
            s: settings.clone(),
            device,
            device_desc,
            max_wg,
            max_alloc,
            local_mem,
            queue,
            program,
            gather_program,
            tris,
            nodes,
            mats,
            emitters,
            lights,
            grids,
            total_cells: total_cells as usize,
            scene_bytes,
            slots: Vec::new(),
            host_len: 0,
            hp: None,
            photons: None,
            gathered: None,
            tests: None,
            dummy_u32,
            dummy_f4,
            eye_bytes: 0,
            peak: scene_bytes,
            last_tests: None,
            last_photons: 0,
            frozen: None,
        })
    }

    /// The settings in force.
    pub fn settings(&self) -> &RenderSettings {
        &self.s
    }

    /// Switches the gather rung; call `prepare` again afterwards (the hitpoint layout may change).
    pub fn set_gather(&mut self, g: GatherMethod) {
        self.s.gather = g;
    }

    /// Distance tests of the last gather (only with `count_tests`).
    pub fn last_tests(&self) -> Option<TestCounts> {
        self.last_tests
    }

    /// Device limits: maximum workgroup size, local memory bytes, maximum allocation bytes.
    pub fn limits(&self) -> (usize, u64, u64) {
        (self.max_wg, self.local_mem, self.max_alloc)
    }

    fn live_bytes(&self) -> u64 {
        let hp = self.hp.as_ref().map_or(0, |b| b.len() as u64 * 80);
        let ph = self.photons.as_ref().map_or(0, |p| p.bytes());
        let ga = self
            .gathered
            .as_ref()
            .map_or(0, |(m, _)| m.len() as u64 * 20);
        let te = self.tests.as_ref().map_or(0, |t| t.len() as u64 * 4);
        let fr = self
            .frozen
            .as_ref()
            .map_or(0, |f| f.hitpoints.len() as u64 * 80);
        self.scene_bytes + hp + ph + ga + te + fr + self.eye_bytes + 20
    }

    fn note_peak(&mut self) {
        self.peak = self.peak.max(self.live_bytes());
    }

    fn buffer<T: OclPrm>(
        &self,
        len: usize,
        data: Option<&[T]>,
        what: &str,
    ) -> anyhow::Result<Buffer<T>> {
        make_buffer(&self.queue, self.max_alloc, len, data, what)
    }

    /// A kernel builder on this program and queue.
    pub(crate) fn kernel(&self, name: &str) -> ocl::builders::KernelBuilder<'_> {
        let mut b = Kernel::builder();
        b.program(&self.program)
            .name(name)
            .queue(self.queue.clone());
        b
    }

    /// A kernel builder on the gather program.
    pub(crate) fn gather_kernel(&self, name: &str) -> ocl::builders::KernelBuilder<'_> {
        let mut b = Kernel::builder();
        b.program(&self.gather_program)
            .name(name)
            .queue(self.queue.clone());
        b
    }

    /// Enqueues `k` over `global` items in workgroups of `local`, returning its event.
    pub(crate) fn launch(&self, k: &Kernel, global: usize, local: usize) -> anyhow::Result<Event> {
        if local > self.max_wg {
            anyhow::bail!("workgroup size {local} exceeds the device's maximum workgroup size {} (CL_DEVICE_MAX_WORK_GROUP_SIZE)", self.max_wg);
        }
        if let Ok(ocl::enums::KernelWorkGroupInfoResult::WorkGroupSize(kmax)) =
            k.wg_info(self.device, ocl::enums::KernelWorkGroupInfo::WorkGroupSize)
        {
            if local > kmax {
                anyhow::bail!("workgroup size {local} exceeds kernel {}'s maximum workgroup size {kmax} on this device (CL_KERNEL_WORK_GROUP_SIZE)", k.name().unwrap_or_default());
            }
        }
        let mut ev = Event::empty();
        // SAFETY: every kernel's arguments were set by its builder to buffers sized for `global`.
        unsafe {
            k.cmd()
                .global_work_size(round_up(global, local))
                .local_work_size(local)
                .enew(&mut ev)
                .enq()
                .cl()?;
        }
        Ok(ev)
    }

    /// The photon pass of `iteration` and the sort its rung needs: (photon events, sort events,
    /// stored photons).
    pub(crate) fn photons_for(
        &mut self,
        iteration: u32,
    ) -> anyhow::Result<(Vec<Event>, Vec<Event>, usize)> {
        if self.hp.is_none() {
            anyhow::bail!("OpenCL backend: iterate called before prepare");
        }
        let (pev, n) = self.run_photon_pass(iteration)?;
        let sort_mode = match self.s.gather {
            GatherMethod::Naive | GatherMethod::Local => None,
            GatherMethod::PhotonSorted
            | GatherMethod::HitpointSorted
            | GatherMethod::HitpointSortedLocal => Some(0),
            GatherMethod::Grid | GatherMethod::GridThread => Some(1),
        };
        let sev = match sort_mode {
            Some(m) => self.run_sort(n, m)?,
            None => Vec::new(),
        };
        Ok((pev, sev, n))
    }

    /// One gather over the `n` photons of the last photon pass; mode 0 updates the hitpoints,
    /// mode 1 writes (M, flux) per slot. Returns the gather's device milliseconds; with
    /// `count_tests` the counters are read into `last_tests`.
    pub(crate) fn gather_launch(&mut self, n: usize, mode: u32) -> anyhow::Result<f64> {
        if mode == 1 && self.gathered.is_none() {
            let len = self.slots.len();
            self.gathered = Some((
                self.buffer(len, None, "gathered M")?,
                self.buffer(len, None, "gathered flux")?,
            ));
            self.note_peak();
        }
        if self.s.count_tests
            && self
                .tests
                .as_ref()
                .is_none_or(|t| t.len() != 3 * self.slots.len())
        {
            self.tests = Some(self.buffer(3 * self.slots.len(), None, "test counters")?);
            self.note_peak();
        }
        let gev = gather::launch(self, n, mode)?;
        let gather_ms = event_ms(&gev)?;
        if self.s.count_tests {
            self.last_tests = Some(self.read_tests()?);
        }
        Ok(gather_ms)
    }

    /// Photon pass, sort as the rung needs it and gather (mode as in `gather_launch`). Returns
    /// (photon, sort, gather) milliseconds and stored photons.
    fn run_iteration(
        &mut self,
        iteration: u32,
        mode: u32,
    ) -> anyhow::Result<(f64, f64, f64, usize)> {
        let (pev, sev, n) = self.photons_for(iteration)?;
        let gather_ms = self.gather_launch(n, mode)?;
        Ok((events_ms(&pev)?, events_ms(&sev)?, gather_ms, n))
    }

    /// (M, flux) per slot of the last mode-1 gather, in the order given to `prepare`.
    pub(crate) fn read_gathered(&self) -> anyhow::Result<Vec<Gathered>> {
        let (bm, bf) = self
            .gathered
            .as_ref()
            .ok_or_else(|| anyhow::anyhow!("no gather-only result yet"))?;
        let mut m = vec![0u32; bm.len()];
        bm.read(&mut m).enq().cl()?;
        let mut f = vec![F4::default(); bf.len()];
        bf.read(&mut f).enq().cl()?;
        let mut out = vec![Gathered::default(); self.host_len];
        for (i, &s) in self.slots.iter().enumerate() {
            if s != FILLER {
                out[s as usize] = Gathered {
                    m: m[i],
                    flux: [f[i].0[0], f[i].0[1], f[i].0[2]],
                };
            }
        }
        Ok(out)
    }

    /// Gather only (no update): the photons of `iteration` and (M, flux) per hitpoint, in the
    /// order given to `prepare`. For the exactness tests.
    pub fn gather_only(&mut self, iteration: u32) -> anyhow::Result<(Vec<Photon>, Vec<Gathered>)> {
        self.run_iteration(iteration, 1)?;
        Ok((self.read_photons()?, self.read_gathered()?))
    }

    /// Device time of a kernel that only streams the hitpoint buffer once (the memory floor).
    pub fn stream_floor_ms(&self) -> anyhow::Result<f64> {
        let hp = self
            .hp
            .as_ref()
            .ok_or_else(|| anyhow::anyhow!("prepare first"))?;
        let k = self
            .kernel("stream_hitpoints")
            .arg(hp)
            .arg(self.slots.len() as u32)
            .arg(&self.dummy_f4)
            .build()
            .cl()?;
        let ev = self.launch(&k, self.slots.len(), self.s.workgroup)?;
        event_ms(&ev)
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
        let w = self.s.workgroup;
        self.hp = None;
        self.frozen = None;
        self.gathered = None;
        self.tests = None;
        self.host_len = hitpoints.len();
        let use_layout = self.s.gather.needs_layout();
        let mut objects: Vec<u32> = Vec::new();
        if use_layout {
            if layout.workgroup != w {
                anyhow::bail!(
                    "the layout's workgroup size {} differs from --workgroup {w}",
                    layout.workgroup
                );
            }
            if let Some(&bad) = layout
                .slots
                .iter()
                .find(|&&s| s != FILLER && s as usize >= hitpoints.len())
            {
                anyhow::bail!(
                    "layout slot {bad} is out of range for {} hitpoints",
                    hitpoints.len()
                );
            }
            if layout.slots.iter().filter(|&&s| s != FILLER).count() != hitpoints.len() {
                anyhow::bail!(
                    "the layout does not hold every hitpoint exactly once (gather {} needs one)",
                    self.s.gather
                );
            }
            self.slots = layout.slots.clone();
            objects = layout.groups.iter().map(|g| g.object).collect();
        } else {
            let mut v: Vec<u32> = (0..hitpoints.len() as u32).collect();
            v.resize(round_up(hitpoints.len(), w), FILLER);
            self.slots = v;
        }
        let mut dev = Vec::with_capacity(self.slots.len());
        for (i, &s) in self.slots.iter().enumerate() {
            if s != FILLER {
                dev.push(hitpoints[s as usize]);
            } else {
                let g = i / w;
                let first = self.slots[g * w];
                let mut f = Hitpoint {
                    valid: 0,
                    ..Default::default()
                };
                if first != FILLER {
                    f.pos_r2 = hitpoints[first as usize].pos_r2;
                    f.pos_r2[3] = 0.0;
                }
                f.object = objects.get(g).copied().unwrap_or(if first != FILLER {
                    hitpoints[first as usize].object
                } else {
                    0
                });
                dev.push(f);
            }
        }
        self.hp = Some(self.buffer(dev.len(), Some(&dev), "hitpoints")?);
        self.ensure_photon_buffers()?;
        self.note_peak();
        Ok(())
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
        let hp = self
            .hp
            .as_ref()
            .ok_or_else(|| anyhow::anyhow!("prepare first"))?;
        let mut v = vec![Hitpoint::default(); hp.len()];
        hp.read(&mut v).enq().cl()?;
        let mut out = vec![Hitpoint::default(); self.host_len];
        for (i, &s) in self.slots.iter().enumerate() {
            if s != FILLER {
                out[s as usize] = v[i];
            }
        }
        Ok(out)
    }
    fn synthesize(&mut self, emitted: u64) -> anyhow::Result<(Vec<[f32; 3]>, f64)> {
        let hp = self
            .hp
            .as_ref()
            .ok_or_else(|| anyhow::anyhow!("prepare first"))?;
        let n = self.slots.len();
        let out = self.buffer::<F4>(n, None, "radiance")?;
        let k = self
            .kernel("synthesis")
            .arg(hp)
            .arg(n as u32)
            .arg(emitted as f32)
            .arg(&out)
            .build()
            .cl()?;
        let ev = self.launch(&k, n, self.s.workgroup)?;
        let ms = event_ms(&ev)?;
        let mut v = vec![F4::default(); out.len()];
        out.read(&mut v).enq().cl()?;
        let mut res = vec![[0.0f32; 3]; self.host_len];
        for (i, &s) in self.slots.iter().enumerate() {
            if s != FILLER {
                res[s as usize] = [v[i].0[0], v[i].0[1], v[i].0[2]];
            }
        }
        Ok((res, ms))
    }
    fn device_memory(&self) -> u64 {
        self.peak.max(self.live_bytes())
    }
}
