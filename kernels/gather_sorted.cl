/* Rungs 2 and 3 (paper §3 "photon sorting", "hitpoint sorting"): only the hitpoint's object's
 * photons, from the per-object ranges of the sorted photon array. The hitpoint-sorted rung runs
 * this kernel over hitpoints laid out one object per workgroup (with fillers). */
__kernel void gather_sorted(__global Hitpoint *hp, uint n_slots, __global const float4 *ppos, __global const float4 *ppow,
                            __global const uint *obj_start, GATHER_ARGS) {
    GATHER_THREAD_PROLOGUE();
    if (valid) {
        uint a = obj_start[obj], b = obj_start[obj + 1u];
        for (uint i = a; i < b; i++) {
            float4 p = ppos[i];
            COUNT_TEST();
            if (photon_counts(h, r2, r, nh, p)) { m++; acc += ppow[i].xyz; }
        }
    }
    gather_finish(hp, slot, valid, m, acc, n_tests, n_staged, alpha, mode, out_m, out_flux, tests);
}
