//! Platforms and devices: listing, selection by index over all platforms, and the error for a
//! machine without OpenCL.

use ocl::enums::{DeviceInfo, DeviceInfoResult};
use ocl::{Device, Platform};
use std::sync::OnceLock;

/// The message when no OpenCL platform is present.
pub const NO_PLATFORM: &str = "no OpenCL platform found: install an OpenCL driver, for example \
`apt-get install ocl-icd-opencl-dev pocl-opencl-icd` (PoCL runs OpenCL on the CPU), or use --backend cpu";

/// What `ppmlab devices` shows about one device.
#[derive(Clone, Debug, serde::Serialize)]
pub struct DeviceRow {
    /// Index over all platforms' devices (the `--device` value).
    pub index: usize,
    /// Platform name.
    pub platform: String,
    /// Device name.
    pub name: String,
    /// CPU, GPU, accelerator…
    pub kind: String,
    /// Compute units.
    pub compute_units: u32,
    /// Maximum workgroup size.
    pub max_workgroup: usize,
    /// Local memory in bytes.
    pub local_mem: u64,
    /// Maximum single allocation in bytes.
    pub max_alloc: u64,
}

/// Platform ids straight from the ICD loader. `ocl::core::get_platform_ids` retries
/// `clGetPlatformIDs` 5 times with 2 s sleeps while it answers CL_PLATFORM_NOT_FOUND_KHR, the
/// loader's answer when no ICD is registered, so a machine with the loader but no driver waited
/// 10 s per probe; this calls the loader once and reads that answer as "no platform". (ocl's retry
/// guards against concurrent first calls into the loader; [`all_devices`] makes the only call
/// once per process, under a `OnceLock`.)
fn platform_ids() -> anyhow::Result<Vec<ocl::core::PlatformId>> {
    use ocl::core::ffi::{self, cl_platform_id, cl_uint};
    let mut n: cl_uint = 0;
    // SAFETY: a count query: no output array, `n` outlives the call.
    let err = unsafe { ffi::clGetPlatformIDs(0, std::ptr::null_mut(), &mut n) };
    if err == ffi::CL_PLATFORM_NOT_FOUND_KHR || (err == ffi::CL_SUCCESS && n == 0) {
        return Ok(Vec::new());
    }
    if err != ffi::CL_SUCCESS {
        anyhow::bail!("{NO_PLATFORM} (clGetPlatformIDs returned {err})");
    }
    let mut raw: Vec<cl_platform_id> = vec![std::ptr::null_mut(); n as usize];
    // SAFETY: `raw` holds `n` entries, the number the loader asked for.
    let err = unsafe { ffi::clGetPlatformIDs(n, raw.as_mut_ptr(), &mut n) };
    if err != ffi::CL_SUCCESS {
        anyhow::bail!("{NO_PLATFORM} (clGetPlatformIDs returned {err})");
    }
    raw.truncate(n as usize);
    // SAFETY: the pointers are platform ids the loader just returned.
    Ok(raw
        .into_iter()
        .map(|p| unsafe { ocl::core::PlatformId::from_raw(p) })
        .collect())
}

/// All platforms, or the no-platform error (asks the loader each call; [`all_devices`] caches).
pub fn platforms() -> anyhow::Result<Vec<Platform>> {
    let ids = platform_ids()?;
    if ids.is_empty() {
        anyhow::bail!(NO_PLATFORM);
    }
    Ok(ids.into_iter().map(Platform::new).collect())
}

/// The probe's answer, computed once per process.
static PROBE: OnceLock<Result<Vec<(Platform, Device)>, String>> = OnceLock::new();

fn probe() -> Result<Vec<(Platform, Device)>, String> {
    let mut out = Vec::new();
    for p in platforms().map_err(|e| e.to_string())? {
        if let Ok(devs) = Device::list_all(p) {
            out.extend(devs.into_iter().map(|d| (p, d)));
        }
    }
    if out.is_empty() {
        return Err(format!(
            "{NO_PLATFORM} (platforms exist but none has a device)"
        ));
    }
    Ok(out)
}

/// Every (platform, device) pair, in `--device` index order. The platforms and devices are
/// probed once per process (the first call) and the answer, or the error, is kept.
pub fn all_devices() -> anyhow::Result<Vec<(Platform, Device)>> {
    PROBE.get_or_init(probe).clone().map_err(anyhow::Error::msg)
}

/// True when an OpenCL platform with at least one device is present (probed once per process).
pub fn device_available() -> bool {
    all_devices().is_ok_and(|d| !d.is_empty())
}

/// The device `--device index` names.
pub fn pick(index: usize) -> anyhow::Result<(Platform, Device)> {
    let all = all_devices()?;
    let n = all.len();
    all.into_iter().nth(index).ok_or_else(|| anyhow::anyhow!("--device {index}: there are only {n} OpenCL device(s) (indices 0..{}); see `ppmlab devices`", n - 1))
}

/// Maximum workgroup size, local memory and maximum allocation of a device.
pub fn limits(d: &Device) -> (usize, u64, u64) {
    let wg = d.max_wg_size().unwrap_or(1);
    let local = match d.info(DeviceInfo::LocalMemSize) {
        Ok(DeviceInfoResult::LocalMemSize(v)) => v,
        _ => 0,
    };
    let alloc = match d.info(DeviceInfo::MaxMemAllocSize) {
        Ok(DeviceInfoResult::MaxMemAllocSize(v)) => v,
        _ => 0,
    };
    (wg, local, alloc)
}

/// The device's global memory (CL_DEVICE_GLOBAL_MEM_SIZE; 0 when it does not say) and whether
/// it is a CPU device (whose memory is the host's).
pub fn global_memory(d: &Device) -> (u64, bool) {
    let global = match d.info(DeviceInfo::GlobalMemSize) {
        Ok(DeviceInfoResult::GlobalMemSize(v)) => v,
        _ => 0,
    };
    let cpu = matches!(
        d.info(DeviceInfo::Type),
        Ok(DeviceInfoResult::Type(t)) if t.contains(ocl::core::DeviceType::CPU)
    );
    (global, cpu)
}

/// Whether the device supports correctly rounded single-precision divide and sqrt.
pub fn correctly_rounded(d: &Device) -> bool {
    match d.info(DeviceInfo::SingleFpConfig) {
        Ok(DeviceInfoResult::SingleFpConfig(f)) => {
            f.contains(ocl::core::DeviceFpConfig::CORRECTLY_ROUNDED_DIVIDE_SQRT)
        }
        _ => false,
    }
}

/// The rows of `ppmlab devices`.
pub fn rows() -> anyhow::Result<Vec<DeviceRow>> {
    let mut out = Vec::new();
    for (index, (p, d)) in all_devices()?.into_iter().enumerate() {
        let (max_workgroup, local_mem, max_alloc) = limits(&d);
        let kind = match d.info(DeviceInfo::Type) {
            Ok(DeviceInfoResult::Type(t)) => format!("{t:?}"),
            _ => "unknown".into(),
        };
        let compute_units = match d.info(DeviceInfo::MaxComputeUnits) {
            Ok(DeviceInfoResult::MaxComputeUnits(v)) => v,
            _ => 0,
        };
        out.push(DeviceRow {
            index,
            platform: p.name().unwrap_or_default(),
            name: d.name().unwrap_or_default(),
            kind,
            compute_units,
            max_workgroup,
            local_mem,
            max_alloc,
        });
    }
    Ok(out)
}
