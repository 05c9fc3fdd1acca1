/* Ray-triangle intersection and iterative BVH traversal: the mirror of src/geometry.rs.
 * Vector helpers follow glam's operation order so results match the CPU reference. */
#ifndef PPMLAB_GEOMETRY_H
#define PPMLAB_GEOMETRY_H

#define BVH_STACK 64
#define NO_HIT 0xFFFFFFFFu

inline float dot3(float3 a, float3 b) { return (a.x * b.x) + (a.y * b.y) + (a.z * b.z); }
inline float3 cross3(float3 a, float3 b) {
    return (float3)(a.y * b.z - b.y * a.z, a.z * b.x - b.z * a.x, a.x * b.y - b.x * a.y);
}
inline float length3(float3 a) { return sqrt(dot3(a, a)); }
inline float3 normalize3(float3 a) { float k = 1.0f / length3(a); return a * k; }
inline float max_element3(float3 a) { return fmax(a.x, fmax(a.y, a.z)); }
inline float min_element3(float3 a) { return fmin(a.x, fmin(a.y, a.z)); }

/* Moller-Trumbore; returns 1 and writes t when t in (t_min, t_max). */
inline int intersect_triangle(float3 o, float3 d, __global const Triangle *tri, float t_min, float t_max, float *t_out) {
    float3 e1 = tri->e1.xyz;
    float3 e2 = tri->e2.xyz;
    float3 p = cross3(d, e2);
    float det = dot3(e1, p);
    if (fabs(det) < 1e-12f) return 0;
    float inv = 1.0f / det;
    float3 s = o - tri->v0.xyz;
    float u = dot3(s, p) * inv;
    if (!(u >= 0.0f && u <= 1.0f)) return 0;
    float3 q = cross3(s, e1);
    float v = dot3(d, q) * inv;
    if (v < 0.0f || u + v > 1.0f) return 0;
    float t = dot3(e2, q) * inv;
    if (t > t_min && t < t_max) { *t_out = t; return 1; }
    return 0;
}

inline int intersect_box(__global const BvhNode *n, float3 o, float3 inv_dir, float t_max) {
    float3 t0 = ((float3)(n->min_x, n->min_y, n->min_z) - o) * inv_dir;
    float3 t1 = ((float3)(n->max_x, n->max_y, n->max_z) - o) * inv_dir;
    float tmin = fmax(max_element3(fmin(t0, t1)), 0.0f);
    float tmax = fmin(min_element3(fmax(t0, t1)), t_max);
    return tmin <= tmax;
}

/* Nearest hit: returns the triangle index (or NO_HIT) and writes t. */
inline uint trace(__global const BvhNode *nodes, uint n_nodes, __global const Triangle *tris, float3 o, float3 d, float t_min, float *t_hit) {
    if (n_nodes == 0u) return NO_HIT;
    float3 inv_dir = (float3)(1.0f, 1.0f, 1.0f) / d;
    uint best = NO_HIT;
    float t_max = INFINITY;
    uint stack[BVH_STACK];
    stack[0] = 0u;
    uint sp = 1u;
    while (sp > 0u) {
        sp -= 1u;
        __global const BvhNode *node = &nodes[stack[sp]];
        if (!intersect_box(node, o, inv_dir, t_max)) continue;
        if (node->count > 0u) {
            for (uint i = node->left_first; i < node->left_first + node->count; i++) {
                float t;
                if (intersect_triangle(o, d, &tris[i], t_min, t_max, &t)) { t_max = t; best = i; }
            }
        } else if (sp + 2u <= BVH_STACK) {
            stack[sp] = node->left_first;
            stack[sp + 1u] = node->left_first + 1u;
            sp += 2u;
        }
    }
    *t_hit = t_max;
    return best;
}

#endif
