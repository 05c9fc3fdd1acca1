//! scatter, the photon-driven rung, over iterations: it lists the hitpoints again only when the
//! radii have shrunk below RELIST_SHRINK of the last listing (so a listing serves several
//! iterations once R shrinks slowly), and through every listing it computes the CPU reference's
//! estimate: the same photon count N and radius R² per hitpoint bit for bit (its finish runs in
//! the strict program, as the CPU's update does; grid-thread's relaxed gather program contracts
//! the update and leaves them at f32 rounding), the flux τ within the f32 rounding of a sum
//! taken in another order (scatter's fixed-point sums are exact).
#![cfg(feature = "opencl")]

mod common;

use ppmlab::backend::Backend;
use ppmlab::cl::OpenClBackend;
use ppmlab::cpu::CpuBackend;
use ppmlab::gather_method::GatherMethod;
use ppmlab::pipeline::build_layout;
use ppmlab::settings::RenderSettings;
use ppmlab_clustering::hitpoint_grid::RELIST_SHRINK;
use ppmlab_clustering::Registry;

#[test]
fn lists_again_only_when_radii_shrink_and_computes_grid_threads_estimate() {
    if !common::opencl() {
        return;
    }
    let (scene, base, hitpoints) = common::counter_state();
    let registry = Registry::with_builtins();
    let (layout, _, _) = build_layout(&scene, &base, &hitpoints, &registry).unwrap();
    let iterations = 12u32;
    let mut out = Vec::new();
    let mut listings = Vec::new();
    let s = RenderSettings {
        gather: GatherMethod::Scatter,
        count_tests: false,
        ..base.clone()
    };
    let mut cpu = CpuBackend::new(scene.clone(), &s);
    cpu.prepare(&hitpoints, &layout).unwrap();
    for i in 0..iterations {
        cpu.iterate(i).unwrap();
    }
    out.push(cpu.hitpoints().unwrap());
    for g in [GatherMethod::Scatter, GatherMethod::GridThread] {
        let mut b = OpenClBackend::new(
            scene.clone(),
            &RenderSettings {
                gather: g,
                ..s.clone()
            },
        )
        .unwrap();
        b.prepare(&hitpoints, &layout).unwrap();
        for i in 0..iterations {
            b.iterate(i).unwrap();
            listings.push(b.scatter_listings());
        }
        out.push(b.hitpoints().unwrap());
    }
    let listings = &listings[..iterations as usize];
    println!("scatter listings after each iteration: {listings:?}");
    assert_eq!(listings[0], 1, "the first iteration lists the hitpoints");
    let last = *listings.last().unwrap();
    assert!(
        last > 1,
        "radii shrank below {RELIST_SHRINK} but no relisting"
    );
    assert!(
        last < iterations,
        "listed {last} times in {iterations} iterations: never kept a listing"
    );
    let rel = |a: f32, b: f32| {
        if a == b {
            0.0
        } else {
            (a - b).abs() as f64 / (a.abs().max(b.abs()) as f64)
        }
    };
    // Per hitpoint: N or R² not bit-identical to the CPU's, and the largest relative difference.
    let against = |k: usize, i: usize| {
        let (a, b) = (&out[0][i], &out[k][i]);
        let bits = a.normal_n[3].to_bits() != b.normal_n[3].to_bits()
            || a.pos_r2[3].to_bits() != b.pos_r2[3].to_bits();
        (
            bits,
            rel(a.normal_n[3], b.normal_n[3]).max(rel(a.pos_r2[3], b.pos_r2[3])),
        )
    };
    let n = out[0].len();
    let sc_bits: Vec<usize> = (0..n).filter(|&i| against(1, i).0).collect();
    let gt_bits = (0..n).filter(|&i| against(2, i).0).count();
    // A count that differs moves N by ≥ α/N ≈ 1e-3 here; f32 rounding moves it by ≈ 1e-7.
    let gt_counts: Vec<usize> = (0..n).filter(|&i| against(2, i).1 > 1e-5).collect();
    let sc_vs_gt = (0..n)
        .map(|i| rel(out[1][i].normal_n[3], out[2][i].normal_n[3]))
        .fold(0.0f64, f64::max);
    let tau = (0..n)
        .flat_map(|i| (0..3).map(move |c| (i, c)))
        .map(|(i, c)| rel(out[1][i].tau[c], out[2][i].tau[c]))
        .fold(0.0f64, f64::max);
    println!(
        "{n} hitpoints: N or R² not bit-identical to the CPU's at {} (scatter), {gt_bits} \
         (grid-thread); counts off the CPU's at {gt_counts:?} (grid-thread); scatter vs \
         grid-thread: N {sc_vs_gt:e}, τ {tau:e}",
        sc_bits.len()
    );
    // scatter's update is the CPU's bit for bit wherever the device's counts are the CPU's:
    // it differs only where grid-thread's counts differ too (a boundary photon the CPU's
    // kd-tree gather rounds otherwise), and it counts what grid-thread counts.
    assert!(
        sc_bits.iter().all(|i| gt_counts.contains(i)),
        "scatter left the CPU's N or R² at {sc_bits:?}, grid-thread's counts only at {gt_counts:?}"
    );
    assert!(
        sc_vs_gt <= 1e-6,
        "scatter's N differs from grid-thread's by {sc_vs_gt:e}"
    );
    assert!(
        tau <= 2e-6,
        "scatter's τ differs from grid-thread's by {tau:e}"
    );
}
