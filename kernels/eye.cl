/* Eye pass (paper block 1), the mirror of src/cpu/eye.rs: one thread per pixel, iterative. Each
 * branch of the pixel's eye path stores a hitpoint at its first diffuse surface after specular
 * bounces; at glass the path splits (reflected branch weight R, refracted 1 - R) while fewer
 * than `slots` branches exist, then one side is chosen with probability R.
 * Run twice: mode 0 counts each pixel's hitpoints (and writes its direct emission), a scan turns
 * the counts into offsets, mode 1 writes the hitpoints compacted at those offsets, in the order
 * the pixel's branches end (as the CPU). The trace is deterministic, so both runs agree.
 * Mode 2 (scenes without glass: one branch) runs once and writes every pixel's slot, `valid` 0
 * where the path found no diffuse surface; the host drops those. */
#define MAX_EYE_DEPTH 10u
#define MAX_EYE_BRANCHES 4u

__kernel void eye_pass(__global const Triangle *tris, __global const float *lanes, uint stride, __global const Bvh4Node *nodes, uint n_nodes,
                       __global const Material *mats, CameraData cam, uint width, uint height, uint seed, float eps,
                       uint slots, uint mode, __global uint *counts, __global const uint *offsets,
                       __global Hitpoint *out_hp, __global float *out_distance, __global float4 *out_direct) {
    uint pixel = get_global_id(0);
    if (pixel >= width * height) return;
    uint x = pixel % width, y = pixel / width;
    float u = 2.0f * ((float)x + 0.5f) / (float)width - 1.0f;
    float v = 1.0f - 2.0f * ((float)y + 0.5f) / (float)height;
    Hitpoint none;
    none.pos_r2 = (float4)(0.0f); none.normal_n = (float4)(0.0f); none.weight = (float4)(0.0f); none.tau = (float4)(0.0f);
    uint written = 0u, base = mode == 1u ? offsets[pixel] : pixel;
    if (mode == 2u) { out_hp[pixel] = none; out_distance[pixel] = 0.0f; }
    /* The pending branches (a stack; at most `slots` ever start). */
    float3 so[MAX_EYE_BRANCHES], sd[MAX_EYE_BRANCHES], st[MAX_EYE_BRANCHES];
    float strav[MAX_EYE_BRANCHES];
    uint sdepth[MAX_EYE_BRANCHES], sbranch[MAX_EYE_BRANCHES];
    so[0] = cam.eye.xyz;
    sd[0] = normalize3(cam.forward.xyz + cam.right.xyz * u + cam.up.xyz * v);
    st[0] = (float3)(1.0f, 1.0f, 1.0f);
    strav[0] = 0.0f; sdepth[0] = 0u; sbranch[0] = 0u;
    uint pending = 1u, started = 1u;
    float3 direct = (float3)(0.0f, 0.0f, 0.0f);
    uint rays = 0u;
    while (pending > 0u) {
        pending--;
        float3 o = so[pending], d = sd[pending], throughput = st[pending];
        float travelled = strav[pending];
        uint first = sdepth[pending], branch = sbranch[pending];
        for (uint depth = first; depth < MAX_EYE_DEPTH; depth++) {
            float t;
            rays++;
            uint ti = trace(nodes, n_nodes, lanes, stride, o, d, 0.0f, &t);
            if (ti == NO_HIT) break;
            SurfaceHit sh = surface_hit(tris, mats, ti, o, d, t);
            Material mat = sh.mat;
            float3 xh = sh.x, ng = sh.ng, n = sh.n;
            int front = sh.front;
            travelled += t;
            int emitter = mat.emission.x > 0.0f || mat.emission.y > 0.0f || mat.emission.z > 0.0f;
            if (front && emitter) direct += throughput * mat.emission.xyz;
            if (mat.kind == MATERIAL_DIFFUSE) {
                float3 w = throughput * mat.albedo.xyz * PPM_FRAC_1_PI;
                Hitpoint hp = none;
                hp.pos_r2 = (float4)(xh, 0.0f);
                hp.normal_n = (float4)(n, 0.0f);
                hp.weight = (float4)(w, as_float(HP_CODE(sh.tri->object)));
                hp.tau = (float4)(0.0f, 0.0f, 0.0f, as_float(HP_CODE(pixel) | HITPOINT_VALID));
                if (mode != 0u) { out_hp[base + written] = hp; out_distance[base + written] = travelled; }
                written++;
                break;
            } else if (mat.kind == MATERIAL_MIRROR) {
                throughput *= mat.albedo.xyz;
                o = leave_origin(&sh);
                d = reflect3(d, n);
            } else {
                float refl; float3 tdir;
                int ok = dielectric(d, ng, mat.ior, &refl, &tdir);
                float3 ro = leave_origin(&sh), rd = reflect3(d, n);
                if (ok && started < slots) {
                    /* Split: the reflected branch waits on the stack with weight R. */
                    so[pending] = ro; sd[pending] = rd; st[pending] = throughput * refl;
                    strav[pending] = travelled; sdepth[pending] = depth + 1u; sbranch[pending] = started;
                    pending++;
                    started++;
                    throughput *= 1.0f - refl;
                    o = transmit_origin(&sh); d = tdir;
                } else if (ok && random_f32(seed, EYE_STREAM, pixel, branch * MAX_EYE_DEPTH + depth) >= refl) {
                    o = transmit_origin(&sh); d = tdir;
                } else {
                    o = ro; d = rd;
                }
            }
        }
    }
    /* w: the rays this pixel traced (at most MAX_EYE_BRANCHES * MAX_EYE_DEPTH, exact in f32). */
    if (mode != 1u) out_direct[pixel] = (float4)(direct, (float)rays);
    if (mode == 0u) counts[pixel] = written;
}
