//! `ppmlab bench-gather`: the whole gather ladder on `cornell`, every rung timed gather-only on
//! the same frozen states (src/bench/), with tables shaped like the paper's Tables 1–4.

#[cfg(feature = "opencl")]
use crate::bench::{markdown, run_size, BenchConfig};
use crate::gather_method::GatherMethod;
use crate::settings::RenderSettings;
#[cfg(feature = "opencl")]
use anyhow::Context;
use ppmlab_clustering::Registry;
use std::path::PathBuf;
#[cfg(feature = "opencl")]
use std::sync::Arc;
#[cfg(feature = "opencl")]
use std::time::Instant;

/// Flags of `ppmlab bench-gather`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Image sizes, comma-separated WxH.
    #[arg(long, default_value = "320x280,1920x1080", value_delimiter = ',')]
    pub sizes: Vec<String>,
    /// Photon paths per iteration.
    #[arg(long, default_value_t = RenderSettings::default().photons)]
    pub photons: u32,
    /// Timed gathers per rung and state (the median is reported).
    #[arg(long, default_value_t = 5)]
    pub samples: u32,
    /// Frozen states, as iterations of --advance before the state (0 = the initial state at
    /// R0), comma-separated.
    #[arg(long, default_value = "0,8", value_delimiter = ',')]
    pub states: Vec<u32>,
    /// The rung that advances the hitpoints to the later states.
    #[arg(long, default_value_t = RenderSettings::default().gather, value_parser = GatherMethod::parse)]
    pub advance: GatherMethod,
    /// Rungs to run, comma-separated (default: all).
    #[arg(long, value_delimiter = ',', value_parser = GatherMethod::parse)]
    pub variants: Vec<GatherMethod>,
    /// Hitpoint partitioner for the layout rungs.
    #[arg(long, default_value_t = RenderSettings::default().partitioner)]
    pub partitioner: String,
    /// Workgroup size W.
    #[arg(long, default_value_t = RenderSettings::default().workgroup)]
    pub workgroup: usize,
    /// Grid division factor n; default: automatic, cell width ≈ 2·R0 on the largest object.
    #[arg(long)]
    pub grid_divisions: Option<u32>,
    /// grid-adaptive's cell width in mean current radii of each object's hitpoints.
    #[arg(long, default_value_t = RenderSettings::default().cell_radii)]
    pub cell_radii: f32,
    /// grid-packet's hitpoint slots per packet (4, 8 or 16 vector lanes).
    #[arg(long, default_value_t = RenderSettings::default().packet_lanes)]
    pub packet_lanes: usize,
    /// grid-packet: test only the photons inside the box of each packet's spheres.
    #[arg(long)]
    pub packet_box: bool,
    /// OpenCL device index.
    #[arg(long, default_value_t = 0)]
    pub device: usize,
    /// A rung whose first gather takes longer than this (ms) is timed once.
    #[arg(long, default_value_t = 5000.0)]
    pub slow_ms: f64,
    /// At sizes of 1M pixels or more, the all-photon and per-object rungs (naive …
    /// hitpoint-sorted-local) gather every k-th hitpoint of the same state (same radii), and
    /// their time is scaled by k (labelled).
    #[arg(long, default_value_t = 16)]
    pub slow_subset: usize,
    /// Skip the CPU reference.
    #[arg(long)]
    pub no_cpu: bool,
    /// Also time every rung with the lit-side test compiled out, to report what it costs.
    #[arg(long)]
    pub rule_cost: bool,
    /// Output directory for bench.json and bench.md.
    #[arg(long, default_value = "out/bench-gather")]
    pub out: PathBuf,
}

/// Runs the subcommand (it needs OpenCL).
#[cfg(not(feature = "opencl"))]
pub fn run(_a: Args, _registry: &Registry) -> anyhow::Result<()> {
    crate::opencl::require("ppmlab bench-gather")
}

/// Runs the subcommand.
#[cfg(feature = "opencl")]
pub fn run(a: Args, registry: &Registry) -> anyhow::Result<()> {
    if a.states.is_empty() {
        anyhow::bail!("--states: expected at least one iteration count, e.g. 0,8");
    }
    if a.samples == 0 {
        anyhow::bail!("--samples must be at least 1");
    }
    let scene = Arc::new(crate::scene::file::load_scene("cornell")?);
    let variants = if a.variants.is_empty() {
        GatherMethod::ALL.to_vec()
    } else {
        a.variants
    };
    for &g in &variants {
        let s = crate::settings::RenderSettings {
            gather: g,
            workgroup: a.workgroup,
            packet_lanes: a.packet_lanes,
            packet_box: g.takes_packet_box(a.packet_box),
            ..Default::default()
        };
        s.validate()
            .map_err(|e| anyhow::anyhow!("--variants {g}: {e}"))?;
    }
    let c = BenchConfig {
        photons: a.photons,
        samples: a.samples,
        states: a.states.clone(),
        advance: a.advance,
        variants,
        partitioner: a.partitioner.clone(),
        workgroup: a.workgroup,
        grid_divisions: a.grid_divisions,
        cell_radii: a.cell_radii,
        packet_lanes: a.packet_lanes,
        packet_box: a.packet_box,
        device: a.device,
        slow_ms: a.slow_ms,
        slow_subset: a.slow_subset,
        cpu: !a.no_cpu,
        rule_cost: a.rule_cost,
    };
    let out = super::args::prepare_out_dir(&a.out)?;
    let t = Instant::now();
    let mut results = Vec::new();
    for s in &a.sizes {
        let (w, h) = crate::experiment::spec::parse_resolution(s).context("--sizes")?;
        results.push(run_size(&c, registry, &scene, w, h)?);
    }
    let device = crate::cl::device::pick(a.device)
        .map(|(_, d)| d.name().unwrap_or_default())
        .unwrap_or_default();
    let desc = format!(
        "{device} (OpenCL), {} CPU threads for the reference",
        rayon::current_num_threads()
    );
    let header = markdown::Header {
        device: &desc,
        scene: "cornell",
        photons: a.photons,
        workgroup: a.workgroup,
        partitioner: &a.partitioner,
        samples: a.samples,
    };
    let md = markdown::markdown(&results, &header);
    println!("{md}");
    println!("(bench wall time {:.1} s)", t.elapsed().as_secs_f64());
    std::fs::write(out.join("bench.md"), &md)
        .with_context(|| format!("{}: cannot write bench.md", out.display()))?;
    let json = serde_json::json!({
        "version": crate::stats::version_string(),
        "photons": a.photons,
        "samples": a.samples,
        "states": a.states,
        "advance": a.advance.name(),
        "workgroup": a.workgroup,
        "partitioner": a.partitioner,
        "device": device,
        "sizes": results,
    });
    std::fs::write(out.join("bench.json"), serde_json::to_string_pretty(&json)?)
        .with_context(|| format!("{}: cannot write bench.json", out.display()))?;
    eprintln!(
        "wrote {} and {}",
        out.join("bench.md").display(),
        out.join("bench.json").display()
    );
    Ok(())
}
