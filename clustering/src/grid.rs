//! The paper's per-object uniform grid (§4, "uniform grid + clustered hitpoints").
//!
//! Cell width = the longest side of the object's bounding box / n; a point's cell is
//! `floor((p - min) / width)` per axis, computed in `f32` exactly like the OpenCL kernel
//! (kernels/grid.h mirrors this file), then clamped into the grid.
//!
//! Cells are numbered in rows of consecutive cells along one axis, the *row axis* (x unless
//! [`ObjectGrid::with_rows`] says otherwise), so a walk reads one photon range per row. A grid
//! may cut its cells finer along the row axis: a row's range costs the same two reads however
//! many cells it spans, so finer cells there cut the photons read and not the rows walked.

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
    /// Edge length of a cell along every axis but the row axis (of a cubic cell unless
    /// [`ObjectGrid::with_rows`] cut it); always positive.
    pub cell_width: f32,
    /// Cells per axis, each at least 1.
    pub dims: [u32; 3],
    /// The axis rows of consecutive cells run along (0 = x, 1 = y, 2 = z).
    pub row_axis: u32,
    /// Edge length of a cell along the row axis (`cell_width` unless [`ObjectGrid::with_rows`]
    /// split it); always positive.
    pub row_width: f32,
}

/// The most pieces [`ObjectGrid::with_rows`] cuts a cell into along the row axis.
pub const MAX_ROW_SPLIT: u32 = 8;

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
            row_axis: 0,
            row_width: w,
        }
    }

    /// This grid with its rows along `axis` (0..3; others are taken as 0) and each cell cut into
    /// `split` (clamped to `1..=MAX_ROW_SPLIT`, and lowered so that the cells stay under
    /// `u32::MAX / 2`) along it: row width = cell width / split, and
    /// `dims[axis] = max(ceil(extent / row width), 1)`, at most `split` times as many as before.
    ///
    /// ```
    /// use ppmlab_clustering::ObjectGrid;
    /// // A 10 × 5 wall in the xz plane, cells of 2: rows along z, each cell cut in 4 along it.
    /// let g = ObjectGrid::with_cell_width([0.0; 3], [10.0, 0.0, 5.0], 2.0).with_rows(2, 4);
    /// assert_eq!((g.dims, g.row_width), ([5, 1, 10], 0.5));
    /// assert_eq!(g.cell_of([3.0, 0.0, 1.2]), [1, 0, 2]);
    /// // Numbered in rows along z: z + dims_z * (x + dims_x * y).
    /// assert_eq!(g.linear_index([1, 0, 2]), 2 + 10 * 1);
    /// ```
    pub fn with_rows(mut self, axis: u32, split: u32) -> Self {
        let axis = if axis < 3 { axis } else { 0 };
        let room = (u32::MAX as u64 / 2) / (self.cell_count() as u64).max(1);
        let split = split.clamp(1, MAX_ROW_SPLIT).min(room.max(1) as u32);
        let a = axis as usize;
        let before = self.dims[a];
        let w = self.cell_width / split as f32;
        let w = if w.is_finite() && w >= f32::MIN_POSITIVE {
            w
        } else {
            self.cell_width
        };
        let e = extents(self.min, self.max).0[a];
        self.dims[a] = ((e / w).ceil().max(1.0) as u32).clamp(1, before.saturating_mul(split));
        self.row_axis = axis;
        self.row_width = w;
        self
    }

    /// The longest side of the box (the lowest axis among equals; a plane's lies in its plane).
    pub fn longest_axis(&self) -> u32 {
        let (e, longest) = extents(self.min, self.max);
        (0..3).find(|&a| e[a] == longest).unwrap_or(0) as u32
    }

    /// The rows of the inclusive cell range `[lo, hi]`: per row, the linear indices of its first
    /// and last cell, rows in v then u order ([`ObjectGrid::axis_order`]; z then y for rows along
    /// x) — the walk of kernels/grid.h `FOR_CELL_ROWS`.
    pub fn rows(&self, lo: [u32; 3], hi: [u32; 3]) -> impl Iterator<Item = (u32, u32)> + '_ {
        let [_, u, v] = self.axis_order();
        (lo[v]..=hi[v]).flat_map(move |cv| (lo[u]..=hi[u]).map(move |cu| self.row(lo, hi, cu, cv)))
    }

    /// The row (cu, cv) of the inclusive cell range `[lo, hi]` (cu, cv: cell coordinates along
    /// the axes u and v of [`ObjectGrid::axis_order`]): the linear indices of its first and last
    /// cell, `lo` and `hi` along the row axis.
    pub fn row(&self, lo: [u32; 3], hi: [u32; 3], cu: u32, cv: u32) -> (u32, u32) {
        let [r, u, v] = self.axis_order();
        let mut first = [0u32; 3];
        first[u] = cu;
        first[v] = cv;
        let mut last = first;
        first[r] = lo[r];
        last[r] = hi[r];
        (self.linear_index(first), self.linear_index(last))
    }

    /// The axes of the cell numbering, fastest first: the row axis, then the next two in
    /// cyclic order (x, y, z for rows along x).
    #[inline]
    pub fn axis_order(&self) -> [usize; 3] {
        let r = self.row_axis as usize % 3;
        [r, (r + 1) % 3, (r + 2) % 3]
    }

    /// Cell edge length along `axis`.
    #[inline]
    pub fn width_along(&self, axis: usize) -> f32 {
        if axis == self.row_axis as usize {
            self.row_width
        } else {
            self.cell_width
        }
    }

    /// Cell of `p`: `floor((p - min) / w)` in `f32`, clamped to `[0, dims - 1]` (points on
    /// the max faces land in the last cell, points outside the box in the nearest cell).
    #[inline]
    pub fn cell_of(&self, p: [f32; 3]) -> [u32; 3] {
        [0, 1, 2].map(|a| {
            let f = ((p[a] - self.min[a]) / self.width_along(a))
                .floor()
                .max(0.0); // NaN -> 0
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

    /// Linear cell index in rows along the row axis r, then u, v ([`ObjectGrid::axis_order`]):
    /// `c_r + dims_r * (c_u + dims_u * c_v)` (`x + dims0 * (y + dims1 * z)` for rows along x).
    #[inline]
    pub fn linear_index(&self, c: [u32; 3]) -> u32 {
        let [r, u, v] = self.axis_order();
        c[r] + self.dims[r] * (c[u] + self.dims[u] * c[v])
    }

    /// Inverse of [`ObjectGrid::linear_index`].
    #[inline]
    pub fn cell_from_linear(&self, i: u32) -> [u32; 3] {
        let [r, u, v] = self.axis_order();
        let mut c = [0u32; 3];
        c[r] = i % self.dims[r];
        let uv = i / self.dims[r];
        c[u] = uv % self.dims[u];
        c[v] = uv / self.dims[u];
        c
    }

    /// Total number of cells.
    pub fn cell_count(&self) -> u32 {
        self.dims[0] * self.dims[1] * self.dims[2]
    }

    /// Lower and upper corner of cell `c`.
    pub fn cell_bounds(&self, c: [u32; 3]) -> ([f32; 3], [f32; 3]) {
        let lo = [0, 1, 2].map(|a| self.min[a] + c[a] as f32 * self.width_along(a));
        let hi = [0, 1, 2].map(|a| self.min[a] + (c[a] + 1) as f32 * self.width_along(a));
        (lo, hi)
    }
}
