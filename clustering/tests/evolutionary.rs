//! The evolutionary partitioner never ends worse than its Hilbert start and improves a
//! clustered cloud.
use ppmlab_clustering::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn clustered_cloud(n: usize, seed: u64) -> Vec<HitpointSite> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let centres: Vec<[f32; 3]> = (0..40)
        .map(|_| [rng.gen_range(0.0..10.0), rng.gen_range(0.0..10.0), 0.0])
        .collect();
    (0..n)
        .map(|i| {
            let c = centres[i % centres.len()];
            HitpointSite {
                position: [
                    c[0] + rng.gen_range(-0.4..0.4),
                    c[1] + rng.gen_range(-0.4..0.4),
                    0.0,
                ],
                object: (i % 2) as u32,
                radius: 0.05,
                normal: [0.0, 0.0, 1.0],
            }
        })
        .collect()
}

#[test]
fn never_worse_and_improves_clustered_cloud() {
    let sites = clustered_cloud(6000, 5);
    let evo = EvolutionaryPartitioner::params(32)
        .seed(9)
        .generations(30)
        .build()
        .unwrap();
    let (layout, rep) = evo.partition_with_report(&sites).unwrap();
    layout.validate(&sites).unwrap();
    let hilbert = CurvePartitioner::hilbert(32)
        .build()
        .unwrap()
        .partition(&sites)
        .unwrap();
    let start = evo.fitness(&hilbert, &sites);
    assert!((rep.start_fitness - start).abs() < 1e-9 * start);
    assert_eq!(rep.history.len(), rep.generations + 1);
    assert!(
        rep.history.windows(2).all(|w| w[1] <= w[0] + 1e-9),
        "elitism: {:?}",
        rep.history
    );
    let end = evo.fitness(&layout, &sites);
    assert!((end - rep.best_fitness).abs() < 1e-6 * end);
    assert!(end <= start * 0.95, "only {start} -> {end}");
    assert_eq!(evo.fitness_history(), rep.history);
    // photon-weighted fitness also never gets worse
    let grids = grids_from_sites(&sites, 16);
    let photons: Vec<PhotonSite> = sites
        .iter()
        .step_by(3)
        .map(|s| PhotonSite {
            position: s.position,
            object: s.object,
            side: ppmlab_clustering::lit_side::pack_side([0.0, 0.0, -1.0], [0.0, 0.0, 1.0]),
        })
        .collect();
    let evo = EvolutionaryPartitioner::params(32)
        .generations(5)
        .photon_counts(PhotonCellCounts::new(&photons, &grids))
        .build()
        .unwrap();
    let (layout, rep) = evo.partition_with_report(&sites).unwrap();
    layout.validate(&sites).unwrap();
    assert!(rep.best_fitness <= rep.start_fitness);
}

#[test]
fn deterministic_by_generations() {
    let sites = clustered_cloud(3000, 1);
    let run = |seed| {
        EvolutionaryPartitioner::params(16)
            .seed(seed)
            .generations(10)
            .build()
            .unwrap()
            .partition(&sites)
            .unwrap()
            .slots
    };
    assert_eq!(run(4), run(4));
}
