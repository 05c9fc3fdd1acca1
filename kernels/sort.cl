/* Photon sort on the device (paper "photon sorting", and the grid's counting sort by cell). The
 * same code sorts by object (key = object id) or by global grid cell (key = object's first cell
 * + linear cell index, which also orders photons by object). The permutation is a stable LSD
 * radix sort over the key bits in use, so that within a key the photons keep their (path,
 * bounce) order, exactly as a sequential counting sort places them, and a render is
 * reproducible bit for bit. Each radix pass is a stable counting sort by one digit over blocks
 * of RADIX_BLOCK photons that one work-item walks in order: per-block digit counts stored
 * [digit][block], one exclusive scan of that table (every (digit, block) pair's first slot),
 * then each block scatters its photons in order. The range starts come from the sorted keys
 * (each key run's end, then an exclusive prefix maximum): no atomics anywhere. */
#define SCAN_THREADS 256u
#define RADIX_BLOCK 256u

/* The scans' operator: op 0 sums, op 1 takes the maximum (both with identity 0 on uint). */
inline uint scan_op(uint a, uint b, uint op) { return op ? max(a, b) : a + b; }

/* Pass 1 of the chunked exclusive scan: thread t reduces its contiguous chunk. */
__kernel void scan_partial(__global const uint *in, uint n, uint op, __global uint *partial) {
    uint t = get_global_id(0);
    if (t >= SCAN_THREADS) return;
    uint chunk = (n + SCAN_THREADS - 1u) / SCAN_THREADS;
    uint a = min(t * chunk, n), b = min(a + chunk, n);
    uint s = 0u;
    for (uint i = a; i < b; i++) s = scan_op(s, in[i], op);
    partial[t] = s;
}

/* Pass 2: out[i] = in[0] op ... op in[i - 1] (0 for i = 0); out[n] = the whole reduction. out may
 * be in (each thread reads its chunk's value before it overwrites it). */
__kernel void scan_final(__global const uint *in, uint n, uint op, __global const uint *partial,
                         __global uint *out) {
    uint t = get_global_id(0);
    if (t >= SCAN_THREADS) return;
    uint chunk = (n + SCAN_THREADS - 1u) / SCAN_THREADS;
    uint a = min(t * chunk, n), b = min(a + chunk, n);
    uint s = 0u;
    for (uint k = 0u; k < t; k++) s = scan_op(s, partial[k], op);
    for (uint i = a; i < b; i++) {
        uint v = in[i];
        out[i] = s;
        s = scan_op(s, v, op);
    }
    if (t == SCAN_THREADS - 1u) out[n] = s;
}

/* Key of each photon (the object id is in the power's w). mode 0: object; mode 1: global cell. */
__kernel void sort_keys(__global const float4 *pos, __global const float4 *pow, uint n, uint mode,
                        __global const GridHeader *grids, __global uint *keys) {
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
}

/* Radix pass, step 1: work-item b counts the digits (key >> shift) & mask of block b into
 * table[digit * blocks + b]. */
__kernel void radix_count(__global const uint *keys, uint n, uint shift, uint mask, __global uint *table) {
    uint b = get_global_id(0);
    uint blocks = (n + RADIX_BLOCK - 1u) / RADIX_BLOCK;
    if (b >= blocks) return;
    for (uint d = 0u; d <= mask; d++) table[d * blocks + b] = 0u;
    uint a = b * RADIX_BLOCK, e = min(a + RADIX_BLOCK, n);
    for (uint i = a; i < e; i++) table[((keys[i] >> shift) & mask) * blocks + b] += 1u;
}

/* Radix pass, step 2 (table scanned): block b sends its photons, in order, to the next slot of
 * their digit, moving key and photon index. first: the indices are the identity. last: instead
 * of the index, write each photon's final slot at its index (idx_out[idx[i]] = slot). */
__kernel void radix_scatter(__global const uint *keys, __global const uint *idx, uint first, uint last, uint n,
                            uint shift, uint mask, __global uint *table, __global uint *keys_out,
                            __global uint *idx_out) {
    uint b = get_global_id(0);
    uint blocks = (n + RADIX_BLOCK - 1u) / RADIX_BLOCK;
    if (b >= blocks) return;
    uint a = b * RADIX_BLOCK, e = min(a + RADIX_BLOCK, n);
    for (uint i = a; i < e; i++) {
        uint k = keys[i];
        uint s = ((k >> shift) & mask) * blocks + b;
        uint dst = table[s];
        table[s] = dst + 1u;
        keys_out[dst] = k;
        uint j = first ? i : idx[i];
        if (last) idx_out[j] = dst;
        else idx_out[dst] = j;
    }
}

/* A one-pass sort's step 2: moves the keys and the photons themselves, all four components of
 * position and power as raw bits (w carries ids and packed data, never arithmetic on it). */
__kernel void radix_scatter_photons(__global const uint *keys, uint n, uint mask, __global uint *table,
                                    __global const float4 *pos, __global const float4 *pow, __global uint *keys_out,
                                    __global float4 *out_pos, __global float4 *out_pow) {
    uint b = get_global_id(0);
    uint blocks = (n + RADIX_BLOCK - 1u) / RADIX_BLOCK;
    if (b >= blocks) return;
    __global const uint4 *pos_bits = (__global const uint4 *)pos;
    __global const uint4 *pow_bits = (__global const uint4 *)pow;
    __global uint4 *out_pos_bits = (__global uint4 *)out_pos;
    __global uint4 *out_pow_bits = (__global uint4 *)out_pow;
    uint a = b * RADIX_BLOCK, e = min(a + RADIX_BLOCK, n);
    for (uint i = a; i < e; i++) {
        uint k = keys[i];
        uint s = (k & mask) * blocks + b;
        uint dst = table[s];
        table[s] = dst + 1u;
        keys_out[dst] = k;
        out_pos_bits[dst] = pos_bits[i];
        out_pow_bits[dst] = pow_bits[i];
    }
}

/* After a sort of several passes: photon i goes to slot dest[i], position and power as raw bits
 * (sequential reads, scattered writes). */
__kernel void sort_move(__global const uint *dest, uint n, __global const float4 *pos, __global const float4 *pow,
                        __global float4 *out_pos, __global float4 *out_pow) {
    uint i = get_global_id(0);
    if (i >= n) return;
    uint k = dest[i];
    ((__global uint4 *)out_pos)[k] = ((__global const uint4 *)pos)[i];
    ((__global uint4 *)out_pow)[k] = ((__global const uint4 *)pow)[i];
}

/* Run ends of the sorted keys: ends[key] = one past the key's last photon (the slot stays 0 for
 * an absent key); an exclusive prefix maximum then gives every key's range start. */
__kernel void sort_run_ends(__global const uint *keys, uint n, __global uint *ends) {
    uint i = get_global_id(0);
    if (i >= n) return;
    uint k = keys[i];
    if (i + 1u == n || keys[i + 1u] != k) ends[k] = i + 1u;
}
