/* The counter-based generator: the mirror of src/rng.rs, bit for bit. */
#ifndef PPMLAB_RNG_H
#define PPMLAB_RNG_H

#define EYE_STREAM 0xFFFFFFFFu

inline uint pcg_hash(uint input) {
    uint state = input * 747796405u + 2891336453u;
    uint word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}

inline uint random_u32(uint seed, uint stream, uint index, uint dim) {
    uint a = pcg_hash(seed ^ pcg_hash(stream));
    uint b = pcg_hash(a ^ index);
    return pcg_hash(b ^ (dim * 0x9E3779B9u));
}

inline float random_f32(uint seed, uint stream, uint index, uint dim) {
    return (float)(random_u32(seed, stream, index, dim) >> 8u) * (1.0f / 16777216.0f);
}

typedef struct { uint seed, stream, index, dim; } Sampler;

inline Sampler sampler_new(uint seed, uint stream, uint index) {
    Sampler s; s.seed = seed; s.stream = stream; s.index = index; s.dim = 0u; return s;
}

inline float sampler_next(Sampler *s) {
    float v = random_f32(s->seed, s->stream, s->index, s->dim);
    s->dim += 1u;
    return v;
}

#endif
