/* Rung 4 (paper §3 "hitpoint sorting + local memory"): every workgroup holds one object (its
 * first slot names it, fillers included), so it tiles that object's photons through local memory. */
__kernel void gather_sorted_local(__global Hitpoint *hp, uint n_slots, __global const float4 *ppos, __global const float4 *ppow,
                                  __global const uint *obj_start, GATHER_ARGS, __local float4 *lpos, __local float4 *lpow) {
    GATHER_GROUP_PROLOGUE();
    uint gobj = HP_OBJECT(hp[get_group_id(0) * w]);
    uint a = obj_start[gobj], b = obj_start[gobj + 1u];
    for (uint t0 = a; t0 < b; t0 += w) {
        COUNT_STAGED(min(w, b - t0));
        stage_tile(ppos, ppow, lpos, lpow, t0, b, lid);
        if (valid) {
            uint len = min(w, b - t0);
            for (uint j = 0u; j < len; j++) {
                float4 p = lpos[j];
                COUNT_TEST();
                if (photon_counts(h, r2, r, nh, p)) { m++; acc += lpow[j].xyz; }
            }
        }
        barrier(CLK_LOCAL_MEM_FENCE);
    }
    if (slot < n_slots) gather_finish(hp, slot, valid, m, acc, n_tests, n_staged, alpha, mode, out_m, out_flux, tests);
}
