/* Rung 5 (paper §4 "uniform grid + clustered hitpoints"): each workgroup (one object) takes the
 * bounding box of its hitpoints grown by their largest current radius, and stages the photons of
 * the grid cells that box overlaps through local memory, one row of cells (consecutive x, so one
 * contiguous photon range) at a time. A thread tests only the part of a staged row that lies in
 * the cells its own sphere overlaps. */
__kernel void gather_grid(__global Hitpoint *hp, uint n_slots, __global const float4 *ppos, __global const float4 *ppow,
                          __global const GridHeader *grids, __global const uint *cell_start, GATHER_ARGS,
                          __local float4 *lpos, __local float4 *lpow, __local float *lred) {
    GATHER_GROUP_PROLOGUE();
    uint gobj = HP_OBJECT(hp[get_group_id(0) * w]);
    /* Group box and largest radius (sequential reduction by thread 0). */
    lred[lid] = valid ? h.x : INFINITY;
    lred[w + lid] = valid ? h.y : INFINITY;
    lred[2u * w + lid] = valid ? h.z : INFINITY;
    lred[3u * w + lid] = valid ? h.x : -INFINITY;
    lred[4u * w + lid] = valid ? h.y : -INFINITY;
    lred[5u * w + lid] = valid ? h.z : -INFINITY;
    lred[6u * w + lid] = valid ? r : 0.0f;
    barrier(CLK_LOCAL_MEM_FENCE);
    if (lid == 0u) {
        float v[7] = {INFINITY, INFINITY, INFINITY, -INFINITY, -INFINITY, -INFINITY, 0.0f};
        for (uint k = 0u; k < w; k++) {
            for (uint c = 0u; c < 3u; c++) v[c] = fmin(v[c], lred[c * w + k]);
            for (uint c = 3u; c < 7u; c++) v[c] = fmax(v[c], lred[c * w + k]);
        }
        for (uint c = 0u; c < 7u; c++) lred[7u * w + c] = v[c];
    }
    barrier(CLK_LOCAL_MEM_FENCE);
    float gr = lred[7u * w + 6u];
    float3 glo_p = (float3)(lred[7u * w], lred[7u * w + 1u], lred[7u * w + 2u]) - gr;
    float3 ghi_p = (float3)(lred[7u * w + 3u], lred[7u * w + 4u], lred[7u * w + 5u]) + gr;
    GridHeader g = grids[gobj];
    uint3 glo = grid_cell_of(g, glo_p), ghi = grid_cell_of(g, ghi_p);
    uint3 mlo = grid_cell_of(g, h - r), mhi = grid_cell_of(g, h + r);
    uint dx = g.dims[0], dy = g.dims[1];
    int any = isfinite(lred[7u * w]);
    for (uint z = glo.z; any && z <= ghi.z; z++) {
        for (uint y = glo.y; y <= ghi.y; y++) {
            uint row = g.base + dx * (y + dy * z);
            uint a = cell_start[row + glo.x], b = cell_start[row + ghi.x + 1u];
            int mine = valid && y >= mlo.y && y <= mhi.y && z >= mlo.z && z <= mhi.z;
            uint ma = mine ? cell_start[row + mlo.x] : 0u, mb = mine ? cell_start[row + mhi.x + 1u] : 0u;
            COUNT_STAGED(b - a);
            for (uint t0 = a; t0 < b; t0 += w) {
                stage_tile(ppos, ppow, lpos, lpow, t0, b, lid);
                uint j0 = max(ma, t0), j1 = min(mb, min(b, t0 + w));
                for (uint j = j0; j < j1; j++) {
                    float4 p = lpos[j - t0];
                    COUNT_TEST();
                    if (photon_counts(h, r2, r, nh, p)) { m++; acc += lpow[j - t0].xyz; }
                }
                barrier(CLK_LOCAL_MEM_FENCE);
            }
        }
    }
    if (slot < n_slots) gather_finish(hp, slot, valid, m, acc, n_tests, n_staged, alpha, mode, out_m, out_flux, tests);
}
