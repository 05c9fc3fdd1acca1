//! The sections every report shares: the header (commit, machine, spec and its axes), the
//! failed runs and the table of all runs.

use super::*;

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

pub(super) fn header(a: &Analysis, charts: &[ChartFile]) -> String {
    let mut s = String::new();
    let name = a.spec.name();
    let _ = writeln!(s, "# Experiment `{name}` ({} report)\n", a.spec.report);
    if !a.spec.description.trim().is_empty() {
        let _ = writeln!(s, "{}\n", a.spec.description.trim());
    }
    let versions = distinct(a.rows.iter().map(|r| r.version.clone()));
    let devices = distinct(
        a.rows
            .iter()
            .filter(|r| r.ok())
            .map(|r| format!("{}: {}", r.backend_used, r.device)),
    );
    let ok = a.rows.iter().filter(|r| r.ok()).count();
    let _ = writeln!(
        s,
        "- **Commit**: runs produced by {}; report written by {}",
        if versions.is_empty() {
            "—".into()
        } else {
            versions.join(", ")
        },
        crate::stats::version_string()
    );
    let _ = writeln!(
        s,
        "- **Devices**: {}",
        if devices.is_empty() {
            "none succeeded".into()
        } else {
            devices.join("; ")
        }
    );
    let _ = writeln!(
        s,
        "- **Host**: {} logical CPUs",
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    );
    let _ = writeln!(
        s,
        "- **Form**: {}",
        if a.quick {
            "quick (`--quick`: the spec's [quick] overrides; not comparable with the paper's sizes)"
        } else {
            "full"
        }
    );
    let _ = writeln!(
        s,
        "- **Runs**: {} ({} ok, {} failed), {} charts",
        a.rows.len(),
        ok,
        a.rows.len() - ok,
        charts.len()
    );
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
        let _ = writeln!(
            s,
            "  - `{}`{}: {}",
            g.label,
            if g.description.is_empty() {
                String::new()
            } else {
                format!(" ({})", g.description)
            },
            axes_line(g)
        );
    }
    s.push('\n');
    s
}

pub(super) fn failed_section(a: &Analysis) -> String {
    let failed: Vec<&Row> = a.rows.iter().filter(|r| !r.ok()).collect();
    if failed.is_empty() {
        return String::new();
    }
    let mut by_err: BTreeMap<String, Vec<&Row>> = BTreeMap::new();
    for r in &failed {
        by_err
            .entry(r.error.chars().take(300).collect())
            .or_default()
            .push(r);
    }
    let rows: Vec<Vec<String>> = by_err
        .iter()
        .map(|(e, v)| {
            vec![
                v.len().to_string(),
                distinct(v.iter().map(|r| r.backend.clone())).join(", "),
                distinct(v.iter().map(|r| r.groups.clone())).join(", "),
                e.clone(),
            ]
        })
        .collect();
    format!(
        "## Failed runs\n\nA failed run is recorded with its error and the sweep goes on.\n\n{}\n",
        table(&["runs", "backend", "groups", "error"], &rows)
    )
}

pub(super) fn all_runs_section(a: &Analysis) -> String {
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
                if r.backend_used.is_empty() {
                    r.backend.clone()
                } else {
                    r.backend_used.clone()
                },
                super::gather_ran(r),
                r.distance.clone(),
                r.partitioner.clone(),
                r.workgroup.to_string(),
                r.grid_divisions.to_string(),
                n(Some(r.alpha as f64)),
                r.seed.to_string(),
                pct(r.filler_ratio),
                n(r.build_ms),
                n(r.eye_ms),
                n(r.photon_ms),
                n(r.sort_ms),
                n(r.gather_ms),
                n(r.wall_s),
                n(r.rmse),
            ]
        })
        .collect();
    let more = if a.rows.len() > 500 {
        format!("\n({} more rows in results.csv)\n", a.rows.len() - 500)
    } else {
        String::new()
    };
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
