//! One run: settings from the parameters, the render, layout statistics with the last
//! iteration's photons, error against the (cached) reference, and error at checkpoints.

use super::context::Context;
use super::plan::PlannedRun;
use super::predict::predict;
use super::results::{Row, SnapshotRow};
use super::watchdog::Watchdog;
use crate::image::{compare_with_variance, Image};
use crate::render::{render, RenderOptions};
use crate::stats::version_string;

/// Resets the process's peak-RSS counter (Linux clear_refs 5), so VmHWM covers one run.
fn reset_peak_rss() {
    let _ = std::fs::write("/proc/self/clear_refs", "5");
}

/// The outcome of a run: its row and its checkpoint errors.
pub struct Outcome {
    /// The row.
    pub row: Row,
    /// Error at checkpoints.
    pub snapshots: Vec<SnapshotRow>,
    /// True when Ctrl-C stopped the render (the row should not be recorded).
    pub interrupted: bool,
}

fn base_row(run: &PlannedRun) -> Row {
    let p = &run.params;
    let mut row = Row::for_run(&p.settings, p.repetition, p.reference_spp);
    row.key = p.key();
    row.groups = run.groups.join("+");
    row.status = "failed".into();
    row.version = version_string();
    row
}

/// Runs one planned run; errors and panics become a failed row with the error text.
pub fn execute(ctx: &mut Context, run: &PlannedRun) -> Outcome {
    let mut row = base_row(run);
    let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        execute_inner(ctx, run, &mut row)
    }));
    match r {
        Ok(Ok((snaps, interrupted))) => {
            row.status = "ok".into();
            Outcome {
                row,
                snapshots: snaps,
                interrupted,
            }
        }
        Ok(Err(e)) => {
            row.status = "failed".into();
            row.error = format!("{e:#}").replace(['\n', '\r'], " ");
            Outcome {
                row,
                snapshots: Vec::new(),
                interrupted: false,
            }
        }
        Err(panic) => {
            let msg = panic
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "unknown panic".into());
            row.status = "failed".into();
            row.error = format!("panic: {msg}").replace(['\n', '\r'], " ");
            Outcome {
                row,
                snapshots: Vec::new(),
                interrupted: false,
            }
        }
    }
}

fn execute_inner(
    ctx: &mut Context,
    run: &PlannedRun,
    row: &mut Row,
) -> anyhow::Result<(Vec<SnapshotRow>, bool)> {
    let p = &run.params;
    let ps = &p.settings;
    let scene = ctx.scene(&ps.scene)?;
    let s = p.render_settings(&ctx.resolve_scene(&ps.scene));
    s.validate().map_err(anyhow::Error::msg)?;
    let reference = if p.reference_spp > 0 {
        Some(ctx.reference(&ps.scene, ps.width, ps.height, p.reference_spp)?)
    } else {
        None
    };
    let snap_dir = if s.snapshots.is_empty() {
        None
    } else {
        let d = ctx
            .dir
            .join("tmp")
            .join(format!("{:016x}", crate::hash::fnv1a(p.key().as_bytes())));
        std::fs::create_dir_all(&d)?;
        Some(d)
    };
    reset_peak_rss();
    let opts = RenderOptions {
        out: snap_dir.clone(),
        registry: ctx.registry,
        progress: false,
        keep_last_gather_input: true,
    };
    let watchdog = ctx.timeout_s.map(Watchdog::start);
    let result = render(scene.clone(), &s, &opts);
    let timed_out = watchdog.map(|w| w.stop()).unwrap_or(false);
    let out = result?;
    let st = &out.stats;
    if timed_out && st.iterations_done < s.iterations {
        anyhow::bail!(
            "timed out after {:.0} s (run_timeout_s) with {} of {} iterations done",
            ctx.timeout_s.unwrap_or(0.0),
            st.iterations_done,
            s.iterations
        );
    }
    let interrupted = st.iterations_done < s.iterations;
    row.backend_used = st.backend.clone();
    row.device = st.device.clone();
    row.initial_radius = Some(st.initial_radius);
    row.hitpoints = Some(st.hitpoints);
    row.eye_ms = Some(st.median.eye_ms);
    row.photon_ms = Some(st.median.photon_ms);
    row.sort_ms = Some(st.median.sort_ms);
    row.gather_ms = Some(st.median.gather_ms);
    row.synthesis_ms = Some(st.median.synthesis_ms);
    row.wall_s = Some(st.wall_s);
    row.iterations_done = Some(st.iterations_done);
    row.photons_stored = Some(st.photons_stored);
    row.device_memory_bytes = Some(st.device_memory_bytes);
    row.peak_rss_bytes = Some(st.peak_resident_bytes);
    row.gather_used = st.effective.gather.clone();
    row.distance_used = st.effective.distance.clone();
    row.grid_divisions_used = Some(st.effective.grid_divisions);
    row.warnings = st.warnings.join("; ").replace(['\n', '\r'], " ");
    // The device's own counters of the render's last gather (OpenCL with count_tests).
    if let Some(c) = &st.counts {
        row.measured_tests_per_hitpoint = Some(c.last_tests_per_hitpoint);
        // grid-packet's third counter is the photons its packets read, not staged photons.
        row.staged_tests_per_hitpoint = (s.gather.stages() && c.last_staged_per_hitpoint > 0.0)
            .then_some(c.last_staged_per_hitpoint);
        row.ideal_tests_per_hitpoint = Some(c.last_ideal_per_hitpoint);
    }
    if let Some(l) = &st.layout {
        row.filler_ratio = Some(l.filler_ratio);
        row.workgroups = Some(l.workgroups as u64);
        row.build_ms = Some(l.build_ms);
        row.mean_cells_per_hitpoint = Some(l.mean_cells_per_hitpoint);
        if st.iterations_done > 0 && !out.hitpoints.is_empty() {
            predict(&scene, &s, &out, row, &ctx.dir);
        }
    }
    let mut snaps = Vec::new();
    if let Some(r) = &reference {
        let e = compare_with_variance(&out.image, &r.mean, &r.variance)?;
        if e.pixels_skipped > 0 {
            anyhow::bail!(
                "{} of {} pixels of the image or its reference are NaN or infinite; error \
                 metrics over the rest would mislead",
                e.pixels_skipped,
                e.pixels_skipped + e.pixels_compared
            );
        }
        row.rmse = Some(e.rmse);
        row.corrected_rmse = e.corrected_rmse;
        row.reference_noise_rmse = e.reference_noise_rmse;
        row.relative_rmse = Some(e.relative_rmse);
        row.mean_relative_luminance_difference = Some(e.mean_relative_luminance_difference);
        // Render time up to iteration k: eye pass + layout + iterations 1..k (+ synthesis).
        let base_ms = st.median.eye_ms
            + st.layout.as_ref().map_or(0.0, |l| l.build_ms)
            + st.median.synthesis_ms;
        let cum = |k: u32| -> f64 {
            base_ms
                + st.series
                    .iter()
                    .take(k as usize)
                    .map(|t| t.photon_ms + t.sort_ms + t.gather_ms)
                    .sum::<f64>()
        };
        if let Some(d) = &snap_dir {
            for &k in &s.snapshots {
                let f = d.join(format!("snapshot_{k:05}.exr"));
                if !f.exists() {
                    continue;
                }
                let img = Image::read_exr(&f)?;
                let e = compare_with_variance(&img, &r.mean, &r.variance)?;
                snaps.push(SnapshotRow {
                    key: row.key.clone(),
                    iteration: k,
                    photons_emitted: k as u64 * s.photons as u64,
                    time_s: cum(k) / 1e3,
                    rmse: e.rmse,
                    corrected_rmse: e.corrected_rmse,
                    relative_rmse: e.relative_rmse,
                    mean_relative_luminance_difference: e.mean_relative_luminance_difference,
                });
            }
        }
        if !ps.snapshots.is_empty() {
            let k = st.iterations_done;
            snaps.push(SnapshotRow {
                key: row.key.clone(),
                iteration: k,
                photons_emitted: st.photons_emitted,
                time_s: cum(k) / 1e3,
                rmse: e.rmse,
                corrected_rmse: e.corrected_rmse,
                relative_rmse: e.relative_rmse,
                mean_relative_luminance_difference: e.mean_relative_luminance_difference,
            });
        }
    }
    if let Some(d) = &snap_dir {
        let _ = std::fs::remove_dir_all(d);
    }
    Ok((snaps, interrupted))
}
