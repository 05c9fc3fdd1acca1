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
     * box of their spheres, and whether the real lanes share the first real lane's normal: equal
     * by value, so that triangles of one face whose normals differ only in the sign of a zero
     * (common in cross products) share it; lit_side gives such normals the same answer, a signed
     * zero changing no product's magnitude and no comparison. */
    float hx[LANES], hy[LANES], hz[LANES], hr2[LANES], hr[LANES], nx[LANES], ny[LANES], nz[LANES];
    float3 plo = (float3)(INFINITY), phi = (float3)(-INFINITY);
    float3 n0 = (float3)(0.0f);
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
            if (seen) uniform &= all(nn.xyz == n0);
            else { n0 = nn.xyz; seen = 1; }
        }
    }
    /* The cell box (walked only when a real lane was seen): the cells of the lanes' box corners.
     * A point's cell is monotonic in each coordinate, so these are the min and max of the lanes'
     * own cell ranges, with 2 cell lookups instead of 2 per lane (they cost more than the photon
     * loop). */
    uint3 blo = grid_cell_of(g, plo), bhi = grid_cell_of(g, phi);
#ifdef PACKET_BOX
    /* The box the photons must lie in: the lanes' spheres' box widened by 2^-17 of the power of
     * two at or below |lo| + |hi| per axis (exact, clustering/src/packet.rs box_margin), so that
     * no photon a lane's distance test counts falls outside it; w unbounded. */
    float3 mg = as_float3(as_uint3(fabs(plo) + fabs(phi)) & 0x7F800000u) * (1.0f / 131072.0f);
    float4 clo = (float4)(plo - mg, -INFINITY), chi = (float4)(phi + mg, INFINITY);
    uint idx_[64];
#endif
    floatL vx = vloadL(0, hx), vy = vloadL(0, hy), vz = vloadL(0, hz);
    floatL vr2 = vloadL(0, hr2), vr = vloadL(0, hr);
    floatL vnx = vloadL(0, nx), vny = vloadL(0, ny), vnz = vloadL(0, nz);
    intL m = (intL)(0);
    floatL ax = (floatL)(0.0f), ay = (floatL)(0.0f), az = (floatL)(0.0f);
    uint n_tests = 0u, n_staged = 0u;
    /* One photon's contribution: c is -1 in the lanes where it counts. */
#define PACKET_ADD(c, j)                                     \
    {                                                        \
        float4 w_ = ppow[j];                                 \
        m -= (c);                                            \
        ax += select((floatL)(0.0f), (floatL)(w_.x), (c));   \
        ay += select((floatL)(0.0f), (floatL)(w_.y), (c));   \
        az += select((floatL)(0.0f), (floatL)(w_.z), (c));   \
    }
#ifdef PACKET_BOX
    /* The packet box (`--packet-box`): the photons of the rows of [blo, bhi] (counted as read,
     * n_staged) inside the box [clo, chi] (counted as the tests) for which `keep` (of an index and
     * a position) holds, compacted without branches into idx_, 32 at a time (a branch per photon
     * on the box costs more than the tests it skips), and run whenever 32 or more wait and after
     * the last row (fewer short loops than running each row's); the statements run for each, in
     * row order, with j its index and p its position (clustering/src/packet.rs packet_work
     * mirrors it). */
#define RUN_KEPT_(j, p, ...)                                                        \
    for (uint t_ = 0u; t_ < k_; t_++) {                                            \
        uint j = idx_[t_];                                                         \
        float4 p = ppos[j];                                                        \
        __VA_ARGS__                                                                \
    }                                                                              \
    k_ = 0u;
#define FOR_PACKET_PHOTONS(keep, j, p, ...)                                         \
    {                                                                              \
        uint k_ = 0u;                                                              \
        FOR_CELL_ROWS(g, blo, bhi, cell_start, a_, b_,                             \
            for (uint j0_ = a_; j0_ < b_; j0_ += 32u) {                            \
                uint e_ = min(j0_ + 32u, b_);                                      \
                COUNT_STAGED(e_ - j0_);                                            \
                for (uint i_ = j0_; i_ < e_; i_++) {                               \
                    float4 q_ = ppos[i_];                                          \
                    int4 in_ = isgreaterequal(q_, clo) & islessequal(q_, chi);     \
                    uint box_ = (uint)(in_.x & in_.y & in_.z) & 1u;                \
                    COUNT_TESTS_N(box_);                                           \
                    idx_[k_] = i_;                                                 \
                    k_ += box_ & keep(i_, q_);                                     \
                }                                                                  \
                if (k_ >= 32u) { RUN_KEPT_(j, p, __VA_ARGS__) }                    \
            })                                                                     \
        RUN_KEPT_(j, p, __VA_ARGS__)                                               \
    }
#else
    /* Every photon of the rows of [blo, bhi] (counted as the tests) for which `keep` holds. */
#define FOR_PACKET_PHOTONS(keep, j, p, ...)                                         \
    FOR_CELL_ROWS(g, blo, bhi, cell_start, a_, b_,                                 \
        for (uint j = a_; j < b_; j++) {                                           \
            float4 p = ppos[j];                                                    \
            COUNT_TEST();                                                          \
            if (!keep(j, p)) continue;                                             \
            __VA_ARGS__                                                            \
        })
#endif
    /* 0 or 1: the packet's one normal is its object's N or -N (packet_side_bits' bit); 2: other. */
    uint which = 2u;
    if (seen && uniform) {
        float3 nobj = object_normals[obj].xyz;
        which = all(n0 == nobj) ? 0u : (all(n0 == -nobj) ? 1u : 2u);
    }
#ifdef LIT_SIDE_OFF
#define SIDE_BIT_(i, q) 1u
#define SIDE_NH_(i, q) 1u
#else
#define SIDE_BIT_(i, q) ((side_bits[i] >> which) & 1u)
#define SIDE_NH_(i, q) ((uint)lit_side(nh, as_uint((q).w)))
#endif
#define ALL_(i, q) 1u
    if (which < 2u) {
        FOR_PACKET_PHOTONS(SIDE_BIT_, j, p,
            {
                intL c = PL(photon_within_lanes)(vx, vy, vz, vr2, vr, p);
                PACKET_ADD(c, j);
            })
    } else if (seen && uniform) {
        float3 nh = n0;
        FOR_PACKET_PHOTONS(SIDE_NH_, j, p,
            {
                intL c = PL(photon_within_lanes)(vx, vy, vz, vr2, vr, p);
                PACKET_ADD(c, j);
            })
    } else if (seen) {
        FOR_PACKET_PHOTONS(ALL_, j, p,
            {
                intL c = PL(photon_counts_lanes)(vx, vy, vz, vr2, vr, vnx, vny, vnz, p);
                PACKET_ADD(c, j);
            })
    }
#undef SIDE_BIT_
#undef SIDE_NH_
#undef ALL_
#undef FOR_PACKET_PHOTONS
#ifdef PACKET_BOX
#undef RUN_KEPT_
#endif
#undef PACKET_ADD
    int mk[LANES];
    float fx[LANES], fy[LANES], fz[LANES];
    vstoreL(m, 0, mk); vstoreL(ax, 0, fx); vstoreL(ay, 0, fy); vstoreL(az, 0, fz);
    for (uint k = 0u; k < LANES && s0 + k < n_slots; k++) {
        uint s = s0 + k, valid = HP_VALID(hp[s]);
        gather_finish(hp, s, valid, (uint)mk[k], (float3)(fx[k], fy[k], fz[k]), valid ? n_tests : 0u, valid ? n_staged : 0u,
                      alpha, mode, out_m, out_flux, tests);
    }
}
