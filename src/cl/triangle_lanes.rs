//! The triangles' vertices as the kernels' leaf test reads them (kernels/geometry.h
//! `intersect_leaf4`): 9 rows of `stride` floats, row 3v + a holding coordinate a of vertex v of
//! every triangle in the BVH's order, so four consecutive triangles' coordinate is one float4 load
//! and the ray frame's axes pick rows instead of components. The rows run 4 past the last
//! triangle (zeros), so a load at a leaf's first triangle never reads past the buffer.

use crate::geometry::LEAF_LANES as LANES;
use crate::types::Triangle;

/// The rows and their stride (triangles + [`LANES`]).
pub(super) struct TriangleLanes {
    pub rows: Vec<f32>,
    pub stride: usize,
}

impl TriangleLanes {
    pub fn new(tris: &[Triangle]) -> Self {
        let stride = Self::stride(tris.len());
        let mut rows = vec![0.0f32; 9 * stride];
        for (i, t) in tris.iter().enumerate() {
            for (v, p) in [t.v0, t.v1, t.v2].iter().enumerate() {
                for (a, &c) in p[..3].iter().enumerate() {
                    rows[(3 * v + a) * stride + i] = c;
                }
            }
        }
        Self { rows, stride }
    }

    /// The rows' stride for `triangles` triangles.
    fn stride(triangles: usize) -> usize {
        triangles + LANES
    }

    /// Device bytes of the rows of `triangles` triangles.
    pub fn bytes(triangles: usize) -> usize {
        9 * Self::stride(triangles) * std::mem::size_of::<f32>()
    }
}

#[cfg(test)]
mod tests {
    use super::TriangleLanes;
    use crate::types::Triangle;

    #[test]
    fn row_3v_plus_a_holds_coordinate_a_of_vertex_v_and_the_tail_is_zero() {
        let tri = |k: f32| Triangle {
            v0: [k, k + 0.1, k + 0.2, 9.0],
            v1: [k + 1.0, k + 1.1, k + 1.2, 9.0],
            v2: [k + 2.0, k + 2.1, k + 2.2, 9.0],
            ..Triangle::default()
        };
        let tris = [tri(10.0), tri(20.0), tri(30.0)];
        let l = TriangleLanes::new(&tris);
        assert_eq!(l.stride, 7);
        assert_eq!(l.rows.len(), 9 * 7);
        assert_eq!(l.rows.len() * 4, TriangleLanes::bytes(3));
        for (i, t) in tris.iter().enumerate() {
            for (v, p) in [t.v0, t.v1, t.v2].iter().enumerate() {
                for (a, &c) in p[..3].iter().enumerate() {
                    assert_eq!(l.rows[(3 * v + a) * 7 + i], c);
                }
            }
        }
        for r in 0..9 {
            assert!(l.rows[r * 7 + 3..r * 7 + 7].iter().all(|&c| c == 0.0));
        }
    }
}
