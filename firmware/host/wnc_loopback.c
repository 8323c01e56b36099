/*
 * wnc_loopback.c — host example of the core's API: one transmitter, one receiver and one
 * reconstructor in a single process, frames passed as bytes with a fixed network delay.
 * Prints, per released cycle, the sample-to-release delay and the DQI reconstruction at the
 * release instant; exits 0 when every release after the lock window is complete and on time.
 * Build: make core-host-lib, then build/host/wnc_loopback [delay_ticks].
 */
#include <stdio.h>
#include <stdlib.h>

#include "wnc.h"

int main(int argc, char **argv)
{
    /* n_s = 3 commands, r_p = 2, T_s = 10 ticks (1 tick = 1 ms: T_s = 10 ms, tau = 0.12 s). */
    const wnc_link_cfg_t cfg = {10u, 3u, 2u, 1u, 1u, 1u, 0u, {0u}};
    const uint32_t delay = (argc > 1) ? (uint32_t)strtoul(argv[1], NULL, 10) : 3u;
    wnc_tx_t tx;
    wnc_rx_t rx;
    wnc_recon_t recon;
    uint8_t frame[WNC_FRAME_MAX_LEN];
    uint8_t in_flight[WNC_FRAME_MAX_LEN];
    size_t len = 0u;
    size_t in_len = 0u;
    uint32_t arrive = 0u;
    uint32_t cycle_ticks = 0u;
    uint32_t tau = 0u;
    uint32_t t;
    int late = 0;
    float sample[3];
    float y[3];
    wnc_rx_out_t out;
    (void)wnc_delay_cycle_ticks(cfg.n_signals, cfg.slot_ticks, &cycle_ticks);
    (void)wnc_delay_tau_ticks(cfg.n_signals, cfg.slot_ticks, WNC_RECON_DQI, &tau);
    if ((wnc_tx_init(&tx, &cfg, 0u, 0u) != WNC_OK) || (wnc_rx_init(&rx, &cfg, 0u) != WNC_OK) ||
        (wnc_recon_init(&recon, cfg.n_signals, cycle_ticks) != WNC_OK)) {
        return 2;
    }
    printf("C = %u ticks, tau(DQI) = %u ticks, network delay %u ticks\n", (unsigned)cycle_ticks,
           (unsigned)tau, (unsigned)delay);
    for (t = 0u; t < 12u * cycle_ticks; ++t) {
        sample[0] = (float)t;
        sample[1] = 2.0f * (float)t;
        sample[2] = -1.0f;
        if (wnc_tx_tick(&tx, t, sample, frame, sizeof frame, &len) == 1) {
            in_len = len; /* one frame in flight at a time: delay < T_sub */
            arrive = t + delay;
            for (size_t i = 0u; i < len; ++i) {
                in_flight[i] = frame[i];
            }
        }
        if ((in_len > 0u) && (t == arrive)) {
            (void)wnc_rx_push_bytes(&rx, t, in_flight, in_len);
            in_len = 0u;
        }
        if (wnc_rx_tick(&rx, t, &out) == 1) {
            /* The cycle was sampled at t = cycle * C (value phi_1 = t). */
            uint32_t sampled = out.cycle * cycle_ticks;
            (void)wnc_recon_push(&recon, out.t_release, out.value);
            if (wnc_recon_eval(&recon, WNC_RECON_DQI, t, y) == 0) {
                printf("cycle %2u: released at %4u, delay %u ticks, DQI phi_1(t) = %6.1f "
                       "(= phi_1 at t - %u)\n",
                       (unsigned)out.cycle, (unsigned)t, (unsigned)(t - sampled), (double)y[0],
                       (unsigned)(t - (uint32_t)y[0]));
            }
            if ((out.cycle > (uint32_t)WNC_RX_LOCK_WINDOW) &&
                (((out.flags & WNC_RX_FLAG_COMPLETE) == 0u) || (t - sampled != cycle_ticks + delay))) {
                late = 1;
            }
        }
    }
    printf("released %u, incomplete %u, frames ok %u\n", (unsigned)rx.cnt.released,
           (unsigned)rx.cnt.incomplete, (unsigned)rx.dec.cnt.frames_ok);
    return late;
}
