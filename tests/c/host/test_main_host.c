/*
 * The board main loop (firmware/app/wnc_main.c) on the host board (firmware/host/bsp_host.c).
 *
 * Built twice from this source (mk/firmware.mk, quadrotor node configuration, ASan + UBSan):
 * WNC_APP_HIL=0, the real image's loop (ADC sensors, PWM actuators, two UARTs as on the Mega),
 * and WNC_APP_HIL=1, the board-in-the-loop loop (bench link, one shared UART as on the Uno).
 * A ground transmitter of the core sends a constant command vector into the radio UART with no
 * delay; the test plays the timer, reads what the board transmits and checks, against values
 * computed here from the configuration:
 * - start-up: the tick period asked of the board, the safe values on the outputs at once;
 * - the watchdog is kicked on every pass, the debug pin pulses once per tick, an idle pass sleeps;
 * - uplink: one frame per tick, each slot carrying its sensor value (ADC counts scaled by the
 *   configuration, or the bench value bit for bit), sampled and held at the cycle start (ADC
 *   channels converted only then);
 * - downlink: the outputs leave the safe state and apply the command (PWM duty to the nearest
 *   count, or the bench report's value bit for bit), and go back to the safe values after the
 *   ground falls silent.
 * Prints "N passed, 0 failed" (last line) and exits 0, or names each failed check and exits 1.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "bsp_host.h"
#include "wnc_codec.h"
#include "wnc_main.h"
#include "wnc_tx.h"

#ifndef WNC_APP_HIL
#define WNC_APP_HIL 0
#endif

#define SUB_TICKS (WNC_APP_SLOT_TICKS / WNC_APP_REPEATS)
#define UP_FRAMES_PER_CYCLE ((WNC_APP_N_MEASURED + 1u) * WNC_APP_REPEATS)
#define DOWN_CYCLE_TICKS ((WNC_APP_N_COMMANDS + 1u) * WNC_APP_SLOT_TICKS)

static const float cmd_min[WNC_APP_N_COMMANDS] = WNC_APP_CMD_MIN;
static const float cmd_max[WNC_APP_N_COMMANDS] = WNC_APP_CMD_MAX;
static const float cmd_safe[WNC_APP_N_COMMANDS] = WNC_APP_CMD_SAFE;
#if !WNC_APP_HIL
static const float adc_scale[WNC_APP_N_MEASURED] = WNC_APP_ADC_SCALE;
static const float adc_offset[WNC_APP_N_MEASURED] = WNC_APP_ADC_OFFSET;
static const uint8_t adc_channel[WNC_APP_N_MEASURED] = WNC_APP_ADC_CHANNELS;
static const uint8_t pwm_channel[WNC_APP_N_COMMANDS] = WNC_APP_PWM_CHANNELS;
#endif

static int passed, failed;
#define CHECK(c)                                                                               \
    do {                                                                                       \
        if (c) {                                                                               \
            passed++;                                                                          \
        } else {                                                                               \
            failed++;                                                                          \
            printf("FAIL %s:%d: %s\n", __FILE__, __LINE__, #c);                                \
        }                                                                                      \
    } while (0)

/* The core's internal invariants (WNC_ASSERT, tests/c/wnc_test_config.h) count as failures. */
void wt_assert_failed(int line) {
    failed++;
    printf("FAIL core invariant at line %d\n", line);
}

static bsp_host_t board;
static wnc_app_t app;
static wnc_tx_t ground;
static wnc_dec_t up_dec;
static wnc_demux_t tx_demux;
static wnc_bench_dec_t report_dec;

/* What the board sent during one tick. */
typedef struct sent {
    unsigned up_frames;                 /* complete uplink frames */
    wnc_frame_t up;                     /* the last one */
    unsigned reports;                   /* bench ACTUATORS frames (HIL) */
    float act[WNC_APP_N_COMMANDS];      /* their values (HIL) */
    int status_safe;                    /* safe bit of the STATUS frame (HIL), -1: none */
} sent_t;

static void collect(uint8_t stream, sent_t *s) {
    uint8_t buf[64];
    size_t m;
    while ((m = bsp_host_tx_take(&board, stream, buf, sizeof buf)) > 0) {
        for (size_t i = 0; i < m; i++) {
            wnc_route_t r = wnc_demux_push(&tx_demux, buf[i]);
            wnc_frame_t f;
            wnc_bench_frame_t b;
            if (r == WNC_ROUTE_RADIO && wnc_dec_push(&up_dec, buf[i], &f) == 1) {
                s->up_frames++;
                s->up = f;
            } else if (r == WNC_ROUTE_BENCH && wnc_bench_dec_push(&report_dec, buf[i], &b)) {
                if (b.id == WNC_APP_BENCH_STATUS_ID) {
                    s->status_safe = b.data[1] & 1u;
                } else if (b.id >= WNC_APP_BENCH_ACTUATOR_BASE_ID) {
                    unsigned k = b.id - WNC_APP_BENCH_ACTUATOR_BASE_ID;
                    for (unsigned j = 0; j < 2u && 2u * k + j < WNC_APP_N_COMMANDS; j++) {
                        s->act[2u * k + j] = wnc_bench_get_f32(b.data + 4u * j);
                    }
                    s->reports++;
                }
            }
        }
    }
}

/* The ground's frame due at `now` (if any) into the radio UART, then the tick at `now`. */
static sent_t tick(uint32_t now, const float *u, int ground_on) {
    sent_t s;
    memset(&s, 0, sizeof s);
    s.status_safe = -1;
    if (ground_on) {
        uint8_t frame[WNC_FRAME_MAX_LEN];
        size_t len = 0;
        if (wnc_tx_tick(&ground, now, u, frame, sizeof frame, &len) == 1) {
            CHECK(bsp_host_rx_push(&board, BSP_RADIO, frame, len) == len);
            bsp_host_set_now(&board, now);
            wnc_main_poll(&app); /* no tick due: the loop takes the bytes in */
        }
    }
    bsp_host_set_now(&board, now);
    bsp_host_irq_tick(&board);
    wnc_main_poll(&app);
    collect(BSP_RADIO, &s);
    if (!board.shared) collect(BSP_BENCH, &s);
    return s;
}

/* Sensor values for cycle `c`, and how the board gets them. */
static float sensor_value(unsigned i, unsigned c) {
#if WNC_APP_HIL
    return 0.1f * (float)(i + 1u) - 0.37f * (float)c; /* any float32 crosses the bench link */
#else
    return adc_offset[i] + adc_scale[i] * (float)(100u + 50u * i + 7u * c); /* ADC counts */
#endif
}

static void give_sensors(unsigned c, uint32_t now) {
#if WNC_APP_HIL
    uint8_t buf[WNC_BENCH_MAX_LEN * ((WNC_APP_N_MEASURED + 1u) / 2u)];
    size_t len = 0;
    for (unsigned k = 0; 2u * k < WNC_APP_N_MEASURED; k++) {
        wnc_bench_frame_t f = {(uint16_t)(WNC_APP_BENCH_SENSOR_BASE_ID + k), 0u, {0}};
        for (unsigned j = 0; j < 2u && 2u * k + j < WNC_APP_N_MEASURED; j++) {
            wnc_bench_put_f32(f.data + 4u * j, sensor_value(2u * k + j, c));
            f.dlc = (uint8_t)(f.dlc + 4u);
        }
        len += wnc_bench_encode(&f, buf + len, sizeof buf - len);
    }
    CHECK(bsp_host_rx_push(&board, BSP_BENCH, buf, len) == len);
    bsp_host_set_now(&board, now);
    wnc_main_poll(&app);
#else
    (void)now;
    for (unsigned i = 0; i < WNC_APP_N_MEASURED; i++) {
        bsp_host_set_adc(&board, adc_channel[i], (uint16_t)(100u + 50u * i + 7u * c));
    }
#endif
}

/* Does output i hold `u` (SI)? PWM: the nearest count of the linear map (computed in double).
 * Bench: the float32 value itself. */
static int output_is(const sent_t *s, unsigned i, float u) {
#if WNC_APP_HIL
    return s->reports > 0u && s->act[i] == u;
#else
    (void)s;
    double d = floor((double)(u - cmd_min[i]) * BSP_HOST_PWM_TOP / (double)(cmd_max[i] - cmd_min[i]) + 0.5);
    return bsp_host_pwm(&board, pwm_channel[i]) == (uint16_t)d;
#endif
}

int main(void) {
    const wnc_link_cfg_t down = {WNC_APP_SLOT_TICKS, WNC_APP_N_COMMANDS, WNC_APP_REPEATS,
                                 WNC_APP_DOWNLINK_ID, 255u, 190u,
    WNC_APP_DOWNLINK_N_GROUPS, WNC_APP_DOWNLINK_GROUP_LEN};
    float u[WNC_APP_N_COMMANDS];
    for (unsigned i = 0; i < WNC_APP_N_COMMANDS; i++) {
        u[i] = cmd_min[i] + (0.25f + 0.125f * (float)i) * (cmd_max[i] - cmd_min[i]);
    }
    bsp_host_init(&board, WNC_APP_HIL ? 1u : 0u);
    bsp_host_select(&board);
    wnc_dec_init(&up_dec);
    wnc_bench_dec_init(&report_dec);
    CHECK(wnc_main_init(NULL) == WNC_E_ARG);
    CHECK(wnc_main_init(&app) == WNC_OK);
    CHECK(board.inits == 1u && board.sub_ticks == SUB_TICKS);
    CHECK(wnc_tx_init(&ground, &down, 0u, 0u) == WNC_OK);
#if !WNC_APP_HIL
    for (unsigned i = 0; i < WNC_APP_N_COMMANDS; i++) CHECK(output_is(NULL, i, cmd_safe[i]));
#endif

    /* An idle pass: watchdog, sleep, nothing sent. */
    wnc_main_poll(&app);
    CHECK(board.kicks == 1u && board.idles == 1u && board.ticks_taken == 0u);
    CHECK(board.tx[0].len == 0u && board.tx[1].len == 0u);

    /* Uplink, ground silent: three cycles, new sensor values in the middle of each. */
    uint32_t now = 0;
    unsigned ticks = 0, bad_slot = 0, bad_count = 0, bad_safe = 0;
    give_sensors(0u, now);
    for (unsigned c = 0; c < 3u; c++) {
        for (unsigned k = 0; k < UP_FRAMES_PER_CYCLE; k++, ticks++, now += SUB_TICKS) {
            if (k == 3u) { /* the held values stay those of the cycle start */
                give_sensors(c + 1u, now);
            }
            sent_t s = tick(now, u, 0);
            bad_count += s.up_frames != 1u;
            if (s.up.kind == WNC_FRAME_SLOT) bad_slot += s.up.value[0] != sensor_value(s.up.slot, c);
            for (unsigned i = 0; i < WNC_APP_N_COMMANDS; i++) bad_safe += !output_is(&s, i, cmd_safe[i]);
            bad_safe += WNC_APP_HIL && s.status_safe != 1;
        }
    }
    CHECK(bad_count == 0u);
    CHECK(bad_slot == 0u);
    CHECK(bad_safe == 0u);
#if !WNC_APP_HIL
    CHECK(board.adc_reads == 3u * WNC_APP_N_MEASURED); /* at the three cycle starts only */
#endif

    /* Downlink: the ground sends u; the outputs must apply it, then fall back to safe. */
    unsigned applied_at = 0, safe_again_at = 0;
    const unsigned on_ticks = 40u * (DOWN_CYCLE_TICKS / SUB_TICKS);
    for (unsigned k = 0; k < 2u * on_ticks; k++, ticks++, now += SUB_TICKS) {
        const int on = k < on_ticks;
        sent_t s = tick(now, u, on);
        int all_u = 1, all_safe = 1;
        for (unsigned i = 0; i < WNC_APP_N_COMMANDS; i++) {
            all_u &= output_is(&s, i, u[i]);
            all_safe &= output_is(&s, i, cmd_safe[i]);
        }
        if (on && all_u && !applied_at) applied_at = k + 1u;
        if (!on && all_safe && !safe_again_at) safe_again_at = k + 1u;
    }
    printf("downlink: command applied after %u ticks, safe again %u ticks after the ground "
           "stopped; %lu cycles released\n",
           applied_at, safe_again_at ? safe_again_at - on_ticks : 0u,
           (unsigned long)app.rx.cnt.released);
    CHECK(applied_at > 0u && applied_at < on_ticks / 2u);
    CHECK(app.cnt.safe_entries == 1u); /* entered safe once: when the ground fell silent */
    CHECK(safe_again_at > on_ticks);
    CHECK(safe_again_at - on_ticks <= (WNC_APP_SAFE_AFTER_CYCLES + 3u) * (DOWN_CYCLE_TICKS / SUB_TICKS));

    /* The loop's own bookkeeping on the board. */
    CHECK(board.ticks_taken == ticks && board.debug_pulses == ticks && board.debug_level == 0u);
    CHECK(board.kicks == board.idles + ticks); /* every pass kicks; the tick-less ones sleep */
    CHECK(board.cnt.rx_overflow == 0u && board.cnt.tx_overflow == 0u);

    printf("%s (WNC_APP_HIL=%d): %d passed, %d failed\n", __FILE__, WNC_APP_HIL, passed, failed);
    printf("%d passed, %d failed\n", passed, failed);
    return failed ? 1 : 0;
}
