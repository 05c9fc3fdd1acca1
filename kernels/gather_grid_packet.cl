/* Beyond the paper: hitpoint packets on the grids that follow R (the photon-map analogue of ray
 * packets). One work-item gathers PACKET_LANES = 16 consecutive slots of one layout group (one
 * object) in the lanes of float16 vectors: it walks once the rows of cells that the union of its
 * lanes' h ± R boxes overlaps, and tests each photon of those rows against all 16 lanes at a
 * time, its side word decoded once for the 16 (photon_counts_lanes: the rule of photon_counts,
 * lane by lane). That union is the cell range of the corners of the box of the lanes' spheres:
 * a point's cell is monotonic in each coordinate, so two cell lookups give it (one pair per lane
 * cost more than the photon loop). grid-packet's grids run their rows along each object's
 * longest side, cut finer along it (clustering/src/adaptive_grid.rs shape_rows_for), so a row
 * holds fewer photons outside the packet's box for the same two range reads. A packet whose
 * real lanes share one normal bit for bit (a packet on one flat face) tests the distance only of
 * the photons that pass the side test, made once per photon for the 16: read from
 * packet_side_bits when that normal is its object's N or -N (nearly every packet of a scene of
 * planar objects), else by lit_side in scalar code — grid-thread's test on the operands
 * photon_counts_lanes gives every lane (the gather program's unsafe-math build may round the
 * forms differently at the rule's boundary, inside the band the exactness test allows every
 * rung). Each lane adds its photons in row order and a row's in index order, as grid-thread
 * would on these grids. A lane's tests are the photons the packet visits. */
#define LANES 16u

/* The side test of every sorted photon j against its object's normal N (the normal of the
 * object's first triangle) and against -N: bit 0 lit_side(N, side), bit 1 lit_side(-N, side).
 * A packet whose one normal is N or -N bit for bit reads its bit instead of testing: each photon
 * is tested once per gather instead of once per packet that visits it. */
__kernel void packet_side_bits(__global const float4 *ppos, __global const float4 *ppow, uint n,
                               __global const float4 *object_normals, __global uint *bits) {
    uint j = get_global_id(0);
    if (j >= n) return;
    uint side = as_uint(ppos[j].w);
    float3 nn = object_normals[as_uint(ppow[j].w)].xyz;
    bits[j] = (uint)lit_side(nn, side) | ((uint)lit_side(-nn, side) << 1);
}

__kernel void gather_grid_packet(__global Hitpoint *hp, uint n_slots, __global const float4 *ppos, __global const float4 *ppow,
                                 __global const GridHeader *grids, __global const uint *cell_start,
                                 __global const float4 *object_normals, __global const uint *side_bits, GATHER_ARGS) {
    uint s0 = get_global_id(0) * LANES;
    if (s0 >= n_slots) return;
    /* The packet's object: that of its first real hitpoint (a layout group holds one object). */
    uint obj = 0xFFFFFFFFu;
    for (uint k = 0u; k < LANES && obj == 0xFFFFFFFFu; k++)
        if (s0 + k < n_slots && HP_VALID(hp[s0 + k])) obj = HP_OBJECT(hp[s0 + k]);
    GridHeader g = grids[obj == 0xFFFFFFFFu ? 0u : obj];
    /* The lanes (fillers and slots past the end: R^2 = -1, R = -1, counting nothing), the cell
     * box of their spheres, and whether the real lanes share the first real lane's normal. */
    float hx[LANES], hy[LANES], hz[LANES], hr2[LANES], hr[LANES], nx[LANES], ny[LANES], nz[LANES];
    float3 plo = (float3)(INFINITY), phi = (float3)(-INFINITY);
    uint3 n0 = (uint3)(0u);
    int seen = 0, uniform = 1; /* seen: a real lane, whose normal is n0 */
    for (uint k = 0u; k < LANES; k++) {
        uint s = s0 + k;
        int v = obj != 0xFFFFFFFFu && s < n_slots && HP_VALID(hp[s]);
        float4 pr = v ? hp[s].pos_r2 : (float4)(0.0f, 0.0f, 0.0f, -1.0f);
        float4 nn = v ? hp[s].normal_n : (float4)(0.0f);
        float r = v ? sqrt(pr.w) : -1.0f;
        hx[k] = pr.x; hy[k] = pr.y; hz[k] = pr.z; hr2[k] = pr.w; hr[k] = r;
        nx[k] = nn.x; ny[k] = nn.y; nz[k] = nn.z;
        if (v) {
            plo = fmin(plo, pr.xyz - r);
            phi = fmax(phi, pr.xyz + r);
            uint3 nk = as_uint3(nn.xyz);
            if (seen) uniform &= all(nk == n0);
            else { n0 = nk; seen = 1; }
        }
    }
    /* The cell box (walked only when a real lane was seen): the cells of the lanes' box corners.
     * A point's cell is monotonic in each coordinate, so these are the min and max of the lanes'
     * own cell ranges, with 2 cell lookups instead of 2 per lane (they cost more than the photon
     * loop). */
    uint3 blo = grid_cell_of(g, plo), bhi = grid_cell_of(g, phi);
    float16 vx = vload16(0, hx), vy = vload16(0, hy), vz = vload16(0, hz);
    float16 vr2 = vload16(0, hr2), vr = vload16(0, hr);
    float16 vnx = vload16(0, nx), vny = vload16(0, ny), vnz = vload16(0, nz);
    int16 m = (int16)(0);
    float16 ax = (float16)(0.0f), ay = (float16)(0.0f), az = (float16)(0.0f);
    uint n_tests = 0u;
    /* One photon's contribution: c is -1 in the lanes where it counts. */
#define PACKET_ADD(c, j)                                             \
    {                                                                \
        float4 w_ = ppow[j];                                         \
        m -= (c);                                                    \
        ax += select((float16)(0.0f), (float16)(w_.x), (c));         \
        ay += select((float16)(0.0f), (float16)(w_.y), (c));         \
        az += select((float16)(0.0f), (float16)(w_.z), (c));         \
    }
    /* 0 or 1: the packet's one normal is its object's N or -N (packet_side_bits' bit); 2: other. */
    uint which = 2u;
    if (seen && uniform) {
        uint3 nobj = as_uint3(object_normals[obj].xyz);
        which = all(n0 == nobj) ? 0u : (all(n0 == as_uint3(-as_float3(nobj))) ? 1u : 2u);
    }
    if (which < 2u) {
        FOR_CELL_ROWS(g, blo, bhi, cell_start, a, b,
            for (uint j = a; j < b; j++) {
                float4 p = ppos[j];
                COUNT_TEST();
#ifndef LIT_SIDE_OFF
                if (!((side_bits[j] >> which) & 1u)) continue;
#endif
                int16 c = photon_within_lanes(vx, vy, vz, vr2, vr, p);
                PACKET_ADD(c, j);
            })
    } else if (seen && uniform) {
        float3 nh = as_float3(n0);
        FOR_CELL_ROWS(g, blo, bhi, cell_start, a, b,
            for (uint j = a; j < b; j++) {
                float4 p = ppos[j];
                COUNT_TEST();
#ifndef LIT_SIDE_OFF
                if (!lit_side(nh, as_uint(p.w))) continue;
#endif
                int16 c = photon_within_lanes(vx, vy, vz, vr2, vr, p);
                PACKET_ADD(c, j);
            })
    } else if (seen) {
        FOR_CELL_ROWS(g, blo, bhi, cell_start, a, b,
            for (uint j = a; j < b; j++) {
                float4 p = ppos[j];
                COUNT_TEST();
                int16 c = photon_counts_lanes(vx, vy, vz, vr2, vr, vnx, vny, vnz, p);
                PACKET_ADD(c, j);
            })
    }
#undef PACKET_ADD
    int mk[LANES];
    float fx[LANES], fy[LANES], fz[LANES];
    vstore16(m, 0, mk); vstore16(ax, 0, fx); vstore16(ay, 0, fy); vstore16(az, 0, fz);
    for (uint k = 0u; k < LANES && s0 + k < n_slots; k++) {
        uint s = s0 + k, valid = HP_VALID(hp[s]);
        gather_finish(hp, s, valid, (uint)mk[k], (float3)(fx[k], fy[k], fz[k]), valid ? n_tests : 0u, 0u,
                      alpha, mode, out_m, out_flux, tests);
    }
}
