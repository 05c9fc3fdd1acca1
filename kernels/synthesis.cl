/* Synthesis (paper block 4, eq. 4; src/ppm.rs::radiance): L = tau / (pi R^2 N_emitted).
 * Also the memory-floor probe: a kernel that only streams the hitpoint buffer once. */
__kernel void synthesis(__global const Hitpoint *hp, uint n_slots, float emitted, __global float4 *out) {
    uint slot = get_global_id(0);
    if (slot >= n_slots) return;
    Hitpoint h = hp[slot];
    float4 l = (float4)(0.0f);
    if (HP_VALID(h) != 0u && emitted > 0.0f && h.pos_r2.w > 0.0f) {
        float k = 1.0f / (PPM_PI * h.pos_r2.w * emitted);
        l = (float4)(h.tau.x * k, h.tau.y * k, h.tau.z * k, 0.0f);
    }
    out[slot] = l;
}

__kernel void stream_hitpoints(__global const Hitpoint *hp, uint n_slots, __global float *sink) {
    uint slot = get_global_id(0);
    if (slot >= n_slots) return;
    Hitpoint h = hp[slot];
    float s = h.pos_r2.x + h.pos_r2.w + h.normal_n.x + h.normal_n.w + h.weight.x + h.tau.x + (float)(HP_PIXEL(h) ^ HP_OBJECT(h) ^ HP_VALID(h));
    if (s == -1234.5f) sink[0] = s;
}
