/* Beyond the paper: photon-driven scatter (the smallppm / pbrt-v3 SPPM design). One work-item
 * per stored photon (sorted by the hitpoint grid's cells, so neighbouring work-items read one
 * cell's list): the photon's cell of its object's hitpoint grid (clustering/src/hitpoint_grid.rs)
 * lists every hitpoint whose +-R box overlaps the cell, each once; the photon tests each with
 * the photon rule of every rung (photon_counts) and adds itself to those it counts for.
 *
 * The sums are fixed point: a photon's power times 2^s, s chosen per pass on the host so that
 * stored photons x the largest power component fits 2^62 (src/cl/scatter.rs), added by 64-bit
 * atomics. Integer addition is associative, so M and the flux do not depend on the order in
 * which the device runs the photons: a render is reproducible bit for bit, and the flux is the
 * exact sum of the photons' f32 powers (they are integers at that scale, to 2^-24 of the
 * largest) rounded once to f32. Strict program: the rule's arithmetic is the CPU's. */
#ifdef cl_khr_int64_base_atomics
#pragma OPENCL EXTENSION cl_khr_int64_base_atomics : enable

/* The largest power component of photons [chunk t) as uint bits (powers are >= 0, so their
 * bits order as the floats do; a NaN or negative power counts as 0). */
__kernel void photon_power_max(__global const float4 *pow, uint n, __global uint *partial) {
    uint t = get_global_id(0);
    if (t >= SCAN_THREADS) return;
    uint chunk = (n + SCAN_THREADS - 1u) / SCAN_THREADS;
    uint a = min(t * chunk, n), b = min(a + chunk, n);
    uint m = 0u;
    for (uint i = a; i < b; i++) {
        float3 q = pow[i].xyz;
        float c = fmax(fmax(fmax(q.x, q.y), q.z), 0.0f);
        m = max(m, as_uint(c));
    }
    partial[t] = m;
}

__kernel void scatter_photons(__global const Hitpoint *hp, __global const float4 *ppos,
                              __global const float4 *ppow, uint n, __global const GridHeader *grids,
                              __global const uint *cell_start, __global const uint *entries, float scale,
                              __global uint *acc_m, __global ulong *acc_flux, __global uint *tests) {
    uint i = get_global_id(0);
    if (i >= n) return;
    float4 p = ppos[i];
    float4 q = ppow[i];
    GridHeader g = grids[as_uint(q.w)];
    uint cell = g.base + grid_linear_index(g, grid_cell_of(g, p.xyz));
    uint a = cell_start[cell], b = cell_start[cell + 1u];
    ulong fx = (ulong)(q.x * scale), fy = (ulong)(q.y * scale), fz = (ulong)(q.z * scale);
    for (uint k = a; k < b; k++) {
        uint s = entries[k];
        float4 pr = hp[s].pos_r2;
        float r2 = pr.w, r = sqrt(r2);
#ifdef COUNT_TESTS
        atomic_inc(&tests[3u * s]);
#endif
        if (photon_counts(pr.xyz, r2, r, hp[s].normal_n.xyz, p)) {
            atomic_inc(&acc_m[s]);
            atom_add(&acc_flux[3u * s], fx);
            atom_add(&acc_flux[3u * s + 1u], fy);
            atom_add(&acc_flux[3u * s + 2u], fz);
        }
    }
}

/* Per slot: the sums back to f32 (one rounding, then the exact power-of-two scale) and the
 * progressive update or the gather-only output of every rung (gather_finish). */
__kernel void scatter_finish(__global Hitpoint *hp, uint n_slots, __global const uint *acc_m,
                             __global const ulong *acc_flux, float inv_scale, GATHER_ARGS) {
    uint slot = get_global_id(0);
    if (slot >= n_slots) return;
    uint valid = HP_VALID(hp[slot]);
    uint m = acc_m[slot];
    float3 acc = (float3)((float)acc_flux[3u * slot], (float)acc_flux[3u * slot + 1u],
                          (float)acc_flux[3u * slot + 2u]) * inv_scale;
#ifdef COUNT_TESTS
    uint n_tests = tests[3u * slot];
#else
    uint n_tests = 0u;
#endif
    gather_finish(hp, slot, valid, m, acc, n_tests, 0u, alpha, mode, out_m, out_flux, tests);
}

#endif
