//! gather_stochastic_hash (kernels/gather_stochastic.cl): each valid lane visits the cells its
//! sphere box overlaps (z, y, then x; at most 2 per axis on cells of 2 R), reads each cell's
//! range [a, b) from cell_start and, when the cell holds photons, loads and tests the one the
//! seeded hash picks. The warp runs iteration (kz, ky) of the row loops for the lanes that have
//! one and the x loop as long as its longest active lane; each x step is one table read per
//! active lane and at most one test. Which photon a cell keeps is a hash the model does not
//! draw, so the hits counted are the ideal's (an approximation for the power loads).

use super::{group_basics, hitpoint_loads, Counters, Ctx, THREAD_FIELDS};
use crate::gpu_model::segments::table_entries;
use crate::layout::FILLER;

pub(super) fn group(ctx: &Ctx, g: usize, c: &mut Counters) {
    group_basics(ctx, g, c);
    let slots = ctx.l.group(g);
    let st = &ctx.l.state;
    let cs = &ctx.t.cell_start;
    for warp in ctx.l.warps() {
        hitpoint_loads(ctx, g, &warp, &THREAD_FIELDS, c);
        let lanes: Vec<(u32, [u32; 3], [u32; 3])> = warp
            .clone()
            .filter(|&k| slots[k] != FILLER)
            .map(|k| {
                let h = &st.sites[slots[k] as usize];
                let (lo, hi) = st.grids[h.object as usize].cell_range(h.position, h.radius);
                (h.object, lo, hi)
            })
            .collect();
        if lanes.is_empty() {
            continue;
        }
        c.memory.table.add(2, 2, 2); // the grid header: a broadcast when the warp shares it
        let extent = |l: &(u32, [u32; 3], [u32; 3]), a: usize| l.2[a] - l.1[a] + 1;
        let max_nz = lanes.iter().map(|l| extent(l, 2)).max().unwrap_or(0);
        let mut idx: Vec<u64> = Vec::with_capacity(2 * lanes.len());
        let mut scattered: Vec<u64> = Vec::with_capacity(lanes.len());
        let mut totals = vec![0u64; lanes.len()];
        for kz in 0..max_nz {
            let ny =
                |l: &(u32, [u32; 3], [u32; 3])| if extent(l, 2) > kz { extent(l, 1) } else { 0 };
            let max_ny = lanes.iter().map(ny).max().unwrap_or(0);
            for ky in 0..max_ny {
                c.outer_steps += 1;
                let active: Vec<usize> = (0..lanes.len()).filter(|&i| ny(&lanes[i]) > ky).collect();
                c.lane_outer_steps += active.len() as u64;
                let max_nx = active
                    .iter()
                    .map(|&i| extent(&lanes[i], 0))
                    .max()
                    .unwrap_or(0);
                for kx in 0..max_nx {
                    c.inner_steps += 1;
                    c.issued_lane_slots += ctx.simd();
                    idx.clear();
                    scattered.clear();
                    for &i in &active {
                        let (o, lo, _) = lanes[i];
                        if extent(&lanes[i], 0) <= kx {
                            continue;
                        }
                        let gr = &st.grids[o as usize];
                        let (x, y, z) = (lo[0] + kx, lo[1] + ky, lo[2] + kz);
                        let cell = ctx.t.cell_base[o as usize] as usize
                            + (x + gr.dims[0] * (y + gr.dims[1] * z)) as usize;
                        idx.push(cell as u64);
                        idx.push(cell as u64 + 1);
                        let (a, b) = (cs[cell], cs[cell + 1]);
                        if b > a {
                            c.tests += 1;
                            totals[i] += 1;
                            // The photon the hash picks lies in [a, b); charged at a (16 bytes:
                            // four table entries' worth of address).
                            scattered.push(4 * a as u64);
                        }
                    }
                    let (s32, s128) = table_entries(&idx);
                    c.memory.table.add(1, s32, s128);
                    if !scattered.is_empty() {
                        c.object_match_steps += 1;
                        let (p32, p128) = table_entries(&scattered);
                        c.memory.photon_scattered.add(1, p32, p128);
                    }
                }
            }
        }
        c.packed_steps += totals.iter().copied().max().unwrap_or(0);
        let hits: u64 = warp.clone().map(|k| ctx.hits_of(slots[k])).sum();
        let tests: u64 = totals.iter().sum();
        let on_hit = hits.min(tests);
        c.memory.power_on_hit.add(on_hit, on_hit, on_hit);
    }
}
