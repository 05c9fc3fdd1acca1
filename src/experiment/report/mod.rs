//! report.md: a header naming the commit, devices and settings, then the tables and charts of
//! the spec's report kind (paper tables beside the paper's published figures, partitioner
//! trade-offs and Pareto front, convergence against a path-traced reference, stability over
//! seeds and adversarial inputs), then every run.

mod convergence;
mod generic;
pub mod numbers;
pub mod paper;
mod paper_beyond;
mod paper_charts;
mod paper_model;
mod paper_tables;
mod partitioners;
mod partitioners_model;
mod sections;
mod stability;

use super::charts::{Chart, ChartFile, Marker, Series, COLOURS, MARKERS};
use super::results::{Row, SnapshotRow};
use super::spec::{Group, Spec};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

pub use convergence::{convergence_charts, slope, theoretical_slope, time_to_reach};
pub use generic::generic_charts;
pub use paper_charts::paper_charts;
pub use partitioners::{correlation, pareto, partitioner_charts};
pub use stability::stability_charts;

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
                    groups.push(Group {
                        label: g.to_string(),
                        ..Default::default()
                    });
                }
            }
        }
        Analysis {
            spec,
            rows,
            snaps,
            quick,
            groups,
        }
    }
    /// Successful rows of a group.
    pub fn ok_in(&self, label: &str) -> Vec<&'a Row> {
        self.rows
            .iter()
            .filter(|r| r.ok() && r.in_group(label))
            .collect()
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
        self.groups.iter().any(|g| {
            g.label == label
                || g.label
                    .strip_prefix(label)
                    .is_some_and(|r| r.starts_with(':'))
        })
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
    let sd = if v.len() > 1 {
        (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
    } else {
        0.0
    };
    Some((m, sd))
}

/// A number with sensible precision ("—" for None), for prose; table cells use [`n`], which
/// gives every column one format.
pub fn f(v: Option<f64>) -> String {
    match v {
        Some(x) if x.is_finite() => numbers::NumFormat::for_values(&[x]).write(x),
        _ => "—".into(),
    }
}

pub use numbers::{n, pct, ratio};

/// A Markdown table.
pub fn table(headers: &[&str], rows: &[Vec<String>]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "| {} |", headers.join(" | "));
    let _ = writeln!(
        s,
        "|{}|",
        headers.iter().map(|_| "---").collect::<Vec<_>>().join("|")
    );
    for r in rows {
        let _ = writeln!(
            s,
            "| {} |",
            r.iter()
                .map(|c| c.replace('|', "\\|"))
                .collect::<Vec<_>>()
                .join(" | ")
        );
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

/// The rows of each (partitioner, W), in that order.
fn by_layout<'a>(rows: &[&'a Row]) -> Vec<((String, usize), Vec<&'a Row>)> {
    distinct(rows.iter().map(|r| (r.partitioner.clone(), r.workgroup)))
        .into_iter()
        .map(|(p, w)| {
            let v = rows
                .iter()
                .copied()
                .filter(|r| r.partitioner == p && r.workgroup == w)
                .collect();
            ((p, w), v)
        })
        .collect()
}

/// Resolutions of some rows, smallest first.
fn resolutions(rows: &[&Row]) -> Vec<(u32, u32)> {
    let mut v = distinct(
        rows.iter()
            .map(|r| (r.width as u64 * r.height as u64, r.width, r.height)),
    );
    v.sort();
    v.into_iter().map(|(_, w, h)| (w, h)).collect()
}

fn embed(s: &mut String, charts: &[ChartFile], prefix: &str) {
    for c in charts.iter().filter(|c| c.stem.starts_with(prefix)) {
        let _ = writeln!(
            s,
            "![{}]({}.png)\n\n([SVG]({}.svg))\n",
            c.title, c.stem, c.stem
        );
    }
}

/// The whole report.
pub fn render(
    spec: &Spec,
    rows: &[Row],
    snaps: &[SnapshotRow],
    charts: &[ChartFile],
    quick: bool,
) -> String {
    let a = Analysis::new(spec, rows, snaps, quick);
    let mut s = sections::header(&a, charts);
    let body = match spec.report.as_str() {
        "paper-tables" => paper_tables::paper_report(&a, charts),
        "partitioners" => partitioners::partitioner_report(&a, charts),
        "convergence" => convergence::convergence_report(&a, charts),
        "stability" => stability::stability_report(&a, charts),
        _ => {
            let mut b = String::from("## Charts\n\n");
            embed(&mut b, charts, "");
            b
        }
    };
    s.push_str(&body);
    s.push_str(&sections::failed_section(&a));
    s.push_str(&sections::all_runs_section(&a));
    numbers::resolve(&s)
}

/// A named numeric column of a row.
type Metric = (&'static str, fn(&Row) -> Option<f64>);

fn ladder_backends(rows: &[&Row]) -> Vec<String> {
    let mut b = distinct(rows.iter().map(|r| r.backend_used.clone()));
    b.sort_by_key(|x| if x == "opencl" { 0 } else { 1 });
    b
}

/// The gather that ran, and the one asked for where they differ (the CPU backend's kd-tree
/// answers every `--gather`), so a report never names a rung that did not run.
pub(super) fn gather_ran(r: &Row) -> String {
    if r.gather_used.is_empty() || r.gather_used == r.gather {
        r.gather.clone()
    } else {
        format!("{} (asked {})", r.gather_used, r.gather)
    }
}

/// Backends whose gather reads the workgroup layout in these rows (the OpenCL layout rungs;
/// never the CPU's kd-tree): only their gather times can show what a layout does. Rows written
/// before `gather_used` existed count as layout rows when they ran on OpenCL.
fn layout_backends(rows: &[&Row]) -> Vec<String> {
    let uses_layout = |r: &Row| {
        let g = if r.gather_used.is_empty() && r.backend_used == "opencl" {
            r.gather.as_str()
        } else {
            r.gather_used.as_str()
        };
        crate::gather_method::GatherMethod::parse(g).is_ok_and(|g| g.needs_layout())
    };
    let with: Vec<&Row> = rows.iter().copied().filter(|r| uses_layout(r)).collect();
    ladder_backends(&with)
}

/// Draws every chart of the spec's report kind.
pub fn draw_charts(
    dir: &Path,
    spec: &Spec,
    rows: &[Row],
    snaps: &[SnapshotRow],
    quick: bool,
) -> anyhow::Result<Vec<ChartFile>> {
    let a = Analysis::new(spec, rows, snaps, quick);
    let charts = match spec.report.as_str() {
        "paper-tables" => paper_charts(&a),
        "partitioners" => partitioner_charts(&a),
        "convergence" => convergence_charts(&a),
        "stability" => stability_charts(&a),
        _ => generic_charts(&a),
    };
    let mut out = Vec::new();
    for c in &charts {
        if let Some(f) = super::charts::draw(dir, c)? {
            out.push(f);
        }
    }
    Ok(out)
}
