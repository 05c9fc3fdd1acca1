/* Rung 4 (paper §3 "hitpoint sorting + local memory"): every workgroup holds one object (its
 * first slot names it, fillers included), so it tiles that object's photons through local memory. */
__kernel void gather_sorted_local(__global Hitpoint *hp, uint n_slots, __global const float4 *ppos, __global const float4 *ppow,
                                  __global const uint *obj_start, GATHER_ARGS, __local float4 *lpos, __local float4 *lpow) {
    uint slot = get_global_id(0), lid = get_local_id(0), w = get_local_size(0);
    uint first = get_group_id(0) * w;
    uint gobj = hp[first].object;
    uint valid = slot < n_slots ? hp[slot].valid : 0u;
    float4 pr = slot < n_slots ? hp[slot].pos_r2 : (float4)(0.0f);
    float3 h = pr.xyz;
    float r2 = pr.w, r = sqrt(r2);
    uint m = 0u, n_tests = 0u, n_staged = 0u;
    float3 acc = (float3)(0.0f);
    uint a = obj_start[gobj], b = obj_start[gobj + 1u];
    for (uint t0 = a; t0 < b; t0 += w) {
        COUNT_STAGED(min(w, b - t0));
        if (t0 + lid < b) { lpos[lid] = ppos[t0 + lid]; lpow[lid] = ppow[t0 + lid]; }
        barrier(CLK_LOCAL_MEM_FENCE);
        if (valid) {
            uint len = min(w, b - t0);
            for (uint j = 0u; j < len; j++) {
                float4 p = lpos[j];
                COUNT_TEST();
                if (WITHIN(h, r2, r, p)) { m++; acc += lpow[j].xyz; }
            }
        }
        barrier(CLK_LOCAL_MEM_FENCE);
    }
    if (slot < n_slots) gather_finish(hp, slot, valid, m, acc, n_tests, n_staged, alpha, mode, out_m, out_flux, tests);
}
