/* Shared plain-data types: the mirror of src/types.rs, field for field.
 * float4 and scalars only (never float3). */
#ifndef PPMLAB_TYPES_H
#define PPMLAB_TYPES_H

#define MATERIAL_DIFFUSE 0u
#define MATERIAL_MIRROR 1u
#define MATERIAL_GLASS 2u

typedef struct {
    float4 albedo;
    float4 emission;
    uint kind;
    float ior;
    uint _pad[2];
} Material;

typedef struct {
    float4 v0; /* w: spawn_origin's inset beta0, 0 across a flat edge (geometry::spawn_constants) */
    float4 v1; /* vertices, not edges: shared corners stay bit-identical (watertight test) */
    float4 v2;
    float4 normal; /* w: area */
    uint material;
    uint object;
    float spawn_delta; /* spawn_origin's offset off the plane */
    uint normal_codes; /* oct_encode of the normal (low 16 bits) and of its opposite (high) */
} Triangle;

/* A node of the 4-wide BVH (src/types.rs Bvh4Node): the children's boxes, one lane each, and
 * their references: an inner node's index, a leaf's BVH4_LEAF | count << 26 | first, or
 * BVH4_EMPTY for an unused lane (src/types.rs bvh4_ref). */
#define BVH4_LEAF 0x80000000u
#define BVH4_LEAF_COUNT_SHIFT 26u
#define BVH4_EMPTY 0xFFFFFFFFu

typedef struct {
    float4 min_x, min_y, min_z;
    float4 max_x, max_y, max_z;
    uint4 child;
} Bvh4Node;

/* 64 bytes, one cache line (Rust Hitpoint): the object id rides in weight's w and the pixel with
 * its valid bit in tau's w, as coded words (Rust Hitpoint::code: the bits of 1.0f plus the
 * value, a normal float, so that the vector arithmetic on weight and tau meets no denormal in
 * the w lanes it drops), read through HP_OBJECT, HP_PIXEL and HP_VALID; a write of tau keeps
 * its w. */
typedef struct {
    float4 pos_r2;   /* xyz position, w R^2 */
    float4 normal_n; /* xyz normal, w N */
    float4 weight;   /* xyz throughput x BRDF, w the object id, coded */
    float4 tau;      /* xyz accumulated flux, w the pixel, coded, | HITPOINT_VALID for a real one */
} Hitpoint;

#define HITPOINT_VALID 0x80000000u
#define HITPOINT_CODE_ONE 0x3F800000u
#define HP_CODE(v) (HITPOINT_CODE_ONE + (v))
#define HP_DECODE(w) sub_sat(as_uint(w) & ~HITPOINT_VALID, HITPOINT_CODE_ONE)
#define HP_OBJECT(h) HP_DECODE((h).weight.w)
#define HP_PIXEL(h) HP_DECODE((h).tau.w)
#define HP_VALID(h) (as_uint((h).tau.w) >> 31)

/* A photon as the host records it (src/cpu/photon.rs, and src/cl/photons.rs reading a pass's
 * slots back); the kernels store its fields as two float4 (photon.cl). */
typedef struct {
    float4 position;
    float4 power;
    uint object;
    uint path;
    uint bounce;
    uint side; /* direction of travel and oriented surface normal, packed (lit_side.h) */
} Photon;

typedef struct {
    float4 position;
    float4 power;
} PointLight;

typedef struct {
    float4 power_pdf;
    float cdf;
    uint triangle;
    uint light;
    uint _pad;
} Emitter;

typedef struct {
    float4 eye;
    float4 forward;
    float4 right;
    float4 up;
} CameraData;

#endif
