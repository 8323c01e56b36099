/*
 * fuzz_receiver.c — libFuzzer harness of the receiver (wnc_rx.h): any frames (valid, foreign link,
 * out of range, as frames or as bytes, corrupted), any times (steps, time going backwards, 32-bit
 * jumps, ticks late or early) against the invariants of firmware/core/README.md:
 * - counters never decrease; every frame offered is counted in exactly one of frames_ok,
 *   wrong_link, bad_slot, duplicates, late, ahead (the return value says which kind);
 * - at most one vector per wnc_rx_tick(), only when locked and only once its scheduled instant has
 *   come (now - t_release >= 0, with t_release = wnc_rx_next_release() before the call);
 * - values of two cycles are never mixed: every value is a function of (cycle, slot) here, so a
 *   COMPLETE vector of cycle c holds exactly the values of c; a HELD vector is the last complete
 *   one; NO_VECTOR means zeros and no complete vector yet; entries >= n_s are 0;
 * - flags and counters agree (incomplete iff not COMPLETE, no_done iff NO_DONE), and released
 *   cycles follow each other unless the receiver re-locked (resync) in between;
 * - the lock estimate rises at most at its bounded rate: between two releases without a re-lock
 *   in between, the scheduled release instant advances by at most C + (C >> WNC_RX_RISE_SHIFT)
 *   + 1 ticks (it may fall by any amount); a frame never moves the scheduled instant of the
 *   cycle being collected unless it (re-)locks the receiver;
 * - the core's internal WNC_ASSERTs hold (fuzz_config.h: a failure aborts).
 *
 * Input: 6 bytes of link configuration and start time, then operations (fuzz_seed() writes a
 * realistic schedule built with the project's transmitter timing).
 */
#include "fuzz_common.h"
#include "wnc_codec.h"
#include "wnc_rx.h"

#define LINK_ID 5u

static uint32_t salt;

/* The value of slot `slot` of cycle `cycle`: any float bit pattern, NaN and inf included. */
static float value_of(uint32_t cycle, uint8_t slot)
{
    uint32_t u = (cycle * 0x9E3779B1u) ^ ((uint32_t)slot * 0x85EBCA77u) ^ salt;
    float f;
    memcpy(&f, &u, sizeof f);
    return f;
}

static uint32_t sum6(const wnc_rx_counters_t *c)
{
    return c->frames_ok + c->wrong_link + c->bad_slot + c->duplicates + c->late + c->ahead;
}

static void check_grew(const wnc_rx_counters_t *a, const wnc_rx_counters_t *b)
{
    FUZZ_CHECK(b->frames_ok >= a->frames_ok && b->wrong_link >= a->wrong_link &&
               b->bad_slot >= a->bad_slot && b->duplicates >= a->duplicates &&
               b->late >= a->late && b->ahead >= a->ahead && b->resyncs >= a->resyncs &&
               b->released >= a->released && b->incomplete >= a->incomplete &&
               b->no_done >= a->no_done);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static wnc_rx_t rx;
    static float last[WNC_MAX_SIGNALS];
    fz_in_t in = {data, size, 0u};
    wnc_link_cfg_t cfg;
    uint8_t n;
    uint8_t rp;
    uint32_t now;
    uint32_t s_cycle = 0u;
    uint32_t prev_cycle = 0u;
    uint32_t prev_resyncs = 0u;
    uint32_t prev_release = 0u;
    uint32_t cycle_ticks = 0u;
    int have_prev = 0;
    int have_complete = 0;
    int corrupted = 0; /* a corrupted frame was offered as bytes (see below) */
    memset(&cfg, 0, sizeof cfg);
    n = (uint8_t)(1u + fz_u8(&in) % WNC_MAX_SIGNALS);
    rp = (uint8_t)(2u + fz_u8(&in) % 3u);
    cfg.slot_ticks = (uint32_t)rp * (1u + fz_u8(&in) % 40u);
    cfg.n_signals = n;
    cfg.repeats = rp;
    cfg.link_id = LINK_ID;
    cfg.sysid = 1u;
    cfg.compid = 1u;
    salt = (uint32_t)fz_u8(&in) * 0x01000193u;
    now = fz_u16(&in) * 65537u;
    {
        const uint32_t guard = fz_u8(&in) % ((uint32_t)(n + 1u) * cfg.slot_ticks);
        cycle_ticks = (uint32_t)(n + 1u) * cfg.slot_ticks;
        if (wnc_rx_init(&rx, &cfg, guard) != WNC_OK) {
            return 0;
        }
    }
    memset(last, 0, sizeof last);
    while (fz_more(&in)) {
        const uint8_t op = fz_u8(&in);
        const wnc_rx_counters_t before = rx.cnt;
        switch (op & 7u) {
        case 0:
        case 1:
        case 5: { /* a frame of cycle s_cycle + delta, as a frame or (5) as bytes */
            wnc_frame_t f;
            uint32_t r_before = 0u;
            uint32_t r_after = 0u;
            const int locked_before = wnc_rx_next_release(&rx, &r_before);
            const int8_t delta = (int8_t)fz_u8(&in);
            const uint8_t sl = (uint8_t)(fz_u8(&in) % (n + 1u));
            const uint8_t variant = (uint8_t)(op >> 3);
            int rc;
            memset(&f, 0, sizeof f);
            f.cycle = s_cycle + (uint32_t)(int32_t)delta;
            f.kind = (sl == n) ? (uint8_t)WNC_FRAME_DONE : (uint8_t)WNC_FRAME_SLOT;
            f.slot = (sl == n) ? 0u : sl;
            f.value[0] = (sl == n) ? 0.0f : value_of(f.cycle, sl);
            f.repeat = (uint8_t)(fz_u8(&in) % rp);
            f.n_slots = n;
            f.link_id = LINK_ID;
            f.sysid = 200u;
            f.compid = 1u;
            if (variant == 1u) {
                f.link_id = (uint8_t)(LINK_ID + 1u);
            } else if (variant == 2u) {
                f.n_slots = (uint8_t)(n + 1u);
            } else if (variant == 3u) {
                f.repeat = rp;
            }
            now += fz_u8(&in);
            if ((op & 7u) == 5u) {
                uint8_t buf[WNC_FRAME_MAX_LEN];
                size_t len = 0u;
                const uint32_t dec_ok = rx.dec.cnt.frames_ok;
                const uint8_t flip = fz_u8(&in);
                FUZZ_CHECK(wnc_encode(&f, buf, sizeof buf, &len) == WNC_OK);
                if (flip >= 0xC0u) {
                    buf[flip % len] ^= (uint8_t)(1u + (flip & 0x3Fu));
                    /* A corrupted frame left pending can complete with the next one's bytes and
                     * pass the CRC-16 by chance (1 in 65536): then its value is not value_of()
                     * of its fields, which is the CRC's limit, not the receiver's. */
                    corrupted = 1;
                }
                rc = wnc_rx_push_bytes(&rx, now, buf, len);
                FUZZ_CHECK(rc >= 0 && (uint32_t)rc == rx.cnt.frames_ok - before.frames_ok);
                FUZZ_CHECK(sum6(&rx.cnt) - sum6(&before) == rx.dec.cnt.frames_ok - dec_ok);
            } else {
                rc = wnc_rx_push_frame(&rx, now, &f);
                FUZZ_CHECK(sum6(&rx.cnt) == sum6(&before) + 1u);
                if (rc == 1) {
                    FUZZ_CHECK(rx.cnt.frames_ok == before.frames_ok + 1u);
                } else if (rc == WNC_REJ_SLOT_RANGE) {
                    FUZZ_CHECK(rx.cnt.bad_slot == before.bad_slot + 1u);
                } else {
                    FUZZ_CHECK(rc == 0 && rx.cnt.frames_ok == before.frames_ok &&
                               rx.cnt.bad_slot == before.bad_slot);
                }
            }
            /* Only a (re-)lock moves the release instant of the cycle being collected. */
            if ((locked_before == 1) && (rx.cnt.resyncs == before.resyncs)) {
                FUZZ_CHECK(wnc_rx_next_release(&rx, &r_after) == 1 && r_after == r_before);
            }
            break;
        }
        case 2:
        case 3: { /* a tick after a step of 0..2^16-1 ticks */
            wnc_rx_out_t out;
            uint32_t t_next = 0u;
            const int locked = wnc_rx_next_release(&rx, &t_next);
            uint8_t i;
            int rc;
            now += fz_u16(&in) % (4u * cfg.slot_ticks + 1u);
            memset(&out, 0xA5, sizeof out);
            rc = wnc_rx_tick(&rx, now, &out);
            FUZZ_CHECK(rc == 0 || rc == 1);
            FUZZ_CHECK(locked == 0 || locked == 1);
            if (rc == 0) {
                FUZZ_CHECK(rx.cnt.released == before.released);
                break;
            }
            FUZZ_CHECK(locked == 1 && out.t_release == t_next);
            FUZZ_CHECK((uint32_t)(now - out.t_release) < 0x80000000u); /* its instant has come */
            FUZZ_CHECK(rx.cnt.released == before.released + 1u);
            FUZZ_CHECK((rx.cnt.incomplete == before.incomplete + 1u) ==
                       ((out.flags & WNC_RX_FLAG_COMPLETE) == 0u));
            FUZZ_CHECK(rx.cnt.incomplete - before.incomplete <= 1u);
            FUZZ_CHECK((rx.cnt.no_done == before.no_done + 1u) ==
                       ((out.flags & WNC_RX_FLAG_NO_DONE) != 0u));
            FUZZ_CHECK(rx.cnt.no_done - before.no_done <= 1u);
            FUZZ_CHECK((out.flags & ~0x0Fu) == 0u);
            if (out.flags & WNC_RX_FLAG_COMPLETE) {
                FUZZ_CHECK((out.flags & (WNC_RX_FLAG_HELD | WNC_RX_FLAG_NO_VECTOR)) == 0u);
                for (i = 0u; i < n && !corrupted; ++i) { /* never values of two cycles */
                    FUZZ_CHECK(fz_same_bits(out.value[i], value_of(out.cycle, i)));
                }
                memcpy(last, out.value, sizeof last);
                have_complete = 1;
            } else if (out.flags & WNC_RX_FLAG_HELD) {
                FUZZ_CHECK(have_complete && (out.flags & WNC_RX_FLAG_NO_VECTOR) == 0u);
                FUZZ_CHECK(memcmp(out.value, last, (size_t)n * sizeof(float)) == 0);
            } else {
                FUZZ_CHECK(!have_complete && (out.flags & WNC_RX_FLAG_NO_VECTOR) != 0u);
                for (i = 0u; i < n; ++i) {
                    FUZZ_CHECK(fz_same_bits(out.value[i], 0.0f));
                }
            }
            for (i = n; i < WNC_MAX_SIGNALS; ++i) {
                FUZZ_CHECK(fz_same_bits(out.value[i], 0.0f));
            }
            if (have_prev && rx.cnt.resyncs == prev_resyncs) {
                const uint32_t step = out.t_release - prev_release;
                FUZZ_CHECK(out.cycle == prev_cycle + 1u);
                /* Bounded rise (wrap-safe: a fall is a step of 2^31 or more). */
                FUZZ_CHECK(step >= 0x80000000u ||
                           step <= cycle_ticks + (cycle_ticks >> WNC_RX_RISE_SHIFT) + 1u);
            }
            prev_release = out.t_release;
            have_prev = 1;
            prev_cycle = out.cycle;
            prev_resyncs = rx.cnt.resyncs;
            break;
        }
        case 4: /* any 32-bit jump, forwards or backwards */
            now += fz_u32(&in);
            break;
        case 6: /* time goes back a little */
            now -= fz_u8(&in);
            break;
        default: /* the transmitter's cycle moves (restarts included) */
            s_cycle += (uint32_t)(int32_t)(int8_t)fz_u8(&in);
            break;
        }
        check_grew(&before, &rx.cnt);
    }
    return 0;
}

/* Seeds: the transmitter's own schedule (every frame of every cycle at its nominal instant,
 * ticks every T_sub), with losses, a late tick, a restart and a 32-bit wrap. */
size_t fuzz_seed(unsigned k, uint8_t *buf, size_t cap)
{
    fz_out_t o = {buf, cap, 0u, 0};
    const uint8_t n = (uint8_t)(1u + (3u * k) % WNC_MAX_SIGNALS);
    const uint8_t rp = (uint8_t)(2u + k % 3u);
    const uint8_t sub = 5u;
    uint32_t c;
    if (k >= 6u) {
        return 0u;
    }
    fz_put_u8(&o, (uint8_t)(n - 1u));
    fz_put_u8(&o, (uint8_t)(rp - 2u));
    fz_put_u8(&o, (uint8_t)(sub - 1u)); /* slot_ticks = rp * sub */
    fz_put_u8(&o, (uint8_t)(17u * k));
    fz_put_u8(&o, (k == 3u) ? 0xFFu : 0x00u); /* start time (k == 3: close to the wrap) */
    fz_put_u8(&o, (k == 3u) ? 0xFFu : 0x00u);
    fz_put_u8(&o, (uint8_t)(k % 3u)); /* guard */
    for (c = 0u; c < 12u; ++c) {
        uint8_t sl;
        if (c > 0u) {
            fz_put_u8(&o, 7u); /* next transmitter cycle */
            fz_put_u8(&o, (k == 4u && c == 6u) ? 0x90u : 1u); /* k == 4: a restart */
        }
        for (sl = 0u; sl <= n; ++sl) {
            uint8_t r;
            for (r = 0u; r < rp; ++r) {
                const int lost = (k == 2u) && ((c + sl + r) % 3u == 0u);
                if (!lost) {
                    fz_put_u8(&o, (uint8_t)((k == 5u && r == 1u) ? 5u : 0u));
                    fz_put_u8(&o, 0u);    /* delta: this cycle */
                    fz_put_u8(&o, sl);    /* slot (n: the completion frame) */
                    fz_put_u8(&o, r);     /* repeat */
                    fz_put_u8(&o, 1u);    /* arrival 1 tick after the previous event */
                    if (k == 5u && r == 1u) {
                        fz_put_u8(&o, 0u); /* no corruption */
                    }
                }
                fz_put_u8(&o, 2u); /* tick after T_sub - 1 */
                fz_put_u8(&o, (uint8_t)(sub - 1u));
                fz_put_u8(&o, 0u);
            }
        }
    }
    if (k == 1u) {
        fz_put_u8(&o, 4u); /* a 32-bit jump back */
        fz_put_u32(&o, 0x80000001u);
        fz_put_u8(&o, 2u);
        fz_put_u8(&o, 9u);
        fz_put_u8(&o, 0u);
    }
    return o.n;
}
