//! One run: settings from the parameters, the render, layout statistics with the last
//! iteration's photons, error against the (cached) reference, and error at checkpoints.

use super::plan::PlannedRun;
use super::results::{Row, SnapshotRow};
use crate::image::{compare_with_variance, Image};
use crate::pipeline::{object_grids, sites};
use crate::render::{render, RenderOptions, RenderOutput};
use crate::scene::Scene;
use crate::settings::RenderSettings;
use crate::stats::version_string;
use ppmlab_clustering::stats::group_cell_range;
use ppmlab_clustering::{
    ideal_tests_per_hitpoint, HitpointSite, ObjectGrid, PhotonCellCounts, PhotonSite, Registry,
    WorkgroupLayout,
};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Scenes and references shared across runs.
pub struct Context<'a> {
    /// Output directory.
    pub dir: PathBuf,
    /// Folder of the spec (relative scene paths resolve against it).
    pub spec_dir: PathBuf,
    /// Partitioner registry.
    pub registry: &'a Registry,
    /// Wall-clock limit of one run (s).
    pub timeout_s: Option<f64>,
    scenes: HashMap<String, Arc<Scene>>,
    references: HashMap<(String, u32, u32), Arc<Reference>>,
}

impl<'a> Context<'a> {
    /// A context writing into `dir`.
    pub fn new(dir: &Path, spec_dir: &Path, registry: &'a Registry) -> Self {
        Context {
            dir: dir.to_path_buf(),
            spec_dir: spec_dir.to_path_buf(),
            registry,
            timeout_s: None,
            scenes: HashMap::new(),
            references: HashMap::new(),
        }
    }

    /// The path a scene spec resolves to: built-in names as they are, relative paths against
    /// the spec's folder when the file is there.
    pub fn resolve_scene(&self, scene: &str) -> String {
        if crate::scene::builtin::NAMES.contains(&scene) || Path::new(scene).is_absolute() {
            return scene.to_string();
        }
        let p = self.spec_dir.join(scene);
        if p.exists() {
            p.display().to_string()
        } else {
            scene.to_string()
        }
    }

    fn scene(&mut self, scene: &str) -> anyhow::Result<Arc<Scene>> {
        if let Some(s) = self.scenes.get(scene) {
            return Ok(s.clone());
        }
        let s = Arc::new(crate::scene::file::load_scene(&self.resolve_scene(scene))?);
        self.scenes.insert(scene.to_string(), s.clone());
        Ok(s)
    }

    /// The path-traced reference of `scene` at `w`×`h` with at least `spp` samples and its
    /// per-pixel variance, rendered once and cached in DIR/reference_<scene>_<w>x<h>.exr and
    /// …_variance.exr (its spp in a .json beside them). A cache without the variance (written
    /// by an older version) is rendered again.
    pub fn reference(
        &mut self,
        scene: &str,
        w: u32,
        h: u32,
        spp: u32,
    ) -> anyhow::Result<Arc<Reference>> {
        let k = (scene.to_string(), w, h);
        if let Some(r) = self.references.get(&k) {
            return Ok(r.clone());
        }
        let path = reference_path(&self.dir, scene, w, h);
        let var_path = variance_path(&path);
        let meta = path.with_extension("json");
        let cached_spp = std::fs::read_to_string(&meta)
            .ok()
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
            .and_then(|v| v["spp"].as_u64())
            .unwrap_or(0);
        let r = if path.exists() && var_path.exists() && cached_spp >= spp as u64 {
            Reference {
                mean: Image::read_exr(&path)?,
                variance: Image::read_exr(&var_path)?,
            }
        } else {
            let sc = self.scene(scene)?;
            eprintln!("rendering the reference of {scene} at {w}×{h}, {spp} spp …");
            let t = std::time::Instant::now();
            let (mean, variance) = crate::reference::render_with_variance(&sc, w, h, spp, 0x5eed);
            mean.write_exr(&path)?;
            variance.write_exr(&var_path)?;
            let info = serde_json::json!({ "scene": scene, "width": w, "height": h, "spp": spp, "seconds": t.elapsed().as_secs_f64(), "version": version_string() });
            std::fs::write(&meta, serde_json::to_string_pretty(&info)?)?;
            Reference { mean, variance }
        };
        let r = Arc::new(r);
        self.references.insert(k, r.clone());
        Ok(r)
    }
}

/// A path-traced reference image and the variance of each of its pixels' means.
pub struct Reference {
    /// The reference image.
    pub mean: Image,
    /// Per pixel and channel: sample variance / spp.
    pub variance: Image,
}

/// The variance image beside a reference EXR.
pub fn variance_path(reference: &Path) -> PathBuf {
    let stem = reference
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    reference.with_file_name(format!("{stem}_variance.exr"))
}

/// File-name-safe form of a scene spec (a path's file stem).
pub fn scene_label(scene: &str) -> String {
    let stem = Path::new(scene)
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| scene.to_string());
    stem.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// DIR/reference_<scene>_<w>x<h>.exr.
pub fn reference_path(dir: &Path, scene: &str, w: u32, h: u32) -> PathBuf {
    dir.join(format!("reference_{}_{w}x{h}.exr", scene_label(scene)))
}

/// The most summed-volume-table cells (over all objects) the predicted-test count may
/// allocate (8 bytes each); beyond it (very large n on solid objects) the column is omitted.
const MAX_TABLE_CELLS: f64 = 1e7;

/// Cells searched by the ideal count (Σ over hitpoints of the cells of its own sphere's box)
/// beyond which it is omitted.
const MAX_IDEAL_WORK: f64 = 6e7;

/// Σ_g W·photons(cells_g) / real hitpoints: the distance tests per real hitpoint the layout
/// implies when every lane of group g (fillers included) tests the photons in the cells
/// overlapped by g's hitpoint box grown by its largest radius (as `LayoutStats`).
pub fn predicted_tests(
    layout: &WorkgroupLayout,
    sites: &[HitpointSite],
    grids: &[ObjectGrid],
    photons: &[PhotonSite],
) -> f64 {
    let counts = PhotonCellCounts::new(photons, grids);
    let real: usize = layout.groups.iter().map(|g| g.real).sum();
    let total: f64 = (0..layout.groups.len())
        .map(|g| {
            let obj = layout.groups[g].object;
            let Some(grid) = grids.get(obj as usize) else {
                return 0.0;
            };
            let (lo, hi) = group_cell_range(grid, sites, layout.members(g));
            counts.count_in(obj, lo, hi) as f64
        })
        .sum();
    total * layout.workgroup as f64 / real.max(1) as f64
}

/// [`predicted_tests`] without count tables (for grids too fine to tabulate): each group
/// checks its object's photons' cells against its cell range. None when that would take more
/// than 4·10⁹ checks.
pub fn predicted_tests_sparse(
    layout: &WorkgroupLayout,
    sites: &[HitpointSite],
    grids: &[ObjectGrid],
    photons: &[PhotonSite],
) -> Option<f64> {
    let mut cells: Vec<Vec<[u32; 3]>> = vec![Vec::new(); grids.len()];
    for p in photons {
        if let Some(g) = grids.get(p.object as usize) {
            cells[p.object as usize].push(g.cell_of(p.position));
        }
    }
    let work: f64 = layout
        .groups
        .iter()
        .map(|g| cells.get(g.object as usize).map_or(0, |c| c.len()) as f64)
        .sum();
    if work > 4e9 {
        return None;
    }
    use rayon::prelude::*;
    let real: usize = layout.groups.iter().map(|g| g.real).sum();
    let total: f64 = (0..layout.groups.len())
        .into_par_iter()
        .map(|g| {
            let obj = layout.groups[g].object as usize;
            let Some(grid) = grids.get(obj) else {
                return 0.0;
            };
            let (lo, hi) = group_cell_range(grid, sites, layout.members(g));
            cells[obj]
                .iter()
                .filter(|c| (0..3).all(|a| c[a] >= lo[a] && c[a] <= hi[a]))
                .count() as f64
        })
        .sum();
    Some(total * layout.workgroup as f64 / real.max(1) as f64)
}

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
            .join(format!("{:016x}", fxhash(&p.key())));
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
        row.staged_tests_per_hitpoint =
            (c.last_staged_per_hitpoint > 0.0).then_some(c.last_staged_per_hitpoint);
        row.ideal_tests_per_hitpoint = Some(c.last_ideal_per_hitpoint);
    }
    if let Some(l) = &st.layout {
        row.filler_ratio = Some(l.filler_ratio);
        row.workgroups = Some(l.workgroups as u64);
        row.build_ms = Some(l.build_ms);
        row.mean_cells_per_hitpoint = Some(l.mean_cells_per_hitpoint);
        if st.iterations_done > 0 && !out.hitpoints.is_empty() {
            predict(&scene, &s, &out, row);
        }
    }
    let mut snaps = Vec::new();
    if let Some(r) = &reference {
        let e = compare_with_variance(&out.image, &r.mean, &r.variance)?;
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

/// What the layout predicts for the render's last gather, on the radii that gather read
/// (`RenderOutput::last_gather_input`; the final radii when the render did not keep them) and
/// the last iteration's photons, re-traced on the CPU (the same counter-based streams both
/// backends use): the predicted tests always, and the ideal where the device did not count it
/// and the brute force is cheap.
fn predict(scene: &Arc<Scene>, s: &RenderSettings, out: &RenderOutput, row: &mut Row) {
    let st = &out.stats;
    let grids = object_grids(scene, s.grid_divisions);
    let table_cells: f64 = grids
        .iter()
        .map(|g| g.dims.iter().map(|&d| d as f64 + 1.0).product::<f64>())
        .sum();
    let photons = crate::cpu::photon::photon_pass(scene, s.seed, st.iterations_done - 1, s.photons);
    let ps: Vec<PhotonSite> = photons.iter().map(|ph| ph.site()).collect();
    let site_list = sites(out.last_gather_input.as_deref().unwrap_or(&out.hitpoints));
    if table_cells <= MAX_TABLE_CELLS {
        row.predicted_tests_per_hitpoint =
            Some(predicted_tests(&out.layout, &site_list, &grids, &ps));
    } else {
        match predicted_tests_sparse(&out.layout, &site_list, &grids, &ps) {
            Some(p) => row.predicted_tests_per_hitpoint = Some(p),
            None => push_warning(
                row,
                &format!(
                    "predicted tests omitted: too large to count ({:.0}M grid cells)",
                    table_cells / 1e6
                ),
            ),
        }
    }
    // The ideal is a brute force over each hitpoint's own cells: only where that is cheap.
    if row.ideal_tests_per_hitpoint.is_none() {
        let own_cells: f64 = site_list
            .iter()
            .map(|h| {
                let g = &grids[h.object as usize];
                let (lo, hi) = g.cell_range(h.position, h.radius);
                ObjectGrid::range_len(lo, hi) as f64
            })
            .sum();
        if own_cells <= MAX_IDEAL_WORK {
            row.ideal_tests_per_hitpoint = Some(ideal_tests_per_hitpoint(
                &out.layout,
                &site_list,
                &grids,
                &ps,
            ));
        } else {
            push_warning(
                row,
                &format!(
                    "ideal tests omitted: {:.0}M cells to search",
                    own_cells / 1e6
                ),
            );
        }
    }
}

fn push_warning(row: &mut Row, w: &str) {
    if !row.warnings.is_empty() {
        row.warnings.push_str("; ");
    }
    row.warnings.push_str(w);
}

/// Stops a render past its time limit through the render loop's interrupt flag (the loop
/// ends after its current iteration); `stop` clears the flag again if it was the one to set it.
struct Watchdog {
    done: Arc<std::sync::atomic::AtomicBool>,
    fired: Arc<std::sync::atomic::AtomicBool>,
    thread: std::thread::JoinHandle<()>,
}

impl Watchdog {
    fn start(limit_s: f64) -> Self {
        use std::sync::atomic::{AtomicBool, Ordering};
        let done = Arc::new(AtomicBool::new(false));
        let fired = Arc::new(AtomicBool::new(false));
        let (d, f) = (done.clone(), fired.clone());
        let thread = std::thread::spawn(move || {
            let t0 = std::time::Instant::now();
            while !d.load(Ordering::SeqCst) {
                if t0.elapsed().as_secs_f64() > limit_s {
                    if !crate::render::INTERRUPTED.swap(true, Ordering::SeqCst) {
                        f.store(true, Ordering::SeqCst);
                    }
                    return;
                }
                std::thread::sleep(std::time::Duration::from_millis(50));
            }
        });
        Watchdog {
            done,
            fired,
            thread,
        }
    }
    /// True when the limit was hit.
    fn stop(self) -> bool {
        use std::sync::atomic::Ordering;
        self.done.store(true, Ordering::SeqCst);
        let _ = self.thread.join();
        let fired = self.fired.load(Ordering::SeqCst);
        if fired {
            crate::render::INTERRUPTED.store(false, Ordering::SeqCst);
        }
        fired
    }
}

/// FNV-1a of a string (stable across runs and platforms).
pub fn fxhash(s: &str) -> u64 {
    s.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ b as u64).wrapping_mul(0x0100_0000_01b3)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sparse_and_table_predictions_agree() {
        let sites: Vec<HitpointSite> = (0..200)
            .map(|i| HitpointSite {
                position: [(i % 20) as f32, (i / 20) as f32, 0.5],
                object: 0,
                radius: 0.7,
                normal: [0.0, 0.0, 1.0],
            })
            .collect();
        let groups: Vec<(u32, Vec<u32>)> = (0..200u32)
            .collect::<Vec<_>>()
            .chunks(32)
            .map(|c| (0, c.to_vec()))
            .collect();
        let layout = WorkgroupLayout::from_groups(32, groups);
        let grids = vec![ObjectGrid::new([0.0; 3], [20.0, 10.0, 1.0], 16)];
        let photons: Vec<PhotonSite> = (0..5000)
            .map(|i| PhotonSite {
                position: [
                    (i * 7 % 200) as f32 / 10.0,
                    (i * 13 % 100) as f32 / 10.0,
                    0.5,
                ],
                object: 0,
                side: 0,
            })
            .collect();
        let a = predicted_tests(&layout, &sites, &grids, &photons);
        let b = predicted_tests_sparse(&layout, &sites, &grids, &photons).unwrap();
        assert!((a - b).abs() < 1e-9 && a > 0.0, "{a} vs {b}");
    }
}
