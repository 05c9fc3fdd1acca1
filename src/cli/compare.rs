//! `ppmlab compare A.exr B.exr`: error metrics of A against the reference B.

use crate::image::{compare, compare_with_variance, error_map, Image};
use std::path::{Path, PathBuf};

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
    /// adds the reference's noise RMSE and the RMSE with that noise removed. Negative, NaN or
    /// infinite variances are refused.
    #[arg(long, value_name = "EXR")]
    pub variance: Option<PathBuf>,
    /// Also write the per-pixel squared error (summed over channels) to this EXR (not one of
    /// the inputs).
    #[arg(long, value_name = "EXR")]
    pub error_map: Option<PathBuf>,
    /// Compare only the pixels that are finite in both images (NaN or infinite pixels are
    /// counted and reported); without it such pixels are an error.
    #[arg(long)]
    pub ignore_non_finite: bool,
}

/// True when `a` and `b` name one existing file (also through links).
fn same_file(a: &Path, b: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (std::fs::metadata(a), std::fs::metadata(b)) {
        (Ok(x), Ok(y)) => x.dev() == y.dev() && x.ino() == y.ino(),
        _ => false,
    }
}

/// "NAME: N of T pixels are NaN or infinite (the first at x X, y Y)", or None.
fn non_finite_line(name: &str, img: &Image) -> Option<String> {
    let (n, first) = img.non_finite_pixels();
    let (x, y) = first?;
    Some(format!(
        "{name}: {n} of {} pixels are NaN or infinite (the first at x {x}, y {y})",
        img.data.len()
    ))
}

/// Runs the subcommand.
pub fn run(a: Args) -> anyhow::Result<()> {
    if let Some(map) = &a.error_map {
        let inputs = [Some((&a.a, "the image A")), Some((&a.b, "the reference B"))]
            .into_iter()
            .chain(std::iter::once(
                a.variance.as_ref().map(|v| (v, "--variance")),
            ))
            .flatten();
        for (p, what) in inputs {
            if same_file(p, map) {
                anyhow::bail!(
                    "--error-map {}: that is {what} ({}); writing the map would overwrite an \
                     input; expected another path",
                    map.display(),
                    p.display()
                );
            }
        }
    }
    let (x, y) = (Image::read_exr(&a.a)?, Image::read_exr(&a.b)?);
    let bad: Vec<String> = [
        non_finite_line(&a.a.display().to_string(), &x),
        non_finite_line(&a.b.display().to_string(), &y),
    ]
    .into_iter()
    .flatten()
    .collect();
    if !bad.is_empty() && !a.ignore_non_finite {
        anyhow::bail!(
            "{}; the metrics would be NaN: pass --ignore-non-finite to compare the other pixels",
            bad.join("; ")
        );
    }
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
    let metrics = [
        ("rmse", Some(m.rmse)),
        ("relative_mse", Some(m.relative_mse)),
        (
            "mean_relative_luminance_difference",
            Some(m.mean_relative_luminance_difference),
        ),
        ("relative_rmse", Some(m.relative_rmse)),
        ("worst_1_percent_share_of_squared_error", Some(worst)),
        ("reference_noise_rmse", m.reference_noise_rmse),
        ("corrected_rmse", m.corrected_rmse),
    ];
    if let Some((name, v)) = metrics
        .iter()
        .find(|(_, v)| v.is_some_and(|v| !v.is_finite()))
    {
        anyhow::bail!(
            "{} against {}: {name} is {}; expected a finite metric",
            a.a.display(),
            a.b.display(),
            v.unwrap_or(f64::NAN)
        );
    }
    if let Some(p) = &a.error_map {
        map.write_exr(p)
            .map_err(|e| anyhow::anyhow!("--error-map {}: {e}", p.display()))?;
    }
    for line in &bad {
        eprintln!("warning: --ignore-non-finite: {line}; left out of the metrics");
    }
    if a.json {
        let mut v = serde_json::to_value(m)?;
        v["worst_1_percent_share_of_squared_error"] = serde_json::json!(worst);
        v["non_finite_pixels_a"] = serde_json::json!(x.non_finite_pixels().0);
        v["non_finite_pixels_b"] = serde_json::json!(y.non_finite_pixels().0);
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        println!(
            "rmse {:.6}\nrelative_mse {:.6}\nmean_relative_luminance_difference {:.6}\nrelative_rmse {:.6}\nworst_1_percent_share_of_squared_error {:.4}",
            m.rmse, m.relative_mse, m.mean_relative_luminance_difference, m.relative_rmse, worst
        );
        if let (Some(n), Some(c)) = (m.reference_noise_rmse, m.corrected_rmse) {
            println!("reference_noise_rmse {n:.6}\ncorrected_rmse {c:.6}");
        }
        println!(
            "pixels_compared {}\npixels_skipped {}",
            m.pixels_compared, m.pixels_skipped
        );
    }
    Ok(())
}
