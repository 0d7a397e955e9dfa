/**
 * @file rng.h
 * @brief Seeded, portable pseudo-random numbers for tests and benches only.
 *
 * xoshiro256** seeded through splitmix64; normals by Box-Muller. Integer
 * arithmetic only in the generator, so a seed gives the same sequence on every
 * host (the normals then depend only on libm's log/sqrt/cos/sin).
 */
#ifndef VPMS_TEST_RNG_H
#define VPMS_TEST_RNG_H

#include <stdint.h>

typedef struct {
    uint64_t s[4];
    int has_spare;     /* Box-Muller produces pairs; the second is kept here */
    double spare;
} rng_t;

/** Seed the generator (any seed, including 0, is valid). */
void rng_seed(rng_t *r, uint64_t seed);
/** Next raw 64-bit value. */
uint64_t rng_u64(rng_t *r);
/** Uniform in [0, 1), 53 random bits. */
double rng_uniform(rng_t *r);
/** Uniform in [lo, hi). */
double rng_range(rng_t *r, double lo, double hi);
/** Standard normal N(0, 1). */
double rng_normal(rng_t *r);

#endif /* VPMS_TEST_RNG_H */
