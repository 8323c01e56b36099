/*
 * fuzz_common.h — shared by the libFuzzer harnesses in tests/fuzz (see tests/fuzz/README.md):
 * a reader over the fuzz input (reads past the end give zeros, so every input is a valid
 * program), the check macro (a failed guarantee aborts with its line: libFuzzer then stores the
 * input as a crash), and the seed-writer interface (tests/fuzz/seed_main.c).
 */
#ifndef WNC_FUZZ_COMMON_H
#define WNC_FUZZ_COMMON_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* A guarantee of the code under test did not hold: report and abort (a libFuzzer finding). */
#define FUZZ_CHECK(cond)                                                                       \
    do {                                                                                       \
        if (!(cond)) {                                                                         \
            fprintf(stderr, "FUZZ_CHECK failed %s:%d: %s\n", __FILE__, __LINE__, #cond);       \
            abort();                                                                           \
        }                                                                                      \
    } while (0)

typedef struct fz_in {
    const uint8_t *p;
    size_t n;
    size_t i;
} fz_in_t;

static inline int fz_more(const fz_in_t *in)
{
    return in->i < in->n;
}

static inline uint8_t fz_u8(fz_in_t *in)
{
    return (in->i < in->n) ? in->p[in->i++] : 0u;
}

static inline uint16_t fz_u16(fz_in_t *in)
{
    uint16_t lo = fz_u8(in);
    return (uint16_t)(lo | (uint16_t)(fz_u8(in) << 8));
}

static inline uint32_t fz_u32(fz_in_t *in)
{
    uint32_t v = fz_u16(in);
    return v | ((uint32_t)fz_u16(in) << 16);
}

static inline float fz_f32(fz_in_t *in)
{
    uint32_t u = fz_u32(in);
    float f;
    memcpy(&f, &u, sizeof f);
    return f;
}

/* x finite (not NaN, not +-inf). */
static inline int fz_finite(float x)
{
    return x - x == 0.0f;
}

/* Same bit pattern. */
static inline int fz_same_bits(float a, float b)
{
    return memcmp(&a, &b, sizeof a) == 0;
}

/* Deterministic chunk sizes 1..max from a seed (xorshift32). */
static inline uint32_t fz_next(uint32_t *s)
{
    uint32_t x = (*s != 0u) ? *s : 0x9E3779B9u;
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    *s = x;
    return x;
}

/* Seed inputs (tests/fuzz/seed_main.c writes them into the corpus directory at build time):
 * the k-th seed of this harness into buf, built with the project's own encoders; returns its
 * length, 0 when there are no more. */
size_t fuzz_seed(unsigned k, uint8_t *buf, size_t cap);

/* Appender for seed writers: stops (and remembers it) when the buffer is full. */
typedef struct fz_out {
    uint8_t *p;
    size_t cap;
    size_t n;
    int full;
} fz_out_t;

static inline void fz_put(fz_out_t *o, const void *src, size_t len)
{
    if (o->full || len > o->cap - o->n) {
        o->full = 1;
        return;
    }
    memcpy(o->p + o->n, src, len);
    o->n += len;
}

static inline void fz_put_u8(fz_out_t *o, uint8_t v)
{
    fz_put(o, &v, 1u);
}

static inline void fz_put_u32(fz_out_t *o, uint32_t v)
{
    uint8_t b[4] = {(uint8_t)v, (uint8_t)(v >> 8), (uint8_t)(v >> 16), (uint8_t)(v >> 24)};
    fz_put(o, b, 4u);
}

#endif /* WNC_FUZZ_COMMON_H */
