//! The device-side header of the per-object uniform grid (mirrored in `kernels/grid.h`):
//! `ObjectGrid` from the clustering crate plus the object's first cell in the global cell
//! numbering used by the counting sort.

use bytemuck::{Pod, Zeroable};
use ppmlab_clustering::ObjectGrid;

/// One object's grid as the kernels read it.
#[repr(C, align(16))]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GridHeader {
    /// Grid minimum (xyz) and cell width (w).
    pub min_w: [f32; 4],
    /// Cells per axis.
    pub dims: [u32; 3],
    /// Index of the object's first cell in the global cell numbering.
    pub base: u32,
    /// The axis rows of consecutive cells run along (`ObjectGrid::row_axis`).
    pub row_axis: u32,
    /// Cell width along the row axis (`ObjectGrid::row_width`).
    pub row_width: f32,
    /// Padding to 16 bytes.
    pub _pad: [u32; 2],
}

impl GridHeader {
    /// The header of `g` with global first cell `base`.
    pub fn new(g: &ObjectGrid, base: u32) -> Self {
        GridHeader {
            min_w: [g.min[0], g.min[1], g.min[2], g.cell_width],
            dims: g.dims,
            base,
            row_axis: g.row_axis,
            row_width: g.row_width,
            _pad: [0; 2],
        }
    }
}

/// Headers for all grids and the total number of cells; errors when the cells do not fit u32.
pub fn headers(grids: &[ObjectGrid]) -> anyhow::Result<(Vec<GridHeader>, u32)> {
    let mut base = 0u64;
    let mut out = Vec::with_capacity(grids.len());
    for g in grids {
        out.push(GridHeader::new(g, base as u32));
        base += g.cell_count() as u64;
        if base >= u32::MAX as u64 / 2 {
            anyhow::bail!("--grid-divisions {}: the object grids need {base}+ cells, too many; expected a smaller division factor", g.dims.iter().max().unwrap_or(&0));
        }
    }
    Ok((out, base as u32))
}
