/**
 * @file wnci_sha256.h
 * @brief SHA-256 (FIPS 180-4) as MAVLink 2 signing needs it: init, update, the first 48 bits of
 *        the digest. Private to the core (the `wnci_` prefix keeps it out of the binding's cdef).
 *
 * Why not the generated `mavlink_sha256.h`: its 256-byte round-constant table is a plain
 * `static const` array, which avr-gcc places in RAM (.data, copied from flash at start-up):
 * a quarter of the atmega328p's RAM budget of the core and an eighth of the Mega's spare RAM.
 * Here the table is declared with the `WNC_ROM` hook of wnc_config.h and read through
 * `WNC_ROM_U32()`, which the AVR config header maps to PROGMEM / pgm_read_dword() (flash, LPM);
 * elsewhere they are a plain const table and a plain read. Same API shape as mavlink_sha256.h
 * (which MAVLink allows to replace, HAVE_MAVLINK_SHA256); the C tests check the signatures
 * against the reference MAVLink C library (tests/c/ref_mavlink.c) and the FIPS 180-4 examples.
 */
#ifndef WNCI_SHA256_H
#define WNCI_SHA256_H

#include <stddef.h>
#include <stdint.h>

#include "wnc_config.h"

#if WNC_WITH_SIGNING

/** Running SHA-256 state (caller-owned). */
typedef struct wnci_sha256 {
    uint32_t h[8];     /**< chaining value */
    uint32_t w[16];    /**< current block as big-endian words, then the message schedule */
    uint32_t n_bytes;  /**< message bytes so far (signing hashes < 100 B) */
} wnci_sha256_t;

/** Start a digest. @param s state, not NULL. Cost: constant. Re-entrant. */
void wnci_sha256_init(wnci_sha256_t *s);

/**
 * Hash `n` more bytes. @param s started state. @param p bytes (may be NULL if n == 0).
 * Cost: one compression per 64 bytes completed. Re-entrant for distinct states.
 */
void wnci_sha256_update(wnci_sha256_t *s, const uint8_t *p, size_t n);

/**
 * Finish the digest and write its first 6 bytes (the MAVLink 2 signature) to `out`.
 * The state is consumed (start again with wnci_sha256_init()). Cost: one or two compressions.
 */
void wnci_sha256_final48(wnci_sha256_t *s, uint8_t out[6]);

#endif /* WNC_WITH_SIGNING */
#endif /* WNCI_SHA256_H */
