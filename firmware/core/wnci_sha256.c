/* SHA-256 for MAVLink 2 signing with the round constants in flash on AVR (see wnci_sha256.h). */
#include "wnci_sha256.h"

/* An empty translation unit is not ISO C: keep one declaration when signing is off. */
typedef int wnci_sha256_unit_not_empty;

#if WNC_WITH_SIGNING

/* FIPS 180-4 section 4.2.2: the first 32 bits of the fractional parts of the cube roots of the
 * first 64 primes. WNC_ROM: in flash on AVR, read with WNC_ROM_U32(). */
static const uint32_t k256[64] WNC_ROM = {
    0x428a2f98ul, 0x71374491ul, 0xb5c0fbcful, 0xe9b5dba5ul, 0x3956c25bul, 0x59f111f1ul,
    0x923f82a4ul, 0xab1c5ed5ul, 0xd807aa98ul, 0x12835b01ul, 0x243185beul, 0x550c7dc3ul,
    0x72be5d74ul, 0x80deb1feul, 0x9bdc06a7ul, 0xc19bf174ul, 0xe49b69c1ul, 0xefbe4786ul,
    0x0fc19dc6ul, 0x240ca1ccul, 0x2de92c6ful, 0x4a7484aaul, 0x5cb0a9dcul, 0x76f988daul,
    0x983e5152ul, 0xa831c66dul, 0xb00327c8ul, 0xbf597fc7ul, 0xc6e00bf3ul, 0xd5a79147ul,
    0x06ca6351ul, 0x14292967ul, 0x27b70a85ul, 0x2e1b2138ul, 0x4d2c6dfcul, 0x53380d13ul,
    0x650a7354ul, 0x766a0abbul, 0x81c2c92eul, 0x92722c85ul, 0xa2bfe8a1ul, 0xa81a664bul,
    0xc24b8b70ul, 0xc76c51a3ul, 0xd192e819ul, 0xd6990624ul, 0xf40e3585ul, 0x106aa070ul,
    0x19a4c116ul, 0x1e376c08ul, 0x2748774cul, 0x34b0bcb5ul, 0x391c0cb3ul, 0x4ed8aa4aul,
    0x5b9cca4ful, 0x682e6ff3ul, 0x748f82eeul, 0x78a5636ful, 0x84c87814ul, 0x8cc70208ul,
    0x90befffaul, 0xa4506cebul, 0xbef9a3f7ul, 0xc67178f2ul};

/* Rotations and shifts by constants, written for 8-bit cores: avr-gcc (5.4) turns a 32-bit shift
 * by any constant that is not a multiple of 8 into a loop of single-bit steps (x << 29: 29
 * iterations; it also folds two shifts into one), but moves bytes for multiples of 8. So a rotation by n = 8q + r is a byte
 * rotation (ROTB) and a rotation by at most 4 bits (ROTR_S / ROTL_S), whose wrapped-around bits
 * are moved through one byte; a right shift likewise. On 32-bit targets the compiler folds all of
 * it back into single rotate instructions. */
#define ROTB(x, q) (((q) & 3u) == 0u ? (x) : (((x) >> (8u * ((q) & 3u))) | ((x) << ((32u - 8u * ((q) & 3u)) & 31u))))
#define ROTR_S(x, r) (((x) >> (r)) | ((uint32_t)(uint8_t)((uint8_t)(x) << ((8u - (r)) & 7u)) << 24))
#define ROTL_S(x, l) (((x) << (l)) | (uint32_t)(uint8_t)((uint8_t)((x) >> 24) >> ((8u - (l)) & 7u)))
/* Rotation right by the constant n: the nearest byte rotation, then at most 4 bits either way. */
#define ROTR(x, n)                                                                              \
    (((n) & 7u) == 0u ? ROTB((x), (n) >> 3)                                                     \
     : ((n) & 7u) <= 4u ? ROTR_S(ROTB((x), (n) >> 3), ((n) & 7u))                               \
                        : ROTL_S(ROTB((x), ((n) >> 3) + 1u), (8u - ((n) & 7u))))
#define BSIG0(x) (ROTR((x), 2u) ^ ROTR((x), 13u) ^ ROTR((x), 22u))
#define BSIG1(x) (ROTR((x), 6u) ^ ROTR((x), 11u) ^ ROTR((x), 25u))
#define SSIG0(x) (ROTR((x), 7u) ^ ROTR((x), 18u) ^ ((x) >> 3))
/* x >> 10 as a rotation and a mask: the compiler folds (x >> 8) >> 2 into a 10-step loop. */
#define SSIG1(x) (ROTR((x), 17u) ^ ROTR((x), 19u) ^ (ROTR((x), 10u) & (uint32_t)0x003FFFFFu))

/* One compression of the block in s->w (big-endian words); the schedule reuses w as a ring. */
static void compress(wnci_sha256_t *s)
{
    uint32_t a = s->h[0], b = s->h[1], c = s->h[2], d = s->h[3];
    uint32_t e = s->h[4], f = s->h[5], g = s->h[6], h = s->h[7];
    uint8_t i;
    for (i = 0u; i < 64u; ++i) {
        uint32_t t1;
        uint32_t t2;
        uint32_t w;
        if (i < 16u) {
            w = s->w[i];
        } else {
            uint32_t w2 = s->w[(uint8_t)(i - 2u) & 15u];
            uint32_t w15 = s->w[(uint8_t)(i - 15u) & 15u];
            w = SSIG1(w2) + s->w[(uint8_t)(i - 7u) & 15u] + SSIG0(w15) + s->w[i & 15u];
            s->w[i & 15u] = w;
        }
        t1 = h + BSIG1(e) + ((e & f) ^ (~e & g)) + WNC_ROM_U32(&k256[i]) + w;
        t2 = BSIG0(a) + ((a & b) ^ (a & c) ^ (b & c));
        h = g;
        g = f;
        f = e;
        e = d + t1;
        d = c;
        c = b;
        b = a;
        a = t1 + t2;
    }
    s->h[0] += a;
    s->h[1] += b;
    s->h[2] += c;
    s->h[3] += d;
    s->h[4] += e;
    s->h[5] += f;
    s->h[6] += g;
    s->h[7] += h;
}

void wnci_sha256_init(wnci_sha256_t *s)
{
    /* FIPS 180-4 section 5.3.3: square roots of the first 8 primes. */
    static const uint32_t h0[8] WNC_ROM = {0x6a09e667ul, 0xbb67ae85ul, 0x3c6ef372ul,
                                           0xa54ff53aul, 0x510e527ful, 0x9b05688cul,
                                           0x1f83d9abul, 0x5be0cd19ul};
    uint8_t j;
    for (j = 0u; j < 8u; ++j) {
        s->h[j] = WNC_ROM_U32(&h0[j]);
    }
    for (j = 0u; j < 16u; ++j) {
        s->w[j] = 0u;
    }
    s->n_bytes = 0u;
}

/* Put byte b at message position pos of the current block (big-endian words). */
static void put_byte(wnci_sha256_t *s, uint8_t pos, uint8_t b)
{
    uint8_t word = (uint8_t)(pos >> 2);
    uint8_t shift = (uint8_t)(24u - 8u * (pos & 3u));
    s->w[word] |= (uint32_t)b << shift;
}

static void clear_block(wnci_sha256_t *s)
{
    uint8_t j;
    for (j = 0u; j < 16u; ++j) {
        s->w[j] = 0u;
    }
}

void wnci_sha256_update(wnci_sha256_t *s, const uint8_t *p, size_t n)
{
    size_t i;
    for (i = 0u; i < n; ++i) {
        uint8_t pos = (uint8_t)(s->n_bytes & 63u);
        put_byte(s, pos, p[i]);
        s->n_bytes++;
        if (pos == 63u) {
            compress(s);
            clear_block(s);
        }
    }
}

void wnci_sha256_final48(wnci_sha256_t *s, uint8_t out[6])
{
    uint32_t bits = s->n_bytes * 8u;
    uint8_t pos = (uint8_t)(s->n_bytes & 63u);
    put_byte(s, pos, 0x80u);
    if (pos >= 56u) { /* no room for the 64-bit length: it goes in one more block */
        compress(s);
        clear_block(s);
    }
    /* Messages here are far below 2^32 bits: the high length word stays 0. */
    s->w[15] = bits;
    compress(s);
    out[0] = (uint8_t)(s->h[0] >> 24);
    out[1] = (uint8_t)(s->h[0] >> 16);
    out[2] = (uint8_t)(s->h[0] >> 8);
    out[3] = (uint8_t)s->h[0];
    out[4] = (uint8_t)(s->h[1] >> 24);
    out[5] = (uint8_t)(s->h[1] >> 16);
}

#endif /* WNC_WITH_SIGNING */
