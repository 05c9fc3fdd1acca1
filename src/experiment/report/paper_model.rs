//! The paper-tables report's "Model vs paper" section: the GPU model's GT 750M predictions
//! beside the paper's published gather times.

use super::*;

/// "Model vs paper": the GPU model's predicted gather ms for the GT 750M profiles of every
/// Table 3–4 run (DIR/predictions.csv), beside the paper's published figures.
pub(super) fn model_vs_paper(a: &Analysis) -> String {
    let preds = crate::experiment::predict::read_predictions(&a.spec.dir);
    let profiles: Vec<String> = distinct(preds.iter().map(|p| p.profile.clone()))
        .into_iter()
        .filter(|p| p.starts_with("gt750m"))
        .collect();
    if profiles.is_empty() {
        return String::new();
    }
    let pred =
        |label: &str, g: &str, d: &str, part: Option<&str>, sz: Option<(u32, u32)>, prof: &str| {
            let (w, h) = sz?;
            let ms: Vec<f64> = a
                .ok_in(label)
                .into_iter()
                .filter(|r| {
                    r.gather == g
                        && r.distance == d
                        && part.is_none_or(|p| r.partitioner == p)
                        && r.width == w
                        && r.height == h
                })
                .flat_map(|r| {
                    preds
                        .iter()
                        .filter(move |x| x.key == r.key && x.profile == prof)
                        .map(|x| x.predicted_ms)
                })
                .collect();
            median(&ms)
        };
    let ends = |label: &str| {
        let sizes = resolutions(&a.all_in(label));
        let large = if sizes.len() > 1 {
            sizes.last().copied()
        } else {
            None
        };
        (sizes.first().copied(), large)
    };
    /// Variant, group, gather, distance, partitioner, paper small ms, paper large ms.
    type Entry<'a> = (String, &'a str, &'a str, &'a str, Option<&'a str>, f64, f64);
    let mut entries: Vec<Entry> = paper::TABLE3
        .iter()
        .map(|&(n, g, d, p1, p2)| (format!("{n} (`{g}`, {d})"), "table3", g, d, None, p1, p2))
        .collect();
    entries.extend(paper::TABLE4.iter().map(|&(n, g, p1, p2)| {
        (
            format!("{n} (`{g}`, kmeans)"),
            "table4",
            g,
            "manual",
            Some("kmeans"),
            p1,
            p2,
        )
    }));
    let mut headers = vec!["variant".to_string(), "paper 320×280 (ms)".into()];
    for p in &profiles {
        headers.push(format!("{p} small (ms)"));
        headers.push("ratio".into());
    }
    headers.push("paper 1920×1080 (ms)".into());
    for p in &profiles {
        headers.push(format!("{p} large (ms)"));
        headers.push("ratio".into());
    }
    let mut t = Vec::new();
    for (name, label, g, d, part, p1, p2) in &entries {
        let (small, large) = ends(label);
        let mut r = vec![name.clone(), n(Some(*p1))];
        for p in &profiles {
            let m = pred(label, g, d, *part, small, p);
            r.push(n(m));
            r.push(ratio(m, Some(*p1)));
        }
        r.push(n(Some(*p2)));
        for p in &profiles {
            let m = pred(label, g, d, *part, large, p);
            r.push(n(m));
            r.push(ratio(m, Some(*p2)));
        }
        t.push(r);
    }
    let mut s =
        String::from("## Model vs paper — the GPU model's GT 750M prediction of each run\n\n");
    s.push_str("Predicted gather ms of each Table 3–4 run's rung over its layout, on its last iteration's photons and radii (predictions.csv), for the shipped GT 750M profiles (their constants are the `ppmlab gpu-model --paper-check` fit), beside the paper's measurement; ratio = predicted / paper. Our scene and framing are not the paper's: see experiments/README.md, ### The GPU execution model.\n\n");
    let h: Vec<&str> = headers.iter().map(|x| x.as_str()).collect();
    s.push_str(&table(&h, &t));
    s.push('\n');
    s
}
