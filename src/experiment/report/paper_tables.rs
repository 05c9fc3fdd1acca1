//! The paper-tables report: Tables 1–4 of the paper beside ours, with ratios, and their charts.

use super::*;

pub(super) fn stage(
    rows: &[&Row],
    backend: &str,
    w: u32,
    h: u32,
    pick: fn(&Row) -> Option<f64>,
) -> Option<f64> {
    let v: Vec<&Row> = rows
        .iter()
        .copied()
        .filter(|r| r.backend_used == backend && r.width == w && r.height == h)
        .collect();
    med_of(&v, pick)
}

pub(super) const STAGES: [Metric; 4] = [
    ("ray tracing", |r| r.eye_ms),
    ("photon tracing", |r| r.photon_ms),
    ("hitpoint illumination", |r| r.gather_ms),
    ("synthesis", |r| r.synthesis_ms),
];

fn backend_note(a: &Analysis, label: &str, backend: &str) -> String {
    let failed: Vec<&Row> = a
        .all_in(label)
        .into_iter()
        .filter(|r| !r.ok() && r.backend == backend)
        .collect();
    if failed.is_empty() {
        String::new()
    } else {
        format!(
            "\n*{} {backend} run(s) of `{label}` failed: {}*\n\n",
            failed.len(),
            failed[0].error.chars().take(200).collect::<String>()
        )
    }
}

fn paper_stage_table(
    a: &Analysis,
    label: &str,
    paper_rows: &[(&str, f64, f64); 4],
    paper_res: (u32, u32),
    title: &str,
) -> String {
    let rows = a.ok_in(label);
    let mut s = String::new();
    let all = a.all_in(label);
    let sizes = resolutions(&all);
    let (w, h) = sizes
        .iter()
        .copied()
        .find(|&r| r == paper_res)
        .or_else(|| sizes.last().copied())
        .unwrap_or(paper_res);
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
        t.push(vec![
            name.to_string(),
            n(Some(*pg)),
            n(og),
            ratio(og, Some(*pg)),
            n(Some(*pc)),
            n(oc),
            ratio(oc, Some(*pc)),
        ]);
    }
    let sort_g = stage(&rows, "opencl", w, h, |r| r.sort_ms);
    let sort_c = stage(&rows, "cpu", w, h, |r| r.sort_ms);
    t.push(vec![
        "(photon sort / kd-tree build; not in the paper's table)".into(),
        "—".into(),
        n(sort_g),
        "—".into(),
        "—".into(),
        n(sort_c),
        "—".into(),
    ]);
    s.push_str(&table(
        &[
            "block",
            "paper GPU (ms)",
            "ours OpenCL (ms)",
            "ratio",
            "paper CPU (ms)",
            "ours CPU (ms)",
            "ratio",
        ],
        &t,
    ));
    s.push_str(&backend_note(a, label, "opencl"));
    s.push_str(&backend_note(a, label, "cpu"));
    s.push('\n');
    s
}

pub(super) fn gather_of(
    rows: &[&Row],
    backend: &str,
    gather: &str,
    distance: Option<&str>,
    partitioner: Option<&str>,
    size: Option<(u32, u32)>,
) -> Option<f64> {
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

pub(super) fn paper_report(a: &Analysis, charts: &[ChartFile]) -> String {
    let mut s = String::from("## The paper's tables on our machine\n\n");
    s.push_str("The paper's figures are hard-coded from its Tables 1–4 (docs/paper.md) and labelled *paper*; ours come from this sweep. Note: the CPU backend always gathers with its kd-tree, so on the CPU the gather variant does not change the work — the ladder is an OpenCL measurement, and CPU rows there show the kd-tree for scale.\n\n");
    if a.has_group("table1") {
        s.push_str(&paper_stage_table(
            a,
            "table1",
            &paper::TABLE1,
            (320, 280),
            "Table 1 — per-stage times, 320×280, 100k photons",
        ));
    }
    if a.has_group("table2") {
        s.push_str(&paper_stage_table(
            a,
            "table2",
            &paper::TABLE2,
            (1280, 1080),
            "Table 2 — per-stage times, 1280×1080, 100k photons",
        ));
    }
    embed(&mut s, charts, "paper_stages");
    if a.has_group("table3") {
        let rows = a.ok_in("table3");
        let sizes = resolutions(&a.all_in("table3"));
        let (small, large) = (
            sizes.first().copied(),
            if sizes.len() > 1 {
                sizes.last().copied()
            } else {
                None
            },
        );
        let _ = writeln!(
            s,
            "### Table 3 — the gather ladder (median gather ms per iteration)\n"
        );
        let _ = writeln!(
            s,
            "Paper columns at 320×280 and 1920×1080; ours at {} and {}. Ratio = ours / paper.\n",
            small.map_or("—".into(), |(w, h)| format!("{w}×{h}")),
            large.map_or("—".into(), |(w, h)| format!("{w}×{h}"))
        );
        for b in ladder_backends(&rows) {
            if b == "cpu" {
                let kd = |sz: Option<(u32, u32)>| {
                    sz.and_then(|(w, h)| {
                        med_of(
                            &rows
                                .iter()
                                .copied()
                                .filter(|r| {
                                    r.backend_used == "cpu" && r.width == w && r.height == h
                                })
                                .collect::<Vec<_>>(),
                            |r| r.gather_ms,
                        )
                    })
                };
                let _ = writeln!(s, "**Backend `cpu`**: the kd-tree gather (the variant does not apply): {} ms at the small size, {} ms at the large size; the paper's CPU kd-tree took 1593 ms at 320×280 (Table 1) and 23957 ms at 1280×1080 (Table 2).\n", n(kd(small)), n(kd(large)));
                continue;
            }
            let mut t = Vec::new();
            for (name, g, d, p1, p2) in paper::TABLE3 {
                let o1 = small.and_then(|sz| gather_of(&rows, &b, g, Some(d), None, Some(sz)));
                let o2 = large.and_then(|sz| gather_of(&rows, &b, g, Some(d), None, Some(sz)));
                t.push(vec![
                    format!("{name} (`{g}`, {d})"),
                    n(Some(p1)),
                    n(o1),
                    ratio(o1, Some(p1)),
                    n(Some(p2)),
                    n(o2),
                    ratio(o2, Some(p2)),
                ]);
            }
            let first = |sz: Option<(u32, u32)>| {
                sz.and_then(|sz| gather_of(&rows, &b, "naive", Some("builtin"), None, Some(sz)))
            };
            let last = |sz: Option<(u32, u32)>| {
                sz.and_then(|sz| {
                    gather_of(
                        &rows,
                        &b,
                        "hitpoint-sorted-local",
                        Some("manual"),
                        None,
                        Some(sz),
                    )
                })
            };
            let sp = |x: Option<f64>, y: Option<f64>| match (x, y) {
                (Some(x), Some(y)) if y > 0.0 => format!("{:.1}×", x / y),
                _ => "—".into(),
            };
            t.push(vec![
                "speed-up naive → manual distance".into(),
                "16.3×".into(),
                sp(first(small), last(small)),
                String::new(),
                "19.9×".into(),
                sp(first(large), last(large)),
                String::new(),
            ]);
            let _ = writeln!(
                s,
                "**Backend `{b}`**{}\n",
                if b == "cpu" {
                    " (kd-tree gather whatever the variant)"
                } else {
                    ""
                }
            );
            s.push_str(&table(
                &[
                    "variant",
                    "paper 320×280 (ms)",
                    "ours small (ms)",
                    "ratio",
                    "paper 1920×1080 (ms)",
                    "ours large (ms)",
                    "ratio",
                ],
                &t,
            ));
            s.push('\n');
        }
        s.push_str(&backend_note(a, "table3", "opencl"));
    }
    embed(&mut s, charts, "paper_ladder");
    if a.has_group("table4") {
        let rows = a.ok_in("table4");
        let sizes = resolutions(&a.all_in("table4"));
        let (small, large) = (
            sizes.first().copied(),
            if sizes.len() > 1 {
                sizes.last().copied()
            } else {
                None
            },
        );
        let _ = writeln!(
            s,
            "### Table 4 — with the k-means layout's fillers (median gather ms per iteration)\n"
        );
        for b in ladder_backends(&rows) {
            let mut t = Vec::new();
            for (name, g, p1, p2) in paper::TABLE4 {
                let o1 = small.and_then(|sz| {
                    gather_of(&rows, &b, g, Some("manual"), Some("kmeans"), Some(sz))
                });
                let o2 = large.and_then(|sz| {
                    gather_of(&rows, &b, g, Some("manual"), Some("kmeans"), Some(sz))
                });
                t.push(vec![
                    format!("{name} (`{g}`, kmeans)"),
                    n(Some(p1)),
                    n(o1),
                    ratio(o1, Some(p1)),
                    n(Some(p2)),
                    n(o2),
                    ratio(o2, Some(p2)),
                ]);
            }
            // Our extensions: other gathers and partitioners in the group.
            let extra = distinct(
                rows.iter()
                    .filter(|r| {
                        r.backend_used == b
                            && !(r.partitioner == "kmeans"
                                && (r.gather == "grid" || r.gather == "hitpoint-sorted-local"))
                    })
                    .map(|r| (r.gather.clone(), r.partitioner.clone())),
            );
            for (g, p) in extra {
                let o1 = small.and_then(|sz| gather_of(&rows, &b, &g, None, Some(&p), Some(sz)));
                let o2 = large.and_then(|sz| gather_of(&rows, &b, &g, None, Some(&p), Some(sz)));
                t.push(vec![
                    format!("ours only: `{g}`, {p}"),
                    "—".into(),
                    n(o1),
                    "—".into(),
                    "—".into(),
                    n(o2),
                    "—".into(),
                ]);
            }
            let fill = |sz: Option<(u32, u32)>| {
                sz.and_then(|(w, h)| {
                    med_of(
                        &rows
                            .iter()
                            .copied()
                            .filter(|r| r.partitioner == "kmeans" && r.width == w && r.height == h)
                            .collect::<Vec<_>>(),
                        |r| r.filler_ratio,
                    )
                })
            };
            t.push(vec![
                "k-means filler share".into(),
                "—".into(),
                pct(fill(small)),
                String::new(),
                pct(Some(paper::KMEANS_FILLER_1080P)),
                pct(fill(large)),
                String::new(),
            ]);
            let _ = writeln!(s, "**Backend `{b}`**\n");
            s.push_str(&table(
                &[
                    "variant",
                    "paper 320×280 (ms)",
                    "ours small (ms)",
                    "ratio",
                    "paper 1920×1080 (ms)",
                    "ours large (ms)",
                    "ratio",
                ],
                &t,
            ));
            s.push('\n');
        }
        s.push_str(&backend_note(a, "table4", "opencl"));
    }
    s.push_str(&super::paper_beyond::beyond_the_paper(a));
    s.push_str(&super::paper_model::model_vs_paper(a));
    s
}
