/*
 * test_app_safe.c — the safe-state logic of the plant-side application with a non-finite command
 * (issue 12 item 2: a NaN in a complete cycle pinned the outputs to their minimum for three
 * downlink cycles while `safe` stayed 0). Built once per node configuration (mk/core.mk).
 *
 * A ground transmitter of the same core sends finite commands inside [min, max] to the node,
 * frame by frame at the node's own ticks (no loss); one cycle carries NaN, +inf or -inf in one
 * command. Expected (wnc_app.h, firmware/app/README.md): that cycle is counted in
 * cnt.bad_commands, the outputs take the safe values at its release (one safe entry), and they
 * leave them after WNC_APP_FRESH_TO_RECOVER = 3 good cycles; no output is ever non-finite or
 * outside [min, max].
 */
#include <string.h>

#include "wnc_app.h"
#include "wnc_test.h"
#include "wnc_tx.h"

#define SUB_TICKS (WNC_APP_SLOT_TICKS / WNC_APP_REPEATS)
#define CYCLE_TICKS ((uint32_t)(WNC_APP_DOWNLINK_SLOTS + 1u) * WNC_APP_SLOT_TICKS)
#define TICKS_PER_CYCLE ((WNC_APP_DOWNLINK_SLOTS + 1u) * WNC_APP_REPEATS)
#define BAD_CYCLE 12u  /* the ground cycle that carries the non-finite value */
#define N_CYCLES 30u

static const float cmd_min[WNC_APP_N_COMMANDS] = WNC_APP_CMD_MIN;
static const float cmd_max[WNC_APP_N_COMMANDS] = WNC_APP_CMD_MAX;
static const float cmd_safe[WNC_APP_N_COMMANDS] = WNC_APP_CMD_SAFE;

static int finite_f(float x)
{
    return x - x == 0.0f;
}

/* One run with `bad` (a non-finite float) in command `which` of cycle BAD_CYCLE. */
static void run_with(float bad, uint8_t which)
{
    static wnc_app_t app;
    static wnc_tx_t g;
    static const wnc_link_cfg_t down = {WNC_APP_SLOT_TICKS, WNC_APP_N_COMMANDS, WNC_APP_REPEATS,
                                        WNC_APP_DOWNLINK_ID, 255u, 190u,
    WNC_APP_DOWNLINK_N_GROUPS, WNC_APP_DOWNLINK_GROUP_LEN};
    const uint32_t t0 = 0xFFFF0000u; /* the run crosses the 32-bit wrap */
    uint8_t frame[WNC_FRAME_MAX_LEN];
    uint8_t up[WNC_FRAME_MAX_LEN];
    uint32_t k;
    uint32_t out_of_range = 0u;
    uint32_t unsafe_ticks_before = 0u;
    uint32_t safe_ticks_after = 0u;
    uint32_t safe_at_release = 0u;
    uint32_t not_safe_values = 0u;
    uint32_t bad_seen = 0u;
    CHECK(wnc_app_init(&app, t0) == WNC_OK);
    CHECK(wnc_tx_init(&g, &down, t0, 0u) == WNC_OK);
    for (k = 0u; k < N_CYCLES * TICKS_PER_CYCLE; ++k) {
        const uint32_t now = (uint32_t)(t0 + k * SUB_TICKS);
        const uint32_t cycle = k / TICKS_PER_CYCLE;
        float u[WNC_APP_N_COMMANDS];
        size_t len = 0u;
        size_t up_len = 0u;
        uint8_t i;
        int safe;
        for (i = 0u; i < WNC_APP_N_COMMANDS; ++i) {
            const float frac = 0.25f + 0.05f * (float)((cycle + i) % 10u);
            u[i] = cmd_min[i] + frac * (cmd_max[i] - cmd_min[i]);
        }
        if (cycle == BAD_CYCLE) {
            u[which] = bad;
        }
        if (wnc_tx_tick(&g, now, u, frame, sizeof frame, &len) == 1) {
            (void)wnc_app_on_radio_bytes(&app, now, frame, len);
        }
        safe = wnc_app_tick(&app, now, up, &up_len);
        for (i = 0u; i < WNC_APP_N_COMMANDS; ++i) {
            const float c = app.command[i];
            out_of_range += (!finite_f(c) || c < cmd_min[i] || c > cmd_max[i]) ? 1u : 0u;
            if (safe) {
                not_safe_values += (c != cmd_safe[i]) ? 1u : 0u;
            }
        }
        if (app.cnt.bad_commands > bad_seen) { /* the tick of the bad cycle's release */
            bad_seen = app.cnt.bad_commands;
            safe_at_release += (safe == 1 && app.safe == 1u) ? 1u : 0u;
        }
        if (bad_seen == 0u && app.have_complete && app.cnt.safe_entries == 0u && !safe) {
            unsafe_ticks_before++;
        }
        if (bad_seen > 0u && safe) {
            safe_ticks_after++;
        }
    }
    CHECK(app.cnt.bad_commands == 1u);
    CHECK(safe_at_release == 1u);
    CHECK(app.cnt.safe_entries == 1u);
    CHECK(unsafe_ticks_before > 0u); /* the node had left the start-up safe state */
    /* Safe from the bad release until the third good cycle's release: 3 cycles of ticks. */
    CHECK(safe_ticks_after == 3u * TICKS_PER_CYCLE);
    CHECK(app.safe == 0u);
    CHECK(out_of_range == 0u);
    CHECK(not_safe_values == 0u);
    CHECK(app.rx.cnt.incomplete == 0u);
}

static float from_bits(uint32_t u)
{
    float f;
    memcpy(&f, &u, sizeof f);
    return f;
}

/* Output units whose limits overflow to inf are refused (found by tests/fuzz/fuzz_app.c: the
 * saturation then let inf through). */
static void units_overflow(void)
{
    static wnc_app_t app;
    float gain[WNC_APP_N_COMMANDS];
    float offset[WNC_APP_N_COMMANDS];
    uint8_t i;
    CHECK(wnc_app_init(&app, 0u) == WNC_OK);
    for (i = 0u; i < WNC_APP_N_COMMANDS; ++i) {
        gain[i] = 1.0f;
        offset[i] = 0.0f;
    }
    CHECK(wnc_app_set_output_units(&app, gain, offset) == WNC_OK);
    gain[0] = from_bits(0x7F7FFFFFu); /* FLT_MAX */
    offset[0] = gain[0];
    CHECK(cmd_max[0] > 0.0f); /* so FLT_MAX * max + FLT_MAX overflows */
    CHECK(wnc_app_set_output_units(&app, gain, offset) == WNC_E_ARG);
    CHECK(app.out_gain[0] == 1.0f && app.out_max[0] == cmd_max[0]); /* nothing changed */
}

void test_app_safe(void)
{
    units_overflow();
    run_with(from_bits(0x7FC00000u), 0u);                              /* NaN */
    run_with(from_bits(0x7F800000u), (uint8_t)(WNC_APP_N_COMMANDS - 1u)); /* +inf */
    run_with(from_bits(0xFF800000u), 0u);                              /* -inf */
    run_with(from_bits(0xFFFFFFFFu), 0u);                              /* NaN, sign set */
}
