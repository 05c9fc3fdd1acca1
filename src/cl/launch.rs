//! Device buffers and kernel launches of the OpenCL backend: allocation (named, checked against
//! the device's largest allocation), the live-memory tally, kernel builders and launches.

use super::util::{make_buffer, round_up, ClResult};
use super::OpenClBackend;
use crate::types::Hitpoint;
use ocl::{Buffer, Event, Kernel, OclPrm};

impl OpenClBackend {
    pub(super) fn live_bytes(&self) -> u64 {
        let record = std::mem::size_of::<Hitpoint>() as u64;
        let hp = self.hp.as_ref().map_or(0, |b| b.len() as u64 * record);
        let ph = self.photons.as_ref().map_or(0, |p| p.bytes());
        let ga = self
            .gathered
            .as_ref()
            .map_or(0, |(m, _)| m.len() as u64 * 20);
        let te = self.tests.as_ref().map_or(0, |t| t.len() as u64 * 4);
        let fr = self
            .frozen
            .as_ref()
            .map_or(0, |f| f.hitpoints.len() as u64 * record);
        let sc = self.scatter.as_ref().map_or(0, |s| s.bytes());
        self.scene_bytes + hp + ph + ga + te + fr + sc + self.eye_bytes + 20
    }

    /// When `after` bytes in all exceed the device budget, the refusal's measure: "X GiB of
    /// device memory in all, above the Y GiB available (where the budget comes from)".
    pub(super) fn over_budget(&self, after: u64) -> Option<String> {
        let b = &self.device_budget;
        (after > b.bytes).then(|| {
            format!(
                "{:.2} GiB of device memory in all, above the {:.2} GiB available ({})",
                crate::pipeline::memory::gib(after),
                crate::pipeline::memory::gib(b.bytes),
                b.source
            )
        })
    }

    pub(super) fn note_peak(&mut self) {
        self.peak = self.peak.max(self.live_bytes());
    }

    pub(super) fn buffer<T: OclPrm>(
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
}
