/* Eye pass (paper block 1), the mirror of src/cpu/eye.rs: one thread per pixel, iterative,
 * one hitpoint at the first diffuse surface after specular bounces. */
#define MAX_EYE_DEPTH 10u

__kernel void eye_pass(__global const Triangle *tris, __global const BvhNode *nodes, uint n_nodes,
                       __global const Material *mats, CameraData cam, uint width, uint height, uint seed, float eps,
                       __global Hitpoint *out_hp, __global float4 *out_direct) {
    uint pixel = get_global_id(0);
    if (pixel >= width * height) return;
    uint x = pixel % width, y = pixel / width;
    float u = 2.0f * ((float)x + 0.5f) / (float)width - 1.0f;
    float v = 1.0f - 2.0f * ((float)y + 0.5f) / (float)height;
    float3 o = cam.eye.xyz;
    float3 d = normalize3(cam.forward.xyz + cam.right.xyz * u + cam.up.xyz * v);
    float3 throughput = (float3)(1.0f, 1.0f, 1.0f);
    float3 direct = (float3)(0.0f, 0.0f, 0.0f);
    float travelled = 0.0f, distance_out = 0.0f;
    Hitpoint hp;
    hp.pos_r2 = (float4)(0.0f); hp.normal_n = (float4)(0.0f); hp.weight = (float4)(0.0f); hp.tau = (float4)(0.0f);
    hp.pixel = 0u; hp.object = 0u; hp.valid = 0u; hp._pad = 0u;
    for (uint depth = 0u; depth < MAX_EYE_DEPTH; depth++) {
        float t;
        uint ti = trace(nodes, n_nodes, tris, o, d, eps, &t);
        if (ti == NO_HIT) break;
        __global const Triangle *tri = &tris[ti];
        Material mat = mats[tri->material];
        float3 xh = o + d * t;
        travelled += t;
        float3 ng = tri->normal.xyz;
        int front = dot3(d, ng) < 0.0f;
        float3 n = front ? ng : -ng;
        int emitter = mat.emission.x > 0.0f || mat.emission.y > 0.0f || mat.emission.z > 0.0f;
        if (front && emitter) direct += throughput * mat.emission.xyz;
        if (mat.kind == MATERIAL_DIFFUSE) {
            float3 w = throughput * mat.albedo.xyz * PPM_FRAC_1_PI;
            hp.pos_r2 = (float4)(xh, 0.0f);
            hp.normal_n = (float4)(n, 0.0f);
            hp.weight = (float4)(w, 0.0f);
            hp.pixel = pixel;
            hp.object = tri->object;
            hp.valid = 1u;
            distance_out = travelled;
            break;
        } else if (mat.kind == MATERIAL_MIRROR) {
            throughput *= mat.albedo.xyz;
            o = xh + n * eps;
            d = reflect3(d, n);
        } else {
            float refl; float3 tdir;
            int ok = dielectric(d, ng, mat.ior, &refl, &tdir);
            float r = random_f32(seed, EYE_STREAM, pixel, depth);
            if (ok && r >= refl) { o = xh - n * eps; d = tdir; }
            else { o = xh + n * eps; d = reflect3(d, n); }
        }
    }
    out_hp[pixel] = hp;
    out_direct[pixel] = (float4)(direct, distance_out);
}
