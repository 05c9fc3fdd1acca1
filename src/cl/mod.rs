//! The OpenCL backend: eye pass, photon pass with compaction, photon sort by object or by grid
//! cell (histogram, prefix sum, scatter on the device), the seven gather rungs with the
//! progressive update, and synthesis. Kernels live in `kernels/` (one file per stage and rung);
//! stage times come from OpenCL event profiling.

pub mod device;
pub mod gather;
pub mod grid;
pub mod probe;
pub mod program;

use crate::backend::{Backend, IterationTimes};
use crate::cpu::eye::EyeSample;
use crate::cpu::gather::Gathered;
use crate::cpu::photon::MAX_PHOTON_BOUNCES;
use crate::gather_method::GatherMethod;
use crate::scene::Scene;
use crate::settings::RenderSettings;
use crate::types::{BvhNode, CameraData, Emitter, Hitpoint, Material, Photon, PointLight, Triangle};
use bytemuck::{Pod, Zeroable};
use grid::GridHeader;
use ocl::enums::ProfilingInfo;
use ocl::flags::{CommandQueueProperties, MemFlags};
use ocl::{Buffer, Context, Device, Event, Kernel, OclPrm, Program, Queue};
use ppmlab_clustering::{WorkgroupLayout, FILLER};
use std::sync::Arc;

pub use device::device_available;

/// A float4 as the kernels see it.
#[repr(C, align(16))]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct F4(pub [f32; 4]);

// SAFETY: all of these are `#[repr(C)]` plain data (bytemuck::Pod), mirrored in kernels/types.h.
unsafe impl OclPrm for F4 {}
unsafe impl OclPrm for GridHeader {}
unsafe impl OclPrm for Hitpoint {}
unsafe impl OclPrm for Photon {}
unsafe impl OclPrm for Triangle {}
unsafe impl OclPrm for BvhNode {}
unsafe impl OclPrm for Material {}
unsafe impl OclPrm for Emitter {}
unsafe impl OclPrm for PointLight {}
unsafe impl OclPrm for CameraData {}

/// Scan kernels' thread count (kernels/sort.cl SCAN_THREADS).
const SCAN_THREADS: usize = 256;

/// Converts ocl's errors into anyhow's.
pub(crate) trait ClResult<T> {
    fn cl(self) -> anyhow::Result<T>;
}
impl<T, E: std::fmt::Display> ClResult<T> for Result<T, E> {
    fn cl(self) -> anyhow::Result<T> {
        self.map_err(|e| anyhow::anyhow!("OpenCL: {e}"))
    }
}

/// Milliseconds a finished command took on the device (event profiling).
pub fn event_ms(ev: &Event) -> anyhow::Result<f64> {
    ev.wait_for().cl()?;
    let s = ev.profiling_info(ProfilingInfo::Start).cl()?.time().cl()?;
    let e = ev.profiling_info(ProfilingInfo::End).cl()?.time().cl()?;
    Ok(e.saturating_sub(s) as f64 * 1e-6)
}

fn events_ms(evs: &[Event]) -> anyhow::Result<f64> {
    evs.iter().map(event_ms).sum()
}

/// Per-iteration photon buffers.
struct PhotonBuffers {
    paths: usize,
    slots: Buffer<Photon>,
    masks: Buffer<u32>,
    counts: Buffer<u32>,
    offsets: Buffer<u32>,
    partial: Buffer<u32>,
    pos: Buffer<F4>,
    pow: Buffer<F4>,
    keys: Buffer<u32>,
    spos: Buffer<F4>,
    spow: Buffer<F4>,
    hist: Buffer<u32>,
    start: Buffer<u32>,
    cursor: Buffer<u32>,
    keys_len: usize,
}

impl PhotonBuffers {
    fn bytes(&self) -> u64 {
        let cap = self.paths * MAX_PHOTON_BOUNCES as usize;
        (cap * 48 + self.paths * 12 + 4 + SCAN_THREADS * 4 + cap * (16 * 4 + 4) + self.keys_len * 12 + 4) as u64
    }
}

/// Distance tests counted by the last gather (with `count_tests`).
#[derive(Clone, Copy, Debug, Default, serde::Serialize)]
pub struct TestCounts {
    /// Distance tests performed for real hitpoints.
    pub tests: u64,
    /// Photons found within R (the ideal number of tests).
    pub hits: u64,
    /// Real hitpoints.
    pub hitpoints: u64,
}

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
}

/// Creates a read-write buffer of `len` (at least 1) elements, refusing it when it exceeds the
/// device's maximum allocation.
fn make_buffer<T: OclPrm>(queue: &Queue, max_alloc: u64, len: usize, data: Option<&[T]>, what: &str) -> anyhow::Result<Buffer<T>> {
    let len = len.max(1);
    let bytes = (len * std::mem::size_of::<T>()) as u64;
    if max_alloc > 0 && bytes > max_alloc {
        anyhow::bail!(
            "{what}: a device buffer of {:.1} MiB exceeds the device's maximum allocation of {:.1} MiB (CL_DEVICE_MAX_MEM_ALLOC_SIZE); expected fewer pixels or photons",
            bytes as f64 / 1048576.0,
            max_alloc as f64 / 1048576.0
        );
    }
    let mut b = Buffer::<T>::builder();
    b = b.queue(queue.clone()).len(len).flags(MemFlags::new().read_write());
    match data {
        Some(d) if d.len() == len => b = b.copy_host_slice(d),
        Some(d) if !d.is_empty() => anyhow::bail!("{what}: internal size mismatch"),
        _ if std::mem::size_of::<T>().is_power_of_two() => b = b.fill_val(T::default()),
        _ => {
            // clEnqueueFillBuffer needs a power-of-two pattern; upload zeros instead.
            let zeros = vec![T::default(); len];
            return b.copy_host_slice(&zeros).build().cl();
        }
    }
    b.build().cl()
}

fn round_up(n: usize, w: usize) -> usize {
    n.div_ceil(w).max(1) * w
}

impl OpenClBackend {
    /// Creates the backend on device `settings.device`, builds the kernels and uploads the scene.
    pub fn new(scene: Arc<Scene>, settings: &RenderSettings) -> anyhow::Result<Self> {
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
        let context = Context::builder().platform(platform).devices(device).build().cl()?;
        let queue = Queue::new(&context, device, Some(CommandQueueProperties::PROFILING_ENABLE)).cl()?;
        let opts = program::options(settings.distance, settings.count_tests, device::correctly_rounded(&device));
        let program = program::build_src(&context, device, &opts, program::source_of(false))?;
        let gather_program = program::build_src(&context, device, &format!("{opts}{}", program::GATHER_OPTIONS), program::source_of(true))?;
        let device_desc = format!("{} ({})", device.name().unwrap_or_default(), platform.name().unwrap_or_default());
        let grids_host = crate::render::object_grids(&scene, settings.grid_divisions);
        let (headers, total_cells) = grid::headers(&grids_host)?;
        let q = &queue;
        let tris = make_buffer(q, max_alloc, scene.triangles.len(), Some(&scene.triangles), "triangles")?;
        let nodes = make_buffer(q, max_alloc, scene.bvh.len(), Some(&scene.bvh), "BVH")?;
        let mats = make_buffer(q, max_alloc, scene.materials.len(), Some(&scene.materials), "materials")?;
        let emitters = make_buffer(q, max_alloc, scene.emitters.len(), Some(&scene.emitters), "emitters")?;
        let lights = make_buffer(q, max_alloc, scene.point_lights.len(), Some(&scene.point_lights), "point lights")?;
        let grids = make_buffer(q, max_alloc, headers.len(), Some(&headers), "grid headers")?;
        let scene_bytes = (scene.triangles.len() * 80 + scene.bvh.len() * 32 + scene.materials.len() * 48 + scene.emitters.len() * 32 + scene.point_lights.len() * 32 + headers.len() * 32) as u64;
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
        let ga = self.gathered.as_ref().map_or(0, |(m, _)| m.len() as u64 * 20);
        let te = self.tests.as_ref().map_or(0, |t| t.len() as u64 * 4);
        self.scene_bytes + hp + ph + ga + te + self.eye_bytes + 20
    }

    fn note_peak(&mut self) {
        self.peak = self.peak.max(self.live_bytes());
    }

    fn buffer<T: OclPrm>(&self, len: usize, data: Option<&[T]>, what: &str) -> anyhow::Result<Buffer<T>> {
        make_buffer(&self.queue, self.max_alloc, len, data, what)
    }

    /// A kernel builder on this program and queue.
    pub(crate) fn kernel(&self, name: &str) -> ocl::builders::KernelBuilder<'_> {
        let mut b = Kernel::builder();
        b.program(&self.program).name(name).queue(self.queue.clone());
        b
    }

    /// A kernel builder on the gather program.
    pub(crate) fn gather_kernel(&self, name: &str) -> ocl::builders::KernelBuilder<'_> {
        let mut b = Kernel::builder();
        b.program(&self.gather_program).name(name).queue(self.queue.clone());
        b
    }

    /// Enqueues `k` over `global` items in workgroups of `local`, returning its event.
    pub(crate) fn launch(&self, k: &Kernel, global: usize, local: usize) -> anyhow::Result<Event> {
        if local > self.max_wg {
            anyhow::bail!("workgroup size {local} exceeds the device's maximum workgroup size {} (CL_DEVICE_MAX_WORK_GROUP_SIZE)", self.max_wg);
        }
        if let Ok(ocl::enums::KernelWorkGroupInfoResult::WorkGroupSize(kmax)) = k.wg_info(self.device, ocl::enums::KernelWorkGroupInfo::WorkGroupSize) {
            if local > kmax {
                anyhow::bail!("workgroup size {local} exceeds kernel {}'s maximum workgroup size {kmax} on this device (CL_KERNEL_WORK_GROUP_SIZE)", k.name().unwrap_or_default());
            }
        }
        let mut ev = Event::empty();
        // SAFETY: every kernel's arguments were set by its builder to buffers sized for `global`.
        unsafe {
            k.cmd().global_work_size(round_up(global, local)).local_work_size(local).enew(&mut ev).enq().cl()?;
        }
        Ok(ev)
    }

    /// Exclusive scan of `n` values of `input` into `out` (n + 1 entries, out[n] = total).
    fn scan(&self, input: &Buffer<u32>, n: usize, partial: &Buffer<u32>, out: &Buffer<u32>) -> anyhow::Result<Vec<Event>> {
        let k1 = self.kernel("scan_partial").arg(input).arg(n as u32).arg(partial).build().cl()?;
        let e1 = self.launch(&k1, SCAN_THREADS, 64)?;
        let k2 = self.kernel("scan_final").arg(input).arg(n as u32).arg(partial).arg(out).build().cl()?;
        let e2 = self.launch(&k2, SCAN_THREADS, 64)?;
        Ok(vec![e1, e2])
    }

    fn ensure_photon_buffers(&mut self) -> anyhow::Result<()> {
        let paths = self.s.photons as usize;
        let keys_len = self.total_cells.max(self.scene.objects.len()).max(1);
        if self.photons.as_ref().is_some_and(|p| p.paths == paths && p.keys_len == keys_len) {
            return Ok(());
        }
        self.photons = None;
        let cap = paths * MAX_PHOTON_BOUNCES as usize;
        let pb = PhotonBuffers {
            paths,
            slots: self.buffer(cap, None, "photon slots")?,
            masks: self.buffer(paths, None, "photon masks")?,
            counts: self.buffer(paths, None, "photon counts")?,
            offsets: self.buffer(paths + 1, None, "photon offsets")?,
            partial: self.buffer(SCAN_THREADS, None, "scan partials")?,
            pos: self.buffer(cap, None, "photon positions")?,
            pow: self.buffer(cap, None, "photon powers")?,
            keys: self.buffer(cap, None, "photon keys")?,
            spos: self.buffer(cap, None, "sorted photon positions")?,
            spow: self.buffer(cap, None, "sorted photon powers")?,
            hist: self.buffer(keys_len, None, "sort histogram")?,
            start: self.buffer(keys_len + 1, None, "sort ranges")?,
            cursor: self.buffer(keys_len, None, "sort cursors")?,
            keys_len,
        };
        self.photons = Some(pb);
        self.note_peak();
        Ok(())
    }

    /// The photon pass of `iteration` with compaction; returns (events, stored photons).
    fn run_photon_pass(&mut self, iteration: u32) -> anyhow::Result<(Vec<Event>, usize)> {
        self.ensure_photon_buffers()?;
        let pb = self.photons.as_ref().expect("photon buffers");
        let paths = pb.paths;
        let w = self.s.workgroup;
        let k = self
            .kernel("photon_pass")
            .arg(&self.tris)
            .arg(&self.nodes)
            .arg(self.n_nodes)
            .arg(&self.mats)
            .arg(&self.emitters)
            .arg(self.scene.emitters.len() as u32)
            .arg(&self.lights)
            .arg(self.s.seed)
            .arg(iteration)
            .arg(paths as u32)
            .arg(self.scene.epsilon())
            .arg(&pb.slots)
            .arg(&pb.masks)
            .arg(&pb.counts)
            .build()
            .cl()?;
        let mut evs = vec![self.launch(&k, paths, w)?];
        evs.extend(self.scan(&pb.counts, paths, &pb.partial, &pb.offsets)?);
        let kc = self.kernel("photon_compact").arg(&pb.slots).arg(&pb.masks).arg(&pb.offsets).arg(paths as u32).arg(&pb.pos).arg(&pb.pow).build().cl()?;
        evs.push(self.launch(&kc, paths, w)?);
        let mut total = [0u32];
        pb.offsets.read(&mut total[..]).offset(paths).len(1).enq().cl()?;
        self.last_photons = total[0] as usize;
        Ok((evs, total[0] as usize))
    }

    /// Sorts the photons by object (mode 0) or by global grid cell (mode 1).
    fn run_sort(&self, n: usize, mode: u32) -> anyhow::Result<Vec<Event>> {
        let pb = self.photons.as_ref().expect("photon buffers");
        let keys_len = if mode == 1 { self.total_cells.max(1) } else { self.scene.objects.len().max(1) };
        let w = self.s.workgroup;
        let mut evs = Vec::new();
        let mut ev = Event::empty();
        pb.hist.cmd().fill(0u32, Some(keys_len)).enew(&mut ev).enq().cl()?;
        evs.push(ev);
        if n > 0 {
            let k = self.kernel("sort_keys").arg(&pb.pos).arg(n as u32).arg(mode).arg(&self.grids).arg(&pb.keys).arg(&pb.hist).build().cl()?;
            evs.push(self.launch(&k, n, w)?);
        }
        evs.extend(self.scan(&pb.hist, keys_len, &pb.partial, &pb.start)?);
        let mut ev = Event::empty();
        pb.start.cmd().copy(&pb.cursor, Some(0), Some(keys_len)).enew(&mut ev).enq().cl()?;
        evs.push(ev);
        if n > 0 {
            let k = self.kernel("sort_scatter").arg(&pb.pos).arg(&pb.pow).arg(n as u32).arg(&pb.keys).arg(&pb.cursor).arg(&pb.spos).arg(&pb.spow).build().cl()?;
            evs.push(self.launch(&k, n, w)?);
        }
        Ok(evs)
    }

    /// Photon pass, sort as the rung needs it and gather; mode 0 updates the hitpoints, mode 1
    /// writes (M, flux) per slot. Returns (photon, sort, gather) milliseconds and stored photons.
    fn run_iteration(&mut self, iteration: u32, mode: u32) -> anyhow::Result<(f64, f64, f64, usize)> {
        if self.hp.is_none() {
            anyhow::bail!("OpenCL backend: iterate called before prepare");
        }
        let (pev, n) = self.run_photon_pass(iteration)?;
        let sort_mode = match self.s.gather {
            GatherMethod::Naive | GatherMethod::Local => None,
            GatherMethod::PhotonSorted | GatherMethod::HitpointSorted | GatherMethod::HitpointSortedLocal => Some(0),
            GatherMethod::Grid | GatherMethod::GridThread => Some(1),
        };
        let sev = match sort_mode {
            Some(m) => self.run_sort(n, m)?,
            None => Vec::new(),
        };
        if mode == 1 && self.gathered.is_none() {
            let len = self.slots.len();
            self.gathered = Some((self.buffer(len, None, "gathered M")?, self.buffer(len, None, "gathered flux")?));
            self.note_peak();
        }
        if self.s.count_tests && self.tests.as_ref().is_none_or(|t| t.len() != 2 * self.slots.len()) {
            self.tests = Some(self.buffer(2 * self.slots.len(), None, "test counters")?);
            self.note_peak();
        }
        let gev = gather::launch(self, n, mode)?;
        let photon_ms = events_ms(&pev)?;
        let sort_ms = events_ms(&sev)?;
        let gather_ms = event_ms(&gev)?;
        if self.s.count_tests {
            self.last_tests = Some(self.read_tests()?);
        }
        Ok((photon_ms, sort_ms, gather_ms, n))
    }

    fn read_tests(&self) -> anyhow::Result<TestCounts> {
        let t = self.tests.as_ref().expect("tests buffer");
        let mut v = vec![0u32; t.len()];
        t.read(&mut v).enq().cl()?;
        let mut c = TestCounts::default();
        for (i, &s) in self.slots.iter().enumerate() {
            if s != FILLER {
                c.tests += v[2 * i] as u64;
                c.hits += v[2 * i + 1] as u64;
                c.hitpoints += 1;
            }
        }
        Ok(c)
    }

    /// The photons of iteration `iteration` as the device traced them, in (path, bounce) order.
    pub fn photon_pass(&mut self, iteration: u32) -> anyhow::Result<Vec<Photon>> {
        self.run_photon_pass(iteration)?;
        self.read_photons()
    }

    /// The photons of the last photon pass, in (path, bounce) order.
    pub fn read_photons(&self) -> anyhow::Result<Vec<Photon>> {
        let pb = self.photons.as_ref().ok_or_else(|| anyhow::anyhow!("no photon pass yet"))?;
        let mut slots = vec![Photon::default(); pb.slots.len()];
        pb.slots.read(&mut slots).enq().cl()?;
        let mut masks = vec![0u32; pb.masks.len()];
        pb.masks.read(&mut masks).enq().cl()?;
        let mut out = Vec::with_capacity(self.last_photons);
        for (p, &m) in masks.iter().enumerate().take(pb.paths) {
            for b in 0..MAX_PHOTON_BOUNCES as usize {
                if m & (1 << b) != 0 {
                    out.push(slots[p * MAX_PHOTON_BOUNCES as usize + b]);
                }
            }
        }
        Ok(out)
    }

    /// Gather only (no update): the photons of `iteration` and (M, flux) per hitpoint, in the
    /// order given to `prepare`. For the exactness tests.
    pub fn gather_only(&mut self, iteration: u32) -> anyhow::Result<(Vec<Photon>, Vec<Gathered>)> {
        self.run_iteration(iteration, 1)?;
        let (bm, bf) = self.gathered.as_ref().expect("gathered buffers");
        let mut m = vec![0u32; bm.len()];
        bm.read(&mut m).enq().cl()?;
        let mut f = vec![F4::default(); bf.len()];
        bf.read(&mut f).enq().cl()?;
        let mut out = vec![Gathered::default(); self.host_len];
        for (i, &s) in self.slots.iter().enumerate() {
            if s != FILLER {
                out[s as usize] = Gathered { m: m[i], flux: [f[i].0[0], f[i].0[1], f[i].0[2]] };
            }
        }
        Ok((self.read_photons()?, out))
    }

    /// Device time of a kernel that only streams the hitpoint buffer once (the memory floor).
    pub fn stream_floor_ms(&self) -> anyhow::Result<f64> {
        let hp = self.hp.as_ref().ok_or_else(|| anyhow::anyhow!("prepare first"))?;
        let k = self.kernel("stream_hitpoints").arg(hp).arg(self.slots.len() as u32).arg(&self.dummy_f4).build().cl()?;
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
    fn eye_pass(&mut self) -> anyhow::Result<(Vec<EyeSample>, f64)> {
        let (wd, ht) = (self.s.width, self.s.height);
        let n = wd as usize * ht as usize;
        let hp = self.buffer::<Hitpoint>(n, None, "eye-pass hitpoints")?;
        let direct = self.buffer::<F4>(n, None, "eye-pass emission")?;
        self.eye_bytes = n as u64 * 96;
        self.note_peak();
        let cam = self.scene.camera.data(wd, ht);
        let k = self
            .kernel("eye_pass")
            .arg(&self.tris)
            .arg(&self.nodes)
            .arg(self.n_nodes)
            .arg(&self.mats)
            .arg(cam)
            .arg(wd)
            .arg(ht)
            .arg(self.s.seed)
            .arg(self.scene.epsilon())
            .arg(&hp)
            .arg(&direct)
            .build()
            .cl()?;
        let ev = self.launch(&k, n, self.s.workgroup)?;
        let ms = event_ms(&ev)?;
        let mut hv = vec![Hitpoint::default(); n];
        hp.read(&mut hv).enq().cl()?;
        let mut dv = vec![F4::default(); n];
        direct.read(&mut dv).enq().cl()?;
        drop(hp);
        drop(direct);
        self.eye_bytes = 0;
        let out = hv.into_iter().zip(dv).map(|(h, d)| EyeSample { hitpoint: h, direct: [d.0[0], d.0[1], d.0[2]], distance: d.0[3] }).collect();
        Ok((out, ms))
    }
    fn prepare(&mut self, hitpoints: &[Hitpoint], layout: &WorkgroupLayout) -> anyhow::Result<()> {
        let w = self.s.workgroup;
        self.hp = None;
        self.gathered = None;
        self.tests = None;
        self.host_len = hitpoints.len();
        let use_layout = self.s.gather.needs_layout();
        let mut objects: Vec<u32> = Vec::new();
        if use_layout {
            if layout.workgroup != w {
                anyhow::bail!("the layout's workgroup size {} differs from --workgroup {w}", layout.workgroup);
            }
            if let Some(&bad) = layout.slots.iter().find(|&&s| s != FILLER && s as usize >= hitpoints.len()) {
                anyhow::bail!("layout slot {bad} is out of range for {} hitpoints", hitpoints.len());
            }
            if layout.slots.iter().filter(|&&s| s != FILLER).count() != hitpoints.len() {
                anyhow::bail!("the layout does not hold every hitpoint exactly once (gather {} needs one)", self.s.gather);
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
                let mut f = Hitpoint { valid: 0, ..Default::default() };
                if first != FILLER {
                    f.pos_r2 = hitpoints[first as usize].pos_r2;
                    f.pos_r2[3] = 0.0;
                }
                f.object = objects.get(g).copied().unwrap_or(if first != FILLER { hitpoints[first as usize].object } else { 0 });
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
        Ok(IterationTimes { photon_ms, sort_ms, gather_ms, photons_stored: n as u64 })
    }
    fn hitpoints(&mut self) -> anyhow::Result<Vec<Hitpoint>> {
        let hp = self.hp.as_ref().ok_or_else(|| anyhow::anyhow!("prepare first"))?;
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
        let hp = self.hp.as_ref().ok_or_else(|| anyhow::anyhow!("prepare first"))?;
        let n = self.slots.len();
        let out = self.buffer::<F4>(n, None, "radiance")?;
        let k = self.kernel("synthesis").arg(hp).arg(n as u32).arg(emitted as f32).arg(&out).build().cl()?;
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
