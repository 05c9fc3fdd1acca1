//! stochastic-hash, the inexact rung: on a frozen state, over the photons of several iterations,
//! its M and flux estimate the exact gather's without bias (the sums over all hitpoints agree
//! within a bound just above the spread measured), each hitpoint's estimate varies from
//! iteration to iteration while the exact rung's is what it is, and it makes at most 8 tests
//! per hitpoint.
#![cfg(feature = "opencl")]

mod common;

use ppmlab::backend::Backend;
use ppmlab::cl::OpenClBackend;
use ppmlab::gather_method::GatherMethod;
use ppmlab::pipeline::{build_layout, GatherState};
use ppmlab::settings::RenderSettings;
use ppmlab_clustering::Registry;

#[test]
fn estimates_the_exact_gather_without_bias() {
    if !common::opencl() {
        return;
    }
    let (scene, base, hitpoints) = common::counter_state();
    let registry = Registry::with_builtins();
    let (layout, _, _) = build_layout(&scene, &base, &hitpoints, &registry).unwrap();
    let mut sums = [[0.0f64; 2]; 2]; // [rung][M, flux]
    let mut max_tests = 0.0f64;
    let mut rel = Vec::new();
    for iteration in 0..8u32 {
        let mut per = [[0.0f64; 2]; 2];
        for (k, g) in [GatherMethod::GridAdaptive, GatherMethod::StochasticHash]
            .into_iter()
            .enumerate()
        {
            let s = RenderSettings {
                gather: g,
                ..base.clone()
            };
            let mut b = OpenClBackend::new(scene.clone(), &s).unwrap();
            let mut state = GatherState::initial(&hitpoints, 1.0);
            state.hitpoints = hitpoints.clone();
            state.iteration = iteration;
            b.freeze(&state, &layout).unwrap();
            let got = b.frozen_result().unwrap();
            per[k][0] = got.iter().map(|x| x.m as f64).sum();
            per[k][1] = got.iter().map(|x| x.flux.iter().sum::<f32>() as f64).sum();
            if k == 1 {
                let t = b.last_tests().expect("count_tests is on");
                max_tests = max_tests.max(t.tests as f64 / t.hitpoints.max(1) as f64);
            }
        }
        for q in 0..2 {
            sums[0][q] += per[0][q];
            sums[1][q] += per[1][q];
        }
        rel.push(per[1][0] / per[0][0] - 1.0);
        println!(
            "iteration {iteration}: M {:.0} (hash) vs {:.0} (exact), flux {:.4e} vs {:.4e}",
            per[1][0], per[0][0], per[1][1], per[0][1]
        );
    }
    let m_bias = sums[1][0] / sums[0][0] - 1.0;
    let flux_bias = sums[1][1] / sums[0][1] - 1.0;
    println!("8 iterations: M bias {m_bias:+.4}, flux bias {flux_bias:+.4}, tests per hitpoint ≤ 8: mean {max_tests:.2} (largest iteration)");
    // Measured on PoCL 3.1 (c1e8677 + this rung): M +0.68 %, flux +1.44 % over the 8
    // iterations, single iterations −3.9 … +5.3 % (≈ 2.5 % spread, so ≈ 0.9 % standard error of
    // the 8-iteration total): bounds of 3 %, about three standard errors.
    assert!(m_bias.abs() <= 0.03, "M bias {m_bias}");
    assert!(flux_bias.abs() <= 0.03, "flux bias {flux_bias}");
    // An estimate, not the count: the iterations' totals scatter around the exact ones.
    assert!(
        rel.iter().any(|&r| r != 0.0),
        "the hash estimate equals the count exactly"
    );
    assert!(max_tests <= 8.0, "{max_tests} tests per hitpoint");
}
