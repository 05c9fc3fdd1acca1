//! Prints layout statistics of every partitioner on a synthetic Cornell-box hitpoint cloud.
//!
//! `cargo run --release -p ppmlab-clustering --example stats -- [width] [height] [evo_seconds]`

use ppmlab_clustering::synthetic::{cornell_hitpoints, cornell_photons};
use ppmlab_clustering::*;
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let width: usize = args.get(1).map_or(Ok(1920), |s| s.parse())?;
    let height: usize = args.get(2).map_or(Ok(1080), |s| s.parse())?;
    let evo_s: f64 = args.get(3).map_or(Ok(30.0), |s| s.parse())?;
    let t = Instant::now();
    let sites = cornell_hitpoints(width, height, 4.0);
    let photons = cornell_photons(100_000, 1);
    println!(
        "{} hitpoints, {} photons (generated in {:.0} ms)",
        sites.len(),
        photons.len(),
        t.elapsed().as_secs_f64() * 1e3
    );
    let cfg = PartitionerConfig {
        time_budget_s: Some(evo_s),
        ..PartitionerConfig::default()
    };
    let grids = grids_from_sites(&sites, cfg.grid_divisions);
    let reg = Registry::with_builtins();
    let mut all = Vec::new();
    for name in reg.names() {
        let t = Instant::now();
        let layout = if name == "evolutionary" {
            let evo = EvolutionaryPartitioner::params(cfg.workgroup)
                .seed(cfg.seed)
                .grid_divisions(cfg.grid_divisions)
                .generations(usize::MAX)
                .time_budget_s(evo_s)
                .build()?;
            let (layout, rep) = evo.partition_with_report(&sites)?;
            let hit5 = rep
                .history
                .iter()
                .zip(&rep.history_s)
                .find(|(f, _)| **f <= 0.95 * rep.start_fitness);
            println!(
                "evolutionary: {} generations in {:.1} s, fitness {:.2} -> {:.2} ({:+.1} %), accepted {}/{}; -5 % reached after {}",
                rep.generations,
                rep.elapsed_s,
                rep.start_fitness,
                rep.best_fitness,
                (rep.best_fitness / rep.start_fitness - 1.0) * 100.0,
                rep.accepted,
                rep.proposals,
                hit5.map_or("never".to_string(), |(_, s)| format!("{s:.2} s")),
            );
            layout
        } else {
            reg.build(&name, &cfg)?.partition(&sites)?
        };
        let ms = t.elapsed().as_secs_f64() * 1e3;
        layout.validate(&sites)?;
        all.push(LayoutStats::compute(
            &layout,
            &sites,
            &grids,
            Some(&photons),
            ms,
            &name,
        ));
    }
    let base = all
        .iter()
        .find(|s| s.partitioner == "hilbert")
        .cloned()
        .unwrap_or_else(|| all[0].clone());
    println!(
        "{:<16} {:>9} {:>8} {:>10} {:>12} {:>11} {:>10}",
        "partitioner", "fillers%", "groups", "cells/hp", "tests/hp", "vs hilbert", "build ms"
    );
    for s in &all {
        println!(
            "{:<16} {:>9.2} {:>8} {:>10.2} {:>12.1} {:>11.3} {:>10.0}",
            s.partitioner,
            s.filler_ratio * 100.0,
            s.workgroups,
            s.mean_cells_per_hitpoint,
            s.predicted_tests_per_hitpoint.unwrap_or(f64::NAN),
            s.relative_to(&base),
            s.build_ms
        );
    }
    println!(
        "ideal tests per hitpoint (photons within R): {:.2}",
        all[0].ideal_tests_per_hitpoint.unwrap_or(f64::NAN)
    );
    Ok(())
}
