/*
 * test_app_demux.c — the stream demultiplexer of the plant-side application (wnc_demux_push(),
 * wnc_app_on_bytes()) on one UART that carries radio (MAVLink 2) and bench frames. Built once per
 * node configuration (mk/core.mk, test-c-app). Checks:
 * - every byte of a MAVLink 2 frame of any declared length (0..255, signed or not) is routed to
 *   the radio, whatever its payload holds (bench frames included), and the position returns to 0
 *   exactly at the frame's end (issue 12 item 1, both reproducers of the issue);
 * - wnc_app_on_bytes() in chunks of any size leaves the node in exactly the state it reaches with
 *   one byte per call (the per-byte path, where the fast paths cannot skip): the equivalence the
 *   comment in wnc_app_on_bytes() cites;
 * - against an independent oracle built from the stream's construction: the core receiver's
 *   decoder counts what a receiver fed only the radio frames counts, the bench decoder what a
 *   decoder fed only the bench frames counts.
 */
#include <string.h>

#include "wnc_app.h"
#include "wnc_bsp.h"
#include "wnc_test.h"

#define GROUND_SYSID 255u
#define GROUND_COMPID 190u
#define FOREIGN_MSGID 110u /* a common-dialect id (FILE_TRANSFER_PROTOCOL), unknown to WNC */

/* Issue 12 item 1, first reproducer: a foreign frame of 245 payload bytes (257 in all), then a
 * valid command frame. */
static const uint8_t repro_valid_frame[] = {0xfd, 0x0c, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,
                                            0xaf, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,
                                            0x80, 0x3e, 0x02, 0x00, 0x00, 0x03, 0x11, 0xb8};
/* Second reproducer: a bench frame (id 0x102, dlc 4, 1234.5f) at frame offsets 256..264 of a
 * foreign frame of length 255. */
static const uint8_t repro_bench[] = {0xa5, 0x02, 0x01, 0x04, 0x00, 0x50, 0x9a, 0x44, 0x83};

/* A foreign MAVLink 2 frame with `plen` payload bytes from `payload` (zeros if NULL), signed if
 * `sign` (13 signature bytes of filler). The CRC is not valid for any dialect: the point is
 * the framing. Returns its length. */
static size_t foreign_frame(uint8_t *buf, uint8_t plen, const uint8_t *payload, int sign)
{
    size_t n = 0u;
    size_t i;
    buf[n++] = 0xFDu;
    buf[n++] = plen;
    buf[n++] = sign ? 1u : 0u;
    buf[n++] = 0u;
    buf[n++] = 0u;
    buf[n++] = 1u;
    buf[n++] = 1u;
    buf[n++] = (uint8_t)FOREIGN_MSGID;
    buf[n++] = 0u;
    buf[n++] = 0u;
    for (i = 0u; i < plen; ++i) {
        buf[n++] = payload ? payload[i] : 0u;
    }
    buf[n++] = 0u;
    buf[n++] = 0u;
    if (sign) {
        for (i = 0u; i < WNC_MAVLINK_SIGNATURE_LEN; ++i) {
            buf[n++] = (uint8_t)(0xA5u ^ i); /* bench start bytes in the signature too */
        }
    }
    return n;
}

/* The bench sensor frames of one whole measured vector (values base + i). Returns the length. */
static size_t sensor_frames(uint8_t *buf, size_t cap, float base)
{
    size_t n = 0u;
    uint8_t k;
    for (k = 0u; 2u * k < WNC_APP_N_MEASURED; ++k) {
        wnc_bench_frame_t f;
        uint8_t j;
        f.id = (uint16_t)(WNC_APP_BENCH_SENSOR_BASE_ID + k);
        f.dlc = 0u;
        for (j = 0u; j < 2u && 2u * k + j < WNC_APP_N_MEASURED; ++j) {
            wnc_bench_put_f32(f.data + 4u * j, base + (float)(2u * k + j));
            f.dlc = (uint8_t)(f.dlc + 4u);
        }
        n += wnc_bench_encode(&f, buf + n, cap - n);
    }
    return n;
}

/* A valid downlink command frame of this node's link (slot `slot`, value v). */
static size_t command_frame(uint8_t *buf, uint32_t cycle, uint8_t slot, float v)
{
    wnc_frame_t f;
    size_t len = 0u;
    memset(&f, 0, sizeof f);
    f.kind = (slot < WNC_APP_N_COMMANDS) ? (uint8_t)WNC_FRAME_SLOT : (uint8_t)WNC_FRAME_DONE;
    f.cycle = cycle;
    f.value[0] = v;
    f.link_id = WNC_APP_DOWNLINK_ID;
    f.slot = (slot < WNC_APP_N_COMMANDS) ? slot : 0u;
    f.n_slots = WNC_APP_N_COMMANDS;
    f.sysid = GROUND_SYSID;
    f.compid = GROUND_COMPID;
    CHECK(wnc_encode(&f, buf, WNC_FRAME_MAX_LEN, &len) == WNC_OK);
    return len;
}

/* Feed bytes to app in chunks of 1..max_chunk bytes (max_chunk 0: all at once). */
static int feed(wnc_app_t *app, const uint8_t *b, size_t n, uint32_t max_chunk)
{
    int stored = 0;
    size_t i = 0u;
    while (i < n) {
        size_t c = (max_chunk == 0u) ? n - i : (size_t)(1u + wt_below(max_chunk));
        if (c > n - i) {
            c = n - i;
        }
        stored += wnc_app_on_bytes(app, BSP_RADIO, 7u, &b[i], c);
        i += c;
    }
    return stored;
}

/* Every length 0..255, unsigned and signed, payload full of bench frames: all radio. */
static void demux_every_length(void)
{
    static uint8_t payload[255];
    static uint8_t frame[WNC_MAVLINK_HEADER_LEN + 255u + 2u + WNC_MAVLINK_SIGNATURE_LEN +
                         WNC_FRAME_MAX_LEN];
    static wnc_app_t app;
    size_t np = 0u;
    uint32_t vectors = 0u;
    uint32_t bad_route = 0u;
    uint32_t bad_end = 0u;
    uint32_t lost = 0u;
    uint32_t injected = 0u;
    unsigned plen;
    int sign;
    /* The payload: whole measured vectors as bench frames, back to back. */
    while (np + WNC_BENCH_MAX_LEN * ((WNC_APP_N_MEASURED + 1u) / 2u) <= sizeof payload) {
        np += sensor_frames(payload + np, sizeof payload - np, 100.0f);
        vectors++;
    }
    memset(payload + np, WNC_BENCH_STX, sizeof payload - np);
    for (sign = 0; sign < 2; ++sign) {
        for (plen = 0u; plen <= 255u; ++plen) {
            wnc_demux_t m;
            size_t n = foreign_frame(frame, (uint8_t)plen, payload, sign);
            size_t i;
            float before[WNC_APP_N_MEASURED];
            memset(&m, 0, sizeof m);
            for (i = 0u; i < n; ++i) {
                bad_route += (wnc_demux_push(&m, frame[i]) != WNC_ROUTE_RADIO) ? 1u : 0u;
                bad_end += ((m.pos == 0u) != (i + 1u == n)) ? 1u : 0u;
            }
            /* Through the application, followed by a valid command frame. */
            CHECK(wnc_app_init(&app, 0u) == WNC_OK);
            memcpy(before, app.measured, sizeof before);
            n += command_frame(frame + n, 0u, 0u, 0.25f);
            (void)feed(&app, frame, n, (plen & 1u) ? 0u : 1u);
            lost += (app.rx.dec.cnt.frames_ok != 1u) ? 1u : 0u;
            injected += (app.bench.frames_ok != 0u || app.cnt.bench_in != 0u ||
                         memcmp(before, app.measured, sizeof before) != 0)
                            ? 1u
                            : 0u;
        }
    }
    CHECK(bad_route == 0u);
    CHECK(bad_end == 0u);
    CHECK(lost == 0u);
    CHECK(injected == 0u);
    /* Control: the same payload outside a radio frame does reach the bench decoder. */
    CHECK(wnc_app_init(&app, 0u) == WNC_OK);
    (void)feed(&app, payload, np, 0u);
    CHECK(vectors > 0u && app.cnt.bench_in == vectors);
    CHECK(app.bench.frames_ok == vectors * ((WNC_APP_N_MEASURED + 1u) / 2u));
    CHECK(app.measured[0] == 100.0f);
}

/* The two reproducers of issue 12 item 1, byte for byte. */
static void demux_reproducers(void)
{
    static uint8_t s[400];
    static wnc_app_t app;
    size_t n;
    int chunked;
    for (chunked = 0; chunked < 2; ++chunked) {
        /* A lost command frame. */
        n = 0u;
        {
            static const uint8_t hdr[] = {0xFD, 0xF5, 0x00, 0x00, 0x00, 0x01, 0x01, 0x6E, 0x00, 0x00};
            memcpy(s, hdr, sizeof hdr);
            n = sizeof hdr;
            memset(s + n, 0, 245u + 2u);
            n += 245u + 2u;
            memcpy(s + n, repro_valid_frame, sizeof repro_valid_frame);
            n += sizeof repro_valid_frame;
        }
        CHECK(wnc_app_init(&app, 0u) == WNC_OK);
        (void)feed(&app, s, n, chunked ? 0u : 1u);
        CHECK(app.rx.dec.cnt.frames_ok == 1u);
        CHECK(app.rx.dec.cnt.unknown_id == 1u);
        CHECK(app.demux[BSP_RADIO].pos == 0u);
        /* An injected bench frame: none of the 267 bytes reaches the bench decoder. */
        {
            static uint8_t payload[255];
            memset(payload, 0, sizeof payload);
            memcpy(payload + 256u - WNC_MAVLINK_HEADER_LEN, repro_bench, sizeof repro_bench);
            n = foreign_frame(s, 255u, payload, 0);
            CHECK(n == 267u && memcmp(s + 256, repro_bench, sizeof repro_bench) == 0);
        }
        CHECK(wnc_app_init(&app, 0u) == WNC_OK);
        (void)feed(&app, s, n, chunked ? 0u : 1u);
        CHECK(app.cnt.bench_in == 0u && app.bench.frames_ok == 0u);
        CHECK(app.measured[WNC_APP_N_MEASURED - 1u] == 0.0f);
        CHECK(app.demux[BSP_RADIO].pos == 0u);
        /* Control: the same 9 bytes on their own are a valid bench frame. */
        (void)feed(&app, repro_bench, sizeof repro_bench, chunked ? 0u : 1u);
        CHECK(app.bench.frames_ok == 1u);
    }
}

/* Issue 12 item 4: a frame with an invalid dlc (9) is 5 bytes for the bench decoder as for the
 * demultiplexer, so the valid frame after it decodes (it was lost: bad_crc 1, frames_ok 0). */
static void bench_invalid_dlc(void)
{
    static const uint8_t s[] = {0xA5, 0x00, 0x01, 0x09, 0xA5, 0xa5, 0x00, 0x01, 0x08, 0x00, 0x00,
                                0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xa9};
    static wnc_app_t app;
    wnc_bench_dec_t d;
    wnc_bench_frame_t f;
    uint32_t got = 0u;
    size_t i;
    uint8_t stream;
    int chunked;
    memset(&f, 0, sizeof f);
    wnc_bench_dec_init(&d);
    for (i = 0u; i < sizeof s; ++i) {
        got += (uint32_t)wnc_bench_dec_push(&d, s[i], &f);
    }
    CHECK(got == 1u && d.frames_ok == 1u && d.bad_length == 1u && d.bad_crc == 0u);
    CHECK(f.id == 0x100u && f.dlc == 8u);
    for (stream = BSP_RADIO; stream <= BSP_BENCH; ++stream) {
        for (chunked = 0; chunked < 2; ++chunked) {
            CHECK(wnc_app_init(&app, 0u) == WNC_OK);
            if (chunked) {
                (void)wnc_app_on_bytes(&app, stream, 0u, s, sizeof s);
            } else {
                for (i = 0u; i < sizeof s; ++i) {
                    (void)wnc_app_on_bytes(&app, stream, 0u, &s[i], 1u);
                }
            }
            CHECK(app.bench.frames_ok == 1u && app.bench.bad_length == 1u);
            CHECK(app.bench.bad_crc == 0u && app.demux[stream].pos == 0u);
        }
    }
}

/* Kinds of stream items for the equivalence and oracle checks. */
enum { IT_COMMAND, IT_FOREIGN, IT_BENCH, IT_STRAY, IT_KINDS };

typedef struct {
    size_t n;
    uint32_t bench_valid;         /* valid bench frames written */
    uint32_t command_frames;      /* valid WNC command frames written */
} mix_info_t;

/* A random mixed stream; the radio bytes (in order) also go to `radio`, the bench bytes to
 * `bench` (the oracle's inputs). */
static void mixed_stream(uint8_t *s, size_t cap, uint8_t *radio, size_t *n_radio, uint8_t *bench,
                         size_t *n_bench, mix_info_t *info)
{
    static uint8_t item[WNC_MAVLINK_HEADER_LEN + 255u + 2u + WNC_MAVLINK_SIGNATURE_LEN];
    static uint8_t payload[255];
    uint32_t cycle = 0u;
    int valid = 0;
    memset(info, 0, sizeof *info);
    *n_radio = 0u;
    *n_bench = 0u;
    for (;;) {
        uint32_t kind = wt_below(IT_KINDS);
        size_t len = 0u;
        size_t i;
        valid = 0;
        if (kind == IT_COMMAND) {
            uint8_t slot = (uint8_t)wt_below(WNC_APP_N_COMMANDS + 1u);
            len = command_frame(item, cycle / (WNC_APP_N_COMMANDS + 1u), slot,
                                0.125f * (float)wt_below(64u));
            cycle++;
        } else if (kind == IT_FOREIGN) {
            uint8_t plen = (uint8_t)wt_below(256u);
            for (i = 0u; i < plen; ++i) { /* rich in start bytes of both kinds */
                uint32_t r = wt_rand();
                payload[i] = ((r & 3u) == 0u) ? WNC_BENCH_STX
                             : ((r & 3u) == 1u) ? WNC_MAVLINK_STX : (uint8_t)(r >> 8);
            }
            if (plen >= WNC_BENCH_MAX_LEN && wt_below(2u) == 0u) {
                size_t at = wt_below((uint32_t)plen - WNC_BENCH_MAX_LEN + 1u);
                (void)sensor_frames(payload + at, (size_t)plen - at, 50.0f);
            }
            len = foreign_frame(item, plen, payload, (int)wt_below(2u));
        } else if (kind == IT_BENCH) {
            wnc_bench_frame_t f;
            f.id = (uint16_t)(WNC_APP_BENCH_SENSOR_BASE_ID + wt_below((WNC_APP_N_MEASURED + 1u) / 2u));
            f.dlc = (uint8_t)wt_below(WNC_BENCH_MAX_DLC + 1u);
            for (i = 0u; i < WNC_BENCH_MAX_DLC; ++i) {
                f.data[i] = (uint8_t)wt_rand();
            }
            len = wnc_bench_encode(&f, item, sizeof item);
            if (wt_below(8u) == 0u) { /* an invalid dlc: a 5-byte frame for both sides */
                item[3] = (uint8_t)(WNC_BENCH_MAX_DLC + 1u + wt_below(255u - WNC_BENCH_MAX_DLC));
                item[4] = (wt_below(2u) == 0u) ? WNC_BENCH_STX : WNC_MAVLINK_STX;
                len = 5u;
            } else if (wt_below(8u) == 0u) {
                item[1u + wt_below((uint32_t)len - 1u)] ^= (uint8_t)(1u + wt_below(255u));
                /* a mutated dlc changes the framing: keep the length the demux will see */
                if (item[3] != f.dlc) {
                    item[3] = f.dlc;
                    item[len - 1u] ^= 0x01u;
                }
            } else {
                valid = 1;
            }
        } else {
            uint8_t b = (uint8_t)wt_rand();
            if (b == WNC_MAVLINK_STX || b == WNC_BENCH_STX) {
                b = 0x00u;
            }
            item[0] = b;
            len = 1u;
        }
        if (info->n + len > cap) {
            break;
        }
        memcpy(s + info->n, item, len);
        info->n += len;
        if (kind == IT_COMMAND || kind == IT_FOREIGN) {
            memcpy(radio + *n_radio, item, len);
            *n_radio += len;
            info->command_frames += (kind == IT_COMMAND) ? 1u : 0u;
        } else if (kind == IT_BENCH) {
            memcpy(bench + *n_bench, item, len);
            *n_bench += len;
            info->bench_valid += (uint32_t)valid;
        }
    }
}

static void demux_equivalence_and_oracle(void)
{
    static uint8_t s[4096];
    static uint8_t radio[4096];
    static uint8_t bench[4096];
    static wnc_app_t one;
    static wnc_app_t many;
    static wnc_rx_t rx;
    static const wnc_link_cfg_t down = {WNC_APP_SLOT_TICKS, WNC_APP_N_COMMANDS, WNC_APP_REPEATS,
                                        WNC_APP_DOWNLINK_ID, WNC_APP_SYSID, WNC_APP_COMPID,
    WNC_APP_DOWNLINK_N_GROUPS, WNC_APP_DOWNLINK_GROUP_LEN};
    uint32_t trials = 10u * WT_SCALE;
    uint32_t trial;
    uint32_t differ = 0u;
    uint32_t oracle_radio = 0u;
    uint32_t oracle_bench = 0u;
    uint32_t bench_seen = 0u;
    for (trial = 0u; trial < trials; ++trial) {
        mix_info_t info;
        size_t n_radio = 0u;
        size_t n_bench = 0u;
        wnc_bench_dec_t bd;
        wnc_bench_frame_t f;
        size_t i;
        int stored_one = 0;
        int stored_many = 0;
        uint32_t bench_ok = 0u;
        mixed_stream(s, sizeof s, radio, &n_radio, bench, &n_bench, &info);
        CHECK(wnc_app_init(&one, 0u) == WNC_OK);
        CHECK(wnc_app_init(&many, 0u) == WNC_OK);
        stored_one = feed(&one, s, info.n, 1u);
        stored_many = feed(&many, s, info.n, (trial & 1u) ? 300u : 40u);
        differ += (stored_one != stored_many) ? 1u : 0u;
        differ += memcmp(&one.rx.cnt, &many.rx.cnt, sizeof one.rx.cnt) != 0 ? 1u : 0u;
        differ += memcmp(&one.rx.dec.cnt, &many.rx.dec.cnt, sizeof one.rx.dec.cnt) != 0 ? 1u : 0u;
        differ += memcmp(&one.demux[0], &many.demux[0], sizeof one.demux[0]) != 0 ? 1u : 0u;
        differ += memcmp(&one.bench, &many.bench, sizeof one.bench) != 0 ? 1u : 0u;
        differ += memcmp(one.measured, many.measured, sizeof one.measured) != 0 ? 1u : 0u;
        differ += memcmp(one.bench_stage, many.bench_stage, sizeof one.bench_stage) != 0 ? 1u : 0u;
        differ += (one.cnt.bench_in != many.cnt.bench_in) ? 1u : 0u;
        /* Oracle: a receiver fed only the radio items, a bench decoder fed only bench items. */
        CHECK(wnc_rx_init(&rx, &down, WNC_APP_GUARD_TICKS) == WNC_OK);
        (void)wnc_rx_push_bytes(&rx, 7u, radio, n_radio);
        oracle_radio += memcmp(&rx.dec.cnt, &one.rx.dec.cnt, sizeof rx.dec.cnt) != 0 ? 1u : 0u;
        oracle_radio += memcmp(&rx.cnt, &one.rx.cnt, sizeof rx.cnt) != 0 ? 1u : 0u;
        wnc_bench_dec_init(&bd);
        for (i = 0u; i < n_bench; ++i) {
            bench_ok += (uint32_t)wnc_bench_dec_push(&bd, bench[i], &f);
        }
        oracle_bench += (bd.frames_ok != one.bench.frames_ok || bd.bad_crc != one.bench.bad_crc ||
                         bd.bad_length != one.bench.bad_length)
                            ? 1u
                            : 0u;
        /* Every valid bench frame is returned (the decoder stays aligned with the demux). */
        oracle_bench += (one.bench.frames_ok != info.bench_valid) ? 1u : 0u;
        bench_seen += one.bench.frames_ok;
        /* Foreign frames are skipped by their declared length: every command frame decodes. */
        oracle_radio += (one.rx.dec.cnt.frames_ok != info.command_frames) ? 1u : 0u;
    }
    CHECK(differ == 0u);
    CHECK(oracle_radio == 0u);
    CHECK(oracle_bench == 0u);
    CHECK(bench_seen > 0u);
}

void test_app_demux(void)
{
    demux_every_length();
    demux_reproducers();
    bench_invalid_dlc();
    demux_equivalence_and_oracle();
}
