/*
 * test_fuzz.c — robustness of the decoder and receiver against untrusted bytes: checks exactly
 * the guarantees listed in wnc_codec.h (no crash/UB: run under ASan+UBSan on the host; every
 * rejection increments exactly one counter; a frame is returned only if valid; mutated valid
 * frames are rejected).
 */
#include <string.h>

#include "wnc_codec.h"
#include "wnc_rx.h"
#include "wnc_test.h"
#include "wnc_test_dec.h"

static void random_frame(wnc_frame_t *f)
{
    uint32_t bits = wt_rand();
    memset(f, 0, sizeof *f);
    f->kind = (uint8_t)wt_below(2u);
    f->cycle = wt_rand();
    memcpy(&f->value[0], &bits, sizeof bits);
    f->n_slots = (uint8_t)(1u + wt_below(WNC_MAX_SIGNALS));
    f->slot = (f->kind == WNC_FRAME_SLOT) ? (uint8_t)wt_below(f->n_slots) : 0u;
    f->repeat = (uint8_t)wt_below(WNC_MAX_REPEATS);
    f->link_id = (uint8_t)wt_rand();
    f->seq = (uint8_t)wt_rand();
    f->sysid = (uint8_t)wt_rand();
    f->compid = (uint8_t)wt_rand();
}

/* Random byte streams: never a crash; returned codes consistent with the counters. */
static void fuzz_random_bytes(void)
{
    wnc_dec_t d;
    wnc_frame_t f;
    uint32_t n = 4000u * WT_SCALE;
    uint32_t i;
    uint32_t ok = 0u;
    uint32_t rej = 0u;
    int rc;
    wnc_dec_init(&d);
    for (i = 0u; i < n; ++i) {
        /* Bias towards STX and small lengths so that headers are actually parsed. */
        uint32_t r = wt_rand();
        uint8_t b = ((r & 7u) == 0u) ? (uint8_t)WNC_MAVLINK_STX : (uint8_t)(r >> 8);
        rc = wnc_dec_push(&d, b, &f);
        if (rc == 1) {
            ok++;
        } else if (rc < 0) {
            rej++;
        }
        CHECK(rc <= 1 && rc != WNC_E_ARG);
    }
    CHECK(ok == d.cnt.frames_ok);
    CHECK(rej == rejections(&d.cnt));
    CHECK(d.cnt.bytes_discarded > 0u && rej > 0u);
}

/* Every single-byte mutation (any position except STX, any new value) of a valid frame is
 * rejected, and a following valid frame still decodes (resynchronisation). */
static void fuzz_mutations(void)
{
    wnc_dec_t d;
    wnc_frame_t f;
    wnc_frame_t g;
    uint8_t good[WNC_FRAME_MAX_LEN];
    uint8_t bad[WNC_FRAME_MAX_LEN];
    size_t len = 0u;
    size_t glen = 0u;
    uint32_t trial;
    uint32_t accepted_bad = 0u;
    uint32_t recovered = 0u;
    uint32_t trials = 200u * WT_SCALE;
    for (trial = 0u; trial < trials; ++trial) {
        size_t pos;
        size_t i;
        uint8_t delta;
        uint32_t before;
        int got = 0;
        random_frame(&f);
        CHECK(wnc_encode(&f, bad, sizeof bad, &len) == WNC_OK);
        random_frame(&g);
        CHECK(wnc_encode(&g, good, sizeof good, &glen) == WNC_OK);
        pos = (size_t)(1u + wt_below((uint32_t)len - 1u));
        delta = (uint8_t)(1u + wt_below(255u));
        bad[pos] = (uint8_t)(bad[pos] ^ delta);
        wnc_dec_init(&d);
        before = rejections(&d.cnt);
        for (i = 0u; i < len; ++i) {
            if (wnc_dec_push(&d, bad[i], &f) == 1) {
                accepted_bad++;
            }
        }
        /* Flush a possibly pending frame (a length byte mutated upwards) with filler, then
         * send a valid frame: it must decode unless the filler was swallowed by a skip. */
        for (i = 0u; i < 300u; ++i) {
            (void)wnc_dec_push(&d, 0x00u, &f);
        }
        for (i = 0u; i < glen; ++i) {
            if (wnc_dec_push(&d, good[i], &f) == 1) {
                got = 1;
            }
        }
        recovered += (uint32_t)got;
        CHECK(rejections(&d.cnt) >= before + 1u || d.state != 0u);
    }
    CHECK(accepted_bad == 0u);
    CHECK(recovered == trials);
}

/* wnc_dec_push_bytes() over random chunks of a stream (valid, mutated and foreign frames,
 * garbage) gives the same results, frames and counters as wnc_dec_push() byte by byte. */
static void fuzz_chunked_equals_bytewise(void)
{
    static uint8_t stream[400]; /* small: the AVR builds of the suite have 2 KiB of RAM */
    wnc_dec_t one;
    wnc_dec_t many;
    wnc_frame_t f;
    wnc_frame_t g;
    size_t len = 0u;
    size_t n = 0u;
    size_t i = 0u;
    uint32_t trial;
    uint32_t frames = 0u;
    uint32_t trials = 60u * WT_SCALE;
#if WNC_WITH_SIGNING
    /* Signed frames too: both decoders verify them, each with its own timestamp state. */
    static const uint8_t key[32] = {9, 8, 7, 6, 5, 4, 3, 2, 1};
    wnc_signing_t stx = {key, 5000u, 1u, 0u, {{0u, 0u, 0u, 0u}}};
    wnc_signing_t s_one = {key, 0u, 0u, 0u, {{0u, 0u, 0u, 0u}}};
    wnc_signing_t s_many = {key, 0u, 0u, 0u, {{0u, 0u, 0u, 0u}}};
    uint32_t signed_ok = 0u; /* trials in which a signed frame was accepted */
#endif
    for (trial = 0u; trial < trials; ++trial) {
        int mismatch = 0;
        n = 0u;
        while (n + WNC_FRAME_MAX_LEN + 4u < sizeof stream) {
            uint32_t what = wt_below(8u);
            if (what < 5u) { /* a valid frame, sometimes mutated or with a foreign id */
                random_frame(&f);
#if WNC_WITH_SIGNING
                if (what == 2u) {
                    CHECK(wnc_encode_signed(&f, &stx, &stream[n], WNC_FRAME_MAX_LEN, &len) ==
                          WNC_OK);
                } else
#endif
                {
                    CHECK(wnc_encode(&f, &stream[n], WNC_FRAME_MAX_LEN, &len) == WNC_OK);
                }
                if (what == 3u) {
                    stream[n + wt_below((uint32_t)len)] ^= (uint8_t)(1u + wt_below(255u));
                } else if (what == 4u) {
                    stream[n + 7u] ^= 0x40u; /* unknown message id: its length is skipped */
                }
                n += len;
            } else {
                uint32_t k = 1u + wt_below(4u);
                while (k-- > 0u) {
                    uint32_t r = wt_rand();
                    stream[n++] = ((r & 3u) == 0u) ? (uint8_t)WNC_MAVLINK_STX : (uint8_t)(r >> 8);
                }
            }
        }
        wnc_dec_init(&one);
        wnc_dec_init(&many);
#if WNC_WITH_SIGNING
        s_one.timestamp = 0u;
        s_many.timestamp = 0u;
        s_one.n_streams = 0u; /* random sysids: each trial starts with an empty stream table */
        s_many.n_streams = 0u;
        wnc_dec_set_signing(&one, &s_one);
        wnc_dec_set_signing(&many, &s_many);
#endif
        i = 0u;
        while (i < n) {
            size_t chunk = (size_t)(1u + wt_below(64u));
            size_t end = (i + chunk < n) ? i + chunk : n;
            while (i < end) {
                int res = 0;
                int expect = 0;
                size_t used = wnc_dec_push_bytes(&many, &stream[i], end - i, &g, &res);
                size_t j;
                mismatch |= (used < 1u) || (used > end - i);
                for (j = 0u; j < used; ++j) {
                    int rc = wnc_dec_push(&one, stream[i + j], &f);
                    /* Only the last consumed byte may end a frame or a header. */
                    mismatch |= (j + 1u != used) && (rc != 0);
                    expect = rc;
                }
                mismatch |= (res != expect);
                if (res == 1) {
                    mismatch |= (memcmp(&f, &g, sizeof f) != 0);
                    frames++;
                }
                i += used;
            }
        }
        CHECK(!mismatch);
        CHECK(memcmp(&one.cnt, &many.cnt, sizeof one.cnt) == 0);
#if WNC_WITH_SIGNING
        CHECK(s_one.timestamp == s_many.timestamp && s_one.n_streams == s_many.n_streams);
        CHECK(memcmp(s_one.stream, s_many.stream, sizeof s_one.stream) == 0);
        signed_ok += (s_one.timestamp > 0u) ? 1u : 0u;
#endif
        CHECK(one.state == many.state && one.idx == many.idx);
    }
    CHECK(frames > 0u);
#if WNC_WITH_SIGNING
    /* Not every trial: a stray STX just before a frame makes the decoder read a foreign header
     * and skip its declared length, which can swallow the rest of a short stream. */
    CHECK(signed_ok > trials / 4u);
#endif
    /* Argument errors. */
    {
        int res = 0;
        CHECK(wnc_dec_push_bytes(NULL, stream, 1u, &f, &res) == 0u && res == WNC_E_ARG);
        CHECK(wnc_dec_push_bytes(&one, NULL, 1u, &f, &res) == 0u && res == WNC_E_ARG);
        CHECK(wnc_dec_push_bytes(&one, stream, 1u, NULL, &res) == 0u && res == WNC_E_ARG);
        CHECK(wnc_dec_push_bytes(&one, stream, 1u, &f, NULL) == 0u);
        CHECK(wnc_dec_push_bytes(&one, NULL, 0u, &f, &res) == 0u && res == 0);
    }
}

/* Random frames and garbage into a receiver: counters add up, nothing crashes. */
static void fuzz_receiver(void)
{
    static wnc_rx_t rx;
    const wnc_link_cfg_t cfg = {10u, 6u, 2u, 5u, 1u, 1u, 0u, {0u}};
    wnc_frame_t f;
    wnc_rx_out_t out;
    uint8_t buf[WNC_FRAME_MAX_LEN];
    size_t len = 0u;
    uint32_t i;
    uint32_t n = 500u * WT_SCALE;
    uint32_t now = 0u;
    CHECK(wnc_rx_init(&rx, &cfg, 1u) == WNC_OK);
    for (i = 0u; i < n; ++i) {
        random_frame(&f);
        if (wt_below(2u) == 0u) { /* often plausible for this link */
            f.link_id = 5u;
            f.n_slots = 6u;
            f.slot = (uint8_t)wt_below(6u);
            f.repeat = (uint8_t)wt_below(2u);
            f.cycle = wt_below(8u);
        }
        CHECK(wnc_encode(&f, buf, sizeof buf, &len) == WNC_OK);
        if (wt_below(4u) == 0u) {
            buf[wt_below((uint32_t)len)] ^= (uint8_t)(1u + wt_below(255u));
        }
        now += wt_below(40u);
        (void)wnc_rx_push_bytes(&rx, now, buf, len);
        (void)wnc_rx_tick(&rx, now, &out);
    }
    CHECK(rx.dec.cnt.frames_ok == rx.cnt.frames_ok + rx.cnt.wrong_link + rx.cnt.bad_slot +
                                      rx.cnt.duplicates + rx.cnt.late + rx.cnt.ahead);
    CHECK(rx.dec.cnt.frames_ok + rejections(&rx.dec.cnt) >= n - n / 4u - 8u);
}

void test_fuzz(void)
{
    wt_seed(777u);
    fuzz_random_bytes();
    fuzz_mutations();
    fuzz_chunked_equals_bytewise();
    fuzz_receiver();
}
