//! The paper's per-object uniform grid (§4, "uniform grid + clustered hitpoints").
//!
//! Cell width = the longest side of the object's bounding box / n; a point's cell is
//! `floor((p - min) / width)` per axis, computed in `f32` exactly like the OpenCL kernel
//! (kernels/grid.h mirrors this file), then clamped into the grid.

use serde::Serialize;

/// Largest accepted division factor; keeps `cell_count()` inside `u32`.
pub const MAX_DIVISIONS: u32 = 1024;

/// A uniform grid over one object's bounding box.
///
/// ```
/// use ppmlab_clustering::ObjectGrid;
/// // A 10 × 5 × 0 wall, n = 10: cells of width 1, a single layer.
/// let g = ObjectGrid::new([0.0, 0.0, 0.0], [10.0, 5.0, 0.0], 10);
/// assert_eq!(g.dims, [10, 5, 1]);
/// assert_eq!(g.cell_of([3.5, 4.99, 0.0]), [3, 4, 0]);
/// // Points outside the box land in the nearest cell.
/// assert_eq!(g.cell_of([-2.0, 7.0, 0.0]), [0, 4, 0]);
/// assert_eq!(g.cell_range([5.0, 2.0, 0.0], 1.5), ([3, 0, 0], [6, 3, 0]));
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ObjectGrid {
    /// Lower corner of the box.
    pub min: [f32; 3],
    /// Upper corner of the box (the object's; the cells may reach past it on the shorter
    /// axes). Grids that follow R re-divide this box ([`ObjectGrid::with_cell_width`]).
    pub max: [f32; 3],
    /// Edge length of a (cubic) cell; always positive.
    pub cell_width: f32,
    /// Cells per axis, each at least 1.
    pub dims: [u32; 3],
}

/// The box's extent per axis (negative ones as 0) and the longest.
fn extents(min: [f32; 3], max: [f32; 3]) -> ([f32; 3], f32) {
    let ext = [0, 1, 2].map(|a| (max[a] - min[a]).max(0.0));
    (ext, ext[0].max(ext[1]).max(ext[2]))
}

impl ObjectGrid {
    /// Grid over the box `[min, max]` with cell width = longest side / `divisions`
    /// (`divisions` clamped to `1..=MAX_DIVISIONS`); `dims[a] = clamp(ceil(extent[a] / w), 1, n)`.
    /// A zero-extent box gets a tiny positive width and `dims = [1, 1, 1]`.
    pub fn new(min: [f32; 3], max: [f32; 3], divisions: u32) -> Self {
        let n = divisions.clamp(1, MAX_DIVISIONS);
        let (ext, longest) = extents(min, max);
        Self::with_width(min, max, ext, longest / n as f32, n)
    }

    /// Grid over the box `[min, max]` with cells of width `width`, widened where needed so
    /// that no axis has more than [`MAX_DIVISIONS`] cells; `dims[a] = max(ceil(extent[a] /
    /// w), 1)`, so an axis the box is flat along keeps one cell (a plane's grid is 2-D).
    ///
    /// ```
    /// use ppmlab_clustering::ObjectGrid;
    /// let g = ObjectGrid::with_cell_width([0.0; 3], [10.0, 5.0, 0.0], 2.0);
    /// assert_eq!((g.dims, g.cell_width), ([5, 3, 1], 2.0));
    /// // Cells narrower than the box allows are widened to MAX_DIVISIONS per axis.
    /// assert_eq!(ObjectGrid::with_cell_width([0.0; 3], [10.0, 5.0, 0.0], 1e-6).dims[0], 1024);
    /// ```
    pub fn with_cell_width(min: [f32; 3], max: [f32; 3], width: f32) -> Self {
        let (ext, longest) = extents(min, max);
        let w = if width.is_finite() {
            width.max(longest / MAX_DIVISIONS as f32)
        } else {
            longest
        };
        Self::with_width(min, max, ext, w, MAX_DIVISIONS)
    }

    /// The grid of cell width `w` (a tiny positive width where `w` is not a positive normal
    /// number) over the box of extents `ext`, at most `cap` cells per axis.
    fn with_width(min: [f32; 3], max: [f32; 3], ext: [f32; 3], w: f32, cap: u32) -> Self {
        let w = if w.is_finite() && w >= f32::MIN_POSITIVE {
            w
        } else {
            f32::MIN_POSITIVE
        };
        let dims = ext.map(|e| ((e / w).ceil().max(1.0) as u32).min(cap));
        ObjectGrid {
            min,
            max,
            cell_width: w,
            dims,
        }
    }

    /// Cell of `p`: `floor((p - min) / w)` in `f32`, clamped to `[0, dims - 1]` (points on
    /// the max faces land in the last cell, points outside the box in the nearest cell).
    #[inline]
    pub fn cell_of(&self, p: [f32; 3]) -> [u32; 3] {
        let w = self.cell_width;
        [0, 1, 2].map(|a| {
            let f = ((p[a] - self.min[a]) / w).floor().max(0.0); // NaN -> 0
            (f as u32).min(self.dims[a] - 1)
        })
    }

    /// Inclusive cell range of the box `[lo, hi]`, clamped to the grid.
    #[inline]
    pub fn cells_overlapping(&self, lo: [f32; 3], hi: [f32; 3]) -> ([u32; 3], [u32; 3]) {
        (self.cell_of(lo), self.cell_of(hi))
    }

    /// Inclusive cell range of the bounding box of the sphere `(center, radius)`.
    #[inline]
    pub fn cell_range(&self, center: [f32; 3], radius: f32) -> ([u32; 3], [u32; 3]) {
        let lo = center.map(|c| c - radius);
        let hi = center.map(|c| c + radius);
        self.cells_overlapping(lo, hi)
    }

    /// Number of cells in an inclusive range.
    #[inline]
    pub fn range_len(lo: [u32; 3], hi: [u32; 3]) -> u64 {
        (0..3).map(|a| (hi[a] - lo[a] + 1) as u64).product()
    }

    /// Linear cell index `x + dims0 * (y + dims1 * z)`.
    #[inline]
    pub fn linear_index(&self, c: [u32; 3]) -> u32 {
        c[0] + self.dims[0] * (c[1] + self.dims[1] * c[2])
    }

    /// Inverse of [`ObjectGrid::linear_index`].
    #[inline]
    pub fn cell_from_linear(&self, i: u32) -> [u32; 3] {
        let x = i % self.dims[0];
        let yz = i / self.dims[0];
        [x, yz % self.dims[1], yz / self.dims[1]]
    }

    /// Total number of cells.
    pub fn cell_count(&self) -> u32 {
        self.dims[0] * self.dims[1] * self.dims[2]
    }

    /// Lower and upper corner of cell `c`.
    pub fn cell_bounds(&self, c: [u32; 3]) -> ([f32; 3], [f32; 3]) {
        let w = self.cell_width;
        let lo = [0, 1, 2].map(|a| self.min[a] + c[a] as f32 * w);
        let hi = [0, 1, 2].map(|a| self.min[a] + (c[a] + 1) as f32 * w);
        (lo, hi)
    }
}
