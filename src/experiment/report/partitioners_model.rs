//! The partitioners report's GPU-model part: predicted gather ms per profile (DIR/predictions.csv)
//! beside the measured, as a table and as filler-against-predicted charts.

use super::*;

/// One (partitioner, W, rung) of the GPU model's predictions (DIR/predictions.csv): median
/// filler share, median predicted gather ms per profile, median measured gather ms per backend.
struct ModelPoint {
    partitioner: String,
    w: usize,
    rung: String,
    filler: Option<f64>,
    predicted: BTreeMap<String, f64>,
    measured: BTreeMap<String, f64>,
}

fn model_points(a: &Analysis, label: &str) -> Vec<ModelPoint> {
    let preds = crate::experiment::predict::read_predictions(&a.spec.dir);
    let rows = a.ok_in(label);
    let backends = layout_backends(&rows);
    let mut out = Vec::new();
    for ((p, w), v) in by_layout(&rows) {
        let mine: Vec<_> = preds
            .iter()
            .filter(|x| v.iter().any(|r| r.key == x.key))
            .collect();
        for rung in distinct(mine.iter().map(|x| x.rung.clone())) {
            let mut predicted = BTreeMap::new();
            for prof in distinct(mine.iter().map(|x| x.profile.clone())) {
                let ms: Vec<f64> = mine
                    .iter()
                    .filter(|x| x.rung == rung && x.profile == prof)
                    .map(|x| x.predicted_ms)
                    .collect();
                if let Some(m) = median(&ms) {
                    predicted.insert(prof, m);
                }
            }
            let mut measured = BTreeMap::new();
            for b in &backends {
                let with: Vec<&Row> = v
                    .iter()
                    .copied()
                    .filter(|r| &r.backend_used == b && r.gather_used == rung)
                    .collect();
                if let Some(m) = med_of(&with, |r| r.gather_ms) {
                    measured.insert(b.clone(), m);
                }
            }
            out.push(ModelPoint {
                partitioner: p.clone(),
                w,
                rung,
                filler: med_of(&v, |r| r.filler_ratio),
                predicted,
                measured,
            });
        }
    }
    out
}

/// "What the layouts cost on a GPU": predicted gather ms per profile beside the measured.
pub(super) fn model_section(a: &Analysis) -> String {
    let mut s = String::new();
    for g in &a.groups {
        let pts = model_points(a, &g.label);
        let profiles = distinct(pts.iter().flat_map(|p| p.predicted.keys().cloned()));
        if profiles.is_empty() {
            continue;
        }
        let backends = distinct(pts.iter().flat_map(|p| p.measured.keys().cloned()));
        let _ = writeln!(
            s,
            "### What the layouts cost on a GPU (`{}`, GPU model)\n\nPredicted gather ms of the run's rung over its layout on the last iteration's photons and radii (`ppmlab_clustering::gpu_model`, counted exactly per warp, priced per profile; predictions.csv), medians over runs, beside the measured gather ms. The model's error against measurements is in experiments/README.md (### The GPU execution model).\n",
            g.label
        );
        let mut headers = vec![
            "partitioner".to_string(),
            "W".into(),
            "rung".into(),
            "fillers".into(),
        ];
        headers.extend(profiles.iter().map(|p| format!("{p} ms")));
        headers.extend(backends.iter().map(|b| format!("measured ms ({b})")));
        let t: Vec<Vec<String>> = pts
            .iter()
            .map(|p| {
                let mut r = vec![
                    p.partitioner.clone(),
                    p.w.to_string(),
                    p.rung.clone(),
                    pct(p.filler),
                ];
                r.extend(profiles.iter().map(|x| n(p.predicted.get(x).copied())));
                r.extend(backends.iter().map(|b| n(p.measured.get(b).copied())));
                r
            })
            .collect();
        let h: Vec<&str> = headers.iter().map(|x| x.as_str()).collect();
        s.push_str(&table(&h, &t));
        s.push('\n');
    }
    s
}

/// Filler share against predicted gather time, one chart per profile (and rung), named
/// partitioners_model_PROFILE[_RUNG] so they sit beside the measured filler-vs-gather charts.
pub(super) fn model_charts(
    a: &Analysis,
    label: &str,
    legend: &[(String, Marker, plotters::style::RGBColor)],
    colour: &dyn Fn(usize) -> plotters::style::RGBColor,
    marker: &dyn Fn(&str) -> Marker,
) -> Vec<Chart> {
    let pts = model_points(a, label);
    let rungs = distinct(pts.iter().map(|p| p.rung.clone()));
    let mut out = Vec::new();
    for rung in &rungs {
        for prof in distinct(pts.iter().flat_map(|p| p.predicted.keys().cloned())) {
            let name = if rungs.len() == 1 {
                format!("partitioners_model_{prof}")
            } else {
                format!("partitioners_model_{prof}_{rung}")
            };
            let mut c = Chart::new(
                &name,
                &format!("Filler share vs predicted `{rung}` gather time on {prof} (GPU model)"),
                "filler slots (% of workgroup slots)",
                "predicted gather time (ms, log)",
            );
            c.series = pts
                .iter()
                .filter(|p| &p.rung == rung)
                .filter_map(|p| {
                    let (x, y) = (p.filler? * 100.0, *p.predicted.get(&prof)?);
                    Some(Series::points(
                        "",
                        colour(p.w),
                        marker(&p.partitioner),
                        vec![(x, y)],
                    ))
                })
                .collect();
            c.log_y = true;
            c.legend_only = legend.to_vec();
            out.push(c);
        }
    }
    out
}
