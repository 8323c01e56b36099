/**
 * @file wnc_rx.h
 * @brief Receiver of the synchronised transmission scheme: collects the slots of a cycle and
 *        releases the whole vector at a deterministic instant of a cycle clock locked to the
 *        transmitter.
 *
 * Timing model (C = (n_g + 1) * T_s, T_sub = T_s / r_p, all in ticks; n_g the number of slot
 * groups, n_g = n_s in the thesis layout of one signal per slot):
 * - every accepted frame (cycle c, slot i, repeat j; the completion slot is i = n_g) has a known
 *   nominal transmit instant in transmitter time, N = c*C + (i*r_p + j)*T_sub (modulo 2^32,
 *   relative to the transmitter's cycle 0); its arrival instant `now` gives e = now - N
 *   = clock offset + network delay;
 * - lock: the receiver estimates the offset from the minima of e over the frames of the last
 *   WNC_RX_LOCK_WINDOW released cycles (a min-filter: the minimum removes the variable part of
 *   the delay; the finite window forgets old minima, so that clock drift is tracked). est is
 *   updated only when a cycle is released, so the release instant of a cycle never depends on
 *   which copies of that cycle arrived or when. Update rule, per released cycle:
 *
 *       est <- est + min(rise, min over the window of (m_i - est)),
 *       rise = (C >> WNC_RX_RISE_SHIFT) + 1 ticks,
 *
 *   i.e. est follows a falling window minimum at once (a frame that arrived earlier proves a
 *   smaller offset plus delay: a one-way scheme can only bound the offset from above), and a
 *   rising one by at most `rise` per cycle. Why bounded: the true clock offset changes only by
 *   the relative drift of the two clocks, at most |drift| * C per cycle; a faster rise of every
 *   frame's e is delay (a burst of MAC retransmissions and the queue behind it, which on a
 *   bursty link delays every frame of several cycles), not offset. Believing it moved every
 *   later release by the lateness (the delay was no longer the formula). With the bound, frames
 *   that arrive after R_c are what the scheme says they are, missed copies: the cycle is
 *   released on the grid and, if a value slot is missing, by the incomplete-cycle policy.
 *   Rate: rise/C = 2^-WNC_RX_RISE_SHIFT (3906 ppm at the default 8, ten times the +-200 ppm of
 *   two documented clocks) plus one tick per cycle, so any drift within that is followed with
 *   the min-filter's lag; during a burst of k late cycles the release instants move by at most
 *   k * rise (0.28 ms per cycle of the quadrotor uplink at 250 kHz: C = 17500 ticks, rise 69)
 *   and return to the grid with the first cycle that has an on-time frame. A lasting rise of
 *   the delay floor (or an offset step smaller than the cycle contradiction below) is followed
 *   at the same rate, with incomplete cycles until it is caught up. Clock steps that contradict
 *   the cycle numbers (restart of the other side, jumps of the 32-bit tick counters) re-lock at
 *   once (`resyncs`, below);
 * - release instant of cycle c: R_c = (c + 1)*C + est + guard_ticks, i.e. the end of its
 *   completion slot on the locked cycle clock, plus the guard. In true time the
 *   sample-to-release delay is therefore
 *
 *       (n_g + 1)*T_s + guard_ticks + d_floor
 *
 *   to one receiver tick plus the min-filter's lag behind clock drift, at most
 *   (WNC_RX_LOCK_WINDOW + 1) * C * |relative drift| (0.14 tick for C = 70 ticks at 400 ppm; the
 *   drift must stay below the rise bound);
 *   where d_floor is the smallest network delay seen in the window (the part of the delay that no
 *   one-way scheme can tell from a clock offset). The documented constant is guard + d_floor.
 *   Conditions: the delay jitter (delay - d_floor) is below T_sub + guard_ticks (copies later
 *   than that are missed, not waited for), every slot gets
 *   at least one copy, the receiver has seen one full window since lock, and wnc_rx_tick() is
 *   called at every tick (a late call releases late by the same amount; `t_release` still reports
 *   the scheduled instant R_c).
 *
 * Frames: a valid frame of another link id is ignored (`wrong_link`); a frame whose n_slots,
 * slot, repeat or number of values contradict the configuration (a group of one must come as
 * WNC_SLOT, a larger group as WNC_GROUP with exactly its signals) is rejected (`bad_slot`); frames of the cycle being
 * collected and of the next one are stored (double buffer), copies of a slot already stored are
 * ignored (`duplicates`, the first copy wins), frames of already released cycles are ignored
 * (`late`), frames more than one cycle ahead are ignored (`ahead`). WNC_RX_RESYNC_FRAMES
 * consecutive frames more than two cycles behind or one cycle ahead mean the transmitter restarted
 * or the lock is wrong: the receiver re-locks on the latest frame (`resyncs`). (A network whose
 * delay grows by more than two cycles, e.g. an overloaded channel's MAC queue, looks the same to
 * a one-way scheme and re-locks too: from then on the delay is the formula plus the new floor.)
 *
 * Groups: a group is complete when one copy of its frame arrived (its values arrive together);
 * a cycle is complete when every group is. Incomplete-cycle policy, per group: if at R_c some
 * group (value slot) of cycle c has no copy, the receiver releases
 * the last complete vector again (hold), with WNC_RX_FLAG_HELD set (or WNC_RX_FLAG_NO_VECTOR and
 * zeros if no complete vector was ever received), and counts it in `incomplete`. Values of two
 * cycles are never mixed. A cycle whose values are all present but whose completion frame is
 * missing is released normally with WNC_RX_FLAG_NO_DONE and counted in `no_done`.
 */
#ifndef WNC_RX_H
#define WNC_RX_H

#include "wnc_codec.h"
#include "wnc_common.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Release flags (wnc_rx_out_t.flags). */
#define WNC_RX_FLAG_COMPLETE 0x01u  /**< all n_g groups of this cycle arrived: values are cycle's */
#define WNC_RX_FLAG_HELD 0x02u      /**< incomplete: values are the last complete vector (held) */
#define WNC_RX_FLAG_NO_VECTOR 0x04u /**< incomplete and no complete vector yet: values are 0 */
#define WNC_RX_FLAG_NO_DONE 0x08u   /**< no copy of the completion frame arrived */

/** Receiver counters; never decremented (saturating). */
typedef struct wnc_rx_counters {
    uint32_t frames_ok;  /**< frames stored into a cycle buffer (first copy of a slot) */
    uint32_t wrong_link; /**< valid frames of another link id (ignored) */
    uint32_t bad_slot;   /**< n_slots != n_g, slot >= n_g, repeat >= r_p or a frame that does
                              not carry exactly its group (rejected) */
    uint32_t duplicates; /**< further copies of a slot already stored */
    uint32_t late;       /**< frames of a cycle already released (old cycle) */
    uint32_t ahead;      /**< frames more than one cycle ahead of the cycle being collected */
    uint32_t resyncs;    /**< re-locks after WNC_RX_RESYNC_FRAMES contradicting frames */
    uint32_t released;   /**< vectors released by wnc_rx_tick() (complete or not) */
    uint32_t incomplete; /**< released cycles with a missing value slot (held vector) */
    uint32_t no_done;    /**< released cycles without a completion frame */
} wnc_rx_counters_t;

/** One cycle being collected (internal). */
typedef struct wnc_rx_cycle_buf {
    uint32_t cycle;               /**< cycle number held in this buffer */
    uint32_t min_e;               /**< minimum of (arrival - nominal instant) over its frames */
    uint32_t mask;                /**< bit g: value slot (group) g present */
    uint8_t used;                 /**< 1 if the buffer holds cycle `cycle` */
    uint8_t done;                 /**< 1 if a completion copy arrived */
    float value[WNC_MAX_SIGNALS]; /**< first copy of each group, by signal */
} wnc_rx_cycle_buf_t;

/** Receiver state; caller-owned, initialise with wnc_rx_init(). Fields read-only. */
typedef struct wnc_rx {
    wnc_link_cfg_t cfg;                  /**< copy of the link configuration */
    wnc_rx_counters_t cnt;               /**< counters */
    wnc_dec_t dec;                       /**< byte decoder for wnc_rx_push_bytes() */
    uint32_t cycle_ticks;                /**< C */
    uint32_t sub_ticks;                  /**< T_sub */
    uint32_t guard_ticks;                /**< guard added to the release instant */
    uint32_t cur;                        /**< cycle being collected (next to release) */
    uint32_t est;                        /**< locked offset estimate (ticks, modulo 2^32) */
    uint32_t window[WNC_RX_LOCK_WINDOW]; /**< per-cycle minima of e, last released cycles */
    uint8_t win_n;                       /**< valid entries in window */
    uint8_t win_pos;                     /**< next entry to overwrite */
    uint8_t locked;                      /**< 1 once the first frame was accepted */
    uint8_t contra;                      /**< consecutive contradicting frames */
    uint8_t have_last;                   /**< 1 once a complete vector was released */
    wnc_rx_cycle_buf_t buf[2];           /**< buffers indexed by cycle parity */
    float last[WNC_MAX_SIGNALS];         /**< last complete vector (hold policy) */
} wnc_rx_t;

/** A released vector. */
typedef struct wnc_rx_out {
    uint32_t cycle;                /**< cycle number of the values (or of the held-in cycle) */
    uint32_t t_release;            /**< scheduled release instant R_c (receiver ticks) */
    uint16_t flags;                /**< WNC_RX_FLAG_* */
    float value[WNC_MAX_SIGNALS];  /**< n_s values (entries >= n_s are 0) */
} wnc_rx_out_t;

/**
 * Initialise a receiver (unlocked, counters zero).
 * @param rx state (caller-owned).
 * @param cfg link configuration, identical to the transmitter's (copied).
 * @param guard_ticks constant added to every release instant (0 is valid when the delay jitter
 *        is below T_sub); must be < C.
 * @return WNC_OK; WNC_E_ARG on NULL or guard_ticks >= C; wnc_link_cfg_check() errors.
 * Cost: constant. Re-entrant for distinct rx.
 */
int wnc_rx_init(wnc_rx_t *rx, const wnc_link_cfg_t *cfg, uint32_t guard_ticks);

/**
 * Offer one decoded frame that arrived at instant `now`.
 * @param rx initialised receiver.
 * @param now arrival instant (receiver ticks).
 * @param f frame (e.g. from wnc_dec_push()); not NULL.
 * @return 1 if stored (first copy of its slot, or first completion copy); 0 if ignored
 *         (duplicate, late, ahead, wrong link; counted); WNC_REJ_SLOT_RANGE if it contradicts the
 *         configuration (counted in bad_slot); WNC_E_ARG on NULL.
 * Cost: constant in the thesis layout (plus WNC_RX_LOCK_WINDOW on re-lock); with groups, linear
 * in the slot index plus the group's length. Re-entrant for distinct rx.
 */
int wnc_rx_push_frame(wnc_rx_t *rx, uint32_t now, const wnc_frame_t *f);

/**
 * Feed received bytes (all stamped with arrival instant `now`) through the receiver's decoder
 * (`rx->dec`, whose counters report CRC/length/id rejections) and wnc_rx_push_frame().
 * @return number of frames stored (>= 0); WNC_E_ARG if rx is NULL or bytes is NULL with n > 0.
 * Cost: linear in n. Re-entrant for distinct rx.
 */
int wnc_rx_push_bytes(wnc_rx_t *rx, uint32_t now, const uint8_t *bytes, size_t n);

/**
 * Release the vector of the cycle being collected if its release instant has come.
 * @param rx initialised receiver.
 * @param now current instant (receiver ticks); call at every tick.
 * @param[out] out written only when 1 is returned.
 * @return 1 if a vector was released (at most one per call); 0 if not yet (or not locked);
 *         WNC_E_ARG on NULL.
 * Cost: O(n_s + WNC_RX_LOCK_WINDOW). Re-entrant for distinct rx.
 * The lock estimate changes here only (rule in the timing model above).
 */
int wnc_rx_tick(wnc_rx_t *rx, uint32_t now, wnc_rx_out_t *out);

/**
 * Scheduled release instant of the cycle being collected.
 * @param[out] t_release R_c in receiver ticks.
 * @return 1 if locked (t_release written); 0 if not locked; WNC_E_ARG on NULL.
 * Cost: constant. Re-entrant.
 */
int wnc_rx_next_release(const wnc_rx_t *rx, uint32_t *t_release);

#ifdef __cplusplus
}
#endif

#endif /* WNC_RX_H */
