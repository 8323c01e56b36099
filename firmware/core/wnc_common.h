/**
 * @file wnc_common.h
 * @brief Types shared by all modules of the WNC core: status codes, link configuration,
 *        reconstruction modes, static/internal assertion macros.
 *
 * Conventions of the whole core (C99, no heap, no OS, no globals):
 * - All state lives in caller-owned structs; no function keeps static or global state, so every
 *   function is re-entrant for distinct structs. A struct must not be used by two threads or an
 *   interrupt and the main loop at the same time without external locking.
 * - Time is a `uint32_t` count of caller-chosen ticks (e.g. 1 ms or 10 us), passed in by the
 *   caller; the core never reads a clock. Comparisons are wrap-safe (modulo 2^32); intervals must
 *   stay below 2^31 ticks.
 * - Functions returning `int` return `WNC_OK` (0) or a positive count on success and a negative
 *   `WNC_E_*` / `WNC_REJ_*` code on failure. A function returning `void` cannot fail.
 */
#ifndef WNC_COMMON_H
#define WNC_COMMON_H

#include <float.h>
#include <stddef.h>
#include <stdint.h>

#include "wnc_config.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Compile-time assertion usable in C99 at file scope; `tag` must be a unique identifier. */
#define WNC_STATIC_ASSERT(cond, tag) typedef char wnc_static_assert_##tag[(cond) ? 1 : -1]

/**
 * Version of the core: semantic versioning, MAJOR for an incompatible change of the API, of a
 * struct a caller reads, or of the frames on the air; MINOR for additions; PATCH for fixes.
 * firmware/core/API_CHANGES.md says what changed. The binding exposes the integers
 * (ground.protocol.core.CORE_VERSION).
 */
#define WNC_VERSION_MAJOR 2
#define WNC_VERSION_MINOR 0
#define WNC_VERSION_PATCH 0
#define WNCI_STR_(x) #x
#define WNCI_STR(x) WNCI_STR_(x)
/** "MAJOR.MINOR.PATCH" of the three macros above. */
#define WNC_VERSION_STRING \
    WNCI_STR(WNC_VERSION_MAJOR) "." WNCI_STR(WNC_VERSION_MINOR) "." WNCI_STR(WNC_VERSION_PATCH)

/* float must be IEEE-754 binary32: the codec puts its bytes on the air as MAVLink's float, and
 * wnc_recon.c orders non-negative floats by comparing their bit patterns as integers. */
WNC_STATIC_ASSERT(FLT_RADIX == 2 && FLT_MANT_DIG == 24, float_ieee754_significand);
WNC_STATIC_ASSERT(FLT_MAX_EXP == 128 && FLT_MIN_EXP == -125, float_ieee754_exponent);
WNC_STATIC_ASSERT(sizeof(float) == sizeof(uint32_t), float_ieee754_size);

/** Internal-invariant check; redefine (e.g. to `assert`) in a config header. Default: no-op. */
#ifndef WNC_ASSERT
#define WNC_ASSERT(x) ((void)0)
#endif

/** Status and error codes (negative = failure). */
enum wnc_status {
    WNC_OK = 0,             /**< success */
    WNC_E_ARG = -1,         /**< NULL pointer or argument out of range */
    WNC_E_CONFIG = -2,      /**< invalid link configuration (see wnc_link_cfg_check) */
    WNC_E_NOSPACE = -3,     /**< caller buffer too small; nothing written */
    WNC_E_NOTREADY = -4,    /**< not enough data yet (e.g. fewer samples than the mode needs) */
    WNC_E_RANGE = -5,       /**< arithmetic result does not fit (e.g. delay > 2^31 ticks) */
    /* Decoder rejections (each also increments a counter of wnc_dec_counters_t). */
    WNC_REJ_BAD_CRC = -10,     /**< CRC-16/MCRF4XX with CRC_EXTRA mismatch */
    WNC_REJ_BAD_LENGTH = -11,  /**< payload length 0 or longer than the message's length */
    WNC_REJ_UNKNOWN_ID = -12,  /**< message id not of the WNC dialect (frame skipped) */
    WNC_REJ_SLOT_RANGE = -13,  /**< slot >= n_slots, n_slots not in 1..WNC_MAX_SIGNALS,
                                    or repeat >= WNC_MAX_REPEATS */
    WNC_REJ_INCOMPAT = -14,    /**< unsupported MAVLink 2 incompat flag (e.g. signed frame when
                                    built without WNC_WITH_SIGNING) */
    WNC_REJ_SIGNATURE = -15    /**< bad signature or replayed timestamp (WNC_WITH_SIGNING) */
};

/**
 * Configuration of one link (one transmitter and one receiver), identical on both ends.
 * Checked by wnc_link_cfg_check(); copied by the init functions.
 */
typedef struct wnc_link_cfg {
    uint32_t slot_ticks; /**< T_s, slot length in ticks; divisible by `repeats` */
    uint8_t n_signals;   /**< n_s, number of values per cycle, 1..WNC_MAX_SIGNALS */
    uint8_t repeats;     /**< r_p, transmissions per slot (every T_s/r_p), 2..WNC_MAX_REPEATS */
    uint8_t link_id;     /**< link identifier carried in every frame */
    uint8_t sysid;       /**< MAVLink system id used by the transmitter */
    uint8_t compid;      /**< MAVLink component id used by the transmitter */
    uint8_t n_groups;    /**< slot groups n_g: 0 = one signal per slot (the thesis layout, n_g =
                              n_s, frames WNC_SLOT); else 1..n_s groups, group g being the next
                              group_len[g] signals (groups are consecutive runs of the signals) */
    uint8_t group_len[WNC_MAX_SIGNALS]; /**< signals per group, 1..WNC_MAX_GROUP, summing to n_s
                                             (used when n_groups > 0); a group of one travels
                                             as WNC_SLOT, a larger one as WNC_GROUP */
} wnc_link_cfg_t;

/**
 * Number of value slots per cycle: n_g (n_s in the thesis layout, n_groups == 0).
 * @pre cfg not NULL. Cost: constant. Re-entrant.
 */
static inline uint8_t wnc_link_n_slots(const wnc_link_cfg_t *cfg)
{
#if WNC_MAX_GROUP > 1
    return (cfg->n_groups == 0u) ? cfg->n_signals : cfg->n_groups;
#else
    return cfg->n_signals; /* no group support: n_groups is 0 (wnc_link_cfg_check) */
#endif
}

/**
 * First signal and number of signals of slot group `g`.
 * @param cfg a configuration accepted by wnc_link_cfg_check().
 * @param g group index, < wnc_link_n_slots(cfg) (not checked).
 * @param[out] len signals in the group (1 in the thesis layout).
 * @return index of the group's first signal.
 * Cost: constant in the thesis layout, linear in g otherwise. Re-entrant.
 */
#if WNC_MAX_GROUP > 1
uint8_t wnc_link_group(const wnc_link_cfg_t *cfg, uint8_t g, uint8_t *len);
#else
static inline uint8_t wnc_link_group(const wnc_link_cfg_t *cfg, uint8_t g, uint8_t *len)
{
    (void)cfg;
    *len = 1u;
    return g;
}
#endif

/** Reconstruction schemes (thesis 3.2.9). Values are stable (used by the binding). */
typedef enum wnc_recon_mode {
    WNC_RECON_ZOH = 0,         /**< zero-order hold of the latest sample; extra delay 0 */
    WNC_RECON_FOH = 1,         /**< causal predictive first-order hold (extrapolates the last
                                    two samples); extra delay 0 */
    WNC_RECON_LIN_DELAYED = 2, /**< linear interpolation delayed by one period T */
    WNC_RECON_DQI = 3          /**< delayed quadratic interpolation, eq. 3.8 with
                                    phi_r(t) = theta(t - 2T); extra delay 2T */
} wnc_recon_mode_t;

/**
 * Check a link configuration.
 * @param cfg configuration (may be NULL: returns WNC_E_ARG).
 * @return WNC_OK; WNC_E_ARG if cfg is NULL; WNC_E_CONFIG if n_signals not in
 *         1..WNC_MAX_SIGNALS, repeats not in 2..WNC_MAX_REPEATS, slot_ticks == 0 or not divisible
 *         by repeats, n_groups > n_signals, or (n_groups > 0) a group_len[0..n_groups) entry not
 *         in 1..WNC_MAX_GROUP or their sum != n_signals, or n_groups > 0 in a build without
 *         group support (WNC_MAX_GROUP == 1); WNC_E_RANGE if 3*(n_g+1)*T_s does not
 *         fit in 2^31-1 ticks (n_g = wnc_link_n_slots()).
 * Cost: linear in n_groups. Re-entrant (pure function).
 */
int wnc_link_cfg_check(const wnc_link_cfg_t *cfg);

#ifdef __cplusplus
}
#endif

#endif /* WNC_COMMON_H */
