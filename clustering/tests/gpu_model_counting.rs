//! The GPU model's counting on hand-made tiny cases whose counts can be worked out on paper:
//! a warp with one long lane, fillers as idle lanes, a broadcast, the `grid` rung's per-tile
//! maximum and `grid-thread`'s reconvergence after each row; and, on the synthetic Cornell box,
//! the `grid` rung's staged photons against LayoutStats' predicted tests (one definition).

use ppmlab_clustering::gpu_model::{predicted_grid_tests, GatherMethod, Model, StateView};
use ppmlab_clustering::synthetic::{cornell_hitpoints, cornell_photons};
use ppmlab_clustering::{
    grids_from_sites, pack_side, HitpointSite, LayoutStats, ObjectGrid, PartitionerConfig,
    PhotonSite, Registry, WorkgroupLayout, FILLER,
};

fn site(x: f32, object: u32, radius: f32) -> HitpointSite {
    HitpointSite {
        position: [x, 0.0, 0.0],
        object,
        radius,
        normal: [0.0, 1.0, 0.0],
    }
}

fn photon(x: f32, object: u32) -> PhotonSite {
    PhotonSite {
        position: [x, 0.0, 0.0],
        object,
        side: pack_side([0.0, -1.0, 0.0], [0.0, 1.0, 0.0]),
    }
}

fn count(
    sites: &[HitpointSite],
    photons: &[PhotonSite],
    grids: &[ObjectGrid],
    layout: &WorkgroupLayout,
    rung: GatherMethod,
    simd: usize,
) -> ppmlab_clustering::gpu_model::Counters {
    let r2: Vec<f32> = sites.iter().map(|s| s.radius * s.radius).collect();
    let state = StateView {
        sites,
        radius2: &r2,
        photons,
        grids,
    };
    Model::new(state)
        .unwrap()
        .count(rung, layout, simd)
        .unwrap()
}

/// Two objects on a line: object 0 holds 100 photons, object 1 three.
fn two_objects() -> (Vec<PhotonSite>, Vec<ObjectGrid>) {
    let mut p: Vec<PhotonSite> = (0..100).map(|i| photon(i as f32 * 0.01, 0)).collect();
    p.extend((0..3).map(|i| photon(10.0 + i as f32 * 0.1, 1)));
    let g = vec![
        ObjectGrid::new([0.0; 3], [1.0, 0.0, 0.0], 4),
        ObjectGrid::new([10.0, 0.0, 0.0], [11.0, 0.0, 0.0], 4),
    ];
    (p, g)
}

#[test]
fn a_warp_with_one_long_lane_issues_its_length() {
    let (photons, grids) = two_objects();
    // photon-sorted over hitpoints in order: lane 0 on object 0 (100 trips), lanes 1-3 on
    // object 1 (3 trips each); one warp of S = W = 4.
    let sites = vec![
        site(0.5, 0, 0.01),
        site(10.5, 1, 0.01),
        site(10.6, 1, 0.01),
        site(10.7, 1, 0.01),
    ];
    let layout = WorkgroupLayout::from_groups(4, vec![(0, vec![0]), (1, vec![1, 2, 3])]);
    let c = count(
        &sites,
        &photons,
        &grids,
        &layout,
        GatherMethod::PhotonSorted,
        4,
    );
    assert_eq!(c.tests, 100 + 3 * 3);
    assert_eq!(
        c.inner_steps, 100,
        "the warp runs as long as its longest lane"
    );
    assert_eq!(c.issued_lane_slots, 400);
    assert!((c.simd_efficiency() - 109.0 / 400.0).abs() < 1e-12);
    // Two objects' ranges are read at once for 3 steps (2 segments each), then one.
    assert_eq!(c.memory.photon_scattered.insts, 100);
    assert_eq!(c.memory.photon_scattered.seg128, 3 * 2 + 97);
    assert_eq!(c.memory.photon_uniform.insts, 0);
}

#[test]
fn fillers_are_idle_lanes() {
    let (photons, grids) = two_objects();
    let sites = vec![site(0.5, 0, 0.01)];
    // One real hitpoint and three fillers in a workgroup of 4.
    let layout = WorkgroupLayout::from_groups(4, vec![(0, vec![0])]);
    assert_eq!(layout.slots, vec![0, FILLER, FILLER, FILLER]);
    let c = count(
        &sites,
        &photons,
        &grids,
        &layout,
        GatherMethod::HitpointSorted,
        4,
    );
    assert_eq!(
        (c.tests, c.inner_steps, c.issued_lane_slots),
        (100, 100, 400)
    );
    assert_eq!(c.simd_efficiency(), 0.25);
    // The naive rung runs its loop in filler lanes too (uniform loop), over all 103 photons.
    let c = count(&sites, &photons, &grids, &layout, GatherMethod::Naive, 4);
    assert_eq!(
        (c.tests, c.filler_trips, c.issued_lane_slots),
        (103, 3 * 103, 4 * 103)
    );
    assert_eq!(c.simd_efficiency(), 0.25);
    // A warp of S = 8 over a workgroup of 4: the missing lanes idle too.
    let c = count(&sites, &photons, &grids, &layout, GatherMethod::Naive, 8);
    assert_eq!(c.issued_lane_slots, 8 * 103);
}

#[test]
fn a_broadcast_is_one_segment_per_load() {
    let (photons, grids) = two_objects();
    let sites: Vec<HitpointSite> = (0..8).map(|i| site(0.1 * i as f32, 0, 0.01)).collect();
    let layout = WorkgroupLayout::from_groups(8, vec![(0, (0..8).collect())]);
    let c = count(&sites, &photons, &grids, &layout, GatherMethod::Naive, 8);
    // Every step loads one position and one power, the same in all 8 lanes.
    assert_eq!(c.memory.photon_uniform.insts, 2 * 103);
    assert_eq!(c.memory.photon_uniform.seg32, 2 * 103);
    assert_eq!(c.memory.photon_uniform.seg128, 2 * 103);
    // hitpoint-sorted: all lanes on object 0, one broadcast per step.
    let c = count(
        &sites,
        &photons,
        &grids,
        &layout,
        GatherMethod::HitpointSorted,
        8,
    );
    assert_eq!(c.memory.photon_uniform.insts, 100);
    assert_eq!(c.memory.photon_scattered.insts, 0);
}

/// One object on [0, 4] along x in 4 cells of width 1, two photons per cell; four hitpoints,
/// one per cell, each with a sphere inside its cell.
fn row_of_cells() -> (Vec<HitpointSite>, Vec<PhotonSite>, Vec<ObjectGrid>) {
    let sites: Vec<HitpointSite> = (0..4).map(|i| site(i as f32 + 0.5, 0, 0.1)).collect();
    let photons: Vec<PhotonSite> = (0..8).map(|i| photon(0.25 + 0.5 * i as f32, 0)).collect();
    let grids = vec![ObjectGrid::new([0.0; 3], [4.0, 0.0, 0.0], 4)];
    (sites, photons, grids)
}

#[test]
fn grid_issues_the_largest_lane_per_tile() {
    let (sites, photons, grids) = row_of_cells();
    assert_eq!(grids[0].dims, [4, 1, 1]);
    let layout = WorkgroupLayout::from_groups(4, vec![(0, vec![0, 1, 2, 3])]);
    let c = count(&sites, &photons, &grids, &layout, GatherMethod::Grid, 4);
    // One row of 8 photons, staged in two tiles of 4: tile 0 holds cells 0-1, tile 1 cells
    // 2-3; in each tile two lanes test 2 photons and two lanes none.
    assert_eq!((c.staged, c.tiles, c.barriers), (8, 2, 2 + 2 * 2));
    assert_eq!(c.tests, 8);
    assert_eq!(c.inner_steps, 2 + 2);
    assert_eq!(c.issued_lane_slots, 16);
    assert_eq!(c.simd_efficiency(), 0.5);
    assert_eq!(c.packed_steps, 2);
    // grid-thread: each lane reads its own cell's 2 photons, all at once.
    let c = count(
        &sites,
        &photons,
        &grids,
        &layout,
        GatherMethod::GridThread,
        4,
    );
    assert_eq!((c.tests, c.inner_steps, c.simd_efficiency()), (8, 2, 1.0));
}

#[test]
fn grid_thread_reconverges_after_each_row() {
    // A 2-D object: cells of width 1 on [0, 2] × [0, 2]; lane 0's sphere covers rows y = 0 and
    // y = 1 of column 0 (one photon each), lane 1's covers row y = 0 of column 1 (5 photons).
    let grids = vec![ObjectGrid::new([0.0; 3], [2.0, 2.0, 0.0], 2)];
    assert_eq!(grids[0].dims, [2, 2, 1]);
    let at = |x: f32, y: f32| PhotonSite {
        position: [x, y, 0.0],
        object: 0,
        side: pack_side([0.0, 0.0, -1.0], [0.0, 0.0, 1.0]),
    };
    let mut photons = vec![at(0.5, 0.2), at(0.5, 1.8)];
    photons.extend((0..5).map(|i| at(1.1 + 0.1 * i as f32, 0.5)));
    let h = |x: f32, y: f32, r: f32| HitpointSite {
        position: [x, y, 0.0],
        object: 0,
        radius: r,
        normal: [0.0, 0.0, 1.0],
    };
    let sites = vec![h(0.5, 0.9, 0.3), h(1.5, 0.5, 0.2)];
    let layout = WorkgroupLayout::from_groups(2, vec![(0, vec![0, 1])]);
    let c = count(
        &sites,
        &photons,
        &grids,
        &layout,
        GatherMethod::GridThread,
        2,
    );
    assert_eq!(c.tests, 2 + 5);
    // Row iteration 0: max(1, 5) = 5 steps; row iteration 1: lane 0 alone, 1 step.
    assert_eq!(c.inner_steps, 6);
    assert_eq!(c.outer_steps, 2);
    assert_eq!(c.lane_outer_steps, 3);
    // Without reconvergence the longest lane (5) would bound it.
    assert_eq!(c.packed_steps, 5);
}

#[test]
fn grid_staged_photons_are_layoutstats_predicted_tests() {
    let sites = cornell_hitpoints(96, 84, 4.0);
    let photons = cornell_photons(20_000, 3);
    let grids = grids_from_sites(&sites, 24);
    let registry = Registry::with_builtins();
    for name in ["object", "hilbert", "kmeans"] {
        let p = registry
            .build(
                name,
                &PartitionerConfig {
                    workgroup: 32,
                    ..Default::default()
                },
            )
            .unwrap();
        let layout = p.partition(&sites).unwrap();
        let c = count(&sites, &photons, &grids, &layout, GatherMethod::Grid, 32);
        let stats = LayoutStats::compute(&layout, &sites, &grids, Some(&photons), 0.0, name);
        let real = c.real as f64;
        let staged = (c.staged * c.workgroup) as f64 / real;
        assert_eq!(
            staged,
            stats.predicted_tests_per_hitpoint.unwrap(),
            "{name}"
        );
        assert_eq!(
            staged,
            predicted_grid_tests(&layout, &sites, &grids, &photons)
        );
        // The ideal equals LayoutStats' (radius² as R² here).
        assert_eq!(
            c.hits as f64 / real,
            stats.ideal_tests_per_hitpoint.unwrap()
        );
        assert!(c.tests <= c.staged * c.workgroup);
        assert!(c.hits <= c.tests);
    }
}

#[test]
fn photon_driven_and_packet_rungs_are_refused_not_counted() {
    let (photons, grids) = two_objects();
    let sites = vec![site(0.5, 0, 0.1), site(10.1, 1, 0.2)];
    let r2: Vec<f32> = sites.iter().map(|s| s.radius * s.radius).collect();
    let state = StateView {
        sites: &sites,
        radius2: &r2,
        photons: &photons,
        grids: &grids,
    };
    let layout = WorkgroupLayout::from_groups(4, vec![(0, vec![0]), (1, vec![1])]);
    let e = Model::new(state)
        .unwrap()
        .count(GatherMethod::Scatter, &layout, 32)
        .unwrap_err();
    assert!(
        e.to_string().contains("scatter is launched over photons"),
        "{e}"
    );
    let e = Model::new(state)
        .unwrap()
        .count(GatherMethod::GridPacket, &layout, 32)
        .unwrap_err();
    assert!(
        e.to_string()
            .contains("grid-packet is launched over packets of slots"),
        "{e}"
    );
}
