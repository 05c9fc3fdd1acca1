//! Small OpenCL helpers: the float4 type, error conversion, event timing, buffer creation.

use crate::cl::grid::GridHeader;
use crate::types::{
    Bvh4Node, CameraData, Emitter, Hitpoint, Material, Photon, PointLight, Triangle,
};
use bytemuck::{Pod, Zeroable};
use ocl::enums::ProfilingInfo;
use ocl::flags::MemFlags;
use ocl::{Buffer, Event, OclPrm, Queue};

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
unsafe impl OclPrm for Bvh4Node {}
unsafe impl OclPrm for Material {}
unsafe impl OclPrm for Emitter {}
unsafe impl OclPrm for PointLight {}
unsafe impl OclPrm for CameraData {}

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

pub(crate) fn events_ms(evs: &[Event]) -> anyhow::Result<f64> {
    evs.iter().map(event_ms).sum()
}

/// Creates a read-write buffer of `len` (at least 1) elements, refusing it when it exceeds the
/// device's maximum allocation.
pub(crate) fn make_buffer<T: OclPrm>(
    queue: &Queue,
    max_alloc: u64,
    len: usize,
    data: Option<&[T]>,
    what: &str,
) -> anyhow::Result<Buffer<T>> {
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
    b = b
        .queue(queue.clone())
        .len(len)
        .flags(MemFlags::new().read_write());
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

/// Reads the one value at `index` of a device buffer (a scan's total).
pub(crate) fn read_one(buf: &ocl::Buffer<u32>, index: usize) -> anyhow::Result<u32> {
    let mut v = [0u32];
    buf.read(&mut v[..]).offset(index).len(1).enq().cl()?;
    Ok(v[0])
}

pub(crate) fn round_up(n: usize, w: usize) -> usize {
    n.div_ceil(w).max(1) * w
}
