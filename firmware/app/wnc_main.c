/* Plant-side firmware main loop (wnc_main.h): moves bytes and values between the board
 * (wnc_bsp.h) and the hardware-free application (wnc_app.h). WNC_APP_HIL=1 builds the
 * board-in-the-loop variant: sensors arrive and actuator values leave over the bench link
 * instead of ADC and PWM. */
#include "wnc_main.h"

#include "wnc_bsp.h"

#ifndef WNC_APP_HIL
#define WNC_APP_HIL 0
#endif

#if WNC_WITH_SIGNING && !defined(WNC_APP_SIGN_KEY)
#error "signing build without a link key: generate wnc_app_config.h with --key (wnc keys new)"
#endif

/* Sub-slot T_s / r_p in ticks: the period of the board's tick interrupt. */
#define SUB_TICKS (WNC_APP_SLOT_TICKS / WNC_APP_REPEATS)

/* Received bytes go to the application in chunks of DRAIN_CHUNK: the board's bsp_read() returns
 * 0 while a tick is due, so a long batch delays the tick work by one chunk at most. */
#define DRAIN_CHUNK 32u

#if defined(__GNUC__)
#define MAIN_NOINLINE __attribute__((noinline))
#else
#define MAIN_NOINLINE
#endif

/* The chunk buffer is static and the decoding out of line (the AVR image is built with
 * -flto): with the decoder inlined into drain() and the buffer on its stack, every drain() saved
 * 18 registers and set up a frame, ~140 cycles a call, though most calls (one per main-loop pass)
 * find no byte (issue 16: -94 cycles a tick on the Uno). The main loop is not re-entrant anyway
 * (one per board; the host board is selected through a global, firmware/host/bsp_host.c). */
static uint8_t drain_buf[DRAIN_CHUNK];

/* Bench frames share the radio UART only in the board-in-the-loop image on a board with one
 * UART (the Uno); otherwise the radio bytes skip the application's demultiplexer. */
static MAIN_NOINLINE void feed(wnc_app_t *app, uint8_t stream, size_t n) {
    const uint8_t radio_only = stream == BSP_RADIO && !(WNC_APP_HIL && bsp_streams_shared());
    if (radio_only) (void)wnc_app_on_radio_bytes(app, bsp_now(), drain_buf, n);
    else (void)wnc_app_on_bytes(app, stream, bsp_now(), drain_buf, n);
}

static void drain(wnc_app_t *app, uint8_t stream) {
    size_t n;
    while ((n = bsp_read(stream, drain_buf, sizeof drain_buf)) > 0) feed(app, stream, n);
}

#if !WNC_APP_HIL
static void read_sensors(wnc_app_t *app) {
    static const uint8_t channel[WNC_APP_N_MEASURED] = WNC_APP_ADC_CHANNELS;
    float v[WNC_APP_N_MEASURED];
    for (uint8_t i = 0; i < WNC_APP_N_MEASURED; i++) {
        v[i] = wnc_app_scale_adc(i, bsp_adc_read(channel[i]));
    }
    wnc_app_set_measured(app, v);
}

/* The commands are reconstructed in PWM counts + 1/2 (wnc_app_set_output_units()): duty =
 * (u - min) * top / (max - min) + 1/2, i.e. gain = top / (max - min), offset = 1/2 - min * gain,
 * so that the tick converts no command (a float multiply and add each, ~250 AVR cycles) and the
 * truncation of the saturated value in [1/2, top + 1/2] is the rounding to the nearest count. */
static int use_pwm_units(wnc_app_t *app) {
    static const float cmd_min[WNC_APP_N_COMMANDS] = WNC_APP_CMD_MIN;
    static const float cmd_max[WNC_APP_N_COMMANDS] = WNC_APP_CMD_MAX;
    float gain[WNC_APP_N_COMMANDS], offset[WNC_APP_N_COMMANDS];
    for (uint8_t i = 0; i < WNC_APP_N_COMMANDS; i++) {
        gain[i] = (float)bsp_pwm_top() / (cmd_max[i] - cmd_min[i]);
        offset[i] = 0.5f - cmd_min[i] * gain[i];
    }
    /* max > min is checked by the node description's generator; a failure here (a range too
     * narrow for float32) is a configuration error like one of wnc_app_init(). */
    return wnc_app_set_output_units(app, gain, offset);
}

static void write_actuators(const wnc_app_t *app) {
    static const uint8_t channel[WNC_APP_N_COMMANDS] = WNC_APP_PWM_CHANNELS;
    const uint16_t top = bsp_pwm_top();
    for (uint8_t i = 0; i < WNC_APP_N_COMMANDS; i++) {
        /* app->command is saturated to [1/2, top + 1/2] (never NaN), so the conversion is
         * defined; the clip guards against rounding at the top. */
        uint16_t d = (uint16_t)app->command[i];
        bsp_pwm_write(channel[i], d > top ? top : d);
    }
}
#endif

WNC_MAIN_LINKAGE int wnc_main_init(wnc_app_t *app) {
    if (!app) return WNC_E_ARG;
    bsp_init(SUB_TICKS);
    int rc = wnc_app_init(app, bsp_now());
    if (rc != WNC_OK) return rc;
#if WNC_WITH_SIGNING
    /* Authenticated commands by default: the key of the node's key file, written into the
     * generated configuration header (ground/protocol/node_config.py, `wnc keys new`). */
    {
        static const uint8_t key[32] = WNC_APP_SIGN_KEY;
        rc = wnc_app_set_signing_key(app, key);
        if (rc != WNC_OK) return rc;
    }
#endif
#if !WNC_APP_HIL
    rc = use_pwm_units(app);
    if (rc != WNC_OK) return rc;
    write_actuators(app); /* safe values from the first instant */
#endif
    return WNC_OK;
}

WNC_MAIN_LINKAGE void wnc_main_poll(wnc_app_t *app) {
    bsp_watchdog_kick();
    /* The tick first: its uplink frame then leaves at a steady delay after the timer
     * interrupt (the receiver's clock lock sees less jitter), received bytes after. */
    if (!bsp_take_tick()) {
        drain(app, BSP_RADIO);
        if (!bsp_streams_shared()) drain(app, BSP_BENCH);
        bsp_idle();
        return;
    }
    bsp_debug_pin(1);
    uint32_t now = bsp_now();
#if !WNC_APP_HIL
    /* The transmitter samples only when a cycle starts (sample-and-hold, thesis step 1):
     * convert the ADC channels just then, not every tick. */
    if (wnc_tx_samples_next(&app->tx)) read_sensors(app);
#endif
    uint8_t frame[WNC_FRAME_MAX_LEN];
    size_t len;
    wnc_app_uplink(app, now, frame, &len);
    if (len > 0u) (void)bsp_write(BSP_RADIO, frame, len);
    (void)wnc_app_downlink(app, now);
#if WNC_APP_HIL
    uint8_t report[64];
    size_t n = wnc_app_bench_report(app, now, report, sizeof report);
    (void)bsp_write(BSP_BENCH, report, n);
#else
    write_actuators(app);
#endif
    bsp_debug_pin(0);
    drain(app, BSP_RADIO);
    if (!bsp_streams_shared()) drain(app, BSP_BENCH);
}
