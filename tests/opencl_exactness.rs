//! Every gather rung (both distance modes for naive and grid, and more) finds, for every
//! hitpoint, the same photon count M and flux as the CPU brute force over the same photons.
//! Only photons whose distance lies within 1e-5 relative of R may be counted differently.

mod common;

use ppmlab::backend::Backend;
use ppmlab::cl::OpenClBackend;
use ppmlab::cpu::gather::{brute_force, dist2};
use ppmlab::gather_method::{DistanceMode, GatherMethod};
use ppmlab::render::build_layout;
use ppmlab::settings::{BackendKind, RenderSettings};
use ppmlab::types::{Hitpoint, Photon};
use ppmlab_clustering::Registry;
use std::sync::Arc;

/// Photons on the hitpoint's object whose distance lies within 1e-5 relative of R.
fn band_count(h: &Hitpoint, photons: &[Photon]) -> u32 {
    let r = (h.pos_r2[3] as f64).sqrt();
    photons
        .iter()
        .filter(|p| {
            p.object == h.object
                && ((dist2(h.position(), p.pos3()) as f64).sqrt() - r).abs() <= 1e-5 * r
        })
        .count() as u32
}

#[test]
fn every_rung_matches_brute_force() {
    if !common::opencl() {
        return;
    }
    let scene = Arc::new(ppmlab::scene::file::load_scene("cornell-caustics").unwrap());
    let base = RenderSettings {
        scene: "cornell-caustics".into(),
        width: 64,
        height: 64,
        photons: 20_000,
        backend: BackendKind::OpenCl,
        partitioner: "hilbert".into(),
        workgroup: 64,
        grid_divisions: 48,
        ..Default::default()
    };
    let samples = ppmlab::cpu::eye::eye_pass(&scene, base.width, base.height, base.seed);
    let mut hitpoints = samples.hitpoints;
    let r = 0.03 * scene.diagonal();
    for h in &mut hitpoints {
        h.pos_r2[3] = r * r;
    }
    let registry = Registry::with_builtins();
    let (layout, stats, _) = build_layout(&scene, &base, &hitpoints, &registry).unwrap();
    assert!(
        layout.fillers() > 0,
        "the hilbert layout should hold fillers"
    );
    println!(
        "{} hitpoints, R = {r}, layout: {} slots, {} fillers",
        hitpoints.len(),
        stats.slots,
        stats.fillers
    );
    let mut cases: Vec<(GatherMethod, DistanceMode)> = GatherMethod::ALL
        .iter()
        .map(|&g| (g, DistanceMode::Manual))
        .collect();
    cases.extend(
        GatherMethod::ALL
            .iter()
            .map(|&g| (g, DistanceMode::Builtin)),
    );
    for (g, d) in cases {
        let s = RenderSettings {
            gather: g,
            distance: d,
            ..base.clone()
        };
        let mut b = OpenClBackend::new(scene.clone(), &s).unwrap();
        b.prepare(&hitpoints, &layout).unwrap();
        let (photons, got) = b.gather_only(0).unwrap();
        let want = brute_force(&hitpoints, &photons);
        let max_flux = want.iter().flat_map(|w| w.flux).fold(0.0f32, f32::max);
        let (mut differ, mut total_m) = (0usize, 0u64);
        for (i, (a, e)) in got.iter().zip(&want).enumerate() {
            total_m += e.m as u64;
            if a.m != e.m {
                let band = band_count(&hitpoints[i], &photons);
                assert!(
                    a.m.abs_diff(e.m) <= band,
                    "{g} {}: hitpoint {i}: M {} vs brute force {} (band {band})",
                    d.name(),
                    a.m,
                    e.m
                );
                differ += 1;
                continue;
            }
            for c in 0..3 {
                let tol = 1e-4 * e.flux[c].abs() + 1e-6 * max_flux;
                assert!(
                    (a.flux[c] - e.flux[c]).abs() <= tol,
                    "{g} {}: hitpoint {i}: flux[{c}] {} vs {}",
                    d.name(),
                    a.flux[c],
                    e.flux[c]
                );
            }
        }
        let mean = total_m as f64 / hitpoints.len() as f64;
        assert!(mean > 10.0, "radius too small: mean M {mean}");
        println!("{g:>22} {:>8}: {} photons, mean M {mean:.1}, {differ} hitpoints differ within the 1e-5 band", d.name(), photons.len());
    }
}
