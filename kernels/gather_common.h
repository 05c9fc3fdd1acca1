/* What every gather rung shares: the photon rule (photon_counts: |x_p - x_h|^2 <= R^2 in the
 * distance mode's arithmetic, and the lit side, lit_side.h; the same object is guaranteed by the
 * rung: the sorted and grid rungs read only the object's photon ranges, naive and local compare
 * the object id the photon power's w holds), test counting, and the progressive update (paper
 * eqs. 2-3, src/ppm.rs::progressive_update) or the gather-only output. The rule's Rust twin is
 * clustering/src/lit_side.rs::photon_counts. Photon arrays: position xyz + packed direction of
 * travel (w, bits), power rgb + object id (w, bits). Those w lanes are raw integer bits, often
 * denormal floats. The rungs' float3 sums over the power (acc += ppow[i].xyz) cost nothing
 * measurable from them on PoCL (AMD EPYC: a coded object id there moved no rung), but the
 * hitpoint's w words, which the update multiplies, made grid-packet 15-25 % slower as raw bits
 * and are coded (docs/decisions.md "A hitpoint in one cache line"): a kernel that multiplies
 * photon vectors should be timed with that in mind. */
#ifndef PPMLAB_GATHER_COMMON_H
#define PPMLAB_GATHER_COMMON_H

#ifdef DISTANCE_MANUAL
/* Hand-written squared distance against R^2 (paper: "manual distance"). */
#define WITHIN(h, r2, r, p) ((((h).x - (p).x) * ((h).x - (p).x) + ((h).y - (p).y) * ((h).y - (p).y) + ((h).z - (p).z) * ((h).z - (p).z)) <= (r2))
#else
/* OpenCL's distance() against R. */
#define WITHIN(h, r2, r, p) (distance((h), (p).xyz) <= (r))
#endif

/* The photon rule, for a photon on the hitpoint's object: within R and on the lit side. */
inline int photon_counts(float3 h, float r2, float r, float3 nh, float4 p) {
#ifdef LIT_SIDE_OFF
    /* Measurement only (bench-gather --rule-cost): the rule without its side test. */
    return WITHIN(h, r2, r, p);
#else
    return WITHIN(h, r2, r, p) && lit_side(nh, as_uint(p.w));
#endif
}

#ifdef COUNT_TESTS
#define COUNT_TEST() (n_tests++)
#define COUNT_TESTS_N(k) (n_tests += (k))
/* Photons a local-memory rung stages for its whole workgroup (the same in every lane). */
#define COUNT_STAGED(k) (n_staged += (k))
#else
#define COUNT_TEST() ((void)0)
#define COUNT_TESTS_N(k) ((void)0)
#define COUNT_STAGED(k) ((void)0)
#endif

/* The per-thread rungs' prologue: one work-item per slot, its hitpoint's validity, position,
 * object, R^2 and R, and the accumulators every rung fills (m, acc, n_tests; n_staged stays 0: no staging). */
#define GATHER_THREAD_PROLOGUE()        \
    uint slot = get_global_id(0);       \
    if (slot >= n_slots) return;        \
    uint valid = HP_VALID(hp[slot]);    \
    float4 pr = hp[slot].pos_r2;        \
    uint obj = HP_OBJECT(hp[slot]);     \
    float3 h = pr.xyz;                  \
    float3 nh = hp[slot].normal_n.xyz;  \
    float r2 = pr.w, r = sqrt(r2);      \
    uint m = 0u, n_tests = 0u;          \
    const uint n_staged = 0u;           \
    float3 acc = (float3)(0.0f)

/* The local-memory rungs' prologue: one work-item per slot; slots past the end (the last
 * workgroup's padding) load nothing and are invalid, but still take part in every barrier. */
#define GATHER_GROUP_PROLOGUE()                                                   \
    uint slot = get_global_id(0), lid = get_local_id(0), w = get_local_size(0);   \
    uint valid = slot < n_slots ? HP_VALID(hp[slot]) : 0u;                        \
    float4 pr = slot < n_slots ? hp[slot].pos_r2 : (float4)(0.0f);                \
    float3 h = pr.xyz;                                                            \
    float3 nh = slot < n_slots ? hp[slot].normal_n.xyz : (float3)(0.0f);          \
    float r2 = pr.w, r = sqrt(r2);                                                \
    uint m = 0u, n_tests = 0u, n_staged = 0u;                                     \
    float3 acc = (float3)(0.0f)

/* Stages photons [t0, min(t0 + w, b)) into local memory, one per work-item, and waits for the
 * whole workgroup. Every work-item of the group must call it. */
inline void stage_tile(__global const float4 *ppos, __global const float4 *ppow, __local float4 *lpos, __local float4 *lpow, uint t0, uint b, uint lid) {
    if (t0 + lid < b) { lpos[lid] = ppos[t0 + lid]; lpow[lid] = ppow[t0 + lid]; }
    barrier(CLK_LOCAL_MEM_FENCE);
}

#define GATHER_ARGS float alpha, uint mode, __global uint *out_m, __global float4 *out_flux, __global uint *tests

/* mode 0: progressive update in place; mode 1: write (M, flux) only. */
inline void gather_finish(__global Hitpoint *hp, uint slot, uint valid, uint m, float3 acc, uint n_tests, uint n_staged, GATHER_ARGS) {
#ifdef COUNT_TESTS
    tests[3u * slot] = n_tests;
    tests[3u * slot + 1u] = m;
    tests[3u * slot + 2u] = n_staged;
#endif
    float3 flux = valid ? hp[slot].weight.xyz * acc : (float3)(0.0f);
    if (mode == 1u) {
        out_m[slot] = m;
        out_flux[slot] = (float4)(flux, 0.0f);
        return;
    }
    if (m == 0u || !valid) return;
    float n = hp[slot].normal_n.w;
    float mf = (float)m;
    float ratio = (n + alpha * mf) / (n + mf);
    hp[slot].normal_n.w = n + alpha * mf;
    hp[slot].pos_r2.w = hp[slot].pos_r2.w * ratio;
    float4 tau = hp[slot].tau;
    /* w written back as read: it holds the pixel and the valid bit. */
    hp[slot].tau = (float4)((tau.x + flux.x) * ratio, (tau.y + flux.y) * ratio, (tau.z + flux.z) * ratio, tau.w);
}

#endif
