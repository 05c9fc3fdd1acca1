//! Global-memory segments a warp's load touches: the distinct aligned 32-byte and 128-byte
//! blocks among its active lanes' byte ranges (CUDA C Programming Guide, "Device Memory
//! Accesses": a warp's request is split into as many transactions as distinct segments).
//! Buffers are assumed aligned to 128 B.

/// Bytes of one photon record (a float4 of the position or power arrays).
pub const PHOTON_BYTES: u64 = 16;

/// Bytes of one device Hitpoint (kernels/types.h: four float4, the object id and the pixel with
/// its valid bit in the w words of the last two).
pub const HITPOINT_BYTES: u64 = 64;

/// Distinct `seg`-byte segments touched by the byte ranges `[start, start + len)`.
pub fn distinct_segments(ranges: impl Iterator<Item = (u64, u64)>, seg: u64) -> u64 {
    let mut ids: Vec<u64> = Vec::with_capacity(64);
    for (a, len) in ranges {
        if len == 0 {
            continue;
        }
        for s in a / seg..=(a + len - 1) / seg {
            ids.push(s);
        }
    }
    ids.sort_unstable();
    ids.dedup();
    ids.len() as u64
}

/// (32-byte, 128-byte) segments of one field of the hitpoint records of `slots` (global slot
/// indices), `offset` bytes into the record and `size` bytes long.
pub fn hitpoint_field(slots: &[u64], offset: u64, size: u64) -> (u64, u64) {
    let r = || slots.iter().map(|&s| (s * HITPOINT_BYTES + offset, size));
    (distinct_segments(r(), 32), distinct_segments(r(), 128))
}

/// (32-byte, 128-byte) segments of one load of `u32` table entries at `indices`.
pub fn table_entries(indices: &[u64]) -> (u64, u64) {
    let r = || indices.iter().map(|&i| (i * 4, 4));
    (distinct_segments(r(), 32), distinct_segments(r(), 128))
}

/// A loop in which lane-group j reads photon `start_j + i` at step i for `i < trips_j` (one
/// 16-byte load per step): its steps (the largest trip count) and the distinct 32-byte and
/// 128-byte segments summed over its steps. `pairs` holds the distinct (start, trips) of the
/// active lanes (duplicates and order do not matter; it is sorted in place).
///
/// When the ranges are pairwise disjoint (per-object ranges of the sorted photon array), two
/// ranges can share a segment at step i only if the lower one is shorter than a segment (8
/// photons), so steps from 8 on are counted in closed form: one segment per active range.
/// Overlapping ranges (lanes of one row of cells) are counted step by step.
pub fn stepped_loads(pairs: &mut Vec<(u32, u32)>) -> StepLoads {
    pairs.retain(|p| p.1 > 0);
    pairs.sort_unstable();
    pairs.dedup();
    let steps = pairs.iter().map(|p| p.1).max().unwrap_or(0) as u64;
    if steps == 0 {
        return StepLoads::default();
    }
    let disjoint = pairs
        .windows(2)
        .all(|w| w[1].0 as u64 >= w[0].0 as u64 + w[0].1 as u64);
    const CLOSED_FROM: u64 = 128 / PHOTON_BYTES;
    let explicit = if disjoint {
        steps.min(CLOSED_FROM)
    } else {
        steps
    };
    let (mut s32, mut s128) = (0u64, 0u64);
    for i in 0..explicit {
        let (mut last32, mut last128) = (u64::MAX, u64::MAX);
        for &(a, n) in pairs.iter() {
            if (n as u64) <= i {
                continue;
            }
            let byte = (a as u64 + i) * PHOTON_BYTES;
            // Starts ascend and every active lane reads a + i, so segment ids ascend too.
            if byte / 32 != last32 {
                s32 += 1;
                last32 = byte / 32;
            }
            if byte / 128 != last128 {
                s128 += 1;
                last128 = byte / 128;
            }
        }
    }
    if disjoint && steps > explicit {
        let tail: u64 = pairs
            .iter()
            .map(|p| (p.1 as u64).saturating_sub(explicit))
            .sum();
        s32 += tail;
        s128 += tail;
    }
    StepLoads { steps, s32, s128 }
}

/// What [`stepped_loads`] counts.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct StepLoads {
    /// Warp steps (the largest trip count).
    pub steps: u64,
    /// Distinct 32-byte segments summed over the steps.
    pub s32: u64,
    /// Distinct 128-byte segments summed over the steps.
    pub s128: u64,
}

/// (32-byte, 128-byte) segments of a coalesced tile load: lanes `lanes` of a warp load photons
/// `t0 + lane` for `t0 + lane < end` (one contiguous byte range).
#[inline]
pub fn tile_load(t0: u64, lanes: std::ops::Range<u64>, end: u64) -> (u64, u64) {
    let a = t0 + lanes.start;
    let b = (t0 + lanes.end).min(end);
    if b <= a {
        return (0, 0);
    }
    let (first, last) = (a * PHOTON_BYTES, b * PHOTON_BYTES - 1);
    (last / 32 - first / 32 + 1, last / 128 - first / 128 + 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_broadcast_is_one_segment() {
        let (a, b) = table_entries(&[7, 7, 7, 7]);
        assert_eq!((a, b), (1, 1));
    }

    #[test]
    fn hitpoint_fields_of_32_lanes() {
        let slots: Vec<u64> = (0..32).collect();
        // 16-byte field at offset 0 of 64-byte records: 32 lanes, each in its own 32-byte
        // segment (64 l mod 32 = 0); 2048 bytes = 16 segments of 128 B.
        assert_eq!(hitpoint_field(&slots, 0, 16), (32, 16));
        // The object id, the w word of weight (offset 44): one 32-byte segment per lane too.
        assert_eq!(hitpoint_field(&slots, 44, 4), (32, 16));
    }

    #[test]
    fn stepped_loads_closed_form_equals_step_by_step() {
        // Disjoint per-object ranges, some shorter than a segment.
        let base = vec![(0u32, 3u32), (3, 5), (8, 40), (100, 2), (102, 300)];
        let mut p = base.clone();
        let fast = stepped_loads(&mut p);
        // Step by step by brute force.
        let steps = 300u64;
        let (mut s32, mut s128) = (0, 0);
        for i in 0..steps {
            let bytes: Vec<(u64, u64)> = base
                .iter()
                .filter(|p| (p.1 as u64) > i)
                .map(|p| ((p.0 as u64 + i) * 16, 16))
                .collect();
            s32 += distinct_segments(bytes.iter().copied(), 32);
            s128 += distinct_segments(bytes.iter().copied(), 128);
        }
        assert_eq!(fast, StepLoads { steps, s32, s128 });
    }

    #[test]
    fn overlapping_ranges_share_segments() {
        // Two lanes reading the same row from neighbouring starts: at every step both photons
        // lie in one 128-byte segment except when a + i crosses a boundary.
        let mut p = vec![(0u32, 16u32), (1, 16)];
        let r = stepped_loads(&mut p);
        assert_eq!(r.steps, 16);
        // 128 B: steps where photons i and i+1 straddle a multiple of 8: i = 7, 15 -> 2 each.
        assert_eq!(r.s128, 16 + 2);
        // 32 B: photons i and i + 1 share a 32-byte segment only when i is even.
        assert_eq!(r.s32, 8 + 2 * 8);
    }
}
