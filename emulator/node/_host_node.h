/* The co-simulation's side of the host board, one plant-side node (see _host_node.c).
 * Sizes come from the plant's generated wnc_app_config.h (one extension per plant). */
#ifndef WNC_HOST_NODE_H
#define WNC_HOST_NODE_H

#include <stddef.h>
#include <stdint.h>

#include "bsp_host.h"
#include "wnc_app.h"

/** One node: the firmware's state and its board (caller-owned; wncn_init()). */
typedef struct wncn_node {
    wnc_app_t app;           /**< the firmware application (read-only here) */
    bsp_host_t board;        /**< its host board */
    wnc_demux_t tx_demux;    /**< splits what the board sends into radio and bench frames */
    wnc_bench_dec_t tx_bench; /**< decodes the bench report */
} wncn_node_t;

/** Node counters copied out of the application (receiver, decoder, transmitter, app). */
typedef struct wncn_counters {
    uint32_t released, incomplete, no_done, frames_ok, duplicates, late, bad_crc;
    uint32_t tx_frames, safe_entries, ticks;
    uint32_t bad_signature; /* command frames refused by the signature/replay check */
    uint32_t signing;       /* 1 while signed commands are required (wncn_set_key) */
    /* the command receiver's last release: cycle and scheduled instant R_c (ticks, wnc_rx.h) */
    uint32_t last_cycle, last_release_ticks;
} wncn_counters_t;

/**
 * Power the board up at `now` ticks and run the firmware's start-up (wnc_main_init()).
 * @param shared_uart 1: radio and bench bytes share one UART (as on the Uno), 0: two UARTs.
 * @return WNC_OK; the error of wnc_main_init(); WNC_E_CONFIG if the firmware asked for a tick
 *         period other than T_s / r_p of its configuration.
 */
int wncn_init(wncn_node_t *n, uint8_t shared_uart, uint32_t now);

/**
 * Require commands signed with `key` (32 bytes, copied; the replay state starts empty), or, with
 * NULL, accept unsigned commands (signing off). Start-up sets the key of the generated header.
 * @return WNC_OK; WNC_E_ARG if n is NULL.
 */
int wncn_set_key(wncn_node_t *n, const uint8_t *key);

/** Radio bytes received at `now` (any chunking), taken in by one main-loop pass. */
void wncn_radio_in(wncn_node_t *n, uint32_t now, const uint8_t *bytes, size_t len);

/** Sensor values (SI, WNC_APP_N_MEASURED) sent by the bench at `now` as SENSORS_k frames. */
void wncn_sensors_in(wncn_node_t *n, uint32_t now, const float *values);

/**
 * The tick interrupt at `now`: one main-loop pass, then what the board transmitted.
 * @param[out] frame, frame_len the uplink frame (frame_len 0: none); frame holds
 *             WNC_FRAME_MAX_LEN bytes.
 * @param[out] actuators the values of the tick's bench report (WNC_APP_N_COMMANDS floats).
 * @return the number of actuator values the report carried (WNC_APP_N_COMMANDS), or -1 if
 *         the board sent more radio bytes than one frame.
 */
int wncn_tick(wncn_node_t *n, uint32_t now, uint8_t *frame, size_t *frame_len, float *actuators);

/** Copy the node's counters. */
void wncn_counters(const wncn_node_t *n, wncn_counters_t *out);

#endif /* WNC_HOST_NODE_H */
