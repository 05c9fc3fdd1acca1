//! `ppmlab gpu-model --pocl-check`: measures every rung's gather time on the OpenCL device
//! (meant for PoCL) on frozen gather states — the initial state (R0) and the states after k
//! iterations of `grid-thread` (`--pocl-states`, radii shrunk, iteration k's photons) — for the
//! object, kmeans and hilbert layouts; fits the `pocl` profile's coefficients on the
//! layout-free rungs and the object layout, predicts the other layouts, and prints predicted
//! against measured. A point is the fastest of `--repeats` rounds over all points, each a
//! gather on the frozen state (`Backend::gather_frozen`, OpenCL event profiling); the model counts the same state: its
//! hitpoints with their radii and the CPU photon pass of its iteration (the device's photons).

use super::{Args, Inputs};
use crate::backend::Backend;
use crate::cl::OpenClBackend;
use crate::gather_method::{DistanceMode, GatherMethod};
use crate::pipeline::{sites, GatherState};
use crate::settings::{BackendKind, RenderSettings};
use ppmlab_clustering::gpu_model::fit::{self, fit_and_predict, FitPoint};
use ppmlab_clustering::gpu_model::{GpuProfile, KernelVariant, Model, StateView};
use ppmlab_clustering::{PhotonSite, Registry};
use std::fmt::Write as _;
use std::path::PathBuf;
use std::sync::Arc;

/// The partitioner whose layout (with the layout-free rungs) is fitted.
pub const FIT_PARTITIONER: &str = "object";

/// The measured points: every rung × layout × frozen state, with the model's counters.
struct Measured {
    points: Vec<FitPoint>,
    /// Whether each point is in the fitted subset (the object layout and layout-free rungs).
    fit: Vec<bool>,
    /// The states' labels.
    states: String,
}

/// Runs the PoCL check: fit the `pocl` profile on a subset, predict the rest.
pub fn run(
    a: &Args,
    s: &RenderSettings,
    dirs: &[PathBuf],
    registry: &Registry,
) -> anyhow::Result<()> {
    let base = GpuProfile::find("pocl", dirs).map_err(|e| anyhow::anyhow!("--pocl-check: {e}"))?;
    let Measured {
        points,
        fit,
        states,
    } = measure(a, s, &base, registry)?;
    let v = fit_and_predict(&base, &[], &points, &fit).map_err(anyhow::Error::msg)?;
    let mut o = String::new();
    let k = v.profile.cpu();
    let _ = writeln!(
        o,
        "PoCL ({}) at {}x{}, {} photon paths, W = {}, n = {}, {} distance, frozen states {states}; fitted on the layout-free rungs and the {FIT_PARTITIONER} layout ({} points), {} held out; fastest of {} round(s) over all points.",
        b_device(),
        s.width,
        s.height,
        s.photons,
        s.workgroup,
        s.grid_divisions,
        s.distance.name(),
        fit.iter().filter(|&&f| f).count(),
        fit.iter().filter(|&&f| !f).count(),
        a.repeats.max(1)
    );
    let _ = writeln!(
        o,
        "fitted [cpu]: vector_step = {:.3}, scalar_trip = {:.3}, outer_step = {:.3}, barrier_item = {:.3}, slot = {:.3}\n",
        k.vector_step, k.scalar_trip, k.outer_step, k.barrier_item, k.slot
    );
    o.push_str(&table(&points, &v.predicted_ms, Some(&fit)));
    let _ = writeln!(
        o,
        "\nheld out (n = {}): Spearman {:.3}, median |error| {:.0} %, worst factor {:.2}×; fitted: median |error| {:.0} %",
        v.held_out.n,
        v.held_out.spearman,
        100.0 * v.held_out.median_relative_error,
        v.held_out.worst_factor,
        100.0 * v.fitted.median_relative_error
    );
    print!("{o}");
    scatter(
        a,
        "pocl_check",
        "PoCL",
        &points,
        &v.predicted_ms,
        Some(&fit),
    )
}

/// Writes DIR/STEM.png and .svg with `--chart-dir DIR`: predicted against measured, log–log,
/// fitted and held-out points apart, with the line predicted = measured.
fn scatter(
    a: &Args,
    stem: &str,
    what: &str,
    points: &[FitPoint],
    pred: &[f64],
    fit: Option<&[bool]>,
) -> anyhow::Result<()> {
    use crate::experiment::charts::{draw, Chart, Marker, Series, COLOURS};
    let Some(dir) = &a.chart_dir else {
        return Ok(());
    };
    std::fs::create_dir_all(dir)?;
    let mut c = Chart::new(
        stem,
        &format!("GPU model: predicted vs measured gather time ({what})"),
        "measured gather ms (log)",
        "predicted gather ms (log)",
    );
    c.log_x = true;
    c.log_y = true;
    let pick = |want: bool| -> Vec<(f64, f64)> {
        points
            .iter()
            .zip(pred)
            .enumerate()
            .filter(|(i, _)| fit.is_some_and(|f| f[*i]) == want)
            .map(|(_, (p, &x))| (p.measured_ms, x))
            .collect()
    };
    let lo = points
        .iter()
        .map(|p| p.measured_ms)
        .fold(f64::INFINITY, f64::min);
    let hi = points.iter().map(|p| p.measured_ms).fold(0.0, f64::max);
    c.series = vec![
        Series::line(
            "predicted = measured",
            COLOURS[7],
            Marker::None,
            vec![(lo, lo), (hi, hi)],
        ),
        Series::points("fitted", COLOURS[0], Marker::Circle, pick(true)),
        Series::points(
            if fit.is_some() {
                "held out"
            } else {
                "predicted"
            },
            COLOURS[1],
            Marker::Triangle,
            pick(false),
        ),
    ];
    c.series.retain(|x| !x.points.is_empty());
    if let Some(f) = draw(dir, &c)? {
        eprintln!("wrote {}", dir.join(format!("{}.png", f.stem)).display());
    }
    Ok(())
}

/// Runs the device check (`--device-check`): every point measured on the OpenCL device and
/// predicted by `profile` as shipped (nothing fitted).
pub fn run_device(
    a: &Args,
    s: &RenderSettings,
    profile: &GpuProfile,
    registry: &Registry,
) -> anyhow::Result<()> {
    let m = measure(a, s, profile, registry)?;
    let pred = m
        .points
        .iter()
        .map(|p| fit::predict(profile, p))
        .collect::<Result<Vec<f64>, _>>()?;
    let mut o = String::new();
    let _ = writeln!(
        o,
        "Device check on {} ({}) with profile `{}` (as shipped, nothing fitted) at {}x{}, {} photon paths, W = {}, n = {}, {} distance, frozen states {}; fastest of {} round(s) over all points.\n",
        device_name(s),
        b_device(),
        profile.name,
        s.width,
        s.height,
        s.photons,
        s.workgroup,
        s.grid_divisions,
        s.distance.name(),
        m.states,
        a.repeats.max(1)
    );
    o.push_str(&table(&m.points, &pred, None));
    let pairs: Vec<(f64, f64)> = m
        .points
        .iter()
        .zip(&pred)
        .map(|(p, &x)| (x, p.measured_ms))
        .collect();
    let g = fit::agreement(&pairs);
    let _ = writeln!(
        o,
        "\nall points (n = {}): Spearman {:.3}, median |error| {:.0} %, worst factor {:.2}×",
        g.n,
        g.spearman,
        100.0 * g.median_relative_error,
        g.worst_factor
    );
    print!("{o}");
    let stem = format!("device_check_{}", profile.name);
    scatter(a, &stem, &profile.name, &m.points, &pred, None)
}

/// Measured against predicted, one row per point.
fn table(points: &[FitPoint], pred: &[f64], fit: Option<&[bool]>) -> String {
    let mut o = String::new();
    let _ = writeln!(
        o,
        "| rung | layout | state | fitted | measured ms | predicted ms | ratio |"
    );
    let _ = writeln!(o, "|---|---|---|---|---|---|---|");
    for (i, (p, &x)) in points.iter().zip(pred).enumerate() {
        let mut l = p.label.split(' ');
        let (rung, part, tag) = (
            l.next().unwrap_or("-"),
            l.next().unwrap_or("-"),
            l.next().unwrap_or("-"),
        );
        let f = fit.is_some_and(|f| f[i]);
        let _ = writeln!(
            o,
            "| {rung} | {part} | {tag} | {} | {:.3} | {:.3} | {:.2}× |",
            if f { "yes" } else { "no" },
            p.measured_ms,
            x,
            x / p.measured_ms
        );
    }
    o
}

/// The OpenCL device's name.
fn device_name(s: &RenderSettings) -> String {
    ocl::Platform::list()
        .into_iter()
        .flat_map(|p| ocl::Device::list_all(p).unwrap_or_default())
        .nth(s.device)
        .and_then(|d| d.name().ok())
        .unwrap_or_else(|| "OpenCL device".into())
}

/// Measures every point on frozen states and counts it with `profile`'s SIMD width.
fn measure(
    a: &Args,
    s: &RenderSettings,
    profile: &GpuProfile,
    registry: &Registry,
) -> anyhow::Result<Measured> {
    if !crate::cl::device_available() {
        anyhow::bail!("--pocl-check / --device-check: no OpenCL device");
    }
    let base = profile;
    let scene = Arc::new(crate::scene::file::load_scene(&s.scene)?);
    let inputs = Inputs::build(&scene, s);
    let simd = base.compute.simd_width as usize;
    let manual = s.distance == DistanceMode::Manual;
    let st = RenderSettings {
        backend: BackendKind::OpenCl,
        ..s.clone()
    };
    let mut b = OpenClBackend::new(scene.clone(), &st)?;
    let initial = GatherState::initial(&inputs.hitpoints, inputs.r0);
    let layouts = ["object", "kmeans", "hilbert"]
        .iter()
        .map(|p| Ok((*p, inputs.layout(&scene, p, registry)?)))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let states = crate::bench::states::build_states(
        &mut b,
        &initial,
        &layouts[0].1,
        &a.pocl_states,
        GatherMethod::GridThread,
    )?;
    let mut points = Vec::new();
    let mut fit = Vec::new();
    let mut runs = Vec::new(); // (state, layout, rung) of each point
    for (si, state) in states.iter().enumerate() {
        let photons: Vec<PhotonSite> =
            crate::cpu::photon::photon_pass(&scene, s.seed, state.iteration, s.photons)
                .iter()
                .map(|p| p.site())
                .collect();
        let site_list = sites(&state.hitpoints);
        let radius2: Vec<f32> = state.hitpoints.iter().map(|h| h.pos_r2[3]).collect();
        let model = Model::new(StateView {
            sites: &site_list,
            radius2: &radius2,
            photons: &photons,
            grids: &inputs.grids,
        })?
        .with_cell_radii(s.cell_radii);
        let tag = format!("it{}", state.iteration);
        for (li, (part, layout)) in layouts.iter().enumerate() {
            // The rungs on grids that follow R stay out (grid-adaptive runs grid-thread's
            // kernel; both their counts equal the device's: tests/gpu_model_counters.rs): the
            // timing check keeps the paper's ladder and grid-thread, the points its recorded
            // figures were measured on.
            for g in GatherMethod::ALL
                .into_iter()
                .filter(|&g| g.is_exact() && !g.follows_r())
            {
                if !g.needs_layout() && *part != FIT_PARTITIONER {
                    continue; // the layout does not change these rungs
                }
                fit.push(*part == FIT_PARTITIONER);
                runs.push((si, li, g));
                points.push(FitPoint {
                    label: format!(
                        "{} {} {tag}",
                        g.name(),
                        if g.needs_layout() { part } else { "-" }
                    ),
                    counters: model.count(g, layout, simd)?,
                    rung: g,
                    manual,
                    kernels: KernelVariant::Ours,
                    measured_ms: f64::INFINITY,
                });
            }
        }
    }
    // Rounds over all points rather than repeats of one point, so that a change of the
    // machine's load spreads over every point; a point's time is its fastest round.
    for round in 0..a.repeats.max(1) {
        for (p, &(si, li, g)) in points.iter_mut().zip(&runs) {
            b.set_gather(g);
            b.freeze(&states[si], &layouts[li].1)?;
            let ms = b.gather_frozen()?;
            p.measured_ms = p.measured_ms.min(ms);
            eprintln!("round {round}: {} {ms:.1} ms", p.label);
        }
    }
    Ok(Measured {
        points,
        fit,
        states: states
            .iter()
            .map(|x| x.label.clone())
            .collect::<Vec<_>>()
            .join("; "),
    })
}

fn b_device() -> String {
    ocl::Platform::list()
        .first()
        .and_then(|p| p.name().ok())
        .unwrap_or_else(|| "OpenCL".into())
}
