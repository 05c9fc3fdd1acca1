//! The evolutionary partitioner ((1+1) climber and (μ+λ) population search, on the cell proxy
//! and on the GPU model's predicted time) never ends worse than its Hilbert start, improves a
//! clustered cloud, returns valid layouts and is deterministic for a seed and generation count.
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

/// The fitness of the best of the search's seed layouts (Hilbert, bisection, Morton), built by
/// the partitioners of the same names.
fn best_seed(evo: &EvolutionaryPartitioner, sites: &[HitpointSite], w: usize) -> f64 {
    let layouts = [
        CurvePartitioner::hilbert(w)
            .build()
            .unwrap()
            .partition(sites),
        BisectionPartitioner::params(w)
            .build()
            .unwrap()
            .partition(sites),
        CurvePartitioner::morton(w)
            .build()
            .unwrap()
            .partition(sites),
    ];
    layouts
        .iter()
        .map(|l| evo.fitness(l.as_ref().unwrap(), sites))
        .fold(f64::INFINITY, f64::min)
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
    let start = best_seed(&evo, &sites, 32);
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

/// The GPU model objective on a small synthetic Cornell box: grid rung, GT 750M (DDR3).
fn model_case() -> (Vec<HitpointSite>, ModelTarget) {
    use ppmlab_clustering::gpu_model::{GatherMethod, GpuProfile};
    use ppmlab_clustering::synthetic::{cornell_hitpoints, cornell_photons};
    let sites = cornell_hitpoints(40, 35, 4.0);
    let dir = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../profiles");
    let target = ModelTarget {
        profile: GpuProfile::find("gt750m-ddr3", &[dir]).unwrap(),
        rung: GatherMethod::Grid,
        manual: true,
        photons: cornell_photons(4_000, 3),
        grids: grids_from_sites(&sites, 16),
    };
    (sites, target)
}

fn strategies() -> [SearchStrategy; 2] {
    [
        SearchStrategy::OnePlusOne,
        SearchStrategy::DEFAULT_POPULATION,
    ]
}

#[test]
fn both_strategies_are_deterministic_for_a_seed_and_generation_count() {
    let sites = clustered_cloud(3000, 2);
    let (msites, target) = model_case();
    for s in strategies() {
        let run = |seed| {
            EvolutionaryPartitioner::params(16)
                .seed(seed)
                .generations(6)
                .strategy(s)
                .build()
                .unwrap()
                .partition(&sites)
                .unwrap()
                .slots
        };
        assert_eq!(run(7), run(7), "{s:?}");
        assert_ne!(run(7), run(8), "{s:?}: the seed should matter");
        let model = |seed| {
            EvolutionaryPartitioner::params(32)
                .seed(seed)
                .generations(3)
                .strategy(s)
                .model(target.clone())
                .build()
                .unwrap()
                .partition(&msites)
                .unwrap()
                .slots
        };
        assert_eq!(model(3), model(3), "{s:?} on the model");
    }
}

#[test]
fn the_model_objective_is_exact_valid_and_never_worse_than_the_start() {
    let (sites, target) = model_case();
    for s in strategies() {
        let evo = EvolutionaryPartitioner::params(32)
            .seed(1)
            .generations(4)
            .strategy(s)
            .model(target.clone())
            .build()
            .unwrap();
        let (layout, rep) = evo.partition_with_report(&sites).unwrap();
        layout.validate(&sites).unwrap();
        let real = layout.slots.iter().filter(|&&x| x != FILLER).count();
        assert_eq!(real, sites.len(), "{s:?}: every hitpoint once");
        assert_eq!(layout.fillers(), layout.slots.len() - real);
        // The start is the best seed layout, scored from scratch.
        let start = best_seed(&evo, &sites, 32);
        assert!(start.is_finite() && start > 0.0);
        assert_eq!(rep.start_fitness, start, "{s:?}");
        // The incrementally kept total (sub_work/add_work of changed groups) equals a full
        // recount of the result: integer counters, so the prices are equal to the last bit.
        assert_eq!(evo.fitness(&layout, &sites), rep.best_fitness, "{s:?}");
        assert!(
            rep.history.windows(2).all(|w| w[1] <= w[0]),
            "{s:?}: {:?}",
            rep.history
        );
        assert!(rep.best_fitness <= start, "{s:?}");
        assert!(rep.accepted > 0, "{s:?}: some variation was kept");
    }
}

#[test]
fn the_population_search_recombines() {
    let sites = clustered_cloud(4000, 3);
    let evo = EvolutionaryPartitioner::params(32)
        .seed(5)
        .generations(8)
        .build()
        .unwrap();
    let (layout, rep) = evo.partition_with_report(&sites).unwrap();
    layout.validate(&sites).unwrap();
    assert!(rep.crossovers > 0 && rep.crossovers_accepted > 0, "{rep:?}");
    assert!(rep.best_fitness < rep.start_fitness);
    assert_eq!(evo.name(), "evolutionary");
    let bad = EvolutionaryPartitioner::params(32)
        .strategy(SearchStrategy::MuPlusLambda {
            mu: 0,
            lambda: 4,
            crossover: 0.5,
        })
        .build();
    assert!(bad.unwrap_err().to_string().contains("mu, lambda"));
}
