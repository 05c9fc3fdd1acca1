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

/* The slab test's widening of a box's exit distance: 1 + 2 gamma(3) (src/geometry.rs BOX_SLACK). */
#define BOX_SLACK 0x1.000006p+0f

/* A ray prepared for the watertight test: the axis of its largest direction component becomes z
 * (kx, ky, kz), op is the origin's components in that order (okx, oky, okz), and the shear
 * (sx, sy, sz) maps the direction to +z. */
typedef struct { float3 op; int kx, ky, kz; float sx, sy, sz; } RayFrame;

/* The components of v in the order (kx, ky, kz) of the axis kz, picked by blends: photon rays'
 * axes are random, so a branch on them would mispredict. */
inline float3 permute_axes(float3 v, int3 z_is_x, int3 z_is_y) {
    return select(select(v, v.zxy, z_is_y), v.yzx, z_is_x);
}

inline RayFrame ray_frame(float3 o, float3 d) {
    RayFrame f;
    float3 a = fabs(d);
    f.kz = a.x > a.y ? (a.x > a.z ? 0 : 2) : (a.y > a.z ? 1 : 2);
    f.kx = f.kz == 2 ? 0 : f.kz + 1;
    f.ky = f.kx == 2 ? 0 : f.kx + 1;
    int3 zx = (int3)(-(f.kz == 0)), zy = (int3)(-(f.kz == 1));
    float3 dp = permute_axes(d, zx, zy);
    f.sx = -dp.x / dp.z;
    f.sy = -dp.y / dp.z;
    f.sz = 1.0f / dp.z;
    f.op = permute_axes(o, zx, zy);
    return f;
}

/* Watertight ray-triangle test (Woop, Benthin, Wald 2013; pbrt-v4 without the double fallback)
 * of up to 4 consecutive triangles from `first` at once, lane k triangle first + k (lanes from
 * `count` on never hit): the mirror of intersect_frame in src/geometry.rs, lane by lane on the
 * same operands, so each lane's t has its bits. `lanes` holds the vertices as 9 rows of `stride`
 * floats (row 3v + a: coordinate a of vertex v; src/cl/triangle_lanes.rs), so the ray frame's
 * axes pick rows instead of components. Returns the lanes that hit within (t_min, t_max) and
 * writes their t. The rejections are combined without branches: photon rays are incoherent. */
__attribute__((always_inline)) inline int4 intersect_leaf4(const RayFrame *f, __global const float *lanes, uint stride, uint first, uint count, float t_min, float t_max, float4 *t_out) {
    float okx = f->op.x, oky = f->op.y, okz = f->op.z;
    __global const float *r = lanes + first;
#define LANE_ROW(v, a) vload4(0, r + (3u * (v) + (uint)(a)) * stride)
    float4 z0 = LANE_ROW(0u, f->kz) - okz, z1 = LANE_ROW(1u, f->kz) - okz, z2 = LANE_ROW(2u, f->kz) - okz;
    float4 x0 = (LANE_ROW(0u, f->kx) - okx) + f->sx * z0, y0 = (LANE_ROW(0u, f->ky) - oky) + f->sy * z0;
    float4 x1 = (LANE_ROW(1u, f->kx) - okx) + f->sx * z1, y1 = (LANE_ROW(1u, f->ky) - oky) + f->sy * z1;
    float4 x2 = (LANE_ROW(2u, f->kx) - okx) + f->sx * z2, y2 = (LANE_ROW(2u, f->ky) - oky) + f->sy * z2;
#undef LANE_ROW
    float4 e0 = x1 * y2 - y1 * x2;
    float4 e1 = x2 * y0 - y2 * x0;
    float4 e2 = x0 * y1 - y0 * x1;
    int4 outside = ((e0 < 0.0f) | (e1 < 0.0f) | (e2 < 0.0f)) & ((e0 > 0.0f) | (e1 > 0.0f) | (e2 > 0.0f));
    float4 det = e0 + e1 + e2;
    z0 = z0 * f->sz; z1 = z1 * f->sz; z2 = z2 * f->sz;
    float4 t_scaled = e0 * z0 + e1 * z1 + e2 * z2;
    int4 behind = ((det < 0.0f) & ((t_scaled >= 0.0f) | (t_scaled < t_max * det)))
                | ((det > 0.0f) & ((t_scaled <= 0.0f) | (t_scaled > t_max * det)));
    float4 t = t_scaled * (1.0f / det);
    int4 hit = ~(outside | behind | (det == 0.0f)) & (t > t_min) & (t < t_max) & ((int4)(0, 1, 2, 3) < (int4)((int)count));
    *t_out = t;
    return hit;
}

/* The origin of a ray leaving `tri` at (or near) p on the side of n (the unit geometric normal
 * or its opposite): the point of the triangle nearest p, moved inside it to at least the insets
 * beta_i stored in the vertices' w (4 delta from every edge that is not flat; the centroid if the
 * triangle is narrower), then delta (spawn_delta) off the plane along n. The mirror of
 * spawn_origin in src/geometry.rs; src/geometry.rs spawn_constants computes the constants. */
inline float3 spawn_origin(__global const Triangle *tri, float3 p, float3 n) {
    float3 v0 = tri->v0.xyz, ng = tri->normal.xyz;
    float3 e1 = tri->v1.xyz - v0, e2 = tri->v2.xyz - v0;
    float two_area = 2.0f * tri->normal.w;
    float3 w = p - v0;
    float ia = 1.0f / two_area;
    float b1 = dot3(cross3(w, e2), ng) * ia;
    float b2 = dot3(cross3(e1, w), ng) * ia;
    float b0 = 1.0f - b1 - b2;
    float beta0 = tri->v0.w, beta1 = tri->v1.w, beta2 = tri->v2.w;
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
    return q + n * tri->spawn_delta;
}

/* The slab test of the ray against a node's four boxes at once, each exit distance widened by
 * BOX_SLACK (the mirror of intersect_lanes in src/geometry.rs): returns the lanes hit within
 * t_max (an unused lane never is) and writes their entry distances. Each axis's near plane is
 * chosen by the sign of 1/d (near[a] indexes the node's float4 rows: min or max), and the
 * distances are folded with plain comparisons: a NaN (0 x inf, the origin in a face plane and
 * the direction parallel to it) fails them and leaves its axis unbounded. */
__attribute__((always_inline)) inline int4 lanes_entry(__global const Bvh4Node *n, float3 o, float3 inv_dir, int3 near, float t_max, float4 *t_enter) {
    __global const float4 *rows = (__global const float4 *)n;
    float4 tnx = (rows[near.x] - o.x) * inv_dir.x, tfx = (rows[3 - near.x] - o.x) * inv_dir.x;
    float4 tny = (rows[near.y] - o.y) * inv_dir.y, tfy = (rows[5 - near.y] - o.y) * inv_dir.y;
    float4 tnz = (rows[near.z] - o.z) * inv_dir.z, tfz = (rows[7 - near.z] - o.z) * inv_dir.z;
    float4 enter = (float4)(0.0f), exit = (float4)(INFINITY);
    enter = select(enter, tnx, tnx > enter);
    enter = select(enter, tny, tny > enter);
    enter = select(enter, tnz, tnz > enter);
    exit = select(exit, tfx, tfx < exit);
    exit = select(exit, tfy, tfy < exit);
    exit = select(exit, tfz, tfz < exit);
    exit = exit * BOX_SLACK;
    exit = select((float4)(t_max), exit, exit < t_max);
    *t_enter = enter;
    return (enter <= exit) & (n->child != BVH4_EMPTY);
}

/* Nearest hit, front to back (src/geometry.rs trace): returns the triangle index (or NO_HIT)
 * and writes t. An inner node tests its four boxes and pushes the lanes hit, farthest first,
 * each with its entry distance (equal entries: the lower lane is nearer), then goes on with the
 * nearest at once (the entry src/geometry.rs pops next, so both visit the same sequence; one
 * lane hit pushes nothing and skips the ranking); a leaf (at most 4 triangles: src/types.rs
 * MAX_LEAF_COUNT) tests them in one intersect_leaf4 against the nearest hit before it, and its
 * nearest hit wins (equal t: the lower triangle), as src/geometry.rs decides; a popped entry
 * beyond the nearest hit is skipped. The lanes missed are written above the new top, so every
 * node writes four entries without a branch. The triangles' vertices come from `lanes`
 * (src/cl/triangle_lanes.rs). Photon rays are incoherent, so the choices that depend on a ray
 * (its frame's axes, the leaf's nearest lane) are blends, not branches (measured: docs). */
__attribute__((always_inline)) inline uint trace(__global const Bvh4Node *nodes, uint n_nodes, __global const float *lanes, uint stride, float3 o, float3 d, float t_min, float *t_hit) {
    *t_hit = INFINITY;
    if (n_nodes == 0u) return NO_HIT;
    RayFrame frame = ray_frame(o, d);
    float3 inv_dir = (float3)(1.0f, 1.0f, 1.0f) / d;
    int3 near = (int3)(inv_dir.x < 0.0f ? 3 : 0, inv_dir.y < 0.0f ? 4 : 1, inv_dir.z < 0.0f ? 5 : 2);
    uint best = NO_HIT;
    float t_max = INFINITY;
    uint stack[BVH_STACK];
    float enter[BVH_STACK];
    uint sp = 0u;
    uint ref = 0u;
    for (;;) {
        if (ref & BVH4_LEAF) {
            uint first = ref & ((1u << BVH4_LEAF_COUNT_SHIFT) - 1u);
            uint end = first + ((ref & ~BVH4_LEAF) >> BVH4_LEAF_COUNT_SHIFT);
            float4 t4;
            int4 h4 = intersect_leaf4(&frame, lanes, stride, first, end - first, t_min, t_max, &t4);
            /* the nearest lane hit, without a branch: m < t_max exactly when a lane hit */
            float4 th = select((float4)(INFINITY), t4, h4);
            float m = fmin(fmin(th.x, th.y), fmin(th.z, th.w));
            int4 at = th == m;
            uint k = at.z ? 2u : 3u;
            k = at.y ? 1u : k;
            k = first + (at.x ? 0u : k);
            int closer = m < t_max;
            best = closer ? k : best;
            t_max = closer ? m : t_max;
        } else if (sp + 4u <= BVH_STACK) {
            __global const Bvh4Node *node = &nodes[ref];
            float4 e;
            int4 hit = lanes_entry(node, o, inv_dir, near, t_max, &e);
            int n_hit = -(hit.x + hit.y + hit.z + hit.w);
            if (n_hit == 1) {
                /* one box hit: its child is the nearest and nothing is pushed */
                uint4 child = node->child, h = as_uint4(hit);
                ref = (child.x & h.x) | (child.y & h.y) | (child.z & h.z) | (child.w & h.w);
                continue;
            }
            /* rank: the hit lanes nearer than each lane (ties: lower lanes); miss: the missed lanes before it */
            int4 lane = (int4)(0, 1, 2, 3);
            int4 nearer = (int4)(0), missed_before = (int4)(0);
            nearer -= hit.x & ((e.x < e) | ((e.x == e) & (0 < lane)));
            nearer -= hit.y & ((e.y < e) | ((e.y == e) & (1 < lane)));
            nearer -= hit.z & ((e.z < e) | ((e.z == e) & (2 < lane)));
            nearer -= hit.w & ((e.w < e) | ((e.w == e) & (3 < lane)));
            missed_before -= (~hit.x) & (0 < lane);
            missed_before -= (~hit.y) & (1 < lane);
            missed_before -= (~hit.z) & (2 < lane);
            if (n_hit > 0) {
                int4 pos = (int)sp + select(n_hit + missed_before, n_hit - 1 - nearer, hit);
                uint4 child = node->child;
                stack[pos.x] = child.x; enter[pos.x] = e.x;
                stack[pos.y] = child.y; enter[pos.y] = e.y;
                stack[pos.z] = child.z; enter[pos.z] = e.z;
                stack[pos.w] = child.w; enter[pos.w] = e.w;
                uint4 nearest = as_uint4(hit & (nearer == 0));
                ref = (child.x & nearest.x) | (child.y & nearest.y) | (child.z & nearest.z) | (child.w & nearest.w);
                sp += (uint)(n_hit - 1);
                continue;
            }
        }
        while (sp > 0u && enter[sp - 1u] > t_max) sp -= 1u;
        if (sp == 0u) break;
        sp -= 1u;
        ref = stack[sp];
    }
    *t_hit = t_max;
    return best;
}

#endif
