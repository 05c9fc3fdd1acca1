//! gather_grid_thread (kernels/gather_grid_thread.cl): each valid lane visits the rows of
//! cells its own sphere box overlaps (v, then u: z, then y for rows along x; grid.h
//! FOR_CELL_ROWS, ObjectGrid::axis_order), reads the row's range [a, b) from cell_start
//! and loads photons a + i from global memory. The loops diverge; the warp runs iteration
//! (kv, ku) of the row loops for the lanes that have one, and the photon loop of that row as
//! long as its longest active lane (reconvergence after each inner loop), the active lanes
//! reading their own addresses (distinct segments per step).

use super::{group_basics, hitpoint_loads, Counters, Ctx, THREAD_FIELDS};
use crate::gpu_model::segments::{stepped_loads, table_entries};
use crate::layout::FILLER;

/// A valid lane: its object, cell range and its grid's axes (row, u, v).
struct Lane {
    object: u32,
    lo: [u32; 3],
    hi: [u32; 3],
    axes: [usize; 3],
}

impl Lane {
    /// Iterations of the outer (v) loop.
    fn nv(&self) -> u32 {
        self.hi[self.axes[2]] - self.lo[self.axes[2]] + 1
    }
    /// Iterations of the inner (u) loop.
    fn nu(&self) -> u32 {
        self.hi[self.axes[1]] - self.lo[self.axes[1]] + 1
    }
}

pub(super) fn group(ctx: &Ctx, g: usize, c: &mut Counters) {
    group_basics(ctx, g, c);
    let slots = ctx.l.group(g);
    let st = &ctx.l.state;
    let cs = &ctx.t.cell_start;
    let mut pairs: Vec<(u32, u32)> = Vec::with_capacity(ctx.l.simd);
    let mut idx_a: Vec<u64> = Vec::with_capacity(ctx.l.simd);
    let mut idx_b: Vec<u64> = Vec::with_capacity(ctx.l.simd);
    for warp in ctx.l.warps() {
        hitpoint_loads(ctx, g, &warp, &THREAD_FIELDS, c);
        let lanes: Vec<Lane> = warp
            .clone()
            .filter(|&k| slots[k] != FILLER)
            .map(|k| {
                let h = &st.sites[slots[k] as usize];
                let gr = &st.grids[h.object as usize];
                let (lo, hi) = gr.cell_range(h.position, h.radius);
                Lane {
                    object: h.object,
                    lo,
                    hi,
                    axes: gr.axis_order(),
                }
            })
            .collect();
        if lanes.is_empty() {
            continue;
        }
        // grids[obj]: two float4 loads of 32-byte headers.
        let objs: Vec<u64> = lanes.iter().map(|l| l.object as u64).collect();
        let mut o = objs.clone();
        o.sort_unstable();
        o.dedup();
        c.memory
            .table
            .add(2, 2 * o.len() as u64, 2 * distinct_128(&o));
        // The global indices of the first and last cell of the lane's row (ku, kv) of its range.
        let row_ends = |l: &Lane, ku: u32, kv: u32| {
            let [_, u, v] = l.axes;
            let gr = &st.grids[l.object as usize];
            let (first, last) = gr.row(l.lo, l.hi, l.lo[u] + ku, l.lo[v] + kv);
            let base = ctx.t.cell_base[l.object as usize] as usize;
            (base + first as usize, base + last as usize)
        };
        c.lane_outer_steps += lanes.iter().map(|l| (l.nv() * l.nu()) as u64).sum::<u64>();
        let max_nv = lanes.iter().map(Lane::nv).max().unwrap_or(0);
        let mut totals = vec![0u64; lanes.len()];
        for kv in 0..max_nv {
            let max_nu = lanes
                .iter()
                .filter(|l| l.nv() > kv)
                .map(Lane::nu)
                .max()
                .unwrap_or(0);
            for ku in 0..max_nu {
                c.outer_steps += 1;
                pairs.clear();
                idx_a.clear();
                idx_b.clear();
                for (li, l) in lanes.iter().enumerate() {
                    if l.nv() <= kv || l.nu() <= ku {
                        continue;
                    }
                    let (first, last) = row_ends(l, ku, kv);
                    let (ia, ib) = (first, last + 1);
                    let (a, b) = (cs[ia], cs[ib]);
                    idx_a.push(ia as u64);
                    idx_b.push(ib as u64);
                    pairs.push((a, b - a));
                    c.tests += (b - a) as u64;
                    totals[li] += (b - a) as u64;
                }
                let (a32, a128) = table_entries(&idx_a);
                let (b32, b128) = table_entries(&idx_b);
                c.memory.table.add(2, a32 + b32, a128 + b128);
                let r = stepped_loads(&mut pairs);
                c.inner_steps += r.steps;
                c.object_match_steps += r.steps;
                c.issued_lane_slots += ctx.simd() * r.steps;
                let class = if pairs.len() <= 1 {
                    &mut c.memory.photon_uniform
                } else {
                    &mut c.memory.photon_scattered
                };
                class.add(r.steps, r.s32, r.s128);
            }
        }
        c.packed_steps += totals.iter().copied().max().unwrap_or(0);
        let hits: u64 = warp.clone().map(|k| ctx.hits_of(slots[k])).sum();
        c.memory.power_on_hit.add(hits, hits, hits);
    }
}

/// Distinct 128-byte segments of 32-byte headers with these (sorted, distinct) indices.
fn distinct_128(o: &[u64]) -> u64 {
    let mut s: Vec<u64> = o.iter().map(|i| i * 32 / 128).collect();
    s.dedup();
    s.len() as u64
}
