/* test_codec.c — MAVLink 2 framing: byte-for-byte against pymavlink vectors, rejections. */
#include <string.h>

#include "wnc_codec.h"
#include "wnc_test.h"
#include "wnci_sha256.h"
#include "wnc_vectors.h"

/* Length of a WNC_SLOT frame with nothing trimmed (unsigned). */
#define SLOT_FRAME_LEN (WNC_MAVLINK_HEADER_LEN + WNC_SLOT_PAYLOAD_LEN + 2u)

static wnc_frame_t frame_of(const wv_frame_t *v)
{
    wnc_frame_t f;
    memset(&f, 0, sizeof f);
    f.kind = v->kind;
    f.seq = v->seq;
    f.sysid = v->sysid;
    f.compid = v->compid;
    f.link_id = v->link_id;
    f.slot = v->slot;
    f.repeat = v->repeat;
    f.n_slots = v->n_slots;
    f.cycle = v->cycle;
    f.n_values = v->n_values;
    memcpy(f.value, v->value_bits, (size_t)(v->n_values > 0u ? v->n_values : 1u) * sizeof(float));
    return f;
}

/* Feed a whole buffer; return the last non-zero result (1, or a rejection), 0 if none. */
static int feed(wnc_dec_t *d, const uint8_t *b, size_t n, wnc_frame_t *out, int *frames)
{
    size_t i;
    int last = 0;
    int rc;
    *frames = 0;
    for (i = 0u; i < n; ++i) {
        rc = wnc_dec_push(d, b[i], out);
        if (rc != 0) {
            last = rc;
        }
        if (rc == 1) {
            (*frames)++;
        }
    }
    return last;
}

static void test_vectors(void)
{
    size_t i;
    wv_frame_t v;
    wv_reject_t r;
    uint8_t buf[WNC_FRAME_MAX_LEN];
    size_t len = 0u;
    wnc_dec_t d;
    wnc_frame_t f;
    wnc_frame_t g;
    int frames;
    int rc;
    uint32_t bits;
    wnc_dec_init(&d);
    for (i = 0u; i < WV_N_FRAMES; ++i) {
        WT_LOAD(&v, &wv_frames[i]);
        f = frame_of(&v);
        /* Encoder == pymavlink, byte for byte (tests/vectors/frames.json). */
        CHECK(wnc_encode(&f, buf, sizeof buf, &len) == WNC_OK);
        CHECK(len == v.len);
        CHECK(memcmp(buf, v.bytes, v.len) == 0);
        /* Decoder parses pymavlink's bytes into the same fields. */
        CHECK(feed(&d, v.bytes, v.len, &g, &frames) == 1);
        CHECK(frames == 1);
        CHECK(g.kind == v.kind && g.cycle == v.cycle && g.link_id == v.link_id);
        CHECK(g.slot == v.slot && g.repeat == v.repeat && g.n_slots == v.n_slots);
        CHECK(g.seq == v.seq && g.sysid == v.sysid && g.compid == v.compid);
        CHECK(g.n_values == v.n_values);
        memcpy(&bits, &g.value[0], sizeof bits);
        CHECK(bits == v.value_bits[0]);
        CHECK(memcmp(g.value, v.value_bits, (size_t)v.n_values * sizeof(float)) == 0);
    }
    CHECK(d.cnt.frames_ok == WV_N_FRAMES);
    for (i = 0u; i < WV_N_REJECTS; ++i) {
        uint32_t c[5];
        WT_LOAD(&r, &wv_rejects[i]);
        wnc_dec_init(&d);
        rc = feed(&d, r.bytes, r.len, &g, &frames);
        CHECK(rc == r.expect);
        CHECK(frames == 0);
        if (rc != r.expect) {
            WT_PRINTF("codec: reject vector %u: got %d, expected %d\n", (unsigned)i, rc, r.expect);
        }
        /* Exactly the named counter incremented, by one. */
        c[0] = d.cnt.bad_crc;
        c[1] = d.cnt.bad_length;
        c[2] = d.cnt.unknown_id;
        c[3] = d.cnt.slot_out_of_range;
        c[4] = d.cnt.bad_incompat;
        CHECK(c[r.counter] == 1u);
        CHECK(c[0] + c[1] + c[2] + c[3] + c[4] == 1u && d.cnt.frames_ok == 0u);
    }
}

static void test_rejections(void)
{
    wnc_frame_t f;
    wnc_frame_t g;
    wnc_dec_t d;
    uint8_t buf[WNC_FRAME_MAX_LEN + 8u];
    uint8_t two[2u * WNC_FRAME_MAX_LEN];
    size_t len = 0u;
    size_t len2 = 0u;
    int frames;
    memset(&f, 0, sizeof f);
    f.kind = WNC_FRAME_SLOT;
    f.cycle = 7u;
    f.value[0] = 1.25f;
    f.link_id = 3u;
    f.slot = 2u;
    f.repeat = 1u;
    f.n_slots = 6u;
    /* Buffer too small: nothing written. */
    buf[0] = 0xAAu;
    CHECK(wnc_encode(&f, buf, SLOT_FRAME_LEN - 1u, &len) == WNC_E_NOSPACE);
    CHECK(buf[0] == 0xAAu);
    CHECK(wnc_encode(&f, buf, sizeof buf, &len) == WNC_OK);
    CHECK(len == SLOT_FRAME_LEN);
    /* Slot out of range (slot >= n_slots): valid CRC, rejected and counted. */
    f.slot = 6u;
    CHECK(wnc_encode(&f, buf, sizeof buf, &len) == WNC_OK);
    wnc_dec_init(&d);
    CHECK(feed(&d, buf, len, &g, &frames) == WNC_REJ_SLOT_RANGE);
    CHECK(d.cnt.slot_out_of_range == 1u && frames == 0);
    f.slot = 0u;
    f.n_slots = (uint8_t)(WNC_MAX_SIGNALS + 1);
    CHECK(wnc_encode(&f, buf, sizeof buf, &len) == WNC_OK);
    CHECK(feed(&d, buf, len, &g, &frames) == WNC_REJ_SLOT_RANGE);
    CHECK(d.cnt.slot_out_of_range == 2u);
    /* Truncated payload (n_slots = 0, repeat = 0 trimmed): length accepted and zero-extended,
     * then rejected because n_slots = 0. */
    f.n_slots = 0u;
    f.repeat = 0u;
    CHECK(wnc_encode(&f, buf, sizeof buf, &len) == WNC_OK);
    CHECK(buf[1] == 9u); /* payload 12 bytes minus three trailing zeros */
    CHECK(feed(&d, buf, len, &g, &frames) == WNC_REJ_SLOT_RANGE);
    CHECK(d.cnt.bad_length == 0u && d.cnt.bad_crc == 0u);
    /* Wrong length: the header says 13 > 12 for WNC_SLOT. */
    f.n_slots = 6u;
    CHECK(wnc_encode(&f, buf, sizeof buf, &len) == WNC_OK);
    buf[1] = 13u;
    CHECK(feed(&d, buf, len, &g, &frames) == WNC_REJ_BAD_LENGTH);
    CHECK(d.cnt.bad_length == 1u);
    buf[1] = 0u;
    CHECK(feed(&d, buf, len, &g, &frames) == WNC_REJ_BAD_LENGTH);
    CHECK(d.cnt.bad_length == 2u);
    /* Unknown id (HEARTBEAT, id 0) is skipped whole, and the frame after it still decodes. */
    wnc_dec_init(&d);
    CHECK(wnc_encode(&f, buf, sizeof buf, &len) == WNC_OK);
    buf[7] = 0u;
    buf[8] = 0u;
    buf[9] = 0u;
    memcpy(two, buf, len);
    CHECK(wnc_encode(&f, buf, sizeof buf, &len2) == WNC_OK);
    memcpy(two + len, buf, len2);
    CHECK(feed(&d, two, len + len2, &g, &frames) == 1);
    CHECK(frames == 1 && d.cnt.unknown_id == 1u && d.cnt.bytes_discarded == 0u);
    /* Unsupported incompat flag. */
    CHECK(wnc_encode(&f, buf, sizeof buf, &len) == WNC_OK);
    buf[2] = 0x02u;
    CHECK(feed(&d, buf, len, &g, &frames) == WNC_REJ_INCOMPAT);
    CHECK(d.cnt.bad_incompat == 1u);
#if !WNC_WITH_SIGNING
    /* A signed frame without signing support: skipped, counted, next frame decodes. */
    wnc_dec_init(&d);
    CHECK(wnc_encode(&f, buf, sizeof buf, &len) == WNC_OK);
    buf[2] = 0x01u;
    memcpy(two, buf, len);
    memset(two + len, 0x5A, WNC_MAVLINK_SIGNATURE_LEN);
    CHECK(feed(&d, two, len + WNC_MAVLINK_SIGNATURE_LEN, &g, &frames) == WNC_REJ_INCOMPAT);
    CHECK(d.cnt.bad_incompat == 1u);
    CHECK(wnc_encode(&f, buf, sizeof buf, &len) == WNC_OK);
    CHECK(feed(&d, buf, len, &g, &frames) == 1);
#endif
    /* Garbage before a frame is counted as discarded. */
    wnc_dec_init(&d);
    two[0] = 0x11u;
    two[1] = 0x22u;
    two[2] = 0x33u;
    CHECK(wnc_encode(&f, two + 3, sizeof two - 3u, &len) == WNC_OK);
    CHECK(feed(&d, two, len + 3u, &g, &frames) == 1);
    CHECK(d.cnt.bytes_discarded == 3u);
    /* Completion frame round trip. */
    memset(&f, 0, sizeof f);
    f.kind = WNC_FRAME_DONE;
    f.cycle = 0xFFFFFFFFul;
    f.link_id = 9u;
    f.repeat = 1u;
    f.n_slots = 8u;
    CHECK(wnc_encode(&f, buf, sizeof buf, &len) == WNC_OK);
    CHECK(len == WNC_MAVLINK_HEADER_LEN + WNC_DONE_PAYLOAD_LEN + 2u);
    CHECK(feed(&d, buf, len, &g, &frames) == 1);
    CHECK(g.kind == WNC_FRAME_DONE && g.cycle == 0xFFFFFFFFul && g.link_id == 9u);
    CHECK(g.repeat == 1u && g.n_slots == 8u && g.slot == 0u);
    f.kind = 5u;
    CHECK(wnc_encode(&f, buf, sizeof buf, &len) == WNC_E_ARG);
    CHECK(wnc_dec_push(NULL, 0u, &g) == WNC_E_ARG);
    CHECK(wnc_dec_push(&d, 0u, NULL) == WNC_E_ARG);
}

#if WNC_WITH_SIGNING
static void test_signing(void)
{
    static const uint8_t key[32] = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10};
    static const uint8_t other[32] = {9, 9, 9};
    wnc_signing_t stx = {key, 1000u, 3u, 0u, {{0u, 0u, 0u, 0u}}};
    wnc_signing_t srx = {key, 0u, 0u, 0u, {{0u, 0u, 0u, 0u}}};
    wnc_signing_t sbad = {other, 0u, 0u, 0u, {{0u, 0u, 0u, 0u}}};
    wnc_frame_t f;
    wnc_frame_t g;
    wnc_dec_t d;
    uint8_t buf[WNC_FRAME_MAX_LEN];
    uint8_t old[WNC_FRAME_MAX_LEN];
    size_t len = 0u;
    int frames;
    memset(&f, 0, sizeof f);
    f.kind = WNC_FRAME_SLOT;
    f.n_slots = 2u;
    f.value[0] = 2.5f;
    CHECK(wnc_encode_signed(&f, &stx, buf, sizeof buf, &len) == WNC_OK);
    CHECK(len == SLOT_FRAME_LEN + WNC_MAVLINK_SIGNATURE_LEN && stx.timestamp == 1001u);
    memcpy(old, buf, len);
    wnc_dec_init(&d);
    wnc_dec_set_signing(&d, &srx);
    CHECK(feed(&d, buf, len, &g, &frames) == 1);
    CHECK(srx.timestamp == 1000u);
    /* Replay of the same frame: rejected. */
    CHECK(feed(&d, old, len, &g, &frames) == WNC_REJ_SIGNATURE);
    /* Wrong key: rejected. */
    CHECK(wnc_encode_signed(&f, &stx, buf, sizeof buf, &len) == WNC_OK);
    wnc_dec_set_signing(&d, &sbad);
    CHECK(feed(&d, buf, len, &g, &frames) == WNC_REJ_SIGNATURE);
    /* Unsigned frame while signatures are required: rejected. */
    wnc_dec_set_signing(&d, &srx);
    CHECK(wnc_encode(&f, buf, sizeof buf, &len) == WNC_OK);
    CHECK(feed(&d, buf, len, &g, &frames) == WNC_REJ_SIGNATURE);
    CHECK(d.cnt.bad_signature == 3u);
}

/* One signed frame of stream (sysid, link) with timestamp ts and n_slots (0: out of range) through
 * a fresh decoder sharing `rx`; returns wnc_dec_push()'s last code. */
static int signed_one(wnc_signing_t *rx, uint8_t sysid, uint8_t link, uint64_t ts, uint8_t n_slots,
                      int flip)
{
    static const uint8_t key[32] = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10};
    wnc_signing_t tx = {key, 0u, 0u, 0u, {{0u, 0u, 0u, 0u}}};
    wnc_frame_t f;
    wnc_frame_t g;
    wnc_dec_t d;
    uint8_t buf[WNC_FRAME_MAX_LEN];
    size_t len = 0u;
    int frames;
    memset(&f, 0, sizeof f);
    f.kind = WNC_FRAME_SLOT;
    f.n_slots = n_slots;
    f.sysid = sysid;
    f.compid = 1u;
    tx.timestamp = ts;
    tx.link_id = link;
    CHECK(wnc_encode_signed(&f, &tx, buf, sizeof buf, &len) == WNC_OK);
    if (flip == 1) {
        buf[len - 6u] ^= 0x80u; /* first signature byte */
    } else if (flip == 2) {
        buf[len - 1u] ^= 0x01u; /* last signature byte */
    }
    wnc_dec_init(&d);
    wnc_dec_set_signing(&d, rx);
    return feed(&d, buf, len, &g, &frames);
}

/* Issue 12 item 5: replay state per (sysid, compid, link id) stream in a fixed table; the
 * timestamp moves only for an accepted frame (not for an authentic frame rejected for range);
 * every signature byte is compared. */
static void test_signing_streams(void)
{
    static const uint8_t key[32] = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10};
    wnc_signing_t rx = {key, 0u, 0u, 0u, {{0u, 0u, 0u, 0u}}};
    uint8_t k;
    CHECK(signed_one(&rx, 1u, 0u, 1000u, 2u, 0) == 1);
    /* Another stream may be older than the newest accepted timestamp (within one minute). */
    CHECK(signed_one(&rx, 2u, 0u, 500u, 2u, 0) == 1);
    CHECK(rx.n_streams == 2u && rx.timestamp == 1000u);
    CHECK(signed_one(&rx, 2u, 0u, 500u, 2u, 0) == WNC_REJ_SIGNATURE); /* replay */
    CHECK(signed_one(&rx, 1u, 0u, 1000u, 2u, 0) == WNC_REJ_SIGNATURE); /* replay */
    /* The link id is part of the stream: same system, other link, same timestamp. */
    CHECK(signed_one(&rx, 1u, 9u, 1000u, 2u, 0) == 1);
    CHECK(rx.n_streams == 3u);
    /* Authentic but out of range: rejected for range, replay state unchanged. */
    CHECK(signed_one(&rx, 1u, 0u, 3000u, 0u, 0) == WNC_REJ_SLOT_RANGE);
    CHECK(rx.timestamp == 1000u && rx.stream[0].timestamp == 1000u);
    CHECK(signed_one(&rx, 1u, 0u, 2000u, 2u, 0) == 1);
    CHECK(rx.stream[0].timestamp == 2000u && rx.timestamp == 2000u);
    /* A flipped first or last signature byte: rejected, state unchanged. */
    CHECK(signed_one(&rx, 1u, 0u, 2500u, 2u, 1) == WNC_REJ_SIGNATURE);
    CHECK(signed_one(&rx, 1u, 0u, 2500u, 2u, 2) == WNC_REJ_SIGNATURE);
    CHECK(rx.stream[0].timestamp == 2000u);
    /* A new stream more than a minute older than the newest timestamp: rejected. */
    rx.timestamp = 2000u + WNC_SIGN_NEW_STREAM_LIMIT + 1u;
    CHECK(signed_one(&rx, 7u, 0u, 2000u, 2u, 0) == WNC_REJ_SIGNATURE);
    CHECK(signed_one(&rx, 7u, 0u, 2001u, 2u, 0) == 1);
    /* Fill the table: a further stream is rejected, the known ones go on. */
    for (k = 0u; rx.n_streams < WNC_SIGN_STREAMS; ++k) {
        CHECK(signed_one(&rx, (uint8_t)(100u + k), 0u, rx.timestamp, 2u, 0) == 1);
    }
    CHECK(signed_one(&rx, 200u, 0u, rx.timestamp + 1u, 2u, 0) == WNC_REJ_SIGNATURE);
    CHECK(rx.n_streams == WNC_SIGN_STREAMS);
    CHECK(signed_one(&rx, 1u, 0u, 2001u, 2u, 0) == 1);
}
#endif

#if WNC_WITH_SIGNING
/* The core's SHA-256 against the examples of FIPS 180-4 (first 48 bits of each digest):
 * one block, two blocks (56 B: the length word spills into a second block) and a million 'a'
 * fed in chunks of 7 B (updates that straddle block boundaries). */
static void test_sha256_fips(void)
{
    static const char abc[] = "abc";
    static const char two[] = "abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq";
    static const uint8_t d_abc[6] = {0xba, 0x78, 0x16, 0xbf, 0x8f, 0x01};
    static const uint8_t d_two[6] = {0x24, 0x8d, 0x6a, 0x61, 0xd2, 0x06};
    static const uint8_t d_empty[6] = {0xe3, 0xb0, 0xc4, 0x42, 0x98, 0xfc};
    static const uint8_t d_million[6] = {0xcd, 0xc7, 0x6e, 0x5c, 0x99, 0x14};
    uint8_t chunk[7];
    uint8_t out[6];
    wnci_sha256_t s;
    uint32_t left = 1000000ul;
    wnci_sha256_init(&s);
    wnci_sha256_update(&s, (const uint8_t *)abc, 3u);
    wnci_sha256_final48(&s, out);
    CHECK(memcmp(out, d_abc, 6u) == 0);
    wnci_sha256_init(&s);
    wnci_sha256_update(&s, (const uint8_t *)two, 56u);
    wnci_sha256_final48(&s, out);
    CHECK(memcmp(out, d_two, 6u) == 0);
    wnci_sha256_init(&s);
    wnci_sha256_update(&s, NULL, 0u);
    wnci_sha256_final48(&s, out);
    CHECK(memcmp(out, d_empty, 6u) == 0);
    memset(chunk, 'a', sizeof chunk);
    wnci_sha256_init(&s);
    while (left > 0u) {
        uint32_t n = left < sizeof chunk ? left : (uint32_t)sizeof chunk;
        wnci_sha256_update(&s, chunk, n);
        left -= n;
    }
    wnci_sha256_final48(&s, out);
    CHECK(memcmp(out, d_million, 6u) == 0);
}
#endif
/* WNC_GROUP: round trip of the longest group of this build, trailing-zero truncation of a short
 * group, the encoder's n_values range. */
static void test_group_frames(void)
{
    wnc_frame_t f;
    wnc_frame_t g;
    wnc_dec_t d;
    uint8_t buf[WNC_FRAME_MAX_LEN];
    size_t len = 0u;
    int frames;
    uint8_t i;
    memset(&f, 0, sizeof f);
    f.kind = WNC_FRAME_GROUP;
    f.cycle = 0x01020304ul;
    f.link_id = 2u;
    f.slot = 1u;
    f.repeat = 1u;
    f.n_slots = 2u;
    f.n_values = WNC_MAX_GROUP;
    for (i = 0u; i < WNC_MAX_GROUP; ++i) {
        f.value[i] = 0.5f + (float)i;
    }
    CHECK(wnc_encode(&f, buf, sizeof buf, &len) == WNC_OK);
    CHECK(len == WNC_MAVLINK_HEADER_LEN + WNC_GROUP_PAYLOAD_LEN + 2u);
    CHECK(len <= WNC_FRAME_MAX_LEN);
    wnc_dec_init(&d);
    CHECK(feed(&d, buf, len, &g, &frames) == 1 && frames == 1);
    CHECK(g.kind == WNC_FRAME_GROUP && g.n_values == WNC_MAX_GROUP && g.slot == 1u);
    CHECK(g.cycle == f.cycle && g.n_slots == 2u && g.repeat == 1u && g.link_id == 2u);
    CHECK(memcmp(g.value, f.value, sizeof f.value) == 0);
    /* Two values, the last 0.0: the payload is trimmed to the head and the first value. */
    f.n_values = 2u;
    f.value[1] = 0.0f;
    CHECK(wnc_encode(&f, buf, sizeof buf, &len) == WNC_OK);
    CHECK(buf[1] == WNC_GROUP_HEAD_LEN + 4u);
    CHECK(feed(&d, buf, len, &g, &frames) == 1);
    CHECK(g.n_values == 2u && g.value[0] == 0.5f && g.value[1] == 0.0f);
    /* Encoder: n_values 0 or beyond WNC_MAX_GROUP is an argument error. */
    f.n_values = 0u;
    CHECK(wnc_encode(&f, buf, sizeof buf, &len) == WNC_E_ARG);
    f.n_values = (uint8_t)(WNC_MAX_GROUP + 1);
    CHECK(wnc_encode(&f, buf, sizeof buf, &len) == WNC_E_ARG);
    /* A payload running past n_values (a foreign encoder's frame) is rejected as bad length:
     * checked with pymavlink-made frames in tests/protocol/test_groups.py. */
}

void test_codec(void)
{
    test_vectors();
    test_rejections();
    test_group_frames();
#if WNC_WITH_SIGNING
    test_sha256_fips();
    test_signing();
    test_signing_streams();
#endif
}
