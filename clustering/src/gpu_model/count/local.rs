//! gather_local (kernels/gather_local.cl): the workgroup stages every photon in tiles of W
//! (coalesced loads, a barrier), valid lanes test the whole tile from local memory (two
//! broadcast local reads per step), a second barrier ends the tile.

use super::{
    group_basics, hitpoint_loads, object_match_steps, Counters, Ctx, GROUP_FIELDS, OBJECT,
};
use crate::layout::FILLER;

pub(super) fn group(ctx: &Ctx, g: usize, c: &mut Counters) {
    group_basics(ctx, g, c);
    let n = ctx.l.state.photons.len() as u64;
    let w = ctx.l.workgroup as u64;
    let tiles = n.div_ceil(w);
    c.staged += n;
    c.tiles += tiles;
    c.barriers += 2 * tiles;
    let slots = ctx.l.group(g);
    for (k, warp) in ctx.l.warps().enumerate() {
        let real = warp.clone().filter(|&k| slots[k] != FILLER).count() as u64;
        c.outer_steps += tiles;
        c.lane_outer_steps += tiles * warp.len() as u64;
        if real > 0 {
            c.tests += real * n;
            c.inner_steps += n;
            c.object_match_steps += object_match_steps(ctx, slots, &warp);
            c.packed_steps += n;
            c.issued_lane_slots += ctx.simd() * n;
            c.local_reads += 2 * n;
        }
        c.memory.staging += ctx.staging[0][k];
        let mut fields = GROUP_FIELDS.to_vec();
        fields.push((OBJECT, 4));
        hitpoint_loads(ctx, g, &warp, &fields, c);
    }
}
