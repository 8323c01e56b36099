/*
 * wnc_codec.c — MAVLink 2 framing of the WNC dialect (see wnc_codec.h for the contract).
 *
 * The generated headers of wnc.xml (build/mavlink, pymavlink mavgen) provide the message ids,
 * payload lengths, CRC_EXTRA bytes, the wire layout (the generated structs, whose field order is
 * the wire order) and crc_accumulate() (checksum.h). The framer itself is hand-written because the
 * generated parser needs global per-channel status and ~580 B of message buffers (see header).
 * MAVLINK_SEPARATE_HELPERS turns the generated helper definitions into declarations, so that no
 * helper (and none of their static buffers) is compiled in; only static inline functions that
 * are never called and therefore never emitted remain.
 */
#include "wnc_codec.h"

#include <string.h>

#include "wnci_util.h"

#define MAVLINK_SEPARATE_HELPERS
#if defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wconversion"
#pragma GCC diagnostic ignored "-Wsign-conversion"
#pragma GCC diagnostic ignored "-Wpedantic"
#pragma GCC diagnostic ignored "-Wcast-align"
#pragma GCC diagnostic ignored "-Wunused-parameter"
/* WNC_GROUP's float array sits unaligned in the packed struct (never used here); older
 * compilers (avr-gcc 5) do not know the warning, hence -Wpragmas first. */
#pragma GCC diagnostic ignored "-Wpragmas"
#pragma GCC diagnostic ignored "-Waddress-of-packed-member"
#endif
#include "wnc/mavlink.h"
#include "checksum.h"
#if defined(__GNUC__)
#pragma GCC diagnostic pop
#endif
#if WNC_WITH_SIGNING
/* The core's SHA-256 (round constants in flash on AVR), not mavlink_sha256.h (see wnci_sha256.h). */
#include "wnci_sha256.h"
#endif

/* The public constants of wnc_codec.h must agree with the generated dialect. */
WNC_STATIC_ASSERT(WNC_MSG_ID_SLOT == MAVLINK_MSG_ID_WNC_SLOT, msg_id_slot);
WNC_STATIC_ASSERT(WNC_MSG_ID_DONE == MAVLINK_MSG_ID_WNC_DONE, msg_id_done);
WNC_STATIC_ASSERT(WNC_SLOT_PAYLOAD_LEN == MAVLINK_MSG_ID_WNC_SLOT_LEN, len_slot);
WNC_STATIC_ASSERT(WNC_DONE_PAYLOAD_LEN == MAVLINK_MSG_ID_WNC_DONE_LEN, len_done);
WNC_STATIC_ASSERT(WNC_MSG_ID_GROUP == MAVLINK_MSG_ID_WNC_GROUP, msg_id_group);
WNC_STATIC_ASSERT(WNC_GROUP_HEAD_LEN == offsetof(mavlink_wnc_group_t, values), group_head);
WNC_STATIC_ASSERT(WNC_GROUP_HEAD_LEN + 4u * 20u == MAVLINK_MSG_ID_WNC_GROUP_LEN, len_group);
WNC_STATIC_ASSERT(WNC_GROUP_PAYLOAD_LEN <= MAVLINK_MSG_ID_WNC_GROUP_LEN, group_fits_dialect);
/* The generated structs are not packed, but mavgen orders fields by size, so with natural
 * alignment the offsets equal the wire offsets; check that the last field ends the payload. */
WNC_STATIC_ASSERT(offsetof(mavlink_wnc_slot_t, n_slots) + 1u == WNC_SLOT_PAYLOAD_LEN, struct_slot);
WNC_STATIC_ASSERT(offsetof(mavlink_wnc_done_t, n_slots) + 1u == WNC_DONE_PAYLOAD_LEN, struct_done);
WNC_STATIC_ASSERT(WNC_MAX_PAYLOAD_LEN >= WNC_SLOT_PAYLOAD_LEN, max_payload_slot);
WNC_STATIC_ASSERT(WNC_MAX_PAYLOAD_LEN >= WNC_DONE_PAYLOAD_LEN, max_payload_done);
WNC_STATIC_ASSERT(WNC_MAVLINK_STX == MAVLINK_STX, stx);
WNC_STATIC_ASSERT(sizeof(float) == 4, float_is_ieee754_single);
WNC_STATIC_ASSERT(WNC_FRAME_MAX_LEN <= 255, frame_fits_uint8_index);
/* No padding inside wnc_frame_t before its last field (on_frame() clears only its tail). */
WNC_STATIC_ASSERT(offsetof(wnc_frame_t, compid) ==
                      offsetof(wnc_frame_t, value) + 4u * WNC_MAX_GROUP + 8u, frame_unpadded);

/* Wire layout, checked against the generated structs (field order = wire order, no padding).
 * The three messages share one shape, which keeps the framer small (flash is the atmega328p's
 * scarce resource): `cycle` first; then link_id, slot, repeat, n_slots in this order from a base
 * offset (WNC_DONE has no slot: link_id, repeat, n_slots); the values (WNC_SLOT: one, before the
 * uint8 fields; WNC_GROUP: n_values of them, after n_values, the payload's last field). */
#define OFF_CYCLE 0u
#define SLOT_BASE 8u  /* WNC_SLOT: link_id, slot, repeat, n_slots */
#define SLOT_VALUES 4u
#define GROUP_BASE 4u /* WNC_GROUP: link_id, slot, repeat, n_slots, n_values */
#define GROUP_NVALUES 8u
#define GROUP_VALUES 9u
#define DONE_BASE 4u  /* WNC_DONE: link_id, repeat, n_slots */
WNC_STATIC_ASSERT(offsetof(mavlink_wnc_slot_t, cycle) == OFF_CYCLE, off_slot_cycle);
WNC_STATIC_ASSERT(offsetof(mavlink_wnc_slot_t, value) == SLOT_VALUES, off_slot_value);
WNC_STATIC_ASSERT(offsetof(mavlink_wnc_slot_t, link_id) == SLOT_BASE, off_slot_link);
WNC_STATIC_ASSERT(offsetof(mavlink_wnc_slot_t, slot) == SLOT_BASE + 1u, off_slot_slot);
WNC_STATIC_ASSERT(offsetof(mavlink_wnc_slot_t, repeat) == SLOT_BASE + 2u, off_slot_repeat);
WNC_STATIC_ASSERT(offsetof(mavlink_wnc_slot_t, n_slots) == SLOT_BASE + 3u, off_slot_nslots);
WNC_STATIC_ASSERT(offsetof(mavlink_wnc_group_t, cycle) == OFF_CYCLE, off_group_cycle);
WNC_STATIC_ASSERT(offsetof(mavlink_wnc_group_t, link_id) == GROUP_BASE, off_group_link);
WNC_STATIC_ASSERT(offsetof(mavlink_wnc_group_t, slot) == GROUP_BASE + 1u, off_group_slot);
WNC_STATIC_ASSERT(offsetof(mavlink_wnc_group_t, repeat) == GROUP_BASE + 2u, off_group_repeat);
WNC_STATIC_ASSERT(offsetof(mavlink_wnc_group_t, n_slots) == GROUP_BASE + 3u, off_group_nslots);
WNC_STATIC_ASSERT(offsetof(mavlink_wnc_group_t, n_values) == GROUP_NVALUES, off_group_nvalues);
WNC_STATIC_ASSERT(offsetof(mavlink_wnc_group_t, values) == GROUP_VALUES, off_group_values);
WNC_STATIC_ASSERT(offsetof(mavlink_wnc_done_t, cycle) == OFF_CYCLE, off_done_cycle);
WNC_STATIC_ASSERT(offsetof(mavlink_wnc_done_t, link_id) == DONE_BASE, off_done_link);
WNC_STATIC_ASSERT(offsetof(mavlink_wnc_done_t, repeat) == DONE_BASE + 1u, off_done_repeat);
WNC_STATIC_ASSERT(offsetof(mavlink_wnc_done_t, n_slots) == DONE_BASE + 2u, off_done_nslots);
/* Frame kind = message id - WNC_MSG_ID_SLOT. */
WNC_STATIC_ASSERT(WNC_MSG_ID_SLOT + WNC_FRAME_SLOT == WNC_MSG_ID_SLOT, kind_slot);
WNC_STATIC_ASSERT(WNC_MSG_ID_SLOT + WNC_FRAME_DONE == WNC_MSG_ID_DONE, kind_done);
WNC_STATIC_ASSERT(WNC_MSG_ID_SLOT + WNC_FRAME_GROUP == WNC_MSG_ID_GROUP, kind_group);

/* MAVLink 2 header layout (byte 0 is STX). */
#define HDR_LEN 1u
#define HDR_INCOMPAT 2u
#define HDR_COMPAT 3u
#define HDR_SEQ 4u
#define HDR_SYSID 5u
#define HDR_COMPID 6u
#define HDR_MSGID 7u
#define INCOMPAT_SIGNED 0x01u

enum dec_state { ST_IDLE = 0, ST_FRAME = 1, ST_SKIP = 2 };

static WNCI_NOINLINE void put_u32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)(v & 0xFFu);
    p[1] = (uint8_t)((v >> 8) & 0xFFu);
    p[2] = (uint8_t)((v >> 16) & 0xFFu);
    p[3] = (uint8_t)((v >> 24) & 0xFFu);
}

static WNCI_NOINLINE uint32_t get_u32(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) |
           ((uint32_t)p[3] << 24);
}

static void put_f32(uint8_t *p, float v)
{
    uint32_t u;
    memcpy(&u, &v, sizeof u);
    put_u32(p, u);
}

static float get_f32(const uint8_t *p)
{
    uint32_t u = get_u32(p);
    float v;
    memcpy(&v, &u, sizeof v);
    return v;
}


/* Message table of the dialect by frame kind (message id - WNC_MSG_ID_SLOT): payload length
 * (WNC_GROUP: the longest this build buffers) and CRC_EXTRA; 0 length for an unknown id.
 * if/else, not switch: gcc turns a switch into a lookup table, which avr-gcc keeps in RAM. */
static uint8_t msg_len(uint32_t msgid)
{
    uint32_t kind = msgid - WNC_MSG_ID_SLOT;
    if (kind == (uint32_t)WNC_FRAME_SLOT) {
        return (uint8_t)MAVLINK_MSG_ID_WNC_SLOT_LEN;
    }
    if (kind == (uint32_t)WNC_FRAME_DONE) {
        return (uint8_t)MAVLINK_MSG_ID_WNC_DONE_LEN;
    }
#if WNC_MAX_GROUP > 1
    return (kind == (uint32_t)WNC_FRAME_GROUP) ? (uint8_t)WNC_GROUP_PAYLOAD_LEN : 0u;
#else
    return 0u; /* no group support: WNC_GROUP is a foreign message here */
#endif
}

static uint8_t msg_crc_extra(uint8_t kind)
{
    if (kind == (uint8_t)WNC_FRAME_SLOT) {
        return (uint8_t)MAVLINK_MSG_ID_WNC_SLOT_CRC;
    }
    return (kind == (uint8_t)WNC_FRAME_DONE) ? (uint8_t)MAVLINK_MSG_ID_WNC_DONE_CRC
                                             : (uint8_t)MAVLINK_MSG_ID_WNC_GROUP_CRC;
}

/* X.25 CRC-16 (MAVLink's crc_accumulate(), poly 0x8408 reflected, init 0xFFFF) of one byte, or
 * the platform's equivalent (the WNC_CRC16_STEP hook of wnc_config.h: at one frame in and one out
 * per tick the CRC is a visible share of an AVR node's CPU load). tests/c check the frames against
 * pymavlink's bytes on every target. */
#ifdef WNC_CRC16_STEP
#define CRC_STEP(crc, byte) WNC_CRC16_STEP(crc, byte)
#else
#define CRC_STEP(crc, byte) crc_accumulate((byte), &(crc))
#endif

/* CRC of a frame in `frame`: bytes 1 .. header + payload, then CRC_EXTRA (one CRC step in the
 * code: the extra byte is the loop's last). */
static uint16_t frame_crc(const uint8_t *frame, uint8_t payload_len, uint8_t crc_extra)
{
    uint16_t crc = X25_INIT_CRC;
    const uint8_t *p = &frame[1];
    uint8_t left = (uint8_t)(WNC_MAVLINK_HEADER_LEN + payload_len); /* header - STX + payload + 1 */
    uint8_t b;
    do {
        b = (left == 1u) ? crc_extra : *p++;
        CRC_STEP(crc, b);
    } while (--left != 0u);
    return crc;
}

#if WNC_WITH_SIGNING
/* 48-bit signature of a frame (MAVLink 2 signing spec): SHA-256(key | frame up to and
 * including link_id and timestamp), first 6 bytes. `frame` holds header+payload+crc+link+ts. */
static void signature48(const uint8_t *key, const uint8_t *frame, uint8_t upto, uint8_t out[6])
{
    wnci_sha256_t ctx;
    wnci_sha256_init(&ctx);
    wnci_sha256_update(&ctx, key, 32u);
    wnci_sha256_update(&ctx, frame, upto);
    wnci_sha256_final48(&ctx, out);
}
#endif

static int encode(const wnc_frame_t *f, uint8_t incompat, uint8_t *buf, size_t cap, size_t *len)
{
    uint8_t payload[WNC_MAX_PAYLOAD_LEN];
    uint8_t plen;
    uint8_t i;
    uint8_t kind;
    uint8_t n_values;
    uint8_t *p;
    const float *v;
    uint32_t msgid;
    uint16_t crc;
    size_t total;
    if ((f == NULL) || (buf == NULL) || (len == NULL) || (f->kind > (uint8_t)WNC_FRAME_GROUP)) {
        return WNC_E_ARG;
    }
    kind = f->kind;
    /* No clearing of `payload`: every kind writes each of its bytes below plen (cycle, its
     * uint8 fields and its values), and nothing past plen is read. */
    put_u32(&payload[OFF_CYCLE], f->cycle);
    if (kind == (uint8_t)WNC_FRAME_DONE) {
        p = &payload[DONE_BASE];
        plen = (uint8_t)MAVLINK_MSG_ID_WNC_DONE_LEN;
        *p++ = f->link_id;
    } else {
        if (kind == (uint8_t)WNC_FRAME_SLOT) {
            p = &payload[SLOT_BASE];
            n_values = 1u;
            i = SLOT_VALUES;
            plen = (uint8_t)MAVLINK_MSG_ID_WNC_SLOT_LEN;
        } else {
#if WNC_MAX_GROUP > 1
            n_values = f->n_values;
            if ((n_values < 1u) || (n_values > WNC_MAX_GROUP)) {
                return WNC_E_ARG;
            }
            p = &payload[GROUP_BASE];
            payload[GROUP_NVALUES] = n_values;
            i = GROUP_VALUES;
            /* The values past n_values are zero: the untrimmed payload ends with the last. */
            plen = (uint8_t)(GROUP_VALUES + 4u * n_values);
#else
            return WNC_E_ARG; /* no group support */
#endif
        }
        *p++ = f->link_id;
        *p++ = f->slot;
        for (v = f->value; n_values > 0u; --n_values) {
            put_f32(&payload[i], *v++);
            i = (uint8_t)(i + 4u);
        }
    }
    p[0] = f->repeat;
    p[1] = f->n_slots;
    /* MAVLink 2 payload truncation: drop trailing zero bytes, keep at least one. */
    msgid = WNC_MSG_ID_SLOT + kind;
#if WNC_MAX_GROUP > 1
    /* A pointer walk: avr-gcc recomputes &payload[plen - 1] per byte in the indexed form below
     * (16 AVR cycles a byte, 8 this way); it pays where a group's trailing zero values are
     * trimmed, and costs 6 B of flash, which the thesis-layout build's budget has not. */
    p = &payload[plen];
    while ((plen > 1u) && (*--p == 0u)) {
        --plen;
    }
#else
    while ((plen > 1u) && (payload[plen - 1u] == 0u)) {
        --plen;
    }
#endif
    total = (size_t)WNC_MAVLINK_HEADER_LEN + plen + 2u +
            (((incompat & INCOMPAT_SIGNED) != 0u) ? WNC_MAVLINK_SIGNATURE_LEN : 0u);
    if (cap < total) {
        return WNC_E_NOSPACE;
    }
    buf[0] = (uint8_t)WNC_MAVLINK_STX;
    buf[HDR_LEN] = plen;
    buf[HDR_INCOMPAT] = incompat;
    buf[HDR_COMPAT] = 0u;
    buf[HDR_SEQ] = f->seq;
    buf[HDR_SYSID] = f->sysid;
    buf[HDR_COMPID] = f->compid;
    buf[HDR_MSGID] = (uint8_t)(msgid & 0xFFu);
    buf[HDR_MSGID + 1u] = (uint8_t)((msgid >> 8) & 0xFFu);
    buf[HDR_MSGID + 2u] = (uint8_t)((msgid >> 16) & 0xFFu);
    memcpy(&buf[WNC_MAVLINK_HEADER_LEN], payload, plen);
    crc = frame_crc(buf, plen, msg_crc_extra(kind));
    buf[WNC_MAVLINK_HEADER_LEN + plen] = (uint8_t)(crc & 0xFFu);
    buf[WNC_MAVLINK_HEADER_LEN + plen + 1u] = (uint8_t)(crc >> 8);
    *len = total;
    return WNC_OK;
}

int wnc_encode(const wnc_frame_t *f, uint8_t *buf, size_t cap, size_t *len)
{
    return encode(f, 0u, buf, cap, len);
}

#if WNC_WITH_SIGNING
int wnc_encode_signed(const wnc_frame_t *f, wnc_signing_t *sign, uint8_t *buf, size_t cap,
                      size_t *len)
{
    int rc;
    uint8_t base;
    uint8_t i;
    if ((sign == NULL) || (sign->secret_key == NULL)) {
        return WNC_E_ARG;
    }
    rc = encode(f, (uint8_t)INCOMPAT_SIGNED, buf, cap, len);
    if (rc != WNC_OK) {
        return rc;
    }
    base = (uint8_t)(*len - WNC_MAVLINK_SIGNATURE_LEN);
    buf[base] = sign->link_id;
    for (i = 0u; i < 6u; ++i) {
        buf[base + 1u + i] = (uint8_t)((sign->timestamp >> (8u * i)) & 0xFFu);
    }
    signature48(sign->secret_key, buf, (uint8_t)(base + 7u), &buf[base + 7u]);
    sign->timestamp++;
    return WNC_OK;
}
#endif

void wnc_dec_init(wnc_dec_t *d)
{
    if (d != NULL) {
        memset(d, 0, sizeof *d);
        d->state = (uint8_t)ST_IDLE;
    }
}

#if WNC_WITH_SIGNING
void wnc_dec_set_signing(wnc_dec_t *d, wnc_signing_t *signing)
{
    if (d != NULL) {
        d->signing = signing;
    }
}

/* Verify the signature of the complete frame in d->buf and its timestamp against its stream's
 * replay state. Returns the stream's index in d->signing->stream (n_streams: a new stream) and
 * its timestamp in *ts, or -1 if the frame must be rejected. Changes nothing: signature_commit()
 * records the frame once it is accepted. */
static int signature_check(const wnc_dec_t *d, uint8_t plen, uint64_t *ts)
{
    const wnc_signing_t *sg = d->signing;
    uint8_t base = (uint8_t)(WNC_MAVLINK_HEADER_LEN + plen + 2u);
    uint8_t sig[6];
    uint8_t diff = 0u;
    uint8_t i;
    *ts = 0u;
    if ((sg == NULL) || (sg->secret_key == NULL)) {
        return -1;
    }
    for (i = 0u; i < 6u; ++i) {
        *ts |= (uint64_t)d->buf[base + 1u + i] << (8u * i);
    }
    signature48(sg->secret_key, d->buf, (uint8_t)(base + 7u), sig);
    /* Constant time (no early exit): the time taken does not tell how many bytes matched. */
    for (i = 0u; i < 6u; ++i) {
        diff = (uint8_t)(diff | (sig[i] ^ d->buf[base + 7u + i]));
    }
    if (diff != 0u) {
        return -1;
    }
    for (i = 0u; i < sg->n_streams; ++i) {
        const wnc_sign_stream_t *st = &sg->stream[i];
        if ((st->sysid == d->buf[HDR_SYSID]) && (st->compid == d->buf[HDR_COMPID]) &&
            (st->link_id == d->buf[base])) {
            return (*ts > st->timestamp) ? (int)i : -1;
        }
    }
    if ((sg->n_streams >= WNC_SIGN_STREAMS) ||
        (*ts + WNC_SIGN_NEW_STREAM_LIMIT < sg->timestamp)) {
        return -1;
    }
    return (int)sg->n_streams;
}

/* Record an accepted signed frame of stream `idx` (from signature_check()) with timestamp ts;
 * link_id is the frame's signature link id (read before on_frame() zero-extends the payload). */
static void signature_commit(wnc_dec_t *d, uint8_t link_id, int idx, uint64_t ts)
{
    wnc_signing_t *sg = d->signing;
    wnc_sign_stream_t *st = &sg->stream[idx];
    if ((uint8_t)idx == sg->n_streams) {
        st->sysid = d->buf[HDR_SYSID];
        st->compid = d->buf[HDR_COMPID];
        st->link_id = link_id;
        sg->n_streams++;
    }
    st->timestamp = ts;
    if (ts > sg->timestamp) {
        sg->timestamp = ts;
    }
}
#endif

static WNCI_NOINLINE uint32_t msgid_of(const uint8_t *frame)
{
    return (uint32_t)frame[HDR_MSGID] | ((uint32_t)frame[HDR_MSGID + 1u] << 8) |
           ((uint32_t)frame[HDR_MSGID + 2u] << 16);
}

/* Header complete (d->idx == 10): decide how many bytes the frame has, or reject it.
 * on_frame() runs once per frame and stays out of line, so that the per-byte path
 * of wnc_dec_push() needs few registers (no long prologue per byte on AVR). */
static int on_header(wnc_dec_t *d)
{
    uint8_t plen = d->buf[HDR_LEN];
    uint8_t incompat = d->buf[HDR_INCOMPAT];
    uint32_t msgid = msgid_of(d->buf);
    uint8_t maxlen = msg_len(msgid);
    uint16_t sig = ((incompat & INCOMPAT_SIGNED) != 0u) ? (uint16_t)WNC_MAVLINK_SIGNATURE_LEN : 0u;
    if (maxlen == 0u) {
        /* Foreign message: skip its declared length (payload, CRC, signature) to stay in sync. */
        d->skip = (uint16_t)(plen + 2u + sig);
        d->state = (uint8_t)((d->skip > 0u) ? ST_SKIP : ST_IDLE);
        wnci_count(&d->cnt.unknown_id);
        return WNC_REJ_UNKNOWN_ID;
    }
    if ((incompat & (uint8_t)~INCOMPAT_SIGNED) != 0u) {
        d->state = (uint8_t)ST_IDLE;
        wnci_count(&d->cnt.bad_incompat);
        return WNC_REJ_INCOMPAT;
    }
    if ((plen == 0u) || (plen > maxlen)) {
        d->state = (uint8_t)ST_IDLE;
        wnci_count(&d->cnt.bad_length);
        return WNC_REJ_BAD_LENGTH;
    }
#if WNC_WITH_SIGNING
    d->need = (uint8_t)(WNC_MAVLINK_HEADER_LEN + plen + 2u + sig);
#else
    if (sig != 0u) {
        /* Signed frame, no signing code: skip it whole, count it as unsupported. */
        d->skip = (uint16_t)(plen + 2u + sig);
        d->state = (uint8_t)ST_SKIP;
        wnci_count(&d->cnt.bad_incompat);
        return WNC_REJ_INCOMPAT;
    }
    d->need = (uint8_t)(WNC_MAVLINK_HEADER_LEN + plen + 2u);
#endif
    return 0;
}

/* Frame complete: check CRC, signature and fields, fill *out. */
static WNCI_NOINLINE int on_frame(wnc_dec_t *d, wnc_frame_t *out)
{
    uint8_t plen = d->buf[HDR_LEN];
    uint32_t msgid = msgid_of(d->buf);
    /* A WNC id (on_header() checked it): the frame kind is the id's offset. */
    const uint8_t kind = (uint8_t)(msgid - WNC_MSG_ID_SLOT);
    uint8_t *const p = &d->buf[WNC_MAVLINK_HEADER_LEN]; /* the payload, in place */
    uint16_t crc = frame_crc(d->buf, plen, msg_crc_extra(kind));
    uint16_t rx_crc;
    const uint8_t *q;
    uint8_t link;
    uint8_t n_slots;
    uint8_t slot = 0u;
    uint8_t repeat;
    uint8_t n_values = 0u;
    uint8_t voff = GROUP_VALUES;
    uint8_t i;
#if WNC_WITH_SIGNING
    const int is_signed = (d->buf[HDR_INCOMPAT] & INCOMPAT_SIGNED) != 0u;
    uint64_t ts = 0u;
    int stream = -1;
    uint8_t sig_link;
#endif
    d->state = (uint8_t)ST_IDLE;
    rx_crc = (uint16_t)((uint16_t)d->buf[WNC_MAVLINK_HEADER_LEN + plen] |
                        (uint16_t)((uint16_t)d->buf[WNC_MAVLINK_HEADER_LEN + plen + 1u] << 8));
    if (crc != rx_crc) {
        wnci_count(&d->cnt.bad_crc);
        return WNC_REJ_BAD_CRC;
    }
#if WNC_WITH_SIGNING
    if (is_signed) {
        stream = signature_check(d, plen, &ts);
    }
    if (is_signed ? (stream < 0) : (d->signing != NULL)) {
        wnci_count(&d->cnt.bad_signature);
        return WNC_REJ_SIGNATURE;
    }
#endif
    /* Zero-extend the (possibly truncated) payload in place, over the CRC bytes already read
     * (the buffer holds a full payload: WNC_FRAME_MAX_LEN), check the fields, then fill *out. */
#if WNC_WITH_SIGNING
    sig_link = d->buf[WNC_MAVLINK_HEADER_LEN + plen + 2u]; /* before the zeros cover it */
#endif
    memset(&p[plen], 0, (size_t)(WNC_MAX_PAYLOAD_LEN - plen)); /* plen <= it: on_header() */
    q = &p[DONE_BASE];
    if (kind == (uint8_t)WNC_FRAME_SLOT) {
        q = &p[SLOT_BASE];
        n_values = 1u;
        voff = SLOT_VALUES;
    }
#if WNC_MAX_GROUP > 1
    else if (kind == (uint8_t)WNC_FRAME_GROUP) {
        n_values = p[GROUP_NVALUES];
    }
#endif
    link = *q++;
    if (kind != (uint8_t)WNC_FRAME_DONE) {
        slot = *q++;
    }
    repeat = q[0];
    n_slots = q[1];
    if ((n_slots < 1u) || (n_slots > WNC_MAX_SIGNALS) || (slot >= n_slots) ||
        (repeat >= WNC_MAX_REPEATS)
#if WNC_MAX_GROUP > 1
        || ((kind == (uint8_t)WNC_FRAME_GROUP) && ((n_values < 1u) || (n_values > WNC_MAX_GROUP)))
#endif
    ) {
        wnci_count(&d->cnt.slot_out_of_range);
        return WNC_REJ_SLOT_RANGE;
    }
#if WNC_MAX_GROUP > 1
    /* A group frame carries nothing past its n_values values (the encoder trims those zeros). */
    if ((kind == (uint8_t)WNC_FRAME_GROUP) && (plen > GROUP_VALUES + 4u * n_values)) {
        wnci_count(&d->cnt.bad_length);
        return WNC_REJ_BAD_LENGTH;
    }
#endif
#if WNC_WITH_SIGNING
    if (is_signed) { /* accepted: only now the replay state moves */
        signature_commit(d, sig_link, stream, ts);
    }
#endif
#if WNC_MAX_GROUP == 1
    /* Whole struct (padding too: callers may compare frames with memcmp). A grouped build
     * clears only what the fields below leave (a group of 6 makes the struct 37 B on AVR);
     * here that would cost 22 B of the core's flash budget for ~50 cycles a frame. */
    memset(out, 0, sizeof *out);
#endif
    out->n_slots = n_slots;
    out->slot = slot;
    out->repeat = repeat;
    out->n_values = n_values;
    out->kind = kind;
    out->cycle = get_u32(&p[OFF_CYCLE]);
    out->link_id = link;
    for (i = 0u; i < n_values; ++i) {
        out->value[i] = get_f32(&p[voff]);
        voff = (uint8_t)(voff + 4u);
    }
    out->seq = d->buf[HDR_SEQ];
    out->sysid = d->buf[HDR_SYSID];
    out->compid = d->buf[HDR_COMPID];
#if WNC_MAX_GROUP > 1
    /* The values past n_values zero, and the struct's tail padding (none on AVR), so that
     * callers may compare frames with memcmp, as after a clear of the whole struct. */
    memset(&out->value[n_values], 0, (size_t)(WNC_MAX_GROUP - n_values) * sizeof(float));
    memset(&out->compid + 1, 0, sizeof *out - (offsetof(wnc_frame_t, compid) + 1u));
#endif
    wnci_count(&d->cnt.frames_ok);
    return 1;
}

size_t wnc_dec_push_bytes(wnc_dec_t *d, const uint8_t *bytes, size_t n, wnc_frame_t *out,
                          int *result)
{
    size_t i = 0u;
    size_t k;
    if ((d == NULL) || (out == NULL) || (result == NULL) || ((bytes == NULL) && (n > 0u))) {
        if (result != NULL) {
            *result = WNC_E_ARG;
        }
        return 0u;
    }
    *result = 0;
    /* Bytes inside a frame are copied in runs up to the next point where the frame must be
     * looked at (end of the header, end of the frame); the CRC is computed once per frame in
     * on_frame(). So the per-byte cost is a copy, not a call and a CRC step. */
    while (i < n) {
        switch (d->state) {
        case ST_SKIP:
            k = n - i;
            if (k > d->skip) {
                k = d->skip;
            }
            d->skip = (uint16_t)(d->skip - k);
            i += k;
            if (d->skip == 0u) {
                d->state = (uint8_t)ST_IDLE;
            }
            break;
        case ST_FRAME:
            WNC_ASSERT(d->idx < d->need);
            k = (size_t)((d->idx < WNC_MAVLINK_HEADER_LEN) ? WNC_MAVLINK_HEADER_LEN : d->need) -
                d->idx;
            if (k > n - i) {
                k = n - i;
            }
            memcpy(&d->buf[d->idx], &bytes[i], k);
            d->idx = (uint8_t)(d->idx + k);
            i += k;
            if (d->idx == WNC_MAVLINK_HEADER_LEN) {
                *result = on_header(d);
                if (*result != 0) {
                    return i;
                }
            } else if (d->idx == d->need) {
                *result = on_frame(d, out);
                return i;
            }
            break;
        default:
            if (bytes[i] == (uint8_t)WNC_MAVLINK_STX) {
                d->buf[0] = bytes[i];
                d->idx = 1u;
                d->need = (uint8_t)WNC_FRAME_MAX_LEN; /* until the header says otherwise */
                d->state = (uint8_t)ST_FRAME;
            } else {
                wnci_count(&d->cnt.bytes_discarded);
            }
            ++i;
            break;
        }
    }
    return i;
}

int wnc_dec_push(wnc_dec_t *d, uint8_t byte, wnc_frame_t *out)
{
    int result;
    (void)wnc_dec_push_bytes(d, &byte, 1u, out, &result);
    return result;
}
