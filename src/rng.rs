//! The one counter-based random-number definition, mirrored bit for bit in `kernels/rng.h`.
//!
//! A sample is a pure function of (seed, stream, index, dimension): no state travels between
//! threads, so the OpenCL backend reproduces the CPU reference's photon paths exactly and a
//! resumed render continues with the same numbers.

/// PCG output permutation used as an integer hash (Jarzynski & Olano 2020, "Hash Functions for
/// GPU Rendering", pcg).
#[inline]
pub fn pcg_hash(input: u32) -> u32 {
    let state = input.wrapping_mul(747_796_405).wrapping_add(2_891_336_453);
    let word = ((state >> ((state >> 28) + 4)) ^ state).wrapping_mul(277_803_737);
    (word >> 22) ^ word
}

/// Stream used by the eye pass (photon passes use the iteration number).
pub const EYE_STREAM: u32 = 0xFFFF_FFFF;
/// Stream used by the reference path tracer's first sample (offset by the sample index).
pub const PATH_STREAM_BASE: u32 = 0x8000_0000;

/// 32 random bits for (seed, stream, index, dim).
#[inline]
pub fn random_u32(seed: u32, stream: u32, index: u32, dim: u32) -> u32 {
    let a = pcg_hash(seed ^ pcg_hash(stream));
    let b = pcg_hash(a ^ index);
    pcg_hash(b ^ dim.wrapping_mul(0x9E37_79B9))
}

/// A uniform float in [0, 1) with 24 random bits.
#[inline]
pub fn random_f32(seed: u32, stream: u32, index: u32, dim: u32) -> f32 {
    (random_u32(seed, stream, index, dim) >> 8) as f32 * (1.0 / 16_777_216.0)
}

/// A cursor over the dimensions of one path: each call takes the next dimension.
#[derive(Clone, Copy, Debug)]
pub struct Sampler {
    seed: u32,
    stream: u32,
    index: u32,
    dim: u32,
}

impl Sampler {
    /// A sampler for path `index` of `stream`, starting at dimension 0.
    pub fn new(seed: u32, stream: u32, index: u32) -> Self {
        Self {
            seed,
            stream,
            index,
            dim: 0,
        }
    }
    /// The next uniform float in [0, 1) (never ends, so it is no `Iterator`).
    #[inline]
    #[allow(clippy::should_implement_trait)]
    pub fn next(&mut self) -> f32 {
        let v = random_f32(self.seed, self.stream, self.index, self.dim);
        self.dim += 1;
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floats_lie_in_unit_interval_and_vary() {
        let mut s = Sampler::new(1, 2, 3);
        let v: Vec<f32> = (0..1000).map(|_| s.next()).collect();
        assert!(v.iter().all(|&x| (0.0..1.0).contains(&x)));
        let mean = v.iter().sum::<f32>() / v.len() as f32;
        assert!((mean - 0.5).abs() < 0.05, "mean {mean}");
    }

    #[test]
    fn different_counters_give_different_numbers() {
        let a = random_u32(7, 0, 0, 0);
        assert_ne!(a, random_u32(8, 0, 0, 0));
        assert_ne!(a, random_u32(7, 1, 0, 0));
        assert_ne!(a, random_u32(7, 0, 1, 0));
        assert_ne!(a, random_u32(7, 0, 0, 1));
    }
}
