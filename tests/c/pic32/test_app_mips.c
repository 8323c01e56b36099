/*
 * The plant-side application logic (firmware/app/wnc_app.c + the core) on the MIPS ISA.
 *
 * Built twice from this one source (mk/pic32.mk): for mipsel Linux user mode, run under
 * qemu-mipsel, and for the host. `make test-pic32-app` requires the two printed traces to be
 * identical byte for byte; tests/firmware/test_pic32_image.py does the same from pytest. This
 * exercises the PIC32 build's ISA, ABI, endianness and float arithmetic (MIPS32r2 hard float,
 * no FMA), not the PIC32 peripherals (qemu-mipsel has none).
 *
 * Scenario (quadrotor node configuration, build/firmware/quadrotor/wnc_app_config.h): a ground
 * transmitter built from the same core sends the command vector; every 13th downlink frame is
 * lost; time starts 2^16 ticks before the 32-bit wrap so the run crosses it. The node ticks every
 * T_s / r_p, sends its uplink frames and bench reports, receives bench sensor frames. After tick
 * STOP the ground goes silent, so the node must fall back to the safe state. Exit code 1 if the
 * node never leaves the safe state, does not return to it, or drives a command out of range.
 *
 * First, check_demux_skip(): wnc_app_on_bytes() skips the per-byte demultiplexer inside a radio
 * frame once its length is known; fed in chunks of random size, a mixed stream (radio frames,
 * bench frames, stray bytes, a signed foreign MAVLink frame) must leave the node in exactly the
 * state it reaches with one byte per call (where no skip is possible). Exit code 1 otherwise.
 *
 * Then check_output_units(): a node whose commands are in output units (gain, offset: the PWM
 * counts of the real image) and fed through wnc_app_on_radio_bytes() applies gain * u + offset
 * of what a node in SI units fed through wnc_app_on_bytes() applies, to float rounding, with the
 * same receiver counters; bad gains and a late call are refused. Exit code 1 otherwise.
 */
#include <stdio.h>
#include <string.h>

#include "wnc_app.h"
#include "wnc_bsp.h"
#include "wnc_tx.h"

#define SUB_TICKS (WNC_APP_SLOT_TICKS / WNC_APP_REPEATS)
#define N_TICKS 260u
#define STOP 200u          /* the ground transmitter goes silent from this tick on */
#define LOSS_EVERY 13u     /* every 13th downlink frame is lost */
#define T0 0xFFFF0000u     /* start instant: the run crosses the 32-bit wrap */
#define GROUND_SYSID 255u
#define GROUND_COMPID 190u

static const float cmd_min[WNC_APP_N_COMMANDS] = WNC_APP_CMD_MIN;
static const float cmd_max[WNC_APP_N_COMMANDS] = WNC_APP_CMD_MAX;

/* FNV-1a over bytes: a compact fingerprint of each uplink frame for the trace. */
static unsigned long fnv1a(const uint8_t *p, size_t n) {
    unsigned long h = 2166136261ul;
    for (size_t i = 0; i < n; i++) h = ((h ^ p[i]) * 16777619ul) & 0xFFFFFFFFul;
    return h;
}

/* A mixed input stream of one UART: 40 items of radio frames (a ground transmitter), bench
 * sensor frames, stray bytes and signed foreign MAVLink frames (id 0, payload 9, 13-byte
 * signature). Returns its length. */
static size_t mixed_stream(uint8_t *buf, size_t cap) {
    static wnc_tx_t g;
    const wnc_link_cfg_t down = {WNC_APP_SLOT_TICKS, WNC_APP_N_COMMANDS, WNC_APP_REPEATS,
                                 WNC_APP_DOWNLINK_ID, GROUND_SYSID, GROUND_COMPID,
    WNC_APP_DOWNLINK_N_GROUPS, WNC_APP_DOWNLINK_GROUP_LEN};
    float u[WNC_APP_N_COMMANDS] = {0};
    size_t n = 0;
    uint32_t t = 0;
    (void)wnc_tx_init(&g, &down, 0u, 0u);
    for (unsigned k = 0; k < 40u && n + 64u < cap; k++) {
        size_t len = 0;
        switch (k % 5u) {
        case 0:
        case 3:
            while (wnc_tx_tick(&g, t, u, buf + n, cap - n, &len) != 1) t++;
            n += len;
            break;
        case 1: {
            wnc_bench_frame_t f = {WNC_APP_BENCH_SENSOR_BASE_ID, 8u, {0}};
            wnc_bench_put_f32(f.data, 0.25f * (float)k);
            wnc_bench_put_f32(f.data + 4, -0.5f * (float)k);
            n += wnc_bench_encode(&f, buf + n, cap - n);
            break;
        }
        case 2:
            buf[n++] = (uint8_t)(0x11u * k); /* stray byte (never 0xFD or 0xA5 here) */
            break;
        default: /* signed foreign frame: STX len=9 incompat=1 ... then 9 + 2 + 13 bytes */
            buf[n++] = 0xFDu;
            buf[n++] = 9u;
            buf[n++] = 1u;
            for (unsigned j = 0; j < 7u + 9u + 2u + 13u; j++) buf[n++] = (uint8_t)(j * 7u + k);
            break;
        }
    }
    return n;
}

static int check_demux_skip(void) {
    static wnc_app_t ref, app;
    static uint8_t stream[2048];
    const size_t n = mixed_stream(stream, sizeof stream);
    uint32_t x = 0x2545F491u;
    int fail = 0;
    for (int round = 0; round < 20 && !fail; round++) {
        (void)wnc_app_init(&ref, 0u);
        (void)wnc_app_init(&app, 0u);
        int stored_ref = 0, stored = 0;
        for (size_t i = 0; i < n; i++) {
            stored_ref += wnc_app_on_bytes(&ref, BSP_RADIO, 5u, &stream[i], 1u);
        }
        for (size_t i = 0; i < n;) {
            x ^= x << 13;
            x ^= x >> 17;
            x ^= x << 5;
            size_t c = 1u + x % 37u;
            if (c > n - i) c = n - i;
            stored += wnc_app_on_bytes(&app, BSP_RADIO, 5u, &stream[i], c);
            i += c;
        }
        fail |= stored != stored_ref || stored_ref <= 0;
        fail |= memcmp(&ref.rx.cnt, &app.rx.cnt, sizeof ref.rx.cnt) != 0;
        fail |= memcmp(&ref.rx.dec.cnt, &app.rx.dec.cnt, sizeof ref.rx.dec.cnt) != 0;
        fail |= memcmp(&ref.demux[0], &app.demux[0], sizeof ref.demux[0]) != 0;
        fail |= ref.bench.frames_ok != app.bench.frames_ok || ref.bench.frames_ok == 0u;
        fail |= memcmp(ref.measured, app.measured, sizeof ref.measured) != 0;
        fail |= memcmp(ref.bench_stage, app.bench_stage, sizeof ref.bench_stage) != 0;
        fail |= ref.bench_stage[1] == 0.0f; /* the bench values arrived */
        fail |= ref.rx.dec.cnt.unknown_id == 0u; /* the signed foreign frames were skipped */
    }
    /* On stderr: the stdout trace (compared MIPS vs host, 261 lines) stays the scenario's. */
    fprintf(stderr, "demux skip: %u bytes, stored %lu frames, bench %lu, %s\n", (unsigned)n,
           (unsigned long)ref.rx.cnt.frames_ok, (unsigned long)ref.bench.frames_ok,
           fail ? "MISMATCH" : "same state as byte-wise");
    return fail;
}

static int check_output_units(void) {
    static wnc_app_t si, out;
    static wnc_tx_t g;
    const wnc_link_cfg_t down = {WNC_APP_SLOT_TICKS, WNC_APP_N_COMMANDS, WNC_APP_REPEATS,
                                 WNC_APP_DOWNLINK_ID, GROUND_SYSID, GROUND_COMPID,
    WNC_APP_DOWNLINK_N_GROUPS, WNC_APP_DOWNLINK_GROUP_LEN};
    float gain[WNC_APP_N_COMMANDS], offset[WNC_APP_N_COMMANDS];
    int fail = 0, live = 0;
    float worst = 0.0f;
    (void)wnc_app_init(&si, 0u);
    (void)wnc_app_init(&out, 0u);
    (void)wnc_tx_init(&g, &down, 0u, 0u);
    for (uint8_t i = 0; i < WNC_APP_N_COMMANDS; i++) {
        gain[i] = 255.0f / (cmd_max[i] - cmd_min[i]);
        offset[i] = 0.5f - cmd_min[i] * gain[i];
    }
    /* Refused: non-positive, NaN or infinite gain, infinite offset; nothing changes. */
    float bad[WNC_APP_N_COMMANDS];
    const float zero = 0.0f;
    const float specials[4] = {0.0f, -1.0f, zero / zero, 1.0f / zero};
    for (unsigned k = 0; k < 4u; k++) {
        memcpy(bad, gain, sizeof bad);
        bad[WNC_APP_N_COMMANDS - 1u] = specials[k];
        fail |= wnc_app_set_output_units(&out, bad, offset) != WNC_E_ARG;
    }
    memcpy(bad, offset, sizeof bad);
    bad[0] = 1.0f / zero;
    fail |= wnc_app_set_output_units(&out, gain, bad) != WNC_E_ARG;
    fail |= memcmp(out.command, si.command, sizeof si.command) != 0; /* still SI safe values */
    fail |= wnc_app_set_output_units(&out, gain, offset) != WNC_OK;
    for (uint32_t k = 0; k < 240u && !fail; k++) {
        uint32_t now = k * SUB_TICKS;
        float u[WNC_APP_N_COMMANDS];
        for (uint8_t i = 0; i < WNC_APP_N_COMMANDS; i++) {
            /* Inside the range with excursions beyond it (saturation), a non-zero curvature. */
            float x = (float)k / 240.0f;
            u[i] = cmd_min[i] + (cmd_max[i] - cmd_min[i]) * (-0.1f + 1.2f * x * x);
        }
        uint8_t frame[WNC_FRAME_MAX_LEN];
        size_t len = 0;
        if (wnc_tx_tick(&g, now, u, frame, sizeof frame, &len) == 1) {
            (void)wnc_app_on_bytes(&si, BSP_RADIO, now, frame, len);
            (void)wnc_app_on_radio_bytes(&out, now, frame, len);
        }
        uint8_t up[WNC_FRAME_MAX_LEN];
        size_t up_len = 0;
        int safe_si = wnc_app_tick(&si, now, up, &up_len);
        int safe_out = wnc_app_tick(&out, now, up, &up_len);
        fail |= safe_si != safe_out;
        live += !safe_si;
        for (uint8_t i = 0; i < WNC_APP_N_COMMANDS; i++) {
            float want = gain[i] * si.command[i] + offset[i];
            float err = out.command[i] - want;
            err = err < 0.0f ? -err : err;
            if (err > worst) worst = err;
            fail |= !(err <= 1e-4f); /* counts: float32 rounding of values up to 255.5 */
        }
    }
    fail |= live < 100;
    fail |= memcmp(&si.rx.cnt, &out.rx.cnt, sizeof si.rx.cnt) != 0;
    /* Absurd samples (1.5e38, far beyond the range but finite) saturate at max in output units
     * too: gain * 1.5e38 is inf for gain > 2.3 (21.25 here), and inf - inf in the
     * interpolation NaN, which would saturate to min. */
    static wnc_app_t big;
    static wnc_tx_t g2;
    int at_max = 0;
    (void)wnc_app_init(&big, 0u);
    (void)wnc_tx_init(&g2, &down, 0u, 0u);
    fail |= wnc_app_set_output_units(&big, gain, offset) != WNC_OK;
    for (uint32_t k = 0; k < 200u; k++) {
        uint32_t now = k * SUB_TICKS;
        float u[WNC_APP_N_COMMANDS];
        for (uint8_t i = 0; i < WNC_APP_N_COMMANDS; i++) u[i] = 1.5e38f;
        uint8_t frame[WNC_FRAME_MAX_LEN];
        size_t len = 0;
        if (wnc_tx_tick(&g2, now, u, frame, sizeof frame, &len) == 1) {
            (void)wnc_app_on_radio_bytes(&big, now, frame, len);
        }
        uint8_t up[WNC_FRAME_MAX_LEN];
        size_t up_len = 0;
        if (!wnc_app_tick(&big, now, up, &up_len)) {
            int all = 1;
            for (uint8_t i = 0; i < WNC_APP_N_COMMANDS; i++) all &= big.command[i] == big.out_max[i];
            at_max += all;
            fail |= !all;
        }
    }
    fail |= at_max < 50;
    fail |= wnc_app_set_output_units(&out, gain, offset) != WNC_E_ARG; /* a tick has run */
    fprintf(stderr, "output units: %d live ticks, worst |error| %g counts, %d ticks at max for "
            "1.5e38 commands, %s\n", live, (double)worst, at_max,
            fail ? "MISMATCH" : "gain * SI + offset");
    return fail;
}

int main(void) {
    static wnc_app_t app;
    if (check_demux_skip()) return 1;
    if (check_output_units()) return 1;
    static wnc_tx_t ground;
    const wnc_link_cfg_t down = {WNC_APP_SLOT_TICKS, WNC_APP_N_COMMANDS, WNC_APP_REPEATS,
                                 WNC_APP_DOWNLINK_ID, GROUND_SYSID, GROUND_COMPID,
    WNC_APP_DOWNLINK_N_GROUPS, WNC_APP_DOWNLINK_GROUP_LEN};
    if (wnc_app_init(&app, T0) != WNC_OK || wnc_tx_init(&ground, &down, T0, 0u) != WNC_OK) {
        printf("init failed\n");
        return 1;
    }
    unsigned frames_down = 0, left_safe = 0, back_to_safe = 0, out_of_range = 0;
    for (uint32_t k = 0; k < N_TICKS; k++) {
        uint32_t now = (uint32_t)(T0 + k * SUB_TICKS);
        /* Ground: a ramp on command 0, a falling ramp on command 1, both inside [min, max]. */
        float u[WNC_APP_N_COMMANDS];
        for (uint8_t i = 0; i < WNC_APP_N_COMMANDS; i++) {
            float span = cmd_max[i] - cmd_min[i];
            float x = (float)(k % 100u) / 100.0f;
            u[i] = cmd_min[i] + span * ((i % 2u) ? 0.9f - 0.8f * x : 0.1f + 0.8f * x);
        }
        uint8_t frame[WNC_FRAME_MAX_LEN];
        size_t len = 0;
        if (k < STOP && wnc_tx_tick(&ground, now, u, frame, sizeof frame, &len) == 1) {
            if (++frames_down % LOSS_EVERY != 0u) {
                (void)wnc_app_on_bytes(&app, BSP_RADIO, now, frame, len);
            }
        }
        /* Bench sensor frame for measured signals 0 and 1 (HIL path), then the ADC path. */
        wnc_bench_frame_t f = {WNC_APP_BENCH_SENSOR_BASE_ID, 8u, {0}};
        wnc_bench_put_f32(f.data, 0.001f * (float)k);
        wnc_bench_put_f32(f.data + 4, -0.5f + 0.003f * (float)k);
        uint8_t bench[WNC_BENCH_MAX_LEN];
        size_t nb = wnc_bench_encode(&f, bench, sizeof bench);
        (void)wnc_app_on_bytes(&app, BSP_BENCH, now, bench, nb);
        float meas0 = app.measured[0], meas1 = app.measured[1];
        float m[WNC_APP_N_MEASURED];
        for (uint8_t i = 0; i < WNC_APP_N_MEASURED; i++) {
            m[i] = wnc_app_scale_adc(i, (uint16_t)((37u * k + 101u * i) % 1024u));
        }
        if (k % 4u == 3u) wnc_app_set_measured(&app, m);

        uint8_t up[WNC_FRAME_MAX_LEN];
        size_t up_len = 0;
        int safe = wnc_app_tick(&app, now, up, &up_len);
        uint8_t report[64];
        size_t nr = wnc_app_bench_report(&app, now, report, sizeof report);
        if (!safe) left_safe = 1;
        if (safe && left_safe && k >= STOP) back_to_safe = 1;
        for (uint8_t i = 0; i < WNC_APP_N_COMMANDS; i++) {
            if (!(app.command[i] >= cmd_min[i] && app.command[i] <= cmd_max[i])) out_of_range = 1;
        }
        printf("%3u t=%08lx safe=%d u=", (unsigned)k, (unsigned long)now, safe);
        for (uint8_t i = 0; i < WNC_APP_N_COMMANDS; i++) printf(" %a", (double)app.command[i]);
        printf(" m01= %a %a up=%u:%08lx rep=%u:%08lx duty=%u\n", (double)meas0, (double)meas1,
               (unsigned)up_len, fnv1a(up, up_len), (unsigned)nr, fnv1a(report, nr),
               (unsigned)wnc_app_pwm_duty(0, app.command[0], 3000u));
    }
    printf("rx released=%lu incomplete=%lu safe_entries=%lu bench_in=%lu\n",
           (unsigned long)app.rx.cnt.released, (unsigned long)app.rx.cnt.incomplete,
           (unsigned long)app.cnt.safe_entries, (unsigned long)app.cnt.bench_in);
    if (!left_safe || !back_to_safe || out_of_range) {
        printf("FAIL left_safe=%u back_to_safe=%u out_of_range=%u\n", left_safe, back_to_safe,
               out_of_range);
        return 1;
    }
    return 0;
}
