//! `ppmlab gpu-model --pocl-check`: measures every rung's gather time on the OpenCL device
//! (meant for PoCL) on frozen gather states — the initial state (R0) and the states after k
//! iterations of `grid-thread` (`--pocl-states`, radii shrunk, iteration k's photons) — for the
//! object, kmeans and hilbert layouts; fits the `pocl` profile's coefficients on the
//! layout-free rungs and the object layout, predicts the other layouts, and prints predicted
//! against measured. A point is the median of `--repeats` gathers on the frozen state
//! (`Backend::gather_frozen`, OpenCL event profiling); the model counts the same state: its
//! hitpoints with their radii and the CPU photon pass of its iteration (the device's photons).

use super::{Args, Inputs};
use crate::backend::Backend;
use crate::cl::OpenClBackend;
use crate::gather_method::{DistanceMode, GatherMethod};
use crate::pipeline::{sites, GatherState};
use crate::settings::{BackendKind, RenderSettings};
use ppmlab_clustering::gpu_model::fit::{fit_and_predict, FitPoint};
use ppmlab_clustering::gpu_model::{GpuProfile, KernelVariant, Model, StateView};
use ppmlab_clustering::{PhotonSite, Registry};
use std::fmt::Write as _;
use std::path::PathBuf;
use std::sync::Arc;

/// The partitioner whose layout (with the layout-free rungs) is fitted.
pub const FIT_PARTITIONER: &str = "object";

/// Runs the check.
pub fn run(
    a: &Args,
    s: &RenderSettings,
    dirs: &[PathBuf],
    registry: &Registry,
) -> anyhow::Result<()> {
    if !crate::cl::device_available() {
        anyhow::bail!("--pocl-check: no OpenCL device");
    }
    let base = GpuProfile::find("pocl", dirs).map_err(|e| anyhow::anyhow!("--pocl-check: {e}"))?;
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
    for state in &states {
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
        })?;
        let tag = format!("it{}", state.iteration);
        for (part, layout) in &layouts {
            for g in GatherMethod::ALL {
                if !g.needs_layout() && *part != FIT_PARTITIONER {
                    continue; // the layout does not change these rungs
                }
                b.set_gather(g);
                b.freeze(state, layout)?;
                let mut ms = Vec::new();
                for _ in 0..a.repeats.max(1) {
                    ms.push(b.gather_frozen()?);
                }
                let measured_ms = crate::stats::median(&ms);
                let counters = model.count(g, layout, simd)?;
                eprintln!("measured {tag} {part:>8} {g:>22}: {measured_ms:.1} ms");
                fit.push(*part == FIT_PARTITIONER);
                points.push(FitPoint {
                    label: format!(
                        "{} {} {tag}",
                        g.name(),
                        if g.needs_layout() { part } else { "-" }
                    ),
                    counters,
                    rung: g,
                    manual,
                    kernels: KernelVariant::Ours,
                    measured_ms,
                });
            }
        }
    }
    let v = fit_and_predict(&base, &[], &points, &fit).map_err(anyhow::Error::msg)?;
    let mut o = String::new();
    let k = v.profile.cpu();
    let _ = writeln!(
        o,
        "PoCL ({}) at {}x{}, {} photon paths, W = {}, n = {}, {} distance, frozen states {}; fitted on the layout-free rungs and the {FIT_PARTITIONER} layout ({} points), {} held out; {} gather(s) per point (median).",
        b_device(),
        s.width,
        s.height,
        s.photons,
        s.workgroup,
        s.grid_divisions,
        s.distance.name(),
        states
            .iter()
            .map(|x| x.label.clone())
            .collect::<Vec<_>>()
            .join("; "),
        fit.iter().filter(|&&f| f).count(),
        fit.iter().filter(|&&f| !f).count(),
        a.repeats.max(1)
    );
    let _ = writeln!(
        o,
        "fitted [cpu]: vector_step = {:.3}, scalar_trip = {:.3}, outer_step = {:.3}, barrier_item = {:.3}, slot = {:.3}\n",
        k.vector_step, k.scalar_trip, k.outer_step, k.barrier_item, k.slot
    );
    let _ = writeln!(
        o,
        "| rung | layout | state | fitted | measured ms | predicted ms | ratio |"
    );
    let _ = writeln!(o, "|---|---|---|---|---|---|---|");
    for ((p, &pred), &f) in points.iter().zip(&v.predicted_ms).zip(&fit) {
        let mut l = p.label.split(' ');
        let (rung, part, tag) = (
            l.next().unwrap_or("-"),
            l.next().unwrap_or("-"),
            l.next().unwrap_or("-"),
        );
        let _ = writeln!(
            o,
            "| {rung} | {part} | {tag} | {} | {:.1} | {:.1} | {:.2}× |",
            if f { "yes" } else { "no" },
            p.measured_ms,
            pred,
            pred / p.measured_ms
        );
    }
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
    Ok(())
}

fn b_device() -> String {
    ocl::Platform::list()
        .first()
        .and_then(|p| p.name().ok())
        .unwrap_or_else(|| "OpenCL".into())
}
