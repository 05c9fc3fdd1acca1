//! The stability report: spread over seeds, degradation of adversarial cases against the baseline.

use super::*;

pub(super) fn stability_report(a: &Analysis, charts: &[ChartFile]) -> String {
    let mut s = String::new();
    let all_failed = a.rows.iter().filter(|r| !r.ok()).count();
    let _ = writeln!(s, "## Where methods fail\n\n{} of {} runs failed (recorded with their error; the sweep did not stop). A crash would have left no row.\n", all_failed, a.rows.len());
    let baselines: Vec<String> = a.groups.iter().filter_map(|g| g.baseline.clone()).collect();
    for g in a
        .groups
        .iter()
        .filter(|g| g.baseline.is_none() && !baselines.contains(&g.label))
    {
        let rows = a.ok_in(&g.label);
        let seeds = distinct(rows.iter().map(|r| r.seed));
        if seeds.len() < 2 {
            continue;
        }
        let _ = writeln!(
            s,
            "### Seeds (`{}`): mean ± standard deviation over {} seeds\n",
            g.label,
            seeds.len()
        );
        let mut t = Vec::new();
        for (p, w, b) in distinct(
            rows.iter()
                .map(|r| (r.partitioner.clone(), r.workgroup, r.backend_used.clone())),
        ) {
            let v: Vec<&Row> = rows
                .iter()
                .copied()
                .filter(|r| r.partitioner == p && r.workgroup == w && r.backend_used == b)
                .collect();
            let ms = |pick: fn(&Row) -> Option<f64>, scale: f64| {
                mean_sd(
                    &v.iter()
                        .filter_map(|r| pick(r))
                        .map(|x| x * scale)
                        .collect::<Vec<_>>(),
                )
                .map_or("—".into(), |(m, sd)| {
                    format!(
                        "{} ± {} (CV {:.1} %)",
                        n(Some(m)),
                        n(Some(sd)),
                        if m != 0.0 { 100.0 * sd / m.abs() } else { 0.0 }
                    )
                })
            };
            t.push(vec![
                p,
                w.to_string(),
                b,
                v.len().to_string(),
                ms(|r| r.filler_ratio, 100.0),
                ms(|r| r.gather_ms, 1.0),
                ms(|r| r.build_ms, 1.0),
                ms(|r| r.predicted_tests_per_hitpoint, 1.0),
            ]);
        }
        s.push_str(&table(
            &[
                "partitioner",
                "W",
                "backend",
                "seeds",
                "fillers (%)",
                "gather ms",
                "build ms",
                "predicted tests/hp",
            ],
            &t,
        ));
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
            let _ = writeln!(
                s,
                "#### `{}` (baseline `{base_label}`)\n\n{}\n",
                g.label,
                if g.description.is_empty() {
                    String::new()
                } else {
                    g.description.clone()
                }
            );
            let mut t = Vec::new();
            // One line per configuration: the median run over seeds and repetitions (by gather time).
            let mut configs: BTreeMap<(String, usize, u32, String, String), Vec<&Row>> =
                BTreeMap::new();
            for r in &all {
                configs
                    .entry((
                        r.partitioner.clone(),
                        r.workgroup,
                        r.grid_divisions,
                        r.scene.clone(),
                        r.backend.clone(),
                    ))
                    .or_default()
                    .push(r);
            }
            let reps: Vec<&Row> = configs
                .values()
                .map(|v| {
                    if let Some(bad) = v.iter().find(|r| !r.ok()) {
                        return *bad;
                    }
                    let mut v = v.clone();
                    v.sort_by(|a, b| {
                        a.gather_ms
                            .unwrap_or(0.0)
                            .total_cmp(&b.gather_ms.unwrap_or(0.0))
                    });
                    v[v.len() / 2]
                })
                .collect();
            for r in &reps {
                let mut m: Vec<&Row> = base
                    .iter()
                    .copied()
                    .filter(|b| {
                        b.partitioner == r.partitioner
                            && b.workgroup == r.workgroup
                            && b.backend_used == r.backend_used
                    })
                    .collect();
                if m.is_empty() {
                    m = base
                        .iter()
                        .copied()
                        .filter(|b| b.partitioner == r.partitioner)
                        .collect();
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
                    summary.push(vec![
                        g.label.clone(),
                        r.partitioner.clone(),
                        "failed".into(),
                        r.error.chars().take(100).collect(),
                    ]);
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
                let cell = |v: (Option<f64>, Option<f64>), p: bool| {
                    format!(
                        "{} ({})",
                        if p { pct(v.0) } else { n(v.0) },
                        v.1.map_or("—".into(), |x| format!("{x:.2}×"))
                    )
                };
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
                let worst = [
                    ("fillers", fill.1),
                    ("gather ns/hp", gns.1),
                    ("build ms", build.1),
                    ("predicted tests/hp", pred.1),
                    ("cells/hp", cells.1),
                ]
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
                &[
                    "partitioner",
                    "W",
                    "n",
                    "scene",
                    "status",
                    "hitpoints",
                    "fillers (× base)",
                    "gather ns/hp (× base)",
                    "build ms (× base)",
                    "predicted tests/hp / cells/hp (× base)",
                ],
                &t,
            ));
            s.push('\n');
        }
        s.push_str("### What degraded most, per case\n\n");
        s.push_str(&table(
            &["case", "run", "worst metric", "× baseline"],
            &summary,
        ));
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
    if let Some(g) = a.groups.iter().find(|g| {
        g.baseline.is_none() && distinct(a.ok_in(&g.label).iter().map(|r| r.seed)).len() > 1
    }) {
        let rows = a.ok_in(&g.label);
        let layouts = by_layout(&rows);
        let cats: Vec<String> = layouts
            .iter()
            .map(|((p, w), _)| format!("{p} W={w}"))
            .collect();
        for (stem, title, ylab, pick, scale) in [
            (
                "stability_seeds_filler",
                "Filler share over seeds (mean ± sd; dots = seeds)",
                "filler slots (%)",
                (|r: &Row| r.filler_ratio) as fn(&Row) -> Option<f64>,
                100.0,
            ),
            (
                "stability_seeds_gather",
                "Gather time over seeds (mean ± sd; dots = seeds)",
                "median gather time per iteration (ms)",
                |r: &Row| r.gather_ms,
                1.0,
            ),
            (
                "stability_seeds_build",
                "Layout build time over seeds (mean ± sd; dots = seeds)",
                "build time (ms)",
                |r: &Row| r.build_ms,
                1.0,
            ),
        ] {
            let mut c = Chart::new(stem, title, "partitioner and workgroup size", ylab);
            c.x_categories = Some(cats.clone());
            let mut dots = Series::points(
                "single seed",
                plotters::style::RGBColor(150, 150, 150),
                Marker::OpenCircle,
                Vec::new(),
            );
            let mut means = Series::points("mean ± sd", COLOURS[0], Marker::Square, Vec::new());
            for (i, (_, layout_rows)) in layouts.iter().enumerate() {
                let v: Vec<f64> = layout_rows
                    .iter()
                    .filter_map(|r| pick(r))
                    .map(|x| x * scale)
                    .collect();
                for (j, x) in v.iter().enumerate() {
                    dots.points
                        .push((i as f64 - 0.2 + 0.4 * (j as f64 + 0.5) / v.len() as f64, *x));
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
        let mut c = Chart::new(
            "stability_cases",
            "Adversarial inputs: worst run per case against its baseline",
            "case",
            "ratio to baseline (log; > 1 = worse)",
        );
        c.log_y = true;
        c.x_categories = Some(cases.iter().map(|g| g.label.clone()).collect());
        let metrics: [Metric; 4] = [
            ("fillers", |r| r.filler_ratio),
            ("gather ns/hp", gather_ns_per_hp),
            ("build ms", |r| r.build_ms),
            ("predicted tests/hp", |r| r.predicted_tests_per_hitpoint),
        ];
        for (k, (name, pick)) in metrics.iter().enumerate() {
            let mut pts = Vec::new();
            for (i, g) in cases.iter().enumerate() {
                let base = a.ok_in(g.baseline.as_deref().unwrap_or(""));
                let worst = a
                    .ok_in(&g.label)
                    .iter()
                    .filter_map(|r| {
                        let mut m: Vec<&Row> = base
                            .iter()
                            .copied()
                            .filter(|b| {
                                b.partitioner == r.partitioner && b.workgroup == r.workgroup
                            })
                            .collect();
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
            c.series.push(Series::points(
                name,
                COLOURS[k % COLOURS.len()],
                MARKERS[k % MARKERS.len()],
                pts,
            ));
        }
        out.push(c);
    }
    out
}
