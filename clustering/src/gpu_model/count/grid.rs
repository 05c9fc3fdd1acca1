//! gather_grid (kernels/gather_grid.cl). The workgroup reduces its valid lanes' box and
//! largest radius (every lane writes 7 values to local memory, a barrier, work-item 0 folds the
//! W entries, a barrier, every lane reads the 7 results); then for each row of cells the box
//! overlaps (uniform loop) it reads the row's photon range [a, b) from cell_start, each lane
//! whose own sphere box covers the row reads its own part [ma, mb), and the range is staged in
//! tiles of W (coalesced loads, a barrier); in a tile a lane tests [max(ma, t0), min(mb, b,
//! t0 + W)) from local memory, and a second barrier ends the tile. The warp issues, per tile,
//! the largest of its lanes' trip counts.

use super::{group_basics, hitpoint_loads, Counters, Ctx, GROUP_FIELDS};
use crate::gpu_model::segments::{table_entries, tile_load};
use crate::layout::FILLER;
use crate::stats::group_cell_range;

pub(super) fn group(ctx: &Ctx, g: usize, c: &mut Counters) {
    group_basics(ctx, g, c);
    let slots = ctx.l.group(g);
    let w = ctx.l.workgroup;
    let sites = ctx.l.state.sites;
    let gobj = match slots[0] {
        FILLER => ctx.l.group_objects[g],
        s => sites[s as usize].object,
    };
    let grid = &ctx.l.state.grids[gobj as usize];
    let members: Vec<u32> = slots.iter().copied().filter(|&s| s != FILLER).collect();
    let warps: Vec<_> = ctx.l.warps().collect();
    // Box reduction: two barriers, W sequential steps of work-item 0 (7 local reads each), and
    // 7 broadcast reads of the result per warp.
    c.barriers += 2;
    c.reduction_steps += w as u64;
    c.local_reads += 7 * w as u64 + 7 * warps.len() as u64;
    for warp in &warps {
        hitpoint_loads(ctx, g, warp, &GROUP_FIELDS, c);
        // hp[group * w].object and the two float4 of the grid header: broadcasts.
        c.memory.table.add(3, 3, 3);
    }
    if members.is_empty() {
        return; // `any` is false: no rows.
    }
    let (glo, ghi) = group_cell_range(grid, sites, &members);
    let live_warps = warps
        .iter()
        .filter(|k| slots[k.start..k.end].iter().any(|&s| s != FILLER))
        .count() as u64;
    // Each lane's own cell range (None for fillers: `mine` is false in every row).
    let own: Vec<Option<([u32; 3], [u32; 3])>> = slots
        .iter()
        .map(|&s| ctx.site(s).map(|h| grid.cell_range(h.position, h.radius)))
        .collect();
    let base = ctx.t.cell_base[gobj as usize] as usize;
    let cs = &ctx.t.cell_start;
    let [dx, dy, _] = grid.dims.map(|d| d as usize);
    let mut tile_max: Vec<u32> = Vec::new();
    let mut idx: Vec<u64> = Vec::with_capacity(2 * ctx.l.simd);
    for z in glo[2]..=ghi[2] {
        for y in glo[1]..=ghi[1] {
            let row = base + dx * (y as usize + dy * z as usize);
            let (a, b) = (cs[row + glo[0] as usize], cs[row + ghi[0] as usize + 1]);
            let len = (b - a) as u64;
            let tiles = len.div_ceil(w as u64) as usize;
            c.staged += len;
            c.staged_warp_steps += len * live_warps;
            c.tiles += tiles as u64;
            c.barriers += 2 * tiles as u64;
            // Every work-item runs the row and its tiles (uniform loops).
            c.lane_outer_steps += (1 + tiles as u64) * w as u64;
            for warp in &warps {
                c.outer_steps += 1;
                // a and b: broadcasts; ma and mb: the covering lanes' own entries.
                c.memory.table.add(2, 2, 2);
                idx.clear();
                tile_max.clear();
                tile_max.resize(tiles, 0);
                for k in warp.clone() {
                    let Some((lo, hi)) = own[k] else { continue };
                    if y < lo[1] || y > hi[1] || z < lo[2] || z > hi[2] {
                        continue;
                    }
                    idx.push((row + lo[0] as usize) as u64);
                    let (ma, mb) = (cs[row + lo[0] as usize], cs[row + hi[0] as usize + 1]);
                    // Tiles t0 = a + t·W overlapping [ma, mb) ∩ [a, b).
                    let (lo_j, hi_j) = (ma.max(a), mb.min(b));
                    if lo_j >= hi_j {
                        continue;
                    }
                    let t_first = ((lo_j - a) as usize) / w;
                    let t_last = ((hi_j - 1 - a) as usize) / w;
                    for (t, m) in tile_max
                        .iter_mut()
                        .enumerate()
                        .take(t_last + 1)
                        .skip(t_first)
                    {
                        let t0 = a + (t * w) as u32;
                        let j0 = ma.max(t0);
                        let j1 = mb.min(b.min(t0 + w as u32));
                        let trips = j1.saturating_sub(j0);
                        *m = (*m).max(trips);
                        if slots[k] != FILLER {
                            c.tests += trips as u64;
                        }
                    }
                }
                if !idx.is_empty() {
                    let (s32, s128) = table_entries(&idx);
                    let next: Vec<u64> = own_next(&own, warp, y, z, row);
                    let (t32, t128) = table_entries(&next);
                    c.memory.table.add(2, s32 + t32, s128 + t128);
                }
                let steps: u64 = tile_max.iter().map(|&m| m as u64).sum();
                c.inner_steps += steps;
                c.object_match_steps += steps;
                c.issued_lane_slots += ctx.simd() * steps;
                c.local_reads += steps;
                for t in 0..tiles {
                    let t0 = a as u64 + (t * w) as u64;
                    let (s32, s128) = tile_load(t0, warp.start as u64..warp.end as u64, b as u64);
                    if s32 > 0 {
                        c.memory.staging.add(2, 2 * s32, 2 * s128);
                    }
                }
            }
        }
    }
    // Power reads on a hit (local memory): at most one per hit.
    let hits: u64 = slots.iter().map(|&s| ctx.hits_of(s)).sum();
    c.local_reads += hits;
    packed(ctx, g, &own, (glo, ghi), gobj, c);
}

/// cell_start indices of the covering lanes' row ends (row + hi.x + 1).
fn own_next(
    own: &[Option<([u32; 3], [u32; 3])>],
    warp: &std::ops::Range<usize>,
    y: u32,
    z: u32,
    row: usize,
) -> Vec<u64> {
    warp.clone()
        .filter_map(|k| own[k])
        .filter(|(lo, hi)| y >= lo[1] && y <= hi[1] && z >= lo[2] && z <= hi[2])
        .map(|(_, hi)| (row + hi[0] as usize + 1) as u64)
        .collect()
}

/// Σ over warps of the largest per-lane test total (the packed bound).
fn packed(
    ctx: &Ctx,
    g: usize,
    own: &[Option<([u32; 3], [u32; 3])>],
    (glo, ghi): ([u32; 3], [u32; 3]),
    gobj: u32,
    c: &mut Counters,
) {
    let _ = g;
    let base = ctx.t.cell_base[gobj as usize] as usize;
    let grid = &ctx.l.state.grids[gobj as usize];
    let cs = &ctx.t.cell_start;
    let [dx, dy, _] = grid.dims.map(|d| d as usize);
    for warp in ctx.l.warps() {
        let mut best = 0u64;
        for k in warp {
            let Some((lo, hi)) = own[k] else { continue };
            let mut t = 0u64;
            for z in lo[2].max(glo[2])..=hi[2].min(ghi[2]) {
                for y in lo[1].max(glo[1])..=hi[1].min(ghi[1]) {
                    let row = base + dx * (y as usize + dy * z as usize);
                    let (a, b) = (cs[row + glo[0] as usize], cs[row + ghi[0] as usize + 1]);
                    let (ma, mb) = (cs[row + lo[0] as usize], cs[row + hi[0] as usize + 1]);
                    t += mb.min(b).saturating_sub(ma.max(a)) as u64;
                }
            }
            best = best.max(t);
        }
        c.packed_steps += best;
    }
}
