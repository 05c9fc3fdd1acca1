//! The render loop, written once: eye pass, layout, iterations with snapshots, synthesis and
//! outputs, checkpoints and resume. It drives either backend through the [`Backend`] trait.

use crate::backend::{Backend, Effective, IterationTimes};
use crate::checkpoint::{self, Checkpoint};
use crate::cpu::CpuBackend;
use crate::fingerprint::SceneFingerprint;
use crate::image::Image;
use crate::pipeline::{build_layout, initial_radius, CountSummary, EyePass, TestCounts};
use crate::scene::Scene;
use crate::settings::{BackendKind, RenderSettings};
use crate::stats::{median, peak_resident_bytes, version_string, RenderStats, StageMedians};
use crate::types::Hitpoint;
use anyhow::Context;
use ppmlab_clustering::{PartitionerConfig, Registry, WorkgroupLayout};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::sync::Arc;
use std::time::Instant;

/// Set by the Ctrl-C handler: the loop stops after the current iteration and writes its results.
pub static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// Options of a render beyond its settings.
pub struct RenderOptions<'a> {
    /// Output directory for snapshots (and checkpoints); None writes nothing during the loop.
    pub out: Option<PathBuf>,
    /// Partitioner registry.
    pub registry: &'a Registry,
    /// Show a progress bar (hidden anyway when stderr is not a terminal).
    pub progress: bool,
    /// Keep the hitpoints as the last gather read them (before its update), so that what the
    /// layout predicts for that gather can be computed on the same radii
    /// ([`RenderOutput::last_gather_input`]).
    pub keep_last_gather_input: bool,
}

impl<'a> RenderOptions<'a> {
    /// Options that write nothing during the loop and show no progress bar.
    pub fn new(registry: &'a Registry) -> Self {
        RenderOptions {
            out: None,
            registry,
            progress: false,
            keep_last_gather_input: false,
        }
    }
}

/// A finished (or interrupted) render.
pub struct RenderOutput {
    /// The image: directly seen emission plus the PPM estimate.
    pub image: Image,
    /// Statistics.
    pub stats: RenderStats,
    /// The final hitpoint state.
    pub hitpoints: Vec<Hitpoint>,
    /// The workgroup layout.
    pub layout: WorkgroupLayout,
    /// The hitpoints as the last iteration's gather read them (before its update), with
    /// `keep_last_gather_input`, when the render ran to its last iteration.
    pub last_gather_input: Option<Vec<Hitpoint>>,
}

/// Builds the backend the settings ask for.
pub fn make_backend(scene: Arc<Scene>, s: &RenderSettings) -> anyhow::Result<Box<dyn Backend>> {
    match s.backend {
        BackendKind::Cpu => Ok(Box::new(CpuBackend::new(scene, s))),
        BackendKind::OpenCl => crate::opencl::backend(scene, s),
        BackendKind::Auto => {
            if crate::opencl::device_available() {
                crate::opencl::backend(scene, s)
            } else {
                Ok(Box::new(CpuBackend::new(scene, s)))
            }
        }
    }
}

/// The image from directly seen emission plus per-hitpoint radiance.
pub fn compose(
    width: u32,
    height: u32,
    direct: &[[f32; 3]],
    hitpoints: &[Hitpoint],
    radiance: &[[f32; 3]],
) -> Image {
    let mut img = Image::black(width, height);
    img.data.copy_from_slice(direct);
    for (h, l) in hitpoints.iter().zip(radiance) {
        let p = &mut img.data[h.pixel() as usize];
        for c in 0..3 {
            p[c] += l[c];
        }
    }
    img
}

/// Writes render.png and render.exr (or a snapshot's pair) into `dir`.
pub fn write_image(img: &Image, dir: &Path, stem: &str) -> anyhow::Result<()> {
    img.write_png(&dir.join(format!("{stem}.png")))?;
    img.write_exr(&dir.join(format!("{stem}.exr")))
}

/// Runs a whole render.
pub fn render(
    scene: Arc<Scene>,
    s: &RenderSettings,
    opts: &RenderOptions,
) -> anyhow::Result<RenderOutput> {
    run(scene, s, opts, None)
}

/// Continues a render from a checkpoint: the eye pass and layout are recomputed (they are
/// deterministic given the settings), checked against the checkpoint's hitpoints, and the
/// iterations go on from the checkpoint's up to `s.iterations`, which may exceed the
/// checkpoint's (extending a finished render) but not fall below the iterations done. `s` must
/// match the checkpoint's settings in everything else that changes the result
/// ([`Checkpoint::check_settings`]); the device, snapshots, checkpoint interval and test
/// counting may differ. The scene must be the checkpoint's ([`Checkpoint::check_scene`]).
/// `origin` names the checkpoint in errors.
pub fn resume(
    scene: Arc<Scene>,
    s: &RenderSettings,
    opts: &RenderOptions,
    checkpoint: Checkpoint,
    origin: &str,
) -> anyhow::Result<RenderOutput> {
    checkpoint.check_settings(s, origin)?;
    checkpoint.check_extension(s.iterations, origin)?;
    if checkpoint.scene_name != scene.name {
        anyhow::bail!(
            "{origin}: the checkpoint is of scene '{}', not '{}'",
            checkpoint.scene_name,
            scene.name
        );
    }
    checkpoint.check_scene(&SceneFingerprint::of(&scene), origin)?;
    run(scene, s, opts, Some((checkpoint, origin)))
}

/// The final state of a finished (or interrupted) render as a checkpoint, from which
/// `ppmlab render --resume DIR --iterations N` extends it.
pub fn final_checkpoint(out: &RenderOutput, scene: &Scene) -> Checkpoint {
    Checkpoint {
        settings: out.stats.settings.clone(),
        scene_name: out.stats.scene_name.clone(),
        backend: out.stats.backend.clone(),
        iterations_done: out.stats.iterations_done,
        initial_radius: out.stats.initial_radius,
        hitpoints: out.hitpoints.clone(),
        series: out.stats.series.clone(),
        wall_s: out.stats.wall_s,
        fingerprint: SceneFingerprint::of(scene),
    }
}

/// Iterations after which the loop stops as if interrupted (u32::MAX: never). A test hook: the
/// hidden `--stop-after` flag of `ppmlab render` sets it.
pub static STOP_AFTER: AtomicU32 = AtomicU32::new(u32::MAX);

fn run(
    scene: Arc<Scene>,
    s: &RenderSettings,
    opts: &RenderOptions,
    resume_from: Option<(Checkpoint, &str)>,
) -> anyhow::Result<RenderOutput> {
    s.validate_for(&scene).map_err(anyhow::Error::msg)?;
    // Refuse an unknown partitioner before the (possibly long) eye pass.
    let cfg = PartitionerConfig {
        workgroup: s.workgroup,
        seed: s.seed as u64,
        grid_divisions: s.grid_divisions,
        ..Default::default()
    };
    opts.registry
        .build(&s.partitioner, &cfg)
        .map_err(|e| anyhow::anyhow!("--partitioner {}: {e}", s.partitioner))?;
    // Probe OpenCL (once per process, cached) before the clock: choosing the backend is no part
    // of the render's wall time; building it (context, program) is.
    if s.backend != BackendKind::Cpu {
        crate::opencl::device_available();
    }
    let wall = Instant::now();
    let mut backend = make_backend(scene.clone(), s)?;
    let effective = backend.effective();
    if let Some((ck, origin)) = &resume_from {
        if ck.backend != backend.name() {
            anyhow::bail!("{origin}: the checkpoint was rendered by the {} backend, this run would use {}; expected the same backend", ck.backend, backend.name());
        }
    }
    let (eye, eye_ms) = backend.eye_pass()?;
    let r0 = initial_radius(&scene, s, &eye);
    let footprint = crate::pipeline::median_footprint(&scene, s, &eye);
    let EyePass {
        mut hitpoints,
        direct,
        ..
    } = eye;
    for h in &mut hitpoints {
        h.pos_r2[3] = r0 * r0;
    }
    let mut warnings = scene.warnings.clone();
    warnings.extend(crate::pipeline::limits::radius_warnings(
        &scene, s, footprint, r0,
    ));
    warnings.extend(unhonoured(s, &effective, backend.name()));
    if s.backend == BackendKind::Auto && !crate::opencl::BUILT {
        warnings.push(
            "--backend auto: OpenCL was not built into this ppmlab, so the CPU backend ran".into(),
        );
    }
    if hitpoints.is_empty() {
        warnings.push("the camera sees no diffuse surface: the image holds only directly seen emission (black if none)".into());
    }
    // The layout is built from the initial hitpoints, also when resuming, so it is the same.
    let (layout, layout_stats, params) = build_layout(&scene, s, &hitpoints, opts.registry)?;
    let mut series: Vec<IterationTimes> = Vec::with_capacity(s.iterations as usize);
    let mut start = 0u32;
    let mut wall_before = 0.0;
    if let Some((ck, origin)) = resume_from {
        ck.check_hitpoints(&hitpoints, r0, origin)?;
        hitpoints = ck.hitpoints;
        start = ck.iterations_done;
        series = ck.series;
        wall_before = ck.wall_s;
        let extended = if s.iterations != ck.settings.iterations {
            format!(
                " (the checkpoint's render asked for {})",
                ck.settings.iterations
            )
        } else {
            String::new()
        };
        warnings.push(format!(
            "resumed from {origin} at iteration {start} of {}{extended}",
            s.iterations
        ));
    }
    let fingerprint = SceneFingerprint::of(&scene);
    backend.prepare(&hitpoints, &layout)?;
    drop(hitpoints);
    let bar = progress_bar(opts.progress, s.iterations as u64);
    bar.set_position(start as u64);
    let mut done = start;
    let save = |backend: &mut Box<dyn Backend>,
                done: u32,
                series: &[IterationTimes],
                dir: &Path|
     -> anyhow::Result<()> {
        let ck = Checkpoint {
            settings: s.clone(),
            scene_name: scene.name.clone(),
            backend: backend.name().to_string(),
            iterations_done: done,
            initial_radius: r0,
            hitpoints: backend.hitpoints()?,
            series: series.to_vec(),
            wall_s: wall_before + wall.elapsed().as_secs_f64(),
            fingerprint,
        };
        ck.write(&checkpoint::path_in(dir))
    };
    let mut last_gather_input = None;
    for it in start..s.iterations {
        if opts.keep_last_gather_input && it + 1 == s.iterations {
            last_gather_input = Some(backend.hitpoints()?);
        }
        let t = backend.iterate(it)?;
        series.push(t);
        done = it + 1;
        bar.inc(1);
        if let (Some(dir), true) = (&opts.out, s.snapshots.contains(&done)) {
            let (rad, _) = backend.synthesize(done as u64 * s.photons as u64)?;
            let hp = backend.hitpoints()?;
            write_image(
                &compose(s.width, s.height, &direct, &hp, &rad),
                dir,
                &format!("snapshot_{done:05}"),
            )?;
        }
        let interrupted =
            INTERRUPTED.load(Ordering::SeqCst) || done >= STOP_AFTER.load(Ordering::SeqCst);
        let periodic = s
            .checkpoint_every
            .is_some_and(|k| done.is_multiple_of(k) || done == s.iterations);
        if let (Some(dir), true) = (&opts.out, periodic || (interrupted && done < s.iterations)) {
            save(&mut backend, done, &series, dir)?;
        }
        if interrupted && done < s.iterations {
            let how = match &opts.out {
                Some(dir) => format!("; continue with `ppmlab render --resume {}`", dir.display()),
                None => String::new(),
            };
            warnings.push(format!(
                "interrupted after iteration {done} of {}{how}",
                s.iterations
            ));
            break;
        }
    }
    bar.finish_and_clear();
    let emitted = done as u64 * s.photons as u64;
    let (radiance, synthesis_ms) = backend.synthesize(emitted)?;
    let final_hp = backend.hitpoints()?;
    let image = compose(s.width, s.height, &direct, &final_hp, &radiance);
    if !image.is_finite() {
        warnings.push("the image holds NaN or infinite pixels".into());
    }
    let col = |f: fn(&IterationTimes) -> f64| median(&series.iter().map(f).collect::<Vec<_>>());
    let counted: Vec<TestCounts> = series.iter().filter_map(|t| t.counts).collect();
    let stats = RenderStats {
        version: version_string(),
        settings: s.clone(),
        scene_name: scene.name.clone(),
        backend: backend.name().to_string(),
        device: backend.device(),
        pixels: s.width as u64 * s.height as u64,
        hitpoints: final_hp.len() as u64,
        initial_radius: r0,
        iterations_done: done,
        photons_emitted: emitted,
        photons_stored: series.iter().map(|t| t.photons_stored).sum(),
        median: StageMedians {
            eye_ms,
            photon_ms: col(|t| t.photon_ms),
            sort_ms: col(|t| t.sort_ms),
            gather_ms: col(|t| t.gather_ms),
            synthesis_ms,
        },
        counts: CountSummary::of(&counted),
        effective,
        series,
        layout: Some(layout_stats),
        partitioner_params: params,
        device_memory_bytes: backend.device_memory(),
        photon_bytes_per_stored: backend.photon_bytes_per_stored(),
        peak_resident_bytes: peak_resident_bytes(),
        wall_s: wall_before + wall.elapsed().as_secs_f64(),
        warnings,
    };
    Ok(RenderOutput {
        image,
        stats,
        hitpoints: final_hp,
        layout,
        last_gather_input,
    })
}

/// Warnings for settings the backend does not honour (they are recorded as what ran, in
/// `RenderStats::effective`, not as asked).
fn unhonoured(s: &RenderSettings, e: &Effective, backend: &str) -> Vec<String> {
    let d = RenderSettings::default();
    let mut w = Vec::new();
    if e.gather != s.gather.name() && (s.gather != d.gather || s.distance != d.distance) {
        w.push(format!(
            "the {backend} backend's gather is the {}: --gather {} and --distance {} have no \
             effect (stats.json records what ran)",
            e.gather,
            s.gather,
            s.distance.name()
        ));
    }
    if s.count_tests && !e.count_tests {
        w.push(format!(
            "the {backend} backend does not count distance tests: --count-tests has no effect"
        ));
    }
    if e.grid_divisions != s.grid_divisions {
        w.push(format!(
            "--grid-divisions {} is outside 1..={}: the grids use n = {}",
            s.grid_divisions,
            ppmlab_clustering::grid::MAX_DIVISIONS,
            e.grid_divisions
        ));
    }
    w
}

/// Writes render.png, render.exr and stats.json into `dir`.
pub fn write_outputs(out: &RenderOutput, dir: &Path) -> anyhow::Result<()> {
    write_image(&out.image, dir, "render")?;
    let json = serde_json::to_string_pretty(&out.stats)?;
    std::fs::write(dir.join("stats.json"), json)
        .with_context(|| format!("{}: cannot write stats.json", dir.display()))
}

fn progress_bar(show: bool, n: u64) -> indicatif::ProgressBar {
    if !show {
        return indicatif::ProgressBar::hidden();
    }
    let bar =
        indicatif::ProgressBar::with_draw_target(Some(n), indicatif::ProgressDrawTarget::stderr());
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{elapsed_precise} [{bar:40}] {pos}/{len} iterations ({eta} left)",
    ) {
        bar.set_style(style);
    }
    bar
}
