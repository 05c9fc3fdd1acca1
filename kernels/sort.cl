/* Photon sort on the device (paper "photon sorting", and the grid's counting sort by cell):
 * key + histogram with atomics, exclusive prefix sum, scatter. The same code sorts by object
 * (key = object id) or by global grid cell (key = object's first cell + linear cell index,
 * which also orders photons by object). */
#define SCAN_THREADS 256u

/* Pass 1 of the chunked exclusive scan: thread t sums its contiguous chunk. */
__kernel void scan_partial(__global const uint *in, uint n, __global uint *partial) {
    uint t = get_global_id(0);
    if (t >= SCAN_THREADS) return;
    uint chunk = (n + SCAN_THREADS - 1u) / SCAN_THREADS;
    uint a = min(t * chunk, n), b = min(a + chunk, n);
    uint s = 0u;
    for (uint i = a; i < b; i++) s += in[i];
    partial[t] = s;
}

/* Pass 2: out[i] = sum of in[0..i); out[n] = total. */
__kernel void scan_final(__global const uint *in, uint n, __global const uint *partial, __global uint *out) {
    uint t = get_global_id(0);
    if (t >= SCAN_THREADS) return;
    uint chunk = (n + SCAN_THREADS - 1u) / SCAN_THREADS;
    uint a = min(t * chunk, n), b = min(a + chunk, n);
    uint s = 0u;
    for (uint k = 0u; k < t; k++) s += partial[k];
    for (uint i = a; i < b; i++) { out[i] = s; s += in[i]; }
    if (t == SCAN_THREADS - 1u) out[n] = s;
}

/* Key of each photon, counted into the histogram. mode 0: object; mode 1: global cell. */
__kernel void sort_keys(__global const float4 *pos, __global const float4 *pow, uint n, uint mode,
                        __global const GridHeader *grids, __global uint *keys, volatile __global uint *hist) {
    uint i = get_global_id(0);
    if (i >= n) return;
    float4 p = pos[i];
    uint obj = as_uint(pow[i].w);
    uint key = obj;
    if (mode == 1u) {
        GridHeader g = grids[obj];
        key = g.base + grid_linear_index(g, grid_cell_of(g, p.xyz));
    }
    keys[i] = key;
    atomic_inc(&hist[key]);
}

/* Scatter to start[key] + (arrival order within the key). */
__kernel void sort_scatter(__global const float4 *pos, __global const float4 *pow, uint n, __global const uint *keys,
                           volatile __global uint *cursor, __global float4 *out_pos, __global float4 *out_pow) {
    uint i = get_global_id(0);
    if (i >= n) return;
    uint k = atomic_inc(&cursor[keys[i]]);
    out_pos[k] = pos[i];
    out_pow[k] = pow[i];
}
