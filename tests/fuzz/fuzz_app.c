/*
 * fuzz_app.c — libFuzzer harness of the plant-side application's byte handlers and tick
 * (firmware/app: wnc_app_on_bytes() with its demultiplexer and bench decoder,
 * wnc_app_on_radio_bytes(), wnc_app_tick(), wnc_app_bench_report(), wnc_app_pwm_duty(),
 * wnc_app_set_output_units()), built once per node configuration (mk/fuzz.mk). Asserts:
 * - chunked == byte-wise: node A gets each run of bytes in chunks of any size, node B one byte
 *   per call (where no fast path can skip); after every operation both are identical;
 * - structured streams (input byte 0, bit 0): the bytes are built from items (command frames,
 *   foreign MAVLink frames of any length, signed or not, with bench frames in their payload,
 *   bench frames with any dlc, corrupted or not, stray bytes); the core receiver's and decoder's
 *   counters equal those of a receiver fed only the radio items, the bench decoder's those of a
 *   decoder fed only the bench items, and it returns every valid bench item (so no radio payload
 *   ever reaches it, and no bench frame is lost);
 * - outputs: never NaN, inside [out_min, out_max], the safe values whenever the tick reports the
 *   safe state; the status report decodes to the commands, the safe flag and `now`;
 * - wnc_app_pwm_duty() <= top for any input (clang's UBSan checks the float to int conversion).
 * Command frames are those of the node's downlink layout: WNC_GROUP frames in a grouped one.
 * Node A runs on the instrumented code under test; node B, the oracle receiver and bench decoder
 * and the report's decoder run on the fzo_ copy (fuzz_oracle.h: same code and sanitizers, no
 * coverage callbacks), which halves the cost of an execution without dropping a check.
 */
#include "fuzz_common.h"
#include "fuzz_oracle.h"
#include "wnc_app.h"
#include "wnc_bsp.h"

#define SUB_TICKS (WNC_APP_SLOT_TICKS / WNC_APP_REPEATS)
#define MAX_OP_BYTES 600u
#define N_ACT_FRAMES ((WNC_APP_N_COMMANDS + 1u) / 2u)
#define GROUND_SYSID 255u

static wnc_app_t a; /* chunked */
static wnc_app_t b; /* byte-wise */
static wnc_rx_t oracle_rx;
static wnc_bench_dec_t oracle_bench;
static uint32_t valid_bench_items;

static uint8_t op_bytes[MAX_OP_BYTES];
static uint8_t op_label[MAX_OP_BYTES]; /* 0 stray, 1 radio, 2 bench */
static uint8_t oracle_buf[MAX_OP_BYTES];

static const wnc_link_cfg_t downlink = {WNC_APP_SLOT_TICKS, WNC_APP_N_COMMANDS, WNC_APP_REPEATS,
                                        WNC_APP_DOWNLINK_ID, GROUND_SYSID, 190u,
    WNC_APP_DOWNLINK_N_GROUPS, WNC_APP_DOWNLINK_GROUP_LEN};

static void same_nodes(void)
{
    FUZZ_CHECK(memcmp(&a, &b, sizeof a) == 0);
}

/* A command frame of the node's downlink (fields from the input): WNC_DONE, or the value frame
 * of one slot, WNC_SLOT for a slot of one signal and WNC_GROUP with all of its group's values in
 * a grouped downlink (the receiver refuses a WNC_SLOT there). */
static size_t command_frame(fz_in_t *in, uint32_t g_cycle, uint8_t *out, size_t cap)
{
    wnc_frame_t f;
    size_t len = 0u;
    const uint8_t n_slots = wnc_link_n_slots(&downlink);
    const uint8_t sel = fz_u8(in);
    const uint8_t sl = (uint8_t)(fz_u8(in) % (n_slots + 1u));
    uint8_t n_values = 1u;
    uint8_t i;
    memset(&f, 0, sizeof f);
    f.cycle = g_cycle + (uint32_t)(int32_t)((int8_t)(sel & 0xF0u) / 16); /* -8..7 cycles */
    f.kind = (sl == n_slots) ? (uint8_t)WNC_FRAME_DONE : (uint8_t)WNC_FRAME_SLOT;
    f.slot = (sl == n_slots) ? 0u : sl;
    if (sl < n_slots) {
        (void)wnc_link_group(&downlink, sl, &n_values);
        if (n_values > 1u) {
            f.kind = (uint8_t)WNC_FRAME_GROUP;
            f.n_values = n_values;
        }
    }
    f.repeat = (uint8_t)(sel % WNC_APP_REPEATS);
    f.n_slots = n_slots;
    f.link_id = WNC_APP_DOWNLINK_ID;
    f.sysid = GROUND_SYSID;
    f.compid = 190u;
    /* Mostly values inside the range, sometimes any bit pattern (NaN, inf, 1e38, ...). */
    for (i = 0u; i < n_values; ++i) {
        f.value[i] = (sel & 8u) ? fz_f32(in) : (float)(int8_t)fz_u8(in) * 0.01f;
    }
    if (wnc_encode(&f, out, cap, &len) != WNC_OK) {
        return 0u;
    }
    return len;
}

/* Append n bytes with one label to the op buffer. */
static void put(size_t *n, const uint8_t *src, size_t len, uint8_t label)
{
    size_t i;
    for (i = 0u; i < len && *n < MAX_OP_BYTES; ++i) {
        op_bytes[*n] = src[i];
        op_label[*n] = label;
        (*n)++;
    }
}

/* Structured stream of `items` items; only whole items are written (so both demultiplexers are
 * at a frame boundary after it). Returns the length. */
static size_t build_items(fz_in_t *in, unsigned items, uint32_t g_cycle)
{
    static uint8_t item[10u + 255u + 2u + 13u];
    size_t n = 0u;
    unsigned k;
    for (k = 0u; k < items && fz_more(in); ++k) {
        const uint8_t kind = fz_u8(in);
        size_t len = 0u;
        uint8_t label = 1u;
        int valid_bench = 0;
        switch (kind & 3u) {
        case 0:
            len = command_frame(in, g_cycle, item, sizeof item);
            break;
        case 1: { /* a foreign frame: any length, signed or not, bench frames in the payload */
            const uint8_t plen = fz_u8(in);
            const int sign = (kind & 4u) != 0u;
            uint32_t seed = fz_u8(in) + 1u;
            size_t i;
            item[0] = 0xFDu;
            item[1] = plen;
            item[2] = sign ? 1u : 0u;
            item[3] = 0u;
            item[4] = 0u;
            item[5] = 1u;
            item[6] = 1u;
            item[7] = 0x6Eu; /* an id the WNC dialect does not have */
            item[8] = 0u;
            item[9] = 0u;
            for (i = 0u; i < (size_t)plen + 2u + (sign ? 13u : 0u); ++i) {
                const uint32_t r = fz_next(&seed);
                item[10u + i] = ((r & 3u) == 0u) ? WNC_BENCH_STX : (uint8_t)(r >> 8);
            }
            if ((kind & 8u) && plen >= WNC_BENCH_MAX_LEN) {
                wnc_bench_frame_t f;
                memset(&f, 0, sizeof f);
                f.id = WNC_APP_BENCH_SENSOR_BASE_ID;
                f.dlc = 8u;
                (void)wnc_bench_encode(&f, item + 10u + (plen - WNC_BENCH_MAX_LEN),
                                       WNC_BENCH_MAX_LEN);
            }
            len = WNC_MAVLINK_HEADER_LEN + (size_t)plen + 2u + (sign ? 13u : 0u);
            break;
        }
        case 2: { /* a bench frame: sensor ids mostly, any dlc, sometimes corrupted */
            wnc_bench_frame_t f;
            size_t i;
            f.id = (uint16_t)(((kind & 4u) ? fz_u16(in) : WNC_APP_BENCH_SENSOR_BASE_ID +
                                                            fz_u8(in) % 4u) & 0x7FFu);
            f.dlc = (uint8_t)(fz_u8(in) % (WNC_BENCH_MAX_DLC + 1u));
            for (i = 0u; i < WNC_BENCH_MAX_DLC; ++i) {
                f.data[i] = (kind & 8u) ? fz_u8(in) : (uint8_t)(0x3Fu * i);
            }
            len = wnc_bench_encode(&f, item, sizeof item);
            label = 2u;
            valid_bench = 1;
            if ((kind & 0x30u) == 0x10u) { /* invalid dlc: 5 bytes */
                item[3] = (uint8_t)(WNC_BENCH_MAX_DLC + 1u + (kind >> 6));
                item[4] = fz_u8(in);
                len = 5u;
                valid_bench = 0;
            } else if ((kind & 0x30u) == 0x20u) { /* corrupted data or CRC, dlc kept */
                item[4u + (kind >> 6) % (len - 4u)] ^= 0x40u;
                valid_bench = 0;
            }
            break;
        }
        default: { /* a stray byte (not a start byte) */
            uint8_t x = fz_u8(in);
            item[0] = (x == 0xFDu || x == WNC_BENCH_STX) ? 0u : x;
            len = 1u;
            label = 0u;
            break;
        }
        }
        if (len == 0u || n + len > MAX_OP_BYTES) {
            break;
        }
        put(&n, item, len, label);
        valid_bench_items += (uint32_t)valid_bench;
    }
    return n;
}

static void feed_oracle(uint32_t now, size_t n)
{
    size_t i;
    size_t m = 0u;
    wnc_bench_frame_t f;
    for (i = 0u; i < n; ++i) {
        if (op_label[i] == 1u) {
            oracle_buf[m++] = op_bytes[i];
        } else if (op_label[i] == 2u) {
            (void)fzo_wnc_bench_dec_push(&oracle_bench, op_bytes[i], &f);
        }
    }
    (void)fzo_wnc_rx_push_bytes(&oracle_rx, now, oracle_buf, m);
}

static void check_oracle(void)
{
    FUZZ_CHECK(memcmp(&oracle_rx.cnt, &a.rx.cnt, sizeof a.rx.cnt) == 0);
    FUZZ_CHECK(memcmp(&oracle_rx.dec.cnt, &a.rx.dec.cnt, sizeof a.rx.dec.cnt) == 0);
    FUZZ_CHECK(oracle_bench.frames_ok == a.bench.frames_ok);
    FUZZ_CHECK(oracle_bench.bad_crc == a.bench.bad_crc);
    FUZZ_CHECK(oracle_bench.bad_length == a.bench.bad_length);
    FUZZ_CHECK(a.bench.frames_ok == valid_bench_items);
}

static void check_outputs(int safe)
{
    uint8_t i;
    FUZZ_CHECK(safe == (int)a.safe);
    for (i = 0u; i < WNC_APP_N_COMMANDS; ++i) {
        const float c = a.command[i];
        FUZZ_CHECK(c == c); /* never NaN */
        FUZZ_CHECK(c >= a.out_min[i] && c <= a.out_max[i]);
        if (safe) {
            FUZZ_CHECK(fz_same_bits(c, a.out_safe[i]));
        }
    }
}

static void check_report(uint32_t now, size_t cap)
{
    uint8_t buf[2u * (WNC_BENCH_MAX_LEN * (N_ACT_FRAMES + 1u))];
    wnc_bench_dec_t d;
    wnc_bench_frame_t f;
    size_t len;
    size_t i;
    unsigned got = 0u;
    if (cap > sizeof buf) {
        cap = sizeof buf;
    }
    len = wnc_app_bench_report(&a, now, buf, cap);
    FUZZ_CHECK(len <= cap);
    if (len == 0u) {
        return;
    }
    fzo_wnc_bench_dec_init(&d);
    memset(&f, 0, sizeof f);
    for (i = 0u; i < len; ++i) {
        if (fzo_wnc_bench_dec_push(&d, buf[i], &f)) {
            if (got < N_ACT_FRAMES) {
                uint8_t j;
                FUZZ_CHECK(f.id == WNC_APP_BENCH_ACTUATOR_BASE_ID + got);
                for (j = 0u; j < 2u && 2u * got + j < WNC_APP_N_COMMANDS; ++j) {
                    FUZZ_CHECK(fz_same_bits(wnc_bench_get_f32(f.data + 4u * j),
                                            a.command[2u * got + j]));
                }
            } else {
                FUZZ_CHECK(f.id == WNC_APP_BENCH_STATUS_ID && f.dlc == 8u);
                FUZZ_CHECK(f.data[1] == (uint8_t)((a.safe ? 1u : 0u) | (a.have_complete ? 2u : 0u)));
                FUZZ_CHECK(((uint32_t)f.data[4] | ((uint32_t)f.data[5] << 8) |
                            ((uint32_t)f.data[6] << 16) | ((uint32_t)f.data[7] << 24)) == now);
            }
            got++;
        }
    }
    FUZZ_CHECK(got == N_ACT_FRAMES + 1u && d.bad_crc == 0u && d.bad_length == 0u);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fz_in_t in = {data, size, 0u};
    const uint8_t mode = fz_u8(&in);
    const int structured = (mode & 1u) != 0u;
    uint32_t chunk_seed = (uint32_t)mode * 2246822519u + 1u;
    uint32_t now = fz_u32(&in);
    uint32_t g_cycle = 0u;
    uint8_t frame[WNC_FRAME_MAX_LEN];
    if (size > 8192u) {
        return 0;
    }
    valid_bench_items = 0u;
    FUZZ_CHECK(wnc_app_init(&a, now) == WNC_OK);
    FUZZ_CHECK(fzo_wnc_app_init(&b, now) == WNC_OK);
    FUZZ_CHECK(fzo_wnc_rx_init(&oracle_rx, &downlink, WNC_APP_GUARD_TICKS) == WNC_OK);
    fzo_wnc_bench_dec_init(&oracle_bench);
    if (mode & 2u) { /* output units from the input (refused unless finite, gain > 0) */
        float gain[WNC_APP_N_COMMANDS];
        float offset[WNC_APP_N_COMMANDS];
        uint8_t i;
        int ok = 1;
        int rc;
        for (i = 0u; i < WNC_APP_N_COMMANDS; ++i) {
            gain[i] = (mode & 4u) ? fz_f32(&in) : 1.0f + (float)fz_u8(&in);
            offset[i] = (mode & 4u) ? fz_f32(&in) : (float)(int8_t)fz_u8(&in);
            ok = ok && fz_finite(gain[i]) && gain[i] > 0.0f && fz_finite(offset[i]);
        }
        /* (ok: the arguments alone are valid; the limits they give may still overflow.) */
        rc = wnc_app_set_output_units(&a, gain, offset);
        FUZZ_CHECK(fzo_wnc_app_set_output_units(&b, gain, offset) == rc);
        if (ok) {
            FUZZ_CHECK(rc == WNC_OK || rc == WNC_E_ARG);
        } else {
            FUZZ_CHECK(rc == WNC_E_ARG);
        }
        for (i = 0u; rc == WNC_OK && i < WNC_APP_N_COMMANDS; ++i) {
            /* Accepted units give finite, ordered limits and a safe value between them. */
            FUZZ_CHECK(fz_finite(a.out_min[i]) && fz_finite(a.out_max[i]));
            FUZZ_CHECK(a.out_min[i] <= a.out_safe[i] && a.out_safe[i] <= a.out_max[i]);
        }
    }
    same_nodes();
    while (fz_more(&in)) {
        const uint8_t op = fz_u8(&in);
        switch (op & 7u) {
        case 0:
        case 7: { /* bytes on a stream: raw, or structured items (7: command frames only) */
            const uint8_t stream = (uint8_t)((op >> 3) & 1u);
            size_t n = 0u;
            size_t i = 0u;
            if ((op & 7u) == 7u) {
                n = command_frame(&in, g_cycle, op_bytes, MAX_OP_BYTES);
                memset(op_label, 1, n);
                g_cycle += (op >> 4) & 1u;
            } else if (structured) {
                n = build_items(&in, 1u + (fz_u8(&in) % 16u), g_cycle);
            } else {
                const size_t want = fz_u16(&in) % MAX_OP_BYTES;
                while (n < want && fz_more(&in)) {
                    op_bytes[n] = fz_u8(&in);
                    op_label[n] = 0u;
                    n++;
                }
            }
            while (i < n) {
                size_t c = 1u + fz_next(&chunk_seed) % 300u;
                if (c > n - i) {
                    c = n - i;
                }
                (void)wnc_app_on_bytes(&a, stream, now, &op_bytes[i], c);
                i += c;
            }
            for (i = 0u; i < n; ++i) {
                (void)fzo_wnc_app_on_bytes(&b, stream, now, &op_bytes[i], 1u);
            }
            if (structured) { /* whole items: both demultiplexers at a frame boundary */
                feed_oracle(now, n);
                FUZZ_CHECK(a.demux[stream].pos == 0u);
            }
            break;
        }
        case 1: { /* raw radio bytes straight to the receiver */
            size_t n = 0u;
            const size_t want = fz_u8(&in);
            while (n < want && fz_more(&in)) {
                op_bytes[n] = fz_u8(&in);
                op_label[n] = 1u;
                n++;
            }
            (void)wnc_app_on_radio_bytes(&a, now, op_bytes, n);
            (void)fzo_wnc_app_on_radio_bytes(&b, now, op_bytes, n);
            feed_oracle(now, n);
            break;
        }
        case 2:
        case 3: { /* ticks: one sub-slot on (2), or any step (3), uplink frames checked */
            const uint32_t dt = ((op & 7u) == 2u) ? SUB_TICKS : fz_u16(&in);
            size_t la = 0u;
            size_t lb = 0u;
            uint8_t frame_b[WNC_FRAME_MAX_LEN];
            int sa;
            int sb;
            wnc_rx_out_t out;
            now += dt;
            sa = wnc_app_tick(&a, now, frame, &la);
            sb = fzo_wnc_app_tick(&b, now, frame_b, &lb);
            (void)fzo_wnc_rx_tick(&oracle_rx, now, &out);
            FUZZ_CHECK(sa == sb && la == lb && memcmp(frame, frame_b, la) == 0);
            FUZZ_CHECK(la <= WNC_FRAME_MAX_LEN);
            FUZZ_CHECK(wnc_app_set_output_units(&a, a.out_gain, a.out_offset) == WNC_E_ARG);
            check_outputs(sa);
            if (op & 0x80u) {
                g_cycle++;
            }
            break;
        }
        case 4: { /* a 32-bit time jump, then a tick */
            size_t la = 0u;
            size_t lb = 0u;
            wnc_rx_out_t out;
            int sa;
            now += fz_u32(&in);
            sa = wnc_app_tick(&a, now, frame, &la);
            FUZZ_CHECK(fzo_wnc_app_tick(&b, now, frame, &lb) == sa);
            (void)fzo_wnc_rx_tick(&oracle_rx, now, &out);
            check_outputs(sa);
            break;
        }
        case 5: { /* sensor values (any bits) and the status report */
            float v[WNC_APP_N_MEASURED];
            uint8_t i;
            for (i = 0u; i < WNC_APP_N_MEASURED; ++i) {
                v[i] = fz_f32(&in);
            }
            wnc_app_set_measured(&a, v);
            fzo_wnc_app_set_measured(&b, v);
            check_report(now, fz_u8(&in));
            break;
        }
        default: { /* PWM duty and ADC scaling of any input */
            const uint8_t i = fz_u8(&in);
            const float u = fz_f32(&in);
            const uint16_t top = fz_u16(&in);
            const uint16_t duty = wnc_app_pwm_duty(i, u, top);
            const float x = wnc_app_scale_adc(i, fz_u16(&in));
            FUZZ_CHECK(duty <= top);
            if (i >= WNC_APP_N_COMMANDS) {
                FUZZ_CHECK(duty == 0u);
            }
            if (i >= WNC_APP_N_MEASURED) {
                FUZZ_CHECK(x == 0.0f);
            }
            break;
        }
        }
        same_nodes();
        if (structured) {
            check_oracle();
        }
    }
    return 0;
}

/* Seeds: a ground transmitter's schedule of command frames with a tick every T_sub (the node
 * leaves the safe state), with NaN commands, link loss, mixed structured streams, bench sensor
 * vectors, output units, reports and PWM calls. */
size_t fuzz_seed(unsigned k, uint8_t *buf, size_t cap)
{
    fz_out_t o = {buf, cap, 0u, 0};
    unsigned c;
    if (k >= 6u) {
        return 0u;
    }
    fz_put_u8(&o, (uint8_t)((k >= 3u ? 1u : 0u) | (k == 4u ? 2u : 0u))); /* mode */
    fz_put_u32(&o, (k == 5u) ? 0xFFFF0000u : 1000u * k);                  /* start instant */
    if (k == 4u) {
        unsigned i;
        for (i = 0u; i < WNC_APP_N_COMMANDS; ++i) {
            fz_put_u8(&o, 99u);  /* gain 100 */
            fz_put_u8(&o, 0x10u); /* offset 16 */
        }
    }
    for (c = 0u; c < 12u; ++c) {
        const uint8_t n_slots = wnc_link_n_slots(&downlink);
        uint8_t sl;
        for (sl = 0u; sl <= n_slots; ++sl) {
            unsigned r;
            uint8_t n_values = 1u; /* the values command_frame() reads: its group's length */
            if (sl < n_slots) {
                (void)wnc_link_group(&downlink, sl, &n_values);
            }
            for (r = 0u; r < WNC_APP_REPEATS; ++r) {
                const int lost = (k == 2u && c >= 6u && c < 10u);
                if (!lost) {
                    const int nan = (k == 1u && c == 7u && sl == 0u);
                    uint8_t v;
                    fz_put_u8(&o, (uint8_t)(7u | (uint8_t)((r + 1u == WNC_APP_REPEATS &&
                                                            sl == n_slots)
                                                               ? 0x10u
                                                               : 0u)));
                    fz_put_u8(&o, (uint8_t)(r | (nan ? 8u : 0u))); /* sel: repeat, raw value */
                    fz_put_u8(&o, sl);
                    for (v = 0u; v < n_values; ++v) {
                        if (nan) { /* NaN in the group's first value, 0.5 in the others */
                            fz_put_u32(&o, (v == 0u) ? 0x7FC00000u : 0x3F000000u);
                        } else {
                            fz_put_u8(&o, (uint8_t)(10u * c + sl + 3u * v));
                        }
                    }
                }
                fz_put_u8(&o, 2u); /* tick one sub-slot on */
            }
        }
        if (k >= 3u) { /* a structured run: a bench vector, a foreign frame, stray bytes */
            fz_put_u8(&o, (uint8_t)(0u | ((c & 1u) << 3)));
            fz_put_u8(&o, 4u);
            fz_put_u8(&o, 2u); /* bench, sensor id base + 0 */
            fz_put_u8(&o, 0u);
            fz_put_u8(&o, 8u);
            fz_put_u8(&o, 2u); /* bench, id base + 1 */
            fz_put_u8(&o, 1u);
            fz_put_u8(&o, 8u);
            fz_put_u8(&o, 0x0Du); /* foreign, signed, with a bench frame in the payload */
            fz_put_u8(&o, (uint8_t)(200u + c * 4u));
            fz_put_u8(&o, (uint8_t)c);
            fz_put_u8(&o, 3u); /* stray */
            fz_put_u8(&o, 0x42u);
        }
        if (c == 5u) {
            unsigned i;
            fz_put_u8(&o, 5u); /* sensor values and a report */
            for (i = 0u; i < WNC_APP_N_MEASURED; ++i) {
                fz_put_u32(&o, 0x3F800000u + i);
            }
            fz_put_u8(&o, 200u);
            fz_put_u8(&o, 6u); /* PWM duty */
            fz_put_u8(&o, 0u);
            fz_put_u32(&o, 0x3F000000u);
            fz_put_u8(&o, 0xFFu);
            fz_put_u8(&o, 0x03u);
            fz_put_u8(&o, 0x10u);
            fz_put_u8(&o, 0x00u);
        }
    }
    return o.n;
}
