//! One image size of the benchmark: the eye pass, the layout, the frozen states, and every rung
//! timed gather-only on each state; the CPU reference on the same states.

use super::counting::{count_rungs, RungCounts};
use super::limit::{paired_ratios, NaiveRate, RateProbe, SUBSET_HITPOINTS};
use super::rounds::{time_rungs, RungInput};
use super::states::build_states;
use crate::backend::Backend;
use crate::cl::OpenClBackend;
use crate::cpu::CpuBackend;
use crate::gather_method::GatherMethod;
use crate::pipeline::{build_layout, initial_radius};
use crate::pipeline::{gather_state::StateSummary, GatherState};
use crate::scene::Scene;
use crate::settings::{BackendKind, RenderSettings};
use crate::stats::{median, peak_resident_bytes};
use ppmlab_clustering::{Registry, WorkgroupLayout};
use serde::Serialize;
use std::sync::Arc;

/// What to measure.
#[derive(Clone, Debug)]
pub struct BenchConfig {
    /// Photon paths per iteration.
    pub photons: u32,
    /// Timed gathers per rung and state (median reported).
    pub samples: u32,
    /// Iterations before each frozen state (0 = the initial state at R0).
    pub states: Vec<u32>,
    /// The rung that advances the hitpoints to the later states.
    pub advance: GatherMethod,
    /// Rungs to time.
    pub variants: Vec<GatherMethod>,
    /// Partitioner of the layout rungs.
    pub partitioner: String,
    /// Workgroup size W.
    pub workgroup: usize,
    /// Grid division factor; None = automatic (cells ≈ 2·R0 on the largest object).
    pub grid_divisions: Option<u32>,
    /// grid-adaptive's cell width in mean radii.
    pub cell_radii: f32,
    /// grid-packet's slots per packet.
    pub packet_lanes: usize,
    /// grid-packet tests only the photons inside its packets' boxes.
    pub packet_box: bool,
    /// OpenCL device index.
    pub device: usize,
    /// A rung whose first gather takes longer than this (ms) is timed once.
    pub slow_ms: f64,
    /// At 1M pixels or more the all-photon and per-object rungs gather every k-th hitpoint of
    /// the same state (same radii) and their time is scaled by the ratio of hitpoints.
    pub slow_subset: usize,
    /// Time the CPU reference too.
    pub cpu: bool,
    /// Also time every rung with the lit-side test compiled out (after the rounds, on
    /// the same state), to report what the rule costs.
    pub rule_cost: bool,
}

/// One rung on one state.
#[derive(Clone, Debug, Serialize)]
pub struct RungResult {
    /// Rung name.
    pub variant: String,
    /// Median gather ms (scaled to all hitpoints when `subset` > 1).
    pub gather_ms: f64,
    /// Every timed gather (scaled likewise).
    pub series_ms: Vec<f64>,
    /// Hitpoint subset factor k (every k-th hitpoint, time scaled), 1 = all hitpoints.
    pub subset: usize,
    /// The photon pass that loaded the state (ms).
    pub photon_ms: f64,
    /// The sort (or grid binning) this rung needs (ms).
    pub sort_ms: f64,
    /// Speed-up against naive on the same state.
    pub speedup: Option<f64>,
    /// Distance tests per real hitpoint on this state.
    pub tests_per_hitpoint: Option<f64>,
    /// Whether the tests were counted on the device (else computed from the photon counts).
    pub tests_counted: bool,
    /// Photons staged per workgroup × W, per real hitpoint (local-memory rungs, counted); for
    /// grid-packet, the photons its packets read and compare with their boxes, per real lane.
    pub staged_per_hitpoint: Option<f64>,
    /// Distance tests per second.
    pub tests_per_s: Option<f64>,
    /// Median gather ms of the same rung with the lit-side test compiled out (`rule_cost`).
    pub without_side_test_ms: Option<f64>,
    /// Each timed gather's ratio to the limit of its own round (`series_ms` order; naive's
    /// samples before and after that round, src/bench/limit.rs `paired_ratios`).
    pub limit_ratios: Vec<f64>,
}

/// Every rung on one frozen state.
#[derive(Clone, Debug, Serialize)]
pub struct StateResult {
    /// The state (label, photon iteration, mean R, mean N).
    pub state: StateSummary,
    /// Photons stored by the state's photon pass.
    pub photons_stored: u64,
    /// Rays the state's photon pass traced on OpenCL, and on the CPU (the same when both ran).
    pub photon_rays: u64,
    /// The CPU photon pass's rays.
    pub cpu_photon_rays: Option<u64>,
    /// Photons that count by the photon rule per real hitpoint (the ideal tests), counted on
    /// the device.
    pub ideal_per_hitpoint: Option<f64>,
    /// The in-radius limit: the ideal pairs at naive's tests per second (ms), that rate measured
    /// apart on a small subset before the first round and after each (`naive_rate`,
    /// src/bench/limit.rs).
    pub limit_ms: Option<f64>,
    /// The limit's rate: naive's tests per second, every sample and the median.
    pub naive_rate: Option<NaiveRate>,
    /// The pair floor (src/cl/pair_floor.rs): a gather over exactly the listed pairs that
    /// count, with the rule and the update (median ms), when grid-adaptive or grid-thread ran.
    pub pair_floor_ms: Option<f64>,
    /// The pair floor's samples (ms).
    pub pair_floor_series_ms: Vec<f64>,
    /// Pairs the floor listed per real hitpoint (equals the ideal when both were counted).
    pub pairs_per_hitpoint: Option<f64>,
    /// Why the pair floor was skipped, when it was (its lists did not fit).
    pub pair_floor_skipped: Option<String>,
    /// Rungs.
    pub rungs: Vec<RungResult>,
    /// The CPU kd-tree gather on the same state (median ms) and its samples.
    pub cpu_gather_ms: Option<f64>,
    /// CPU samples.
    pub cpu_series_ms: Vec<f64>,
    /// CPU photon pass and kd-tree build when loading the state (ms).
    pub cpu_photon_ms: Option<f64>,
    /// CPU kd-tree build (ms).
    pub cpu_sort_ms: Option<f64>,
}

/// One image size.
#[derive(Clone, Debug, Serialize)]
pub struct SizeResult {
    /// Width × height.
    pub size: String,
    /// Real hitpoints.
    pub hitpoints: usize,
    /// Layout slots.
    pub slots: usize,
    /// Filler slots.
    pub fillers: usize,
    /// Initial radius.
    pub radius: f32,
    /// Grid division factor used.
    pub grid_divisions: u32,
    /// grid-adaptive's cell width in mean radii.
    pub cell_radii: f32,
    /// grid-packet's slots per packet.
    pub packet_lanes: usize,
    /// grid-packet tested only the photons inside its packets' boxes.
    pub packet_box: bool,
    /// Time of a kernel that only streams the hitpoint buffer once (ms).
    pub memory_floor_ms: f64,
    /// Slots the memory floor streamed (the last state's, whole).
    pub memory_floor_slots: usize,
    /// OpenCL eye pass (ms).
    pub eye_ms: f64,
    /// Rays the OpenCL eye pass traced.
    pub eye_rays: u64,
    /// CPU eye pass (ms).
    pub cpu_eye_ms: Option<f64>,
    /// Rays the CPU eye pass traced.
    pub cpu_eye_rays: Option<u64>,
    /// OpenCL synthesis (ms) and CPU synthesis (ms).
    pub synthesis_ms: f64,
    /// CPU synthesis (ms).
    pub cpu_synthesis_ms: Option<f64>,
    /// The frozen states.
    pub states: Vec<StateResult>,
    /// Peak device buffers (bytes).
    pub device_memory_bytes: u64,
    /// Device bytes of the photon, sort and sort-range buffers per stored photon (the
    /// OpenCL backend after its last photon pass).
    pub photon_bytes_per_stored: Option<f64>,
    /// Peak resident memory of the process so far.
    pub peak_resident_bytes: u64,
}

/// Grid divisions giving cells about 2·R0 wide on the scene's largest object.
pub fn auto_divisions(scene: &Scene, r0: f32) -> u32 {
    let longest = scene
        .objects
        .iter()
        .map(|o| (0..3).map(|a| o.max[a] - o.min[a]).fold(0.0f32, f32::max))
        .fold(0.0f32, f32::max);
    ((longest / (2.0 * r0)).round() as u32).clamp(1, 1024)
}

/// The rungs that read every photon or every photon of the hitpoint's object.
fn is_slow(g: GatherMethod) -> bool {
    !matches!(
        g,
        GatherMethod::Grid
            | GatherMethod::GridThread
            | GatherMethod::GridAdaptive
            | GatherMethod::GridPacket
            | GatherMethod::StochasticHash
            | GatherMethod::Scatter
    )
}

/// Times the configured rung of `b` on `state` (already frozen): `samples` gathers, or one when
/// the first exceeds `slow_ms`.
fn time_frozen(b: &mut dyn Backend, samples: u32, slow_ms: f64) -> anyhow::Result<Vec<f64>> {
    let mut series = vec![b.gather_frozen()?];
    if series[0] <= slow_ms {
        for _ in 1..samples.max(1) {
            series.push(b.gather_frozen()?);
        }
    }
    Ok(series)
}

/// Everything measured at one size.
pub fn run_size(
    c: &BenchConfig,
    registry: &Registry,
    scene: &Arc<Scene>,
    width: u32,
    height: u32,
) -> anyhow::Result<SizeResult> {
    let large = width as u64 * height as u64 >= 1_000_000;
    let mut s = RenderSettings {
        scene: scene.name.clone(),
        width,
        height,
        photons: c.photons,
        backend: BackendKind::OpenCl,
        device: c.device,
        partitioner: c.partitioner.clone(),
        workgroup: c.workgroup,
        gather: c.advance,
        cell_radii: c.cell_radii,
        packet_lanes: c.packet_lanes,
        // Read by grid-packet's rung only (the backend's settings are not validated per rung).
        packet_box: c.packet_box,
        ..Default::default()
    };
    let (eye, eye_ms) = OpenClBackend::new(scene.clone(), &s)?.eye_pass()?;
    let eye_rays = eye.rays;
    let r0 = initial_radius(scene, &s, &eye);
    s.radius = Some(r0);
    s.grid_divisions = c
        .grid_divisions
        .unwrap_or_else(|| auto_divisions(scene, r0));
    let initial = GatherState::initial(&eye.hitpoints, r0);
    drop(eye);
    let mut b = OpenClBackend::new(scene.clone(), &s)?;
    let (layout, lstats, _) = build_layout(scene, &s, &initial.hitpoints, registry)?;
    eprintln!(
        "{width}×{height}: {} hitpoints, R0 = {r0:.3}, n = {}, layout {} slots ({} fillers, {:.1} %)",
        initial.hitpoints.len(),
        s.grid_divisions,
        lstats.slots,
        lstats.fillers,
        100.0 * lstats.filler_ratio
    );
    let states = build_states(&mut b, &initial, &layout, &c.states, c.advance)?;
    let k = if large { c.slow_subset.max(1) } else { 1 };
    let mut cs = s.clone();
    cs.count_tests = true;
    let mut bc = OpenClBackend::new(scene.clone(), &cs)?;
    let mut cpu = c.cpu.then(|| CpuBackend::new(scene.clone(), &s));
    let mut off = match c.rule_cost {
        true => Some(OpenClBackend::with_gather_defines(
            scene.clone(),
            &s,
            "-D LIT_SIDE_OFF=1",
        )?),
        false => None,
    };
    let mut out = Vec::new();
    for state in &states {
        let sub = (k > 1).then(|| state.subset(k));
        let sub_layout = match &sub {
            Some(st) => Some(build_layout(scene, &s, &st.hitpoints, registry)?.0),
            None => None,
        };
        let mut probe = RateProbe::new(scene, &s, registry, state, SUBSET_HITPOINTS)?;
        out.push(run_state(
            c,
            &mut b,
            &mut probe,
            &mut bc,
            off.as_mut(),
            cpu.as_mut(),
            state,
            &layout,
            sub.as_ref().zip(sub_layout.as_ref()),
            large,
        )?);
    }
    // The floor and the synthesis read the hitpoints `b` holds: those of the last state, whole
    // (its last freeze may have been of a subset: the limit's probe, or a slow rung's).
    if let Some(last) = states.last() {
        b.set_gather(c.advance);
        b.freeze(last, &layout)?;
    }
    let memory_floor_slots = b.slots().len();
    let floor = {
        let v: Vec<f64> = (0..5)
            .map(|_| b.stream_floor_ms())
            .collect::<anyhow::Result<_>>()?;
        median(&v)
    };
    let synthesis_ms = b.synthesize(c.photons as u64)?.1;
    let (cpu_eye_ms, cpu_eye_rays, cpu_synthesis_ms) = match cpu.as_mut() {
        Some(cb) => {
            let (e, ms) = cb.eye_pass()?;
            (
                Some(ms),
                Some(e.rays),
                Some(cb.synthesize(c.photons as u64)?.1),
            )
        }
        None => (None, None, None),
    };
    Ok(SizeResult {
        size: format!("{width}×{height}"),
        hitpoints: initial.hitpoints.len(),
        slots: lstats.slots,
        fillers: lstats.fillers,
        radius: r0,
        grid_divisions: s.grid_divisions,
        cell_radii: s.cell_radii,
        packet_lanes: s.packet_lanes,
        packet_box: c.packet_box,
        memory_floor_ms: floor,
        memory_floor_slots,
        eye_ms,
        eye_rays,
        cpu_eye_ms,
        cpu_eye_rays,
        synthesis_ms,
        cpu_synthesis_ms,
        states: out,
        device_memory_bytes: b.device_memory().max(bc.device_memory()),
        photon_bytes_per_stored: b.photon_bytes_per_stored(),
        peak_resident_bytes: peak_resident_bytes(),
    })
}

/// Every rung (and the CPU reference) on one state.
#[allow(clippy::too_many_arguments)]
fn run_state(
    c: &BenchConfig,
    b: &mut OpenClBackend,
    probe: &mut RateProbe,
    bc: &mut OpenClBackend,
    mut off: Option<&mut OpenClBackend>,
    cpu: Option<&mut CpuBackend>,
    state: &GatherState,
    layout: &WorkgroupLayout,
    sub: Option<(&GatherState, &WorkgroupLayout)>,
    large: bool,
) -> anyhow::Result<StateResult> {
    let summary = state.summary();
    eprintln!(
        "  state '{}': photons of iteration {}, mean R {:.4}, mean N {:.1}",
        summary.label, summary.iteration, summary.mean_radius, summary.mean_n
    );
    let n_full = state.hitpoints.len() as f64;
    probe.sample(b)?;
    let inputs: Vec<RungInput> = c
        .variants
        .iter()
        .map(|&g| match sub {
            Some((st, lay)) if is_slow(g) => RungInput {
                gather: g,
                state: st,
                layout: lay,
                subset: c.slow_subset.max(1),
            },
            _ => RungInput {
                gather: g,
                state,
                layout,
                subset: 1,
            },
        })
        .collect();
    let timed = time_rungs(b, &inputs, c.samples, c.slow_ms, &mut |b| probe.sample(b))?;
    let (photons_stored, photon_rays) = timed
        .last()
        .map_or((0, 0), |t| (t.freeze.photons_stored, t.freeze.photon_rays));
    let mut rungs = Vec::new();
    for (r, t) in inputs.iter().zip(timed) {
        let (g, st, subset) = (r.gather, r.state, r.subset);
        let scale = n_full / st.hitpoints.len().max(1) as f64;
        let series: Vec<f64> = t.series_ms.iter().map(|&x| x * scale).collect();
        // The rule's cost: the same rung without the side test, timed after the rounds.
        let mut without_side_test_ms = None;
        if let Some(o) = off.as_deref_mut() {
            o.set_gather(g);
            o.freeze(st, r.layout)?;
            let v: Vec<f64> = time_frozen(o, c.samples, c.slow_ms)?;
            without_side_test_ms = Some(median(&v) * scale);
        }
        eprintln!(
            "    {g}: {:.2} ms median over {} gather(s){}",
            median(&series),
            series.len(),
            if subset > 1 {
                format!(" (every {subset}th hitpoint, scaled)")
            } else {
                String::new()
            }
        );
        rungs.push(RungResult {
            variant: g.name().into(),
            gather_ms: median(&series),
            series_ms: series,
            subset,
            photon_ms: t.freeze.photon_ms,
            sort_ms: t.freeze.sort_ms,
            speedup: None,
            tests_per_hitpoint: None,
            tests_counted: false,
            staged_per_hitpoint: None,
            tests_per_s: None,
            without_side_test_ms,
            limit_ratios: Vec::new(),
        });
    }
    let naive_rate = probe.rate();
    let RungCounts { per_rung, ideal } = count_rungs(bc, state, layout, &c.variants, large)?;
    for (r, counted) in rungs.iter_mut().zip(per_rung) {
        if let Some((tests, staged, on_device)) = counted {
            r.tests_per_hitpoint = Some(tests);
            r.staged_per_hitpoint = staged;
            r.tests_counted = on_device;
            r.tests_per_s = Some(tests * n_full / (r.gather_ms * 1e-3));
        }
    }
    let naive = rungs.iter().find(|r| r.variant == "naive");
    let naive_ms = naive.map(|r| r.gather_ms);
    let limit_ms = naive_rate
        .as_ref()
        .zip(ideal)
        .map(|(r, i)| i * n_full / r.median_per_s * 1e3);
    for r in &mut rungs {
        r.speedup = naive_ms.map(|n| n / r.gather_ms);
        if let (Some(rate), Some(i)) = (&naive_rate, ideal) {
            r.limit_ratios = paired_ratios(&r.series_ms, &rate.samples_per_s, i * n_full);
        }
    }
    let (pair_floor_ms, pair_floor_series_ms, pairs_per_hitpoint, pair_floor_skipped) =
        match pair_floor(c, b, state, layout, ideal)? {
            Some(Ok(f)) => (Some(f.ms), f.series_ms, Some(f.pairs as f64 / n_full), None),
            Some(Err(why)) => (None, Vec::new(), None, Some(why)),
            None => (None, Vec::new(), None, None),
        };
    let (mut cpu_gather_ms, mut cpu_series_ms, mut cpu_photon_ms, mut cpu_sort_ms) =
        (None, Vec::new(), None, None);
    let mut cpu_photon_rays = None;
    if let Some(cb) = cpu {
        let f = cb.freeze(state, layout)?;
        cpu_photon_rays = Some(f.photon_rays);
        let samples = if large { 2 } else { c.samples.max(2) };
        cpu_series_ms = time_frozen(cb, samples, f64::INFINITY)?;
        cpu_gather_ms = Some(median(&cpu_series_ms));
        cpu_photon_ms = Some(f.photon_ms);
        cpu_sort_ms = Some(f.sort_ms);
        eprintln!("    cpu kd-tree gather: {:.1} ms", median(&cpu_series_ms));
    }
    Ok(StateResult {
        state: summary,
        photons_stored,
        photon_rays,
        cpu_photon_rays,
        ideal_per_hitpoint: ideal,
        limit_ms,
        naive_rate,
        pair_floor_ms,
        pair_floor_series_ms,
        pairs_per_hitpoint,
        pair_floor_skipped,
        rungs,
        cpu_gather_ms,
        cpu_series_ms,
        cpu_photon_ms,
        cpu_sort_ms,
    })
}

/// The pair floor on `state`, on grid-adaptive's grids (else grid-thread's) when either rung is
/// in the run (None otherwise), or why it was skipped (its lists did not fit); its pair count is
/// checked against the device-counted ideal.
fn pair_floor(
    c: &BenchConfig,
    b: &mut OpenClBackend,
    state: &GatherState,
    layout: &WorkgroupLayout,
    ideal: Option<f64>,
) -> anyhow::Result<Option<Result<crate::cl::PairFloor, String>>> {
    let Some(g) = [GatherMethod::GridAdaptive, GatherMethod::GridThread]
        .into_iter()
        .find(|g| c.variants.contains(g))
    else {
        return Ok(None);
    };
    b.set_gather(g);
    b.freeze(state, layout)?;
    // A floor that does not fit is reported as skipped; the rungs' results stand.
    let f = match b.pair_floor(c.samples) {
        Ok(f) => f,
        Err(e) if e.is::<crate::cl::ListsDoNotFit>() => {
            eprintln!("    pair floor skipped: {e}");
            return Ok(Some(Err(e.to_string())));
        }
        Err(e) => return Err(e),
    };
    let per = f.pairs as f64 / state.hitpoints.len().max(1) as f64;
    if let Some(i) = ideal.filter(|i| (i - per).abs() > 1e-9 * i.max(1.0)) {
        eprintln!("warning: pair floor listed {per} pairs per hitpoint, the ideal counted {i}");
    }
    eprintln!(
        "    pair floor ({g}'s grids, {:.1} pairs per hitpoint, {:.1} MiB of lists): {:.2} ms",
        per,
        f.bytes as f64 / (1u64 << 20) as f64,
        f.ms
    );
    Ok(Some(Ok(f)))
}
