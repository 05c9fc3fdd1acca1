//! `ppmlab bench-gather`: the whole gather ladder on `cornell`, side by side in one run, with
//! tables shaped like the paper's Tables 1–4 (docs/paper.md) and work-efficiency figures
//! (distance tests per real hitpoint against the photons within R, tests per second, and the
//! memory floor of streaming the hitpoint buffer once).

use crate::backend::Backend;
use crate::cl::OpenClBackend;
use crate::cpu::CpuBackend;
use crate::gather_method::GatherMethod;
use crate::render::{build_layout, initial_radius};
use crate::settings::{BackendKind, RenderSettings};
use crate::stats::{median, peak_resident_bytes};
use crate::types::Hitpoint;
use anyhow::Context;
use ppmlab_clustering::Registry;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

/// Flags of `ppmlab bench-gather`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Image sizes, comma-separated WxH.
    #[arg(long, default_value = "320x280,1920x1080", value_delimiter = ',')]
    pub sizes: Vec<String>,
    /// Photon paths per iteration.
    #[arg(long, default_value_t = 100_000)]
    pub photons: u32,
    /// Iterations per rung (medians); rungs whose first iteration takes over --slow-ms run once.
    #[arg(long, default_value_t = 3)]
    pub iterations: u32,
    /// Rungs to run, comma-separated (default: all).
    #[arg(long, value_delimiter = ',', value_parser = GatherMethod::parse)]
    pub variants: Vec<GatherMethod>,
    /// Hitpoint partitioner for the layout rungs.
    #[arg(long, default_value = "hilbert")]
    pub partitioner: String,
    /// Workgroup size W.
    #[arg(long, default_value_t = 64)]
    pub workgroup: usize,
    /// Grid division factor n; default: automatic, cell width ≈ 2·R0 on the largest object.
    #[arg(long)]
    pub grid_divisions: Option<u32>,
    /// OpenCL device index.
    #[arg(long, default_value_t = 0)]
    pub device: usize,
    /// A rung whose first iteration takes longer than this (ms) is measured once.
    #[arg(long, default_value_t = 5000.0)]
    pub slow_ms: f64,
    /// At sizes of 1M pixels or more, the all-photon and per-object rungs (naive … hitpoint-sorted-local)
    /// run one iteration over every k-th hitpoint only and their time is scaled by k (labelled).
    #[arg(long, default_value_t = 16)]
    pub slow_subset: usize,
    /// Skip the CPU reference.
    #[arg(long)]
    pub no_cpu: bool,
    /// Output directory for bench.json and bench.md.
    #[arg(long, default_value = "out/bench-gather")]
    pub out: PathBuf,
}

/// One rung at one size.
#[derive(Clone, Debug, Serialize)]
pub struct RungResult {
    /// Rung name.
    pub variant: String,
    /// Median gather ms.
    pub gather_ms: f64,
    /// All gather ms.
    pub series_ms: Vec<f64>,
    /// Hitpoint subset factor k (time scaled by k), 1 = all hitpoints.
    pub subset: usize,
    /// Median photon ms.
    pub photon_ms: f64,
    /// Median sort (+ grid) ms.
    pub sort_ms: f64,
    /// Speed-up against naive.
    pub speedup: Option<f64>,
    /// Distance tests per real hitpoint (iteration 0).
    pub tests_per_hitpoint: Option<f64>,
    /// Whether the tests were counted on the device (else computed from the photon counts).
    pub tests_counted: bool,
    /// Distance tests per second (iteration 0).
    pub tests_per_s: Option<f64>,
}

/// One image size.
#[derive(Clone, Debug, Serialize)]
pub struct SizeResult {
    /// Width × height.
    pub size: String,
    /// Real hitpoints.
    pub hitpoints: usize,
    /// Layout slots and fillers.
    pub slots: usize,
    /// Filler slots.
    pub fillers: usize,
    /// Initial radius.
    pub radius: f32,
    /// Grid division factor used.
    pub grid_divisions: u32,
    /// Photons stored in iteration 0.
    pub photons_stored: u64,
    /// Photons within R per real hitpoint (iteration 0): the ideal tests.
    pub ideal_per_hitpoint: Option<f64>,
    /// Time of a kernel that only streams the hitpoint buffer once.
    pub memory_floor_ms: f64,
    /// Rungs.
    pub rungs: Vec<RungResult>,
    /// OpenCL stages: eye, photon, sort, gather (best rung), synthesis.
    pub opencl_stages: [f64; 5],
    /// CPU stages: eye, photon, sort (kd-tree build), gather (kd-tree), synthesis.
    pub cpu_stages: Option<[f64; 5]>,
    /// Iterations of the CPU gather.
    pub cpu_iterations: u32,
    /// Peak device buffers (bytes) of the OpenCL backend.
    pub device_memory_bytes: u64,
    /// Peak resident memory of the process so far.
    pub peak_resident_bytes: u64,
}

fn parse_size(s: &str) -> anyhow::Result<(u32, u32)> {
    let (w, h) = s
        .split_once('x')
        .ok_or_else(|| anyhow::anyhow!("--sizes {s}: expected WxH, e.g. 320x280"))?;
    Ok((
        w.trim().parse().context("--sizes: width")?,
        h.trim().parse().context("--sizes: height")?,
    ))
}

/// Grid divisions giving cells about 2·R0 wide on the scene's largest object.
pub fn auto_divisions(scene: &crate::scene::Scene, r0: f32) -> u32 {
    let longest = scene
        .objects
        .iter()
        .map(|o| (0..3).map(|a| o.max[a] - o.min[a]).fold(0.0f32, f32::max))
        .fold(0.0f32, f32::max);
    ((longest / (2.0 * r0)).round() as u32).clamp(1, 1024)
}

fn tests_analytic(
    g: GatherMethod,
    hitpoints: &[Hitpoint],
    per_object: &[u64],
    total: u64,
) -> Option<u64> {
    match g {
        GatherMethod::Naive | GatherMethod::Local => Some(hitpoints.len() as u64 * total),
        GatherMethod::PhotonSorted
        | GatherMethod::HitpointSorted
        | GatherMethod::HitpointSortedLocal => Some(
            hitpoints
                .iter()
                .map(|h| per_object.get(h.object as usize).copied().unwrap_or(0))
                .sum(),
        ),
        _ => None,
    }
}

fn run_size(
    a: &Args,
    registry: &Registry,
    scene: &Arc<crate::scene::Scene>,
    w: u32,
    h: u32,
    variants: &[GatherMethod],
) -> anyhow::Result<SizeResult> {
    let large = w as u64 * h as u64 >= 1_000_000;
    let mut s = RenderSettings {
        scene: "cornell".into(),
        width: w,
        height: h,
        photons: a.photons,
        iterations: a.iterations,
        backend: BackendKind::OpenCl,
        device: a.device,
        partitioner: a.partitioner.clone(),
        workgroup: a.workgroup,
        ..Default::default()
    };
    let mut b = OpenClBackend::new(scene.clone(), &s)?;
    let (samples, eye_ms) = b.eye_pass()?;
    let r0 = initial_radius(scene, &s, &samples);
    let mut hitpoints = samples.hitpoints;
    for hp in &mut hitpoints {
        hp.pos_r2[3] = r0 * r0;
    }
    s.grid_divisions = a
        .grid_divisions
        .unwrap_or_else(|| auto_divisions(scene, r0));
    s.radius = Some(r0);
    // Rebuild with the chosen grid (the grid headers depend on it).
    drop(b);
    let mut b = OpenClBackend::new(scene.clone(), &s)?;
    let (layout, lstats, _) = build_layout(scene, &s, &hitpoints, registry)?;
    eprintln!(
        "{w}×{h}: {} hitpoints, R0 = {r0:.3}, n = {}, layout {} slots ({} fillers, {:.1} %)",
        hitpoints.len(),
        s.grid_divisions,
        lstats.slots,
        lstats.fillers,
        100.0 * lstats.filler_ratio
    );
    let photons = b.photon_pass(0)?;
    let mut per_object = vec![0u64; scene.objects.len()];
    for p in &photons {
        per_object[p.object as usize] += 1;
    }
    let total = photons.len() as u64;
    drop(photons);
    let mut rungs = Vec::new();
    let mut synth_ms = 0.0;
    let mut best_sort = 0.0;
    let k = if large { a.slow_subset.max(1) } else { 1 };
    let sub: Vec<Hitpoint> = hitpoints.iter().step_by(k).copied().collect();
    let sub_layout = if k > 1 {
        build_layout(scene, &s, &sub, registry)?.0
    } else {
        layout.clone()
    };
    for &g in variants {
        b.set_gather(g);
        let subset = if large && !matches!(g, GatherMethod::Grid | GatherMethod::GridThread) {
            k
        } else {
            1
        };
        if subset > 1 {
            b.prepare(&sub, &sub_layout)?;
        } else {
            b.prepare(&hitpoints, &layout)?;
        }
        let mut series = Vec::new();
        let (mut ph, mut so) = (Vec::new(), Vec::new());
        for it in 0..a.iterations.max(1) {
            let t = b.iterate(it)?;
            series.push(
                t.gather_ms * hitpoints.len() as f64
                    / if subset > 1 {
                        sub.len() as f64
                    } else {
                        hitpoints.len() as f64
                    },
            );
            if subset > 1 {
                ph.push(t.photon_ms);
                so.push(t.sort_ms);
                break;
            }
            ph.push(t.photon_ms);
            so.push(t.sort_ms);
            if t.gather_ms > a.slow_ms {
                break;
            }
        }
        if g == GatherMethod::GridThread || (synth_ms == 0.0 && g == *variants.last().unwrap()) {
            synth_ms = b.synthesize(a.photons as u64 * series.len() as u64)?.1;
        }
        if g == GatherMethod::Grid || g == GatherMethod::GridThread {
            best_sort = median(&so);
        }
        eprintln!(
            "  {g}: {:.2} ms median over {} iteration(s) (hitpoint subset 1/{subset}, scaled)",
            median(&series),
            series.len()
        );
        rungs.push(RungResult {
            variant: g.name().into(),
            subset,
            gather_ms: median(&series),
            series_ms: series,
            photon_ms: median(&ph),
            sort_ms: median(&so),
            speedup: None,
            tests_per_hitpoint: None,
            tests_counted: false,
            tests_per_s: None,
        });
    }
    let floor = {
        let v: Vec<f64> = (0..5)
            .map(|_| b.stream_floor_ms())
            .collect::<anyhow::Result<_>>()?;
        median(&v)
    };
    let device_memory_bytes = b.device_memory();
    drop(b);
    // Work efficiency: tests per real hitpoint in iteration 0.
    let mut sc = s.clone();
    sc.count_tests = true;
    let mut bc = OpenClBackend::new(scene.clone(), &sc)?;
    let mut ideal = None;
    let n_real = hitpoints.len().max(1) as f64;
    for r in &mut rungs {
        let g = GatherMethod::parse(&r.variant).map_err(anyhow::Error::msg)?;
        let analytic = tests_analytic(g, &hitpoints, &per_object, total);
        let count_on_device = analytic.is_none() || !large;
        let tests = if count_on_device {
            bc.set_gather(g);
            bc.prepare(&hitpoints, &layout)?;
            bc.iterate(0)?;
            let c = bc.last_tests().expect("counted tests");
            ideal = Some(c.hits as f64 / n_real);
            if let Some(x) = analytic {
                if x != c.tests {
                    eprintln!("warning: {g}: counted {} tests, expected {x}", c.tests);
                }
            }
            c.tests
        } else {
            analytic.unwrap_or(0)
        };
        r.tests_counted = count_on_device;
        r.tests_per_hitpoint = Some(tests as f64 / n_real);
        r.tests_per_s = Some(tests as f64 / (r.series_ms[0] * 1e-3));
    }
    drop(bc);
    let naive = rungs
        .iter()
        .find(|r| r.variant == "naive")
        .map(|r| r.gather_ms);
    for r in &mut rungs {
        r.speedup = naive.map(|n| n / r.gather_ms);
    }
    let best = rungs
        .iter()
        .min_by(|x, y| x.gather_ms.total_cmp(&y.gather_ms));
    let opencl_stages = [
        eye_ms,
        best.map_or(0.0, |r| r.photon_ms),
        best_sort,
        best.map_or(0.0, |r| r.gather_ms),
        synth_ms,
    ];
    let (cpu_stages, cpu_iterations) = if a.no_cpu {
        (None, 0)
    } else {
        let iters = if large { 2 } else { a.iterations.max(2) };
        let mut c = CpuBackend::new(scene.clone(), w, h, a.photons, s.alpha, s.seed);
        let (_, ceye) = c.eye_pass()?;
        c.prepare(&hitpoints, &layout)?;
        let mut t = Vec::new();
        for it in 0..iters {
            t.push(c.iterate(it)?);
        }
        let (_, csyn) = c.synthesize(a.photons as u64 * iters as u64)?;
        let col = |f: fn(&crate::backend::IterationTimes) -> f64| {
            median(&t.iter().map(f).collect::<Vec<_>>())
        };
        eprintln!("  cpu kd-tree gather: {:.1} ms", col(|x| x.gather_ms));
        (
            Some([
                ceye,
                col(|x| x.photon_ms),
                col(|x| x.sort_ms),
                col(|x| x.gather_ms),
                csyn,
            ]),
            iters,
        )
    };
    Ok(SizeResult {
        size: format!("{w}×{h}"),
        hitpoints: hitpoints.len(),
        slots: lstats.slots,
        fillers: lstats.fillers,
        radius: r0,
        grid_divisions: s.grid_divisions,
        photons_stored: total,
        ideal_per_hitpoint: ideal,
        memory_floor_ms: floor,
        rungs,
        opencl_stages,
        cpu_stages,
        cpu_iterations,
        device_memory_bytes,
        peak_resident_bytes: peak_resident_bytes(),
    })
}

fn opt(v: Option<f64>, prec: usize) -> String {
    v.map_or("–".into(), |x| format!("{x:.prec$}"))
}

/// The Markdown report.
pub fn markdown(results: &[SizeResult], device: &str, photons: u32) -> String {
    let mut m = String::new();
    let _ = writeln!(m, "Device: {device}; scene cornell, {photons} photon paths per iteration, workgroup 64, hilbert layout.\n");
    let _ = writeln!(
        m,
        "### Gather time per rung (shaped like Tables 3–4): median ms, speed-up over naive\n"
    );
    let _ = write!(m, "| variant |");
    for r in results {
        let _ = write!(m, " {} |", r.size);
    }
    let _ = writeln!(m);
    let _ = writeln!(m, "|---|{}", "---|".repeat(results.len()));
    let names: Vec<String> = results
        .first()
        .map(|r| r.rungs.iter().map(|x| x.variant.clone()).collect())
        .unwrap_or_default();
    for n in &names {
        let _ = write!(m, "| {n} |");
        for r in results {
            match r.rungs.iter().find(|x| &x.variant == n) {
                Some(x) => {
                    let note = match (x.series_ms.len(), x.subset) {
                        (1, 1) => " (1 iteration)".to_string(),
                        (1, k) => format!(" (1 iteration over 1/{k} of the hitpoints, ×{k})"),
                        _ => String::new(),
                    };
                    let _ = write!(m, " {:.1} ms ×{}{note} |", x.gather_ms, opt(x.speedup, 1));
                }
                None => {
                    let _ = write!(m, " – |");
                }
            }
        }
        let _ = writeln!(m);
    }
    if results.iter().any(|r| r.cpu_stages.is_some()) {
        let _ = write!(m, "| CPU kd-tree (reference) |");
        for r in results {
            let naive = r
                .rungs
                .iter()
                .find(|x| x.variant == "naive")
                .map(|x| x.gather_ms);
            match r.cpu_stages {
                Some(c) => {
                    let _ = write!(m, " {:.1} ms ×{} |", c[3], opt(naive.map(|n| n / c[3]), 1));
                }
                None => {
                    let _ = write!(m, " – |");
                }
            }
        }
        let _ = writeln!(m);
    }
    for r in results {
        let _ = writeln!(
            m,
            "\n### Work efficiency at {} ({} real hitpoints, {} slots with {} fillers, R0 = {:.3}, grid n = {}, {} photons stored; ideal = {} photons within R per hitpoint; memory floor (stream the hitpoints once) = {:.2} ms)\n",
            r.size,
            r.hitpoints,
            r.slots,
            r.fillers,
            r.radius,
            r.grid_divisions,
            r.photons_stored,
            opt(r.ideal_per_hitpoint, 1),
            r.memory_floor_ms
        );
        let _ = writeln!(m, "| variant | gather ms | iterations | tests / hitpoint | × ideal | G tests/s | throughput vs naive | × memory floor |");
        let _ = writeln!(m, "|---|---|---|---|---|---|---|---|");
        let naive_tp = r
            .rungs
            .iter()
            .find(|x| x.variant == "naive")
            .and_then(|x| x.tests_per_s);
        for x in &r.rungs {
            let mark = if x.tests_counted { "" } else { " (computed)" };
            let _ = writeln!(
                m,
                "| {} | {:.2} | {} | {}{mark} | {} | {} | {} | {:.0} |",
                x.variant,
                x.gather_ms,
                x.series_ms.len(),
                opt(x.tests_per_hitpoint, 1),
                opt(
                    x.tests_per_hitpoint
                        .zip(r.ideal_per_hitpoint)
                        .map(|(t, i)| t / i),
                    1
                ),
                opt(x.tests_per_s.map(|t| t * 1e-9), 2),
                opt(x.tests_per_s.zip(naive_tp).map(|(t, n)| t / n), 2),
                x.gather_ms / r.memory_floor_ms.max(1e-9)
            );
        }
        let _ = writeln!(
            m,
            "\n### Per-stage times at {} (shaped like Tables 1–2; OpenCL gather = fastest rung; CPU = reference backend, kd-tree gather, median of {} iterations)\n",
            r.size, r.cpu_iterations
        );
        let _ = writeln!(m, "| block | OpenCL | CPU |");
        let _ = writeln!(m, "|---|---|---|");
        let labels = [
            "ray tracing (eye pass)",
            "photon tracing",
            "photon sort (+ grid / kd-tree build)",
            "hitpoint illumination (gather)",
            "synthesis",
        ];
        for (i, l) in labels.iter().enumerate() {
            let _ = writeln!(
                m,
                "| {l} | {:.3} ms | {} |",
                r.opencl_stages[i],
                r.cpu_stages
                    .map_or("–".into(), |c| format!("{:.3} ms", c[i]))
            );
        }
        if let Some(nv) = r.rungs.iter().find(|x| x.variant == "naive") {
            let _ = writeln!(
                m,
                "| hitpoint illumination, naive rung | {:.3} ms | |",
                nv.gather_ms
            );
        }
        let _ = writeln!(
            m,
            "\nOpenCL device buffers (peak): {:.1} MiB; process peak resident memory: {:.1} MiB",
            r.device_memory_bytes as f64 / 1048576.0,
            r.peak_resident_bytes as f64 / 1048576.0
        );
    }
    m
}

/// Runs the subcommand.
pub fn run(a: Args, registry: &Registry) -> anyhow::Result<()> {
    let scene = Arc::new(crate::scene::file::load_scene("cornell")?);
    let variants: Vec<GatherMethod> = if a.variants.is_empty() {
        GatherMethod::ALL.to_vec()
    } else {
        a.variants.clone()
    };
    let out = super::args::prepare_out_dir(&a.out)?;
    let t = Instant::now();
    let mut results = Vec::new();
    for s in &a.sizes {
        let (w, h) = parse_size(s)?;
        results.push(run_size(&a, registry, &scene, w, h, &variants)?);
    }
    let device = crate::cl::device::pick(a.device)
        .map(|(_, d)| d.name().unwrap_or_default())
        .unwrap_or_default();
    let md = markdown(
        &results,
        &format!(
            "{device} (OpenCL), {} CPU threads for the reference",
            rayon::current_num_threads()
        ),
        a.photons,
    );
    println!("{md}");
    println!("(bench wall time {:.1} s)", t.elapsed().as_secs_f64());
    std::fs::write(out.join("bench.md"), &md)
        .with_context(|| format!("{}: cannot write bench.md", out.display()))?;
    let json = serde_json::json!({ "version": crate::stats::version_string(), "photons": a.photons, "iterations": a.iterations, "workgroup": a.workgroup, "partitioner": a.partitioner, "device": device, "sizes": results });
    std::fs::write(out.join("bench.json"), serde_json::to_string_pretty(&json)?)
        .with_context(|| format!("{}: cannot write bench.json", out.display()))?;
    eprintln!(
        "wrote {} and {}",
        out.join("bench.md").display(),
        out.join("bench.json").display()
    );
    Ok(())
}
