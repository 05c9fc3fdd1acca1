//! Reproducibility of the OpenCL backend (issue 10): the photon sort is stable (within a key the
//! photons keep their (path, bounce) order, exactly as a sequential counting sort on the host
//! places them), so two renders with the same settings and seed are bit-identical.
#![cfg(feature = "opencl")]

mod common;

use ppmlab::cl::grid::headers;
use ppmlab::cl::OpenClBackend;
use ppmlab::gather_method::GatherMethod;
use ppmlab::pipeline::object_grids;
use ppmlab::render::{render, RenderOptions};
use ppmlab::settings::{BackendKind, RenderSettings};
use ppmlab_clustering::Registry;
use std::sync::Arc;

/// One OpenCL test at a time (concurrent contexts on PoCL were seen to fail buffer creation).
static LOCK: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn available() -> bool {
    common::opencl()
}

fn bits(v: &[[f32; 4]]) -> Vec<[u32; 4]> {
    v.iter().map(|a| a.map(f32::to_bits)).collect()
}

#[test]
fn device_sort_equals_host_stable_counting_sort() {
    let _guard = LOCK.lock().unwrap_or_else(|e| e.into_inner());
    if !available() {
        return;
    }
    let mut failures = Vec::new();
    for name in ["cornell", "cornell-caustics"] {
        let scene = Arc::new(ppmlab::scene::file::load_scene(name).unwrap());
        // Grid keys of 13–14, 17–18 and 25–26 bits: radix sorts of 2, 3 and 4 passes (by object,
        // 3 bits: one pass).
        for divisions in [16u32, 40, 300] {
            // One case traces 150 000 paths: three chunks of the photon pass (65 536 paths
            // each, src/cl/photon_buffers.rs), the stored arrays grown mid-pass.
            let photons = if (name, divisions) == ("cornell", 40) {
                150_000
            } else {
                20_000
            };
            let s = RenderSettings {
                scene: name.into(),
                photons,
                backend: BackendKind::OpenCl,
                grid_divisions: divisions,
                ..Default::default()
            };
            let grids = object_grids(&scene, divisions);
            let (hdr, total_cells) = headers(&grids).unwrap();
            let mut b = OpenClBackend::new(scene.clone(), &s).unwrap();
            for (it, mode) in [(0u32, 0u32), (0, 1), (3, 0), (3, 1)] {
                let (pos, pow, start) = b.sorted_photons(it, mode).unwrap();
                // The device's own compacted photons, in (path, bounce) order.
                let photons = b.read_photons().unwrap();
                let keys_len = if mode == 1 {
                    total_cells as usize
                } else {
                    scene.objects.len()
                };
                let keys: Vec<usize> = photons
                    .iter()
                    .map(|p| {
                        let o = p.object as usize;
                        if mode == 1 {
                            let g = &grids[o];
                            (hdr[o].base + g.linear_index(g.cell_of(p.pos3()))) as usize
                        } else {
                            o
                        }
                    })
                    .collect();
                // Sequential counting sort: histogram, exclusive scan, scatter in index order.
                let mut want_start = vec![0u32; keys_len + 1];
                for &k in &keys {
                    want_start[k + 1] += 1;
                }
                for k in 0..keys_len {
                    want_start[k + 1] += want_start[k];
                }
                let mut cursor = want_start.clone();
                let mut want_pos = vec![[0f32; 4]; photons.len()];
                let mut want_pow = vec![[0f32; 4]; photons.len()];
                for (p, &k) in photons.iter().zip(&keys) {
                    let d = cursor[k] as usize;
                    cursor[k] += 1;
                    let q = p.position;
                    // The gathers' layout: the packed direction in the position's w, the object
                    // id in the power's w (both as bits).
                    want_pos[d] = [q[0], q[1], q[2], f32::from_bits(p.side)];
                    let w = p.power;
                    want_pow[d] = [w[0], w[1], w[2], f32::from_bits(p.object)];
                }
                let used = keys.iter().collect::<std::collections::HashSet<_>>().len();
                println!(
                    "{name} divisions {divisions} iteration {it} mode {mode}: {} photons, {keys_len} keys ({} bits), {used} keys used",
                    photons.len(),
                    usize::BITS - keys_len.saturating_sub(1).leading_zeros()
                );
                let what = format!("{name} divisions {divisions} iteration {it} mode {mode}");
                assert_eq!(start, want_start, "{what}: range starts");
                assert_eq!(pos.len(), photons.len(), "{what}: photon count");
                let moved = |got: &[[f32; 4]], want: &[[f32; 4]]| {
                    let (g, w) = (bits(got), bits(want));
                    g.iter().zip(&w).filter(|(a, b)| a != b).count()
                };
                let (dp, dw) = (moved(&pos, &want_pos), moved(&pow, &want_pow));
                if dp + dw > 0 {
                    println!("  {dp} positions and {dw} powers out of place");
                    failures.push(what);
                }
            }
        }
    }
    assert!(failures.is_empty(), "not a stable sort: {failures:?}");
}

#[test]
fn same_seed_renders_are_bit_identical() {
    let _guard = LOCK.lock().unwrap_or_else(|e| e.into_inner());
    if !available() {
        return;
    }
    let registry = Registry::with_builtins();
    let opts = RenderOptions::new(&registry);
    let scene = Arc::new(ppmlab::scene::file::load_scene("cornell").unwrap());
    let mut failures = Vec::new();
    for g in [
        GatherMethod::GridThread,
        GatherMethod::GridAdaptive,
        GatherMethod::GridPacket,
        GatherMethod::StochasticHash,
        GatherMethod::Scatter,
        GatherMethod::Grid,
        GatherMethod::PhotonSorted,
        GatherMethod::HitpointSortedLocal,
    ] {
        let s = RenderSettings {
            scene: "cornell".into(),
            width: 64,
            height: 64,
            photons: 20_000,
            iterations: 4,
            backend: BackendKind::OpenCl,
            gather: g,
            ..Default::default()
        };
        let a = render(scene.clone(), &s, &opts).unwrap();
        let b = render(scene.clone(), &s, &opts).unwrap();
        let px = |o: &ppmlab::render::RenderOutput| -> Vec<[u32; 3]> {
            o.image.data.iter().map(|p| p.map(f32::to_bits)).collect()
        };
        let hp = |o: &ppmlab::render::RenderOutput| -> Vec<[u32; 5]> {
            o.hitpoints
                .iter()
                .map(|h| {
                    [h.normal_n[3], h.pos_r2[3], h.tau[0], h.tau[1], h.tau[2]].map(f32::to_bits)
                })
                .collect()
        };
        let (pa, pb) = (px(&a), px(&b));
        let (ha, hb) = (hp(&a), hp(&b));
        let pixels = pa.iter().zip(&pb).filter(|(x, y)| x != y).count();
        let hits = ha.iter().zip(&hb).filter(|(x, y)| x != y).count();
        println!(
            "{g}: {pixels} of {} pixels and {hits} of {} hitpoints differ between two renders",
            pa.len(),
            ha.len()
        );
        assert_eq!(pa.len(), pb.len(), "{g}: image size");
        assert_eq!(ha.len(), hb.len(), "{g}: hitpoint count");
        if pixels + hits > 0 {
            failures.push(g);
        }
    }
    assert!(
        failures.is_empty(),
        "pixels or hitpoints (N, R², τ) differ between two same-seed renders: {failures:?}"
    );
}
