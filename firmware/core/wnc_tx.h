/**
 * @file wnc_tx.h
 * @brief Transmitter of the synchronised transmission scheme (thesis 3.2.8, steps 1-8).
 *
 * Schedule (all in the transmitter's ticks, C = (n_g + 1) * T_s, T_sub = T_s / r_p, n_g the
 * number of slot groups, n_g = n_s in the thesis layout of one signal per slot):
 * - cycle c starts at t0_c = t0 + c * C (wrap-safe modulo 2^32); at its first tick call the n_s
 *   values are read from the caller's `sample` array and held for the whole cycle (steps 1, 7);
 * - in slot i = 0..n_g-1 (time t0_c + i*T_s .. t0_c + (i+1)*T_s) group i is sent r_p times,
 *   copy j at t0_c + i*T_s + j*T_sub (steps 2-5): a group of one signal as WNC_SLOT (the thesis
 *   frame), a larger group as one WNC_GROUP frame with all its values;
 * - in slot n_g (the "(n_g+1)-th" slot) the loop-completion frame WNC_DONE is sent r_p times
 *   (step 6); the next cycle starts at t0_c + C (steps 7-8).
 * Frame k of the cycle (k = slot * r_p + repeat) is due at t0_c + k * T_sub; `slot` and `rep`
 * of wnc_tx_t name the frame due next.
 *
 * Driving: call wnc_tx_tick() at least once per T_sub (typically every tick). Each call emits at
 * most one frame: the latest due one. If the caller fell behind by more than one T_sub, the
 * overdue older frames are skipped (counted in `skipped`), so that a frame is never sent outside
 * its own sub-slot by more than the caller's calling jitter.
 */
#ifndef WNC_TX_H
#define WNC_TX_H

#include "wnc_codec.h"
#include "wnc_common.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Transmitter counters; never decremented (saturating). */
typedef struct wnc_tx_counters {
    uint32_t frames_sent; /**< frames written by wnc_tx_tick() */
    uint32_t skipped;     /**< due frames skipped because the caller fell behind */
    uint32_t cycles;      /**< cycles started (samples taken) */
    uint32_t no_space;    /**< calls that returned WNC_E_NOSPACE (frame kept pending) */
} wnc_tx_counters_t;

/** Transmitter state; caller-owned, initialise with wnc_tx_init(). Fields read-only. */
typedef struct wnc_tx {
    wnc_link_cfg_t cfg;         /**< copy of the link configuration */
    wnc_tx_counters_t cnt;      /**< counters */
    uint32_t sub_ticks;         /**< T_sub = T_s / r_p */
    uint32_t cycle;             /**< cycle counter of the frame due next */
    uint32_t t_next;            /**< instant (ticks) at which frame `k` of `cycle` is due */
    uint32_t t_cycle_start;     /**< start instant of the cycle whose values are held */
    uint32_t held_cycle;        /**< cycle number whose values are held */
    uint16_t k;                 /**< index of the frame due next in its cycle, slot * r_p + rep
                                     (0: the next frame starts a cycle and takes the sample) */
    uint8_t slot;               /**< slot of the frame due next, 0..n_g (n_g = completion) */
    uint8_t rep;                /**< repeat of the frame due next, 0..r_p-1 */
    uint8_t seq;                /**< MAVLink sequence number of the next frame */
    uint8_t have_held;          /**< 1 once a sample has been taken */
    float held[WNC_MAX_SIGNALS]; /**< values sampled and held at the cycle start */
#if WNC_WITH_SIGNING
    wnc_signing_t *signing;     /**< NULL: unsigned frames */
#endif
} wnc_tx_t;

/**
 * Initialise a transmitter.
 * @param tx state to initialise (caller-owned).
 * @param cfg link configuration (copied).
 * @param t0 start instant (ticks) of the first cycle.
 * @param first_cycle cycle counter of the first cycle (usually 0).
 * @return WNC_OK; WNC_E_ARG on NULL; wnc_link_cfg_check() errors (tx left unusable).
 * Cost: constant. Re-entrant for distinct tx.
 */
int wnc_tx_init(wnc_tx_t *tx, const wnc_link_cfg_t *cfg, uint32_t t0, uint32_t first_cycle);

#if WNC_WITH_SIGNING
/** Sign every following frame with `signing` (NULL: stop signing). Cost: constant. */
void wnc_tx_set_signing(wnc_tx_t *tx, wnc_signing_t *signing);
#endif

/**
 * Advance the transmitter to `now` and emit the due frame, if any.
 * @param tx initialised transmitter.
 * @param now current instant in ticks (non-decreasing between calls, modulo 2^32).
 * @param sample n_s current values phi_1..phi_ns; read only when this call starts a new cycle
 *        (sample-and-hold, step 1); must not be NULL.
 * @param buf output buffer for one frame (caller-owned).
 * @param cap capacity of buf; WNC_FRAME_MAX_LEN always suffices.
 * @param[out] len bytes written (0 when nothing is due).
 * @return 1 if a frame was written; 0 if no frame is due yet; WNC_E_ARG on NULL;
 *         WNC_E_NOSPACE if cap is too small (the frame stays due, nothing written).
 * Cost: constant in the thesis layout (no loop over skipped frames); linear in the slot index
 * with groups (locating the group's first signal) plus the group's length. Re-entrant for
 * distinct tx.
 */
int wnc_tx_tick(wnc_tx_t *tx, uint32_t now, const float *sample, uint8_t *buf, size_t cap,
                size_t *len);

/**
 * Instant at which the next frame is due (for callers that sleep between frames).
 * @return the due instant in ticks; 0 if tx is NULL. Cost: constant. Re-entrant.
 */
uint32_t wnc_tx_next_due(const wnc_tx_t *tx);

/**
 * Whether the frame due next is the first of a cycle. For a caller that ticks every T_sub, the
 * next wnc_tx_tick() then reads `sample` (sample-and-hold, step 1), so the caller can acquire the
 * values just then (e.g. convert the ADC channels once per cycle, not every tick).
 * @pre tx initialised (not checked: a field read on the board's tick path).
 * @return 1 if it is, 0 if the frame due next lies inside the cycle. Cost: constant. Re-entrant.
 */
static inline uint8_t wnc_tx_samples_next(const wnc_tx_t *tx) { return (uint8_t)(tx->k == 0u); }

#ifdef __cplusplus
}
#endif

#endif /* WNC_TX_H */
