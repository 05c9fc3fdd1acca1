//! Platforms and devices: listing, selection by index over all platforms, and the error for a
//! machine without OpenCL.

use ocl::enums::{DeviceInfo, DeviceInfoResult};
use ocl::{Device, Platform};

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

/// All platforms, or the no-platform error.
pub fn platforms() -> anyhow::Result<Vec<Platform>> {
    match ocl::core::get_platform_ids() {
        Ok(ids) if !ids.is_empty() => Ok(ids.into_iter().map(Platform::new).collect()),
        _ => anyhow::bail!(NO_PLATFORM),
    }
}

/// Every (platform, device) pair, in `--device` index order.
pub fn all_devices() -> anyhow::Result<Vec<(Platform, Device)>> {
    let mut out = Vec::new();
    for p in platforms()? {
        if let Ok(devs) = Device::list_all(p) {
            out.extend(devs.into_iter().map(|d| (p, d)));
        }
    }
    if out.is_empty() {
        anyhow::bail!("{NO_PLATFORM} (platforms exist but none has a device)");
    }
    Ok(out)
}

/// True when an OpenCL platform with at least one device is present.
pub fn device_available() -> bool {
    all_devices().map(|d| !d.is_empty()).unwrap_or(false)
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
