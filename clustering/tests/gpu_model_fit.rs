//! Fitting: the PoCL linear model's coefficients and a GPU profile's test cycles are recovered
//! from times the model itself produced with known values; rank correlation and errors of the
//! agreement summary on hand-checked pairs.

use ppmlab_clustering::gpu_model::fit::{agreement, fit_and_predict, fit_gpu, predict, FitPoint};
use ppmlab_clustering::gpu_model::{GatherMethod, GpuProfile, KernelVariant, Model, StateView};
use ppmlab_clustering::synthetic::{cornell_hitpoints, cornell_photons};
use ppmlab_clustering::{grids_from_sites, PartitionerConfig, Registry};
use std::path::PathBuf;

fn profile(name: &str) -> GpuProfile {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../profiles");
    GpuProfile::find(name, &[dir]).unwrap()
}

/// Every rung on two layouts of a small synthetic Cornell box, counted with `simd` lanes.
fn points(simd: usize, truth: &GpuProfile) -> Vec<FitPoint> {
    let sites = cornell_hitpoints(48, 42, 4.0);
    let photons = cornell_photons(5_000, 3);
    let grids = grids_from_sites(&sites, 16);
    let r2: Vec<f32> = sites.iter().map(|s| s.radius * s.radius).collect();
    let model = Model::new(StateView {
        sites: &sites,
        radius2: &r2,
        photons: &photons,
        grids: &grids,
    })
    .unwrap();
    let reg = Registry::with_builtins();
    let mut out = Vec::new();
    for part in ["object", "hilbert"] {
        let p = reg
            .build(
                part,
                &PartitionerConfig {
                    workgroup: 32,
                    ..Default::default()
                },
            )
            .unwrap();
        let layout = p.partition(&sites).unwrap();
        // The model counts launches of one work-item per hitpoint slot: scatter (photon-driven)
        // and grid-packet (packets of slots) are not modelled.
        for rung in GatherMethod::ALL.into_iter().filter(|g| g.gpu_modelled()) {
            let counters = model.count(rung, &layout, simd).unwrap();
            let mut pt = FitPoint {
                label: format!("{part} {rung}"),
                counters,
                rung,
                manual: part == "hilbert",
                kernels: KernelVariant::Ours,
                measured_ms: 0.0,
            };
            pt.measured_ms = predict(truth, &pt).unwrap();
            out.push(pt);
        }
    }
    out
}

#[test]
fn the_cpu_coefficients_are_recovered() {
    let truth = profile("pocl");
    let pts = points(truth.compute.simd_width as usize, &truth);
    let mut start = truth.clone();
    start.cpu = Some(ppmlab_clustering::gpu_model::profile::CpuCoefficients {
        vector_step: 1.0,
        scalar_trip: 1.0,
        outer_step: 1.0,
        barrier_item: 1.0,
        slot: 1.0,
    });
    let fit: Vec<bool> = (0..pts.len()).map(|i| i % 2 == 0).collect();
    let v = fit_and_predict(&start, &[], &pts, &fit).unwrap();
    let worst = pts
        .iter()
        .zip(&v.predicted_ms)
        .map(|(p, &m)| (m / p.measured_ms - 1.0).abs())
        .fold(0.0f64, f64::max);
    println!("worst relative error {worst:e}");
    for ((p, &pred), _) in pts.iter().zip(&v.predicted_ms).zip(&fit) {
        // Exact data: the fit reproduces every point, held out or not, to rounding
        // (measured: worst relative error 7e-16).
        assert!(
            (pred / p.measured_ms - 1.0).abs() < 1e-12,
            "{}: {pred} vs {}",
            p.label,
            p.measured_ms
        );
    }
    assert!(v.held_out.spearman > 0.999);
}

#[test]
fn the_test_cycles_are_recovered() {
    let mut truth = profile("gt750m-ddr3");
    truth.costs.test_cycles_builtin = 30.0;
    truth.costs.test_cycles_manual = 10.0;
    let pts = points(32, &truth);
    let mut start = truth.clone();
    start.costs.test_cycles_builtin = 5.0;
    start.costs.test_cycles_manual = 40.0;
    let (fitted, residual) = fit_gpu(
        &start,
        &["costs.test_cycles_builtin", "costs.test_cycles_manual"],
        &pts,
    )
    .unwrap();
    println!(
        "fitted {} {} residual {residual:e}",
        fitted.costs.test_cycles_builtin, fitted.costs.test_cycles_manual
    );
    // Nelder–Mead in log space from a far start (measured: 30.000044 and 10.000018 for 30 and
    // 10, i.e. within 1.8e-6 relative; residual 3.4e-13).
    let rel = |a: f64, b: f64| (a / b - 1.0).abs();
    assert!(
        rel(
            fitted.costs.test_cycles_builtin,
            truth.costs.test_cycles_builtin
        ) < 1e-5
    );
    assert!(
        rel(
            fitted.costs.test_cycles_manual,
            truth.costs.test_cycles_manual
        ) < 1e-5
    );
    assert!(residual < 1e-11, "residual {residual}");
}

#[test]
fn agreement_of_hand_checked_pairs() {
    // Predicted (1, 2, 3, 4) against measured (2, 2, 4, 3): ranks (1,2,3,4) vs (1.5,1.5,4,3).
    let a = agreement(&[(1.0, 2.0), (2.0, 2.0), (3.0, 4.0), (4.0, 3.0)]);
    assert_eq!(a.n, 4);
    // Relative errors 0.5, 0, 0.25, 1/3: median (0.25 + 1/3) / 2.
    assert!((a.median_relative_error - (0.25 + 1.0 / 3.0) / 2.0).abs() < 1e-12);
    assert_eq!(a.worst_factor, 2.0);
    // Pearson of the ranks: cov 3.5 / sqrt(5 · 4.5).
    assert!((a.spearman - 3.5 / (5.0f64 * 4.5).sqrt()).abs() < 1e-12);
}
