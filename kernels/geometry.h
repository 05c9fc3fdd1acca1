/* Watertight ray-triangle intersection, iterative BVH traversal and spawn_origin: the mirror of
 * src/geometry.rs (its doc explains why no ray passes through a closed surface).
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

/* The slab test's widening of a box's exit distance: 1 + 2 gamma(3) (src/geometry.rs BOX_SLACK). */
#define BOX_SLACK 0x1.000006p+0f
/* spawn_origin's offset: SPAWN_ULPS (64) times the unit roundoff 2^-24. */
#define SPAWN_SCALE 0x1p-18f

inline float comp3(float3 v, int k) { return k == 0 ? v.x : (k == 1 ? v.y : v.z); }

/* A ray prepared for the watertight test: the axis of its largest direction component becomes z
 * (kx, ky, kz) and the shear (sx, sy, sz) maps the direction to +z. */
typedef struct { float3 o; int kx, ky, kz; float sx, sy, sz; } RayFrame;

inline RayFrame ray_frame(float3 o, float3 d) {
    RayFrame f;
    float3 a = fabs(d);
    f.kz = a.x > a.y ? (a.x > a.z ? 0 : 2) : (a.y > a.z ? 1 : 2);
    f.kx = f.kz == 2 ? 0 : f.kz + 1;
    f.ky = f.kx == 2 ? 0 : f.kx + 1;
    float dz = comp3(d, f.kz);
    f.sx = -comp3(d, f.kx) / dz;
    f.sy = -comp3(d, f.ky) / dz;
    f.sz = 1.0f / dz;
    f.o = o;
    return f;
}

/* Watertight ray-triangle test (Woop, Benthin, Wald 2013; pbrt-v4 without the double fallback);
 * returns 1 and writes t when t in (t_min, t_max). The rejections are combined without early
 * returns: photon rays are incoherent, and a branch per test mispredicts. */
__attribute__((always_inline)) inline int intersect_triangle(const RayFrame *f, __global const Triangle *tri, float t_min, float t_max, float *t_out) {
    float3 p0 = tri->v0.xyz - f->o;
    float3 p1 = tri->v1.xyz - f->o;
    float3 p2 = tri->v2.xyz - f->o;
    float z0 = comp3(p0, f->kz), z1 = comp3(p1, f->kz), z2 = comp3(p2, f->kz);
    float x0 = comp3(p0, f->kx) + f->sx * z0, y0 = comp3(p0, f->ky) + f->sy * z0;
    float x1 = comp3(p1, f->kx) + f->sx * z1, y1 = comp3(p1, f->ky) + f->sy * z1;
    float x2 = comp3(p2, f->kx) + f->sx * z2, y2 = comp3(p2, f->ky) + f->sy * z2;
    float e0 = x1 * y2 - y1 * x2;
    float e1 = x2 * y0 - y2 * x0;
    float e2 = x0 * y1 - y0 * x1;
    int outside = ((e0 < 0.0f) | (e1 < 0.0f) | (e2 < 0.0f)) & ((e0 > 0.0f) | (e1 > 0.0f) | (e2 > 0.0f));
    float det = e0 + e1 + e2;
    z0 = z0 * f->sz; z1 = z1 * f->sz; z2 = z2 * f->sz;
    float t_scaled = e0 * z0 + e1 * z1 + e2 * z2;
    int behind = ((det < 0.0f) & ((t_scaled >= 0.0f) | (t_scaled < t_max * det)))
               | ((det > 0.0f) & ((t_scaled <= 0.0f) | (t_scaled > t_max * det)));
    float t = t_scaled * (1.0f / det);
    int hit = !(outside | behind | (det == 0.0f)) & (t > t_min) & (t < t_max);
    *t_out = t;
    return hit;
}

/* The origin of a ray leaving `tri` at (or near) p on the side of n (the unit geometric normal
 * or its opposite): the point of the triangle nearest p, moved 4 delta from every edge that is
 * not flat (vertex w = 1 marks the opposite edge flat; the centroid if the triangle is narrower), then delta off the plane along n; delta = 64 u m, m the
 * largest coordinate of |v0| + |e1| + |e2| (e1 = v1 - v0, e2 = v2 - v0). The mirror of spawn_origin in src/geometry.rs. */
inline float3 spawn_origin(__global const Triangle *tri, float3 p, float3 n) {
    float3 v0 = tri->v0.xyz, ng = tri->normal.xyz;
    float3 e1 = tri->v1.xyz - v0, e2 = tri->v2.xyz - v0;
    float two_area = 2.0f * tri->normal.w;
    float3 w = p - v0;
    float b1 = dot3(cross3(w, e2), ng) / two_area;
    float b2 = dot3(cross3(e1, w), ng) / two_area;
    float b0 = 1.0f - b1 - b2;
    float delta = SPAWN_SCALE * max_element3((fabs(v0) + fabs(e1)) + fabs(e2));
    float s = 4.0f * delta / two_area;
    float beta0 = s * length3(e2 - e1) * (1.0f - tri->v0.w);
    float beta1 = s * length3(e2) * (1.0f - tri->v1.w);
    float beta2 = s * length3(e1) * (1.0f - tri->v2.w);
    float room = 1.0f - ((beta0 + beta1) + beta2);
    float c0 = fmax(b0 - beta0, 0.0f), c1 = fmax(b1 - beta1, 0.0f), c2 = fmax(b2 - beta2, 0.0f);
    float sum = (c0 + c1) + c2;
    if (room > 0.0f && sum > 0.0f) {
        float k = room / sum;
        b1 = beta1 + c1 * k;
        b2 = beta2 + c2 * k;
    } else {
        b1 = 0x1.555556p-2f;
        b2 = 0x1.555556p-2f;
    }
    float3 q = (v0 + e1 * b1) + e2 * b2;
    return q + n * delta;
}

/* Slab test, the exit distance widened by BOX_SLACK; the entry distance in *t_enter (the mirror
 * of intersect_box in src/geometry.rs, which returns it). Each axis's near plane is chosen by the
 * sign of 1/d, and the distances are folded with plain comparisons: a NaN (0 x inf, the origin in
 * a face plane and the direction parallel to it) fails them and leaves its axis unbounded, so no
 * NaN-aware fmin/fmax is needed. */
__attribute__((always_inline)) inline int box_entry(__global const BvhNode *n, float3 o, float3 inv_dir, float t_max, float *t_enter) {
    int3 neg = isless(inv_dir, (float3)(0.0f));
    float3 lo = (float3)(n->min_x, n->min_y, n->min_z), hi = (float3)(n->max_x, n->max_y, n->max_z);
    float3 tn = (select(lo, hi, neg) - o) * inv_dir;
    float3 tf = (select(hi, lo, neg) - o) * inv_dir;
    float enter = 0.0f, exit = INFINITY;
    enter = tn.x > enter ? tn.x : enter;
    enter = tn.y > enter ? tn.y : enter;
    enter = tn.z > enter ? tn.z : enter;
    exit = tf.x < exit ? tf.x : exit;
    exit = tf.y < exit ? tf.y : exit;
    exit = tf.z < exit ? tf.z : exit;
    exit = exit * BOX_SLACK;
    exit = exit < t_max ? exit : t_max;
    *t_enter = enter;
    return enter <= exit;
}

/* Nearest hit, front to back (src/geometry.rs trace): returns the triangle index (or NO_HIT)
 * and writes t. An inner node tests both children's boxes and pushes the farther first, each
 * with its entry distance; a popped node whose entry lies beyond the nearest hit is skipped. */
__attribute__((always_inline)) inline uint trace(__global const BvhNode *nodes, uint n_nodes, __global const Triangle *tris, float3 o, float3 d, float t_min, float *t_hit) {
    *t_hit = INFINITY;
    if (n_nodes == 0u) return NO_HIT;
    RayFrame frame = ray_frame(o, d);
    float3 inv_dir = (float3)(1.0f, 1.0f, 1.0f) / d;
    uint best = NO_HIT;
    float t_max = INFINITY;
    float t_root;
    if (!box_entry(&nodes[0], o, inv_dir, t_max, &t_root)) return NO_HIT;
    uint stack[BVH_STACK];
    float enter[BVH_STACK];
    stack[0] = 0u;
    enter[0] = t_root;
    uint sp = 1u;
    while (sp > 0u) {
        sp -= 1u;
        if (enter[sp] > t_max) continue;
        __global const BvhNode *node = &nodes[stack[sp]];
        if (node->count > 0u) {
            for (uint i = node->left_first; i < node->left_first + node->count; i++) {
                float t;
                int h = intersect_triangle(&frame, &tris[i], t_min, t_max, &t);
                t_max = h ? t : t_max; best = h ? i : best;
            }
            continue;
        }
        uint l = node->left_first, r = l + 1u;
        float a, b;
        int hl = box_entry(&nodes[l], o, inv_dir, t_max, &a);
        int hr = box_entry(&nodes[r], o, inv_dir, t_max, &b);
        if (hl && hr) {
            if (sp + 2u <= BVH_STACK) {
                int right_near = b < a;
                stack[sp] = right_near ? l : r; enter[sp] = right_near ? a : b;
                stack[sp + 1u] = right_near ? r : l; enter[sp + 1u] = right_near ? b : a;
                sp += 2u;
            }
        } else if (hl) {
            if (sp < BVH_STACK) { stack[sp] = l; enter[sp] = a; sp += 1u; }
        } else if (hr) {
            if (sp < BVH_STACK) { stack[sp] = r; enter[sp] = b; sp += 1u; }
        }
    }
    *t_hit = t_max;
    return best;
}

#endif
