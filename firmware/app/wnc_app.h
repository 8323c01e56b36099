/**
 * @file wnc_app.h
 * @brief Plant-side application: measured signals up (core transmitter), commands down (core
 *        receiver + delayed quadratic reconstruction), safe state, bench link. Hardware-free:
 *        main.c moves bytes and values between this and the board (wnc_bsp.h).
 *
 * Timing: wnc_app_tick() runs every T_sub = T_s / r_p (the board's periodic interrupt). Each
 * tick it (1) lets the transmitter emit the due frame of the measured vector (sampled and held at
 * the cycle start), (2) releases a received command vector if its instant has come and pushes it
 * into the reconstructor, (3) evaluates the commands at `now` (delayed quadratic interpolation)
 * and returns the actuator values.
 *
 * Safe state: the outputs take the configured safe values at start-up and whenever the last
 * complete command cycle is older than WNC_APP_SAFE_AFTER_CYCLES downlink cycles (a released but
 * incomplete cycle does not count as complete). They leave it after three consecutive complete
 * cycles, so the quadratic reconstruction runs on fresh samples only. A complete cycle with a
 * non-finite command value (NaN, +-inf) is a fault: it is counted (cnt.bad_commands), not
 * reconstructed, and treated as an incomplete cycle, so the outputs take the safe values at its
 * release and leave them only after three consecutive good cycles (firmware/app/README.md).
 *
 * Sizes come from the generated wnc_app_config.h (WNC_APP_N_MEASURED, WNC_APP_N_COMMANDS, ...).
 * No heap, no globals; one wnc_app_t per node. Not re-entrant for the same wnc_app_t.
 */
#ifndef WNC_APP_H
#define WNC_APP_H

#include <stdint.h>

#include "wnc_app_config.h"
#include "wnc_bench.h"
#include "wnc_recon.h"
#include "wnc_rx.h"
#include "wnc_tx.h"

#ifdef __cplusplus
extern "C" {
#endif

WNC_STATIC_ASSERT(WNC_APP_N_MEASURED <= WNC_MAX_SIGNALS, measured_fit_core);
WNC_STATIC_ASSERT(WNC_APP_N_COMMANDS <= WNC_MAX_SIGNALS, commands_fit_core);
WNC_STATIC_ASSERT(WNC_APP_SLOT_TICKS % WNC_APP_REPEATS == 0u, slot_divisible);

/** Application counters (never decremented). */
typedef struct wnc_app_counters {
    uint32_t ticks;        /**< wnc_app_tick() calls */
    uint32_t safe_entries; /**< transitions into the safe state */
    uint32_t bench_in;     /**< whole sensor vectors received over the bench link */
    uint32_t bad_commands; /**< complete command cycles refused for a non-finite value */
    uint32_t recon_steps;  /**< ticks whose commands were stepped from the previous tick's
                                instead of evaluated (wnc_app_downlink()) */
} wnc_app_counters_t;

/** Application state (caller-owned). */
typedef struct wnc_app {
    wnc_tx_t tx;                         /**< uplink: measured signals */
    wnc_rx_t rx;                         /**< downlink: commands */
    wnc_recon_t recon;                   /**< command reconstruction */
    wnc_bench_dec_t bench;               /**< bench frames (HIL) */
    wnc_demux_t demux[2];                /**< per input stream (radio, bench) */
    wnc_app_counters_t cnt;              /**< counters */
    uint32_t t_last_complete;            /**< release instant of the last complete cycle */
    uint8_t have_complete;               /**< 1 once a complete cycle was released */
    uint8_t fresh;                       /**< consecutive complete cycles (saturating) */
    uint8_t safe;                        /**< 1 while outputs are the safe values */
    float measured[WNC_APP_N_MEASURED];  /**< latest sensor values (SI) */
    float bench_stage[WNC_APP_N_MEASURED]; /**< sensor vector being received (bench link) */
    float command[WNC_APP_N_COMMANDS];   /**< latest actuator values (output units, saturated) */
    /* Output units (wnc_app_set_output_units()): out = gain * u + offset of the SI command u. */
    float out_gain[WNC_APP_N_COMMANDS];   /**< output units per SI unit (> 0) */
    float out_offset[WNC_APP_N_COMMANDS]; /**< output value of u = 0 */
    float out_min[WNC_APP_N_COMMANDS];    /**< saturation limits and safe values, output units */
    float out_max[WNC_APP_N_COMMANDS];
    float out_safe[WNC_APP_N_COMMANDS];
    /* Released samples are clipped to [sample_lo, sample_hi] (SI, set at init; wnc_app.c). */
    float sample_lo[WNC_APP_N_COMMANDS];
    float sample_hi[WNC_APP_N_COMMANDS];
    /* The reconstruction stepped by forward differences from tick to tick (wnc_app.c): the
     * delayed quadratic is a polynomial of degree 2 in t, so over a step of one tick its value
     * moves by step_d1, which itself moves by the constant step_d2. */
    float step_u[WNC_APP_N_COMMANDS];  /**< unsaturated commands at t_step (output units) */
    float step_d1[WNC_APP_N_COMMANDS]; /**< their change over the next tick */
    float step_d2[WNC_APP_N_COMMANDS]; /**< change of step_d1 per tick */
    float step_h;                      /**< one tick T_s / r_p in the reconstruction's local time
                                            s (T_s / r_p over the downlink cycle) */
    float step_2h;                     /**< 2 step_h, constants of step_start() (wnc_app.c) */
    float step_hh3;                    /**< step_h (step_h - 3) */
    float step_e;                      /**< 2 step_h^2 */
    uint32_t t_step;                   /**< instant of step_u */
    uint8_t step_ok;                   /**< 1: step_u, step_d1, step_d2 hold for t_step */
#if WNC_WITH_SIGNING
    /* Authenticated commands (wnc_app_set_signing_key()): the downlink decoder's key and replay
     * state (per stream, firmware/core/wnc_codec.h). */
    uint8_t key[32];                      /**< MAVLink 2 signing secret (copy) */
    wnc_signing_t sign;                   /**< replay state; sign.secret_key points to key */
#endif
} wnc_app_t;

/**
 * Initialise. @param now current instant (ticks); the first uplink cycle starts at `now`.
 * @return WNC_OK, or a core error code if the generated configuration is invalid.
 */
int wnc_app_init(wnc_app_t *app, uint32_t now);

#if WNC_WITH_SIGNING
/**
 * Require MAVLink 2 signed command frames (authenticated downlink): from now on the downlink
 * decoder accepts a command frame only if it is signed with `key` and its timestamp is newer than
 * the last accepted one of its stream; unsigned, forged and replayed frames are rejected and
 * counted (app->rx.dec.cnt.bad_signature) and never reach the receiver. The replay state starts
 * empty: after a reboot, recorded frames are accepted again in timestamp order until the first
 * genuine (newer) one arrives (firmware/app/README.md, "What signing does not protect").
 * @param key 32-byte secret (copied), or NULL: accept unsigned commands again (signing off).
 * @return WNC_OK; WNC_E_ARG if app is NULL.
 * Cost: constant. Only with WNC_WITH_SIGNING (the Uno build has no signing code).
 */
int wnc_app_set_signing_key(wnc_app_t *app, const uint8_t *key);
#endif

/**
 * Choose the units the commands are reconstructed, saturated and held in (app->command):
 * out = gain[i] * u + offset[i] of the SI command u, e.g. PWM counts, so that the tick converts
 * nothing per command (the released vectors are converted once per cycle; the reconstruction is
 * linear, so reconstructing converted samples gives the converted reconstruction). Saturation
 * limits and safe values are converted with the same map (gain > 0 keeps their order). After
 * wnc_app_init() the units are SI (gain 1, offset 0).
 * @pre app initialised, no tick run yet (cnt.ticks == 0): the history is in the old units.
 * @return WNC_OK; WNC_E_ARG if a pointer is NULL, a tick has run, a gain is not a finite
 *         positive number, an offset not finite, or a converted limit overflows to inf (nothing
 *         changed).
 */
int wnc_app_set_output_units(wnc_app_t *app, const float gain[WNC_APP_N_COMMANDS],
                             const float offset[WNC_APP_N_COMMANDS]);

/**
 * Feed bytes received at `now` from a radio UART that carries only radio frames (no bench
 * frames): straight to the core receiver, without the demultiplexer of wnc_app_on_bytes().
 * @return number of command frames stored by the receiver (0 if app or bytes is NULL).
 */
int wnc_app_on_radio_bytes(wnc_app_t *app, uint32_t now, const uint8_t *bytes, size_t n);

/**
 * Feed bytes received at `now` on input stream `stream` (BSP_RADIO or BSP_BENCH; on a shared UART
 * pass BSP_RADIO: the demultiplexer routes bench frames anyway). Bench sensor frames update
 * app->measured. @return number of command frames stored by the receiver.
 */
int wnc_app_on_bytes(wnc_app_t *app, uint8_t stream, uint32_t now, const uint8_t *bytes, size_t n);

/** Set the sensor values (SI) from the board's ADC path. */
void wnc_app_set_measured(wnc_app_t *app, const float *values);

/** Sensor value from a raw ADC reading of measured signal `i` (config scaling). */
float wnc_app_scale_adc(uint8_t i, uint16_t counts);

/** PWM duty for command `i` with value `u` (saturated to [min, max]), full scale `top`. */
uint16_t wnc_app_pwm_duty(uint8_t i, float u, uint16_t top);

/**
 * The periodic work (see file comment): wnc_app_uplink() then wnc_app_downlink().
 * @param[out] frame, frame_len the uplink frame to transmit (frame_len 0: none); frame holds
 *             at least WNC_FRAME_MAX_LEN bytes.
 * @return 1 if the outputs are in the safe state, 0 otherwise; app->command holds the values.
 */
int wnc_app_tick(wnc_app_t *app, uint32_t now, uint8_t *frame, size_t *frame_len);

/**
 * First half of the tick: the uplink frame due at `now` (frame_len 0: none). A board sends it
 * before doing the second half, so that the frame leaves at a steady delay after the timer
 * interrupt (less jitter for the ground receiver's clock lock). Cost: constant.
 */
void wnc_app_uplink(wnc_app_t *app, uint32_t now, uint8_t *frame, size_t *frame_len);

/**
 * Second half of the tick: release a command vector if due, reconstruct, saturate, safe state.
 * The reconstruction is evaluated (wnc_recon_eval()) at a release and whenever `now` is not one
 * tick T_s / r_p after the previous call; otherwise it is stepped from the previous tick's value
 * by forward differences (two float additions per command instead of two multiplies, two
 * additions and the local time's conversion; the values agree with the evaluation to float
 * rounding, tests/c/test_app_step.c).
 * @return 1 if the outputs are in the safe state, 0 otherwise; app->command holds the values
 *         (output units, see wnc_app_set_output_units()).
 * Cost: O(n_c + WNC_RX_LOCK_WINDOW).
 */
int wnc_app_downlink(wnc_app_t *app, uint32_t now);

/**
 * Bench frames reporting the actuator values and the status (HIL mode), encoded for a UART.
 * The STATUS frame carries the low byte of the receiver's release counter, the safe flag and
 * whether a complete cycle was ever received (bits 0 and 1 of byte 1), the incomplete-cycle
 * count (16 bits) and `now`, the tick instant the values were computed at, so that the host
 * stamps them exactly whatever the UART queueing (layout: the generated DBC).
 * @return bytes written to buf (0 if cap is too small: nothing written).
 */
size_t wnc_app_bench_report(const wnc_app_t *app, uint32_t now, uint8_t *buf, size_t cap);

#ifdef __cplusplus
}
#endif
#endif /* WNC_APP_H */
