//! `ppmlab gpu-model --pocl-check`: measures every rung's gather time on the OpenCL device
//! (meant for PoCL) for the object, kmeans and hilbert layouts on one state, fits the `pocl`
//! profile's coefficients on the layout-free rungs and the object layout, predicts the other
//! layouts, and prints predicted against measured. The device runs iteration 0 from the given
//! hitpoints (R0), whose photons are the CPU photon pass's that the model counts; a point is the
//! median gather time (OpenCL event profiling) of `--repeats` runs. A stand-in until gather-only
//! timing of one frozen state exists for both backends.

use super::{Args, Inputs};
use crate::backend::Backend;
use crate::cl::OpenClBackend;
use crate::gather_method::{DistanceMode, GatherMethod};
use crate::settings::{BackendKind, RenderSettings};
use ppmlab_clustering::gpu_model::fit::{fit_and_predict, FitPoint};
use ppmlab_clustering::gpu_model::{GpuProfile, KernelVariant, Model};
use ppmlab_clustering::Registry;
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
    let model = Model::new(inputs.state())?;
    let simd = base.compute.simd_width as usize;
    let manual = s.distance == DistanceMode::Manual;
    let mut points = Vec::new();
    let mut fit = Vec::new();
    for part in ["object", "kmeans", "hilbert"] {
        let layout = inputs.layout(&scene, part, registry)?;
        for g in GatherMethod::ALL {
            let rung = GatherMethod::parse(g.name()).expect("every gather method is a rung");
            if !rung.needs_layout() && part != FIT_PARTITIONER {
                continue; // the layout does not change these rungs
            }
            let st = RenderSettings {
                gather: g,
                partitioner: part.into(),
                backend: BackendKind::OpenCl,
                ..s.clone()
            };
            let mut b = OpenClBackend::new(scene.clone(), &st)?;
            let mut ms = Vec::new();
            for _ in 0..a.repeats.max(1) {
                b.prepare(&inputs.hitpoints, &layout)?;
                ms.push(b.iterate(0)?.gather_ms);
            }
            let measured_ms = crate::stats::median(&ms);
            let counters = model.count(rung, &layout, simd)?;
            eprintln!("measured {part:>8} {g:>22}: {measured_ms:.1} ms");
            fit.push(part == FIT_PARTITIONER);
            points.push(FitPoint {
                label: format!(
                    "{} {}",
                    g.name(),
                    if rung.needs_layout() { part } else { "-" }
                ),
                counters,
                rung,
                manual,
                kernels: KernelVariant::Ours,
                measured_ms,
            });
        }
    }
    let v = fit_and_predict(&base, &[], &points, &fit).map_err(anyhow::Error::msg)?;
    let mut o = String::new();
    let k = v.profile.cpu();
    let _ = writeln!(
        o,
        "PoCL ({}) at {}x{}, {} photons, W = {}, n = {}, {} distance; fitted on the layout-free rungs and the {FIT_PARTITIONER} layout ({} points), {} held out.",
        b_device(),
        s.width,
        s.height,
        inputs.photons.len(),
        s.workgroup,
        s.grid_divisions,
        s.distance.name(),
        fit.iter().filter(|&&f| f).count(),
        fit.iter().filter(|&&f| !f).count()
    );
    let _ = writeln!(
        o,
        "fitted [cpu]: vector_step = {:.3}, scalar_trip = {:.3}, outer_step = {:.3}, barrier_item = {:.3}, slot = {:.3}\n",
        k.vector_step, k.scalar_trip, k.outer_step, k.barrier_item, k.slot
    );
    let _ = writeln!(
        o,
        "| rung | layout | fitted | measured ms | predicted ms | ratio |"
    );
    let _ = writeln!(o, "|---|---|---|---|---|---|");
    for ((p, &pred), &f) in points.iter().zip(&v.predicted_ms).zip(&fit) {
        let (rung, part) = p.label.split_once(' ').unwrap_or((&p.label, "-"));
        let _ = writeln!(
            o,
            "| {rung} | {part} | {} | {:.1} | {:.1} | {:.2}× |",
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
