//! `ppmlab gpu-model --evolution-check`: the evolutionary searches against bisection on the GPU
//! model's predicted time. For every size and profile: the (1+1) climber and the (μ+λ)
//! population search, each minimising the predicted time of the `--gather` rung for that
//! profile on iteration 0's photons with the same budget (`--generations` × one variation per
//! workgroup), beside the bisection and Hilbert (the searches' start) layouts. Every layout is
//! priced on the photons it was optimised for and on iteration 1's (held out), for every
//! profile.

use super::{Args, Inputs};
use crate::gather_method::DistanceMode;
use crate::settings::RenderSettings;
use ppmlab_clustering::gpu_model::{predicted_ms, GatherMethod, GpuProfile, Model, StateView};
use ppmlab_clustering::{
    EvolutionaryPartitioner, ModelTarget, PhotonSite, Registry, SearchStrategy, WorkgroupLayout,
    FILLER,
};
use std::fmt::Write as _;
use std::sync::Arc;
use std::time::Instant;

/// One layout of the comparison.
struct Row {
    label: String,
    layout: WorkgroupLayout,
    seconds: f64,
}

/// Parses `WxH`.
fn parse_size(v: &str) -> anyhow::Result<(u32, u32)> {
    let bad = || anyhow::anyhow!("--sizes: `{v}` is not WIDTHxHEIGHT (e.g. 320x280)");
    let (w, h) = v.split_once('x').ok_or_else(bad)?;
    let (w, h) = (w.parse().map_err(|_| bad())?, h.parse().map_err(|_| bad())?);
    if w == 0 || h == 0 {
        return Err(bad());
    }
    Ok((w, h))
}

/// Predicted ms of `rung` over `layout` on `model` for each profile.
fn prices(
    model: &Model,
    rung: GatherMethod,
    layout: &WorkgroupLayout,
    profiles: &[GpuProfile],
    manual: bool,
) -> anyhow::Result<Vec<f64>> {
    profiles
        .iter()
        .map(|p| {
            let c = model.count(rung, layout, p.compute.simd_width as usize)?;
            Ok(predicted_ms(&c, rung, manual, p)?)
        })
        .collect()
}

/// Runs the check.
pub fn run(
    a: &Args,
    base: &RenderSettings,
    profiles: &[GpuProfile],
    registry: &Registry,
) -> anyhow::Result<()> {
    let rung = super::parse_rungs(&a.gather)?;
    let [rung] = rung[..] else {
        anyhow::bail!("--evolution-check: give one --gather rung");
    };
    if !rung.needs_layout() {
        anyhow::bail!(
            "--evolution-check: --gather {} does not read the layout",
            rung.name()
        );
    }
    let mut strategies = vec![SearchStrategy::OnePlusOne];
    for v in &a.populations {
        let bad = || anyhow::anyhow!("--populations: `{v}` is not MUxLAMBDA (e.g. 4x8)");
        let (mu, lambda) = v.split_once('x').ok_or_else(bad)?;
        let (mu, lambda): (usize, usize) = (
            mu.parse().map_err(|_| bad())?,
            lambda.parse().map_err(|_| bad())?,
        );
        if mu == 0 || lambda == 0 {
            return Err(bad());
        }
        strategies.push(SearchStrategy::MuPlusLambda {
            mu,
            lambda,
            crossover: 0.5,
        });
    }
    let manual = a.distance == DistanceMode::Manual;
    let scene = Arc::new(crate::scene::file::load_scene(&base.scene)?);
    let mut o = String::new();
    let names: Vec<&str> = profiles.iter().map(|p| p.name.as_str()).collect();
    let _ = writeln!(
        o,
        "Evolutionary search vs bisection: `{}` rung, {}, W = {}, n = {}, {} photon paths, seed {}, {} distance; budget {} generation(s) × one variation per workgroup for each search; predicted ms on iteration 0's photons (optimised on) / iteration 1's (held out).\n",
        rung.name(),
        base.scene,
        base.workgroup,
        base.grid_divisions,
        base.photons,
        a.seed,
        base.distance.name(),
        a.generations
    );
    let mut head = "| size | layout | optimised for | fillers | search s |".to_string();
    for n in &names {
        head.push_str(&format!(" {n} ms | {n} held out |"));
    }
    let _ = writeln!(o, "{head}");
    let _ = writeln!(o, "|{}", "---|".repeat(5 + 2 * names.len()));
    for size in &a.sizes {
        let (width, height) = parse_size(size)?;
        let s = RenderSettings {
            width,
            height,
            ..base.clone()
        };
        let t = Instant::now();
        let inputs = Inputs::build(&scene, &s);
        let held: Vec<PhotonSite> = crate::cpu::photon::photon_pass(&scene, s.seed, 1, s.photons)
            .iter()
            .map(|p| p.site())
            .collect();
        eprintln!(
            "{size}: {} hitpoints, {} photons, state {:.1} s",
            inputs.sites.len(),
            inputs.photons.len(),
            t.elapsed().as_secs_f64()
        );
        let mut rows = Vec::new();
        for part in ["bisection", "hilbert"] {
            let t = Instant::now();
            let layout = inputs.layout(&scene, part, registry)?;
            let seconds = t.elapsed().as_secs_f64();
            rows.push((
                "-".to_string(),
                Row {
                    label: part.into(),
                    layout,
                    seconds,
                },
            ));
        }
        for p in profiles {
            for &strategy in &strategies {
                let evo = EvolutionaryPartitioner::params(s.workgroup)
                    .seed(a.seed as u64)
                    .generations(a.generations)
                    .strategy(strategy)
                    .model(ModelTarget {
                        profile: p.clone(),
                        rung,
                        manual,
                        photons: inputs.photons.clone(),
                        grids: inputs.grids.clone(),
                    })
                    .build()?;
                let (layout, rep) = evo.partition_with_report(&inputs.sites)?;
                let label = format!("evolutionary {}", strategy.label());
                eprintln!(
                    "{size} {label} for {}: {:.3} -> {:.3} ms, {} of {} variations kept, {:.1} s",
                    p.name,
                    rep.start_fitness,
                    rep.best_fitness,
                    rep.accepted + rep.crossovers_accepted,
                    rep.proposals + rep.crossovers,
                    rep.elapsed_s
                );
                rows.push((
                    p.name.clone(),
                    Row {
                        label,
                        layout,
                        seconds: rep.elapsed_s,
                    },
                ));
            }
        }
        let fit = Model::new(inputs.state())?;
        let out = Model::new(StateView {
            photons: &held,
            ..inputs.state()
        })?;
        for (target, r) in &rows {
            let fillers = r.layout.slots.iter().filter(|&&x| x == FILLER).count() as f64
                / r.layout.slots.len().max(1) as f64;
            let a_ms = prices(&fit, rung, &r.layout, profiles, manual)?;
            let b_ms = prices(&out, rung, &r.layout, profiles, manual)?;
            let mut line = format!(
                "| {size} | {} | {target} | {:.1} % | {:.1} |",
                r.label,
                100.0 * fillers,
                r.seconds
            );
            for (x, y) in a_ms.iter().zip(&b_ms) {
                line.push_str(&format!(" {x:.3} | {y:.3} |"));
            }
            let _ = writeln!(o, "{line}");
        }
    }
    print!("{o}");
    Ok(())
}
