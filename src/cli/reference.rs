//! `ppmlab reference`: the unbiased path tracer, written as linear EXR (and a PNG preview).

use super::args::{prepare_out_dir, print_warnings, SceneArgs};
use std::path::PathBuf;
use std::time::Instant;

/// Flags of `ppmlab reference`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Scene and size.
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Paths per pixel.
    #[arg(long, default_value_t = 256)]
    pub spp: u32,
    /// Random seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u32,
    /// Output directory (reference.exr, reference.png).
    #[arg(long, default_value = "out/reference")]
    pub out: PathBuf,
}

/// Runs the subcommand.
pub fn run(a: Args) -> anyhow::Result<()> {
    let scene = crate::scene::file::load_scene(&a.scene.scene)?;
    print_warnings(&scene.warnings);
    let width = a.scene.width.or(scene.defaults.width).unwrap_or(320);
    let height = a.scene.height.or(scene.defaults.height).unwrap_or(280);
    if width == 0 || height == 0 {
        let given = |f: &str| match f {
            "width" => a.scene.width.is_some(),
            _ => a.scene.height.is_some(),
        };
        let name = super::args::scene_namer(&a.scene.scene, &scene.defaults, &given);
        anyhow::bail!(
            "{} and {} must be at least 1, got {width}×{height}",
            name("width"),
            name("height")
        );
    }
    if a.spp == 0 {
        anyhow::bail!("--spp must be at least 1");
    }
    let out = prepare_out_dir(&a.out)?;
    let t = Instant::now();
    let (img, var) = crate::reference::render_with_variance(&scene, width, height, a.spp, a.seed);
    img.write_exr(&out.join("reference.exr"))?;
    img.write_png(&out.join("reference.png"))?;
    var.write_exr(&out.join("reference_variance.exr"))?;
    let noise = (var
        .data
        .iter()
        .flat_map(|p| p.iter().map(|&x| x as f64))
        .sum::<f64>()
        / (var.data.len() * 3).max(1) as f64)
        .sqrt();
    println!("path-traced {} at {width}×{height}, {} spp in {:.2} s; the reference's own noise: RMSE {noise:.6}", scene.name, a.spp, t.elapsed().as_secs_f64());
    println!("wrote {} and reference_variance.exr (variance of each pixel's mean; `ppmlab compare --variance`)", out.join("reference.exr").display());
    Ok(())
}
