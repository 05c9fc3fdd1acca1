/* Beyond the paper, inexact by design: stochastic spatial hashing after Hachisuka & Jensen 2010
 * ("Parallel progressive photon mapping on GPUs"). On the grids that follow R with cells of
 * 2 R (src/cl/adaptive.rs: a hitpoint's box covers at most 2 cells per axis, 8 lookups), each
 * non-empty cell [a, b) keeps one photon, chosen by a hash of (seed, iteration, cell), that
 * stands for all b - a: the hitpoint tests that one and, if it counts, adds b - a photons and
 * (b - a) times its power — an unbiased estimate of the cell's sum, one test per cell. The
 * choice is seeded, so a render is reproducible bit for bit. */
__kernel void gather_stochastic_hash(__global Hitpoint *hp, uint n_slots, __global const float4 *ppos,
                                     __global const float4 *ppow, __global const GridHeader *grids,
                                     __global const uint *cell_start, uint seed, uint iteration, GATHER_ARGS) {
    GATHER_THREAD_PROLOGUE();
    if (valid) {
        GridHeader g = grids[obj];
        uint3 lo = grid_cell_of(g, h - r), hi = grid_cell_of(g, h + r);
        uint dx = g.dims[0], dy = g.dims[1];
        uint key = pcg_hash(seed ^ pcg_hash(iteration));
        for (uint z = lo.z; z <= hi.z; z++) {
            for (uint y = lo.y; y <= hi.y; y++) {
                uint row = g.base + dx * (y + dy * z);
                for (uint x = lo.x; x <= hi.x; x++) {
                    uint a = cell_start[row + x], b = cell_start[row + x + 1u];
                    if (b > a) {
                        uint k = a + pcg_hash(key ^ (row + x)) % (b - a);
                        float4 p = ppos[k];
                        COUNT_TEST();
                        if (photon_counts(h, r2, r, nh, p)) { m += b - a; acc += (float)(b - a) * ppow[k].xyz; }
                    }
                }
            }
        }
    }
    gather_finish(hp, slot, valid, m, acc, n_tests, n_staged, alpha, mode, out_m, out_flux, tests);
}
