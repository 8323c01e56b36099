/**
 * @file wnc_bench.h
 * @brief Bench link (board-in-the-loop) framing and the stream demultiplexer.
 *
 * Bench frames are CAN frames (11-bit id, 0..8 data bytes) so that the same messages travel over
 * CAN (PIC32 CAN-FD) or a UART; `build/firmware/<plant>/bench.dbc` (generated from the node
 * description by ground/protocol/node_config.py) describes them for cantools. On a UART a frame is
 *
 *     0xA5 | id & 0xFF | id >> 8 | dlc | data[dlc] | crc8
 *
 * crc8: polynomial 0x07, initial 0, over the id, dlc and data bytes. 0xA5 is not the MAVLink 2
 * start byte (0xFD), so radio and bench frames can share one UART (Arduino Uno): the
 * demultiplexer routes whole frames by their start byte and length field.
 *
 * Decoder guarantees for untrusted bytes: constant work per byte, no out-of-bounds access; a frame
 * is returned only with a valid CRC and dlc <= 8; everything else is counted. A frame with
 * dlc > 8 is 5 bytes long for the decoder and the demultiplexer alike (start, id, dlc and one
 * byte), so the two never disagree on where the next frame starts.
 */
#ifndef WNC_BENCH_H
#define WNC_BENCH_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define WNC_BENCH_STX 0xA5u
#define WNC_BENCH_MAX_DLC 8u
#define WNC_BENCH_MAX_LEN (5u + WNC_BENCH_MAX_DLC)

/** One bench frame. */
typedef struct wnc_bench_frame {
    uint16_t id;                      /**< 11-bit identifier */
    uint8_t dlc;                      /**< data length 0..8 */
    uint8_t data[WNC_BENCH_MAX_DLC];  /**< payload */
} wnc_bench_frame_t;

/** Byte-wise decoder state; caller-owned; zero-initialise or wnc_bench_dec_init(). */
typedef struct wnc_bench_dec {
    uint8_t buf[WNC_BENCH_MAX_LEN];
    uint8_t idx;
    uint32_t frames_ok;  /**< frames returned */
    uint32_t bad_crc;    /**< frames with a CRC mismatch */
    uint32_t bad_length; /**< dlc > 8 (5 bytes consumed) */
} wnc_bench_dec_t;

/** Reset a decoder and its counters. */
void wnc_bench_dec_init(wnc_bench_dec_t *d);

/**
 * Feed one byte that belongs to a bench frame (the demultiplexer guarantees frame alignment, but
 * stray bytes are tolerated: the decoder waits for 0xA5).
 * @return 1 and *out written when a valid frame completes; 0 otherwise (errors are counted).
 */
int wnc_bench_dec_push(wnc_bench_dec_t *d, uint8_t byte, wnc_bench_frame_t *out);

/**
 * Encode a frame. @return bytes written (5 + dlc), or 0 if cap is too small or dlc > 8.
 */
size_t wnc_bench_encode(const wnc_bench_frame_t *f, uint8_t *buf, size_t cap);

/** Stream demultiplexer: which decoder a byte goes to. */
typedef enum wnc_route {
    WNC_ROUTE_DROP = 0,  /**< byte outside any frame */
    WNC_ROUTE_RADIO = 1, /**< byte of a MAVLink 2 frame: give it to the core decoder */
    WNC_ROUTE_BENCH = 2  /**< byte of a bench frame: give it to wnc_bench_dec_push() */
} wnc_route_t;

/** Demultiplexer state; caller-owned; zero-initialise. */
typedef struct wnc_demux {
    uint8_t route;     /**< route of the frame in progress */
    uint16_t pos;      /**< bytes of the current frame seen (a MAVLink 2 frame has up to 280) */
    uint16_t need;     /**< total length of the current frame (0: not yet known) */
    uint8_t incompat;  /**< MAVLink incompat flags of the current frame */
    uint32_t dropped;  /**< bytes outside frames */
} wnc_demux_t;

/**
 * Route one byte (frames are recognised by start byte and length; constant work). A MAVLink 2
 * frame (0xFD) is routed whole by its declared length, 10 + len + 2 (+ 13 if incompat bit 0,
 * signed): up to 280 bytes, none of which is ever routed to the bench decoder, whatever it holds.
 * A bench frame is 5 + dlc bytes, or 5 if dlc > 8 (as wnc_bench_dec_push() counts it).
 */
wnc_route_t wnc_demux_push(wnc_demux_t *m, uint8_t byte);

/** Pack two little-endian IEEE-754 float32 into 8 bytes (the bench signal layout). */
void wnc_bench_put_f32(uint8_t *dst, float v);

/** Read a little-endian IEEE-754 float32. */
float wnc_bench_get_f32(const uint8_t *src);

#ifdef __cplusplus
}
#endif
#endif /* WNC_BENCH_H */
