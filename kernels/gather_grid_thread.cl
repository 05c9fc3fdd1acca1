/* Beyond the paper: the same per-object grid, each hitpoint visiting only the rows of cells its
 * own sphere's bounding box overlaps, straight from global memory (no staging, no barriers). */
__kernel void gather_grid_thread(__global Hitpoint *hp, uint n_slots, __global const float4 *ppos, __global const float4 *ppow,
                                 __global const GridHeader *grids, __global const uint *cell_start, GATHER_ARGS) {
    GATHER_THREAD_PROLOGUE();
    if (valid) {
        GridHeader g = grids[obj];
        uint3 lo = grid_cell_of(g, h - r), hi = grid_cell_of(g, h + r);
        uint dx = g.dims[0], dy = g.dims[1];
        for (uint z = lo.z; z <= hi.z; z++) {
            for (uint y = lo.y; y <= hi.y; y++) {
                uint row = g.base + dx * (y + dy * z);
                uint a = cell_start[row + lo.x], b = cell_start[row + hi.x + 1u];
                for (uint i = a; i < b; i++) {
                    float4 p = ppos[i];
                    COUNT_TEST();
                    if (photon_counts(h, r2, r, nh, p)) { m++; acc += ppow[i].xyz; }
                }
            }
        }
    }
    gather_finish(hp, slot, valid, m, acc, n_tests, n_staged, alpha, mode, out_m, out_flux, tests);
}
