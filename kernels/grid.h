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

#endif
