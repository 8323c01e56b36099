/**
 * @file wnc_config.h
 * @brief Compile-time configuration of the WNC protocol core.
 *
 * Every setting has a default here and can be overridden either with `-D` on the command line or
 * by a user header named by `WNC_CONFIG_HEADER` (e.g. `-DWNC_CONFIG_HEADER='"my_wnc_config.h"'`),
 * which is included first. Out-of-range settings stop the build with `#error`.
 *
 * The sizes of the caller-owned structs (`wnc_tx_t`, `wnc_rx_t`, `wnc_recon_t`, `wnc_dec_t`)
 * depend on these settings: every translation unit that touches the structs (including a cffi
 * binding) must be compiled with the same configuration.
 */
#ifndef WNC_CONFIG_H
#define WNC_CONFIG_H

#ifdef WNC_CONFIG_HEADER
#include WNC_CONFIG_HEADER
#endif

/** Maximum number of signals n_s per link (value slots per cycle). 1..31 (slot bitmask). */
#ifndef WNC_MAX_SIGNALS
#define WNC_MAX_SIGNALS 8
#endif

/**
 * Maximum number of signals in one slot group (one WNC_GROUP frame), 1..20 and <= WNC_MAX_SIGNALS.
 * 20 is the length of the frame's values array in wnc.xml: the largest group whose signed frame
 * (114 B of MAVLink) fits one IEEE 802.15.4 PSDU of 127 B with 11 B of MAC overhead. The decoder
 * buffers a frame of up to WNC_MAX_GROUP values (wnc_dec_t grows by 4 B per value), so a node
 * keeps it at its largest group. 1 compiles the group code out (thesis layout only: one signal
 * per slot, n_groups must be 0, WNC_GROUP frames are counted as unknown ids): the AVR port's
 * default (firmware/avr/wnc_config_avr.h), because the group code costs about 600 B of the
 * atmega328p's 6 KB core flash budget; a grouped node's firmware sets it to its largest group.
 * Default: WNC_MAX_SIGNALS, capped at 20.
 */
#ifndef WNC_MAX_GROUP
#if WNC_MAX_SIGNALS < 20
#define WNC_MAX_GROUP WNC_MAX_SIGNALS
#else
#define WNC_MAX_GROUP 20
#endif
#endif

/** Maximum number of repeats r_p per slot (transmissions every T_s/r_p). 2..255. */
#ifndef WNC_MAX_REPEATS
#define WNC_MAX_REPEATS 16
#endif

/**
 * Length, in cycles, of the receiver's min-filter window that locks its cycle clock (>= 1).
 * Longer: more frames to find the delay floor; shorter: less lag behind clock drift
 * (lag <= window * C * |drift|). 4 cycles of n_s = 6, r_p = 2 hold 56 frames.
 */
#ifndef WNC_RX_LOCK_WINDOW
#define WNC_RX_LOCK_WINDOW 4
#endif

/**
 * Bound on how fast the receiver's lock estimate may rise: at most (C >> WNC_RX_RISE_SHIFT) + 1
 * ticks per released cycle (C = cycle length in ticks), i.e. a relative clock drift of
 * 2^-WNC_RX_RISE_SHIFT (8: 3906 ppm, ten times the +-200 ppm of two documented clocks) plus one
 * tick per cycle. A burst of late frames therefore moves the release instant by at most that
 * per cycle (wnc_rx.h, timing model); a falling estimate is followed at once. 0..16.
 */
#ifndef WNC_RX_RISE_SHIFT
#define WNC_RX_RISE_SHIFT 8
#endif

/**
 * Number of consecutive valid frames that contradict the receiver's cycle clock (cycle number
 * far behind or ahead of the receiver's) after which the receiver drops its lock and re-locks
 * (transmitter restart). >= 1.
 */
#ifndef WNC_RX_RESYNC_FRAMES
#define WNC_RX_RESYNC_FRAMES 8
#endif

/**
 * 1: compile the MAVLink 2 signing code (SHA-256 signature on encode, verification and
 * replay check on decode). 0 (default): no signing code; signed frames are rejected and counted.
 */
#ifndef WNC_WITH_SIGNING
#define WNC_WITH_SIGNING 0
#endif

/**
 * Hook: one step of the frames' CRC, the X.25 CRC-16 of MAVLink (crc_accumulate(): polynomial
 * 0x1021 reflected, 0x8408), as a statement-like macro `WNC_CRC16_STEP(crc, byte)` that updates
 * the uint16_t lvalue `crc` with the uint8_t `byte`. Not defined (default): the core uses
 * MAVLink's portable C. A platform may define it in its config header to a faster routine that
 * computes the same CRC; the AVR builds use avr-libc's _crc_ccitt_update() (assembly, about a
 * third of the cycles per byte, see firmware/avr/wnc_config_avr.h). The frame vectors of tests/c
 * check the result on every target.
 */

/**
 * Hook: storage of the core's constant tables (the SHA-256 round constants of the signing code,
 * wnci_sha256.c) and how to read a uint32_t from them. `WNC_ROM` goes after the declarator of a
 * `static const` table; `WNC_ROM_U32(p)` reads the uint32_t at `p` in such a table. Default: a
 * plain const table (RAM on a Harvard AVR, where const data is copied to RAM at start-up) and a
 * plain read. The AVR config header (firmware/avr/wnc_config_avr.h) sets PROGMEM and
 * pgm_read_dword(), so the tables stay in flash.
 */
#ifndef WNC_ROM
#define WNC_ROM
#endif
#ifndef WNC_ROM_U32
#define WNC_ROM_U32(p) (*(p))
#endif

#if (WNC_MAX_SIGNALS < 1) || (WNC_MAX_SIGNALS > 31)
#error "WNC_MAX_SIGNALS must be in 1..31"
#endif
#if (WNC_MAX_GROUP < 1) || (WNC_MAX_GROUP > 20) || (WNC_MAX_GROUP > WNC_MAX_SIGNALS)
#error "WNC_MAX_GROUP must be in 1..20 and <= WNC_MAX_SIGNALS"
#endif
#if (WNC_MAX_REPEATS < 2) || (WNC_MAX_REPEATS > 255)
#error "WNC_MAX_REPEATS must be in 2..255"
#endif
#if (WNC_RX_LOCK_WINDOW < 1) || (WNC_RX_LOCK_WINDOW > 64)
#error "WNC_RX_LOCK_WINDOW must be in 1..64"
#endif
#if (WNC_RX_RISE_SHIFT < 0) || (WNC_RX_RISE_SHIFT > 16)
#error "WNC_RX_RISE_SHIFT must be in 0..16"
#endif
#if (WNC_RX_RESYNC_FRAMES < 1) || (WNC_RX_RESYNC_FRAMES > 255)
#error "WNC_RX_RESYNC_FRAMES must be in 1..255"
#endif
#if (WNC_WITH_SIGNING != 0) && (WNC_WITH_SIGNING != 1)
#error "WNC_WITH_SIGNING must be 0 or 1"
#endif

#endif /* WNC_CONFIG_H */
