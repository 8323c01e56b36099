/**
 * @file wnc_delay.h
 * @brief Cycle length and end-to-end delay of one direction of a WNC link.
 *
 * Thesis 3.2.8: a cycle of n_s values lasts (n_s + 1) * T_s (n_s value slots and one
 * loop-completion slot); the receiver releases the vector one cycle after it was sampled. With
 * slot groups (several signals per frame, wnc_link_cfg_t.n_groups) a cycle has n_g value slots
 * and lasts (n_g + 1) * T_s: every formula below holds with n_g in place of n_s, and the
 * functions take the number of value slots (n_g; n_s in the thesis layout).
 * Thesis 3.2.9: delayed quadratic interpolation adds two sampling periods T, and the sampling period
 * of the released vectors is the cycle length. Hence, per direction,
 *
 *     tau = (n_g + 1) * T_s + extra(mode),  extra(DQI) = 2 (n_g + 1) T_s  ->  tau = 3 (n_g + 1) T_s,
 *
 * with extra(LIN_DELAYED) = (n_g + 1) T_s, extra(ZOH) = extra(FOH) = 0. With T_s = 10 ms and one
 * signal per slot this gives 0.12 s for 3 commands and 0.21 s for 6 measurements (thesis ch. 4
 * and 6); 6 measurements in one group at T_s = 35 ms give 0.21 s too.
 *
 * The receiver adds a documented constant on top of this (its guard time plus the floor of the
 * network delay, see wnc_rx.h); it is not part of tau here because it depends on the deployment.
 */
#ifndef WNC_DELAY_H
#define WNC_DELAY_H

#include "wnc_common.h"

#ifdef __cplusplus
extern "C" {
#endif

/**
 * Cycle length (n_g + 1) * T_s in ticks.
 * @param n_signals number of value slots n_g (= n_s in the thesis layout), 1..WNC_MAX_SIGNALS.
 * @param slot_ticks T_s in ticks, > 0.
 * @param[out] cycle_ticks result (not written on error).
 * @return WNC_OK; WNC_E_ARG if cycle_ticks is NULL, n_signals out of range or slot_ticks == 0;
 *         WNC_E_RANGE if the result exceeds 2^31 - 1.
 * Cost: constant. Re-entrant.
 */
int wnc_delay_cycle_ticks(uint8_t n_signals, uint32_t slot_ticks, uint32_t *cycle_ticks);

/**
 * Per-direction delay tau in ticks: (1 + k(mode)) * (n_g + 1) * T_s with k = 2 for DQI, 1 for
 * LIN_DELAYED, 0 for ZOH and FOH.
 * @return as wnc_delay_cycle_ticks(); WNC_E_ARG also for an unknown mode.
 * Cost: constant. Re-entrant.
 */
int wnc_delay_tau_ticks(uint8_t n_signals, uint32_t slot_ticks, wnc_recon_mode_t mode,
                        uint32_t *tau_ticks);

/**
 * Per-direction delay tau in seconds, same formula as wnc_delay_tau_ticks() with T_s in seconds.
 * This is the function behind `wnc protocol delay`.
 * @param n_signals number of value slots n_g (= n_s in the thesis layout), 1..WNC_MAX_SIGNALS.
 * @param slot_s T_s in seconds, finite and > 0.
 * @param mode reconstruction mode.
 * @param[out] tau_s result in seconds (not written on error).
 * @return WNC_OK; WNC_E_ARG on NULL, n_signals out of range, slot_s not > 0 (or NaN) or
 *         unknown mode.
 * Cost: constant (one multiplication). Re-entrant. Note: `double` is 32-bit on AVR.
 */
int wnc_delay_tau_s(uint8_t n_signals, double slot_s, wnc_recon_mode_t mode, double *tau_s);

#ifdef __cplusplus
}
#endif

#endif /* WNC_DELAY_H */
