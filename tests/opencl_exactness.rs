//! Every gather rung in both distance modes finds, for every hitpoint of a frozen state, the
//! same photon count M and flux as the CPU brute force over the same photons (the one photon
//! rule: same object, within R, lit side). The gather program is built with unsafe-math
//! options, so a photon may be counted differently only where the rule's arithmetic is within
//! rounding of its threshold: distance within 1e-5 relative of R, or a lit-side dot product
//! within 1e-5 relative of its threshold (the band). The test counts the hitpoints that differ and
//! bounds them; it also checks that timed gathers leave the frozen state as it was.
#![cfg(feature = "opencl")]

mod common;

use ppmlab::backend::Backend;
use ppmlab::cl::OpenClBackend;
use ppmlab::cpu::gather::{brute_force, dist2};
use ppmlab::gather_method::{DistanceMode, GatherMethod};
use ppmlab::pipeline::build_layout;
use ppmlab::pipeline::GatherState;
use ppmlab::settings::{BackendKind, RenderSettings};
use ppmlab::types::{Hitpoint, Photon};
use ppmlab_clustering::gather_method::{PACKET_LANES, PACKET_LANE_WIDTHS};
use ppmlab_clustering::lit_side::{oct_decode_units, SURFACE_COS_MIN};
use ppmlab_clustering::Registry;
use std::sync::Arc;

/// Photons on the hitpoint's object whose rule arithmetic lies within rounding of a threshold.
fn band_count(h: &Hitpoint, photons: &[Photon]) -> u32 {
    let r = (h.pos_r2[3] as f64).sqrt();
    let n = [
        h.normal_n[0] as f64,
        h.normal_n[1] as f64,
        h.normal_n[2] as f64,
    ];
    photons
        .iter()
        .filter(|p| {
            if p.object != h.object() {
                return false;
            }
            let near = |w: u32, threshold: f64| {
                let d = oct_decode_units(w).map(|x| x as f64);
                let dot = n[0] * d[0] + n[1] * d[1] + n[2] * d[2];
                let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                (dot - threshold * len).abs() <= 1e-5 * len
            };
            let near_r = ((dist2(h.position(), p.pos3()) as f64).sqrt() - r).abs() <= 1e-5 * r;
            near_r || near(p.side & 0xffff, 0.0) || near(p.side >> 16, SURFACE_COS_MIN as f64)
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
    let eye = ppmlab::cpu::eye::eye_pass(&scene, base.width, base.height, base.seed);
    let r = 0.03 * scene.diagonal();
    let mut state = GatherState::initial(&eye.hitpoints, r);
    // Radii that differ per hitpoint (as after some iterations) and a later photon iteration.
    for (i, h) in state.hitpoints.iter_mut().enumerate() {
        let k = 0.6 + 0.4 * ((i * 7919) % 101) as f32 / 100.0;
        h.pos_r2[3] = (r * k) * (r * k);
        h.normal_n[3] = 3.0;
    }
    state.iteration = 5;
    let hitpoints = state.hitpoints.clone();
    let registry = Registry::with_builtins();
    let (layout, stats, _) = build_layout(&scene, &base, &hitpoints, &registry).unwrap();
    assert!(
        layout.fillers() > 0,
        "the hilbert layout should hold fillers"
    );
    println!(
        "{} hitpoints, R up to {r}, layout: {} slots, {} fillers",
        hitpoints.len(),
        stats.slots,
        stats.fillers
    );
    let photons =
        ppmlab::cpu::photon::photon_pass(&scene, base.seed, state.iteration, base.photons);
    let want = brute_force(&hitpoints, &photons);
    let max_flux = want.iter().flat_map(|w| w.flux).fold(0.0f32, f32::max);
    let mut worst_flux = 0.0f64;
    let mut total_differ = 0usize;
    for d in [DistanceMode::Manual, DistanceMode::Builtin] {
        // Every rung; grid-packet at each packet width its kernel is built for, with the packet
        // box and without.
        let configs = GatherMethod::ALL.iter().flat_map(|&g| {
            let widths: &[usize] = if g.packets() {
                &PACKET_LANE_WIDTHS
            } else {
                &[PACKET_LANES]
            };
            let boxes: &[bool] = if g.packets() {
                &[false, true]
            } else {
                &[false]
            };
            widths
                .iter()
                .flat_map(move |&w| boxes.iter().map(move |&x| (g, w, x)))
        });
        for (g, packet_lanes, packet_box) in configs {
            if !g.is_exact() {
                // Estimates by design (tests/opencl_stochastic_hash.rs checks its bias).
                println!("{g} {}: skipped (inexact rung)", d.name());
                continue;
            }
            let s = RenderSettings {
                gather: g,
                distance: d,
                packet_lanes,
                packet_box,
                ..base.clone()
            };
            let g = if g.packets() {
                let b = if packet_box { "/box" } else { "" };
                format!("{g}/{packet_lanes}{b}")
            } else {
                g.to_string()
            };
            let mut b = OpenClBackend::new(scene.clone(), &s).unwrap();
            b.set_keep_photons(true);
            b.freeze(&state, &layout).unwrap();
            // Timed gathers run the update on the device and must leave the state as it was.
            b.gather_frozen().unwrap();
            b.gather_frozen().unwrap();
            let got = b.frozen_result().unwrap();
            assert_eq!(
                b.read_photons().unwrap().len(),
                photons.len(),
                "{g}: the same photons"
            );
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
                    let err = (a.flux[c] - e.flux[c]).abs() as f64;
                    worst_flux =
                        worst_flux.max(err / (e.flux[c].abs() as f64 + 1e-6 * max_flux as f64));
                    // Measured: 4.9e-6 relative worst (f32 sums in each rung's photon order).
                    let tol = 1e-5 * e.flux[c].abs() + 1e-7 * max_flux;
                    assert!(
                        err <= tol as f64,
                        "{g} {}: hitpoint {i}: flux[{c}] {} vs {}",
                        d.name(),
                        a.flux[c],
                        e.flux[c]
                    );
                }
            }
            let mean = total_m as f64 / hitpoints.len() as f64;
            assert!(mean > 10.0, "radius too small: mean M {mean}");
            println!(
                "{g:>22} {:>8}: {} photons, mean M {mean:.1}, {differ} hitpoints differ within the band",
                d.name(),
                photons.len()
            );
            // Measured on PoCL: 0 of 4307 hitpoints differ per rung and mode at 0d2e0ce (at most
            // 1 of 3946 on the state before the lit-side rule), so the bound is 1.
            assert!(
                differ <= 1,
                "{g} {}: {differ} hitpoints differ within the band",
                d.name()
            );
            total_differ += differ;
        }
    }
    println!("worst flux difference where M agrees: {worst_flux:.2e} relative; {total_differ} band mismatches in all");
}
