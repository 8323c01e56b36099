/* test_tx.c — transmitter schedule (thesis 3.2.8 steps 1-8). */
#include <string.h>

#include "wnc_tx.h"
#include "wnc_test.h"

static int decode_one(const uint8_t *b, size_t n, wnc_frame_t *f)
{
    wnc_dec_t d;
    size_t i;
    int got = 0;
    wnc_dec_init(&d);
    for (i = 0u; i < n; ++i) {
        if (wnc_dec_push(&d, b[i], f) == 1) {
            got++;
        }
    }
    return got;
}

/* One cycle of n_s = 3, r_p = 2, T_s = 10 ticks: frame k due at t0 + 5k, slots 0..2 carry the
 * held values, slot 3 is the completion frame; next cycle at t0 + 40. */
static void check_schedule(uint32_t t0)
{
    const wnc_link_cfg_t cfg = {10u, 3u, 2u, 4u, 1u, 2u, 0u, {0u}};
    wnc_tx_t tx;
    float sample[3] = {1.0f, 2.0f, 3.0f};
    uint8_t buf[WNC_FRAME_MAX_LEN];
    size_t len = 0u;
    wnc_frame_t f;
    uint32_t t;
    uint32_t k = 0u;
    int rc;
    CHECK(wnc_tx_init(&tx, &cfg, t0, 100u) == WNC_OK);
    CHECK(wnc_tx_next_due(&tx) == t0);
    /* Nothing due before t0 (wrap-safe). */
    CHECK(wnc_tx_tick(&tx, t0 - 1u, sample, buf, sizeof buf, &len) == 0);
    CHECK(len == 0u);
    for (t = 0u; t < 80u; ++t) {
        rc = wnc_tx_tick(&tx, t0 + t, sample, buf, sizeof buf, &len);
        if ((t % 5u) != 0u) {
            CHECK(rc == 0);
            continue;
        }
        CHECK(rc == 1);
        CHECK(decode_one(buf, len, &f) == 1);
        CHECK(f.cycle == 100u + k / 8u);
        CHECK(f.repeat == (uint8_t)(k % 2u));
        CHECK(f.link_id == 4u && f.n_slots == 3u && f.sysid == 1u && f.compid == 2u);
        CHECK(f.seq == (uint8_t)k);
        CHECK(tx.k == (uint16_t)((k + 1u) % 8u));
        CHECK(tx.k == (uint16_t)(tx.slot * 2u + tx.rep));
        if ((k % 8u) < 6u) {
            CHECK(f.kind == WNC_FRAME_SLOT);
            CHECK(f.slot == (uint8_t)((k % 8u) / 2u));
            /* Held value of the cycle start, not the current sample (step 1). */
            CHECK(f.value[0] == (float)(f.slot + 1u) + 10.0f * (float)(f.cycle - 100u));
        } else {
            CHECK(f.kind == WNC_FRAME_DONE);
        }
        /* Change the sample right after the first frame of a cycle: must not leak in. */
        if ((k % 8u) == 0u) {
            sample[0] += 10.0f;
            sample[1] += 10.0f;
            sample[2] += 10.0f;
        }
        k++;
    }
    CHECK(k == 16u);
    CHECK(tx.cnt.frames_sent == 16u && tx.cnt.cycles == 2u && tx.cnt.skipped == 0u);
}

/* Slot groups {2, 1} of n_s = 3 (r_p = 2, T_s = 10): cycle of 3 slots (30 ticks); slot 0 is one
 * WNC_GROUP frame with values 0, 1, slot 1 the thesis frame WNC_SLOT with value 2, slot 2 the
 * completion frame. */
static void check_groups(void)
{
    const wnc_link_cfg_t cfg = {10u, 3u, 2u, 4u, 1u, 2u, 2u, {2u, 1u}};
    wnc_tx_t tx;
    float sample[3] = {1.0f, 2.0f, 3.0f};
    uint8_t buf[WNC_FRAME_MAX_LEN];
    size_t len = 0u;
    wnc_frame_t f;
    uint32_t t;
    uint32_t k = 0u;
    CHECK(wnc_tx_init(&tx, &cfg, 500u, 7u) == WNC_OK);
    for (t = 0u; t < 60u; t += 5u) {
        CHECK(wnc_tx_tick(&tx, 500u + t, sample, buf, sizeof buf, &len) == 1);
        CHECK(decode_one(buf, len, &f) == 1);
        CHECK(f.cycle == 7u + k / 6u && f.n_slots == 2u && f.repeat == (uint8_t)(k % 2u));
        switch ((k % 6u) / 2u) {
        case 0u:
            CHECK(f.kind == WNC_FRAME_GROUP && f.slot == 0u && f.n_values == 2u);
            CHECK(f.value[0] == 1.0f + 10.0f * (float)(k / 6u) && f.value[1] == 2.0f + 10.0f * (float)(k / 6u));
            CHECK(len == WNC_MAVLINK_HEADER_LEN + WNC_GROUP_HEAD_LEN + 8u + 2u);
            break;
        case 1u:
            CHECK(f.kind == WNC_FRAME_SLOT && f.slot == 1u && f.n_values == 1u);
            CHECK(f.value[0] == 3.0f + 10.0f * (float)(k / 6u));
            break;
        default:
            CHECK(f.kind == WNC_FRAME_DONE && f.n_values == 0u);
            break;
        }
        if ((k % 6u) == 0u) {
            sample[0] += 10.0f;
            sample[1] += 10.0f;
            sample[2] += 10.0f;
        }
        k++;
    }
    CHECK(tx.cnt.cycles == 2u && tx.cnt.frames_sent == 12u);
    /* Catching up over 2.5 cycles lands on the right slot of the 3-slot cycle. */
    CHECK(wnc_tx_tick(&tx, 500u + 60u + 75u, sample, buf, sizeof buf, &len) == 1);
    CHECK(decode_one(buf, len, &f) == 1);
    CHECK(f.cycle == 11u && f.kind == WNC_FRAME_SLOT && f.slot == 1u && f.repeat == 1u);
}

void test_tx(void)
{
    const wnc_link_cfg_t cfg = {10u, 3u, 2u, 4u, 1u, 2u, 0u, {0u}};
    wnc_link_cfg_t bad = cfg;
    wnc_tx_t tx;
    float sample[3] = {1.0f, 2.0f, 3.0f};
    uint8_t buf[WNC_FRAME_MAX_LEN];
    size_t len = 0u;
    wnc_frame_t f;
    check_schedule(1000u);
    check_schedule(0xFFFFFFF0ul); /* tick counter wraps inside the first cycle */
    check_groups();
    /* Caller fell behind: the latest due frame is sent, older ones are skipped and counted. */
    CHECK(wnc_tx_init(&tx, &cfg, 0u, 0u) == WNC_OK);
    CHECK(wnc_tx_tick(&tx, 0u, sample, buf, sizeof buf, &len) == 1);
    CHECK(wnc_tx_tick(&tx, 17u, sample, buf, sizeof buf, &len) == 1); /* due: k = 1, 2, 3 */
    CHECK(decode_one(buf, len, &f) == 1);
    CHECK(f.slot == 1u && f.repeat == 1u && tx.cnt.skipped == 2u);
    CHECK(tx.k == 4u && tx.slot == 2u && tx.rep == 0u);
    CHECK(wnc_tx_tick(&tx, 19u, sample, buf, sizeof buf, &len) == 0);
    CHECK(wnc_tx_next_due(&tx) == 20u);
    /* Skipping a whole cycle and more: O(1), new sample taken for the cycle of the frame. */
    sample[0] = 42.0f;
    CHECK(wnc_tx_tick(&tx, 217u, sample, buf, sizeof buf, &len) == 1);
    CHECK(decode_one(buf, len, &f) == 1);
    CHECK(f.cycle == 5u && f.kind == WNC_FRAME_SLOT && f.slot == 1u && f.repeat == 1u);
    CHECK(tx.cnt.cycles == 2u);
    CHECK(tx.t_cycle_start == 200u);
    /* Buffer too small: frame stays due, counted. */
    CHECK(wnc_tx_tick(&tx, 236u, sample, buf, 5u, &len) == WNC_E_NOSPACE);
    CHECK(len == 0u && tx.cnt.no_space == 1u);
    CHECK(wnc_tx_tick(&tx, 236u, sample, buf, sizeof buf, &len) == 1);
    CHECK(decode_one(buf, len, &f) == 1);
    CHECK(f.kind == WNC_FRAME_DONE && f.repeat == 1u && f.cycle == 5u);
    /* Argument and configuration checks. */
    CHECK(wnc_tx_tick(&tx, 0u, NULL, buf, sizeof buf, &len) == WNC_E_ARG);
    CHECK(wnc_tx_init(NULL, &cfg, 0u, 0u) == WNC_E_ARG);
    bad.repeats = 3u; /* T_s = 10 not divisible by 3 */
    CHECK(wnc_tx_init(&tx, &bad, 0u, 0u) == WNC_E_CONFIG);
    bad = cfg;
    bad.n_signals = 0u;
    CHECK(wnc_tx_init(&tx, &bad, 0u, 0u) == WNC_E_CONFIG);
}
