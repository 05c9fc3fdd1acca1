/* The per-object uniform grid: the mirror of clustering/src/grid.rs (ObjectGrid), bit for bit.
 * GridHeader mirrors src/cl/grid.rs: min (xyz) and cell width (w), dims, the object's first
 * cell in the global cell numbering, and the row axis r with the cell width along it (cells are
 * numbered in rows along r, then u = r + 1, v = r + 2 mod 3: c_r + dims_r (c_u + dims_u c_v)). */
#ifndef PPMLAB_GRID_H
#define PPMLAB_GRID_H

typedef struct {
    float4 min_w;
    uint dims[3];
    uint base;
    uint row_axis;
    float row_w;
    uint pad_[2];
} GridHeader;

inline uint grid_axis(float p, float mn, float w, uint d) {
    float f = fmax(floor((p - mn) / w), 0.0f); /* NaN -> 0 */
    f = fmin(f, (float)(d - 1u));
    return (uint)f;
}

inline uint3 grid_cell_of(GridHeader g, float3 p) {
    float w = g.min_w.w;
    return (uint3)(grid_axis(p.x, g.min_w.x, g.row_axis == 0u ? g.row_w : w, g.dims[0]),
                   grid_axis(p.y, g.min_w.y, g.row_axis == 1u ? g.row_w : w, g.dims[1]),
                   grid_axis(p.z, g.min_w.z, g.row_axis == 2u ? g.row_w : w, g.dims[2]));
}

/* Component a (0, 1, 2) of c. */
inline uint grid_at(uint3 c, uint a) { return a == 0u ? c.x : (a == 1u ? c.y : c.z); }

inline uint grid_linear_index(GridHeader g, uint3 c) {
    uint r = g.row_axis, u = (r + 1u) % 3u, v = (r + 2u) % 3u;
    return grid_at(c, r) + g.dims[r] * (grid_at(c, u) + g.dims[u] * grid_at(c, v));
}

/* Runs the statements for the photon range [a, b) of every row of cells (consecutive cells
 * along the row axis r) of grid g in the cell box [lo, hi] (uint3 or int3, inclusive), rows in
 * v then u order (z then y for rows along x). */
#define FOR_CELL_ROWS(g, lo, hi, cell_start, a, b, ...)                                    \
    {                                                                                     \
        uint3 lo_ = convert_uint3(lo), hi_ = convert_uint3(hi);                           \
        uint r_ = (g).row_axis, u_ = (r_ + 1u) % 3u, v_ = (r_ + 2u) % 3u;                 \
        uint dr_ = (g).dims[r_], du_ = (g).dims[u_];                                      \
        uint rlo_ = grid_at(lo_, r_), rhi_ = grid_at(hi_, r_) + 1u;                       \
        uint ulo_ = grid_at(lo_, u_), uhi_ = grid_at(hi_, u_);                            \
        uint vlo_ = grid_at(lo_, v_), vhi_ = grid_at(hi_, v_);                            \
        for (uint cv_ = vlo_; cv_ <= vhi_; cv_++) {                                       \
            for (uint cu_ = ulo_; cu_ <= uhi_; cu_++) {                                   \
                uint row_ = (g).base + dr_ * (cu_ + du_ * cv_);                           \
                uint a = (cell_start)[row_ + rlo_];                                       \
                uint b = (cell_start)[row_ + rhi_];                                       \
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
