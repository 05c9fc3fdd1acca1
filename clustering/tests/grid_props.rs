//! Property tests of the per-object uniform grid.
use ppmlab_clustering::ObjectGrid;
use proptest::prelude::*;

fn boxes() -> impl Strategy<Value = ([f32; 3], [f32; 3], u32)> {
    // extents may be zero on any axis (flat boxes, single points)
    let ext = prop_oneof![Just(0.0f32), 0.001f32..100.0];
    (
        prop::array::uniform3(-100.0f32..100.0),
        prop::array::uniform3(ext),
        1u32..40,
    )
        .prop_map(|(min, e, n)| (min, [min[0] + e[0], min[1] + e[1], min[2] + e[2]], n))
}

fn lerp(a: [f32; 3], b: [f32; 3], t: [f32; 3]) -> [f32; 3] {
    [0, 1, 2].map(|i| a[i] + (b[i] - a[i]) * t[i])
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn point_lands_in_containing_cell((lo, hi, n) in boxes(), t in prop::array::uniform3(0.0f32..=1.0)) {
        let g = ObjectGrid::new(lo, hi, n);
        prop_assert!(g.cell_width > 0.0);
        prop_assert!(g.dims.iter().all(|&d| d >= 1 && d <= n));
        let p = lerp(lo, hi, t);
        let c = g.cell_of(p);
        let (clo, chi) = g.cell_bounds(c);
        let tol = g.cell_width * 1e-3 + 1e-4;
        for a in 0..3 {
            prop_assert!(c[a] < g.dims[a]);
            prop_assert!(p[a] >= clo[a] - tol && p[a] <= chi[a] + tol, "axis {a}: {p:?} not in {clo:?}..{chi:?}");
        }
    }

    #[test]
    fn max_faces_land_in_last_cell((lo, hi, n) in boxes()) {
        let g = ObjectGrid::new(lo, hi, n);
        let c = g.cell_of(hi);
        prop_assert_eq!(c, [g.dims[0] - 1, g.dims[1] - 1, g.dims[2] - 1]);
        prop_assert_eq!(g.cell_of(lo), [0, 0, 0]);
    }

    #[test]
    fn cell_range_covers_sphere((lo, hi, n) in boxes(), t in prop::array::uniform3(-0.2f32..1.2), rf in 0.0f32..0.5) {
        let g = ObjectGrid::new(lo, hi, n.min(12));
        let x = lerp(lo, hi, t);
        let ext = (0..3).map(|a| hi[a] - lo[a]).fold(0.0f32, f32::max);
        let r = rf * ext;
        let (rlo, rhi) = g.cell_range(x, r);
        for i in 0..g.cell_count() {
            let c = g.cell_from_linear(i);
            let (clo, chi) = g.cell_bounds(c);
            let d2: f32 = (0..3).map(|a| (x[a] - x[a].clamp(clo[a], chi[a])).powi(2)).sum();
            let inside = (0..3).all(|a| c[a] >= rlo[a] && c[a] <= rhi[a]);
            // cells the sphere clearly intersects must be in the range
            let margin = g.cell_width * 1e-3;
            if d2.sqrt() < r - margin {
                prop_assert!(inside, "cell {c:?} at distance {} < r {r} not in {rlo:?}..{rhi:?}", d2.sqrt());
            }
        }
    }

    #[test]
    fn linear_index_round_trips((lo, hi, n) in boxes(), t in prop::array::uniform3(0.0f32..=1.0)) {
        let g = ObjectGrid::new(lo, hi, n);
        let c = g.cell_of(lerp(lo, hi, t));
        let i = g.linear_index(c);
        prop_assert!(i < g.cell_count());
        prop_assert_eq!(g.cell_from_linear(i), c);
    }

    /// Rows along any axis, cut finer along it: the numbering is a bijection onto
    /// 0..cell_count, one row's cells are consecutive, `rows` walks every cell once, a point
    /// lies in its cell, and the cut
    /// multiplies the row axis's cells by at most the split.
    #[test]
    fn turned_and_cut_rows_number_every_cell_once(
        (lo, hi, n) in boxes(), axis in 0u32..3, split in 1u32..=8,
        t in prop::array::uniform3(0.0f32..=1.0),
    ) {
        let plain = ObjectGrid::new(lo, hi, n.min(12));
        let g = plain.with_rows(axis, split);
        let a = axis as usize;
        prop_assert_eq!(g.row_axis, axis);
        prop_assert!(g.dims[a] >= 1 && g.dims[a] <= plain.dims[a] * split);
        for b in (0..3).filter(|&b| b != a) {
            prop_assert_eq!(g.dims[b], plain.dims[b]);
        }
        let mut seen = vec![false; g.cell_count() as usize];
        for i in 0..g.cell_count() {
            let c = g.cell_from_linear(i);
            prop_assert_eq!(g.linear_index(c), i);
            prop_assert!(!std::mem::replace(&mut seen[i as usize], true));
            if c[a] + 1 < g.dims[a] {
                let mut next = c;
                next[a] += 1;
                prop_assert_eq!(g.linear_index(next), i + 1, "a row's cells are consecutive");
            }
        }
        // rows() over the whole grid: every cell once, each row along the row axis.
        let all = g.rows([0; 3], g.dims.map(|d| d - 1));
        let mut covered = vec![false; g.cell_count() as usize];
        for (first, last) in all {
            prop_assert_eq!(last - first + 1, g.dims[a]);
            prop_assert_eq!(g.cell_from_linear(first)[a], 0);
            for i in first..=last {
                prop_assert!(!std::mem::replace(&mut covered[i as usize], true));
            }
        }
        prop_assert!(covered.iter().all(|&c| c));
        let p = lerp(lo, hi, t);
        let c = g.cell_of(p);
        let (clo, chi) = g.cell_bounds(c);
        for b in 0..3 {
            let tol = g.width_along(b) * 1e-3 + 1e-4;
            prop_assert!(p[b] >= clo[b] - tol && p[b] <= chi[b] + tol, "axis {b}: {p:?} not in {clo:?}..{chi:?}");
        }
    }
}

/// A cut never takes the cell count past u32::MAX / 2 (the widest grid has 1024³ cells).
#[test]
fn cut_rows_keep_the_cell_count_in_u32() {
    let wide = ObjectGrid::with_cell_width([0.0; 3], [1.0; 3], 1e-9);
    assert_eq!(wide.dims, [1024; 3]);
    assert_eq!(wide.with_rows(1, 8).dims, [1024; 3], "no room for any cut");
    let half = ObjectGrid::with_cell_width([0.0; 3], [1.0, 1.0, 0.5], 1.0 / 1024.0);
    assert_eq!(half.dims, [1024, 1024, 512]);
    let cut = half.with_rows(1, 8);
    assert_eq!(cut.dims, [1024, 3072, 512], "cut in 3, not 8");
    assert!(cut.cell_count() <= u32::MAX / 2);
}

#[test]
fn degenerate_boxes() {
    let g = ObjectGrid::new([1.0, 2.0, 3.0], [1.0, 2.0, 3.0], 16);
    assert_eq!(g.dims, [1, 1, 1]);
    assert!(g.cell_width > 0.0);
    assert_eq!(g.cell_of([1.0, 2.0, 3.0]), [0, 0, 0]);
    assert_eq!(g.cell_of([5.0, -2.0, 3.0]), [0, 0, 0]);
    let flat = ObjectGrid::new([0.0; 3], [4.0, 0.0, 2.0], 4);
    assert_eq!(flat.dims, [4, 1, 2]);
    assert_eq!(flat.cell_width, 1.0);
    assert_eq!(flat.cell_of([4.0, 0.0, 2.0]), [3, 0, 1]);
    assert_eq!(flat.cell_count(), 8);
    let (lo, hi) = flat.cell_range([2.0, 0.0, 1.0], 0.5);
    assert_eq!((lo, hi), ([1, 0, 0], [2, 0, 1]));
    assert_eq!(ObjectGrid::new([0.0; 3], [1.0; 3], 0).dims, [1, 1, 1]);
}
