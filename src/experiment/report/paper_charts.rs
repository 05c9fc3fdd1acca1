//! The paper-tables report's charts: Tables 1–4 of the paper beside ours, per backend.

use super::paper_tables::{gather_of, stage, STAGES};
use super::*;

/// Charts of the paper-tables report.
pub fn paper_charts(a: &Analysis) -> Vec<Chart> {
    let mut out = Vec::new();
    // Stages: paper GPU/CPU and ours per backend, per table.
    for (label, prow, pres) in [
        ("table1", &paper::TABLE1, (320u32, 280u32)),
        ("table2", &paper::TABLE2, (1280, 1080)),
    ] {
        if !a.has_group(label) {
            continue;
        }
        let rows = a.ok_in(label);
        let sizes = resolutions(&a.all_in(label));
        let (w, h) = sizes
            .iter()
            .copied()
            .find(|&r| r == pres)
            .or_else(|| sizes.last().copied())
            .unwrap_or(pres);
        let mut c = Chart::new(
            &format!("paper_stages_{label}"),
            &format!(
                "Per-stage time: ours at {w}×{h} vs the paper at {}×{}",
                pres.0, pres.1
            ),
            "pipeline block",
            "time (ms, log scale)",
        );
        c.log_y = true;
        c.x_categories = Some(vec![
            "ray tracing".into(),
            "photon tracing".into(),
            "gather".into(),
            "synthesis".into(),
        ]);
        let pts = |v: Vec<Option<f64>>| {
            v.into_iter()
                .enumerate()
                .filter_map(|(i, y)| y.map(|y| (i as f64, y)))
                .collect::<Vec<_>>()
        };
        let mut pg = Series::line(
            "paper GPU (GT 750M)",
            COLOURS[0],
            Marker::OpenCircle,
            pts(prow.iter().map(|r| Some(r.1)).collect()),
        );
        pg.thin = true;
        let mut pc = Series::line(
            "paper CPU (i7-4702MQ)",
            COLOURS[1],
            Marker::OpenSquare,
            pts(prow.iter().map(|r| Some(r.2)).collect()),
        );
        pc.thin = true;
        c.series.push(pg);
        c.series.push(pc);
        c.series.push(Series::line(
            "ours OpenCL",
            COLOURS[0],
            Marker::Circle,
            pts(STAGES
                .iter()
                .map(|st| stage(&rows, "opencl", w, h, st.1))
                .collect()),
        ));
        c.series.push(Series::line(
            "ours CPU",
            COLOURS[1],
            Marker::Square,
            pts(STAGES
                .iter()
                .map(|st| stage(&rows, "cpu", w, h, st.1))
                .collect()),
        ));
        out.push(c);
    }
    if a.has_group("table3") {
        let rows = a.ok_in("table3");
        let sizes = resolutions(&a.all_in("table3"));
        let mut c = Chart::new(
            "paper_ladder",
            "Gather ladder: median gather time per iteration",
            "gather variant (paper Table 3 rung)",
            "gather time (ms, log scale)",
        );
        c.log_y = true;
        c.x_categories = Some(vec![
            "naive".into(),
            "local".into(),
            "photon-sort".into(),
            "hp-sort".into(),
            "hp-sort+local".into(),
            "+manual dist".into(),
        ]);
        let mut p1 = Series::line(
            "paper 320×280",
            COLOURS[2],
            Marker::OpenCircle,
            paper::TABLE3
                .iter()
                .enumerate()
                .map(|(i, r)| (i as f64, r.3))
                .collect(),
        );
        p1.thin = true;
        let mut p2 = Series::line(
            "paper 1920×1080",
            COLOURS[3],
            Marker::Plus,
            paper::TABLE3
                .iter()
                .enumerate()
                .map(|(i, r)| (i as f64, r.4))
                .collect(),
        );
        p2.thin = true;
        c.series.push(p1);
        c.series.push(p2);
        let mut k = 0;
        for b in ladder_backends(&rows) {
            for &(w, h) in &sizes {
                let pts: Vec<(f64, f64)> = paper::TABLE3
                    .iter()
                    .enumerate()
                    .filter_map(|(i, r)| {
                        Some((
                            i as f64,
                            gather_of(&rows, &b, r.1, Some(r.2), None, Some((w, h)))?,
                        ))
                    })
                    .collect();
                if pts.is_empty() {
                    continue;
                }
                let what = if b == "cpu" {
                    format!("ours cpu kd-tree {w}×{h}")
                } else {
                    format!("ours {b} {w}×{h}")
                };
                c.series.push(Series::line(
                    &what,
                    COLOURS[(4 + k) % COLOURS.len()],
                    MARKERS[k % MARKERS.len()],
                    pts,
                ));
                k += 1;
            }
        }
        out.push(c);
    }
    out
}
