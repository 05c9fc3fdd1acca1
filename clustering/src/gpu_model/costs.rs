//! The instruction mix of each kernel, read off kernels/gather_*.cl: warp instructions issued
//! per counted event (an inner step, a row or tile of the loops around it, a warp's prologue
//! and finish), besides the distance test itself, whose cost comes from the profile; and the
//! dependent memory periods per event (loads issued back to back in one step, such as naive's
//! position and power, wait for one latency, not two). The numbers are counts of the OpenCL C
//! statements' operations (address arithmetic, compares, selects, the lit-side decode of
//! kernels/lit_side.h: 20), not measurements; the fitted test cycles absorb what they miss.

use super::counters::Counters;
use crate::gather_method::GatherMethod;
use serde::Serialize;

/// Whose kernels are priced.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum KernelVariant {
    /// Ours (kernels/gather_*.cl): the lit-side rule on every test; naive and local test every
    /// photon branch-free (the object compare is folded into the hit).
    Ours,
    /// The paper's: no lit-side rule; naive and local compare the object first and skip
    /// the distance for another object's photon (a warp skips when none of its lanes match:
    /// [`Counters::object_match_steps`]); `grid` tests every staged photon in every lane
    /// ([`Counters::staged_warp_steps`]).
    Paper,
}

/// Warp instructions of an all-photon step that the paper's kernel skips (no lane's object
/// matches): loop control, the photon read (naive: two global loads; local: two local reads),
/// the object compare and branch.
pub fn skip_step_insts(rung: GatherMethod) -> f64 {
    LOOP_INSTS
        + 3.0
        + match rung {
            GatherMethod::Naive => 2.0 * 3.0,
            _ => 2.0 * 2.0,
        }
}

/// Lit-side rule (kernels/lit_side.h): two sign extensions, two abs, two subtractions, a
/// compare, two select-multiply pairs, three conversions, a dot product and a compare.
pub const LIT_SIDE_INSTS: f64 = 20.0;

/// Loop control of one iteration: increment, compare, branch.
pub const LOOP_INSTS: f64 = 3.0;

/// Warp instructions of one inner step besides the test, per rung: loop control, the lit side,
/// the photon read (global: load + 64-bit address, 3; local: 2, 3 when indexed j − t0), the
/// object compare (naive, local: 2) and the accumulation (naive: branch-free, 5; else
/// predicated on the hit, 4).
pub fn inner_overhead(rung: GatherMethod) -> f64 {
    LOOP_INSTS
        + LIT_SIDE_INSTS
        + match rung {
            GatherMethod::Naive => 2.0 * 3.0 + 2.0 + 5.0,
            GatherMethod::Local => 2.0 * 2.0 + 2.0 + 4.0,
            GatherMethod::PhotonSorted
            | GatherMethod::HitpointSorted
            | GatherMethod::GridThread
            | GatherMethod::GridAdaptive
            | GatherMethod::StochasticHash => 3.0 + 4.0,
            GatherMethod::HitpointSortedLocal => 2.0 + 4.0,
            GatherMethod::Grid => 3.0 + 4.0,
            // Never priced: Launch::new refuses the rungs it does not model.
            GatherMethod::Scatter | GatherMethod::GridPacket => 0.0,
        }
}

/// Warp instructions of one iteration of the loop around the inner loop, per warp: a tile of
/// the local rungs (stage: two loads, two local stores, addressing, 10; two barriers; loop; the
/// tile length, 2), a row of `grid` (row index 4, two broadcast loads 4, `mine` 7, two
/// predicated loads 4, loop 3), a row step of `grid-thread` (row index 4, two loads 6, loop 3).
pub fn outer_insts(rung: GatherMethod) -> f64 {
    match rung {
        GatherMethod::Local | GatherMethod::HitpointSortedLocal => 10.0 + 2.0 + LOOP_INSTS + 2.0,
        GatherMethod::Grid => 4.0 + 4.0 + 7.0 + 4.0 + LOOP_INSTS,
        GatherMethod::GridThread | GatherMethod::GridAdaptive | GatherMethod::StochasticHash => {
            4.0 + 6.0 + LOOP_INSTS
        }
        _ => 0.0,
    }
}

/// Warp instructions of one staged tile of `grid`, per warp: stage (10), two barriers, the
/// clipped range j0, j1 (4), loop.
pub const GRID_TILE_INSTS: f64 = 10.0 + 2.0 + 4.0 + LOOP_INSTS;

/// Warp instructions of one step of `grid`'s sequential box reduction (work-item 0): seven
/// local loads, seven min/max, addressing, loop.
pub const REDUCTION_STEP_INSTS: f64 = 7.0 + 7.0 + 1.0 + LOOP_INSTS;

/// Warp instructions of a warp's prologue and gather-only finish: field loads and addressing
/// (8), sqrt (4), setup (8), the finish (weight load, three multiplies, stores: 10); `grid`
/// adds the reduction's 7 writes and selects, its 7 reads, two barriers and four cell lookups
/// (18 each), `sorted`/`grid-thread` the range-table reads.
pub fn prologue_insts(rung: GatherMethod) -> f64 {
    let base = 8.0 + 4.0 + 8.0 + 10.0;
    base + match rung {
        GatherMethod::Grid => 14.0 + 7.0 + 2.0 + 4.0 * 18.0,
        GatherMethod::GridThread | GatherMethod::GridAdaptive | GatherMethod::StochasticHash => 6.0,
        GatherMethod::PhotonSorted
        | GatherMethod::HitpointSorted
        | GatherMethod::HitpointSortedLocal => 6.0,
        _ => 0.0,
    }
}

/// Warp instructions of the whole launch, summed over warps, with `test_cycles` per test step.
pub fn warp_instructions(
    c: &Counters,
    rung: GatherMethod,
    test_cycles: f64,
    v: KernelVariant,
) -> f64 {
    let warps_per_group = c.workgroup.div_ceil(c.simd.max(1)) as f64;
    let inner = match v {
        KernelVariant::Ours => c.inner_steps as f64 * (test_cycles + inner_overhead(rung)),
        KernelVariant::Paper => {
            let full = test_cycles + inner_overhead(rung) - LIT_SIDE_INSTS;
            match rung {
                GatherMethod::Naive | GatherMethod::Local => {
                    let m = c.object_match_steps as f64;
                    m * full + (c.inner_steps as f64 - m) * skip_step_insts(rung)
                }
                GatherMethod::Grid => c.staged_warp_steps as f64 * full,
                _ => c.inner_steps as f64 * full,
            }
        }
    };
    let mut insts =
        inner + c.outer_steps as f64 * outer_insts(rung) + c.warps as f64 * prologue_insts(rung);
    if rung == GatherMethod::Grid {
        insts += c.tiles as f64 * warps_per_group * GRID_TILE_INSTS
            + c.reduction_steps as f64 * REDUCTION_STEP_INSTS;
    }
    insts
}

/// Dependent memory periods of the whole launch, summed over warps: each waits for one
/// memory latency. Prologue and finish (2 per warp; the grid rungs and the sorted-local rung
/// add the group object / header lookups, 2), one per inner step that loads from global
/// memory (naive, sorted, grid-thread), one per tile a warp stages, one per row of table reads,
/// and the power loads on a hit (sorted, grid-thread: an upper bound).
pub fn memory_periods(c: &Counters, rung: GatherMethod) -> f64 {
    let warps = c.warps as f64;
    let warps_per_group = c.workgroup.div_ceil(c.simd.max(1)) as f64;
    let tiles_per_warp = c.tiles as f64 * warps_per_group;
    let power = c.memory.power_on_hit.insts as f64;
    2.0 * warps
        + match rung {
            GatherMethod::Naive => c.inner_steps as f64,
            GatherMethod::Local => tiles_per_warp,
            GatherMethod::PhotonSorted | GatherMethod::HitpointSorted => {
                warps + c.inner_steps as f64 + power
            }
            GatherMethod::HitpointSortedLocal => 2.0 * warps + tiles_per_warp,
            GatherMethod::Grid => 2.0 * warps + c.outer_steps as f64 + tiles_per_warp,
            GatherMethod::GridThread
            | GatherMethod::GridAdaptive
            | GatherMethod::StochasticHash => {
                warps + c.outer_steps as f64 + c.inner_steps as f64 + power
            }
            // Never priced: Launch::new refuses the rungs it does not model.
            GatherMethod::Scatter | GatherMethod::GridPacket => 0.0,
        }
}
