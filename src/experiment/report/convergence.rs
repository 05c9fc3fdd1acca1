//! The convergence report: error against time and iterations, time to a target, fitted slopes against theory.

use super::*;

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
    (sxx > 0.0).then(|| {
        x.iter()
            .zip(y)
            .map(|(a, b)| (a - mx) * (b - my))
            .sum::<f64>()
            / sxx
    })
}

/// The parameters that vary among `rows`, as a label per row.
fn labels(rows: &[&Row]) -> Vec<String> {
    type Field = (&'static str, fn(&Row) -> String);
    let fields: [Field; 9] = [
        ("", |r| r.backend_used.clone()),
        ("", super::gather_ran),
        ("", |r| r.partitioner.clone()),
        ("W=", |r| r.workgroup.to_string()),
        ("n=", |r| r.grid_divisions.to_string()),
        ("α=", |r| format!("{}", r.alpha)),
        ("seed ", |r| r.seed.to_string()),
        ("", |r| r.scene.clone()),
        ("", |r| format!("{}×{}", r.width, r.height)),
    ];
    let varying: Vec<usize> = (0..fields.len())
        .filter(|&i| distinct(rows.iter().map(|r| fields[i].1(r))).len() > 1)
        .collect();
    rows.iter()
        .map(|r| {
            let v: Vec<String> = varying
                .iter()
                .map(|&i| format!("{}{}", fields[i].0, fields[i].1(r)))
                .collect();
            if v.is_empty() {
                format!("{} {} α={}", super::gather_ran(r), r.partitioner, r.alpha)
            } else {
                v.join(" ")
            }
        })
        .collect()
}

/// The error a convergence study follows: the RMSE with the reference's own noise removed where
/// the reference's variance is known (results of older versions: the raw RMSE).
pub fn study_error(x: &SnapshotRow) -> f64 {
    x.corrected_rmse.unwrap_or(x.rmse)
}

/// Time (s) and iterations at which the study error ([`study_error`]) first reaches `target` (log–log interpolation
/// between checkpoints), or None.
pub fn time_to_reach(snaps: &[&SnapshotRow], target: f64) -> Option<(f64, f64)> {
    for (i, s) in snaps.iter().enumerate() {
        if study_error(s) <= target {
            if i == 0 {
                return Some((s.time_s, s.iteration as f64));
            }
            let p = snaps[i - 1];
            let (e0, e1) = (study_error(p).max(1e-30), study_error(s).max(1e-30));
            let t = (target.ln() - e0.ln()) / (e1.ln() - e0.ln());
            let lerp = |a: f64, b: f64| {
                (a.max(1e-12).ln() + t * (b.max(1e-12).ln() - a.max(1e-12).ln())).exp()
            };
            return Some((
                lerp(p.time_s, s.time_s),
                lerp(p.iteration as f64, s.iteration as f64),
            ));
        }
    }
    None
}

fn conv_target(a: &Analysis) -> f64 {
    a.spec.target_rmse(a.quick).unwrap_or_else(|| {
        // The worst final RMSE: every method reaches it.
        a.rows
            .iter()
            .filter(|r| r.ok())
            .filter_map(|r| r.corrected_rmse.or(r.rmse))
            .fold(0.0, f64::max)
    })
}

pub(super) fn convergence_report(a: &Analysis, charts: &[ChartFile]) -> String {
    let mut s = String::from("## Speed against accuracy\n\n");
    let target = conv_target(a);
    let spp = distinct(a.rows.iter().map(|r| r.reference_spp))
        .iter()
        .map(|x| x.to_string())
        .collect::<Vec<_>>()
        .join(", ");
    let _ = writeln!(s, "Error is measured against a path-traced reference ({spp} spp, `reference::render`, cached as reference_<scene>_<w>x<h>.exr) at every checkpoint (snapshot EXRs written by the render). Time at a checkpoint = eye pass + layout build + synthesis + the iterations so far (snapshot writing excluded). A path-traced reference is itself noisy — a caustic seen through glass comes from rare, bright paths, and one such sample in one pixel can hold most of an image's squared error — so the reference's per-pixel variance of the mean is kept beside it, and the study follows the **corrected RMSE** √max(MSE − mean reference variance, 0), an estimate of the error against the noise-free image (E[(a − R)²] = (a − μ)² + Var R). Time to target, slopes and charts use it; the raw RMSE and the reference's noise RMSE are in the table.\n");
    let _ = writeln!(s, "**Theory.** Knaus & Zwicker (2011, *Progressive Photon Mapping: A Probabilistic Approach*, ACM TOG 30(3)) show that with the radius schedule of PPM (r²ᵢ₊₁ = r²ᵢ·(i+α)/(i+1), the per-hitpoint form of the paper's eq. 2) the variance of the N-pass estimate falls as N^−α and its bias as N^−(1−α), so MSE = O(N^−α) + O(N^−2(1−α)) and **RMSE ∝ N^−min(α, 2(1−α))/2**: slope −0.25 for α = 0.5, −0.30 for α = 0.7, −0.10 for α = 0.9 (best α = 2/3, slope −1/3). Slopes are fitted by least squares on log RMSE against log iterations and against log time; this is an asymptotic rate, and a short run with a large initial radius is still bias-dominated, so measured slopes are expected to sit near 0 early.\n");
    let _ = writeln!(
        s,
        "Fixed RMSE for the time-to-reach column: **{}**{}.\n",
        n(Some(target)),
        if a.spec.target_rmse(a.quick).is_none() {
            " (the worst final RMSE of the sweep, so every method reaches it)"
        } else {
            " (from the spec)"
        }
    );
    for g in &a.groups {
        let rows = a.ok_in(&g.label);
        if rows.is_empty() {
            continue;
        }
        let names = labels(&rows);
        let _ = writeln!(
            s,
            "### `{}`{}\n",
            g.label,
            if g.description.is_empty() {
                String::new()
            } else {
                format!(" — {}", g.description)
            }
        );
        let mut t = Vec::new();
        for (r, name) in rows.iter().zip(&names) {
            let sn = a.snaps_of(&r.key);
            let reach = time_to_reach(&sn, target);
            let use_sn: Vec<&&SnapshotRow> = sn
                .iter()
                .filter(|x| x.iteration >= 2 && study_error(x) > 0.0)
                .collect();
            let li: Vec<f64> = use_sn.iter().map(|x| (x.iteration as f64).ln()).collect();
            let lt: Vec<f64> = use_sn.iter().map(|x| x.time_s.max(1e-9).ln()).collect();
            let le: Vec<f64> = use_sn.iter().map(|x| study_error(x).ln()).collect();
            t.push(vec![
                name.clone(),
                r.iterations_done.map_or("—".into(), |x| x.to_string()),
                n(r.rmse),
                n(r.reference_noise_rmse),
                n(r.corrected_rmse),
                n(r.relative_rmse),
                n(r.mean_relative_luminance_difference),
                n(r.wall_s),
                reach.map_or("not reached".into(), |x| n(Some(x.0))),
                reach.map_or("—".into(), |x| format!("{:.1}", x.1)),
                slope(&li, &le).map_or("—".into(), |x| format!("{x:.3}")),
                slope(&lt, &le).map_or("—".into(), |x| format!("{x:.3}")),
                format!("{:.3}", theoretical_slope(r.alpha as f64)),
            ]);
        }
        s.push_str(&table(
            &[
                "method",
                "iterations",
                "final RMSE",
                "reference noise RMSE",
                "corrected RMSE",
                "rel. RMSE",
                "mean rel. lum. diff",
                "wall s",
                "time to target (s)",
                "iterations to target",
                "slope vs log N",
                "slope vs log t",
                "theory slope",
            ],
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
        let mut c = Chart::new(
            &format!("convergence_{}_time", g.label),
            &format!("Corrected RMSE vs render time ({}; log–log)", g.label),
            "render time (s, log)",
            "corrected RMSE vs reference (radiance, log)",
        );
        c.log_x = true;
        c.log_y = true;
        let mut ci = Chart::new(
            &format!("convergence_{}_iterations", g.label),
            &format!("Corrected RMSE vs iterations ({}; thin lines = theoretical slope from the first checkpoint)", g.label),
            "iterations N (log)",
            "corrected RMSE vs reference (radiance, log)",
        );
        ci.log_x = true;
        ci.log_y = true;
        for (k, (r, name)) in rows.iter().zip(&names).enumerate() {
            let sn = a.snaps_of(&r.key);
            let col = COLOURS[k % COLOURS.len()];
            let m = MARKERS[k % MARKERS.len()];
            // Log axes: a checkpoint whose corrected error is 0 (below the reference's noise) is left out.
            let pos: Vec<&&SnapshotRow> = sn.iter().filter(|x| study_error(x) > 0.0).collect();
            c.series.push(Series::line(
                name,
                col,
                m,
                pos.iter().map(|x| (x.time_s, study_error(x))).collect(),
            ));
            ci.series.push(Series::line(
                name,
                col,
                m,
                pos.iter()
                    .map(|x| (x.iteration as f64, study_error(x)))
                    .collect(),
            ));
            if let (Some(first), Some(last)) = (pos.first(), pos.last()) {
                if last.iteration > first.iteration {
                    let sl = theoretical_slope(r.alpha as f64);
                    let e0 = study_error(first);
                    let y = |n: f64| e0 * (n / first.iteration as f64).powf(sl);
                    let mut th = Series::line(
                        "",
                        col,
                        Marker::None,
                        vec![
                            (first.iteration as f64, e0),
                            (last.iteration as f64, y(last.iteration as f64)),
                        ],
                    );
                    th.thin = true;
                    ci.series.push(th);
                }
            }
        }
        out.push(c);
        out.push(ci);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(backend: &str, gather: &str, used: &str) -> Row {
        Row {
            backend_used: backend.into(),
            gather: gather.into(),
            gather_used: used.into(),
            partitioner: "hilbert".into(),
            ..Row::default()
        }
    }

    #[test]
    fn labels_name_the_gather_that_ran() {
        let rows = [
            row("opencl", "naive", "naive"),
            row("cpu", "naive", "kd-tree"),
            row("cpu", "grid", ""),
        ];
        let refs: Vec<&Row> = rows.iter().collect();
        assert_eq!(
            labels(&refs),
            ["opencl naive", "cpu kd-tree (asked naive)", "cpu grid"]
        );
    }
}
