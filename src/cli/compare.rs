//! `ppmlab compare A.exr B.exr`: error metrics of A against the reference B.

use crate::image::{compare, compare_with_variance, error_map, Image};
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
    /// The reference's per-pixel variance (reference_variance.exr from `ppmlab reference`):
    /// adds the reference's noise RMSE and the RMSE with that noise removed.
    #[arg(long, value_name = "EXR")]
    pub variance: Option<PathBuf>,
    /// Also write the per-pixel squared error (summed over channels) to this EXR.
    #[arg(long, value_name = "EXR")]
    pub error_map: Option<PathBuf>,
}

/// Runs the subcommand.
pub fn run(a: Args) -> anyhow::Result<()> {
    let (x, y) = (Image::read_exr(&a.a)?, Image::read_exr(&a.b)?);
    let m = match &a.variance {
        Some(v) => compare_with_variance(&x, &y, &Image::read_exr(v)?).map_err(|e| {
            anyhow::anyhow!(
                "{} against {} (--variance {}): {e}",
                a.a.display(),
                a.b.display(),
                v.display()
            )
        })?,
        None => compare(&x, &y)
            .map_err(|e| anyhow::anyhow!("{} against {}: {e}", a.a.display(), a.b.display()))?,
    };
    let (map, worst) = error_map(&x, &y, 0.01)?;
    if let Some(p) = &a.error_map {
        map.write_exr(p)
            .map_err(|e| anyhow::anyhow!("--error-map {}: {e}", p.display()))?;
    }
    if a.json {
        let mut v = serde_json::to_value(m)?;
        v["worst_1_percent_share_of_squared_error"] = serde_json::json!(worst);
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        println!(
            "rmse {:.6}\nrelative_mse {:.6}\nmean_relative_luminance_difference {:.6}\nrelative_rmse {:.6}\nworst_1_percent_share_of_squared_error {:.4}",
            m.rmse, m.relative_mse, m.mean_relative_luminance_difference, m.relative_rmse, worst
        );
        if let (Some(n), Some(c)) = (m.reference_noise_rmse, m.corrected_rmse) {
            println!("reference_noise_rmse {n:.6}\ncorrected_rmse {c:.6}");
        }
    }
    Ok(())
}
