//! `ppmlab experiment` and `ppmlab plot` (filled in by the experiment runner).

use ppmlab_clustering::Registry;

/// Flags of `ppmlab experiment`.
#[derive(clap::Args, Debug)]
pub struct Args {}

/// Flags of `ppmlab plot`.
#[derive(clap::Args, Debug)]
pub struct PlotArgs {}

/// Runs `experiment`.
pub fn run(_a: Args, _r: &Registry) -> anyhow::Result<()> {
    anyhow::bail!("the experiment runner is not built yet")
}

/// Runs `plot`.
pub fn plot(_a: PlotArgs) -> anyhow::Result<()> {
    anyhow::bail!("the experiment runner is not built yet")
}
