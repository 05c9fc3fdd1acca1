//! Test probes on the device: struct layout (sizeof/offsetof), the RNG, the grid functions, the
//! BVH trace and the photon pass's sampling helpers (kernels/probe.cl), for
//! tests/opencl_layout.rs, tests/opencl_trace.rs and tests/opencl_sampling.rs.

use super::grid::GridHeader;
use super::{device, program, ClResult, F4};
use crate::gather_method::DistanceMode;
use crate::geometry::Ray;
use crate::scene::Scene;
use ocl::{Buffer, Context, Event, Kernel, Program, Queue};
use ppmlab_clustering::ObjectGrid;

/// A context, queue and program for the probe kernels.
pub struct Probe {
    queue: Queue,
    program: Program,
}

impl Probe {
    /// Builds the probe program on device `index` under the strict build (the eye, photon,
    /// sort and synthesis kernels' options).
    pub fn new(index: usize) -> anyhow::Result<Self> {
        Self::new_with(index, false)
    }

    /// Builds the probe program on device `index`: under the strict build, or with
    /// `gather_build` under the gather program's build (no `FP_CONTRACT OFF`, plus
    /// [`program::GATHER_OPTIONS`]), the build in which the gathers compute their cell ranges
    /// with kernels/grid.h.
    pub fn new_with(index: usize, gather_build: bool) -> anyhow::Result<Self> {
        let (p, d) = device::pick(index)?;
        let context = Context::builder().platform(p).devices(d).build().cl()?;
        let queue = Queue::new(&context, d, None).cl()?;
        let opts = program::options(DistanceMode::Manual, false, device::correctly_rounded(&d));
        let program = if gather_build {
            program::build_src(
                &context,
                d,
                &format!("{opts}{}", program::GATHER_OPTIONS),
                gather_build_source(),
            )?
        } else {
            program::build(&context, d, &opts)?
        };
        Ok(Probe { queue, program })
    }

    /// A probe buffer of `len` elements (at least 1): `data`, or zeros (util::make_buffer).
    fn buffer<T: ocl::OclPrm>(&self, len: usize, data: Option<&[T]>) -> anyhow::Result<Buffer<T>> {
        super::util::make_buffer(&self.queue, 0, len, data, "probe")
    }

    /// The first `len` words of a probe's output buffer (none read when `len` is 0: the buffer
    /// then holds the 1 element `buffer` gives it).
    fn read(&self, out: &Buffer<u32>, len: usize) -> anyhow::Result<Vec<u32>> {
        let mut v = vec![0u32; len];
        if len > 0 {
            out.read(&mut v).enq().cl()?;
        }
        Ok(v)
    }

    fn run(&self, k: &Kernel, n: usize) -> anyhow::Result<()> {
        let mut ev = Event::empty();
        // SAFETY: the buffers passed to the probe kernels hold at least `n` entries.
        unsafe {
            k.cmd()
                .global_work_size(n.max(1))
                .enew(&mut ev)
                .enq()
                .cl()?
        };
        ev.wait_for().cl()
    }

    /// sizeof and offsetof values as the device reports them (kernels/probe.cl order).
    pub fn layout(&self) -> anyhow::Result<Vec<u32>> {
        let out = self.buffer::<u32>(256, None)?;
        let k = Kernel::builder()
            .program(&self.program)
            .name("layout_probe")
            .queue(self.queue.clone())
            .arg(&out)
            .build()
            .cl()?;
        self.run(&k, 1)?;
        let mut v = self.read(&out, 256)?;
        let end = v.iter().position(|&x| x == u32::MAX).unwrap_or(v.len());
        v.truncate(end);
        Ok(v)
    }

    /// (random_u32, random_f32 bits) for each (seed, stream, index, dim).
    pub fn rng(&self, input: &[[u32; 4]]) -> anyhow::Result<Vec<[u32; 2]>> {
        let flat: Vec<u32> = input.iter().flatten().copied().collect();
        let inb = self.buffer(flat.len(), Some(&flat))?;
        let outb = self.buffer::<u32>(input.len() * 2, None)?;
        let k = Kernel::builder()
            .program(&self.program)
            .name("rng_probe")
            .queue(self.queue.clone())
            .arg(&inb)
            .arg(input.len() as u32)
            .arg(&outb)
            .build()
            .cl()?;
        self.run(&k, input.len())?;
        let v = self.read(&outb, input.len() * 2)?;
        Ok(v.chunks(2).map(|c| [c[0], c[1]]).collect())
    }

    /// The nearest hit of each ray in `scene` with t > 0, as the eye and photon kernels trace:
    /// (triangle index in the BVH's order or `u32::MAX`, t bits; INFINITY's without a hit).
    pub fn trace(&self, scene: &Scene, rays: &[Ray]) -> anyhow::Result<Vec<(u32, u32)>> {
        let lanes = super::triangle_lanes::TriangleLanes::new(&scene.triangles);
        let nodes = self.buffer(scene.bvh.len(), Some(&scene.bvh))?;
        let lb = self.buffer(lanes.rows.len(), Some(&lanes.rows))?;
        let flat: Vec<f32> = rays
            .iter()
            .flat_map(|r| {
                let (o, d) = (r.origin, r.dir);
                [o.x, o.y, o.z, 0.0, d.x, d.y, d.z, 0.0]
            })
            .collect();
        let rb = self.buffer(flat.len(), Some(&flat))?;
        let ob = self.buffer::<u32>(rays.len() * 2, None)?;
        let k = Kernel::builder()
            .program(&self.program)
            .name("trace_probe")
            .queue(self.queue.clone())
            .arg(&lb)
            .arg(lanes.stride as u32)
            .arg(&nodes)
            .arg(scene.bvh.len() as u32)
            .arg(&rb)
            .arg(rays.len() as u32)
            .arg(&ob)
            .build()
            .cl()?;
        self.run(&k, rays.len())?;
        let v = self.read(&ob, rays.len() * 2)?;
        Ok(v.chunks(2).map(|c| (c[0], c[1])).collect())
    }

    /// Per entry i: (oct_encode(dirs\[i\]), the bits of cos_sin_2pi(us\[i\]), and
    /// round_half_away(rs\[i\]) as an i32's bits), as the photon pass computes them
    /// (kernels/lit_side.h, kernels/sampling.h). The three slices have one length.
    pub fn sampling(
        &self,
        dirs: &[[f32; 3]],
        us: &[f32],
        rs: &[f32],
    ) -> anyhow::Result<Vec<[u32; 4]>> {
        anyhow::ensure!(
            dirs.len() == us.len() && us.len() == rs.len(),
            "sampling probe: {} directions, {} u and {} r values (one length expected)",
            dirs.len(),
            us.len(),
            rs.len()
        );
        let flat: Vec<f32> = dirs
            .iter()
            .zip(us)
            .flat_map(|(d, &u)| [d[0], d[1], d[2], u])
            .collect();
        let db = self.buffer(flat.len(), Some(&flat))?;
        let rb = self.buffer(rs.len(), Some(rs))?;
        let ob = self.buffer::<u32>(dirs.len() * 4, None)?;
        let k = Kernel::builder()
            .program(&self.program)
            .name("sampling_probe")
            .queue(self.queue.clone())
            .arg(&db)
            .arg(&rb)
            .arg(dirs.len() as u32)
            .arg(&ob)
            .build()
            .cl()?;
        self.run(&k, dirs.len())?;
        let v = self.read(&ob, dirs.len() * 4)?;
        Ok(v.chunks(4).map(|c| [c[0], c[1], c[2], c[3]]).collect())
    }

    /// (cell x, y, z, linear index) of point i in grid i.
    pub fn grid(&self, grids: &[ObjectGrid], pts: &[[f32; 3]]) -> anyhow::Result<Vec<[u32; 4]>> {
        let h: Vec<GridHeader> = grids.iter().map(|g| GridHeader::new(g, 0)).collect();
        let p: Vec<F4> = pts.iter().map(|q| F4([q[0], q[1], q[2], 0.0])).collect();
        let hb = self.buffer(h.len(), Some(&h))?;
        let pb = self.buffer(p.len(), Some(&p))?;
        let ob = self.buffer::<u32>(p.len() * 4, None)?;
        let k = Kernel::builder()
            .program(&self.program)
            .name("grid_probe")
            .queue(self.queue.clone())
            .arg(&hb)
            .arg(&pb)
            .arg(p.len() as u32)
            .arg(&ob)
            .build()
            .cl()?;
        self.run(&k, p.len())?;
        let v = self.read(&ob, p.len() * 4)?;
        Ok(v.chunks(4).map(|c| [c[0], c[1], c[2], c[3]]).collect())
    }
}

/// The headers and probe.cl as the gather program is compiled: without `FP_CONTRACT OFF`.
fn gather_build_source() -> String {
    program::source_with("", |n| n == "probe.cl")
}
