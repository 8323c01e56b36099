/*
 * bench_common.h — the benchmark workload shared by the host and AVR benchmarks: the link of the
 * brief (n_s = 6, r_p = 2, T_s = 10 ticks, so T_sub = 5 and C = 70 ticks), driven tick by tick,
 * frames delivered to the receiver 2 ticks after they were sent.
 */
#ifndef WNC_BENCH_COMMON_H
#define WNC_BENCH_COMMON_H

#include "wnc.h"

#define BENCH_N_S 6u
#define BENCH_R_P 2u
#define BENCH_T_S 10u
#define BENCH_CYCLE 70u
#define BENCH_DELAY 2u

static const wnc_link_cfg_t bench_cfg = {BENCH_T_S, BENCH_N_S, BENCH_R_P, 1u, 1u, 1u, 0u, {0u}};

#endif
