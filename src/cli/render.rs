//! `ppmlab render`.

use super::args::{prepare_out_dir, print_warnings, RenderFlags};
use crate::checkpoint::{self, Checkpoint};
use crate::render::{render, resume, write_outputs, RenderOptions, STOP_AFTER};
use anyhow::Context;
use ppmlab_clustering::Registry;
use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::atomic::Ordering;
use std::sync::Arc;

/// Exit status after an interrupted (Ctrl-C) render whose outputs and checkpoint were written.
pub const EXIT_INTERRUPTED: i32 = 130;

/// Flags of `ppmlab render`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Render settings.
    #[command(flatten)]
    pub flags: RenderFlags,
    /// Output directory (render.png, render.exr, stats.json, snapshots, checkpoint.bin)
    /// [default: out/render, or the --resume directory].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Continue the render whose checkpoint.bin lies in DIR, with the settings stored there
    /// (flags that change the result are refused; --out, --device, --snapshots and
    /// --checkpoint-every may be given).
    #[arg(
        long,
        value_name = "DIR",
        conflicts_with_all = ["scene", "width", "height", "photons", "iterations", "alpha", "radius", "backend", "gather", "distance", "partitioner", "workgroup", "grid_divisions", "seed"]
    )]
    pub resume: Option<PathBuf>,
    /// Stop after K iterations as if interrupted (writes the outputs and a checkpoint; for tests).
    #[arg(long, hide = true, value_name = "K")]
    pub stop_after: Option<u32>,
}

/// Runs the subcommand.
pub fn run(a: Args, registry: &Registry) -> anyhow::Result<()> {
    if let Some(k) = a.stop_after {
        STOP_AFTER.store(k, Ordering::SeqCst);
    }
    let (result, out, s) = if let Some(dir) = &a.resume {
        let path = checkpoint::path_in(dir);
        let origin = path.display().to_string();
        let ck = Checkpoint::read(&path)?;
        let mut s = ck.settings.clone();
        s.device = a.flags.device;
        s.count_tests = a.flags.count_tests;
        if !a.flags.snapshots.is_empty() {
            s.snapshots = a.flags.snapshots.clone();
        }
        if a.flags.checkpoint_every.is_some() {
            s.checkpoint_every = a.flags.checkpoint_every;
        }
        s.validate().map_err(anyhow::Error::msg)?;
        let scene = crate::scene::file::load_scene(&s.scene)
            .with_context(|| format!("{origin}: loading the checkpoint's scene '{}'", s.scene))?;
        let out = prepare_out_dir(a.out.as_ref().unwrap_or(dir))?;
        print_warnings(&scene.warnings);
        let n = scene.warnings.len();
        let opts = RenderOptions {
            out: Some(out.clone()),
            registry,
            progress: std::io::stderr().is_terminal(),
            keep_last_gather_input: false,
        };
        (
            (resume(Arc::new(scene), &s, &opts, ck, &origin)?, n),
            out,
            s,
        )
    } else {
        let (scene, s) = a.flags.resolve()?;
        let out = prepare_out_dir(a.out.as_deref().unwrap_or("out/render".as_ref()))?;
        // A checkpoint left by an earlier render in this directory no longer describes it.
        let _ = std::fs::remove_file(checkpoint::path_in(&out));
        print_warnings(&scene.warnings);
        let n = scene.warnings.len();
        let opts = RenderOptions {
            out: Some(out.clone()),
            registry,
            progress: std::io::stderr().is_terminal(),
            keep_last_gather_input: false,
        };
        ((render(Arc::new(scene), &s, &opts)?, n), out, s)
    };
    let (result, scene_warnings) = result;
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
    let ck = checkpoint::path_in(&out);
    if ck.exists() && (s.checkpoint_every.is_some() || result.stats.iterations_done < s.iterations)
    {
        println!("wrote {}", ck.display());
    }
    if result.stats.iterations_done < s.iterations {
        // Interrupted: everything is written; report it in the exit status.
        std::process::exit(EXIT_INTERRUPTED);
    }
    Ok(())
}
