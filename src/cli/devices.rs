//! `ppmlab devices`: OpenCL platforms and devices with the limits the backend checks.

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

#[cfg(not(feature = "opencl"))]
fn opencl_rows(_device: Option<usize>) -> anyhow::Result<()> {
    anyhow::bail!(crate::opencl::NOT_BUILT)
}

#[cfg(feature = "opencl")]
fn opencl_rows(device: Option<usize>) -> anyhow::Result<()> {
    let a = Args {
        backend: BackendKind::OpenCl,
        device,
    };
    let rows = crate::cl::device::rows()?;
    if let Some(i) = a.device {
        if i >= rows.len() {
            anyhow::bail!(
                "--device {i}: there are only {} OpenCL device(s); expected 0..{}",
                rows.len(),
                rows.len() - 1
            );
        }
    }
    println!("| index | platform | device | type | compute units | max workgroup | local memory | max allocation |");
    println!("|---|---|---|---|---|---|---|---|");
    for r in rows
        .iter()
        .filter(|r| a.device.is_none_or(|i| i == r.index))
    {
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
