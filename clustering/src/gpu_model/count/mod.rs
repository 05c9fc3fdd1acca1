//! The per-warp counting of every rung: one file per kernel, each following its kernel's loop
//! structure (kernels/gather_*.cl) statement by statement. Workgroups are counted in parallel
//! and summed.

mod grid;
mod grid_thread;
mod local;
mod naive;
mod sorted;
mod sorted_local;
mod stochastic_hash;

use super::counters::{Counters, Loads};
use super::segments::hitpoint_field;
use super::state::{Launch, PhotonTables};
use crate::gather_method::GatherMethod;
use crate::layout::{HitpointSite, FILLER};
use rayon::prelude::*;
use std::ops::Range;

/// What every rung's counter reads.
pub(crate) struct Ctx<'a> {
    /// The launch.
    pub l: &'a Launch<'a>,
    /// The sort's range tables (with cells for the grid rungs).
    pub t: &'a PhotonTables,
    /// Photons that count, per site.
    pub hits: &'a [u32],
    /// Staging loads per warp of a workgroup, per object's photon range (hitpoint-sorted-local)
    /// or for all photons (local, entry 0): the same for every workgroup staging that range.
    pub staging: Vec<Vec<Loads>>,
}

impl Ctx<'_> {
    /// The site in a slot, None for a filler.
    #[inline]
    pub fn site(&self, slot_value: u32) -> Option<&HitpointSite> {
        (slot_value != FILLER).then(|| &self.l.state.sites[slot_value as usize])
    }

    /// Photons that count for the site in a slot (0 for a filler).
    #[inline]
    pub fn hits_of(&self, slot_value: u32) -> u64 {
        if slot_value == FILLER {
            0
        } else {
            self.hits[slot_value as usize] as u64
        }
    }

    /// S.
    #[inline]
    pub fn simd(&self) -> u64 {
        self.l.simd as u64
    }
}

/// Counts `launch` with the sort's `tables` and the per-site `hits` (from
/// [`super::ideal::lit_pairs_per_site`]). The grid rungs need `tables` built with cells.
pub fn count(launch: &Launch, tables: &PhotonTables, hits: &[u32]) -> Counters {
    let ctx = context(launch, tables, hits);
    let mut total = (0..launch.workgroups())
        .into_par_iter()
        .fold(Counters::default, |mut c, g| {
            count_group(&ctx, g, &mut c);
            c
        })
        .reduce(Counters::default, |mut a, b| {
            a.add_work(&b);
            a
        });
    total.rung = launch.rung.name().to_string();
    total.workgroup = launch.workgroup as u64;
    total.simd = launch.simd as u64;
    total.photons = launch.state.photons.len() as u64;
    total
}

/// Counts every workgroup of `launch` on its own (in parallel, returned in order): the
/// per-group work whose sum is [`count`]'s (identifiers and sizes left empty). The model
/// objective of the evolutionary partitioner keeps these parts and re-counts only the groups
/// a variation changes.
pub fn count_groups(launch: &Launch, tables: &PhotonTables, hits: &[u32]) -> Vec<Counters> {
    let ctx = context(launch, tables, hits);
    (0..launch.workgroups())
        .into_par_iter()
        .map(|g| {
            let mut c = Counters::default();
            count_group(&ctx, g, &mut c);
            c
        })
        .collect()
}

/// The counting context of a launch: the per-warp staging loads of the photon ranges that a
/// local-memory rung stages (the same for every workgroup staging that range).
fn context<'a>(launch: &'a Launch<'a>, tables: &'a PhotonTables, hits: &'a [u32]) -> Ctx<'a> {
    let w = launch.workgroup as u64;
    let warps: Vec<Range<usize>> = launch.warps().collect();
    let per_warp = |a: u64, b: u64| warps.iter().map(|k| staging_loads(a, b, w, k)).collect();
    let staging = match launch.rung {
        GatherMethod::Local => vec![per_warp(0, launch.state.photons.len() as u64)],
        GatherMethod::HitpointSortedLocal => (0..tables.obj_start.len() - 1)
            .map(|o| {
                let (a, b) = tables.object_range(o as u32);
                per_warp(a as u64, b as u64)
            })
            .collect(),
        _ => Vec::new(),
    };
    Ctx {
        l: launch,
        t: tables,
        hits,
        staging,
    }
}

/// Adds workgroup `g`'s counts to `c`.
fn count_group(ctx: &Ctx, g: usize, c: &mut Counters) {
    match ctx.l.rung {
        GatherMethod::Naive => naive::group(ctx, g, c),
        GatherMethod::Local => local::group(ctx, g, c),
        GatherMethod::PhotonSorted | GatherMethod::HitpointSorted => sorted::group(ctx, g, c),
        GatherMethod::HitpointSortedLocal => sorted_local::group(ctx, g, c),
        GatherMethod::Grid => grid::group(ctx, g, c),
        GatherMethod::GridThread | GatherMethod::GridAdaptive => grid_thread::group(ctx, g, c),
        GatherMethod::StochasticHash => stochastic_hash::group(ctx, g, c),
        // Launch::new refuses the rungs it does not model; nothing beyond the slots is counted.
        GatherMethod::Scatter | GatherMethod::GridPacket => group_basics(ctx, g, c),
    }
}

/// Counts what every workgroup has: its slots, real hitpoints, warps, and the hits of its real
/// lanes.
pub(crate) fn group_basics(ctx: &Ctx, g: usize, c: &mut Counters) {
    let slots = ctx.l.group(g);
    c.workgroups += 1;
    c.slots += slots.len() as u64;
    c.warps += ctx.l.workgroup.div_ceil(ctx.l.simd) as u64;
    for &s in slots {
        if s != FILLER {
            c.real += 1;
            c.hits += ctx.hits_of(s);
        }
    }
}

/// Photons of the distinct objects of a warp's valid lanes: the steps of an all-photon loop
/// at which some lane's object matches.
pub(crate) fn object_match_steps(ctx: &Ctx, slots: &[u32], warp: &Range<usize>) -> u64 {
    let mut objs: Vec<u32> = warp
        .clone()
        .filter_map(|k| ctx.site(slots[k]).map(|h| h.object))
        .collect();
    objs.sort_unstable();
    objs.dedup();
    objs.iter()
        .map(|&o| {
            let (a, b) = ctx.t.object_range(o);
            (b - a) as u64
        })
        .sum()
}

/// Global slot indices of a warp's lanes.
pub(crate) fn global_slots(ctx: &Ctx, g: usize, warp: &Range<usize>) -> Vec<u64> {
    let w = ctx.l.workgroup;
    warp.clone().map(|k| (g * w + k) as u64).collect()
}

/// Hitpoint offsets (kernels/types.h): pos_r2, normal_n, weight, the object id (weight's w) and
/// the pixel with the valid bit (tau's w). The crate has no access to the record, so the main
/// crate's src/types.rs holds these equal to `offset_of!` on its `Hitpoint` (which
/// tests/opencl_layout.rs holds equal to the device's offsetof). The position and R².
pub const POS_R2: u64 = 0;
/// The normal and N.
pub const NORMAL_N: u64 = 16;
/// The throughput weight.
pub const WEIGHT: u64 = 32;
/// The coded object id.
pub const OBJECT: u64 = 44;
/// The coded pixel and the valid bit.
pub const VALID: u64 = 60;

/// The hitpoint loads of a prologue (every lane loads `fields`: (offset, bytes)) and of the
/// gather-only finish (valid lanes load the weight).
pub(crate) fn hitpoint_loads(
    ctx: &Ctx,
    g: usize,
    warp: &Range<usize>,
    fields: &[(u64, u64)],
    c: &mut Counters,
) {
    let all = global_slots(ctx, g, warp);
    for &(off, size) in fields {
        let (a, b) = hitpoint_field(&all, off, size);
        c.memory.hitpoint.add(1, a, b);
    }
    let slots = ctx.l.group(g);
    let valid: Vec<u64> = warp
        .clone()
        .filter(|&k| slots[k] != FILLER)
        .map(|k| (g * ctx.l.workgroup + k) as u64)
        .collect();
    if !valid.is_empty() {
        let (a, b) = hitpoint_field(&valid, WEIGHT, 16);
        c.memory.hitpoint.add(1, a, b);
    }
}

/// Fields of GATHER_THREAD_PROLOGUE: valid, pos_r2, object, normal_n.
pub(crate) const THREAD_FIELDS: [(u64, u64); 4] =
    [(VALID, 4), (POS_R2, 16), (OBJECT, 4), (NORMAL_N, 16)];

/// Fields of GATHER_GROUP_PROLOGUE: valid, pos_r2, normal_n.
pub(crate) const GROUP_FIELDS: [(u64, u64); 3] = [(VALID, 4), (POS_R2, 16), (NORMAL_N, 16)];

/// The staging loads of a local-memory rung over photons [a, b) in tiles of W, for the warp
/// covering lanes `warp` (lane i loads photon t0 + i of each array; two arrays).
pub(crate) fn staging_loads(a: u64, b: u64, w: u64, warp: &Range<usize>) -> Loads {
    let mut l = Loads::default();
    let lanes = warp.start as u64..warp.end as u64;
    let mut t0 = a;
    while t0 < b {
        let (s32, s128) = super::segments::tile_load(t0, lanes.clone(), b);
        if s32 > 0 {
            l.add(2, 2 * s32, 2 * s128);
        }
        t0 += w;
    }
    l
}
