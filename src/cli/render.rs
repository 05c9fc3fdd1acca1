//! `ppmlab render`.

use super::args::{prepare_out_dir, print_warnings, RenderFlags};
use crate::render::{render, write_outputs, RenderOptions};
use ppmlab_clustering::Registry;
use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::Arc;

/// Flags of `ppmlab render`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Render settings.
    #[command(flatten)]
    pub flags: RenderFlags,
    /// Output directory (render.png, render.exr, stats.json, snapshots).
    #[arg(long, default_value = "out/render")]
    pub out: PathBuf,
}

/// Runs the subcommand.
pub fn run(a: Args, registry: &Registry) -> anyhow::Result<()> {
    let (scene, s) = a.flags.resolve()?;
    let out = prepare_out_dir(&a.out)?;
    print_warnings(&scene.warnings);
    let scene_warnings = scene.warnings.len();
    let opts = RenderOptions { out: Some(out.clone()), registry, progress: std::io::stderr().is_terminal() };
    let result = render(Arc::new(scene), &s, &opts)?;
    write_outputs(&result, &out)?;
    print_warnings(&result.stats.warnings[scene_warnings..]);
    let m = &result.stats.median;
    println!(
        "rendered {} ({}×{}, {} iterations × {} photons) on {} [{}]: gather {:.2} ms/iteration, wall {:.2} s",
        result.stats.scene_name, s.width, s.height, result.stats.iterations_done, s.photons, result.stats.backend, result.stats.device, m.gather_ms, result.stats.wall_s
    );
    println!("wrote {}", out.join("render.png").display());
    println!("wrote {}", out.join("render.exr").display());
    println!("wrote {}", out.join("stats.json").display());
    Ok(())
}
