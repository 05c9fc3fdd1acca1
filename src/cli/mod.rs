//! The `ppmlab` command line: one file per subcommand.

pub mod args;
pub mod bench_gather;
pub mod compare;
pub mod devices;
pub mod experiment;
pub mod gpu_model;
pub mod partition;
pub mod reference;
pub mod render;

use clap::{Parser, Subcommand};
use ppmlab_clustering::Registry;
use std::process::ExitCode;

/// `ppmlab --version`: the package version and the commit built (build.rs).
const VERSION: &str = concat!(env!("CARGO_PKG_VERSION"), " (", env!("PPMLAB_COMMIT"), ")");

/// ppmlab: progressive photon mapping on OpenCL, and how to group hitpoints into workgroups.
#[derive(Parser, Debug)]
#[command(name = "ppmlab", version = VERSION, about, long_about = None)]
pub struct Cli {
    /// The subcommand.
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Render a scene with progressive photon mapping.
    Render(render::Args),
    /// Render a scene with the unbiased reference path tracer (linear EXR).
    Reference(reference::Args),
    /// Compare two EXR images (RMSE, relative MSE, mean relative luminance difference).
    Compare(compare::Args),
    /// List OpenCL platforms and devices.
    Devices(devices::Args),
    /// Partition a scene's hitpoints into workgroups and write layout.json and clusters.png.
    Partition(partition::Args),
    /// Run the gather ladder and print tables shaped like the paper's Tables 1–4.
    BenchGather(bench_gather::Args),
    /// Count a rung's SIMT work exactly for a layout and price it for GPU profiles.
    GpuModel(gpu_model::Args),
    /// Run an experiment sweep, or merge shards.
    Experiment(experiment::Args),
    /// Redraw the charts and report of an experiment directory from its results.csv.
    Plot(experiment::PlotArgs),
}

/// Runs the command line with a partitioner registry (custom partitioners can be added to it).
pub fn main_with(registry: Registry) -> ExitCode {
    // Behave like other Unix tools when stdout is closed early (`ppmlab … | head`): end
    // quietly on SIGPIPE instead of panicking on the failed write.
    // SAFETY: resetting a signal disposition to its default before any threads start.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = Cli::parse();
    let _ = ctrlc::set_handler(|| {
        crate::render::INTERRUPTED.store(true, std::sync::atomic::Ordering::SeqCst)
    });
    let result = match cli.command {
        Command::Render(a) => render::run(a, &registry),
        Command::Reference(a) => reference::run(a),
        Command::Compare(a) => compare::run(a),
        Command::Devices(a) => devices::run(a),
        Command::Partition(a) => partition::run(a, &registry),
        Command::BenchGather(a) => bench_gather::run(a, &registry),
        Command::GpuModel(a) => gpu_model::run(a, &registry),
        Command::Experiment(a) => experiment::run(a, &registry),
        Command::Plot(a) => experiment::plot(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
