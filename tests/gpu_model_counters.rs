//! The GPU model's counters against the device's (PoCL): for every rung and the object, kmeans
//! and hilbert layouts, the counted per-thread tests, staged photons (× W, as the device sums
//! them) and real hitpoints equal the device counters (kernels/gather_common.h COUNT_TESTS)
//! exactly, on one iteration's photons and per-hitpoint radii that differ (as after some
//! iterations). The model is told the same state: the device's photons, R² as pos_r2.w.
//! scatter, which the model does not count (launched over photons), is held to its listing's
//! tests and to the ideal's hits; grid-packet, which it does not count either (launched over
//! packets of slots), to the tests its packets' boxes imply (clustering/src/packet.rs, and
//! LayoutStats' prediction from the same state) and to the ideal's hits.
#![cfg(feature = "opencl")]

mod common;

use ppmlab::backend::Backend;
use ppmlab::cl::OpenClBackend;
use ppmlab::gather_method::GatherMethod;
use ppmlab::pipeline::{build_layout, object_grids, sites};
use ppmlab::settings::RenderSettings;
use ppmlab_clustering::gpu_model::{Model, StateView};
use ppmlab_clustering::packet::packet_tests;
use ppmlab_clustering::photon_rows::PhotonRows;
use ppmlab_clustering::{LayoutStats, PhotonSite, Registry};

#[test]
fn counted_tests_and_staged_photons_equal_the_device_counters() {
    if !common::opencl() {
        return;
    }
    let (scene, base, hitpoints) = common::counter_state();
    let registry = Registry::with_builtins();
    let grids = object_grids(&scene, base.grid_divisions);
    let site_list = sites(&hitpoints);
    let radius2: Vec<f32> = hitpoints.iter().map(|h| h.pos_r2[3]).collect();
    let mut checked = 0;
    for partitioner in ["object", "kmeans", "hilbert"] {
        let s0 = RenderSettings {
            partitioner: partitioner.into(),
            ..base.clone()
        };
        let (layout, _, _) = build_layout(&scene, &s0, &hitpoints, &registry).unwrap();
        for g in GatherMethod::ALL {
            let s = RenderSettings {
                gather: g,
                ..s0.clone()
            };
            let mut b = OpenClBackend::new(scene.clone(), &s).unwrap();
            let pocl = b.device().to_lowercase().contains("pthread")
                || b.device().to_lowercase().contains("portable");
            b.prepare(&hitpoints, &layout).unwrap();
            let (photons, _) = b.gather_only(0).unwrap();
            let dev = b.last_tests().expect("count_tests is on");
            let ps: Vec<PhotonSite> = photons.iter().map(|p| p.site()).collect();
            let state = StateView {
                sites: &site_list,
                radius2: &radius2,
                photons: &ps,
                grids: &grids,
            };
            let model = Model::new(state).unwrap();
            let rung = GatherMethod::parse(g.name()).unwrap();
            if !rung.gpu_modelled() {
                // The model refuses scatter (launched over photons) and grid-packet (packets of
                // slots). scatter's device tests are its listing's: each photon tests every
                // hitpoint listed in its one cell; grid-packet's, those its packets' boxes imply.
                let e = model.count(rung, &layout, 32).unwrap_err().to_string();
                assert!(e.contains("not modelled"), "{e}");
                let tests = if rung.photon_driven() {
                    let listing = b
                        .scatter_grid()
                        .unwrap()
                        .expect("scatter listed the hitpoints");
                    let at: Vec<(u32, [f32; 3])> =
                        ps.iter().map(|p| (p.object, p.position)).collect();
                    listing
                        .tests_per_slot(&at, b.slots().len())
                        .iter()
                        .map(|&t| t as u64)
                        .sum()
                } else {
                    // The crate's definition on the device's grids, and LayoutStats' prediction
                    // from the fixed grids (it derives the grids that follow R itself).
                    let rows = PhotonRows::new(&ps, b.grids_in_use());
                    let t = packet_tests(b.slots(), &site_list, &rows);
                    let st = LayoutStats::compute(&layout, &site_list, &grids, Some(&ps), 0.0, "");
                    let predicted =
                        st.predicted_packet_tests_per_hitpoint.unwrap() * st.real as f64;
                    assert_eq!(
                        predicted.round() as u64,
                        t,
                        "{partitioner}: LayoutStats' packet tests"
                    );
                    t
                };
                let hits: u64 = model.hits().iter().map(|&h| h as u64).sum();
                println!(
                    "{partitioner:>8} {g:>22}: tests {tests} / device {}, hits {hits} / device {}",
                    dev.tests, dev.hits
                );
                assert_eq!(tests, dev.tests, "{partitioner} {g}: tests");
                assert_eq!(dev.hitpoints as usize, hitpoints.len(), "{partitioner} {g}");
                if pocl {
                    assert_eq!(hits, dev.hits, "{partitioner} {g}: photons within R");
                }
                checked += 1;
                continue;
            }
            let c = model.count(rung, &layout, 32).unwrap();
            println!(
                "{partitioner:>8} {g:>22}: tests {} / device {}, staged×W {} / device {}, hits {} / device {}, SIMD eff {:.3}",
                c.tests,
                dev.tests,
                c.staged * c.workgroup,
                dev.staged,
                c.hits,
                dev.hits,
                c.simd_efficiency()
            );
            assert_eq!(c.real, dev.hitpoints, "{partitioner} {g}: hitpoints");
            assert_eq!(c.tests, dev.tests, "{partitioner} {g}: per-thread tests");
            assert_eq!(
                c.staged * c.workgroup,
                dev.staged,
                "{partitioner} {g}: staged"
            );
            // The model's hits are the ideal (lit-side in-radius pairs, manual distance); on
            // PoCL the device finds exactly these (measured: 0 difference at every point). A
            // GPU's relaxed-math gather program may round a boundary photon differently.
            // stochastic-hash counts a cell's photons when its one chosen photon counts: its M
            // estimates the hits, which the model does not draw.
            if pocl && g.is_exact() {
                assert_eq!(c.hits, dev.hits, "{partitioner} {g}: photons within R");
            }
            checked += 1;
        }
    }
    assert_eq!(checked, 3 * GatherMethod::ALL.len());
}

/// grid-packet at every `--packet-lanes` width, with the packet box and without: the device's
/// counted tests and photons read equal those the packets imply on the device's grids
/// (clustering/src/packet.rs `packet_work`; the box keeps fewer photons than the rows hold, and
/// two packets walked together read the rows of their union), on
/// the hilbert layout and on hilbert+packets (whose packets are bisection leaves at every
/// width).
#[test]
fn grid_packet_counts_equal_its_packets_at_every_width() {
    if !common::opencl() {
        return;
    }
    use ppmlab_clustering::gather_method::PACKET_LANE_WIDTHS;
    use ppmlab_clustering::packet::{packet_work, PacketShape};
    let (scene, base, hitpoints) = common::counter_state();
    let registry = Registry::with_builtins();
    let site_list = sites(&hitpoints);
    let mut checked = 0;
    for partitioner in ["hilbert", "hilbert+packets"] {
        for lanes in PACKET_LANE_WIDTHS {
            let mut plain_tests = 0;
            for packet_box in [false, true] {
                let s = RenderSettings {
                    partitioner: partitioner.into(),
                    gather: GatherMethod::GridPacket,
                    packet_lanes: lanes,
                    packet_box,
                    ..base.clone()
                };
                let (layout, _, _) = build_layout(&scene, &s, &hitpoints, &registry).unwrap();
                let mut b = OpenClBackend::new(scene.clone(), &s).unwrap();
                b.prepare(&hitpoints, &layout).unwrap();
                let (photons, _) = b.gather_only(0).unwrap();
                let dev = b.last_tests().expect("count_tests is on");
                let ps: Vec<PhotonSite> = photons.iter().map(|p| p.site()).collect();
                let rows = PhotonRows::new(&ps, b.grids_in_use());
                let shape = PacketShape::new(lanes, packet_box);
                let w = packet_work(b.slots(), shape, &site_list, &rows);
                println!(
                    "{partitioner:>16} {lanes:>2} lanes, box {packet_box}: tests {} / device {}, \
                     read {} / device {}",
                    w.tests, dev.tests, w.read, dev.staged
                );
                let at = format!("{partitioner}, {lanes} lanes, box {packet_box}");
                assert_eq!(w.tests, dev.tests, "{at}: tests");
                assert_eq!(w.read, dev.staged, "{at}: photons read");
                if packet_box {
                    // Two packets of one object read the rows of their union, which hold each
                    // one's own rows (the plain tests), and more where their boxes differ.
                    assert!(
                        w.read > plain_tests,
                        "{at}: read {} / plain tests {plain_tests}: no walk went together",
                        w.read
                    );
                    assert!(w.tests < w.read, "{at}: the box kept every photon");
                } else {
                    plain_tests = w.tests;
                }
                checked += 1;
            }
        }
    }
    assert_eq!(checked, 2 * 2 * PACKET_LANE_WIDTHS.len());
}
