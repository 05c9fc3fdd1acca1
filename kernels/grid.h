/* The per-object uniform grid: the mirror of clustering/src/grid.rs (ObjectGrid), bit for bit.
 * GridHeader mirrors src/cl/grid.rs: min (xyz) and cell width (w), dims, and the object's first
 * cell in the global cell numbering. */
#ifndef PPMLAB_GRID_H
#define PPMLAB_GRID_H

typedef struct {
    float4 min_w;
    uint dims[3];
    uint base;
} GridHeader;

inline uint grid_axis(float p, float mn, float w, uint d) {
    float f = fmax(floor((p - mn) / w), 0.0f); /* NaN -> 0 */
    f = fmin(f, (float)(d - 1u));
    return (uint)f;
}

inline uint3 grid_cell_of(GridHeader g, float3 p) {
    return (uint3)(grid_axis(p.x, g.min_w.x, g.min_w.w, g.dims[0]),
                   grid_axis(p.y, g.min_w.y, g.min_w.w, g.dims[1]),
                   grid_axis(p.z, g.min_w.z, g.min_w.w, g.dims[2]));
}

inline uint grid_linear_index(GridHeader g, uint3 c) { return c.x + g.dims[0] * (c.y + g.dims[1] * c.z); }

/* Runs the statements for the photon range [a, b) of every row of cells (consecutive x) of grid
 * g in the cell box [lo, hi] (uint3 or int3, inclusive), rows in z then y order. */
#define FOR_CELL_ROWS(g, lo, hi, cell_start, a, b, ...)                                    \
    {                                                                                     \
        uint dx_ = (g).dims[0], dy_ = (g).dims[1];                                        \
        for (uint z_ = (uint)(lo).z; z_ <= (uint)(hi).z; z_++) {                          \
            for (uint y_ = (uint)(lo).y; y_ <= (uint)(hi).y; y_++) {                      \
                uint row_ = (g).base + dx_ * (y_ + dy_ * z_);                             \
                uint a = (cell_start)[row_ + (uint)(lo).x];                               \
                uint b = (cell_start)[row_ + (uint)(hi).x + 1u];                          \
                __VA_ARGS__                                                               \
            }                                                                             \
        }                                                                                 \
    }

/* grid-thread's walk: runs the statements after `i` for every photon index i of the rows of cells
 * that the box h ± r overlaps in grid g (FOR_CELL_ROWS over that box). */
#define FOR_PHOTONS_IN_ROWS(g, h, r, cell_start, i, ...)                                  \
    {                                                                                     \
        uint3 lo_h_ = grid_cell_of((g), (h) - (r)), hi_h_ = grid_cell_of((g), (h) + (r)); \
        FOR_CELL_ROWS(g, lo_h_, hi_h_, cell_start, a_h_, b_h_,                            \
            for (uint i = a_h_; i < b_h_; i++) { __VA_ARGS__ })                           \
    }

#endif
