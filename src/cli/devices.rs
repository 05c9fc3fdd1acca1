//! `ppmlab devices`: OpenCL platforms and devices with the limits the backend checks, as a
//! table or (`--json`) as one JSON object.

use crate::settings::BackendKind;

/// Flags of `ppmlab devices`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Backend: auto (OpenCL when a device exists), cpu or opencl.
    #[arg(long, default_value = "auto", value_parser = BackendKind::parse)]
    pub backend: BackendKind,
    /// Show only the device with this index (over all platforms).
    #[arg(long)]
    pub device: Option<usize>,
    /// Print one JSON object: `opencl_built`, `auto_backend` (what `--backend auto` runs),
    /// `cpu` (`rayon_threads`) and `opencl_devices` (index, platform, name, type, compute
    /// units, max workgroup, local memory and max allocation in bytes).
    #[arg(long)]
    pub json: bool,
}

#[cfg(feature = "opencl")]
fn mib(b: u64) -> String {
    if b >= 1 << 20 {
        format!("{:.0} MiB", b as f64 / 1048576.0)
    } else {
        format!("{:.0} KiB", b as f64 / 1024.0)
    }
}

/// Runs the subcommand.
pub fn run(a: Args) -> anyhow::Result<()> {
    if a.json {
        return json(&a);
    }
    let cpu = || {
        println!(
            "cpu: the CPU reference backend, {} rayon threads",
            rayon::current_num_threads()
        )
    };
    match a.backend {
        BackendKind::Cpu => {
            cpu();
            return Ok(());
        }
        BackendKind::Auto if !crate::opencl::device_available() => {
            if crate::opencl::BUILT {
                println!("no OpenCL device found; the auto backend uses the CPU reference");
            } else {
                println!("OpenCL was not built into this ppmlab; the auto backend uses the CPU reference");
            }
            cpu();
            return Ok(());
        }
        _ => {}
    }
    crate::opencl::require("ppmlab devices --backend opencl")?;
    opencl_rows(a.device)
}

/// `--json`: the same facts as the table, as one object; `--backend opencl` fails as the
/// table does when OpenCL is missing, `--backend cpu` lists no OpenCL devices.
fn json(a: &Args) -> anyhow::Result<()> {
    if a.backend == BackendKind::OpenCl {
        crate::opencl::require("ppmlab devices --backend opencl --json")?;
    }
    let devices = if a.backend == BackendKind::Cpu || !crate::opencl::device_available() {
        Vec::new()
    } else {
        opencl_json(a.device)?
    };
    let auto = if crate::opencl::device_available() {
        "opencl"
    } else {
        "cpu"
    };
    let v = serde_json::json!({
        "opencl_built": crate::opencl::BUILT,
        "auto_backend": auto,
        "cpu": { "rayon_threads": rayon::current_num_threads() },
        "opencl_devices": devices,
    });
    println!("{}", serde_json::to_string_pretty(&v)?);
    Ok(())
}

#[cfg(not(feature = "opencl"))]
fn opencl_json(_device: Option<usize>) -> anyhow::Result<Vec<serde_json::Value>> {
    anyhow::bail!(crate::opencl::NOT_BUILT)
}

#[cfg(feature = "opencl")]
fn opencl_json(device: Option<usize>) -> anyhow::Result<Vec<serde_json::Value>> {
    let rows = crate::cl::device::rows()?;
    check_index(device, rows.len())?;
    Ok(rows
        .iter()
        .filter(|r| device.is_none_or(|i| i == r.index))
        .map(|r| {
            serde_json::json!({
                "index": r.index,
                "platform": r.platform,
                "name": r.name,
                "type": r.kind,
                "compute_units": r.compute_units,
                "max_workgroup": r.max_workgroup,
                "local_memory_bytes": r.local_mem,
                "max_allocation_bytes": r.max_alloc,
            })
        })
        .collect())
}

#[cfg(feature = "opencl")]
fn check_index(device: Option<usize>, n: usize) -> anyhow::Result<()> {
    if let Some(i) = device {
        if i >= n {
            anyhow::bail!(
                "--device {i}: there are only {n} OpenCL device(s); expected 0..{}",
                n.saturating_sub(1)
            );
        }
    }
    Ok(())
}

#[cfg(not(feature = "opencl"))]
fn opencl_rows(_device: Option<usize>) -> anyhow::Result<()> {
    anyhow::bail!(crate::opencl::NOT_BUILT)
}

#[cfg(feature = "opencl")]
fn opencl_rows(device: Option<usize>) -> anyhow::Result<()> {
    let rows = crate::cl::device::rows()?;
    check_index(device, rows.len())?;
    println!("| index | platform | device | type | compute units | max workgroup | local memory | max allocation |");
    println!("|---|---|---|---|---|---|---|---|");
    for r in rows.iter().filter(|r| device.is_none_or(|i| i == r.index)) {
        println!(
            "| {} | {} | {} | {} | {} | {} | {} | {} |",
            r.index,
            r.platform,
            r.name,
            r.kind,
            r.compute_units,
            r.max_workgroup,
            mib(r.local_mem),
            mib(r.max_alloc)
        );
    }
    Ok(())
}
