//! Space-filling curves and the quantisation they share.
//!
//! * Morton / Z-order: Morton 1966, bit interleaving (x in bit 0, y in bit 1, z in bit 2).
//! * Hilbert: J. Skilling, "Programming the Hilbert curve", AIP Conf. Proc. 707 (2004),
//!   the transpose algorithm (`AxestoTranspose` / `TransposetoAxes`).

use crate::layout::{bounds_of, HitpointSite};

/// Largest number of bits per axis (3 × 21 = 63 bits fit a `u64`).
pub const MAX_BITS: u32 = 21;

/// Maps positions inside a box to integer coordinates in `[0, 2^bits)` with one uniform
/// scale (the box's longest side), so the curve cells stay cubes.
#[derive(Clone, Copy, Debug)]
pub struct Quantiser {
    min: [f32; 3],
    scale: f32,
    max_q: u32,
}

impl Quantiser {
    /// Quantiser over the bounding box of `members` with `bits` per axis (`1..=21`).
    pub fn for_sites(sites: &[HitpointSite], members: &[u32], bits: u32) -> Self {
        let (lo, hi) = bounds_of(sites, members);
        let longest = (0..3).map(|a| hi[a] - lo[a]).fold(0.0f32, f32::max);
        let cells = (1u64 << bits) as f32;
        let scale = if longest > 0.0 && longest.is_finite() {
            cells / longest
        } else {
            0.0
        };
        Quantiser {
            min: lo,
            scale,
            max_q: (1u32 << bits) - 1,
        }
    }

    /// Integer coordinates of `p`, clamped to the quantisation range.
    #[inline]
    pub fn quantise(&self, p: [f32; 3]) -> [u32; 3] {
        [0, 1, 2].map(|a| (((p[a] - self.min[a]) * self.scale).max(0.0) as u32).min(self.max_q))
    }
}

#[inline]
fn spread3(v: u32) -> u64 {
    let mut x = (v & 0x1f_ffff) as u64;
    x = (x | x << 32) & 0x001f_0000_0000_ffff;
    x = (x | x << 16) & 0x001f_0000_ff00_00ff;
    x = (x | x << 8) & 0x100f_00f0_0f00_f00f;
    x = (x | x << 4) & 0x10c3_0c30_c30c_30c3;
    x = (x | x << 2) & 0x1249_2492_4924_9249;
    x
}

#[inline]
fn compact3(v: u64) -> u32 {
    let mut x = v & 0x1249_2492_4924_9249;
    x = (x | x >> 2) & 0x10c3_0c30_c30c_30c3;
    x = (x | x >> 4) & 0x100f_00f0_0f00_f00f;
    x = (x | x >> 8) & 0x001f_0000_ff00_00ff;
    x = (x | x >> 16) & 0x001f_0000_0000_ffff;
    x = (x | x >> 32) & 0x1f_ffff;
    x as u32
}

/// Morton code of the low 21 bits of `x`, `y`, `z` (bit `i` of x → bit `3i`, y → `3i+1`,
/// z → `3i+2`); higher input bits are ignored.
#[inline]
pub fn morton_encode(x: u32, y: u32, z: u32) -> u64 {
    spread3(x) | spread3(y) << 1 | spread3(z) << 2
}

/// Inverse of [`morton_encode`] (bit 63 is ignored).
#[inline]
pub fn morton_decode(code: u64) -> [u32; 3] {
    [compact3(code), compact3(code >> 1), compact3(code >> 2)]
}

/// Hilbert index of `coords` (each `< 2^bits`, `bits` in `1..=21`), after Skilling 2004.
pub fn hilbert_encode(coords: [u32; 3], bits: u32) -> u64 {
    debug_assert!((1..=MAX_BITS).contains(&bits));
    let mut x = coords.map(|c| c & ((1u32 << bits) - 1));
    let m = 1u32 << (bits - 1);
    // Inverse undo (AxestoTranspose)
    let mut q = m;
    while q > 1 {
        let p = q - 1;
        for i in 0..3 {
            if x[i] & q != 0 {
                x[0] ^= p;
            } else {
                let t = (x[0] ^ x[i]) & p;
                x[0] ^= t;
                x[i] ^= t;
            }
        }
        q >>= 1;
    }
    // Gray encode
    for i in 1..3 {
        x[i] ^= x[i - 1];
    }
    let mut t = 0;
    let mut q = m;
    while q > 1 {
        if x[2] & q != 0 {
            t ^= q - 1;
        }
        q >>= 1;
    }
    for v in &mut x {
        *v ^= t;
    }
    // Transpose form: the index's bits are x0, x1, x2 per level, x0 most significant.
    morton_encode(x[2], x[1], x[0])
}

/// Inverse of [`hilbert_encode`].
pub fn hilbert_decode(index: u64, bits: u32) -> [u32; 3] {
    debug_assert!((1..=MAX_BITS).contains(&bits));
    let [a, b, c] = morton_decode(index);
    let mut x = [c, b, a];
    let n = 2u32 << (bits - 1);
    // Gray decode by H ^ (H/2)
    let t = x[2] >> 1;
    for i in (1..3).rev() {
        x[i] ^= x[i - 1];
    }
    x[0] ^= t;
    // Undo excess work
    let mut q = 2u32;
    while q != n {
        let p = q - 1;
        for i in (0..3).rev() {
            if x[i] & q != 0 {
                x[0] ^= p;
            } else {
                let t = (x[0] ^ x[i]) & p;
                x[0] ^= t;
                x[i] ^= t;
            }
        }
        q <<= 1;
    }
    x
}

/// Which curve to order by.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Curve {
    /// Z-order.
    Morton,
    /// Hilbert order.
    Hilbert,
}

/// Sorts `members` (one object's hitpoints) along `curve`, quantised to their own bounding
/// box with `bits` per axis; ties keep the given (pixel) order.
pub fn sort_along(sites: &[HitpointSite], members: &mut [u32], curve: Curve, bits: u32) {
    let q = Quantiser::for_sites(sites, members, bits);
    let mut keyed: Vec<(u64, u32)> = members
        .iter()
        .map(|&i| {
            let c = q.quantise(sites[i as usize].position);
            let k = match curve {
                Curve::Morton => morton_encode(c[0], c[1], c[2]),
                Curve::Hilbert => hilbert_encode(c, bits),
            };
            (k, i)
        })
        .collect();
    keyed.sort_unstable();
    for (m, (_, i)) in members.iter_mut().zip(keyed) {
        *m = i;
    }
}
