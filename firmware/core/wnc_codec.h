/**
 * @file wnc_codec.h
 * @brief MAVLink 2 framing of the WNC dialect (`mavlink/wnc.xml`): encoder into a caller buffer
 *        and a byte-wise incremental decoder with caller-owned state and rejection counters.
 *
 * Wire format: standard MAVLink 2 (STX 0xFD, len, incompat, compat, seq, sysid, compid, msgid[3],
 * payload (trailing zero bytes trimmed), CRC-16/MCRF4XX over len..payload plus CRC_EXTRA,
 * optional 13-byte signature). Message ids, CRC_EXTRA, payload lengths and field offsets come from
 * the headers that pymavlink's mavgen generates from `wnc.xml` at build time; wnc_codec.c checks
 * the constants below against them with static asserts.
 *
 * Why not the generated `mavlink_helpers.h` parser: it keeps per-channel status in static
 * (global) arrays and its `mavlink_message_t` holds a 255-byte payload (about 290 B, two of them for
 * `mavlink_frame_char_buffer`), which alone exceeds the 512 B RAM budget of the core on the
 * atmega328p. The framer here keeps only the longest WNC frame (see wnc_dec_t).
 *
 * Guarantees of the decoder for untrusted bytes (checked by tests/c/test_fuzz.c):
 * - any byte sequence of any length is accepted without out-of-bounds access, undefined
 *   behaviour or unbounded work: wnc_dec_push() is constant time per byte;
 * - a frame is returned only if its CRC (with the dialect's CRC_EXTRA) matches, its id is a WNC
 *   id, its length is 1..the message length (WNC_GROUP: at most WNC_GROUP_PAYLOAD_LEN and no
 *   longer than its n_values need), and its fields are in range (slot < n_slots,
 *   1 <= n_slots <= WNC_MAX_SIGNALS, repeat < WNC_MAX_REPEATS, WNC_GROUP:
 *   1 <= n_values <= WNC_MAX_GROUP); every other frame is rejected and
 *   exactly one rejection counter is incremented; counters are never decremented (they saturate
 *   at UINT32_MAX);
 * - bytes outside frames are counted in `bytes_discarded`; after a rejection the decoder hunts for
 *   the next STX from the byte following the rejected header/frame (no back-tracking, like the
 *   reference MAVLink parser), except for unknown ids, whose declared length is skipped to stay in
 *   sync with foreign MAVLink traffic on the same channel;
 * - the semantic checks against a link configuration (n_s, r_p, link id) are the receiver's job.
 */
#ifndef WNC_CODEC_H
#define WNC_CODEC_H

#include "wnc_common.h"

#ifdef __cplusplus
extern "C" {
#endif

/** MAVLink 2 start-of-frame byte. */
#define WNC_MAVLINK_STX 0xFDu
/** Message id of WNC_SLOT (value copy); equals MAVLINK_MSG_ID_WNC_SLOT of the generated header. */
#define WNC_MSG_ID_SLOT 44800u
/** Message id of WNC_DONE (loop-completion copy); equals MAVLINK_MSG_ID_WNC_DONE. */
#define WNC_MSG_ID_DONE 44801u
/** Message id of WNC_GROUP (copy of a slot group); equals MAVLINK_MSG_ID_WNC_GROUP. */
#define WNC_MSG_ID_GROUP 44802u
/** Payload length of WNC_SLOT (untrimmed). */
#define WNC_SLOT_PAYLOAD_LEN 12u
/** Payload length of WNC_DONE (untrimmed). */
#define WNC_DONE_PAYLOAD_LEN 7u
/** Payload length of WNC_GROUP before its values array (cycle, link_id, slot, repeat, n_slots,
 *  n_values). */
#define WNC_GROUP_HEAD_LEN 9u
/** Longest WNC_GROUP payload this build accepts: WNC_MAX_GROUP values (the dialect's message
 *  holds 20; longer frames than this build's are rejected as WNC_REJ_BAD_LENGTH). */
#define WNC_GROUP_PAYLOAD_LEN (WNC_GROUP_HEAD_LEN + 4u * WNC_MAX_GROUP)
/** Longest payload of the dialect this build handles: a WNC_GROUP of WNC_MAX_GROUP values (at
 *  least 13 B, longer than WNC_SLOT's 12 B; checked in wnc_codec.c). */
#define WNC_MAX_PAYLOAD_LEN WNC_GROUP_PAYLOAD_LEN
/** MAVLink 2 header length including STX. */
#define WNC_MAVLINK_HEADER_LEN 10u
/** MAVLink 2 signature length. */
#define WNC_MAVLINK_SIGNATURE_LEN 13u
/** Longest unsigned frame in bytes. */
#define WNC_FRAME_MAX_UNSIGNED_LEN (WNC_MAVLINK_HEADER_LEN + WNC_MAX_PAYLOAD_LEN + 2u)
/** Longest frame the encoder writes / the decoder buffers (depends on WNC_WITH_SIGNING). */
#if WNC_WITH_SIGNING
#define WNC_FRAME_MAX_LEN (WNC_FRAME_MAX_UNSIGNED_LEN + WNC_MAVLINK_SIGNATURE_LEN)
#else
#define WNC_FRAME_MAX_LEN WNC_FRAME_MAX_UNSIGNED_LEN
#endif

/** Kind of a decoded frame. */
typedef enum wnc_frame_kind {
    WNC_FRAME_SLOT = 0, /**< WNC_SLOT: a copy of value `slot` */
    WNC_FRAME_DONE = 1, /**< WNC_DONE: a copy of the loop-completion frame */
    WNC_FRAME_GROUP = 2 /**< WNC_GROUP: a copy of the n_values values of slot group `slot` */
} wnc_frame_kind_t;

/** Content of one frame (all kinds; `slot`, `n_values` and `value` are 0 for WNC_DONE). */
typedef struct wnc_frame {
    uint32_t cycle;  /**< transmitter cycle counter */
    float value[WNC_MAX_GROUP]; /**< values: value[0] for WNC_SLOT, value[0..n_values) for
                                     WNC_GROUP; the decoder zeroes the other entries */
    uint8_t kind;    /**< wnc_frame_kind_t */
    uint8_t link_id; /**< link identifier */
    uint8_t slot;    /**< slot (group) index 0..n_slots-1 (WNC_SLOT, WNC_GROUP) */
    uint8_t repeat;  /**< repeat index within the slot */
    uint8_t n_slots; /**< number of value slots n_g (n_s in the thesis layout) */
    uint8_t n_values; /**< values carried: 1 for WNC_SLOT, 1..WNC_MAX_GROUP for WNC_GROUP (the
                           encoder ignores it for WNC_SLOT), 0 for WNC_DONE */
    uint8_t seq;     /**< MAVLink sequence number (set by the encoder's caller / the decoder) */
    uint8_t sysid;   /**< MAVLink system id */
    uint8_t compid;  /**< MAVLink component id */
} wnc_frame_t;

#if WNC_WITH_SIGNING
#ifndef WNC_SIGN_STREAMS
/**
 * Signed streams (system id, component id, link id) whose replay state a decoder's signing
 * parameters keep (MAVLink 2 signing: one timestamp per stream). Fixed-size table; when it is
 * full, signed frames of further streams are rejected (counted in bad_signature) while the known
 * streams go on: an entry is never evicted, because evicting one would reset its replay window.
 * 4 covers a ground station and a spare; each entry is 16 B on the host (11 B on AVR).
 */
#define WNC_SIGN_STREAMS 4
#endif
#if (WNC_SIGN_STREAMS < 1) || (WNC_SIGN_STREAMS > 255)
#error "WNC_SIGN_STREAMS must be 1..255"
#endif
/** A new stream's first timestamp may be at most this much older than the newest accepted
 *  timestamp (10 us units: one minute, as the reference implementation's default). */
#define WNC_SIGN_NEW_STREAM_LIMIT 6000000u

/** Replay state of one signed stream (decoder). */
typedef struct wnc_sign_stream {
    uint64_t timestamp; /**< last accepted timestamp of the stream */
    uint8_t sysid;      /**< MAVLink system id */
    uint8_t compid;     /**< MAVLink component id */
    uint8_t link_id;    /**< signing link id */
} wnc_sign_stream_t;

/** Signing parameters (WNC_WITH_SIGNING only). Caller-owned; the key is not copied. Zero
 *  everything but the key (and, for the encoder, timestamp and link_id) before first use. */
typedef struct wnc_signing {
    const uint8_t *secret_key; /**< 32-byte secret key */
    uint64_t timestamp;        /**< 48-bit timestamp in 10 us units since 2015-01-01 (encoder: value
                                    to send, incremented by the encoder after each frame; decoder:
                                    newest timestamp accepted on any stream, may be preset) */
    uint8_t link_id;           /**< MAVLink signing link id (encoder) */
    uint8_t n_streams;         /**< decoder: entries of `stream` in use */
    wnc_sign_stream_t stream[WNC_SIGN_STREAMS]; /**< decoder: per-stream replay state */
} wnc_signing_t;
#endif

/**
 * Encode one frame into `buf` (MAVLink 2, payload trailing zeros trimmed as the spec requires).
 * @param f frame content; `kind`, `cycle`, `link_id`, `repeat`, `n_slots`, `seq`, `sysid`,
 *        `compid`, for WNC_SLOT `slot`, `value[0]`, for WNC_GROUP `slot`, `n_values`,
 *        `value[0..n_values)` are used. Fields are not range-checked beyond `kind` and, for
 *        WNC_GROUP, n_values in 1..WNC_MAX_GROUP (the encoder is also used by tests to build
 *        invalid frames).
 * @param buf output buffer, caller-owned, at least *len bytes written on success.
 * @param cap capacity of buf; WNC_FRAME_MAX_LEN always suffices.
 * @param[out] len number of bytes written.
 * @return WNC_OK; WNC_E_ARG on NULL pointer, unknown kind or n_values out of range;
 *         WNC_E_NOSPACE if cap is too small
 *         (nothing written).
 * Cost: linear in the frame length (<= WNC_FRAME_MAX_LEN bytes of CRC). Re-entrant.
 */
int wnc_encode(const wnc_frame_t *f, uint8_t *buf, size_t cap, size_t *len);

#if WNC_WITH_SIGNING
/**
 * As wnc_encode(), and append a MAVLink 2 signature (incompat flag 0x01) computed with `sign`;
 * sign->timestamp is incremented by one after use.
 * Cost: two SHA-256 blocks. Re-entrant for distinct `sign`.
 */
int wnc_encode_signed(const wnc_frame_t *f, wnc_signing_t *sign, uint8_t *buf, size_t cap,
                      size_t *len);
#endif

/** Decoder counters; never decremented (saturating at UINT32_MAX). */
typedef struct wnc_dec_counters {
    uint32_t frames_ok;         /**< frames returned by wnc_dec_push() */
    uint32_t bad_crc;           /**< WNC_REJ_BAD_CRC */
    uint32_t bad_length;        /**< WNC_REJ_BAD_LENGTH */
    uint32_t unknown_id;        /**< WNC_REJ_UNKNOWN_ID */
    uint32_t slot_out_of_range; /**< WNC_REJ_SLOT_RANGE */
    uint32_t bad_incompat;      /**< WNC_REJ_INCOMPAT */
#if WNC_WITH_SIGNING
    uint32_t bad_signature;     /**< WNC_REJ_SIGNATURE (only with WNC_WITH_SIGNING) */
#endif
    uint32_t bytes_discarded;   /**< bytes outside any frame while hunting for STX */
} wnc_dec_counters_t;

/** Incremental decoder state; caller-owned, initialise with wnc_dec_init(). Fields private. */
typedef struct wnc_dec {
    wnc_dec_counters_t cnt;        /**< counters (read-only for the caller) */
#if WNC_WITH_SIGNING
    wnc_signing_t *signing;        /**< NULL: signed frames rejected; else key + last timestamp */
#endif
    uint16_t skip;                 /**< bytes left to skip of an unknown-id frame */
    uint8_t state;                 /**< parser state */
    uint8_t idx;                   /**< bytes stored in buf */
    uint8_t need;                  /**< total bytes of the current frame */
    uint8_t buf[WNC_FRAME_MAX_LEN]; /**< current frame, STX first */
} wnc_dec_t;

/**
 * Initialise (or reset) a decoder; counters are zeroed.
 * @param d decoder, not NULL (a NULL d is ignored).
 * Cost: constant. Re-entrant.
 */
void wnc_dec_init(wnc_dec_t *d);

#if WNC_WITH_SIGNING
/**
 * Require signatures: a frame is accepted only if it is signed with signing->secret_key (the
 * 48-bit signature compared in constant time), passes every check of wnc_dec_push(), and its
 * timestamp is newer than the last accepted one of its stream (system id, component id, signing
 * link id), as MAVLink 2 signing specifies. A stream not yet in signing->stream is added if the
 * table has room and its timestamp is at most WNC_SIGN_NEW_STREAM_LIMIT older than
 * signing->timestamp; otherwise the frame is rejected. The replay state (the stream's timestamp,
 * a new entry, signing->timestamp = the newest accepted) changes only when the frame is accepted,
 * i.e. after the range check: an authentic frame that is rejected for range changes nothing.
 * NULL: signed frames are rejected. Several decoders may share one `signing` (one replay table).
 * Cost: constant; a signed frame's verification also scans the WNC_SIGN_STREAMS entries.
 * Re-entrant for distinct `signing`.
 */
void wnc_dec_set_signing(wnc_dec_t *d, wnc_signing_t *signing);
#endif

/**
 * Feed one byte.
 * @param d initialised decoder.
 * @param byte next byte of the stream.
 * @param[out] out decoded frame, written only when 1 is returned.
 * @return 1: a valid frame completed and was written to *out; 0: need more bytes;
 *         WNC_REJ_*: the current frame was rejected (counted); WNC_E_ARG if d or out is NULL.
 * Cost: constant per byte except the last byte of a frame, which checks the frame's CRC
 * (O(frame length); with WNC_WITH_SIGNING a signed frame also costs two SHA-256 blocks).
 * Re-entrant for distinct decoders.
 */
int wnc_dec_push(wnc_dec_t *d, uint8_t byte, wnc_frame_t *out);

/**
 * Feed bytes until one of them completes or rejects a frame, or all are consumed. The same
 * state machine as wnc_dec_push() (feeding bytes[0..n) one by one gives the same results), but
 * the bytes inside a frame are copied in runs: call it in a loop, advancing by its return value.
 * @param d initialised decoder.
 * @param bytes next bytes of the stream (may be NULL if n == 0).
 * @param n number of bytes.
 * @param[out] out decoded frame, written only when *result is 1.
 * @param[out] result 1: a frame completed on the last consumed byte (in *out); WNC_REJ_*: the
 *        last consumed byte completed a rejected header or frame (counted); 0: all n bytes were
 *        consumed without either; WNC_E_ARG: d, out or result is NULL, or bytes is NULL with n > 0.
 * @return number of bytes consumed (1..n when n > 0; 0 on WNC_E_ARG or n == 0).
 * Cost: O(n) copies plus one CRC per completed frame. Re-entrant for distinct decoders.
 */
size_t wnc_dec_push_bytes(wnc_dec_t *d, const uint8_t *bytes, size_t n, wnc_frame_t *out,
                          int *result);

#ifdef __cplusplus
}
#endif

#endif /* WNC_CODEC_H */
