/* Photon pass (paper block 2), the mirror of src/cpu/photon.rs: path i of iteration k draws
 * from (seed, k, i); dims 0-4 emission, bounce b dims 5+4b..8+4b. Paths are traced a chunk at
 * a time (src/cl/photon_buffers.rs): the photon of (path, bounce) goes to the chunk's slot
 * k = (path - path0)*MAX_PHOTON_BOUNCES + bounce, already in the layout the gathers read
 * (slots[2k]: position with the side word in w, slots[2k + 1]: power with the object id in w);
 * a per-path bit mask marks the stored ones (bits 0-7; bits 16+ count the rays the path traced)
 * and photon_compact packs them in (path, bounce) order after the previous chunks'. */
#define MAX_PHOTON_BOUNCES 8u

__kernel void photon_pass(__global const Triangle *tris, __global const float *lanes, uint stride, __global const Bvh4Node *nodes, uint n_nodes,
                          __global const Material *mats, __global const Emitter *emitters, uint n_emitters,
                          __global const PointLight *lights, uint seed, uint iteration, uint path0, uint paths, float eps,
                          __global float4 *slots, __global uint *masks, __global uint *counts) {
    /* One chunk of `paths` paths from path0 on; slots, masks and counts hold the chunk. */
    uint slot = get_global_id(0);
    if (slot >= paths) return;
    uint path = path0 + slot;
    float u0 = random_f32(seed, iteration, path, 0u);
    uint lo = 0u, hi = n_emitters - 1u;
    while (lo < hi) {
        uint mid = (lo + hi) / 2u;
        if (u0 < emitters[mid].cdf) hi = mid; else lo = mid + 1u;
    }
    Emitter e = emitters[lo];
    float3 flux = e.power_pdf.xyz / e.power_pdf.w;
    float3 o, d;
    if (e.triangle != 0xFFFFFFFFu) {
        __global const Triangle *t = &tris[e.triangle];
        float3 n = t->normal.xyz;
        float3 p = triangle_point(t->v0.xyz, t->v1.xyz - t->v0.xyz, t->v2.xyz - t->v0.xyz, random_f32(seed, iteration, path, 1u), random_f32(seed, iteration, path, 2u));
        o = spawn_origin(t, p, n);
        d = cosine_hemisphere(n, random_f32(seed, iteration, path, 3u), random_f32(seed, iteration, path, 4u));
    } else {
        o = lights[e.light].position.xyz;
        d = uniform_sphere(random_f32(seed, iteration, path, 3u), random_f32(seed, iteration, path, 4u));
    }
    uint mask = 0u, rays = 0u;
    for (uint bounce = 0u; bounce < MAX_PHOTON_BOUNCES; bounce++) {
        float t;
        rays++;
        uint ti = trace(nodes, n_nodes, lanes, stride, o, d, 0.0f, &t);
        if (ti == NO_HIT) break;
        SurfaceHit sh = surface_hit(tris, mats, ti, o, d, t);
        Material mat = sh.mat;
        float3 x = sh.x, ng = sh.ng, n = sh.n;
        uint d0 = 5u + 4u * bounce;
        if (mat.kind == MATERIAL_DIFFUSE) {
            uint k = slot * MAX_PHOTON_BOUNCES + bounce;
            slots[2u * k] = (float4)(x, as_float(pack_side_coded(d, sh.tri->normal_codes, sh.front)));
            slots[2u * k + 1u] = (float4)(flux, as_float(sh.tri->object));
            mask |= 1u << bounce;
            float3 albedo = mat.albedo.xyz;
            float q = max_element3(albedo);
            if (random_f32(seed, iteration, path, d0) >= q) break;
            flux *= albedo / q;
            o = leave_origin(&sh);
            d = cosine_hemisphere(n, random_f32(seed, iteration, path, d0 + 1u), random_f32(seed, iteration, path, d0 + 2u));
        } else if (mat.kind == MATERIAL_MIRROR) {
            flux *= mat.albedo.xyz;
            o = leave_origin(&sh);
            d = reflect3(d, n);
        } else {
            float refl; float3 tdir;
            int ok = dielectric(d, ng, mat.ior, &refl, &tdir);
            if (ok && random_f32(seed, iteration, path, d0) >= refl) { o = transmit_origin(&sh); d = tdir; }
            else { o = leave_origin(&sh); d = reflect3(d, n); }
        }
    }
    masks[slot] = mask | (rays << 16);
    counts[slot] = popcount(mask);
}

/* Packs the chunk's stored photons in (path, bounce) order at base + the scanned offsets into
 * the gather's arrays (positions and powers, as raw bits: w carries the side word and the
 * object id). */
__kernel void photon_compact(__global const uint4 *slots, __global const uint *masks, __global const uint *offsets, uint paths,
                             uint base, __global uint4 *out_pos, __global uint4 *out_pow) {
    uint path = get_global_id(0);
    if (path >= paths) return;
    uint mask = masks[path] & 0xFFFFu;
    uint k = base + offsets[path];
    for (uint b = 0u; b < MAX_PHOTON_BOUNCES; b++) {
        if (mask & (1u << b)) {
            uint s = path * MAX_PHOTON_BOUNCES + b;
            out_pos[k] = slots[2u * s];
            out_pow[k] = slots[2u * s + 1u];
            k++;
        }
    }
}
