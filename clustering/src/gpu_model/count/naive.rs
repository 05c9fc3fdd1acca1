//! gather_naive (kernels/gather_naive.cl): every lane, fillers included (their object id
//! matches nothing, so the loop stays uniform), loops over all n photons; each step loads the
//! same photon's position and power in every lane — two broadcasts.

use super::{group_basics, hitpoint_loads, object_match_steps, Counters, Ctx, THREAD_FIELDS};
use crate::layout::FILLER;

pub(super) fn group(ctx: &Ctx, g: usize, c: &mut Counters) {
    group_basics(ctx, g, c);
    let n = ctx.l.state.photons.len() as u64;
    let slots = ctx.l.group(g);
    for warp in ctx.l.warps() {
        let real = warp.clone().filter(|&k| slots[k] != FILLER).count() as u64;
        let lanes = warp.len() as u64;
        c.tests += real * n;
        c.filler_trips += (lanes - real) * n;
        c.inner_steps += n;
        c.object_match_steps += object_match_steps(ctx, slots, &warp);
        c.packed_steps += n;
        c.issued_lane_slots += ctx.simd() * n;
        c.memory.photon_uniform.add(2 * n, 2 * n, 2 * n);
        hitpoint_loads(ctx, g, &warp, &THREAD_FIELDS, c);
    }
}
