//! What the model counts for one launch of a rung over a layout: per-lane work, the SIMT issue
//! it costs, staging through local memory and global-memory segments, summed over warps.
//!
//! Units. A *trip* is one iteration of a rung's innermost photon loop by one lane (one distance
//! test: the device's COUNT_TEST). A warp *step* is one iteration of that loop issued for a
//! warp; it costs S lane-slots whether or not every lane is active. Loops nest and diverge:
//! the warp executes the k-th iteration of a loop for every lane that has one, and an inner
//! loop reconverges at its end (immediate post-dominator reconvergence, Fung et al., MICRO
//! 2007), so the steps of a loop nest are Σ over the outer iterations of the largest inner trip
//! count among the lanes active in it.

use serde::Serialize;
use std::ops::{AddAssign, SubAssign};

/// Global-memory load instructions of one kind, counted per warp: how many warp instructions,
/// and how many distinct 32-byte and 128-byte segments their active lanes touch (a warp-uniform
/// load is one segment: a broadcast).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Loads {
    /// Warp-level load instructions issued.
    pub insts: u64,
    /// Distinct 32-byte segments, summed over those instructions.
    pub seg32: u64,
    /// Distinct 128-byte segments, summed over those instructions.
    pub seg128: u64,
}

impl Loads {
    /// Adds `n` instructions touching `s32` and `s128` segments in all.
    #[inline]
    pub fn add(&mut self, n: u64, s32: u64, s128: u64) {
        self.insts += n;
        self.seg32 += s32;
        self.seg128 += s128;
    }

    /// 32-byte segments per instruction (0 when none).
    pub fn seg32_per_inst(&self) -> f64 {
        if self.insts == 0 {
            0.0
        } else {
            self.seg32 as f64 / self.insts as f64
        }
    }
}

impl AddAssign for Loads {
    fn add_assign(&mut self, o: Loads) {
        self.insts += o.insts;
        self.seg32 += o.seg32;
        self.seg128 += o.seg128;
    }
}

impl SubAssign for Loads {
    fn sub_assign(&mut self, o: Loads) {
        self.insts -= o.insts;
        self.seg32 -= o.seg32;
        self.seg128 -= o.seg128;
    }
}

/// Global-memory loads by what they read and how the warp's lanes address them.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct MemoryCounts {
    /// Hitpoint fields (prologue and the gather-only finish), coalesced along slots; 64-byte
    /// records, so a 16-byte field of 32 lanes touches 32 segments of 32 B and 16 of 128 B.
    pub hitpoint: Loads,
    /// Photon loads that every active lane of the warp makes at the same address (naive; the
    /// sorted rungs when the warp's valid lanes share one object): one broadcast segment.
    pub photon_uniform: Loads,
    /// Photon loads at lane-dependent addresses (grid-thread; photon-sorted warps that mix
    /// objects): the distinct segments of the active lanes.
    pub photon_scattered: Loads,
    /// Coalesced tile loads of the staged rungs (lane i loads photon t0 + i).
    pub staging: Loads,
    /// Range-table reads: obj_start (sorted rungs), cell_start (grid rungs), the group's
    /// object id and grid header.
    pub table: Loads,
    /// Photon power loads on a hit (sorted, grid-thread): an upper bound, one instruction and
    /// one segment per lane hit; lanes that hit the same photon in one step share it in reality.
    pub power_on_hit: Loads,
}

impl MemoryCounts {
    /// Every class summed.
    pub fn total(&self) -> Loads {
        let mut t = self.hitpoint;
        t += self.photon_uniform;
        t += self.photon_scattered;
        t += self.staging;
        t += self.table;
        t += self.power_on_hit;
        t
    }
}

impl AddAssign for MemoryCounts {
    fn add_assign(&mut self, o: MemoryCounts) {
        self.hitpoint += o.hitpoint;
        self.photon_uniform += o.photon_uniform;
        self.photon_scattered += o.photon_scattered;
        self.staging += o.staging;
        self.table += o.table;
        self.power_on_hit += o.power_on_hit;
    }
}

impl SubAssign for MemoryCounts {
    fn sub_assign(&mut self, o: MemoryCounts) {
        self.hitpoint -= o.hitpoint;
        self.photon_uniform -= o.photon_uniform;
        self.photon_scattered -= o.photon_scattered;
        self.staging -= o.staging;
        self.table -= o.table;
        self.power_on_hit -= o.power_on_hit;
    }
}

/// The counts of one rung over one layout, summed over all warps and workgroups.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Counters {
    /// GatherMethod name.
    pub rung: String,
    /// Workgroup size W.
    pub workgroup: u64,
    /// SIMD width S (lanes per warp / wavefront).
    pub simd: u64,
    /// Slots launched (workgroups × W), fillers included.
    pub slots: u64,
    /// Real hitpoints.
    pub real: u64,
    /// Workgroups launched.
    pub workgroups: u64,
    /// Warps launched (⌈W/S⌉ per workgroup).
    pub warps: u64,
    /// Photons of the iteration.
    pub photons: u64,
    /// Σ over real lanes of inner-loop trips: the device's per-thread test counter.
    pub tests: u64,
    /// Inner-loop trips of filler lanes (only `naive` runs its loop for fillers).
    pub filler_trips: u64,
    /// Lit-side in-radius pairs of real hitpoints (the ideal: photons that count).
    pub hits: u64,
    /// Warp steps of the inner loop (Σ over warps of, per reconvergent loop instance, the
    /// largest trip count among its active lanes).
    pub inner_steps: u64,
    /// Inner steps at which at least one valid lane's object is the photon's (naive, local:
    /// Σ over warps of the photons of the distinct objects of its valid lanes; = inner_steps
    /// for the other rungs). A kernel that tests the object first and branches (the paper's)
    /// computes the distance only at these steps.
    pub object_match_steps: u64,
    /// `grid`: Σ over warps with a valid lane of their workgroup's staged photons — the inner
    /// steps of a grid kernel in which every lane tests every staged photon (the paper's
    /// reading of §4; ours tests only the lane's own cells).
    pub staged_warp_steps: u64,
    /// S × inner_steps: lane-slots issued to the inner loop.
    pub issued_lane_slots: u64,
    /// Σ over warps of the largest per-lane total trip count: the issue a warp would need if
    /// its lanes' iterations were packed with no reconvergence (a lower bound on inner_steps).
    pub packed_steps: u64,
    /// Warp iterations of the loops around the inner loop: rows of cells (grid rungs), tiles
    /// (local rungs), counted per warp.
    pub outer_steps: u64,
    /// Σ over lanes of their iterations of the loops around the inner loop (rows of cells a
    /// work-item visits, tiles it takes part in): the outer work of a one-lane-at-a-time
    /// execution (PoCL's divergent loops).
    pub lane_outer_steps: u64,
    /// Σ over workgroups of photons staged through local memory (the device counter `staged`
    /// is this × W).
    pub staged: u64,
    /// Σ over workgroups of staged tiles.
    pub tiles: u64,
    /// Σ over workgroups of barriers passed.
    pub barriers: u64,
    /// Warp-level local-memory load instructions (broadcast reads of the staged tile, the grid
    /// rung's box reduction).
    pub local_reads: u64,
    /// Iterations of the grid rung's sequential box reduction (work-item 0, W per workgroup).
    pub reduction_steps: u64,
    /// Global-memory loads.
    pub memory: MemoryCounts,
}

impl Counters {
    /// useful / issued lane-slots of the inner loop, fillers and idle lanes counting as issued
    /// but not useful (1 when nothing was issued).
    pub fn simd_efficiency(&self) -> f64 {
        if self.issued_lane_slots == 0 {
            1.0
        } else {
            self.tests as f64 / self.issued_lane_slots as f64
        }
    }

    /// Tests per real hitpoint.
    pub fn tests_per_hitpoint(&self) -> f64 {
        self.tests as f64 / self.real.max(1) as f64
    }

    /// hits / tests: the share of tests that find a photon that counts.
    pub fn work_efficiency(&self) -> f64 {
        if self.tests == 0 {
            1.0
        } else {
            self.hits as f64 / self.tests as f64
        }
    }

    /// Adds the per-launch sums of `o` (identifiers and sizes are left alone).
    pub fn add_work(&mut self, o: &Counters) {
        self.slots += o.slots;
        self.real += o.real;
        self.workgroups += o.workgroups;
        self.warps += o.warps;
        self.tests += o.tests;
        self.filler_trips += o.filler_trips;
        self.hits += o.hits;
        self.inner_steps += o.inner_steps;
        self.object_match_steps += o.object_match_steps;
        self.staged_warp_steps += o.staged_warp_steps;
        self.issued_lane_slots += o.issued_lane_slots;
        self.packed_steps += o.packed_steps;
        self.outer_steps += o.outer_steps;
        self.lane_outer_steps += o.lane_outer_steps;
        self.staged += o.staged;
        self.tiles += o.tiles;
        self.barriers += o.barriers;
        self.local_reads += o.local_reads;
        self.reduction_steps += o.reduction_steps;
        self.memory += o.memory;
    }

    /// Removes the per-launch sums of `o`, which must be part of `self` (a workgroup counted
    /// into it): the inverse of [`Counters::add_work`].
    pub fn sub_work(&mut self, o: &Counters) {
        self.slots -= o.slots;
        self.real -= o.real;
        self.workgroups -= o.workgroups;
        self.warps -= o.warps;
        self.tests -= o.tests;
        self.filler_trips -= o.filler_trips;
        self.hits -= o.hits;
        self.inner_steps -= o.inner_steps;
        self.object_match_steps -= o.object_match_steps;
        self.staged_warp_steps -= o.staged_warp_steps;
        self.issued_lane_slots -= o.issued_lane_slots;
        self.packed_steps -= o.packed_steps;
        self.outer_steps -= o.outer_steps;
        self.lane_outer_steps -= o.lane_outer_steps;
        self.staged -= o.staged;
        self.tiles -= o.tiles;
        self.barriers -= o.barriers;
        self.local_reads -= o.local_reads;
        self.reduction_steps -= o.reduction_steps;
        self.memory -= o.memory;
    }
}
