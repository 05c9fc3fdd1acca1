//! gather_sorted_local (kernels/gather_sorted_local.cl): the workgroup's object (its first
//! slot's) has photons [a, b); they are staged in tiles of W (coalesced loads, a barrier),
//! valid lanes test each whole tile from local memory (a broadcast read of the position per
//! step, of the power on a hit), a second barrier ends the tile.

use super::{group_basics, hitpoint_loads, Counters, Ctx, GROUP_FIELDS};
use crate::layout::FILLER;

pub(super) fn group(ctx: &Ctx, g: usize, c: &mut Counters) {
    group_basics(ctx, g, c);
    let slots = ctx.l.group(g);
    let w = ctx.l.workgroup as u64;
    // gobj = hp[get_group_id(0) * w].object: the first slot is real in every layout group.
    let gobj = match slots[0] {
        FILLER => ctx.l.group_objects[g],
        s => ctx.l.state.sites[s as usize].object,
    };
    let (a, b) = ctx.t.object_range(gobj);
    let len = (b - a) as u64;
    let tiles = len.div_ceil(w);
    c.staged += len;
    c.tiles += tiles;
    c.barriers += 2 * tiles;
    for (k, warp) in ctx.l.warps().enumerate() {
        hitpoint_loads(ctx, g, &warp, &GROUP_FIELDS, c);
        // The group's object id, then obj_start[gobj] and obj_start[gobj + 1]: broadcasts.
        c.memory.table.add(3, 3, 3);
        c.memory.staging += ctx.staging[gobj as usize][k];
        c.outer_steps += tiles;
        c.lane_outer_steps += tiles * warp.len() as u64;
        let real = warp.clone().filter(|&i| slots[i] != FILLER).count() as u64;
        if real > 0 {
            let hits: u64 = warp.clone().map(|i| ctx.hits_of(slots[i])).sum();
            c.tests += real * len;
            c.inner_steps += len;
            c.object_match_steps += len;
            c.packed_steps += len;
            c.issued_lane_slots += ctx.simd() * len;
            c.local_reads += len + hits;
        }
    }
}
