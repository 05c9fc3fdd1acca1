//! The frozen states a benchmark times every rung on: the initial state (R0, N = 0, τ = 0,
//! iteration 0's photons) and the states after k iterations of one rung (radii shrunk), each
//! gathering iteration k's photons.

use crate::backend::Backend;
use crate::cl::OpenClBackend;
use crate::gather_method::GatherMethod;
use crate::pipeline::GatherState;
use ppmlab_clustering::WorkgroupLayout;

/// The states after each of `after` iterations (0 = the initial state itself), reached by
/// iterating `advance` on backend `b` from `initial`. The states come back in the order of
/// `after`.
pub fn build_states(
    b: &mut OpenClBackend,
    initial: &GatherState,
    layout: &WorkgroupLayout,
    after: &[u32],
    advance: GatherMethod,
) -> anyhow::Result<Vec<GatherState>> {
    let last = after.iter().copied().max().unwrap_or(0);
    let mut at: Vec<(u32, GatherState)> = Vec::new();
    if after.contains(&0) {
        at.push((0, initial.clone()));
    }
    if last > 0 {
        b.set_gather(advance);
        b.prepare(&initial.hitpoints, layout)?;
        for it in 0..last {
            b.iterate(initial.iteration + it)?;
            let k = it + 1;
            if after.contains(&k) {
                at.push((
                    k,
                    GatherState {
                        hitpoints: b.hitpoints()?,
                        iteration: initial.iteration + k,
                        label: format!("after {k} iterations of {advance} on {}", b.name()),
                    },
                ));
            }
        }
    }
    Ok(after
        .iter()
        .map(|k| {
            at.iter()
                .find(|(j, _)| j == k)
                .expect("state built")
                .1
                .clone()
        })
        .collect())
}
