//! Every partitioner returns a valid layout on random and degenerate clouds, and seeded
//! partitioners are deterministic for their seed.
use ppmlab_clustering::*;
use proptest::prelude::*;

fn registry_all(w: usize, seed: u64) -> Vec<Box<dyn Partitioner>> {
    let reg = Registry::with_builtins();
    let cfg = PartitionerConfig {
        workgroup: w,
        seed,
        generations: Some(3),
        ..Default::default()
    };
    reg.names()
        .iter()
        .map(|n| reg.build(n, &cfg).unwrap())
        .collect()
}

fn site(p: [f32; 3], object: u32, radius: f32) -> HitpointSite {
    HitpointSite {
        position: p,
        object,
        radius,
        normal: [0.0, 0.0, 1.0],
    }
}

/// Random clouds: general, all-equal, collinear, coplanar, with 1..few objects or many.
fn clouds() -> impl Strategy<Value = Vec<HitpointSite>> {
    let kind = 0u8..5;
    let n = 1usize..400;
    let objects = prop_oneof![Just(1u32), 1u32..5, 50u32..300];
    (kind, n, objects, any::<u64>()).prop_map(|(kind, n, objects, seed)| {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        (0..n)
            .map(|_| {
                let t: f32 = rng.gen_range(-10.0..10.0);
                let p = match kind {
                    0 => [
                        rng.gen_range(-10.0..10.0),
                        rng.gen_range(-10.0..10.0),
                        rng.gen_range(-10.0..10.0),
                    ],
                    1 => [1.5, -2.0, 3.0],
                    2 => [t, 2.0 * t + 1.0, -t],
                    3 => [t, rng.gen_range(-5.0..5.0), 0.25],
                    _ => [(t * 2.0).round() / 2.0, 0.0, (t * 3.0).round()], // heavy duplicates
                };
                site(p, rng.gen_range(0..objects), rng.gen_range(0.0..0.5))
            })
            .collect()
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]
    #[test]
    fn every_partitioner_is_valid(sites in clouds(), wexp in 0u32..7) {
        let w = 1usize << wexp;
        for p in registry_all(w, 1) {
            let layout = p.partition(&sites).unwrap();
            prop_assert!(layout.validate(&sites).is_ok(), "{}: {:?}", p.name(), layout.validate(&sites));
            prop_assert_eq!(layout.workgroup, w);
            if p.name() != "kmeans" {
                // fillers of at most one partial group per object
                let objects: std::collections::BTreeSet<u32> = sites.iter().map(|s| s.object).collect();
                let fillers = layout.slots.iter().filter(|&&s| s == FILLER).count();
                prop_assert!(fillers <= objects.len() * (w - 1), "{}: {} fillers", p.name(), fillers);
                if !p.name().starts_with("evolutionary") {
                    let partial = layout.groups.iter().filter(|g| g.real < w).count();
                    prop_assert!(partial <= objects.len(), "{}: {} partial groups", p.name(), partial);
                }
            }
        }
    }

    #[test]
    fn seeded_partitioners_are_deterministic(sites in clouds(), seed in any::<u64>()) {
        for (a, b) in registry_all(8, seed).into_iter().zip(registry_all(8, seed)) {
            prop_assert_eq!(a.partition(&sites).unwrap().slots, b.partition(&sites).unwrap().slots, "{}", a.name());
        }
    }
}

#[test]
fn thousands_of_objects() {
    let sites: Vec<HitpointSite> = (0..20_000u32)
        .map(|i| site([i as f32 * 0.01, (i % 7) as f32, 0.0], i % 3000, 0.1))
        .collect();
    for p in registry_all(64, 3) {
        let layout = p.partition(&sites).unwrap();
        layout.validate(&sites).unwrap();
        assert!(layout.groups.len() >= 3000, "{}", p.name());
    }
}

#[test]
fn synthetic_cornell_is_valid_and_kmeans_needs_fillers() {
    let sites = synthetic::cornell_hitpoints(96, 80, 4.0);
    let grids = grids_from_sites(&sites, 16);
    let photons = synthetic::cornell_photons(5000, 2);
    for p in registry_all(64, 0) {
        let layout = p.partition(&sites).unwrap();
        layout.validate(&sites).unwrap();
        let s = LayoutStats::compute(&layout, &sites, &grids, Some(&photons), 0.0, p.name());
        assert_eq!(s.real, sites.len());
        assert!(s.predicted_tests_per_hitpoint.unwrap() >= s.ideal_tests_per_hitpoint.unwrap());
        if p.name() == "kmeans" {
            assert!(
                s.filler_ratio > 0.05,
                "k-means should need fillers, got {}",
                s.filler_ratio
            );
        } else {
            assert!(s.filler_ratio < 0.05, "{}: {}", p.name(), s.filler_ratio);
        }
    }
}

#[test]
fn validate_rejects_broken_layouts() {
    let sites = vec![
        site([0.0; 3], 0, 0.1),
        site([1.0; 3], 0, 0.1),
        site([2.0; 3], 1, 0.1),
    ];
    let ok = WorkgroupLayout::from_groups(2, vec![(0, vec![0, 1]), (1, vec![2])]);
    ok.validate(&sites).unwrap();
    assert_eq!(ok.slots, vec![0, 1, 2, FILLER]);
    let mut dup = ok.clone();
    dup.slots[1] = 0;
    assert!(matches!(
        dup.validate(&sites),
        Err(LayoutError::Duplicate { index: 0 })
    ));
    let mixed = WorkgroupLayout::from_groups(4, vec![(0, vec![0, 1, 2])]);
    assert!(matches!(
        mixed.validate(&sites),
        Err(LayoutError::MixedObjects { .. })
    ));
    let missing = WorkgroupLayout::from_groups(2, vec![(0, vec![0, 1])]);
    assert!(matches!(
        missing.validate(&sites),
        Err(LayoutError::Missing { index: 2 })
    ));
    let mut order = ok.clone();
    order.slots.swap(2, 3);
    assert!(matches!(
        order.validate(&sites),
        Err(LayoutError::FillerOrder { .. })
    ));
    let mut short = ok.clone();
    short.slots.pop();
    assert!(matches!(
        short.validate(&sites),
        Err(LayoutError::SlotCount { .. })
    ));
    let split = WorkgroupLayout::from_groups(2, vec![(0, vec![0, 1]), (1, vec![]), (1, vec![2])]);
    assert_eq!(split.groups.len(), 2);
}
