/*
 * test_app_step.c — the application's reconstruction stepped by forward differences from tick to
 * tick (wnc_app_downlink(), issue 16) against the evaluation it replaces: at every tick outside
 * the safe state, app.command equals wnc_recon_eval() of the same reconstructor at `now`,
 * saturated, to float rounding. Built once per node configuration (mk/core.mk).
 *
 * A ground transmitter of the same core sends sinusoidal commands inside [min, max] (non-zero
 * first and second differences: every term of the stepping does work). Two runs: ticks exactly
 * T_s / r_p apart (every tick but the release ticks is stepped), and a clock whose reading is
 * one count late on every 7th tick (those ticks and the ones after them are evaluated).
 */
#include <math.h>
#include <string.h>

#include "wnc_app.h"
#include "wnc_test.h"
#include "wnc_tx.h"

#define SUB_TICKS (WNC_APP_SLOT_TICKS / WNC_APP_REPEATS)
#define TICKS_PER_CYCLE ((WNC_APP_DOWNLINK_SLOTS + 1u) * WNC_APP_REPEATS)
#define N_CYCLES 40u

static const float cmd_min[WNC_APP_N_COMMANDS] = WNC_APP_CMD_MIN;
static const float cmd_max[WNC_APP_N_COMMANDS] = WNC_APP_CMD_MAX;

static float clip(float u, float lo, float hi)
{
    if (!(u >= lo)) {
        return lo;
    }
    return u > hi ? hi : u;
}

/* Largest |stepped - evaluated| over the run, relative to each command's range. */
static void run(int jitter)
{
    static wnc_app_t app;
    static wnc_tx_t g;
    static const wnc_link_cfg_t down = {WNC_APP_SLOT_TICKS, WNC_APP_N_COMMANDS, WNC_APP_REPEATS,
                                        WNC_APP_DOWNLINK_ID, 255u, 190u,
    WNC_APP_DOWNLINK_N_GROUPS, WNC_APP_DOWNLINK_GROUP_LEN};
    const uint32_t t0 = 0xFFFF8000u; /* the run crosses the 32-bit wrap */
    uint8_t frame[WNC_FRAME_MAX_LEN];
    uint8_t up[WNC_FRAME_MAX_LEN];
    uint32_t k;
    uint32_t unsafe_ticks = 0u;
    uint32_t unsafe_releases = 0u;
    uint32_t released = 0u;
    uint32_t late_ticks = 0u;
    float worst = 0.0f;
    CHECK(wnc_app_init(&app, t0) == WNC_OK);
    CHECK(wnc_tx_init(&g, &down, t0, 0u) == WNC_OK);
    for (k = 0u; k < N_CYCLES * TICKS_PER_CYCLE; ++k) {
        const uint8_t late = (jitter && (k % 7u) == 3u) ? 1u : 0u;
        const uint32_t now = (uint32_t)(t0 + k * SUB_TICKS + late);
        float u[WNC_APP_N_COMMANDS];
        float ref[WNC_APP_N_COMMANDS];
        size_t len = 0u;
        size_t up_len = 0u;
        uint8_t i;
        int safe;
        for (i = 0u; i < WNC_APP_N_COMMANDS; ++i) {
            const float mid = 0.5f * (cmd_min[i] + cmd_max[i]);
            const float amp = 0.4f * (cmd_max[i] - cmd_min[i]);
            u[i] = mid + amp * sinf(0.05f * (float)k * (1.0f + 0.3f * (float)i) + 0.3f);
        }
        if (wnc_tx_tick(&g, now, u, frame, sizeof frame, &len) == 1) {
            (void)wnc_app_on_radio_bytes(&app, now, frame, len);
        }
        safe = wnc_app_tick(&app, now, up, &up_len);
        if (safe) {
            released = app.rx.cnt.released;
            continue;
        }
        unsafe_ticks++;
        late_ticks += late;
        unsafe_releases += (app.rx.cnt.released != released) ? 1u : 0u;
        released = app.rx.cnt.released;
        CHECK(wnc_recon_eval(&app.recon, WNC_RECON_DQI, now, ref) == 0);
        for (i = 0u; i < WNC_APP_N_COMMANDS; ++i) {
            const float want = clip(ref[i], app.out_min[i], app.out_max[i]);
            const float err = fabsf(app.command[i] - want) / (cmd_max[i] - cmd_min[i]);
            if (err > worst) {
                worst = err;
            }
        }
    }
    CHECK(unsafe_ticks > (N_CYCLES - 8u) * TICKS_PER_CYCLE); /* the node left the safe state */
    /* Rounding only: a few float ulps of the commands' magnitude (seen: < 2e-7 of the range). */
    CHECK(worst <= 2e-6f);
    if (!jitter) {
        /* Every tick is stepped except those that push a new sample. */
        CHECK(app.cnt.recon_steps == unsafe_ticks - unsafe_releases);
    } else {
        /* A late tick and the tick after it are evaluated. */
        CHECK(app.cnt.recon_steps + unsafe_releases + 2u * late_ticks + 2u >= unsafe_ticks);
        CHECK(app.cnt.recon_steps + unsafe_releases + late_ticks <= unsafe_ticks);
        CHECK(late_ticks > 0u);
    }
}

void test_app_step(void)
{
    run(0);
    run(1);
}
