/* The co-simulation's side of the host board (emulator/node/emulated.py, built by _build.py):
 * one plant-side node = the firmware's board-in-the-loop main loop (wnc_main.c, WNC_APP_HIL=1)
 * on a host board (firmware/host/bsp_host.c). This file plays the timer interrupt, the radio
 * module and the bench computer: it sets the board's clock, raises the tick, writes radio bytes
 * and bench SENSORS_k frames into the board's UARTs, polls the main loop, and splits what the
 * board transmitted into the uplink frame and the actuator values of the bench report, as the
 * host of a real board does (hil/bench_link.py). Nothing here calls wnc_app_*. */
#include "_host_node.h"

#include <string.h>

#include "wnc_main.h"

void wncn_counters(const wncn_node_t *n, wncn_counters_t *out) {
    const wnc_app_t *app = &n->app;
    out->released = app->rx.cnt.released;
    out->incomplete = app->rx.cnt.incomplete;
    out->no_done = app->rx.cnt.no_done;
    out->frames_ok = app->rx.cnt.frames_ok;
    out->duplicates = app->rx.cnt.duplicates;
    out->late = app->rx.cnt.late;
    out->bad_crc = app->rx.dec.cnt.bad_crc;
    out->tx_frames = app->tx.cnt.frames_sent;
    out->safe_entries = app->cnt.safe_entries;
    out->ticks = app->cnt.ticks;
    out->bad_signature = app->rx.dec.cnt.bad_signature;
    out->signing = app->rx.dec.signing != NULL;
    /* after releasing cycle c the receiver collects cur = c + 1; R_c = (c + 1) C + est + guard */
    out->last_cycle = app->rx.cur - 1u;
    out->last_release_ticks = app->rx.cur * app->rx.cycle_ticks + app->rx.est + app->rx.guard_ticks;
}

int wncn_set_key(wncn_node_t *n, const uint8_t *key) {
    return n ? wnc_app_set_signing_key(&n->app, key) : WNC_E_ARG;
}

int wncn_init(wncn_node_t *n, uint8_t shared_uart, uint32_t now) {
    memset(n, 0, sizeof *n);
    bsp_host_init(&n->board, shared_uart);
    bsp_host_set_now(&n->board, now);
    bsp_host_select(&n->board);
    int rc = wnc_main_init(&n->app);
    if (rc != WNC_OK) return rc;
    /* The co-simulation ticks every T_sub of its own node description: the firmware's tick
     * period must be that (a stale build of the extension would differ). */
    return n->board.sub_ticks == WNC_APP_SLOT_TICKS / WNC_APP_REPEATS ? WNC_OK : WNC_E_CONFIG;
}

/* Bytes arriving on a stream at `now`; one main-loop pass (no tick due) takes them in. */
static void feed(wncn_node_t *n, uint8_t stream, uint32_t now, const uint8_t *bytes, size_t len) {
    bsp_host_select(&n->board);
    bsp_host_set_now(&n->board, now);
    (void)bsp_host_rx_push(&n->board, stream, bytes, len); /* overflow: counted by the board */
    wnc_main_poll(&n->app);
}

void wncn_radio_in(wncn_node_t *n, uint32_t now, const uint8_t *bytes, size_t len) {
    feed(n, BSP_RADIO, now, bytes, len);
}

void wncn_sensors_in(wncn_node_t *n, uint32_t now, const float *values) {
    uint8_t buf[WNC_BENCH_MAX_LEN * ((WNC_APP_N_MEASURED + 1u) / 2u)];
    size_t len = 0;
    wnc_bench_frame_t f;
    for (uint8_t k = 0; 2u * k < WNC_APP_N_MEASURED; k++) {
        f.id = (uint16_t)(WNC_APP_BENCH_SENSOR_BASE_ID + k);
        f.dlc = 0;
        for (uint8_t j = 0; j < 2u && 2u * k + j < WNC_APP_N_MEASURED; j++) {
            wnc_bench_put_f32(f.data + 4u * j, values[2u * k + j]);
            f.dlc = (uint8_t)(f.dlc + 4u);
        }
        len += wnc_bench_encode(&f, buf + len, sizeof buf - len);
    }
    feed(n, BSP_BENCH, now, buf, len);
}

/* Route what the board transmitted on one UART: radio bytes to the frame, bench frames to the
 * actuator values. @return -1 if the radio bytes overflow `frame`, else 0. */
static int split(wncn_node_t *n, uint8_t stream, uint8_t *frame, size_t *frame_len, float *act,
                 uint8_t *got) {
    uint8_t buf[64];
    size_t m;
    int rc = 0;
    while ((m = bsp_host_tx_take(&n->board, stream, buf, sizeof buf)) > 0) {
        for (size_t i = 0; i < m; i++) {
            wnc_bench_frame_t f;
            wnc_route_t r = wnc_demux_push(&n->tx_demux, buf[i]);
            if (r == WNC_ROUTE_RADIO) {
                if (*frame_len < WNC_FRAME_MAX_LEN) frame[(*frame_len)++] = buf[i];
                else rc = -1;
            } else if (r == WNC_ROUTE_BENCH && wnc_bench_dec_push(&n->tx_bench, buf[i], &f)) {
                uint16_t k = (uint16_t)(f.id - WNC_APP_BENCH_ACTUATOR_BASE_ID);
                if (f.id < WNC_APP_BENCH_ACTUATOR_BASE_ID || 2u * k >= WNC_APP_N_COMMANDS) continue;
                for (uint8_t j = 0; j < 2u && 2u * k + j < WNC_APP_N_COMMANDS; j++) {
                    if (f.dlc < 4u * (j + 1u)) continue;
                    act[2u * k + j] = wnc_bench_get_f32(f.data + 4u * j);
                    (*got)++;
                }
            }
        }
    }
    return rc;
}

int wncn_tick(wncn_node_t *n, uint32_t now, uint8_t *frame, size_t *frame_len, float *actuators) {
    bsp_host_select(&n->board);
    bsp_host_set_now(&n->board, now);
    bsp_host_irq_tick(&n->board);
    wnc_main_poll(&n->app);
    *frame_len = 0;
    uint8_t got = 0;
    int rc = split(n, BSP_RADIO, frame, frame_len, actuators, &got);
    if (!n->board.shared && split(n, BSP_BENCH, frame, frame_len, actuators, &got) != 0) rc = -1;
    return rc != 0 ? rc : (int)got;
}
