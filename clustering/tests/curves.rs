//! Morton and Hilbert curve tests.
use ppmlab_clustering::{hilbert_decode, hilbert_encode, morton_decode, morton_encode};
use proptest::prelude::*;

#[test]
fn morton_bijective_on_small_grid() {
    let bits = 4;
    let n = 1u32 << bits;
    let mut seen = vec![false; 1 << (3 * bits)];
    for z in 0..n {
        for y in 0..n {
            for x in 0..n {
                let code = morton_encode(x, y, z);
                assert!(!std::mem::replace(&mut seen[code as usize], true));
                assert_eq!(morton_decode(code), [x, y, z]);
            }
        }
    }
    assert!(seen.iter().all(|&b| b));
}

#[test]
fn hilbert_bijective_and_face_adjacent() {
    for bits in 1..=4u32 {
        let n = 1u64 << (3 * bits);
        let mut seen = vec![false; n as usize];
        let mut prev: Option<[u32; 3]> = None;
        for i in 0..n {
            let c = hilbert_decode(i, bits);
            assert!(c.iter().all(|&v| v < 1 << bits));
            assert_eq!(hilbert_encode(c, bits), i, "bits {bits} index {i}");
            let lin = (c[0] | c[1] << bits | c[2] << (2 * bits)) as usize;
            assert!(!std::mem::replace(&mut seen[lin], true));
            if let Some(p) = prev {
                let d: u32 = (0..3).map(|a| p[a].abs_diff(c[a])).sum();
                assert_eq!(d, 1, "bits {bits}: {p:?} -> {c:?} not face-adjacent");
            }
            prev = Some(c);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]
    #[test]
    fn morton_agrees_with_zorder(x in 0u32..1 << 21, y in 0u32..1 << 21, z in 0u32..1 << 21) {
        let ours = morton_encode(x, y, z);
        let theirs: u128 = zorder::index_of([x, y, z]);
        prop_assert_eq!(ours as u128, theirs);
        prop_assert_eq!(morton_decode(ours), [x, y, z]);
    }

    #[test]
    fn hilbert_round_trips_21_bits(x in 0u32..1 << 21, y in 0u32..1 << 21, z in 0u32..1 << 21) {
        let h = hilbert_encode([x, y, z], 21);
        prop_assert!(h < 1u64 << 63);
        prop_assert_eq!(hilbert_decode(h, 21), [x, y, z]);
        if h + 1 < 1u64 << 63 {
            let c = hilbert_decode(h + 1, 21);
            let d: u32 = (0..3).map(|a| c[a].abs_diff([x, y, z][a])).sum();
            prop_assert_eq!(d, 1);
        }
    }
}
