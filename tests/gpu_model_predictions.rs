//! Experiments write the GPU model's predictions in long form: DIR/predictions.csv holds one
//! row per run × shipped profile, counted on the run's layout (its real hitpoints are the run's
//! hitpoints), and the partitioners report shows them with one chart per profile.

mod common;

use std::collections::{HashMap, HashSet};

#[test]
fn every_run_gets_one_prediction_per_profile() {
    let dir = common::temp_dir("predictions");
    let spec = dir.join("spec.toml");
    std::fs::write(
        &spec,
        r#"name = "predictions"
report = "partitioners"
scenes = ["cornell"]
resolutions = ["40x35"]
photons = [3000]
iterations = [1]
backends = ["cpu"]
gathers = ["grid"]
partitioners = ["hilbert", "bisection"]
workgroups = [32, 64]
grid_divisions = [16]
"#,
    )
    .unwrap();
    let out = dir.join("out");
    let o = common::run(&[
        "experiment",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let mut results = csv::Reader::from_path(out.join("results.csv")).unwrap();
    let heads = results.headers().unwrap().clone();
    let col = |n: &str| heads.iter().position(|h| h == n).unwrap();
    let (k, hp) = (col("key"), col("hitpoints"));
    let runs: HashMap<String, u64> = results
        .records()
        .map(|r| {
            let r = r.unwrap();
            (r[k].to_string(), r[hp].parse().unwrap())
        })
        .collect();
    assert_eq!(runs.len(), 4);
    let profiles: HashSet<String> =
        std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/profiles"))
            .unwrap()
            .filter_map(|e| {
                let p = e.unwrap().path();
                (p.extension()? == "toml")
                    .then(|| p.file_stem().unwrap().to_string_lossy().into_owned())
            })
            .collect();
    let mut preds = csv::Reader::from_path(out.join("predictions.csv")).unwrap();
    let ph = preds.headers().unwrap().clone();
    let pc = |n: &str| ph.iter().position(|h| h == n).unwrap();
    let (pk, pp, pr, real, ms) = (
        pc("key"),
        pc("profile"),
        pc("rung"),
        pc("real"),
        pc("predicted_ms"),
    );
    let mut seen = HashSet::new();
    for r in preds.records() {
        let r = r.unwrap();
        assert_eq!(&r[pr], "grid");
        assert_eq!(r[real].parse::<u64>().unwrap(), runs[&r[pk]], "{r:?}");
        assert!(r[ms].parse::<f64>().unwrap() > 0.0, "{r:?}");
        assert!(
            seen.insert((r[pk].to_string(), r[pp].to_string())),
            "duplicate {r:?}"
        );
    }
    assert_eq!(seen.len(), runs.len() * profiles.len());
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("What the layouts cost on a GPU"));
    for p in &profiles {
        assert!(
            out.join(format!("partitioners_model_{p}.png")).exists(),
            "{p}"
        );
    }
}
