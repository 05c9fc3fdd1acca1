/* grid-packet's gather of packets of LANES slots (gather_grid_packet.cl says what it does): one
 * packet per work-item, two with the packet box. A template: src/cl/program.rs instantiates it
 * once per width of PACKET_LANE_WIDTHS, with PACKET_BOX defined and not, with LANES, floatL and
 * intL (the vector types of LANES lanes), vloadL, vstoreL and PL(name) (name with the suffix and
 * width appended) defined, so the kernels are gather_grid_packet4 .. 16 and
 * gather_grid_packet_box4 .. 16. */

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

/* One packet: its lanes (fillers and slots past the end: R^2 = -1, R = -1, counting nothing),
 * the box of its real lanes' spheres, its object (that of its first real lane, a layout group
 * holding one object; NO_OBJECT for a packet of fillers), how it tests the side, and what it has
 * gathered. */
#define NO_OBJECT 0xFFFFFFFFu
/* side: 0 or 1, the real lanes share one normal, their object's N or -N (packet_side_bits' bit);
 * SIDE_ONE_NORMAL, they share another (one scalar lit_side per photon); SIDE_PER_LANE, they do
 * not (lit_side in the lanes). */
#define SIDE_ONE_NORMAL 2u
#define SIDE_PER_LANE 3u
typedef struct {
    floatL x, y, z, r2, r;
    float3 lo, hi, n0;
    uint s0, obj, side;
    intL m;
    floatL ax, ay, az;
    uint n_tests, n_staged;
} PL(Packet);

/* The packet of slots s0 .. s0 + LANES - 1. Its real lanes share the first's normal when equal by
 * value, so that triangles of one face whose normals differ only in the sign of a zero (common in
 * cross products) share it; lit_side gives such normals the same answer, a signed zero changing
 * no product's magnitude and no comparison. */
__attribute__((always_inline)) inline PL(Packet) PL(packet_load)(__global const Hitpoint *hp, uint n_slots, uint s0,
                                                                __global const float4 *object_normals) {
    PL(Packet) P;
    P.obj = NO_OBJECT;
    for (uint k = 0u; k < LANES && P.obj == NO_OBJECT; k++)
        if (s0 + k < n_slots && HP_VALID(hp[s0 + k])) P.obj = HP_OBJECT(hp[s0 + k]);
    float hx[LANES], hy[LANES], hz[LANES], hr2[LANES], hr[LANES];
    P.s0 = s0;
    P.lo = (float3)(INFINITY); P.hi = (float3)(-INFINITY); P.n0 = (float3)(0.0f);
    int seen = 0, uniform = 1; /* seen: a real lane, whose normal is n0 */
    for (uint k = 0u; k < LANES; k++) {
        uint s = s0 + k;
        int v = P.obj != NO_OBJECT && s < n_slots && HP_VALID(hp[s]);
        float4 pr = v ? hp[s].pos_r2 : (float4)(0.0f, 0.0f, 0.0f, -1.0f);
        float4 nn = v ? hp[s].normal_n : (float4)(0.0f);
        float r = v ? sqrt(pr.w) : -1.0f;
        hx[k] = pr.x; hy[k] = pr.y; hz[k] = pr.z; hr2[k] = pr.w; hr[k] = r;
        if (v) {
            P.lo = fmin(P.lo, pr.xyz - r);
            P.hi = fmax(P.hi, pr.xyz + r);
            if (seen) uniform &= all(nn.xyz == P.n0);
            else { P.n0 = nn.xyz; seen = 1; }
        }
    }
    P.x = vloadL(0, hx); P.y = vloadL(0, hy); P.z = vloadL(0, hz);
    P.r2 = vloadL(0, hr2); P.r = vloadL(0, hr);
    P.side = SIDE_PER_LANE;
    if (seen && uniform) {
        float3 nobj = object_normals[P.obj].xyz;
        P.side = all(P.n0 == nobj) ? 0u : (all(P.n0 == -nobj) ? 1u : SIDE_ONE_NORMAL);
    }
    P.m = (intL)(0);
    P.ax = (floatL)(0.0f); P.ay = (floatL)(0.0f); P.az = (floatL)(0.0f);
    P.n_tests = 0u; P.n_staged = 0u;
    return P;
}

/* Whether photon i (position q) passes P's side test before its lanes test it: its side bit,
 * one scalar lit_side, or (SIDE_PER_LANE) always, the lanes testing the side. */
#ifdef LIT_SIDE_OFF
#define PACKET_KEEPS(P, i, q) 1u
#else
#define PACKET_KEEPS(P, i, q)                                                                  \
    ((P).side < 2u ? (side_bits[i] >> (P).side) & 1u                                           \
                   : ((P).side == SIDE_ONE_NORMAL ? (uint)lit_side((P).n0, as_uint((q).w)) : 1u))
#endif

/* The normals of P's lanes (zero in fillers and past the end), for SIDE_PER_LANE: read only
 * then, as the other side tests have no use for them. */
__attribute__((always_inline)) inline void PL(packet_normals)(PL(Packet) *P, __global const Hitpoint *hp, uint n_slots,
                                                              floatL *vx, floatL *vy, floatL *vz) {
    float nx[LANES], ny[LANES], nz[LANES];
    for (uint k = 0u; k < LANES; k++) {
        uint s = P->s0 + k;
        float4 nn = s < n_slots && HP_VALID(hp[s]) ? hp[s].normal_n : (float4)(0.0f);
        nx[k] = nn.x; ny[k] = nn.y; nz[k] = nn.z;
    }
    *vx = vloadL(0, nx); *vy = vloadL(0, ny); *vz = vloadL(0, nz);
}

/* Photon p (power w) against P's lanes (normals nx, ny, nz; read for SIDE_PER_LANE only):
 * added to the lanes where it counts. */
__attribute__((always_inline)) inline void PL(packet_add)(PL(Packet) *P, floatL nx, floatL ny, floatL nz, float4 p,
                                                          float4 w) {
    intL c = PL(photon_within_lanes)(P->x, P->y, P->z, P->r2, P->r, p);
#ifndef LIT_SIDE_OFF
    if (P->side == SIDE_PER_LANE) c &= PL(lit_side_lanes)(nx, ny, nz, as_uint(p.w));
#endif
    P->m -= c;
    P->ax += select((floatL)(0.0f), (floatL)(w.x), c);
    P->ay += select((floatL)(0.0f), (floatL)(w.y), c);
    P->az += select((floatL)(0.0f), (floatL)(w.z), c);
}

/* The progressive update (or gather-only output) of P's slots from s0. */
__attribute__((always_inline)) inline void PL(packet_finish)(PL(Packet) *P, __global Hitpoint *hp, uint n_slots, uint s0,
                                                             GATHER_ARGS) {
    int mk[LANES];
    float fx[LANES], fy[LANES], fz[LANES];
    vstoreL(P->m, 0, mk); vstoreL(P->ax, 0, fx); vstoreL(P->ay, 0, fy); vstoreL(P->az, 0, fz);
    for (uint k = 0u; k < LANES && s0 + k < n_slots; k++) {
        uint s = s0 + k, valid = HP_VALID(hp[s]);
        gather_finish(hp, s, valid, (uint)mk[k], (float3)(fx[k], fy[k], fz[k]), valid ? P->n_tests : 0u,
                      valid ? P->n_staged : 0u, alpha, mode, out_m, out_flux, tests);
    }
}

#ifndef PACKET_BOX
/* Without the packet box: one packet per work-item; each lane tests every photon of the rows of
 * the packet's cell box that passes its side test (the tests counted). */
__kernel void PL(gather_grid_packet)(__global Hitpoint *hp, uint n_slots, __global const float4 *ppos, __global const float4 *ppow,
                                 __global const GridHeader *grids, __global const uint *cell_start,
                                 __global const float4 *object_normals, __global const uint *side_bits, GATHER_ARGS) {
    uint s0 = get_global_id(0) * LANES;
    if (s0 >= n_slots) return;
    PL(Packet) P = PL(packet_load)(hp, n_slots, s0, object_normals);
    if (P.obj != NO_OBJECT) {
        /* The cell box: the cells of the lanes' box corners. A point's cell is monotonic in each
         * coordinate, so these are the min and max of the lanes' own cell ranges, with 2 cell
         * lookups instead of 2 per lane (they cost more than the photon loop). */
        GridHeader g = grids[P.obj];
        uint3 blo = grid_cell_of(g, P.lo), bhi = grid_cell_of(g, P.hi);
        floatL nx = (floatL)(0.0f), ny = nx, nz = nx;
        if (P.side == SIDE_PER_LANE) PL(packet_normals)(&P, hp, n_slots, &nx, &ny, &nz);
        FOR_CELL_ROWS(g, blo, bhi, cell_start, a_, b_,
            for (uint j = a_; j < b_; j++) {
                float4 p = ppos[j];
                P.n_tests++;
                if (!PACKET_KEEPS(P, j, p)) continue;
                PL(packet_add)(&P, nx, ny, nz, p, ppow[j]);
            })
    }
    PL(packet_finish)(&P, hp, n_slots, s0, alpha, mode, out_m, out_flux, tests);
}
#else
/* The box a packet's photons must lie in: the lanes' spheres' box widened by 2^-17 of the power
 * of two at or below |lo| + |hi| per axis (exact, clustering/src/packet.rs box_margin), so that
 * no photon a lane's distance test counts falls outside it; w unbounded. */
inline void PL(packet_bounds)(PL(Packet) *P, float4 *clo, float4 *chi) {
    float3 mg = as_float3(as_uint3(fabs(P->lo) + fabs(P->hi)) & 0x7F800000u) * (1.0f / 131072.0f);
    *clo = (float4)(P->lo - mg, -INFINITY);
    *chi = (float4)(P->hi + mg, INFINITY);
}

/* The rows both box walks share (their statements in a packet_box_walk or packet_pair_walk, with
 * g, blo, bhi, the boxes plo..phi and qlo..qhi, the lists ip and iq with their counts kp and kq,
 * and the counters tp, tq and staged in scope): each photon compared with both boxes, counted,
 * and compacted into each packet's list where KEEP_P (KEEP_Q) holds of i_, q_ and SIDE (one
 * value per photon, s_); RUN_P and RUN_Q run a list. */
#define PACKET_PAIR_ROWS_(SIDE, KEEP_P, KEEP_Q, RUN_P, RUN_Q)                                     \
    FOR_CELL_ROWS(g, blo, bhi, cell_start, a_, b_,                                             \
        for (uint j0_ = a_; j0_ < b_; j0_ += 32u) {                                            \
            uint e_ = min(j0_ + 32u, b_);                                                      \
            staged += e_ - j0_;                                                                \
            for (uint i_ = j0_; i_ < e_; i_++) {                                               \
                float4 q_ = ppos[i_];                                                          \
                int4 inp = isgreaterequal(q_, plo) & islessequal(q_, phi);                     \
                int4 inq = isgreaterequal(q_, qlo) & islessequal(q_, qhi);                     \
                uint xp = (uint)(inp.x & inp.y & inp.z) & 1u;                                  \
                uint xq = (uint)(inq.x & inq.y & inq.z) & 1u;                                  \
                uint s_ = (SIDE);                                                              \
                tp += xp;                                                                      \
                tq += xq;                                                                      \
                ip[kp] = i_;                                                                   \
                kp += xp & (KEEP_P);                                                           \
                iq[kq] = i_;                                                                   \
                kq += xq & (KEEP_Q);                                                           \
            }                                                                                  \
            if (kp >= 32u) { RUN_P }                                                           \
            if (kq >= 32u) { RUN_Q }                                                           \
        })                                                                                     \
    RUN_P                                                                                      \
    RUN_Q

/* The packet box's walk for packet P, and for Q too when `both` (two packets of one object):
 * the photons of the rows of the cells of the box of both packets' spheres (counted as read,
 * n_staged, for both), each compared with each packet's box and, inside it (counted as that
 * packet's tests) and past its side test, compacted without branches into that packet's list, 32
 * at a time (a branch per photon on the box costs more than the tests it skips), and run against
 * its lanes whenever 32 or more wait and after the last row (fewer short loops than running each
 * row's). One walk for two packets reads their rows once (clustering/src/packet.rs
 * PACKETS_PER_BOX_WALK, packet_work, mirrors it). A photon inside a packet's box lies in the rows
 * of its own cell box but for the box's margin, so each lane adds its photons in the order of
 * its own walk but for the margin's. */
__attribute__((always_inline)) inline void PL(packet_box_walk)(PL(Packet) *P, PL(Packet) *Q, int both,
                                                               __global const Hitpoint *hp, uint n_slots,
                                                               __global const float4 *ppos, __global const float4 *ppow,
                                                               __global const GridHeader *grids, __global const uint *cell_start,
                                                               __global const uint *side_bits) {
    float3 lo = P->lo, hi = P->hi;
    float4 plo, phi, qlo = (float4)(INFINITY), qhi = (float4)(-INFINITY); /* Q's: empty alone */
    PL(packet_bounds)(P, &plo, &phi);
    if (both) {
        lo = fmin(lo, Q->lo);
        hi = fmax(hi, Q->hi);
        PL(packet_bounds)(Q, &qlo, &qhi);
    }
    GridHeader g = grids[P->obj];
    uint3 blo = grid_cell_of(g, lo), bhi = grid_cell_of(g, hi);
    floatL pnx = (floatL)(0.0f), pny = pnx, pnz = pnx, qnx = pnx, qny = pnx, qnz = pnx;
    if (P->side == SIDE_PER_LANE) PL(packet_normals)(P, hp, n_slots, &pnx, &pny, &pnz);
    if (both && Q->side == SIDE_PER_LANE) PL(packet_normals)(Q, hp, n_slots, &qnx, &qny, &qnz);
    uint ip[64], iq[64], kp = 0u, kq = 0u, tp = 0u, tq = 0u, staged = 0u;
#define RUN_KEPT_(X, NX, NY, NZ, idx, k)                                              \
    for (uint t_ = 0u; t_ < k; t_++) {                                                \
        uint j_ = idx[t_];                                                            \
        PL(packet_add)(X, NX, NY, NZ, ppos[j_], ppow[j_]);                            \
    }                                                                                 \
    k = 0u;
#define RUN_P_ RUN_KEPT_(P, pnx, pny, pnz, ip, kp)
#define RUN_Q_ RUN_KEPT_(Q, qnx, qny, qnz, iq, kq)
    PACKET_PAIR_ROWS_(0u, PACKET_KEEPS(*P, i_, q_), PACKET_KEEPS(*Q, i_, q_), RUN_P_, RUN_Q_)
#undef RUN_P_
#undef RUN_Q_
#undef RUN_KEPT_
    P->n_tests += tp;
    P->n_staged += staged;
    if (both) {
        Q->n_tests += tq;
        Q->n_staged += staged;
    }
}

/* packet_box_walk for two packets of one object whose lanes both test the side by one side bit
 * (0 or 1, `which`; nearly every pair on a scene of planar objects), specialised: the bit read
 * once per photon for both, the lanes' accumulators in registers. Counts, photons and their
 * order as packet_box_walk's. */
__attribute__((always_inline)) inline void PL(packet_pair_walk)(PL(Packet) *P, PL(Packet) *Q, uint which,
                                                                __global const float4 *ppos, __global const float4 *ppow,
                                                                __global const GridHeader *grids, __global const uint *cell_start,
                                                                __global const uint *side_bits) {
    float4 plo, phi, qlo, qhi;
    PL(packet_bounds)(P, &plo, &phi);
    PL(packet_bounds)(Q, &qlo, &qhi);
    GridHeader g = grids[P->obj];
    uint3 blo = grid_cell_of(g, fmin(P->lo, Q->lo)), bhi = grid_cell_of(g, fmax(P->hi, Q->hi));
    floatL px = P->x, py = P->y, pz = P->z, pr2 = P->r2, pr = P->r;
    floatL qx = Q->x, qy = Q->y, qz = Q->z, qr2 = Q->r2, qr = Q->r;
    intL pm = (intL)(0), qm = (intL)(0);
    floatL pax = (floatL)(0.0f), pay = (floatL)(0.0f), paz = (floatL)(0.0f);
    floatL qax = (floatL)(0.0f), qay = (floatL)(0.0f), qaz = (floatL)(0.0f);
    uint ip[64], iq[64], kp = 0u, kq = 0u, tp = 0u, tq = 0u, staged = 0u;
#define RUN_PAIR_(idx, k, X, Y, Z, R2, R, M, AX, AY, AZ)                              \
    for (uint t_ = 0u; t_ < k; t_++) {                                                \
        uint j_ = idx[t_];                                                            \
        float4 p_ = ppos[j_];                                                         \
        intL c_ = PL(photon_within_lanes)(X, Y, Z, R2, R, p_);                        \
        float4 w_ = ppow[j_];                                                         \
        M -= c_;                                                                      \
        AX += select((floatL)(0.0f), (floatL)(w_.x), c_);                             \
        AY += select((floatL)(0.0f), (floatL)(w_.y), c_);                             \
        AZ += select((floatL)(0.0f), (floatL)(w_.z), c_);                             \
    }                                                                                 \
    k = 0u;
#define RUN_P_ RUN_PAIR_(ip, kp, px, py, pz, pr2, pr, pm, pax, pay, paz)
#define RUN_Q_ RUN_PAIR_(iq, kq, qx, qy, qz, qr2, qr, qm, qax, qay, qaz)
#ifdef LIT_SIDE_OFF
#define SIDE_BIT_ 1u
#else
#define SIDE_BIT_ ((side_bits[i_] >> which) & 1u)
#endif
    PACKET_PAIR_ROWS_(SIDE_BIT_, s_, s_, RUN_P_, RUN_Q_)
#undef SIDE_BIT_
#undef RUN_P_
#undef RUN_Q_
#undef RUN_PAIR_
    P->m = pm; P->ax = pax; P->ay = pay; P->az = paz;
    Q->m = qm; Q->ax = qax; Q->ay = qay; Q->az = qaz;
    P->n_tests = tp; P->n_staged = staged;
    Q->n_tests = tq; Q->n_staged = staged;
}

/* With the packet box: two packets per work-item (slots s0 .. s0 + 2 LANES - 1), walked together
 * when both have real lanes of one object (always within a layout group of 2 LANES slots or
 * more), else each alone; each lane tests the photons inside its packet's box. */
__kernel void PL(gather_grid_packet)(__global Hitpoint *hp, uint n_slots, __global const float4 *ppos, __global const float4 *ppow,
                                 __global const GridHeader *grids, __global const uint *cell_start,
                                 __global const float4 *object_normals, __global const uint *side_bits, GATHER_ARGS) {
    uint s0 = get_global_id(0) * 2u * LANES, s1 = s0 + LANES;
    if (s0 >= n_slots) return;
    PL(Packet) A = PL(packet_load)(hp, n_slots, s0, object_normals);
    PL(Packet) B = PL(packet_load)(hp, n_slots, s1, object_normals);
    if (A.obj != NO_OBJECT && A.obj == B.obj && A.side < 2u && A.side == B.side) {
        PL(packet_pair_walk)(&A, &B, A.side, ppos, ppow, grids, cell_start, side_bits);
    } else if (A.obj != NO_OBJECT && A.obj == B.obj) {
        PL(packet_box_walk)(&A, &B, 1, hp, n_slots, ppos, ppow, grids, cell_start, side_bits);
    } else {
        if (A.obj != NO_OBJECT) PL(packet_box_walk)(&A, &B, 0, hp, n_slots, ppos, ppow, grids, cell_start, side_bits);
        if (B.obj != NO_OBJECT) PL(packet_box_walk)(&B, &A, 0, hp, n_slots, ppos, ppow, grids, cell_start, side_bits);
    }
    PL(packet_finish)(&A, hp, n_slots, s0, alpha, mode, out_m, out_flux, tests);
    if (s1 < n_slots) PL(packet_finish)(&B, hp, n_slots, s1, alpha, mode, out_m, out_flux, tests);
}
#endif
#undef PACKET_KEEPS
#undef PACKET_PAIR_ROWS_
#undef SIDE_ONE_NORMAL
#undef SIDE_PER_LANE
#undef NO_OBJECT
