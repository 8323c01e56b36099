/*
 * size_probe.c — what the core costs on an AVR (atmega328p): flash, static RAM and stack.
 * Built twice: with -DWNC_PROBE_EMPTY (same main, console and stack measurement, no core) and
 * without (one transmitter, one receiver, one reconstructor exercised end to end). The
 * node does not call wnc_delay_tau_s() (a ground-station helper). The
 * difference of the two ELFs' sizes is the core's flash (incl. the libgcc float routines and
 * libc functions it pulls in) and static RAM (the caller-owned structs); the stack the core uses
 * is measured by painting the free RAM and scanning it after the run (printed by the program).
 */
#include <avr/interrupt.h>
#include <avr/sleep.h>
#include <stdint.h>

#include "avr_console.h"

#ifndef WNC_PROBE_EMPTY
#include "wnc.h"
#endif

AVR_MCU(F_CPU, "atmega328p");
AVR_MCU_SIMAVR_CONSOLE(&GPIOR0);

extern uint8_t __heap_start;

#define PAINT 0xA5u

/* Fill the free RAM between the end of .bss and the current stack pointer. */
static void __attribute__((noinline)) paint(void)
{
    uint8_t *p = &__heap_start;
    uint8_t *sp = (uint8_t *)SP;
    while (p < sp - 8) {
        *p++ = PAINT;
    }
}

static uint16_t __attribute__((noinline)) lowest_touched(void)
{
    uint8_t *p = &__heap_start;
    while (*p == PAINT) {
        ++p;
    }
    return (uint16_t)(uintptr_t)p;
}

static uint16_t sp_inside; /* SP inside exercise(), below its own locals */

#ifndef WNC_PROBE_EMPTY
static wnc_tx_t tx;
static wnc_rx_t rx;
static wnc_recon_t recon;

static void __attribute__((noinline)) exercise(void)
{
    const wnc_link_cfg_t cfg = {10u, 6u, 2u, 1u, 1u, 1u, 0u, {0u}};
    float sample[6] = {1.0f, 2.0f, 3.0f, 4.0f, 5.0f, 6.0f};
    uint8_t buf[WNC_FRAME_MAX_LEN];
    size_t len;
    wnc_rx_out_t out;
    float y[6];
    uint32_t t;
    sp_inside = (uint16_t)SP;
    (void)wnc_tx_init(&tx, &cfg, 0u, 0u);
    (void)wnc_rx_init(&rx, &cfg, 1u);
    (void)wnc_recon_init(&recon, 6u, 70u);
    for (t = 0u; t < 1000u; ++t) {
        if (wnc_tx_tick(&tx, t, sample, buf, sizeof buf, &len) == 1) {
            (void)wnc_rx_push_bytes(&rx, t + 2u, buf, len);
        }
        if (wnc_rx_tick(&rx, t, &out) == 1) {
            (void)wnc_recon_push(&recon, out.t_release, out.value);
        }
        (void)wnc_recon_eval(&recon, WNC_RECON_DQI, t, y);
        sample[t % 6u] += y[0];
    }
    printf_P(PSTR("probe: released %lu\n"), (unsigned long)rx.cnt.released);
}
#endif

int main(void)
{
    uint16_t sp_main;
    stdout = &avr_console;
    paint();
    sp_main = (uint16_t)SP;
    sp_inside = sp_main;
#ifndef WNC_PROBE_EMPTY
    exercise();
#endif
    {
        uint16_t low = lowest_touched();
        /* core_stack: below the caller's frame, i.e. used by the core functions themselves. */
        printf_P(PSTR("stack_total %u core_stack %u\n"), (unsigned)(sp_main - low),
                 (unsigned)(sp_inside - low));
    }
    cli();
    sleep_cpu();
    for (;;) {
    }
}
