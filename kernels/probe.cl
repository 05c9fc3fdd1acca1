/* Test probes: sizeof/offsetof of every shared struct, the RNG, the grid functions, the BVH trace
 * and the photon pass's sampling helpers. */
#define OFF(T, f) ((uint)__builtin_offsetof(T, f))

__kernel void layout_probe(__global uint *out) {
    uint k = 0u;
    out[k++] = sizeof(Material); out[k++] = OFF(Material, albedo); out[k++] = OFF(Material, emission); out[k++] = OFF(Material, kind); out[k++] = OFF(Material, ior); out[k++] = OFF(Material, _pad);
    out[k++] = sizeof(Triangle); out[k++] = OFF(Triangle, v0); out[k++] = OFF(Triangle, v1); out[k++] = OFF(Triangle, v2); out[k++] = OFF(Triangle, normal); out[k++] = OFF(Triangle, material); out[k++] = OFF(Triangle, object); out[k++] = OFF(Triangle, spawn_delta); out[k++] = OFF(Triangle, normal_codes);
    out[k++] = sizeof(Bvh4Node); out[k++] = OFF(Bvh4Node, min_x); out[k++] = OFF(Bvh4Node, min_y); out[k++] = OFF(Bvh4Node, min_z); out[k++] = OFF(Bvh4Node, max_x); out[k++] = OFF(Bvh4Node, max_y); out[k++] = OFF(Bvh4Node, max_z); out[k++] = OFF(Bvh4Node, child);
    out[k++] = sizeof(Hitpoint); out[k++] = OFF(Hitpoint, pos_r2); out[k++] = OFF(Hitpoint, normal_n); out[k++] = OFF(Hitpoint, weight); out[k++] = OFF(Hitpoint, tau); out[k++] = OFF(Hitpoint, weight) + 12; out[k++] = OFF(Hitpoint, tau) + 12;
    out[k++] = sizeof(Photon); out[k++] = OFF(Photon, position); out[k++] = OFF(Photon, power); out[k++] = OFF(Photon, object); out[k++] = OFF(Photon, path); out[k++] = OFF(Photon, bounce); out[k++] = OFF(Photon, side);
    out[k++] = sizeof(PointLight); out[k++] = OFF(PointLight, position); out[k++] = OFF(PointLight, power);
    out[k++] = sizeof(Emitter); out[k++] = OFF(Emitter, power_pdf); out[k++] = OFF(Emitter, cdf); out[k++] = OFF(Emitter, triangle); out[k++] = OFF(Emitter, light); out[k++] = OFF(Emitter, _pad);
    out[k++] = sizeof(CameraData); out[k++] = OFF(CameraData, eye); out[k++] = OFF(CameraData, forward); out[k++] = OFF(CameraData, right); out[k++] = OFF(CameraData, up);
    out[k++] = sizeof(GridHeader); out[k++] = OFF(GridHeader, min_w); out[k++] = OFF(GridHeader, dims); out[k++] = OFF(GridHeader, base); out[k++] = OFF(GridHeader, row_axis); out[k++] = OFF(GridHeader, row_w); out[k++] = OFF(GridHeader, pad_);
    out[k++] = 0xFFFFFFFFu;
}

/* in: (seed, stream, index, dim) per entry; out: the u32 and the f32 bits. */
__kernel void rng_probe(__global const uint4 *in, uint n, __global uint2 *out) {
    uint i = get_global_id(0);
    if (i >= n) return;
    uint4 c = in[i];
    out[i] = (uint2)(random_u32(c.x, c.y, c.z, c.w), as_uint(random_f32(c.x, c.y, c.z, c.w)));
}

/* One grid per point: cell coords and linear index. */
__kernel void grid_probe(__global const GridHeader *grids, __global const float4 *pts, uint n, __global uint4 *out) {
    uint i = get_global_id(0);
    if (i >= n) return;
    uint3 c = grid_cell_of(grids[i], pts[i].xyz);
    out[i] = (uint4)(c, grid_linear_index(grids[i], c));
}

/* The nearest hit of each ray (rays[2i]: origin, rays[2i + 1]: direction, in xyz) with t > 0:
 * (triangle or NO_HIT, t bits), as the eye and photon passes trace. */
__kernel void trace_probe(__global const float *lanes, uint stride,
                          __global const Bvh4Node *nodes, uint n_nodes, __global const float4 *rays, uint n,
                          __global uint2 *out) {
    uint i = get_global_id(0);
    if (i >= n) return;
    float t;
    uint ti = trace(nodes, n_nodes, lanes, stride, rays[2u * i].xyz, rays[2u * i + 1u].xyz, 0.0f, &t);
    out[i] = (uint2)(ti, as_uint(t));
}

/* The photon pass's branch-free helpers (kernels/lit_side.h, kernels/sampling.h) per entry: dir_u
 * (direction in xyz, u in w) and r give (oct_encode(direction), cos_sin_2pi(u)'s bits, the bits
 * of round_half_away(r) as an int). */
__kernel void sampling_probe(__global const float4 *dir_u, __global const float *r, uint n, __global uint4 *out) {
    uint i = get_global_id(0);
    if (i >= n) return;
    float4 x = dir_u[i];
    float2 cs = cos_sin_2pi(x.w);
    out[i] = (uint4)(oct_encode(x.xyz), as_uint(cs.x), as_uint(cs.y), (uint)round_half_away(r[i]));
}
