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
    check_memory(&a, &scene, width, height)?;
    let out = prepare_out_dir(&a.out)?;
    let t = Instant::now();
    let acc = passes(&scene, width, height, a.spp, a.seed);
    let (img, var) = acc.images();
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
    println!("path-traced {} at {width}×{height}, {} spp in {:.2} s; the reference's own noise: RMSE {noise:.6}", scene.name, acc.done(), t.elapsed().as_secs_f64());
    println!("wrote {} and reference_variance.exr (variance of each pixel's mean; `ppmlab compare --variance`)", out.join("reference.exr").display());
    if acc.done() < a.spp {
        eprintln!(
            "interrupted after {} of {} spp: the images hold the paths traced so far",
            acc.done(),
            a.spp
        );
        std::process::exit(super::render::EXIT_INTERRUPTED);
    }
    Ok(())
}

/// How long one pass of the reference should take: progress and Ctrl-C act between passes.
const PASS_SECONDS: f64 = 0.5;

/// Runs the reference in passes (1 spp, then as many as take about [`PASS_SECONDS`]), with a
/// progress bar on a terminal, an estimate of the whole on stderr once a pass has been timed
/// (when it exceeds 10 s), and a stop between passes on Ctrl-C.
fn passes(
    scene: &crate::scene::Scene,
    width: u32,
    height: u32,
    spp: u32,
    seed: u32,
) -> crate::reference::Accumulator {
    use std::sync::atomic::Ordering;
    let mut acc = crate::reference::Accumulator::new(width, height, seed);
    let bar = indicatif::ProgressBar::with_draw_target(
        Some(spp as u64),
        indicatif::ProgressDrawTarget::stderr(),
    );
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{elapsed_precise} [{bar:40}] {pos}/{len} spp ({eta} left; Ctrl-C writes what is done)",
    ) {
        bar.set_style(style);
    }
    let mut k = 1u32;
    let mut estimated = false;
    while acc.done() < spp {
        if crate::render::INTERRUPTED.load(Ordering::SeqCst) {
            break;
        }
        let k_now = k.min(spp - acc.done());
        let t = Instant::now();
        acc.add(scene, k_now);
        let per_spp = t.elapsed().as_secs_f64() / k_now as f64;
        bar.set_position(acc.done() as u64);
        let left = per_spp * (spp - acc.done()) as f64;
        if !estimated && left > 10.0 {
            eprintln!(
                "reference: {:.2e} s per spp at {width}×{height}; {spp} spp will take about {} (Ctrl-C stops and writes what is done)",
                per_spp,
                duration(per_spp * spp as f64)
            );
            estimated = true;
        }
        k = ((PASS_SECONDS / per_spp.max(1e-9)) as u64).clamp(1, u32::MAX as u64) as u32;
    }
    bar.finish_and_clear();
    acc
}

/// A duration in the largest unit that keeps it readable.
fn duration(s: f64) -> String {
    match s {
        s if s < 120.0 => format!("{s:.0} s"),
        s if s < 7200.0 => format!("{:.0} min", s / 60.0),
        s if s < 172_800.0 => format!("{:.1} h", s / 3600.0),
        s if s < 3.2e7 * 2.0 => format!("{:.0} days", s / 86_400.0),
        s => format!("{:.0} years", s / 3.156e7),
    }
}

/// Host bytes per pixel of a reference render: its sums (2 × 3 f64) and the two images.
const REFERENCE_BYTES_PER_PIXEL: u64 = 48 + 2 * 12;

/// Refuses a reference image whose buffers do not fit the host memory budget, naming the flags
/// (or the scene file's keys) and the estimate.
fn check_memory(
    a: &Args,
    scene: &crate::scene::Scene,
    width: u32,
    height: u32,
) -> anyhow::Result<()> {
    use crate::pipeline::memory;
    let bytes = (width as u128 * height as u128 * REFERENCE_BYTES_PER_PIXEL as u128)
        .min(u64::MAX as u128) as u64;
    let mut e = memory::Estimate::default();
    e.add("the reference's sums and images", bytes, "width");
    let s = crate::settings::RenderSettings {
        width,
        height,
        ..Default::default()
    };
    let given = |f: &str| match f {
        "width" => a.scene.width.is_some(),
        _ => a.scene.height.is_some(),
    };
    let name = super::args::scene_namer(&a.scene.scene, &scene.defaults, &given);
    let budget = memory::host_budget().map_err(anyhow::Error::msg)?;
    memory::check(&e, &budget, "the reference's host memory", &s, &name).map_err(anyhow::Error::msg)
}
