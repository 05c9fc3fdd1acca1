/* Sampling and scattering helpers: the mirror of src/sampling.rs. */
#ifndef PPMLAB_SAMPLING_H
#define PPMLAB_SAMPLING_H

#define PPM_PI 3.14159265358979323846f
#define PPM_FRAC_1_PI 0.318309886183790671538f

inline void basis(float3 n, float3 *t, float3 *b) {
    float sign = n.z >= 0.0f ? 1.0f : -1.0f;
    float a = -1.0f / (sign + n.z);
    float bb = n.x * n.y * a;
    *t = (float3)(1.0f + sign * n.x * n.x * a, sign * bb, -sign * n.x);
    *b = (float3)(bb, sign + n.y * n.y * a, -n.y);
}

/* cos and sin of 2 pi u for u in [0, 1) (src/sampling.rs cos_sin_2pi, same operations): the
 * quadrant from 4u, exactly, then Taylor polynomials on [0, pi/2). */
inline float2 cos_sin_2pi(float u) {
    float t = u * 4.0f;
    int q = ((int)t) & 3;
    float a = (t - (float)q) * 0x1.921fb6p+0f;
    float a2 = a * a;
    float p = -0x1.ae6456p-26f;
    p = p * a2 + 0x1.71de3ap-19f;
    p = p * a2 - 0x1.a01a02p-13f;
    p = p * a2 + 0x1.111112p-7f;
    p = p * a2 - 0x1.555556p-3f;
    p = p * a2;
    float s = a * p + a;
    float c = 0x1.1eed8ep-29f;
    c = c * a2 - 0x1.27e4fcp-22f;
    c = c * a2 + 0x1.a01a02p-16f;
    c = c * a2 - 0x1.6c16c2p-10f;
    c = c * a2 + 0x1.555556p-5f;
    c = c * a2 - 0x1.0p-1f;
    c = c * a2 + 1.0f;
    /* q = 0..3: (c, s), (-s, c), (-c, -s), (s, -c), by a blend and sign flips (q is random,
     * so a branch on it would mispredict) */
    float2 v = select((float2)(c, s), (float2)(s, c), (int2)(-(q & 1)));
    uint2 flip = (uint2)((uint)((q + 1) & 2) << 30, (uint)(q & 2) << 30);
    return as_float2(as_uint2(v) ^ flip);
}

/* Not renormalised (src/sampling.rs cosine_hemisphere): unit to a few ulps. */
inline float3 cosine_hemisphere(float3 n, float u1, float u2) {
    float r = sqrt(u1);
    float2 cs = cos_sin_2pi(u2);
    float3 t, b;
    basis(n, &t, &b);
    float z = sqrt(fmax(1.0f - u1, 0.0f));
    return t * (r * cs.x) + b * (r * cs.y) + n * z;
}

inline float3 uniform_sphere(float u1, float u2) {
    float z = 1.0f - 2.0f * u1;
    float r = sqrt(fmax(1.0f - z * z, 0.0f));
    float2 cs = cos_sin_2pi(u2);
    return (float3)(r * cs.x, r * cs.y, z);
}

inline float3 triangle_point(float3 v0, float3 e1, float3 e2, float u1, float u2) {
    float su = sqrt(u1);
    float b0 = 1.0f - su;
    float b1 = u2 * su;
    return v0 + e1 * b0 + e2 * b1;
}

inline float3 reflect3(float3 d, float3 n) { return d - n * (2.0f * dot3(d, n)); }

/* Schlick Fresnel and Snell refraction; returns 0 under total internal reflection. */
inline int dielectric(float3 d, float3 n, float ior, float *reflectance, float3 *refracted) {
    int entering = dot3(d, n) < 0.0f;
    float3 nn = entering ? n : -n;
    float eta = entering ? 1.0f / ior : ior;
    float cos_i = -dot3(d, nn);
    float sin2_t = eta * eta * fmax(1.0f - cos_i * cos_i, 0.0f);
    if (sin2_t >= 1.0f) { *reflectance = 1.0f; return 0; }
    float cos_t = sqrt(1.0f - sin2_t);
    float a = (1.0f - ior) / (1.0f + ior);
    float r0 = a * a;
    float c = entering ? cos_i : cos_t;
    float x = 1.0f - c;
    float x2 = x * x;
    float x4 = x2 * x2;
    *reflectance = r0 + (1.0f - r0) * (x4 * x);
    *refracted = normalize3(d * eta + nn * (eta * cos_i - cos_t));
    return 1;
}

#endif
