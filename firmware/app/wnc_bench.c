/* Bench link framing and stream demultiplexer; see wnc_bench.h. */
#include "wnc_bench.h"

#include <string.h>

#define MAVLINK2_STX 0xFDu
#define MAVLINK2_HEADER 10u /* STX .. msgid */
#define MAVLINK2_CRC 2u
#define MAVLINK2_SIGNATURE 13u
#define MAVLINK2_FLAG_SIGNED 0x01u

/* CRC-8 (polynomial 0x07) with a 16-entry nibble table: two lookups per byte instead of eight
 * shift-and-xor steps (an AVR has no barrel shifter), for 16 bytes of table. */
static const uint8_t crc8_nibble[16] = {0x00, 0x07, 0x0E, 0x09, 0x1C, 0x1B, 0x12, 0x15,
                                        0x38, 0x3F, 0x36, 0x31, 0x24, 0x23, 0x2A, 0x2D};

static uint8_t crc8(const uint8_t *p, size_t n) {
    uint8_t c = 0;
    for (size_t i = 0; i < n; i++) {
        c = (uint8_t)(c ^ p[i]);
        c = (uint8_t)((uint8_t)(c << 4) ^ crc8_nibble[c >> 4]);
        c = (uint8_t)((uint8_t)(c << 4) ^ crc8_nibble[c >> 4]);
    }
    return c;
}

void wnc_bench_dec_init(wnc_bench_dec_t *d) {
    if (d) memset(d, 0, sizeof *d);
}

int wnc_bench_dec_push(wnc_bench_dec_t *d, uint8_t byte, wnc_bench_frame_t *out) {
    if (!d || !out) return 0;
    if (d->idx == 0u && byte != WNC_BENCH_STX) return 0;
    d->buf[d->idx++] = byte;
    if (d->idx < 5u) return 0;
    uint8_t dlc = d->buf[3];
    if (dlc > WNC_BENCH_MAX_DLC) {
        /* Taken as a frame without data (5 bytes), as wnc_demux_push() frames it: the two stay
         * aligned, so the byte after it starts the next frame for both. */
        d->bad_length++;
        d->idx = 0;
        return 0;
    }
    if (d->idx < (uint8_t)(5u + dlc)) return 0;
    d->idx = 0;
    if (crc8(d->buf + 1, 3u + dlc) != d->buf[4u + dlc]) {
        d->bad_crc++;
        return 0;
    }
    out->id = (uint16_t)(d->buf[1] | (uint16_t)(d->buf[2] << 8));
    out->dlc = dlc;
    memcpy(out->data, d->buf + 4, dlc);
    d->frames_ok++;
    return 1;
}

size_t wnc_bench_encode(const wnc_bench_frame_t *f, uint8_t *buf, size_t cap) {
    if (!f || !buf || f->dlc > WNC_BENCH_MAX_DLC || cap < 5u + f->dlc) return 0;
    buf[0] = WNC_BENCH_STX;
    buf[1] = (uint8_t)(f->id & 0xFFu);
    buf[2] = (uint8_t)(f->id >> 8);
    buf[3] = f->dlc;
    memcpy(buf + 4, f->data, f->dlc);
    buf[4u + f->dlc] = crc8(buf + 1, 3u + f->dlc);
    return 5u + f->dlc;
}

wnc_route_t wnc_demux_push(wnc_demux_t *m, uint8_t byte) {
    if (!m) return WNC_ROUTE_DROP;
    if (m->pos == 0u) {
        if (byte == MAVLINK2_STX) m->route = WNC_ROUTE_RADIO;
        else if (byte == WNC_BENCH_STX) m->route = WNC_ROUTE_BENCH;
        else {
            m->dropped++;
            return WNC_ROUTE_DROP;
        }
        m->need = 0;
    }
    m->pos++;
    if (m->route == WNC_ROUTE_RADIO) {
        if (m->pos == 2u) m->need = (uint16_t)(MAVLINK2_HEADER + byte + MAVLINK2_CRC);
        if (m->pos == 3u && (byte & MAVLINK2_FLAG_SIGNED)) m->need += MAVLINK2_SIGNATURE;
    } else if (m->pos == 4u) {
        m->need = (uint16_t)(5u + (byte > WNC_BENCH_MAX_DLC ? 0u : byte));
    }
    wnc_route_t r = (wnc_route_t)m->route;
    if (m->need != 0u && m->pos >= m->need) m->pos = 0;
    return r;
}

/* Byte by byte with constant shifts: independent of the CPU's byte order, and cheap on an AVR
 * (a variable 32-bit shift is a loop there). */
void wnc_bench_put_f32(uint8_t *dst, float v) {
    uint32_t u;
    memcpy(&u, &v, sizeof u);
    dst[0] = (uint8_t)u;
    dst[1] = (uint8_t)(u >> 8);
    dst[2] = (uint8_t)(u >> 16);
    dst[3] = (uint8_t)(u >> 24);
}

float wnc_bench_get_f32(const uint8_t *src) {
    uint32_t u = (uint32_t)src[0] | ((uint32_t)src[1] << 8) | ((uint32_t)src[2] << 16) |
                 ((uint32_t)src[3] << 24);
    float v;
    memcpy(&v, &u, sizeof v);
    return v;
}
