//! `ppmlab devices` (filled in by the OpenCL backend).

/// Flags of `ppmlab devices`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Runs the subcommand.
pub fn run(_a: Args) -> anyhow::Result<()> {
    anyhow::bail!("the OpenCL backend is not built yet")
}
