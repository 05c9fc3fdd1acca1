//! bench-gather's in-radius limit (src/bench/limit.rs): naive's rate is timed on a subset of the
//! state, before the first round of rungs and after each, every sample kept; the limit is the
//! ideal pairs at the median rate, and each timed gather's paired ratio is to the limit of its
//! own round; the probe leaves the backend free for the next rung's freeze.
#![cfg(feature = "opencl")]

mod common;

use ppmlab::backend::Backend;
use ppmlab::bench::limit::RateProbe;
use ppmlab::cl::OpenClBackend;
use ppmlab::gather_method::GatherMethod;
use ppmlab::settings::RenderSettings;
use ppmlab_clustering::Registry;

#[test]
fn the_probe_times_naive_on_a_subset_and_leaves_the_backend_free() {
    if !common::opencl() {
        return;
    }
    let (scene, s, layout, state) = common::counter_frozen();
    let s = RenderSettings {
        gather: GatherMethod::GridThread,
        ..s
    };
    let registry = Registry::with_builtins();
    let hitpoints = &state.hitpoints;
    let keep = 1000;
    let mut probe = RateProbe::new(&scene, &s, &registry, &state, keep).unwrap();
    assert!(probe.rate().is_none(), "no rate before any sample");
    let mut b = OpenClBackend::new(scene.clone(), &s).unwrap();
    probe.sample(&mut b).unwrap();
    probe.sample(&mut b).unwrap();
    let r = probe.rate().unwrap();
    println!(
        "{} hitpoints, every {}th: {:?}",
        hitpoints.len(),
        r.subset,
        r.samples_per_s
    );
    assert_eq!(r.subset, hitpoints.len() / keep);
    assert_eq!(r.samples_per_s.len(), 2, "one gather per sample");
    assert!(
        r.samples_per_s.iter().all(|&x| x.is_finite() && x > 0.0),
        "{r:?}"
    );
    let lo = r
        .samples_per_s
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    let hi = r.samples_per_s.iter().copied().fold(0.0, f64::max);
    assert!(lo <= r.median_per_s && r.median_per_s <= hi, "{r:?}");
    // The next rung freezes the full state on the same backend and gathers what a fresh one does.
    b.set_gather(GatherMethod::GridThread);
    b.freeze(&state, &layout).unwrap();
    let after = b.frozen_result().unwrap();
    let mut fresh = OpenClBackend::new(scene.clone(), &s).unwrap();
    fresh.freeze(&state, &layout).unwrap();
    let want = fresh.frozen_result().unwrap();
    assert!(
        common::same_gather(&after, &want),
        "the probe changed the next rung's gather"
    );
}

#[test]
fn the_bench_reports_the_limit_at_the_median_rate() {
    if !common::opencl() {
        return;
    }
    let d = common::temp_dir("limit-rate");
    let out = d.join("bench");
    let o = common::run(&[
        "bench-gather",
        "--sizes",
        "160x140",
        "--variants",
        "grid-packet",
        "--no-cpu",
        "--samples",
        "2",
        "--states",
        "0,2",
        "--photons",
        "20000",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("bench.json")).unwrap()).unwrap();
    let size = &json["sizes"][0];
    let n = size["hitpoints"].as_f64().unwrap();
    let states = size["states"].as_array().unwrap();
    assert_eq!(states.len(), 2);
    for st in states {
        let rate = &st["naive_rate"];
        let samples = rate["samples_per_s"].as_array().unwrap();
        // Two rounds (--samples 2): one sample before them and one after each.
        assert_eq!(samples.len(), 3, "{rate}");
        let samples: Vec<f64> = samples.iter().map(|x| x.as_f64().unwrap()).collect();
        let median = rate["median_per_s"].as_f64().unwrap();
        let ideal = st["ideal_per_hitpoint"].as_f64().unwrap();
        let limit = st["limit_ms"].as_f64().unwrap();
        let want = ideal * n / median * 1e3;
        assert!(
            (limit - want).abs() <= 1e-9 * want,
            "limit {limit} ms, ideal pairs at the median {want}"
        );
        // Gather r is paired with the mean rate of samples r and r + 1.
        let rung = &st["rungs"][0];
        let series = rung["series_ms"].as_array().unwrap();
        let ratios = rung["limit_ratios"].as_array().unwrap();
        assert_eq!(series.len(), 2, "{rung}");
        assert_eq!(ratios.len(), 2, "{rung}");
        for (r, (ms, got)) in series.iter().zip(ratios).enumerate() {
            let limit_r = ideal * n / (0.5 * (samples[r] + samples[r + 1])) * 1e3;
            let want = ms.as_f64().unwrap() / limit_r;
            let got = got.as_f64().unwrap();
            assert!(
                (got - want).abs() <= 1e-9 * want,
                "round {r}: {got} against {want}"
            );
        }
    }
    // The memory floor streams the whole state, though the last freeze was the probe's subset
    // (22 400 hitpoints, every 2nd kept; no grid-thread or grid-adaptive ran, so no pair floor
    // re-froze it).
    assert_eq!(size["memory_floor_slots"], size["slots"], "{size}");
    let md = std::fs::read_to_string(out.join("bench.md")).unwrap();
    assert!(
        md.contains("naive at ")
            && md.contains("gathers of every")
            && md.contains("paired by round"),
        "{md}"
    );
    let _ = std::fs::remove_dir_all(&d);
}
