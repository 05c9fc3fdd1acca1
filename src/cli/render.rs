//! `ppmlab render`.

use super::args::{prepare_out_dir, print_warnings, RenderFlags};
use crate::checkpoint::{self, Checkpoint};
use crate::out_lock::OutDirLock;
use crate::render::{final_checkpoint, render, resume, write_outputs, RenderOptions, STOP_AFTER};
use crate::settings::RenderSettings;
use anyhow::Context;
use ppmlab_clustering::Registry;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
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
    /// (flags that change the result are refused; --out, --device, --snapshots,
    /// --checkpoint-every and --iterations may be given). With --iterations N (more than it
    /// has done) it extends a finished or interrupted render to N iterations.
    #[arg(
        long,
        value_name = "DIR",
        conflicts_with_all = ["scene", "width", "height", "photons", "alpha", "radius", "backend", "gather", "distance", "partitioner", "workgroup", "grid_divisions", "seed"]
    )]
    pub resume: Option<PathBuf>,
    /// Start over in an output directory that holds an unfinished (resumable) render, whose
    /// checkpoint is then deleted.
    #[arg(long)]
    pub force: bool,
    /// Keep no checkpoint of the finished render (by default checkpoint.bin keeps its state so
    /// that `--resume DIR --iterations N` can extend it: 64 bytes per hitpoint, at most one per
    /// pixel; at most 133 MB at 1920×1080).
    #[arg(long, conflicts_with = "checkpoint_every")]
    pub no_final_checkpoint: bool,
    /// No progress bar and no summary or "wrote" lines (warnings and errors still print).
    #[arg(long, short = 'q')]
    pub quiet: bool,
    /// Stop after K iterations as if interrupted (writes the outputs and a checkpoint; for tests).
    #[arg(long, hide = true, value_name = "K")]
    pub stop_after: Option<u32>,
}

/// Runs the subcommand; an interrupted render exits with [`EXIT_INTERRUPTED`] once its outputs
/// are written and the output directory's lock is released.
pub fn run(a: Args, registry: &Registry) -> anyhow::Result<()> {
    if run_locked(a, registry)? {
        std::process::exit(EXIT_INTERRUPTED);
    }
    Ok(())
}

/// Refuses to start a new render in `out` over an unfinished render (resumable from its
/// checkpoint) unless `force`; a finished render's checkpoint is replaced without a word.
fn protect_unfinished(out: &Path, force: bool) -> anyhow::Result<()> {
    let path = checkpoint::path_in(out);
    // What the refusal offers besides another --out and --force: a resume, where one can work.
    let (why, resume) = match Checkpoint::status(&path) {
        Ok(None) => return Ok(()),
        Ok(Some(st)) if st.is_finished() => return Ok(()),
        Ok(Some(st)) => (
            format!(
                "holds an unfinished render ({} of {} iterations done)",
                st.iterations_done, st.iterations
            ),
            format!(
                "continue it with `ppmlab render --resume {}`, ",
                out.display()
            ),
        ),
        Err(e) => (
            format!("holds a checkpoint this ppmlab cannot resume ({e:#})"),
            String::new(),
        ),
    };
    if force {
        eprintln!(
            "warning: --force: {} {why}; its checkpoint is deleted",
            out.display()
        );
        return Ok(());
    }
    anyhow::bail!(
        "--out {} {why}: {resume}choose another --out, or pass --force to start over (its \
         checkpoint is then deleted)",
        out.display()
    )
}

/// The settings a resumed render continues with: the checkpoint's, with the device, test
/// counting, snapshots, checkpoint interval and (only upward) iterations of this command line;
/// snapshots at iterations already done or past the end are named in a warning.
fn resume_settings(
    a: &Args,
    ck: &Checkpoint,
    dir: &Path,
    origin: &str,
) -> anyhow::Result<RenderSettings> {
    let mut s = ck.settings.clone();
    s.device = a.flags.device;
    s.count_tests = a.flags.count_tests;
    let done = ck.iterations_done;
    match a.flags.iterations {
        Some(n) if n <= done => anyhow::bail!(
            "--iterations {n}: the render in {} has {done} iterations done; expected more \
             than {done} to extend it",
            dir.display()
        ),
        Some(n) => s.iterations = n,
        None if ck.is_finished() => anyhow::bail!(
            "{origin}: the render is finished ({done} of {done} iterations): nothing to \
             continue; extend it with `ppmlab render --resume {} --iterations N` (N > {done})",
            dir.display()
        ),
        None => {}
    }
    if !a.flags.snapshots.is_empty() {
        let past: Vec<String> = a
            .flags
            .snapshots
            .iter()
            .filter(|&&k| k <= done)
            .map(|k| k.to_string())
            .collect();
        if !past.is_empty() {
            eprintln!(
                "warning: --snapshots {}: the checkpoint already holds {done} iterations; \
                 snapshots of iterations already done are not written",
                past.join(",")
            );
        }
        s.snapshots = a.flags.snapshots.clone();
    } else {
        let beyond: Vec<String> = s
            .snapshots
            .iter()
            .filter(|&&k| k > s.iterations)
            .map(|k| k.to_string())
            .collect();
        if !beyond.is_empty() {
            eprintln!(
                "warning: the checkpoint's snapshots {} lie past --iterations {}: not \
                 written",
                beyond.join(","),
                s.iterations
            );
            let n = s.iterations;
            s.snapshots.retain(|&k| k <= n);
        }
    }
    if a.flags.checkpoint_every.is_some() {
        s.checkpoint_every = a.flags.checkpoint_every;
    }
    s.validate().map_err(anyhow::Error::msg)?;
    Ok(s)
}

/// The render under the output directory's lock; true when it was interrupted.
fn run_locked(a: Args, registry: &Registry) -> anyhow::Result<bool> {
    if let Some(k) = a.stop_after {
        STOP_AFTER.store(k, Ordering::SeqCst);
    }
    let progress = !a.quiet && std::io::stderr().is_terminal();
    let (scene, s, out, ck) = if let Some(dir) = &a.resume {
        let path = checkpoint::path_in(dir);
        let origin = path.display().to_string();
        let ck = Checkpoint::read(&path)?;
        let s = resume_settings(&a, &ck, dir, &origin)?;
        let scene = crate::scene::file::load_scene(&s.scene)
            .with_context(|| format!("{origin}: loading the checkpoint's scene '{}'", s.scene))?;
        let out = prepare_out_dir(a.out.as_ref().unwrap_or(dir))?;
        (scene, s, out, Some((ck, origin)))
    } else {
        let (scene, s) = a.flags.resolve()?;
        let out = prepare_out_dir(a.out.as_deref().unwrap_or("out/render".as_ref()))?;
        (scene, s, out, None)
    };
    let lock = OutDirLock::acquire(&out, "--out")?;
    if let Some(w) = &lock.warning {
        eprintln!("warning: {w}");
    }
    let into_other = match (&ck, &a.resume) {
        (Some(_), Some(dir)) => !same_dir(dir, &out),
        _ => true,
    };
    if into_other {
        protect_unfinished(&out, a.force)?;
        // A checkpoint left by an earlier render in this directory no longer describes it.
        let _ = std::fs::remove_file(checkpoint::path_in(&out));
    }
    print_warnings(&scene.warnings);
    let scene_warnings = scene.warnings.len();
    let opts = RenderOptions {
        out: Some(out.clone()),
        registry,
        progress,
        keep_last_gather_input: false,
    };
    let scene = Arc::new(scene);
    let result = match ck {
        Some((ck, origin)) => resume(scene.clone(), &s, &opts, ck, &origin)?,
        None => render(scene.clone(), &s, &opts)?,
    };
    write_outputs(&result, &out)?;
    print_warnings(&result.stats.warnings[scene_warnings..]);
    let finished = result.stats.iterations_done >= s.iterations;
    let ck_path = checkpoint::path_in(&out);
    // The loop wrote the checkpoint when interrupted and at every --checkpoint-every; a
    // finished render keeps its final state unless asked not to.
    let final_written = finished && !a.no_final_checkpoint && s.checkpoint_every.is_none();
    if final_written {
        final_checkpoint(&result, &scene).write(&ck_path)?;
    } else if finished && a.no_final_checkpoint {
        let _ = std::fs::remove_file(&ck_path);
    }
    if !a.quiet {
        let m = &result.stats.median;
        println!(
            "rendered {} ({}×{}, {} iterations × {} photons) on {} [{}]: gather {:.2} ms/iteration, wall {:.2} s",
            result.stats.scene_name, s.width, s.height, result.stats.iterations_done, s.photons, result.stats.backend, result.stats.device, m.gather_ms, result.stats.wall_s
        );
        for f in ["render.png", "render.exr", "stats.json"] {
            println!("wrote {}", out.join(f).display());
        }
        if ck_path.exists() && (final_written || s.checkpoint_every.is_some() || !finished) {
            println!("wrote {}", ck_path.display());
        }
    }
    drop(lock);
    Ok(!finished)
}

/// True when two paths name one directory.
fn same_dir(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(x), Ok(y)) => x == y,
        _ => a == b,
    }
}
