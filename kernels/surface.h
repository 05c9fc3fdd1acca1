/* Where a ray meets a surface (the eye and photon passes): the mirror of src/surface.rs, in the
 * same operation order. The triangle and its material, the hit point, the geometric normal, the
 * normal oriented toward the side the ray arrived from, and the origins of the rays leaving it
 * on that side (a reflection or a diffuse bounce) or through it (a refraction). */
#ifndef PPMLAB_SURFACE_H
#define PPMLAB_SURFACE_H

typedef struct {
    __global const Triangle *tri;
    Material mat;
    float3 x, ng, n;
    int front;
} SurfaceHit;

inline SurfaceHit surface_hit(__global const Triangle *tris, __global const Material *mats, uint ti,
                              float3 o, float3 d, float t) {
    SurfaceHit s;
    s.tri = &tris[ti];
    s.mat = mats[s.tri->material];
    s.x = o + d * t;
    s.ng = s.tri->normal.xyz;
    s.front = dot3(d, s.ng) < 0.0f;
    s.n = select(-s.ng, s.ng, (int3)(-s.front));
    return s;
}

/* Origin of a ray leaving on the arrival side (reflection, diffuse bounce). */
inline float3 leave_origin(const SurfaceHit *s) { return spawn_origin(s->tri, s->x, s->n); }

/* Origin of a ray continuing through the surface (refraction). */
inline float3 transmit_origin(const SurfaceHit *s) { return spawn_origin(s->tri, s->x, -s->n); }

#endif
