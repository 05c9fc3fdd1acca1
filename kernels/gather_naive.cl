/* Rung 0 (paper §3 "naive"): every photon from global memory; the object id is tested too. */
__kernel void gather_naive(__global Hitpoint *hp, uint n_slots, __global const float4 *ppos, __global const float4 *ppow,
                           uint n_photons, GATHER_ARGS) {
    GATHER_THREAD_PROLOGUE();
    /* A filler matches no photon (no object has id 0xFFFFFFFF), so the loop is uniform across
     * the work-group and PoCL can vectorise it across work-items. */
    uint want = valid ? obj : 0xFFFFFFFFu;
    for (uint i = 0u; i < n_photons; i++) {
        float4 p = ppos[i];
        float4 q = ppow[i];
        COUNT_TEST();
        int hit = (as_uint(q.w) == want) & photon_counts(h, r2, r, nh, p);
        m += (uint)hit;
        acc += (float)hit * q.xyz;
    }
    gather_finish(hp, slot, valid, m, acc, n_tests, n_staged, alpha, mode, out_m, out_flux, tests);
}
