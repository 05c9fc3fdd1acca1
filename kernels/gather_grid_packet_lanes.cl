/* grid-packet's gather of LANES slots per work-item (gather_grid_packet.cl says what it does),
 * a template: src/cl/program.rs instantiates it once per width of PACKET_LANE_WIDTHS with LANES,
 * floatL and intL (the vector types of LANES lanes), vloadL, vstoreL and PL(name) (name with the
 * width appended) defined, so the kernels are gather_grid_packet4, gather_grid_packet8 and
 * gather_grid_packet16. */

/* lit_side for LANES hitpoints (normals nx, ny, nz in lanes) and one photon's side word, the same
 * arithmetic lane by lane: -1 in the lanes where the photon counts, 0 elsewhere. */
__attribute__((always_inline)) inline intL PL(lit_side_lanes)(floatL nx, floatL ny, floatL nz, uint side) {
    float3 d = oct_decode_units(side & 0xFFFFu);
    float3 p = oct_decode_units(side >> 16);
    floatL towards = nx * d.x + ny * d.y + nz * d.z;
    floatL facing = nx * p.x + ny * p.y + nz * p.z;
    float len2 = p.x * p.x + p.y * p.y + p.z * p.z;
    float min2 = SURFACE_COS_MIN * SURFACE_COS_MIN;
    return (towards < 0.0f) & (facing > 0.0f) & (facing * facing > min2 * len2);
}

/* The distance half of photon_counts for LANES hitpoints (positions hx, hy, hz, R^2 r2v, R rv in
 * lanes) and one photon: -1 in the lanes whose sphere holds it, 0 elsewhere. */
__attribute__((always_inline)) inline intL PL(photon_within_lanes)(floatL hx, floatL hy, floatL hz, floatL r2v,
                                                                  floatL rv, float4 p) {
    floatL ex = hx - p.x, ey = hy - p.y, ez = hz - p.z;
#ifdef DISTANCE_MANUAL
    return ex * ex + ey * ey + ez * ez <= r2v;
#else
    return sqrt(ex * ex + ey * ey + ez * ez) <= rv;
#endif
}

/* photon_counts for LANES hitpoints (as photon_within_lanes, normals nx, ny, nz in lanes) and one
 * photon: -1 in the lanes where it counts, 0 elsewhere. */
__attribute__((always_inline)) inline intL PL(photon_counts_lanes)(floatL hx, floatL hy, floatL hz, floatL r2v, floatL rv,
                                                                  floatL nx, floatL ny, floatL nz, float4 p) {
    intL c = PL(photon_within_lanes)(hx, hy, hz, r2v, rv, p);
#ifdef LIT_SIDE_OFF
    return c;
#else
    return c & PL(lit_side_lanes)(nx, ny, nz, as_uint(p.w));
#endif
}

__kernel void PL(gather_grid_packet)(__global Hitpoint *hp, uint n_slots, __global const float4 *ppos, __global const float4 *ppow,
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
    floatL vx = vloadL(0, hx), vy = vloadL(0, hy), vz = vloadL(0, hz);
    floatL vr2 = vloadL(0, hr2), vr = vloadL(0, hr);
    floatL vnx = vloadL(0, nx), vny = vloadL(0, ny), vnz = vloadL(0, nz);
    intL m = (intL)(0);
    floatL ax = (floatL)(0.0f), ay = (floatL)(0.0f), az = (floatL)(0.0f);
    uint n_tests = 0u;
    /* One photon's contribution: c is -1 in the lanes where it counts. */
#define PACKET_ADD(c, j)                                     \
    {                                                        \
        float4 w_ = ppow[j];                                 \
        m -= (c);                                            \
        ax += select((floatL)(0.0f), (floatL)(w_.x), (c));   \
        ay += select((floatL)(0.0f), (floatL)(w_.y), (c));   \
        az += select((floatL)(0.0f), (floatL)(w_.z), (c));   \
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
                intL c = PL(photon_within_lanes)(vx, vy, vz, vr2, vr, p);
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
                intL c = PL(photon_within_lanes)(vx, vy, vz, vr2, vr, p);
                PACKET_ADD(c, j);
            })
    } else if (seen) {
        FOR_CELL_ROWS(g, blo, bhi, cell_start, a, b,
            for (uint j = a; j < b; j++) {
                float4 p = ppos[j];
                COUNT_TEST();
                intL c = PL(photon_counts_lanes)(vx, vy, vz, vr2, vr, vnx, vny, vnz, p);
                PACKET_ADD(c, j);
            })
    }
#undef PACKET_ADD
    int mk[LANES];
    float fx[LANES], fy[LANES], fz[LANES];
    vstoreL(m, 0, mk); vstoreL(ax, 0, fx); vstoreL(ay, 0, fy); vstoreL(az, 0, fz);
    for (uint k = 0u; k < LANES && s0 + k < n_slots; k++) {
        uint s = s0 + k, valid = HP_VALID(hp[s]);
        gather_finish(hp, s, valid, (uint)mk[k], (float3)(fx[k], fy[k], fz[k]), valid ? n_tests : 0u, 0u,
                      alpha, mode, out_m, out_flux, tests);
    }
}
