//! gather_sorted (kernels/gather_sorted.cl), for photon-sorted (hitpoints in pixel order) and
//! hitpoint-sorted (the layout): each valid lane reads its object's range from obj_start and
//! loops over it, loading photon a + i at step i. A warp whose valid lanes share one object
//! broadcasts; a warp that mixes objects reads several ranges at once (distinct segments per
//! step), and runs as long as its largest object's range.

use super::{group_basics, hitpoint_loads, Counters, Ctx, THREAD_FIELDS};
use crate::gpu_model::segments::{stepped_loads, table_entries};
use crate::layout::FILLER;

pub(super) fn group(ctx: &Ctx, g: usize, c: &mut Counters) {
    group_basics(ctx, g, c);
    let slots = ctx.l.group(g);
    let mut pairs: Vec<(u32, u32)> = Vec::with_capacity(ctx.l.simd);
    let mut objs: Vec<u64> = Vec::with_capacity(ctx.l.simd);
    for warp in ctx.l.warps() {
        hitpoint_loads(ctx, g, &warp, &THREAD_FIELDS, c);
        pairs.clear();
        objs.clear();
        let mut hits = 0u64;
        for k in warp.clone() {
            let s = slots[k];
            if s == FILLER {
                continue;
            }
            let o = ctx.l.state.sites[s as usize].object;
            let (a, b) = ctx.t.object_range(o);
            c.tests += (b - a) as u64;
            pairs.push((a, b - a));
            objs.push(o as u64);
            hits += ctx.hits_of(s);
        }
        if pairs.is_empty() {
            continue;
        }
        // obj_start[obj] and obj_start[obj + 1].
        let (s32, s128) = table_entries(&objs);
        let next: Vec<u64> = objs.iter().map(|o| o + 1).collect();
        let (t32, t128) = table_entries(&next);
        c.memory.table.add(2, s32 + t32, s128 + t128);
        let r = stepped_loads(&mut pairs);
        c.inner_steps += r.steps;
        c.object_match_steps += r.steps;
        c.packed_steps += r.steps;
        c.issued_lane_slots += ctx.simd() * r.steps;
        let class = if pairs.len() == 1 {
            &mut c.memory.photon_uniform
        } else {
            &mut c.memory.photon_scattered
        };
        class.add(r.steps, r.s32, r.s128);
        c.memory.power_on_hit.add(hits, hits, hits);
    }
}
