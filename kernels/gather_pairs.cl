/* The pair floor (bench-gather): what an exact hitpoint-driven gather cannot avoid. gather_pairs_list
 * walks grid-thread's rows once and lists, per slot, the photons that count (write = 0: their
 * number; write = 1: their indices at the scanned offsets); gather_pairs then visits only those
 * pairs, applying the same rule (each passes: the branch is always taken) and the same update. The
 * in-radius limit prices a counted pair at the naive rung's rate, whose tests almost all fail
 * before the lit-side test; this floor pays the rule, the index and the photon's loads per pair. */
__kernel void gather_pairs_list(__global const Hitpoint *hp, uint n_slots, __global const float4 *ppos,
                                __global const GridHeader *grids, __global const uint *cell_start,
                                uint write, __global uint *counts, __global const uint *offsets,
                                __global uint *pairs) {
    GATHER_THREAD_PROLOGUE();
    uint k = 0u, base = write ? offsets[slot] : 0u;
    if (valid) {
        GridHeader g = grids[obj];
        FOR_PHOTONS_IN_ROWS(g, h, r, cell_start, i,
            if (photon_counts(h, r2, r, nh, ppos[i])) {
                if (write) pairs[base + k] = i;
                k++;
            })
    }
    if (!write) counts[slot] = k;
}

__kernel void gather_pairs(__global Hitpoint *hp, uint n_slots, __global const float4 *ppos, __global const float4 *ppow,
                           __global const uint *offsets, __global const uint *pairs, GATHER_ARGS) {
    GATHER_THREAD_PROLOGUE();
    if (valid) {
        uint a = offsets[slot], b = offsets[slot + 1u];
        for (uint k = a; k < b; k++) {
            uint i = pairs[k];
            float4 p = ppos[i];
            COUNT_TEST();
            if (photon_counts(h, r2, r, nh, p)) { m++; acc += ppow[i].xyz; }
        }
    }
    gather_finish(hp, slot, valid, m, acc, n_tests, n_staged, alpha, mode, out_m, out_flux, tests);
}
