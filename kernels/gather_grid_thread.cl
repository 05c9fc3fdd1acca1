/* Beyond the paper: the same per-object grid, each hitpoint visiting only the rows of cells its
 * own sphere's bounding box overlaps, straight from global memory (no staging, no barriers). */
__kernel void gather_grid_thread(__global Hitpoint *hp, uint n_slots, __global const float4 *ppos, __global const float4 *ppow,
                                 __global const GridHeader *grids, __global const uint *cell_start, GATHER_ARGS) {
    GATHER_THREAD_PROLOGUE();
    if (valid) {
        GridHeader g = grids[obj];
        FOR_PHOTONS_IN_ROWS(g, h, r, cell_start, i,
            float4 p = ppos[i];
            COUNT_TEST();
            if (photon_counts(h, r2, r, nh, p)) { m++; acc += ppow[i].xyz; })
    }
    gather_finish(hp, slot, valid, m, acc, n_tests, n_staged, alpha, mode, out_m, out_flux, tests);
}
