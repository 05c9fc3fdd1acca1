//! The partitioners report: layout statistics, gather time, predicted against counted tests, Pareto fronts.

use super::*;

/// Points not dominated in both coordinates (smaller is better), sorted by x.
pub fn pareto<T: Clone>(pts: &[(f64, f64, T)]) -> Vec<(f64, f64, T)> {
    let mut v: Vec<(f64, f64, T)> = pts
        .iter()
        .filter(|p| p.0.is_finite() && p.1.is_finite())
        .cloned()
        .collect();
    v.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    let mut out: Vec<(f64, f64, T)> = Vec::new();
    let mut best = f64::INFINITY;
    for p in v {
        if p.1 < best {
            best = p.1;
            out.push(p);
        }
    }
    out
}

struct PartPoint {
    partitioner: String,
    w: usize,
    filler: Option<f64>,
    build: Option<f64>,
    cells: Option<f64>,
    predicted: Option<f64>,
    ideal: Option<f64>,
    measured: Option<f64>,
    staged: Option<f64>,
    packet: Option<f64>,
    packet_lanes: Option<f64>,
    gather: BTreeMap<String, Option<f64>>,
}

fn part_points(a: &Analysis, label: &str) -> Vec<PartPoint> {
    let rows = a.ok_in(label);
    let backends = layout_backends(&rows);
    let mut out = Vec::new();
    for ((p, w), v) in by_layout(&rows) {
        let gather = backends
            .iter()
            .map(|b| {
                (
                    b.clone(),
                    med_of(
                        &v.iter()
                            .copied()
                            .filter(|r| &r.backend_used == b)
                            .collect::<Vec<_>>(),
                        |r| r.gather_ms,
                    ),
                )
            })
            .collect();
        out.push(PartPoint {
            partitioner: p,
            w,
            filler: med_of(&v, |r| r.filler_ratio),
            build: med_of(&v, |r| r.build_ms),
            cells: med_of(&v, |r| r.mean_cells_per_hitpoint),
            predicted: med_of(&v, |r| r.predicted_tests_per_hitpoint),
            ideal: med_of(&v, |r| r.ideal_tests_per_hitpoint),
            measured: med_of(&v, |r| r.measured_tests_per_hitpoint),
            staged: med_of(&v, |r| r.staged_tests_per_hitpoint),
            packet: med_of(&v, |r| r.predicted_packet_tests_per_hitpoint),
            packet_lanes: med_of(&v, |r| r.predicted_packet_lane_tests_per_hitpoint),
            gather,
        });
    }
    out
}

pub(super) fn partitioner_report(a: &Analysis, charts: &[ChartFile]) -> String {
    let mut s = String::new();
    for g in &a.groups {
        let pts = part_points(a, &g.label);
        if pts.is_empty() {
            continue;
        }
        let rows = a.ok_in(&g.label);
        let backends = layout_backends(&rows);
        let sizes = resolutions(&rows);
        let _ = writeln!(
            s,
            "## Partitioners × workgroup size (`{}`, {})\n",
            g.label,
            sizes
                .iter()
                .map(|(w, h)| format!("{w}×{h}"))
                .collect::<Vec<_>>()
                .join(", ")
        );
        s.push_str("Medians over repetitions and seeds. *cells/hp*: grid cells a hitpoint's workgroup scans; *predicted tests/hp*: distance tests per real hitpoint that layout implies for the last iteration's photons (LayoutStats, every lane incl. fillers scans its group's cells); *ideal*: photons inside the hitpoint's own radius; *measured*: tests each thread performed, counted by the device where the backend reports it (in `grid` a thread tests only the staged photons of its own cells); *staged*: photons each workgroup staged through local memory × W, counted by the device — the quantity *predicted* models. The CPU backend's gather is a kd-tree, independent of the layout: its rows keep their layout statistics, but gather times are shown and charted only for backends whose gather reads the layout.\n\n");
        let mut headers: Vec<String> = [
            "partitioner",
            "W",
            "fillers",
            "build ms",
            "cells/hp",
            "predicted tests/hp",
            "ideal tests/hp",
            "measured tests/hp",
            "staged tests/hp",
        ]
        .iter()
        .map(|x| x.to_string())
        .collect();
        let packets = pts.iter().any(|p| p.packet.is_some());
        if packets {
            headers.push("packet tests/hp".into());
            headers.push("packet lane tests/hp".into());
        }
        for b in &backends {
            headers.push(format!("gather ms ({b})"));
        }
        let t: Vec<Vec<String>> = pts
            .iter()
            .map(|p| {
                let mut r = vec![
                    p.partitioner.clone(),
                    p.w.to_string(),
                    pct(p.filler),
                    n(p.build),
                    n(p.cells),
                    n(p.predicted),
                    n(p.ideal),
                    n(p.measured),
                    n(p.staged),
                ];
                if packets {
                    r.push(n(p.packet));
                    r.push(n(p.packet_lanes));
                }
                for b in &backends {
                    r.push(n(p.gather.get(b).copied().flatten()));
                }
                r
            })
            .collect();
        let h: Vec<&str> = headers.iter().map(|x| x.as_str()).collect();
        s.push_str(&table(&h, &t));
        s.push('\n');
        if packets {
            s.push_str(&packet_line(&pts, &backends));
        }
        if let Some(b) = layout_backends(&rows).into_iter().next() {
            let cand: Vec<(f64, f64, String)> = pts
                .iter()
                .filter_map(|p| {
                    Some((
                        p.filler?,
                        p.gather.get(&b).copied().flatten()?,
                        format!("{} W={}", p.partitioner, p.w),
                    ))
                })
                .collect();
            let front = pareto(&cand);
            let _ = writeln!(s, "### Pareto front: filler share vs gather time (`{b}`)\n\nNo other (partitioner, W) has both fewer fillers and a faster gather.\n");
            s.push_str(&table(
                &["partitioner, W", "fillers", "gather ms"],
                &front
                    .iter()
                    .map(|p| vec![p.2.clone(), pct(Some(p.0)), n(Some(p.1))])
                    .collect::<Vec<_>>(),
            ));
            s.push('\n');
        }
        let cand: Vec<(f64, f64, String)> = pts
            .iter()
            .filter_map(|p| {
                Some((
                    p.filler?,
                    p.predicted?,
                    format!("{} W={}", p.partitioner, p.w),
                ))
            })
            .collect();
        if !cand.is_empty() {
            let _ = writeln!(s, "### Pareto front: filler share vs predicted distance tests (backend-independent)\n");
            s.push_str(&table(
                &["partitioner, W", "fillers", "predicted tests/hp"],
                &pareto(&cand)
                    .iter()
                    .map(|p| vec![p.2.clone(), pct(Some(p.0)), n(Some(p.1))])
                    .collect::<Vec<_>>(),
            ));
            s.push('\n');
        }
        let ps: Vec<(f64, f64)> = pts
            .iter()
            .filter_map(|p| Some((p.predicted?, p.staged?)))
            .collect();
        if !ps.is_empty() {
            let mut ratios: Vec<f64> = ps.iter().map(|p| p.1 / p.0).collect();
            ratios.sort_by(f64::total_cmp);
            let (x, y): (Vec<f64>, Vec<f64>) = ps.iter().map(|p| (p.0.ln(), p.1.ln())).unzip();
            let r = correlation(&x, &y);
            let corr = if ps.len() >= 2 && r.is_finite() {
                format!(", log–log correlation r = {r:.4}")
            } else {
                String::new()
            };
            let _ = writeln!(
                s,
                "Predicted vs measured (staged) tests over {} (partitioner, W) points: measured / predicted from {:.4} to {:.4}, median {:.4}{corr}.\n",
                ps.len(),
                ratios[0],
                ratios[ratios.len() - 1],
                ratios[ratios.len() / 2]
            );
        }
        if let Some(b) = layout_backends(&rows).into_iter().next() {
            let pg: Vec<(f64, f64)> = pts
                .iter()
                .filter_map(|p| {
                    Some((p.predicted?.ln(), p.gather.get(&b).copied().flatten()?.ln()))
                })
                .collect();
            if pg.len() >= 3 {
                let (x, y): (Vec<f64>, Vec<f64>) = pg.iter().copied().unzip();
                let r = correlation(&x, &y);
                if r.is_finite() {
                    let _ = writeln!(
                        s,
                        "Predicted tests vs measured `{b}` gather time over {} points: log–log correlation r = {r:.3}, slope {} (1 = time proportional to the predicted work).\n",
                        pg.len(),
                        super::slope(&x, &y).map_or("—".into(), |v| format!("{v:.2}"))
                    );
                }
            }
        }
        let pm: Vec<(f64, f64)> = pts
            .iter()
            .filter_map(|p| Some((p.predicted?, p.measured?)))
            .collect();
        if pm.len() >= 2 {
            let (x, y): (Vec<f64>, Vec<f64>) = pm.iter().map(|p| (p.0.ln(), p.1.ln())).unzip();
            let r = correlation(&x, &y);
            if r.is_finite() {
                let _ = writeln!(s, "Predicted vs per-thread tests: log–log correlation r = {r:.3} over {} points.\n", pm.len());
            } else {
                let _ =
                    writeln!(s, "Per-thread tests: the same for every layout ({}): a thread tests only its own cells, so the layout's cost is in the staging, not in these tests.\n", n(Some(pm[0].1)));
            }
        } else if ps.is_empty() {
            s.push_str("Measured distance tests: not reported by the backends that ran (the CPU backend does not count them; OpenCL with `count_tests`), so only predicted tests are shown.\n\n");
        }
    }
    s.push_str(&super::partitioners_model::model_section(a));
    embed(&mut s, charts, "partitioners");
    s
}

/// Pearson correlation.
pub fn correlation(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx).powi(2)).sum();
    let syy: f64 = y.iter().map(|b| (b - my).powi(2)).sum();
    if sxx <= 1e-12 * n || syy <= 1e-12 * n {
        return f64::NAN;
    }
    sxy / (sxx * syy).sqrt()
}

/// Charts of the partitioners report.
pub fn partitioner_charts(a: &Analysis) -> Vec<Chart> {
    let mut out = Vec::new();
    let Some(g) = a.groups.first() else {
        return out;
    };
    let pts = part_points(a, &g.label);
    let rows = a.ok_in(&g.label);
    let parts = distinct(pts.iter().map(|p| p.partitioner.clone()));
    let ws = distinct(pts.iter().map(|p| p.w));
    let marker = |p: &str| MARKERS[parts.iter().position(|x| x == p).unwrap_or(0) % MARKERS.len()];
    let colour = |w: usize| COLOURS[ws.iter().position(|&x| x == w).unwrap_or(0) % COLOURS.len()];
    let legend_parts: Vec<(String, Marker, plotters::style::RGBColor)> = parts
        .iter()
        .map(|p| (p.clone(), marker(p), plotters::style::RGBColor(60, 60, 60)))
        .collect();
    let series_per_w = |y: &dyn Fn(&PartPoint) -> Option<f64>,
                        x: &dyn Fn(&PartPoint) -> Option<f64>|
     -> Vec<Series> {
        let mut v = Vec::new();
        for p in &pts {
            if let (Some(xx), Some(yy)) = (x(p), y(p)) {
                v.push(Series::points(
                    "",
                    colour(p.w),
                    marker(&p.partitioner),
                    vec![(xx, yy)],
                ));
            }
        }
        v
    };
    let mut legend_all: Vec<(String, Marker, plotters::style::RGBColor)> = ws
        .iter()
        .map(|&w| (format!("W = {w}"), Marker::None, colour(w)))
        .collect();
    legend_all.extend(legend_parts);
    let legend_parts = legend_all;
    for b in layout_backends(&rows) {
        let mut c = Chart::new(
            &format!("partitioners_filler_gather_{b}"),
            &format!("Filler share vs gather time ({b}; marker = partitioner, colour = W)"),
            "filler slots (% of workgroup slots)",
            "median gather time per iteration (ms)",
        );
        c.series = series_per_w(&|p| p.gather.get(&b).copied().flatten(), &|p| {
            p.filler.map(|x| x * 100.0)
        });
        c.log_y = true;
        c.y_label = "median gather time per iteration (ms, log)".into();
        c.legend_only = legend_parts.clone();
        out.push(c);
    }
    for b in layout_backends(&rows) {
        let mut c = Chart::new(
            &format!("partitioners_predicted_gather_{b}"),
            &format!(
                "Predicted distance tests vs gather time ({b}; marker = partitioner, colour = W)"
            ),
            "predicted tests per hitpoint (log)",
            "median gather time per iteration (ms, log)",
        );
        c.series = series_per_w(&|p| p.gather.get(&b).copied().flatten(), &|p| p.predicted);
        c.log_x = true;
        c.log_y = true;
        c.legend_only = legend_parts.clone();
        out.push(c);
    }
    out.extend(super::partitioners_model::model_charts(
        a,
        &g.label,
        &legend_parts,
        &colour,
        &marker,
    ));
    let any_staged = pts
        .iter()
        .any(|p| p.staged.is_some() && p.predicted.is_some());
    let any_measured = pts.iter().any(|p| p.measured.is_some());
    let mut c = if any_staged {
        let mut c = Chart::new(
            "partitioners_tests",
            "Predicted vs device-counted (staged × W) distance tests per hitpoint",
            "predicted tests per hitpoint (LayoutStats, log)",
            "staged photons × W per hitpoint (device, log)",
        );
        c.series = series_per_w(&|p| p.staged, &|p| p.predicted);
        c
    } else if any_measured {
        let mut c = Chart::new(
            "partitioners_tests",
            "Predicted vs measured distance tests per hitpoint",
            "predicted tests per hitpoint (log)",
            "measured tests per hitpoint (log)",
        );
        c.series = series_per_w(&|p| p.measured, &|p| p.predicted);
        c
    } else {
        let mut c = Chart::new(
            "partitioners_tests",
            "Filler share vs predicted distance tests (marker = partitioner, colour = W)",
            "filler slots (% of workgroup slots)",
            "predicted distance tests per hitpoint (log)",
        );
        c.series = series_per_w(&|p| p.predicted, &|p| p.filler.map(|x| x * 100.0));
        c
    };
    c.log_y = true;
    c.log_x = any_staged || any_measured;
    c.legend_only = legend_parts.clone();
    out.push(c);
    let mut c = Chart::new(
        "partitioners_build",
        "Layout build time (marker = partitioner, colour = W)",
        "filler slots (% of workgroup slots)",
        "build time (ms, log)",
    );
    c.series = series_per_w(&|p| p.build, &|p| p.filler.map(|x| x * 100.0));
    c.log_y = true;
    c.legend_only = legend_parts;
    out.push(c);
    out
}

/// grid-packet's predictor against its device-counted tests and its gather time, over the
/// (partitioner, W) points that have both.
fn packet_line(pts: &[PartPoint], backends: &[String]) -> String {
    let counted: Vec<f64> = pts
        .iter()
        .filter_map(|p| Some(p.measured? / p.packet?))
        .collect();
    let mut out = format!(
        "*packet tests/hp*: the tests grid-packet's packets ({} consecutive slots) imply on the \
         grids that follow R (clustering/src/packet.rs), the layout's cost for that rung; *packet \
         lane tests/hp*: the same with every lane of a walking packet counted, fillers included \
         (the vector work issued)",
        ppmlab_clustering::gather_method::PACKET_LANES
    );
    if !counted.is_empty() {
        let (lo, hi) = crate::stats::min_max(&counted);
        out += &format!("; counted / predicted {lo:.4}–{hi:.4}");
    }
    if let Some(b) = backends.first() {
        let pairs: Vec<(f64, f64)> = pts
            .iter()
            .filter_map(|p| Some((p.packet?.ln(), p.gather.get(b).copied().flatten()?.ln())))
            .collect();
        let (x, y): (Vec<f64>, Vec<f64>) = pairs.iter().copied().unzip();
        let r = correlation(&x, &y);
        if pairs.len() >= 3 && r.is_finite() {
            out += &format!(
                "; log–log correlation with the gather time ({b}) r = {r:.3} over {} points",
                pairs.len()
            );
        }
    }
    out + ".\n\n"
}
