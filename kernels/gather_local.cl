/* Rung 1 (paper §3 "local memory"): each workgroup stages tiles of all photons through local
 * memory; every thread tests the tile. */
__kernel void gather_local(__global Hitpoint *hp, uint n_slots, __global const float4 *ppos, __global const float4 *ppow,
                           uint n_photons, GATHER_ARGS, __local float4 *lpos, __local float4 *lpow) {
    GATHER_GROUP_PROLOGUE();
    uint obj = slot < n_slots ? HP_OBJECT(hp[slot]) : 0xFFFFFFFFu;
    for (uint t0 = 0u; t0 < n_photons; t0 += w) {
        COUNT_STAGED(min(w, n_photons - t0));
        stage_tile(ppos, ppow, lpos, lpow, t0, n_photons, lid);
        if (valid) {
            uint len = min(w, n_photons - t0);
            for (uint j = 0u; j < len; j++) {
                float4 p = lpos[j], q = lpow[j];
                COUNT_TEST();
                if (as_uint(q.w) == obj && photon_counts(h, r2, r, nh, p)) { m++; acc += q.xyz; }
            }
        }
        barrier(CLK_LOCAL_MEM_FENCE);
    }
    if (slot < n_slots) gather_finish(hp, slot, valid, m, acc, n_tests, n_staged, alpha, mode, out_m, out_flux, tests);
}
