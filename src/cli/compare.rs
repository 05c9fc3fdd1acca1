//! `ppmlab compare A.exr B.exr`: error metrics of A against the reference B.

use crate::image::{compare, Image};
use std::path::PathBuf;

/// Flags of `ppmlab compare`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The image to judge.
    pub a: PathBuf,
    /// The reference.
    pub b: PathBuf,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Runs the subcommand.
pub fn run(a: Args) -> anyhow::Result<()> {
    let (x, y) = (Image::read_exr(&a.a)?, Image::read_exr(&a.b)?);
    let m = compare(&x, &y).map_err(|e| anyhow::anyhow!("{} against {}: {e}", a.a.display(), a.b.display()))?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&m)?);
    } else {
        println!("rmse {:.6}\nrelative_mse {:.6}\nmean_relative_luminance_difference {:.6}\nrelative_rmse {:.6}", m.rmse, m.relative_mse, m.mean_relative_luminance_difference, m.relative_rmse);
    }
    Ok(())
}
