/*
 * fuzz_oracle.h — the second copy of the application and the core that a harness runs its
 * reference side on (tests/fuzz/oracle_obj.sh: the same sources and sanitizers, no coverage
 * instrumentation, every global symbol prefixed fzo_). Same types and contracts as the
 * functions of wnc_app.h, wnc_bench.h and wnc_rx.h they copy; state built by one copy may be
 * passed to the other (the structs are the same), but fuzz_app.c keeps each node on one copy.
 */
#ifndef WNC_FUZZ_ORACLE_H
#define WNC_FUZZ_ORACLE_H

#include "wnc_app.h"

int fzo_wnc_app_init(wnc_app_t *app, uint32_t now);
int fzo_wnc_app_set_output_units(wnc_app_t *app, const float gain[WNC_APP_N_COMMANDS],
                                 const float offset[WNC_APP_N_COMMANDS]);
int fzo_wnc_app_on_radio_bytes(wnc_app_t *app, uint32_t now, const uint8_t *bytes, size_t n);
int fzo_wnc_app_on_bytes(wnc_app_t *app, uint8_t stream, uint32_t now, const uint8_t *bytes,
                         size_t n);
void fzo_wnc_app_set_measured(wnc_app_t *app, const float *values);
int fzo_wnc_app_tick(wnc_app_t *app, uint32_t now, uint8_t *frame, size_t *frame_len);
void fzo_wnc_bench_dec_init(wnc_bench_dec_t *d);
int fzo_wnc_bench_dec_push(wnc_bench_dec_t *d, uint8_t byte, wnc_bench_frame_t *out);
int fzo_wnc_rx_init(wnc_rx_t *rx, const wnc_link_cfg_t *cfg, uint32_t guard_ticks);
int fzo_wnc_rx_push_bytes(wnc_rx_t *rx, uint32_t now, const uint8_t *bytes, size_t n);
int fzo_wnc_rx_tick(wnc_rx_t *rx, uint32_t now, wnc_rx_out_t *out);

#endif /* WNC_FUZZ_ORACLE_H */
