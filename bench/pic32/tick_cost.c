/*
 * Tick cost of the plant-side application on the MIPS32 ISA, counted in executed instructions
 * under qemu-mipsel (bench/pic32/tick_cost.py runs it with -singlestep -d nochain,exec and counts
 * the instructions between the marker calls). Compiled with the PIC32 image's code-generation
 * flags (-Os, -march=m14kc, hard float, freestanding string.c), so the counted code is the
 * image's code; qemu-mipsel has no PIC32 peripherals and no cycle model, so this is an
 * instruction count, not a cycle count (docs/benchmarks.md says how to read it).
 *
 * Scenario: the node of build/firmware/<plant>/wnc_app_config.h receives every downlink frame of
 * a ground transmitter (the busiest case: every cycle completes, the reconstruction runs every
 * tick), for N_TICKS sub-slot ticks. Each tick: mark(0) wnc_app_on_bytes() of the downlink
 * frame, if one is due, mark(1) wnc_app_tick() (= uplink + downlink halves, as main.c runs them)
 * mark(2) wnc_app_bench_report() mark(3) (the HIL image's extra tick work; the non-HIL image
 * converts ADC and PWM values instead, see main.c). BSP work (rings, CAN) is not included.
 */
#include <stdio.h>

#include "wnc_app.h"
#include "wnc_bsp.h"
#include "wnc_tx.h"

#define SUB_TICKS (WNC_APP_SLOT_TICKS / WNC_APP_REPEATS)
#define N_TICKS 120u

static const float cmd_min[WNC_APP_N_COMMANDS] = WNC_APP_CMD_MIN;
static const float cmd_max[WNC_APP_N_COMMANDS] = WNC_APP_CMD_MAX;

/* Marker: its address is looked up in the ELF; never inlined, no side effects. */
__attribute__((noinline)) void tick_mark(int where) { __asm__ volatile("" : : "r"(where)); }

int main(void) {
    static wnc_app_t app;
    static wnc_tx_t ground;
    const wnc_link_cfg_t down = {WNC_APP_SLOT_TICKS, WNC_APP_N_COMMANDS, WNC_APP_REPEATS,
                                 WNC_APP_DOWNLINK_ID, 255u, 190u,
    WNC_APP_DOWNLINK_N_GROUPS, WNC_APP_DOWNLINK_GROUP_LEN};
    if (wnc_app_init(&app, 0u) != WNC_OK || wnc_tx_init(&ground, &down, 0u, 0u) != WNC_OK) {
        return 1;
    }
#if WNC_WITH_SIGNING
    /* Signed commands (the PIC32 image's default, issue 12): the ground signs every frame and
     * segment 0 includes its verification (two SHA-256 blocks per frame). */
    static const uint8_t key[32] = {0x42, 1, 2, 3, 4, 5, 6, 7};
    static wnc_signing_t ground_sign;
    ground_sign.secret_key = key;
    ground_sign.timestamp = 1000u;
    ground_sign.link_id = WNC_APP_DOWNLINK_ID;
    wnc_tx_set_signing(&ground, &ground_sign);
    if (wnc_app_set_signing_key(&app, key) != WNC_OK) return 1;
#endif
    unsigned safe_ticks = 0;
    for (uint32_t k = 0; k < N_TICKS; k++) {
        uint32_t now = k * SUB_TICKS;
        float u[WNC_APP_N_COMMANDS];
        for (uint8_t i = 0; i < WNC_APP_N_COMMANDS; i++) {
            u[i] = cmd_min[i] + (cmd_max[i] - cmd_min[i]) * (float)(k % 50u) / 50.0f;
        }
        uint8_t frame[WNC_FRAME_MAX_LEN];
        size_t len = 0;
        int due = wnc_tx_tick(&ground, now, u, frame, sizeof frame, &len) == 1;
        tick_mark(0);
        if (due) (void)wnc_app_on_bytes(&app, BSP_RADIO, now, frame, len);
        uint8_t up[WNC_FRAME_MAX_LEN], report[64];
        size_t up_len = 0;
        tick_mark(1);
        int safe = wnc_app_tick(&app, now, up, &up_len);
        tick_mark(2);
        size_t nr = wnc_app_bench_report(&app, now, report, sizeof report);
        tick_mark(3);
        safe_ticks += (unsigned)safe;
        (void)nr;
    }
    printf("ticks=%u safe_ticks=%u released=%lu\n", (unsigned)N_TICKS, safe_ticks,
           (unsigned long)app.rx.cnt.released);
#if WNC_WITH_SIGNING
    printf("signed: bad_signature=%lu\n", (unsigned long)app.rx.dec.cnt.bad_signature);
#endif
    return 0;
}
