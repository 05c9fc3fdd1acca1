//! The photon pass's branch-free helpers on the device give the CPU reference's bits: the side
//! word's octahedral code (kernels/lit_side.h oct_encode against clustering's, its rounding at
//! and beside every half step), and cos_sin_2pi (kernels/sampling.h) in every quadrant and at
//! the quadrant boundaries.
#![cfg(feature = "opencl")]

mod common;

use ppmlab::cl::probe::Probe;
use ppmlab::sampling::cos_sin_2pi;
use ppmlab_clustering::lit_side::oct_encode;
use rand::{Rng, SeedableRng};

/// Values to round: every integer and half step in [-127, 127] with both float neighbours, and
/// random values in that range.
fn round_inputs(rng: &mut rand::rngs::StdRng) -> Vec<f32> {
    let mut v = Vec::new();
    for k in -254i32..=254 {
        let x = k as f32 * 0.5;
        v.extend([x, x.next_up(), x.next_down(), x + 0.25, x - 0.25]);
    }
    v.retain(|x| x.abs() <= 127.0);
    v.extend((0..4096).map(|_| rng.gen_range(-127.0f32..=127.0)));
    v
}

/// Directions: random ones in both hemispheres, the axes both ways (z = +0 and -0), and lattice
/// points whose L1 norm is 127, so that x / |d|₁ · 127 lands on or next to a half step.
fn directions(rng: &mut rand::rngs::StdRng) -> Vec<[f32; 3]> {
    let mut v = Vec::new();
    for _ in 0..20_000 {
        let d: [f32; 3] = [rng.gen(), rng.gen(), rng.gen()].map(|c: f32| c * 2.0 - 1.0);
        if d.iter().any(|c| c.abs() > 1e-3) {
            v.push(d);
        }
    }
    for a in 0..3 {
        for s in [1.0f32, -1.0] {
            let mut d = [0.0f32; 3];
            d[a] = s;
            v.push(d);
            d[2] = if a == 2 { s } else { -0.0 };
            v.push(d);
        }
    }
    for i in (-253i32..=253).step_by(7) {
        for j in (-253i32..=253).step_by(11) {
            let (x, y) = (i as f32 * 0.5, j as f32 * 0.5);
            let z = 127.0 - x.abs() - y.abs();
            if z >= 0.0 {
                v.extend([[x, y, z], [x, y, -z]]);
            }
        }
    }
    v
}

/// u in [0, 1): a sweep of the 24-bit grid the RNG draws from, and the quadrant boundaries
/// with their float neighbours.
fn us() -> Vec<f32> {
    let mut v: Vec<f32> = (0u32..1 << 24)
        .step_by(97)
        .map(|i| i as f32 / 16_777_216.0)
        .collect();
    for b in [0.0f32, 0.25, 0.5, 0.75] {
        v.extend([b, b.next_up()]);
        if b > 0.0 {
            v.push(b.next_down());
        }
    }
    v.push(1.0f32.next_down());
    v
}

#[test]
fn sampling_helpers_match_the_cpu_bit_for_bit() {
    if !common::opencl() {
        return;
    }
    let p = Probe::new(0).expect("OpenCL probe");
    let mut rng = rand::rngs::StdRng::seed_from_u64(0x5a3_91e);
    let (rs, dirs, us) = (round_inputs(&mut rng), directions(&mut rng), us());
    let n = rs.len().max(dirs.len()).max(us.len());
    let at = |v: &Vec<f32>, i: usize| v[i % v.len()];
    let dirs_n: Vec<[f32; 3]> = (0..n).map(|i| dirs[i % dirs.len()]).collect();
    let us_n: Vec<f32> = (0..n).map(|i| at(&us, i)).collect();
    let rs_n: Vec<f32> = (0..n).map(|i| at(&rs, i)).collect();
    let dev = p.sampling(&dirs_n, &us_n, &rs_n).unwrap();
    let (mut bad_oct, mut bad_cs, mut bad_round) = (Vec::new(), Vec::new(), Vec::new());
    for (i, got) in dev.iter().enumerate() {
        let oct = oct_encode(dirs_n[i]);
        if got[0] != oct {
            bad_oct.push((dirs_n[i], got[0], oct));
        }
        let (c, s) = cos_sin_2pi(us_n[i]);
        if [got[1], got[2]] != [c.to_bits(), s.to_bits()] {
            bad_cs.push((us_n[i], [got[1], got[2]], [c.to_bits(), s.to_bits()]));
        }
        let r = rs_n[i].round() as i32;
        if got[3] as i32 != r {
            bad_round.push((rs_n[i], got[3] as i32, r));
        }
    }
    assert!(
        bad_round.is_empty(),
        "round_half_away differs from f32::round: {:?}",
        &bad_round[..bad_round.len().min(8)]
    );
    assert!(
        bad_oct.is_empty(),
        "oct_encode differs (direction, device, cpu): {:?}",
        &bad_oct[..bad_oct.len().min(8)]
    );
    assert!(
        bad_cs.is_empty(),
        "cos_sin_2pi differs (u, device, cpu): {:?}",
        &bad_cs[..bad_cs.len().min(8)]
    );
}
