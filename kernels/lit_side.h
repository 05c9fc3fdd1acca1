/* The lit-side photon rule and the photon direction's octahedral packing: the mirror of
 * clustering/src/lit_side.rs, operation for operation. A photon counts for a hitpoint only when
 * it arrived from the side of the surface the hitpoint is seen from: dot(n_h, -w_p) > 0, with
 * n_h the hitpoint's normal oriented toward the eye and w_p the photon's direction of travel,
 * packed into one 32-bit word (x: low 16 bits, y: high 16 bits, signed). */
#ifndef PPMLAB_LIT_SIDE_H
#define PPMLAB_LIT_SIDE_H

#define OCT_SCALE 32767.0f

inline float sign_not_zero(float x) { return x >= 0.0f ? 1.0f : -1.0f; }

/* Used by the photon pass (strict program): the same bits as oct_encode in Rust. */
inline uint oct_encode(float3 d) {
    float l1 = fabs(d.x) + fabs(d.y) + fabs(d.z);
    float u = d.x / l1, v = d.y / l1;
    if (d.z < 0.0f) {
        float au = fabs(u), av = fabs(v);
        u = (1.0f - av) * sign_not_zero(u);
        v = (1.0f - au) * sign_not_zero(v);
    }
    int qu = (int)round(clamp(u, -1.0f, 1.0f) * OCT_SCALE);
    int qv = (int)round(clamp(v, -1.0f, 1.0f) * OCT_SCALE);
    return (uint)(ushort)(short)qu | ((uint)(ushort)(short)qv << 16);
}

/* dot(n_h, -w_p) > 0, decoding w_p exactly in integer units (no division, no normalisation). */
inline int lit_side(float3 n, uint w) {
    int u = (int)(short)(ushort)(w & 0xFFFFu), v = (int)(short)(ushort)(w >> 16);
    int au = u < 0 ? -u : u, av = v < 0 ? -v : v;
    int z = 32767 - au - av;
    int du = z < 0 ? (32767 - av) * (u >= 0 ? 1 : -1) : u;
    int dv = z < 0 ? (32767 - au) * (v >= 0 ? 1 : -1) : v;
    return n.x * (float)du + n.y * (float)dv + n.z * (float)z < 0.0f;
}

#endif
