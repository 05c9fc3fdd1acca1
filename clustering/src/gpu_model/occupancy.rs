//! Occupancy: how many workgroups (and so warps) a unit keeps resident, limited by its warp,
//! work-item, workgroup, register and local-memory budgets (CUDA C Programming Guide,
//! "Occupancy Calculator"; Hong & Kim's N = #Active_warps_per_SM).

use super::profile::GpuProfile;
use crate::gather_method::GatherMethod;
use serde::Serialize;

/// Local memory a workgroup of the rung allocates, bytes (src/cl/gather.rs: two float4 tiles
/// of W; `grid` also 8·W floats for the box reduction).
pub fn local_bytes(rung: GatherMethod, w: u64) -> u64 {
    match rung {
        GatherMethod::Local | GatherMethod::HitpointSortedLocal => 2 * 16 * w,
        GatherMethod::Grid => 2 * 16 * w + 8 * 4 * w,
        _ => 0,
    }
}

/// Resident workgroups and warps per unit.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Occupancy {
    /// Warps per workgroup, ⌈W/S⌉.
    pub warps_per_block: u64,
    /// Resident workgroups per unit.
    pub blocks_per_unit: u64,
    /// Resident warps per unit (N), at most what the launch has per unit.
    pub active_warps: f64,
    /// The binding limit.
    pub limited_by: &'static str,
}

/// The occupancy of `rung` with workgroups of `w` on `p`, for a launch of `blocks` workgroups.
/// None when one workgroup does not fit a unit.
pub fn occupancy(p: &GpuProfile, rung: GatherMethod, w: u64, blocks: u64) -> Option<Occupancy> {
    let l = p.limits();
    let s = p.compute.simd_width as u64;
    let wpb = w.div_ceil(s);
    let threads = wpb * s;
    let local = local_bytes(rung, w);
    let limits = [
        ("resident warps", l.max_warps as u64 / wpb),
        ("resident work-items", l.max_threads as u64 / threads),
        ("resident workgroups", l.max_blocks as u64),
        (
            "registers",
            l.registers as u64 / (l.registers_per_thread as u64 * threads),
        ),
        (
            "local memory",
            (l.local_memory_bytes as u64)
                .checked_div(local)
                .unwrap_or(u64::MAX),
        ),
    ];
    let (limited_by, per_unit) = limits.iter().copied().min_by_key(|x| x.1)?;
    if per_unit == 0 {
        return None;
    }
    let units = p.compute.units as u64;
    let spread = blocks.div_ceil(units).max(1);
    let (blocks_per_unit, limited_by) = if spread < per_unit {
        (spread, "workgroups in the launch")
    } else {
        (per_unit, limited_by)
    };
    Some(Occupancy {
        warps_per_block: wpb,
        blocks_per_unit,
        active_warps: (blocks_per_unit * wpb) as f64,
        limited_by,
    })
}
