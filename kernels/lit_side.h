/* The lit-side photon rule and the photon side word: the mirror of clustering/src/lit_side.rs,
 * operation for operation. A photon counts for a hitpoint only when it arrived from the side of
 * the surface the hitpoint is seen from, dot(n_h, -w_p) > 0, on a surface facing that side,
 * dot(n_h, n_p) > SURFACE_COS_MIN: n_h the hitpoint's normal oriented toward the eye, w_p the
 * photon's direction of travel, n_p the normal of the surface it landed on oriented toward the
 * side it arrived from. The side word packs w_p (low 16 bits) and n_p (high 16 bits), each an
 * octahedral map quantised to two signed 8-bit integers. */
#ifndef PPMLAB_LIT_SIDE_H
#define PPMLAB_LIT_SIDE_H

#define OCT_STEPS 127
#define SURFACE_COS_MIN 0.02f

inline float sign_not_zero(float x) { return x >= 0.0f ? 1.0f : -1.0f; }

/* C's round (half away from zero, as Rust's f32::round) to an int, for |x| <= OCT_STEPS: the
 * conversion truncates and x - (float)i is exact. (OpenCL's round and trunc are library routines
 * with branches for the whole float range.) */
inline int round_half_away(float x) {
    int i = (int)x;
    float f = x - (float)i;
    return i + (f >= 0.5f ? 1 : 0) - (f <= -0.5f ? 1 : 0);
}

/* 16 bits: x in the low byte, y in the high byte (the photon pass, strict program). */
__attribute__((always_inline)) inline uint oct_encode(float3 d) {
    float l1 = fabs(d.x) + fabs(d.y) + fabs(d.z);
    float il = 1.0f / l1;
    float u = d.x * il, v = d.y * il;
    /* the lower hemisphere folded over, by a blend (photon directions are random) */
    float fu = (1.0f - fabs(v)) * sign_not_zero(u), fv = (1.0f - fabs(u)) * sign_not_zero(v);
    int lower = d.z < 0.0f;
    u = lower ? fu : u;
    v = lower ? fv : v;
    int qu = round_half_away(clamp(u, -1.0f, 1.0f) * (float)OCT_STEPS);
    int qv = round_half_away(clamp(v, -1.0f, 1.0f) * (float)OCT_STEPS);
    return (uint)(uchar)(char)qu | ((uint)(uchar)(char)qv << 8);
}

/* pack_side of a photon that landed on the side `front` of a surface whose Triangle.normal_codes
 * are `codes` (src/types.rs; clustering/src/lit_side.rs pack_side_coded). */
__attribute__((always_inline)) inline uint pack_side_coded(float3 direction, uint codes, int front) {
    return oct_encode(direction) | ((front ? (codes & 0xFFFFu) : (codes >> 16)) << 16);
}

/* The vector of 16 bits of oct_encode in quantisation units, exactly. */
__attribute__((always_inline)) inline float3 oct_decode_units(uint w) {
    int u = (int)(char)(uchar)(w & 0xFFu), v = (int)(char)(uchar)((w >> 8) & 0xFFu);
    int au = u < 0 ? -u : u, av = v < 0 ? -v : v;
    int z = OCT_STEPS - au - av;
    int du = z < 0 ? (OCT_STEPS - av) * (u >= 0 ? 1 : -1) : u;
    int dv = z < 0 ? (OCT_STEPS - au) * (v >= 0 ? 1 : -1) : v;
    return (float3)((float)du, (float)dv, (float)z);
}

inline int lit_side(float3 n, uint side) {
    float3 d = oct_decode_units(side & 0xFFFFu);
    float3 p = oct_decode_units(side >> 16);
    float towards = n.x * d.x + n.y * d.y + n.z * d.z;
    float facing = n.x * p.x + n.y * p.y + n.z * p.z;
    float len2 = p.x * p.x + p.y * p.y + p.z * p.z;
    float min2 = SURFACE_COS_MIN * SURFACE_COS_MIN;
    return towards < 0.0f && facing > 0.0f && facing * facing > min2 * len2;
}

#endif
