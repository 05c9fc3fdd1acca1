//! bench.md: the ladder per frozen state (shaped like the paper's Tables 3–4), work efficiency
//! per size and state, and per-stage times (shaped like Tables 1–2).

use super::{SizeResult, StateResult};
use crate::gather_method::GatherMethod;
use std::fmt::Write as _;

fn opt(v: Option<f64>, prec: usize) -> String {
    v.map_or("–".into(), |x| format!("{x:.prec$}"))
}

/// What the header says about the run.
pub struct Header<'a> {
    /// Device description.
    pub device: &'a str,
    /// Scene name.
    pub scene: &'a str,
    /// Photon paths per iteration.
    pub photons: u32,
    /// Workgroup size.
    pub workgroup: usize,
    /// Partitioner.
    pub partitioner: &'a str,
    /// Gathers timed per rung and state.
    pub samples: u32,
}

/// The whole report.
pub fn markdown(results: &[SizeResult], h: &Header) -> String {
    let mut m = String::new();
    let _ = writeln!(
        m,
        "Device: {}; scene {}, {} photon paths per iteration, workgroup {}, {} layout. Every rung \
         is timed gather-only (device time of the gather kernel with its progressive update) on \
         the same frozen state — the same hitpoints, radii and photons, restored before each \
         gather — median of {} gathers (one when a gather exceeds the slow limit), taken in \
         interleaved rounds (each round freezes every rung in turn and times one gather of each, \
         after an untimed one when it is short), so a slow spell falls on every rung alike.\n",
        h.device, h.scene, h.photons, h.workgroup, h.partitioner, h.samples
    );
    let n_states = results.iter().map(|r| r.states.len()).max().unwrap_or(0);
    for j in 0..n_states {
        ladder_table(&mut m, results, j);
    }
    for r in results {
        for st in &r.states {
            efficiency_table(&mut m, r, st);
        }
        stage_table(&mut m, r);
    }
    m
}

fn ladder_table(m: &mut String, results: &[SizeResult], j: usize) {
    let label = results
        .iter()
        .find_map(|r| r.states.get(j))
        .map_or(String::new(), |s| s.state.label.clone());
    let _ = writeln!(
        m,
        "### Gather time per rung on state \"{label}\" (shaped like Tables 3–4): median ms, \
         speed-up over naive on the same state\n"
    );
    let _ = write!(m, "| variant |");
    for r in results {
        match r.states.get(j) {
            Some(s) => {
                let _ = write!(
                    m,
                    " {} (iteration {}, mean R {:.3}) |",
                    r.size, s.state.iteration, s.state.mean_radius
                );
            }
            None => {
                let _ = write!(m, " {} |", r.size);
            }
        }
    }
    let _ = writeln!(m);
    let _ = writeln!(m, "|---|{}", "---|".repeat(results.len()));
    let names: Vec<String> = results
        .first()
        .and_then(|r| r.states.get(j))
        .map(|s| s.rungs.iter().map(|x| x.variant.clone()).collect())
        .unwrap_or_default();
    for n in &names {
        let _ = write!(m, "| {n} |");
        for r in results {
            match r
                .states
                .get(j)
                .and_then(|s| s.rungs.iter().find(|x| &x.variant == n))
            {
                Some(x) => {
                    let note = match (x.series_ms.len(), x.subset) {
                        (1, 1) => " (1 gather)".to_string(),
                        (_, 1) => String::new(),
                        (k, s) => format!(
                            " ({k} gather{} over every {s}th hitpoint, ×{s})",
                            if k == 1 { "" } else { "s" }
                        ),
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
    if results
        .iter()
        .any(|r| r.states.get(j).is_some_and(|s| s.cpu_gather_ms.is_some()))
    {
        let _ = write!(m, "| CPU kd-tree (reference) |");
        for r in results {
            let s = r.states.get(j);
            let naive = s.and_then(|s| s.rungs.iter().find(|x| x.variant == "naive"));
            match s.and_then(|s| s.cpu_gather_ms) {
                Some(c) => {
                    let sp = opt(naive.map(|n| n.gather_ms / c), 1);
                    let _ = write!(m, " {c:.1} ms ×{sp} |");
                }
                None => {
                    let _ = write!(m, " – |");
                }
            }
        }
        let _ = writeln!(m);
    }
    let _ = write!(
        m,
        "| in-radius limit (ideal pairs at naive's median tests/s on a subset, timed before the \
         first round of rungs and after each) |"
    );
    for r in results {
        let _ = write!(
            m,
            " {} ms |",
            opt(r.states.get(j).and_then(|s| s.limit_ms), 2)
        );
    }
    let _ = write!(
        m,
        "\n| pair floor (only the pairs that count, listed, with the rule) |"
    );
    for r in results {
        let st = r.states.get(j);
        let _ = match st.filter(|s| s.pair_floor_skipped.is_some()) {
            Some(_) => write!(m, " skipped (its lists did not fit; bench.json says why) |"),
            None => write!(m, " {} ms |", opt(st.and_then(|s| s.pair_floor_ms), 2)),
        };
    }
    let _ = writeln!(m, "\n");
}

fn efficiency_table(m: &mut String, r: &SizeResult, st: &StateResult) {
    let _ = writeln!(
        m,
        "\n### Work efficiency at {} on state \"{}\" ({} real hitpoints, {} slots with {} \
         fillers, R0 = {:.3}, mean R = {:.3}, grid n = {}, grid-adaptive cells {} × the mean R, grid-packet packets of {} slots{}, {} photons stored; ideal = {} photons \
         counting by the rule per hitpoint; in-radius limit {} ms{}; pair floor {} ms; memory floor \
         (stream the hitpoints once) = {:.2} ms)\n",
        r.size,
        st.state.label,
        r.hitpoints,
        r.slots,
        r.fillers,
        r.radius,
        st.state.mean_radius,
        r.grid_divisions,
        r.cell_radii,
        r.packet_lanes,
        if r.packet_box { " with the packet box" } else { "" },
        st.photons_stored,
        opt(st.ideal_per_hitpoint, 1),
        opt(st.limit_ms, 2),
        rate_note(st),
        opt(st.pair_floor_ms, 2),
        r.memory_floor_ms
    );
    let _ = writeln!(
        m,
        "*× limit, paired by round*: each timed gather's ratio to the limit of its own round \
         (naive's samples before and after that round), their median and range — a slow spell \
         that falls on one round moves both sides of its ratio.\n"
    );
    let _ = writeln!(
        m,
        "*staged × W / hitpoint*: the photons a workgroup stages through local memory, charged to \
         each of its W lanes; for grid-packet, the photons its packets read from their rows (two \
         packets of one object read their union's together) and compare with each packet's box \
         before the lanes test the ones inside (a lane's share of those box tests is the column \
         over the packet width).\n"
    );
    let _ = writeln!(
        m,
        "| variant | gather ms | gathers | tests / hitpoint | × ideal | staged × W / hitpoint | \
         G tests/s | throughput vs naive | × limit | × limit, paired by round | × pair floor \
         | × memory floor |"
    );
    let _ = writeln!(m, "|---|---|---|---|---|---|---|---|---|---|---|---|");
    let naive_tp = st
        .rungs
        .iter()
        .find(|x| x.variant == "naive")
        .and_then(|x| x.tests_per_s);
    let rule = st.rungs.iter().any(|x| x.without_side_test_ms.is_some());
    for x in &st.rungs {
        let mark = if x.tests_counted { "" } else { " (computed)" };
        let _ = writeln!(
            m,
            "| {} | {:.2} | {} | {}{mark} | {} | {} | {} | {} | {} | {} | {} | {:.0} |",
            x.variant,
            x.gather_ms,
            x.series_ms.len(),
            opt(x.tests_per_hitpoint, 1),
            opt(
                x.tests_per_hitpoint
                    .zip(st.ideal_per_hitpoint)
                    .map(|(t, i)| t / i),
                1
            ),
            opt(x.staged_per_hitpoint, 1),
            opt(x.tests_per_s.map(|t| t * 1e-9), 2),
            opt(x.tests_per_s.zip(naive_tp).map(|(t, n)| t / n), 2),
            opt(st.limit_ms.map(|l| x.gather_ms / l), 1),
            paired_note(&x.limit_ratios),
            opt(st.pair_floor_ms.map(|f| x.gather_ms / f), 2),
            x.gather_ms / r.memory_floor_ms.max(1e-9)
        );
    }
    if rule {
        let _ = writeln!(
            m,
            "\nWhat the lit-side test costs (each rung timed again after the rounds, on the same state, \
             with the side test compiled out; same data loaded):\n\n| variant | with the rule ms | \
             without the side test ms | cost |\n|---|---|---|---|"
        );
        for x in &st.rungs {
            if let Some(o) = x.without_side_test_ms {
                let _ = writeln!(
                    m,
                    "| {} | {:.2} | {o:.2} | {:+.1} % |",
                    x.variant,
                    x.gather_ms,
                    100.0 * (x.gather_ms / o - 1.0)
                );
            }
        }
    }
}

/// Rays per second of the eye and photon passes on both backends, and whether their ray
/// counts agree (the backends trace the same paths).
fn rays_line(r: &SizeResult, st: &StateResult, photon_ms: Option<f64>) -> String {
    let rate = |rays: u64, ms: Option<f64>| {
        ms.filter(|&t| t > 0.0).map_or("–".to_string(), |t| {
            format!("{:.2} M rays/s", rays as f64 / t / 1e3)
        })
    };
    let same = |a: u64, b: Option<u64>| match b {
        Some(b) if b == a => " (the CPU traced the same rays)".to_string(),
        Some(b) => format!(" (the CPU traced {b}: the backends differ)"),
        None => String::new(),
    };
    format!(
        "Rays: eye pass {} rays, {} OpenCL, {} CPU{}; photon pass {} rays, {} OpenCL, {} CPU{}.",
        r.eye_rays,
        rate(r.eye_rays, Some(r.eye_ms)),
        rate(r.cpu_eye_rays.unwrap_or(r.eye_rays), r.cpu_eye_ms),
        same(r.eye_rays, r.cpu_eye_rays),
        st.photon_rays,
        rate(st.photon_rays, photon_ms),
        rate(
            st.cpu_photon_rays.unwrap_or(st.photon_rays),
            st.cpu_photon_ms
        ),
        same(st.photon_rays, st.cpu_photon_rays),
    )
}

fn stage_table(m: &mut String, r: &SizeResult) {
    let Some(st) = r.states.first() else { return };
    // The fastest exact rung: an inexact one (stochastic-hash) computes another estimate.
    let exact = |v: &str| GatherMethod::parse(v).is_ok_and(|g| g.is_exact());
    let best = st
        .rungs
        .iter()
        .filter(|x| exact(&x.variant))
        .min_by(|x, y| x.gather_ms.total_cmp(&y.gather_ms));
    let _ = writeln!(
        m,
        "\n### Per-stage times at {} on state \"{}\" (shaped like Tables 1–2; OpenCL gather = the \
         fastest exact rung{}; CPU = reference backend, kd-tree gather)\n",
        r.size,
        st.state.label,
        best.map_or(String::new(), |b| format!(", {}", b.variant))
    );
    let _ = writeln!(m, "| block | OpenCL | CPU |");
    let _ = writeln!(m, "|---|---|---|");
    let ms = |v: Option<f64>| v.map_or("–".to_string(), |x| format!("{x:.3} ms"));
    let rows = [
        ("ray tracing (eye pass)", Some(r.eye_ms), r.cpu_eye_ms),
        (
            "photon tracing",
            best.map(|b| b.photon_ms),
            st.cpu_photon_ms,
        ),
        (
            "photon sort (+ grid / kd-tree build)",
            best.map(|b| b.sort_ms),
            st.cpu_sort_ms,
        ),
        (
            "hitpoint illumination (gather)",
            best.map(|b| b.gather_ms),
            st.cpu_gather_ms,
        ),
        ("synthesis", Some(r.synthesis_ms), r.cpu_synthesis_ms),
    ];
    for (l, a, b) in rows {
        let _ = writeln!(m, "| {l} | {} | {} |", ms(a), ms(b));
    }
    if let Some(nv) = st.rungs.iter().find(|x| x.variant == "naive") {
        let _ = writeln!(
            m,
            "| hitpoint illumination, naive rung | {:.3} ms | |",
            nv.gather_ms
        );
    }
    let _ = writeln!(m, "\n{}", rays_line(r, st, best.map(|b| b.photon_ms)));
    let _ = writeln!(
        m,
        "\nOpenCL device buffers (peak): {:.1} MiB ({} per stored photon in the photon, sort and \
         range buffers); process peak resident memory: {:.1} MiB",
        r.device_memory_bytes as f64 / 1048576.0,
        r.photon_bytes_per_stored
            .map_or("–".to_string(), |b| format!("{b:.1} B")),
        r.peak_resident_bytes as f64 / 1048576.0
    );
}

/// The paired ratios to the limit: "median (min–max)", one value alone, or "–".
fn paired_note(ratios: &[f64]) -> String {
    match ratios {
        [] => "–".to_string(),
        [r] => format!("{r:.1}"),
        _ => {
            let (lo, hi) = crate::stats::min_max(ratios);
            format!("{:.1} ({lo:.1}–{hi:.1})", crate::stats::median(ratios))
        }
    }
}

/// The limit's rate in words: naive's median tests/s and the range of its samples.
fn rate_note(st: &StateResult) -> String {
    let Some(r) = &st.naive_rate else {
        return String::new();
    };
    let (lo, hi) = crate::stats::min_max(&r.samples_per_s);
    format!(
        " (naive at {:.2} G tests/s, the median of {} gathers of every {}th hitpoint, range \
         {:.2}–{:.2})",
        r.median_per_s * 1e-9,
        r.samples_per_s.len(),
        r.subset,
        lo * 1e-9,
        hi * 1e-9
    )
}
