//! report.md: a header naming the commit, devices and settings, then the tables and charts of
//! the spec's report kind (paper tables beside the paper's published figures, partitioner
//! trade-offs and Pareto front, convergence against a path-traced reference, stability over
//! seeds and adversarial inputs), then every run.

use super::charts::{Chart, ChartFile, LegendAt, Marker, Series, COLOURS, MARKERS};
use super::results::{Row, SnapshotRow};
use super::spec::{Group, Spec};
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// The paper's published figures (T. Lysek, "Progressive photon mapping na GPU"; GT 750M GPU,
/// i7-4702MQ CPU; docs/paper.md). Data from the paper, used only as a comparison column.
pub mod paper {
    /// Table 1 (320×280, 100k photons): block, GPU ms, CPU ms.
    pub const TABLE1: [(&str, f64, f64); 4] = [("ray tracing", 0.706, 1172.0), ("photon tracing", 7.897, 317.0), ("hitpoint illumination", 2041.0, 1593.0), ("synthesis", 0.247, 3.0)];
    /// Table 2 (1280×1080, 100k photons): block, GPU ms, CPU ms.
    pub const TABLE2: [(&str, f64, f64); 4] = [("ray tracing", 12.107, 6197.0), ("photon tracing", 7.897, 317.0), ("hitpoint illumination", 38603.0, 23957.0), ("synthesis", 4.924, 91.0)];
    /// Table 3 (gather ms at 320×280 and 1920×1080): rung, our gather, our distance, ms, ms.
    pub const TABLE3: [(&str, &str, &str, f64, f64); 6] = [
        ("naive", "naive", "builtin", 2041.0, 38603.0),
        ("local memory", "local", "builtin", 1109.0, 17750.0),
        ("photon sorting", "photon-sorted", "builtin", 611.0, 10539.0),
        ("hitpoint sorting", "hitpoint-sorted", "builtin", 484.0, 8384.0),
        ("hitpoint sorting + local memory", "hitpoint-sorted-local", "builtin", 327.0, 5422.0),
        ("… + manual distance", "hitpoint-sorted-local", "manual", 125.0, 1941.0),
    ];
    /// Table 4 (measured with the k-means layout's fillers): rung, our gather, ms, ms.
    pub const TABLE4: [(&str, &str, f64, f64); 2] = [("hitpoint sorting + local memory", "hitpoint-sorted-local", 172.0, 2852.0), ("uniform grid (+ k-means clusters)", "grid", 87.0, 730.0)];
    /// The paper's filler share with k-means at 1920×1080.
    pub const KMEANS_FILLER_1080P: f64 = 0.33;
}

/// Rows, snapshots and the spec, with the lookups every report needs.
pub struct Analysis<'a> {
    /// The spec.
    pub spec: &'a Spec,
    /// Every row.
    pub rows: &'a [Row],
    /// Every snapshot.
    pub snaps: &'a [SnapshotRow],
    /// Quick form.
    pub quick: bool,
    /// The effective groups.
    pub groups: Vec<Group>,
}

impl<'a> Analysis<'a> {
    /// Bundles the inputs.
    pub fn new(spec: &'a Spec, rows: &'a [Row], snaps: &'a [SnapshotRow], quick: bool) -> Self {
        let mut groups = spec.effective_groups(quick);
        // Groups named by rows but absent from the spec (e.g. merged results) still show.
        for r in rows {
            for g in r.groups.split('+') {
                if !g.is_empty() && !groups.iter().any(|x| x.label == g) {
                    groups.push(Group { label: g.to_string(), ..Default::default() });
                }
            }
        }
        Analysis { spec, rows, snaps, quick, groups }
    }
    /// Successful rows of a group.
    pub fn ok_in(&self, label: &str) -> Vec<&'a Row> {
        self.rows.iter().filter(|r| r.ok() && r.in_group(label)).collect()
    }
    /// All rows of a group.
    pub fn all_in(&self, label: &str) -> Vec<&'a Row> {
        self.rows.iter().filter(|r| r.in_group(label)).collect()
    }
    /// Snapshots of a run, by iteration.
    pub fn snaps_of(&self, key: &str) -> Vec<&'a SnapshotRow> {
        let mut v: Vec<&SnapshotRow> = self.snaps.iter().filter(|s| s.key == key).collect();
        v.sort_by_key(|s| s.iteration);
        v.dedup_by_key(|s| s.iteration);
        v
    }
    fn has_group(&self, label: &str) -> bool {
        self.groups.iter().any(|g| g.label == label || g.label.strip_prefix(label).is_some_and(|r| r.starts_with(':')))
    }
}

/// Median (None for no values).
pub fn median(v: &[f64]) -> Option<f64> {
    let v: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    (!v.is_empty()).then(|| crate::stats::median(&v))
}

/// Mean and sample standard deviation.
pub fn mean_sd(v: &[f64]) -> Option<(f64, f64)> {
    let v: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return None;
    }
    let m = v.iter().sum::<f64>() / v.len() as f64;
    let sd = if v.len() > 1 { (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt() } else { 0.0 };
    Some((m, sd))
}

/// A number with sensible precision ("—" for None).
pub fn f(v: Option<f64>) -> String {
    match v {
        None => "—".into(),
        Some(x) if !x.is_finite() => "—".into(),
        Some(x) => {
            let a = x.abs();
            if a == 0.0 {
                "0".into()
            } else if a >= 1000.0 {
                format!("{x:.0}")
            } else if a >= 10.0 {
                format!("{x:.1}")
            } else if a >= 0.1 {
                format!("{x:.3}")
            } else {
                format!("{x:.3e}")
            }
        }
    }
}

fn pct(v: Option<f64>) -> String {
    v.map_or("—".into(), |x| if x != 0.0 && x.abs() < 0.01 { format!("{:.3} %", x * 100.0) } else { format!("{:.1} %", x * 100.0) })
}

fn ratio(ours: Option<f64>, theirs: Option<f64>) -> String {
    match (ours, theirs) {
        (Some(a), Some(b)) if b > 0.0 && a.is_finite() => format!("{}×", f(Some(a / b))),
        _ => "—".into(),
    }
}

/// A Markdown table.
pub fn table(headers: &[&str], rows: &[Vec<String>]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "| {} |", headers.join(" | "));
    let _ = writeln!(s, "|{}|", headers.iter().map(|_| "---").collect::<Vec<_>>().join("|"));
    for r in rows {
        let _ = writeln!(s, "| {} |", r.iter().map(|c| c.replace('|', "\\|")).collect::<Vec<_>>().join(" | "));
    }
    s
}

fn res(r: &Row) -> String {
    format!("{}×{}", r.width, r.height)
}

fn med_of(rows: &[&Row], pick: impl Fn(&Row) -> Option<f64>) -> Option<f64> {
    median(&rows.iter().filter_map(|r| pick(r)).collect::<Vec<_>>())
}

fn distinct<T: Ord + Clone>(it: impl Iterator<Item = T>) -> Vec<T> {
    let mut v: Vec<T> = it.collect();
    v.sort();
    v.dedup();
    v
}

/// Resolutions of some rows, smallest first.
fn resolutions(rows: &[&Row]) -> Vec<(u32, u32)> {
    let mut v = distinct(rows.iter().map(|r| (r.width as u64 * r.height as u64, r.width, r.height)));
    v.sort();
    v.into_iter().map(|(_, w, h)| (w, h)).collect()
}

fn axes_line(g: &Group) -> String {
    let a = &g.axes;
    let mut parts = Vec::new();
    macro_rules! show {
        ($f:ident) => {
            if let Some(v) = &a.$f {
                parts.push(format!("{} = {:?}", stringify!($f), v));
            }
        };
    }
    show!(scenes);
    show!(resolutions);
    show!(photons);
    show!(iterations);
    show!(backends);
    show!(gathers);
    show!(distances);
    show!(partitioners);
    show!(workgroups);
    show!(grid_divisions);
    show!(alphas);
    show!(seeds);
    show!(repetitions);
    show!(radius);
    show!(reference_spp);
    show!(snapshots);
    parts.join(", ")
}

fn header(a: &Analysis, charts: &[ChartFile]) -> String {
    let mut s = String::new();
    let name = a.spec.name();
    let _ = writeln!(s, "# Experiment `{name}` ({} report)\n", a.spec.report);
    if !a.spec.description.trim().is_empty() {
        let _ = writeln!(s, "{}\n", a.spec.description.trim());
    }
    let versions = distinct(a.rows.iter().map(|r| r.version.clone()));
    let devices = distinct(a.rows.iter().filter(|r| r.ok()).map(|r| format!("{}: {}", r.backend_used, r.device)));
    let ok = a.rows.iter().filter(|r| r.ok()).count();
    let _ = writeln!(s, "- **Commit**: runs produced by {}; report written by {}", if versions.is_empty() { "—".into() } else { versions.join(", ") }, crate::stats::version_string());
    let _ = writeln!(s, "- **Devices**: {}", if devices.is_empty() { "none succeeded".into() } else { devices.join("; ") });
    let _ = writeln!(s, "- **Host**: {} logical CPUs", std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1));
    let _ = writeln!(s, "- **Form**: {}", if a.quick { "quick (`--quick`: the spec's [quick] overrides; not comparable with the paper's sizes)" } else { "full" });
    let _ = writeln!(s, "- **Runs**: {} ({} ok, {} failed), {} charts", a.rows.len(), ok, a.rows.len() - ok, charts.len());
    let d = crate::settings::RenderSettings::default();
    let _ = writeln!(
        s,
        "- **Settings** (per group; unset axes use `RenderSettings::default()`: {}, W = {}, n = {}, α = {}, {}, {} distance; backend cpu):",
        d.partitioner,
        d.workgroup,
        d.grid_divisions,
        d.alpha,
        d.gather.name(),
        d.distance.name()
    );
    for g in &a.groups {
        let _ = writeln!(s, "  - `{}`{}: {}", g.label, if g.description.is_empty() { String::new() } else { format!(" ({})", g.description) }, axes_line(g));
    }
    s.push('\n');
    s
}

fn embed(s: &mut String, charts: &[ChartFile], prefix: &str) {
    for c in charts.iter().filter(|c| c.stem.starts_with(prefix)) {
        let _ = writeln!(s, "![{}]({}.png)\n\n([SVG]({}.svg))\n", c.title, c.stem, c.stem);
    }
}

fn failed_section(a: &Analysis) -> String {
    let failed: Vec<&Row> = a.rows.iter().filter(|r| !r.ok()).collect();
    if failed.is_empty() {
        return String::new();
    }
    let mut by_err: BTreeMap<String, Vec<&Row>> = BTreeMap::new();
    for r in &failed {
        by_err.entry(r.error.chars().take(300).collect()).or_default().push(r);
    }
    let rows: Vec<Vec<String>> =
        by_err.iter().map(|(e, v)| vec![v.len().to_string(), distinct(v.iter().map(|r| r.backend.clone())).join(", "), distinct(v.iter().map(|r| r.groups.clone())).join(", "), e.clone()]).collect();
    format!("## Failed runs\n\nA failed run is recorded with its error and the sweep goes on.\n\n{}\n", table(&["runs", "backend", "groups", "error"], &rows))
}

fn all_runs_section(a: &Analysis) -> String {
    let rows: Vec<Vec<String>> = a
        .rows
        .iter()
        .take(500)
        .map(|r| {
            vec![
                r.groups.clone(),
                r.status.clone(),
                r.scene.clone(),
                res(r),
                r.photons.to_string(),
                r.iterations.to_string(),
                r.backend.clone(),
                r.gather.clone(),
                r.distance.clone(),
                r.partitioner.clone(),
                r.workgroup.to_string(),
                r.grid_divisions.to_string(),
                format!("{}", r.alpha),
                r.seed.to_string(),
                pct(r.filler_ratio),
                f(r.build_ms),
                f(r.eye_ms),
                f(r.photon_ms),
                f(r.sort_ms),
                f(r.gather_ms),
                f(r.wall_s),
                f(r.rmse),
            ]
        })
        .collect();
    let more = if a.rows.len() > 500 { format!("\n({} more rows in results.csv)\n", a.rows.len() - 500) } else { String::new() };
    format!(
        "## All runs\n\nTimes are medians over iterations (ms) unless named `_s`. Every column is in results.csv / results.json.\n\n{}{more}\n",
        table(
            &[
                "groups",
                "status",
                "scene",
                "size",
                "photons",
                "iters",
                "backend",
                "gather",
                "distance",
                "partitioner",
                "W",
                "n",
                "α",
                "seed",
                "fillers",
                "build ms",
                "eye ms",
                "photon ms",
                "sort ms",
                "gather ms",
                "wall s",
                "RMSE"
            ],
            &rows
        )
    )
}

/// The whole report.
pub fn render(spec: &Spec, rows: &[Row], snaps: &[SnapshotRow], charts: &[ChartFile], quick: bool) -> String {
    let a = Analysis::new(spec, rows, snaps, quick);
    let mut s = header(&a, charts);
    let body = match spec.report.as_str() {
        "paper-tables" => paper_report(&a, charts),
        "partitioners" => partitioner_report(&a, charts),
        "convergence" => convergence_report(&a, charts),
        "stability" => stability_report(&a, charts),
        _ => {
            let mut b = String::from("## Charts\n\n");
            embed(&mut b, charts, "");
            b
        }
    };
    s.push_str(&body);
    s.push_str(&failed_section(&a));
    s.push_str(&all_runs_section(&a));
    s
}

// ---------------------------------------------------------------- generic

/// Charts of the generic report: gather time per run.
pub fn generic_charts(a: &Analysis) -> Vec<Chart> {
    let mut c = Chart::new("gather_per_run", "Median gather time per run", "run (row of results.csv)", "gather time (ms)");
    c.log_y = true;
    let by_backend = distinct(a.rows.iter().filter(|r| r.ok()).map(|r| r.backend_used.clone()));
    for (i, b) in by_backend.iter().enumerate() {
        let pts = a.rows.iter().enumerate().filter(|(_, r)| r.ok() && &r.backend_used == b).filter_map(|(k, r)| Some((k as f64, r.gather_ms?))).collect();
        c.series.push(Series::points(b, COLOURS[i % COLOURS.len()], MARKERS[i % MARKERS.len()], pts));
    }
    vec![c]
}

// ---------------------------------------------------------------- paper tables

fn stage(rows: &[&Row], backend: &str, w: u32, h: u32, pick: fn(&Row) -> Option<f64>) -> Option<f64> {
    let v: Vec<&Row> = rows.iter().copied().filter(|r| r.backend_used == backend && r.width == w && r.height == h).collect();
    med_of(&v, pick)
}

/// A named numeric column of a row.
type Metric = (&'static str, fn(&Row) -> Option<f64>);

const STAGES: [Metric; 4] = [("ray tracing", |r| r.eye_ms), ("photon tracing", |r| r.photon_ms), ("hitpoint illumination", |r| r.gather_ms), ("synthesis", |r| r.synthesis_ms)];

fn backend_note(a: &Analysis, label: &str, backend: &str) -> String {
    let failed: Vec<&Row> = a.all_in(label).into_iter().filter(|r| !r.ok() && r.backend == backend).collect();
    if failed.is_empty() {
        String::new()
    } else {
        format!("\n*{} {backend} run(s) of `{label}` failed: {}*\n\n", failed.len(), failed[0].error.chars().take(200).collect::<String>())
    }
}

fn paper_stage_table(a: &Analysis, label: &str, paper_rows: &[(&str, f64, f64); 4], paper_res: (u32, u32), title: &str) -> String {
    let rows = a.ok_in(label);
    let mut s = String::new();
    let all = a.all_in(label);
    let sizes = resolutions(&all);
    let (w, h) = sizes.iter().copied().find(|&r| r == paper_res).or_else(|| sizes.last().copied()).unwrap_or(paper_res);
    let _ = writeln!(s, "### {title}\n");
    let _ = writeln!(
        s,
        "Ours at {w}×{h}{}; the paper's at {}×{} on a GT 750M / i7-4702MQ (figures from the paper). Per-iteration stages are medians over iterations; ratio = ours / paper.\n",
        if (w, h) != paper_res { " (quick form: not the paper's size)" } else { "" },
        paper_res.0,
        paper_res.1
    );
    let mut t = Vec::new();
    for (i, (name, pg, pc)) in paper_rows.iter().enumerate() {
        let og = stage(&rows, "opencl", w, h, STAGES[i].1);
        let oc = stage(&rows, "cpu", w, h, STAGES[i].1);
        t.push(vec![name.to_string(), f(Some(*pg)), f(og), ratio(og, Some(*pg)), f(Some(*pc)), f(oc), ratio(oc, Some(*pc))]);
    }
    let sort_g = stage(&rows, "opencl", w, h, |r| r.sort_ms);
    let sort_c = stage(&rows, "cpu", w, h, |r| r.sort_ms);
    t.push(vec!["(photon sort / kd-tree build; not in the paper's table)".into(), "—".into(), f(sort_g), "—".into(), "—".into(), f(sort_c), "—".into()]);
    s.push_str(&table(&["block", "paper GPU (ms)", "ours OpenCL (ms)", "ratio", "paper CPU (ms)", "ours CPU (ms)", "ratio"], &t));
    s.push_str(&backend_note(a, label, "opencl"));
    s.push_str(&backend_note(a, label, "cpu"));
    s.push('\n');
    s
}

fn gather_of(rows: &[&Row], backend: &str, gather: &str, distance: Option<&str>, partitioner: Option<&str>, size: Option<(u32, u32)>) -> Option<f64> {
    let v: Vec<&Row> = rows
        .iter()
        .copied()
        .filter(|r| {
            r.backend_used == backend
                && r.gather == gather
                && distance.is_none_or(|d| r.distance == d)
                && partitioner.is_none_or(|p| r.partitioner == p)
                && size.is_none_or(|(w, h)| r.width == w && r.height == h)
        })
        .collect();
    med_of(&v, |r| r.gather_ms)
}

fn ladder_backends(rows: &[&Row]) -> Vec<String> {
    let mut b = distinct(rows.iter().map(|r| r.backend_used.clone()));
    b.sort_by_key(|x| if x == "opencl" { 0 } else { 1 });
    b
}

fn paper_report(a: &Analysis, charts: &[ChartFile]) -> String {
    let mut s = String::from("## The paper's tables on our machine\n\n");
    s.push_str("The paper's figures are hard-coded from its Tables 1–4 (docs/paper.md) and labelled *paper*; ours come from this sweep. Note: the CPU backend always gathers with its kd-tree, so on the CPU the gather variant does not change the work — the ladder is an OpenCL measurement, and CPU rows there show the kd-tree for scale.\n\n");
    if a.has_group("table1") {
        s.push_str(&paper_stage_table(a, "table1", &paper::TABLE1, (320, 280), "Table 1 — per-stage times, 320×280, 100k photons"));
    }
    if a.has_group("table2") {
        s.push_str(&paper_stage_table(a, "table2", &paper::TABLE2, (1280, 1080), "Table 2 — per-stage times, 1280×1080, 100k photons"));
    }
    embed(&mut s, charts, "paper_stages");
    if a.has_group("table3") {
        let rows = a.ok_in("table3");
        let sizes = resolutions(&a.all_in("table3"));
        let (small, large) = (sizes.first().copied(), if sizes.len() > 1 { sizes.last().copied() } else { None });
        let _ = writeln!(s, "### Table 3 — the gather ladder (median gather ms per iteration)\n");
        let _ = writeln!(
            s,
            "Paper columns at 320×280 and 1920×1080; ours at {} and {}. Ratio = ours / paper.\n",
            small.map_or("—".into(), |(w, h)| format!("{w}×{h}")),
            large.map_or("—".into(), |(w, h)| format!("{w}×{h}"))
        );
        for b in ladder_backends(&rows) {
            if b == "cpu" {
                let kd = |sz: Option<(u32, u32)>| {
                    sz.and_then(|(w, h)| med_of(&rows.iter().copied().filter(|r| r.backend_used == "cpu" && r.width == w && r.height == h).collect::<Vec<_>>(), |r| r.gather_ms))
                };
                let _ = writeln!(s, "**Backend `cpu`**: the kd-tree gather (the variant does not apply): {} ms at the small size, {} ms at the large size; the paper's CPU kd-tree took 1593 ms at 320×280 (Table 1) and 23957 ms at 1280×1080 (Table 2).\n", f(kd(small)), f(kd(large)));
                continue;
            }
            let mut t = Vec::new();
            for (name, g, d, p1, p2) in paper::TABLE3 {
                let o1 = small.and_then(|sz| gather_of(&rows, &b, g, Some(d), None, Some(sz)));
                let o2 = large.and_then(|sz| gather_of(&rows, &b, g, Some(d), None, Some(sz)));
                t.push(vec![format!("{name} (`{g}`, {d})"), f(Some(p1)), f(o1), ratio(o1, Some(p1)), f(Some(p2)), f(o2), ratio(o2, Some(p2))]);
            }
            let first = |sz: Option<(u32, u32)>| sz.and_then(|sz| gather_of(&rows, &b, "naive", Some("builtin"), None, Some(sz)));
            let last = |sz: Option<(u32, u32)>| sz.and_then(|sz| gather_of(&rows, &b, "hitpoint-sorted-local", Some("manual"), None, Some(sz)));
            let sp = |x: Option<f64>, y: Option<f64>| match (x, y) {
                (Some(x), Some(y)) if y > 0.0 => format!("{:.1}×", x / y),
                _ => "—".into(),
            };
            t.push(vec!["speed-up naive → manual distance".into(), "16.3×".into(), sp(first(small), last(small)), String::new(), "19.9×".into(), sp(first(large), last(large)), String::new()]);
            let _ = writeln!(s, "**Backend `{b}`**{}\n", if b == "cpu" { " (kd-tree gather whatever the variant)" } else { "" });
            s.push_str(&table(&["variant", "paper 320×280 (ms)", "ours small (ms)", "ratio", "paper 1920×1080 (ms)", "ours large (ms)", "ratio"], &t));
            s.push('\n');
        }
        s.push_str(&backend_note(a, "table3", "opencl"));
    }
    embed(&mut s, charts, "paper_ladder");
    if a.has_group("table4") {
        let rows = a.ok_in("table4");
        let sizes = resolutions(&a.all_in("table4"));
        let (small, large) = (sizes.first().copied(), if sizes.len() > 1 { sizes.last().copied() } else { None });
        let _ = writeln!(s, "### Table 4 — with the k-means layout's fillers (median gather ms per iteration)\n");
        for b in ladder_backends(&rows) {
            let mut t = Vec::new();
            for (name, g, p1, p2) in paper::TABLE4 {
                let o1 = small.and_then(|sz| gather_of(&rows, &b, g, Some("manual"), Some("kmeans"), Some(sz)));
                let o2 = large.and_then(|sz| gather_of(&rows, &b, g, Some("manual"), Some("kmeans"), Some(sz)));
                t.push(vec![format!("{name} (`{g}`, kmeans)"), f(Some(p1)), f(o1), ratio(o1, Some(p1)), f(Some(p2)), f(o2), ratio(o2, Some(p2))]);
            }
            // Our extensions: other gathers and partitioners in the group.
            let extra = distinct(
                rows.iter()
                    .filter(|r| r.backend_used == b && !(r.partitioner == "kmeans" && (r.gather == "grid" || r.gather == "hitpoint-sorted-local")))
                    .map(|r| (r.gather.clone(), r.partitioner.clone())),
            );
            for (g, p) in extra {
                let o1 = small.and_then(|sz| gather_of(&rows, &b, &g, None, Some(&p), Some(sz)));
                let o2 = large.and_then(|sz| gather_of(&rows, &b, &g, None, Some(&p), Some(sz)));
                t.push(vec![format!("ours only: `{g}`, {p}"), "—".into(), f(o1), "—".into(), "—".into(), f(o2), "—".into()]);
            }
            let fill = |sz: Option<(u32, u32)>| {
                sz.and_then(|(w, h)| med_of(&rows.iter().copied().filter(|r| r.partitioner == "kmeans" && r.width == w && r.height == h).collect::<Vec<_>>(), |r| r.filler_ratio))
            };
            t.push(vec!["k-means filler share".into(), "—".into(), pct(fill(small)), String::new(), pct(Some(paper::KMEANS_FILLER_1080P)), pct(fill(large)), String::new()]);
            let _ = writeln!(s, "**Backend `{b}`**\n");
            s.push_str(&table(&["variant", "paper 320×280 (ms)", "ours small (ms)", "ratio", "paper 1920×1080 (ms)", "ours large (ms)", "ratio"], &t));
            s.push('\n');
        }
        s.push_str(&backend_note(a, "table4", "opencl"));
    }
    s
}

/// Charts of the paper-tables report.
pub fn paper_charts(a: &Analysis) -> Vec<Chart> {
    let mut out = Vec::new();
    // Stages: paper GPU/CPU and ours per backend, per table.
    for (label, prow, pres) in [("table1", &paper::TABLE1, (320u32, 280u32)), ("table2", &paper::TABLE2, (1280, 1080))] {
        if !a.has_group(label) {
            continue;
        }
        let rows = a.ok_in(label);
        let sizes = resolutions(&a.all_in(label));
        let (w, h) = sizes.iter().copied().find(|&r| r == pres).or_else(|| sizes.last().copied()).unwrap_or(pres);
        let mut c = Chart::new(&format!("paper_stages_{label}"), &format!("Per-stage time: ours at {w}×{h} vs the paper at {}×{}", pres.0, pres.1), "pipeline block", "time (ms, log scale)");
        c.log_y = true;
        c.x_categories = Some(vec!["ray tracing".into(), "photon tracing".into(), "gather".into(), "synthesis".into()]);
        let pts = |v: Vec<Option<f64>>| v.into_iter().enumerate().filter_map(|(i, y)| y.map(|y| (i as f64, y))).collect::<Vec<_>>();
        let mut pg = Series::line("paper GPU (GT 750M)", COLOURS[0], Marker::OpenCircle, pts(prow.iter().map(|r| Some(r.1)).collect()));
        pg.thin = true;
        let mut pc = Series::line("paper CPU (i7-4702MQ)", COLOURS[1], Marker::OpenSquare, pts(prow.iter().map(|r| Some(r.2)).collect()));
        pc.thin = true;
        c.series.push(pg);
        c.series.push(pc);
        c.series.push(Series::line("ours OpenCL", COLOURS[0], Marker::Circle, pts(STAGES.iter().map(|st| stage(&rows, "opencl", w, h, st.1)).collect())));
        c.series.push(Series::line("ours CPU", COLOURS[1], Marker::Square, pts(STAGES.iter().map(|st| stage(&rows, "cpu", w, h, st.1)).collect())));
        c.legend = LegendAt::UpperRight;
        out.push(c);
    }
    if a.has_group("table3") {
        let rows = a.ok_in("table3");
        let sizes = resolutions(&a.all_in("table3"));
        let mut c = Chart::new("paper_ladder", "Gather ladder: median gather time per iteration", "gather variant (paper Table 3 rung)", "gather time (ms, log scale)");
        c.log_y = true;
        c.x_categories = Some(vec!["naive".into(), "local".into(), "photon-sort".into(), "hp-sort".into(), "hp-sort+local".into(), "+manual dist".into()]);
        let mut p1 = Series::line("paper 320×280", COLOURS[2], Marker::OpenCircle, paper::TABLE3.iter().enumerate().map(|(i, r)| (i as f64, r.3)).collect());
        p1.thin = true;
        let mut p2 = Series::line("paper 1920×1080", COLOURS[3], Marker::Plus, paper::TABLE3.iter().enumerate().map(|(i, r)| (i as f64, r.4)).collect());
        p2.thin = true;
        c.series.push(p1);
        c.series.push(p2);
        let mut k = 0;
        for b in ladder_backends(&rows) {
            for &(w, h) in &sizes {
                let pts: Vec<(f64, f64)> = paper::TABLE3.iter().enumerate().filter_map(|(i, r)| Some((i as f64, gather_of(&rows, &b, r.1, Some(r.2), None, Some((w, h)))?))).collect();
                if pts.is_empty() {
                    continue;
                }
                let what = if b == "cpu" { format!("ours cpu kd-tree {w}×{h}") } else { format!("ours {b} {w}×{h}") };
                c.series.push(Series::line(&what, COLOURS[(4 + k) % COLOURS.len()], MARKERS[k % MARKERS.len()], pts));
                k += 1;
            }
        }
        c.legend = LegendAt::UpperRight;
        out.push(c);
    }
    out
}

// ---------------------------------------------------------------- partitioners

fn primary_backend(rows: &[&Row]) -> Option<String> {
    let b = ladder_backends(rows);
    b.into_iter().next()
}

/// Points not dominated in both coordinates (smaller is better), sorted by x.
pub fn pareto<T: Clone>(pts: &[(f64, f64, T)]) -> Vec<(f64, f64, T)> {
    let mut v: Vec<(f64, f64, T)> = pts.iter().filter(|p| p.0.is_finite() && p.1.is_finite()).cloned().collect();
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
    gather: BTreeMap<String, Option<f64>>,
}

fn part_points(a: &Analysis, label: &str) -> Vec<PartPoint> {
    let rows = a.ok_in(label);
    let backends = ladder_backends(&rows);
    let mut out = Vec::new();
    for (p, w) in distinct(rows.iter().map(|r| (r.partitioner.clone(), r.workgroup))) {
        let v: Vec<&Row> = rows.iter().copied().filter(|r| r.partitioner == p && r.workgroup == w).collect();
        let gather = backends.iter().map(|b| (b.clone(), med_of(&v.iter().copied().filter(|r| &r.backend_used == b).collect::<Vec<_>>(), |r| r.gather_ms))).collect();
        out.push(PartPoint {
            partitioner: p,
            w,
            filler: med_of(&v, |r| r.filler_ratio),
            build: med_of(&v, |r| r.build_ms),
            cells: med_of(&v, |r| r.mean_cells_per_hitpoint),
            predicted: med_of(&v, |r| r.predicted_tests_per_hitpoint),
            ideal: med_of(&v, |r| r.ideal_tests_per_hitpoint),
            measured: med_of(&v, |r| r.measured_tests_per_hitpoint),
            gather,
        });
    }
    out
}

fn partitioner_report(a: &Analysis, charts: &[ChartFile]) -> String {
    let mut s = String::new();
    for g in &a.groups {
        let pts = part_points(a, &g.label);
        if pts.is_empty() {
            continue;
        }
        let rows = a.ok_in(&g.label);
        let backends = ladder_backends(&rows);
        let sizes = resolutions(&rows);
        let _ = writeln!(s, "## Partitioners × workgroup size (`{}`, {})\n", g.label, sizes.iter().map(|(w, h)| format!("{w}×{h}")).collect::<Vec<_>>().join(", "));
        s.push_str("Medians over repetitions and seeds. *cells/hp*: grid cells a hitpoint's workgroup scans; *predicted tests/hp*: distance tests per real hitpoint that layout implies for the last iteration's photons (LayoutStats, every lane incl. fillers scans its group's cells); *ideal*: photons inside the hitpoint's own radius; *measured*: counted by the device where the backend reports it. The CPU backend's gather is a kd-tree, independent of the layout — only the OpenCL `grid` gather time measures the layout.\n\n");
        let mut headers: Vec<String> = ["partitioner", "W", "fillers", "build ms", "cells/hp", "predicted tests/hp", "ideal tests/hp", "measured tests/hp"].iter().map(|x| x.to_string()).collect();
        for b in &backends {
            headers.push(format!("gather ms ({b})"));
        }
        let t: Vec<Vec<String>> = pts
            .iter()
            .map(|p| {
                let mut r = vec![p.partitioner.clone(), p.w.to_string(), pct(p.filler), f(p.build), f(p.cells), f(p.predicted), f(p.ideal), f(p.measured)];
                for b in &backends {
                    r.push(f(p.gather.get(b).copied().flatten()));
                }
                r
            })
            .collect();
        let h: Vec<&str> = headers.iter().map(|x| x.as_str()).collect();
        s.push_str(&table(&h, &t));
        s.push('\n');
        if let Some(b) = primary_backend(&rows) {
            let cand: Vec<(f64, f64, String)> = pts.iter().filter_map(|p| Some((p.filler?, p.gather.get(&b).copied().flatten()?, format!("{} W={}", p.partitioner, p.w)))).collect();
            let front = pareto(&cand);
            let _ = writeln!(s, "### Pareto front: filler share vs gather time (`{b}`)\n\nNo other (partitioner, W) has both fewer fillers and a faster gather.\n");
            s.push_str(&table(&["partitioner, W", "fillers", "gather ms"], &front.iter().map(|p| vec![p.2.clone(), pct(Some(p.0)), f(Some(p.1))]).collect::<Vec<_>>()));
            s.push('\n');
        }
        let cand: Vec<(f64, f64, String)> = pts.iter().filter_map(|p| Some((p.filler?, p.predicted?, format!("{} W={}", p.partitioner, p.w)))).collect();
        if !cand.is_empty() {
            let _ = writeln!(s, "### Pareto front: filler share vs predicted distance tests (backend-independent)\n");
            s.push_str(&table(&["partitioner, W", "fillers", "predicted tests/hp"], &pareto(&cand).iter().map(|p| vec![p.2.clone(), pct(Some(p.0)), f(Some(p.1))]).collect::<Vec<_>>()));
            s.push('\n');
        }
        let pm: Vec<(f64, f64)> = pts.iter().filter_map(|p| Some((p.predicted?, p.measured?))).collect();
        if pm.len() >= 2 {
            let (x, y): (Vec<f64>, Vec<f64>) = pm.iter().map(|p| (p.0.ln(), p.1.ln())).unzip();
            let r = correlation(&x, &y);
            if r.is_finite() {
                let _ = writeln!(s, "Predicted vs measured tests: log–log correlation r = {r:.3} over {} points.\n", pm.len());
            } else {
                let _ = writeln!(s, "Predicted vs measured tests: the device counted the same tests per hitpoint for every layout ({}), so its counter does not see what the prediction models (the cells a whole workgroup scans); the layout's cost shows in the gather time instead.\n", f(Some(pm[0].1)));
            }
        } else {
            s.push_str("Measured distance tests: not reported by the backends that ran (the CPU backend does not count them; OpenCL with `count_tests`), so only predicted tests are shown.\n\n");
        }
    }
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
    let Some(g) = a.groups.first() else { return out };
    let pts = part_points(a, &g.label);
    let rows = a.ok_in(&g.label);
    let parts = distinct(pts.iter().map(|p| p.partitioner.clone()));
    let ws = distinct(pts.iter().map(|p| p.w));
    let marker = |p: &str| MARKERS[parts.iter().position(|x| x == p).unwrap_or(0) % MARKERS.len()];
    let colour = |w: usize| COLOURS[ws.iter().position(|&x| x == w).unwrap_or(0) % COLOURS.len()];
    let legend_parts: Vec<(String, Marker, plotters::style::RGBColor)> = parts.iter().map(|p| (p.clone(), marker(p), plotters::style::RGBColor(60, 60, 60))).collect();
    let series_per_w = |y: &dyn Fn(&PartPoint) -> Option<f64>, x: &dyn Fn(&PartPoint) -> Option<f64>| -> Vec<Series> {
        let mut v = Vec::new();
        for p in &pts {
            if let (Some(xx), Some(yy)) = (x(p), y(p)) {
                v.push(Series::points("", colour(p.w), marker(&p.partitioner), vec![(xx, yy)]));
            }
        }
        v
    };
    let mut legend_all: Vec<(String, Marker, plotters::style::RGBColor)> = ws.iter().map(|&w| (format!("W = {w}"), Marker::None, colour(w))).collect();
    legend_all.extend(legend_parts);
    let legend_parts = legend_all;
    for b in ladder_backends(&rows) {
        let mut c = Chart::new(
            &format!("partitioners_filler_gather_{b}"),
            &format!("Filler share vs gather time ({b}; marker = partitioner, colour = W)"),
            "filler slots (% of workgroup slots)",
            "median gather time per iteration (ms)",
        );
        c.series = series_per_w(&|p| p.gather.get(&b).copied().flatten(), &|p| p.filler.map(|x| x * 100.0));
        c.log_y = true;
        c.y_label = "median gather time per iteration (ms, log)".into();
        c.legend_only = legend_parts.clone();
        out.push(c);
    }
    let any_measured = pts.iter().any(|p| p.measured.is_some());
    let mut c = if any_measured {
        let mut c = Chart::new("partitioners_tests", "Predicted vs measured distance tests per hitpoint", "predicted tests per hitpoint (log)", "measured tests per hitpoint (log)");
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
    c.log_x = any_measured;
    c.legend_only = legend_parts.clone();
    out.push(c);
    let mut c = Chart::new("partitioners_build", "Layout build time (marker = partitioner, colour = W)", "filler slots (% of workgroup slots)", "build time (ms, log)");
    c.series = series_per_w(&|p| p.build, &|p| p.filler.map(|x| x * 100.0));
    c.log_y = true;
    c.legend_only = legend_parts;
    out.push(c);
    out
}

// ---------------------------------------------------------------- convergence

/// The theoretical RMSE slope of PPM against iterations N (Knaus & Zwicker 2011, "Progressive
/// photon mapping: a probabilistic approach", §4–5): variance ∝ N^−α and squared bias ∝
/// N^−2(1−α), so MSE ∝ N^−min(α, 2(1−α)) and RMSE ∝ N^−min(α, 2(1−α))/2.
pub fn theoretical_slope(alpha: f64) -> f64 {
    -alpha.min(2.0 * (1.0 - alpha)) / 2.0
}

/// Least-squares slope of y on x.
pub fn slope(x: &[f64], y: &[f64]) -> Option<f64> {
    if x.len() < 2 {
        return None;
    }
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxx: f64 = x.iter().map(|a| (a - mx).powi(2)).sum();
    (sxx > 0.0).then(|| x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum::<f64>() / sxx)
}

/// The parameters that vary among `rows`, as a label per row.
fn labels(rows: &[&Row]) -> Vec<String> {
    type Field = (&'static str, fn(&Row) -> String);
    let fields: [Field; 9] = [
        ("", |r| r.backend_used.clone()),
        ("", |r| r.gather.clone()),
        ("", |r| r.partitioner.clone()),
        ("W=", |r| r.workgroup.to_string()),
        ("n=", |r| r.grid_divisions.to_string()),
        ("α=", |r| format!("{}", r.alpha)),
        ("seed ", |r| r.seed.to_string()),
        ("", |r| r.scene.clone()),
        ("", |r| format!("{}×{}", r.width, r.height)),
    ];
    let varying: Vec<usize> = (0..fields.len()).filter(|&i| distinct(rows.iter().map(|r| fields[i].1(r))).len() > 1).collect();
    rows.iter()
        .map(|r| {
            let v: Vec<String> = varying.iter().map(|&i| format!("{}{}", fields[i].0, fields[i].1(r))).collect();
            if v.is_empty() {
                format!("{} {} α={}", r.gather, r.partitioner, r.alpha)
            } else {
                v.join(" ")
            }
        })
        .collect()
}

/// Time (s) and iterations at which the RMSE first reaches `target` (log–log interpolation
/// between checkpoints), or None.
pub fn time_to_reach(snaps: &[&SnapshotRow], target: f64) -> Option<(f64, f64)> {
    for (i, s) in snaps.iter().enumerate() {
        if s.rmse <= target {
            if i == 0 {
                return Some((s.time_s, s.iteration as f64));
            }
            let p = snaps[i - 1];
            let t = (target.ln() - p.rmse.ln()) / (s.rmse.ln() - p.rmse.ln());
            let lerp = |a: f64, b: f64| (a.max(1e-12).ln() + t * (b.max(1e-12).ln() - a.max(1e-12).ln())).exp();
            return Some((lerp(p.time_s, s.time_s), lerp(p.iteration as f64, s.iteration as f64)));
        }
    }
    None
}

fn conv_target(a: &Analysis) -> f64 {
    a.spec.target_rmse(a.quick).unwrap_or_else(|| {
        // The worst final RMSE: every method reaches it.
        a.rows.iter().filter(|r| r.ok()).filter_map(|r| r.rmse).fold(0.0, f64::max)
    })
}

fn convergence_report(a: &Analysis, charts: &[ChartFile]) -> String {
    let mut s = String::from("## Speed against accuracy\n\n");
    let target = conv_target(a);
    let spp = distinct(a.rows.iter().map(|r| r.reference_spp)).iter().map(|x| x.to_string()).collect::<Vec<_>>().join(", ");
    let _ = writeln!(s, "Error is measured against a path-traced reference ({spp} spp, `reference::render`, cached as reference_<scene>_<w>x<h>.exr) at every checkpoint (snapshot EXRs written by the render). Time at a checkpoint = eye pass + layout build + synthesis + the iterations so far (snapshot writing excluded).\n");
    let _ = writeln!(s, "**Theory.** Knaus & Zwicker (2011, *Progressive Photon Mapping: A Probabilistic Approach*, ACM TOG 30(3)) show that with the radius schedule of PPM (r²ᵢ₊₁ = r²ᵢ·(i+α)/(i+1), the per-hitpoint form of the paper's eq. 2) the variance of the N-pass estimate falls as N^−α and its bias as N^−(1−α), so MSE = O(N^−α) + O(N^−2(1−α)) and **RMSE ∝ N^−min(α, 2(1−α))/2**: slope −0.25 for α = 0.5, −0.30 for α = 0.7, −0.10 for α = 0.9 (best α = 2/3, slope −1/3). Slopes are fitted by least squares on log RMSE against log iterations and against log time; this is an asymptotic rate, and a short run with a large initial radius is still bias-dominated, so measured slopes are expected to sit near 0 early.\n");
    let _ = writeln!(
        s,
        "Fixed RMSE for the time-to-reach column: **{}**{}.\n",
        f(Some(target)),
        if a.spec.target_rmse(a.quick).is_none() { " (the worst final RMSE of the sweep, so every method reaches it)" } else { " (from the spec)" }
    );
    for g in &a.groups {
        let rows = a.ok_in(&g.label);
        if rows.is_empty() {
            continue;
        }
        let names = labels(&rows);
        let _ = writeln!(s, "### `{}`{}\n", g.label, if g.description.is_empty() { String::new() } else { format!(" — {}", g.description) });
        let mut t = Vec::new();
        for (r, name) in rows.iter().zip(&names) {
            let sn = a.snaps_of(&r.key);
            let reach = time_to_reach(&sn, target);
            let use_sn: Vec<&&SnapshotRow> = sn.iter().filter(|x| x.iteration >= 2).collect();
            let li: Vec<f64> = use_sn.iter().map(|x| (x.iteration as f64).ln()).collect();
            let lt: Vec<f64> = use_sn.iter().map(|x| x.time_s.max(1e-9).ln()).collect();
            let le: Vec<f64> = use_sn.iter().map(|x| x.rmse.max(1e-30).ln()).collect();
            t.push(vec![
                name.clone(),
                r.iterations_done.map_or("—".into(), |x| x.to_string()),
                f(r.rmse),
                f(r.relative_rmse),
                f(r.mean_relative_luminance_difference),
                f(r.wall_s),
                reach.map_or("not reached".into(), |x| f(Some(x.0))),
                reach.map_or("—".into(), |x| format!("{:.1}", x.1)),
                slope(&li, &le).map_or("—".into(), |x| format!("{x:.3}")),
                slope(&lt, &le).map_or("—".into(), |x| format!("{x:.3}")),
                format!("{:.3}", theoretical_slope(r.alpha as f64)),
            ]);
        }
        s.push_str(&table(
            &["method", "iterations", "final RMSE", "rel. RMSE", "mean rel. lum. diff", "wall s", "time to target (s)", "iterations to target", "slope vs log N", "slope vs log t", "theory slope"],
            &t,
        ));
        s.push('\n');
        embed(&mut s, charts, &format!("convergence_{}", g.label));
    }
    s
}

/// Charts of the convergence report: RMSE against time (log–log) per group, and against
/// iterations with the theoretical slopes.
pub fn convergence_charts(a: &Analysis) -> Vec<Chart> {
    let mut out = Vec::new();
    for g in &a.groups {
        let rows = a.ok_in(&g.label);
        if rows.is_empty() {
            continue;
        }
        let names = labels(&rows);
        let mut c = Chart::new(&format!("convergence_{}_time", g.label), &format!("RMSE vs render time ({}; log–log)", g.label), "render time (s, log)", "RMSE vs reference (radiance, log)");
        c.log_x = true;
        c.log_y = true;
        let mut ci = Chart::new(
            &format!("convergence_{}_iterations", g.label),
            &format!("RMSE vs iterations ({}; thin lines = theoretical slope from the first checkpoint)", g.label),
            "iterations N (log)",
            "RMSE vs reference (radiance, log)",
        );
        ci.log_x = true;
        ci.log_y = true;
        for (k, (r, name)) in rows.iter().zip(&names).enumerate() {
            let sn = a.snaps_of(&r.key);
            let col = COLOURS[k % COLOURS.len()];
            let m = MARKERS[k % MARKERS.len()];
            c.series.push(Series::line(name, col, m, sn.iter().map(|x| (x.time_s, x.rmse)).collect()));
            ci.series.push(Series::line(name, col, m, sn.iter().map(|x| (x.iteration as f64, x.rmse)).collect()));
            if let (Some(first), Some(last)) = (sn.first(), sn.last()) {
                if last.iteration > first.iteration {
                    let sl = theoretical_slope(r.alpha as f64);
                    let y = |n: f64| first.rmse * (n / first.iteration as f64).powf(sl);
                    let mut th = Series::line("", col, Marker::None, vec![(first.iteration as f64, first.rmse), (last.iteration as f64, y(last.iteration as f64))]);
                    th.thin = true;
                    ci.series.push(th);
                }
            }
        }
        c.legend = LegendAt::LowerLeft;
        ci.legend = LegendAt::LowerLeft;
        out.push(c);
        out.push(ci);
    }
    out
}

// ---------------------------------------------------------------- stability

fn stability_report(a: &Analysis, charts: &[ChartFile]) -> String {
    let mut s = String::new();
    let all_failed = a.rows.iter().filter(|r| !r.ok()).count();
    let _ = writeln!(s, "## Where methods fail\n\n{} of {} runs failed (recorded with their error; the sweep did not stop). A crash would have left no row.\n", all_failed, a.rows.len());
    let baselines: Vec<String> = a.groups.iter().filter_map(|g| g.baseline.clone()).collect();
    for g in a.groups.iter().filter(|g| g.baseline.is_none() && !baselines.contains(&g.label)) {
        let rows = a.ok_in(&g.label);
        let seeds = distinct(rows.iter().map(|r| r.seed));
        if seeds.len() < 2 {
            continue;
        }
        let _ = writeln!(s, "### Seeds (`{}`): mean ± standard deviation over {} seeds\n", g.label, seeds.len());
        let mut t = Vec::new();
        for (p, w, b) in distinct(rows.iter().map(|r| (r.partitioner.clone(), r.workgroup, r.backend_used.clone()))) {
            let v: Vec<&Row> = rows.iter().copied().filter(|r| r.partitioner == p && r.workgroup == w && r.backend_used == b).collect();
            let ms = |pick: fn(&Row) -> Option<f64>, scale: f64| {
                mean_sd(&v.iter().filter_map(|r| pick(r)).map(|x| x * scale).collect::<Vec<_>>())
                    .map_or("—".into(), |(m, sd)| format!("{} ± {} (CV {:.1} %)", f(Some(m)), f(Some(sd)), if m != 0.0 { 100.0 * sd / m.abs() } else { 0.0 }))
            };
            t.push(vec![p, w.to_string(), b, v.len().to_string(), ms(|r| r.filler_ratio, 100.0), ms(|r| r.gather_ms, 1.0), ms(|r| r.build_ms, 1.0), ms(|r| r.predicted_tests_per_hitpoint, 1.0)]);
        }
        s.push_str(&table(&["partitioner", "W", "backend", "seeds", "fillers (%)", "gather ms", "build ms", "predicted tests/hp"], &t));
        s.push_str("\nThe render seed and the partitioner seed are the same setting, so the gather-time spread includes the photons' randomness; deterministic partitioners show the floor of that spread.\n\n");
    }
    embed(&mut s, charts, "stability_seeds");
    let cases: Vec<&Group> = a.groups.iter().filter(|g| g.baseline.is_some()).collect();
    if !cases.is_empty() {
        s.push_str("### Adversarial inputs\n\nEach case against its baseline group, matched on partitioner and W (else the baseline's median). Ratios > 1 are degradations. *gather ns/hp* = gather time per real hitpoint, comparable across scenes with different hitpoint counts.\n\n");
        let mut summary = Vec::new();
        for g in &cases {
            let base_label = g.baseline.clone().unwrap_or_default();
            let base = a.ok_in(&base_label);
            let all = a.all_in(&g.label);
            let _ = writeln!(s, "#### `{}` (baseline `{base_label}`)\n\n{}\n", g.label, if g.description.is_empty() { String::new() } else { g.description.clone() });
            let mut t = Vec::new();
            // One line per configuration: the median run over seeds and repetitions (by gather time).
            let mut configs: BTreeMap<(String, usize, u32, String, String), Vec<&Row>> = BTreeMap::new();
            for r in &all {
                configs.entry((r.partitioner.clone(), r.workgroup, r.grid_divisions, r.scene.clone(), r.backend.clone())).or_default().push(r);
            }
            let reps: Vec<&Row> = configs
                .values()
                .map(|v| {
                    if let Some(bad) = v.iter().find(|r| !r.ok()) {
                        return *bad;
                    }
                    let mut v = v.clone();
                    v.sort_by(|a, b| a.gather_ms.unwrap_or(0.0).total_cmp(&b.gather_ms.unwrap_or(0.0)));
                    v[v.len() / 2]
                })
                .collect();
            for r in &reps {
                let mut m: Vec<&Row> = base.iter().copied().filter(|b| b.partitioner == r.partitioner && b.workgroup == r.workgroup && b.backend_used == r.backend_used).collect();
                if m.is_empty() {
                    m = base.iter().copied().filter(|b| b.partitioner == r.partitioner).collect();
                }
                if m.is_empty() {
                    m = base.clone();
                }
                if !r.ok() {
                    t.push(vec![
                        r.partitioner.clone(),
                        r.workgroup.to_string(),
                        r.grid_divisions.to_string(),
                        r.scene.clone(),
                        format!("FAILED: {}", r.error.chars().take(160).collect::<String>()),
                        String::new(),
                        String::new(),
                        String::new(),
                        String::new(),
                        String::new(),
                    ]);
                    summary.push(vec![g.label.clone(), r.partitioner.clone(), "failed".into(), r.error.chars().take(100).collect()]);
                    continue;
                }
                let rel = |pick: fn(&Row) -> Option<f64>| -> (Option<f64>, Option<f64>) {
                    let x = pick(r);
                    let b = med_of(&m, pick);
                    (
                        x,
                        match (x, b) {
                            (Some(x), Some(b)) if b > 0.0 => Some(x / b),
                            _ => None,
                        },
                    )
                };
                let cell = |v: (Option<f64>, Option<f64>), p: bool| format!("{} ({})", if p { pct(v.0) } else { f(v.0) }, v.1.map_or("—".into(), |x| format!("{x:.2}×")));
                let fill = rel(|r| r.filler_ratio);
                let gns = rel(gather_ns_per_hp);
                let build = rel(|r| r.build_ms);
                let pred = rel(|r| r.predicted_tests_per_hitpoint);
                let cells = rel(|r| r.mean_cells_per_hitpoint);
                t.push(vec![
                    r.partitioner.clone(),
                    r.workgroup.to_string(),
                    r.grid_divisions.to_string(),
                    r.scene.clone(),
                    "ok".into(),
                    r.hitpoints.map_or("—".into(), |x| x.to_string()),
                    cell(fill, true),
                    cell(gns, false),
                    cell(build, false),
                    format!("{} / {}", cell(pred, false), cell(cells, false)),
                ]);
                let worst = [("fillers", fill.1), ("gather ns/hp", gns.1), ("build ms", build.1), ("predicted tests/hp", pred.1), ("cells/hp", cells.1)]
                    .into_iter()
                    .filter_map(|(n, x)| Some((n, x?)))
                    .max_by(|a, b| a.1.total_cmp(&b.1));
                summary.push(vec![
                    g.label.clone(),
                    format!("{} W={} n={}", r.partitioner, r.workgroup, r.grid_divisions),
                    worst.map_or("—".into(), |w| w.0.to_string()),
                    worst.map_or("—".into(), |w| format!("{:.2}×", w.1)),
                ]);
            }
            s.push_str("(median run over seeds)\n\n");
            s.push_str(&table(
                &["partitioner", "W", "n", "scene", "status", "hitpoints", "fillers (× base)", "gather ns/hp (× base)", "build ms (× base)", "predicted tests/hp / cells/hp (× base)"],
                &t,
            ));
            s.push('\n');
        }
        s.push_str("### What degraded most, per case\n\n");
        s.push_str(&table(&["case", "run", "worst metric", "× baseline"], &summary));
        s.push('\n');
    }
    embed(&mut s, charts, "stability_cases");
    s
}

fn gather_ns_per_hp(r: &Row) -> Option<f64> {
    let h = r.hitpoints? as f64;
    let g = r.gather_ms?;
    (h > 0.0).then(|| g * 1e6 / h)
}

/// Charts of the stability report.
pub fn stability_charts(a: &Analysis) -> Vec<Chart> {
    let mut out = Vec::new();
    if let Some(g) = a.groups.iter().find(|g| g.baseline.is_none() && distinct(a.ok_in(&g.label).iter().map(|r| r.seed)).len() > 1) {
        let rows = a.ok_in(&g.label);
        let keys = distinct(rows.iter().map(|r| (r.partitioner.clone(), r.workgroup)));
        let cats: Vec<String> = keys.iter().map(|(p, w)| format!("{p} W={w}")).collect();
        for (stem, title, ylab, pick, scale) in [
            ("stability_seeds_filler", "Filler share over seeds (mean ± sd; dots = seeds)", "filler slots (%)", (|r: &Row| r.filler_ratio) as fn(&Row) -> Option<f64>, 100.0),
            ("stability_seeds_gather", "Gather time over seeds (mean ± sd; dots = seeds)", "median gather time per iteration (ms)", |r: &Row| r.gather_ms, 1.0),
            ("stability_seeds_build", "Layout build time over seeds (mean ± sd; dots = seeds)", "build time (ms)", |r: &Row| r.build_ms, 1.0),
        ] {
            let mut c = Chart::new(stem, title, "partitioner and workgroup size", ylab);
            c.x_categories = Some(cats.clone());
            let mut dots = Series::points("single seed", plotters::style::RGBColor(150, 150, 150), Marker::OpenCircle, Vec::new());
            let mut means = Series::points("mean ± sd", COLOURS[0], Marker::Square, Vec::new());
            for (i, (p, w)) in keys.iter().enumerate() {
                let v: Vec<f64> = rows.iter().filter(|r| &r.partitioner == p && r.workgroup == *w).filter_map(|r| pick(r)).map(|x| x * scale).collect();
                for (j, x) in v.iter().enumerate() {
                    dots.points.push((i as f64 - 0.2 + 0.4 * (j as f64 + 0.5) / v.len() as f64, *x));
                }
                if let Some((m, sd)) = mean_sd(&v) {
                    means.points.push((i as f64, m));
                    means.errors.push((m - sd, m + sd));
                }
            }
            c.series = vec![dots, means];
            out.push(c);
        }
    }
    let cases: Vec<&Group> = a.groups.iter().filter(|g| g.baseline.is_some()).collect();
    if !cases.is_empty() {
        let mut c = Chart::new("stability_cases", "Adversarial inputs: worst run per case against its baseline", "case", "ratio to baseline (log; > 1 = worse)");
        c.log_y = true;
        c.x_categories = Some(cases.iter().map(|g| g.label.clone()).collect());
        let metrics: [Metric; 4] = [("fillers", |r| r.filler_ratio), ("gather ns/hp", gather_ns_per_hp), ("build ms", |r| r.build_ms), ("predicted tests/hp", |r| r.predicted_tests_per_hitpoint)];
        for (k, (name, pick)) in metrics.iter().enumerate() {
            let mut pts = Vec::new();
            for (i, g) in cases.iter().enumerate() {
                let base = a.ok_in(g.baseline.as_deref().unwrap_or(""));
                let worst = a
                    .ok_in(&g.label)
                    .iter()
                    .filter_map(|r| {
                        let mut m: Vec<&Row> = base.iter().copied().filter(|b| b.partitioner == r.partitioner && b.workgroup == r.workgroup).collect();
                        if m.is_empty() {
                            m = base.clone();
                        }
                        let b = med_of(&m, *pick)?;
                        (b > 0.0).then(|| pick(r).map(|x| x / b)).flatten()
                    })
                    .fold(f64::NAN, f64::max);
                if worst.is_finite() && worst > 0.0 {
                    pts.push((i as f64 + (k as f64 - 1.5) * 0.12, worst));
                }
            }
            c.series.push(Series::points(name, COLOURS[k % COLOURS.len()], MARKERS[k % MARKERS.len()], pts));
        }
        c.legend = LegendAt::UpperLeft;
        c.headroom = 1.35;
        out.push(c);
    }
    out
}
