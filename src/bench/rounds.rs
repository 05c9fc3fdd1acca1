//! Every rung of a state timed in interleaved rounds: round k freezes each rung in turn and times
//! its k-th gather, so a slow spell of a shared machine (on this VM one rung's five consecutive
//! gathers once spread 61–185 ms while its neighbours' did not) falls on all rungs alike and
//! their ratios, measured side by side, hold. A gather shorter than [`WARM_UP_BELOW_MS`] follows
//! one untimed gather on its fresh freeze (the first after a freeze ran 10–25 % slower: first
//! touch, cold caches); a rung whose first gather exceeds the slow limit is timed once. After
//! each round that timed a gather a caller's step runs (the bench times the limit's naive sample
//! there).

use crate::backend::Backend;
use crate::cl::OpenClBackend;
use crate::gather_method::GatherMethod;
use crate::pipeline::{FreezeTimes, GatherState};
use ppmlab_clustering::WorkgroupLayout;

/// Gathers shorter than this (ms) are timed after an untimed one on the same freeze.
pub const WARM_UP_BELOW_MS: f64 = 500.0;

/// One rung to time: the rung, the state and layout it gathers (a subset for the slow rungs).
pub struct RungInput<'a> {
    /// The rung.
    pub gather: GatherMethod,
    /// The state it gathers.
    pub state: &'a GatherState,
    /// The layout of that state.
    pub layout: &'a WorkgroupLayout,
    /// The state is every `subset`-th hitpoint of the full one (1: the full state).
    pub subset: usize,
}

/// One rung's timings (ms, as measured: not scaled to a full state) and its first freeze.
pub struct Timed {
    /// Every timed gather, in round order.
    pub series_ms: Vec<f64>,
    /// What the rung's first freeze loaded.
    pub freeze: FreezeTimes,
}

/// Times every rung of `rungs` on `b` in `samples` interleaved rounds (at least one), running
/// `after_round` on `b` after each round that timed a gather.
pub fn time_rungs(
    b: &mut OpenClBackend,
    rungs: &[RungInput],
    samples: u32,
    slow_ms: f64,
    after_round: &mut dyn FnMut(&mut OpenClBackend) -> anyhow::Result<()>,
) -> anyhow::Result<Vec<Timed>> {
    let mut out: Vec<Timed> = Vec::with_capacity(rungs.len());
    let mut warm = vec![false; rungs.len()];
    for round in 0..samples.max(1) {
        let mut timed_any = false;
        for (i, r) in rungs.iter().enumerate() {
            if round > 0 && out[i].series_ms[0] > slow_ms {
                continue;
            }
            timed_any = true;
            b.set_gather(r.gather);
            let freeze = b.freeze(r.state, r.layout)?;
            if round == 0 {
                let first = b.gather_frozen()?;
                warm[i] = first < WARM_UP_BELOW_MS;
                let t = if warm[i] { b.gather_frozen()? } else { first };
                out.push(Timed {
                    series_ms: vec![t],
                    freeze,
                });
                continue;
            }
            if warm[i] {
                b.gather_frozen()?;
            }
            let t = b.gather_frozen()?;
            out[i].series_ms.push(t);
        }
        if timed_any {
            after_round(b)?;
        }
    }
    Ok(out)
}
