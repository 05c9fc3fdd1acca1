/* Grids that follow R (the grid-adaptive rung; src/cl/adaptive.rs, the mirror
 * clustering/src/adaptive_grid.rs group_radius_sums): work-item g sums, in slot order, the
 * current radii of workgroup g's real hitpoints and counts them. The host turns the sums into
 * each object's mean radius (f64, in workgroup order) and its cell width. Strict program: f32
 * adds in order, correctly rounded sqrt where the device offers it, as the Rust mirror. */
__kernel void group_radius_sums(__global const Hitpoint *hp, uint n_slots, uint w, __global float *sums,
                                __global uint *counts) {
    uint g = get_global_id(0);
    uint a = g * w;
    if (a >= n_slots) return;
    uint e = min(a + w, n_slots);
    float s = 0.0f;
    uint c = 0u;
    for (uint i = a; i < e; i++) {
        if (HP_VALID(hp[i])) {
            s += sqrt(hp[i].pos_r2.w);
            c++;
        }
    }
    sums[g] = s;
    counts[g] = c;
}
