//! `ppmlab bench-gather` (filled in by the OpenCL backend).

use ppmlab_clustering::Registry;

/// Flags of `ppmlab bench-gather`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs the subcommand.
pub fn run(_a: Args, _r: &Registry) -> anyhow::Result<()> {
    anyhow::bail!("the OpenCL backend is not built yet")
}
