//! Work efficiency of every rung on a frozen state: the distance tests per real hitpoint and
//! the photons staged per workgroup, counted on the device by a gather built with COUNT_TESTS,
//! or — for the all-photon and per-object rungs at large sizes, whose counting run would take
//! minutes — computed exactly from the photon counts (every real hitpoint tests every photon, or
//! every photon of its object). The ideal is the device's count of photons that pass the rule.

use crate::backend::Backend;
use crate::cl::OpenClBackend;
use crate::gather_method::GatherMethod;
use crate::pipeline::GatherState;
use ppmlab_clustering::WorkgroupLayout;

/// Per rung: (tests per real hitpoint, staged × W per real hitpoint, counted on the device);
/// and the ideal per real hitpoint.
pub struct RungCounts {
    /// One entry per rung, in the order asked.
    pub per_rung: Vec<Option<(f64, Option<f64>, bool)>>,
    /// Photons that count per real hitpoint.
    pub ideal: Option<f64>,
}

/// Tests per real hitpoint a rung performs, when they follow from the photon counts alone.
fn analytic(g: GatherMethod, state: &GatherState, per_object: &[u64], total: u64) -> Option<f64> {
    let n = state.hitpoints.len().max(1) as f64;
    match g {
        GatherMethod::Naive | GatherMethod::Local => Some(total as f64),
        GatherMethod::PhotonSorted
        | GatherMethod::HitpointSorted
        | GatherMethod::HitpointSortedLocal => Some(
            state
                .hitpoints
                .iter()
                .map(|h| per_object.get(h.object() as usize).copied().unwrap_or(0) as f64)
                .sum::<f64>()
                / n,
        ),
        _ => None,
    }
}

/// Counts every rung of `variants` on `state` with the counting backend `bc`.
pub fn count_rungs(
    bc: &mut OpenClBackend,
    state: &GatherState,
    layout: &WorkgroupLayout,
    variants: &[GatherMethod],
    large: bool,
) -> anyhow::Result<RungCounts> {
    let photons = bc.photon_pass(state.iteration)?;
    let objects = photons
        .iter()
        .map(|p| p.object as usize + 1)
        .max()
        .unwrap_or(0);
    let mut per_object = vec![0u64; objects];
    for p in &photons {
        per_object[p.object as usize] += 1;
    }
    let total = photons.len() as u64;
    drop(photons);
    let mut ideal = None;
    let mut per_rung = Vec::new();
    for &g in variants {
        let exact = analytic(g, state, &per_object, total);
        if large && exact.is_some() {
            per_rung.push(exact.map(|t| (t, None, false)));
            continue;
        }
        bc.set_gather(g);
        bc.freeze(state, layout)?;
        bc.gather_frozen()?;
        let c = bc.last_counts().expect("the counting backend counts");
        let (tests, staged, hits) = c.per_hitpoint();
        if let Some(x) = exact {
            if (x - tests).abs() > 1e-9 * x.max(1.0) {
                eprintln!("warning: {g}: counted {tests} tests per hitpoint, expected {x}");
            }
        }
        ideal = ideal.or(Some(hits));
        per_rung.push(Some((tests, (c.staged > 0).then_some(staged), true)));
    }
    Ok(RungCounts { per_rung, ideal })
}
