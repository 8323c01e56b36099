/* test_main.c — runs all C test suites of the core; last line: "N passed, N failed". */
#include "wnc_test.h"

#if defined(__AVR__)
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/sleep.h>

#include "avr/avr_mcu_section.h"
AVR_MCU(F_CPU, WT_MCU_NAME);
/* simavr prints bytes written to GPIOR0 on its console. */
AVR_MCU_SIMAVR_CONSOLE(&GPIOR0);

static int console_putc(char c, FILE *stream)
{
    (void)stream;
    GPIOR0 = (uint8_t)c;
    return 0;
}
static FILE console = FDEV_SETUP_STREAM(console_putc, NULL, _FDEV_SETUP_WRITE);
#endif

unsigned long wt_passed;
unsigned long wt_failed;
static uint32_t wt_state = 2463534242u;

void wt_fail_at(const char *file, int line, const char *what)
{
    wt_failed++;
#if defined(__AVR__)
    printf_P(PSTR("FAIL %S:%d: %S\n"), file, line, what);
#else
    printf("FAIL %s:%d: %s\n", file, line, what);
#endif
}

void wt_assert_failed(int line)
{
    wt_failed++;
    WT_PRINTF("FAIL: WNC_ASSERT in the core at line %d\n", line);
}

void wt_seed(uint32_t seed)
{
    wt_state = (seed == 0u) ? 2463534242u : seed;
}

uint32_t wt_rand(void)
{
    uint32_t x = wt_state;
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    wt_state = x;
    return x;
}

uint32_t wt_below(uint32_t n)
{
    return (n == 0u) ? 0u : (wt_rand() % n);
}

int main(void)
{
#if defined(__AVR__)
    stdout = &console;
#endif
    /* WT_SUITE selects one suite (AVR: one ELF per suite fits the atmega328p); default all.
     * WT_APP: the application suites instead (one build per node configuration). */
#if defined(WT_APP)
    test_app_demux();
    test_app_safe();
    test_app_step();
#else
#if !defined(WT_SUITE) || (WT_SUITE == 1)
    test_delay();
#endif
#if !defined(WT_SUITE) || (WT_SUITE == 2)
    test_codec();
#endif
#if !defined(WT_SUITE) || (WT_SUITE == 3)
    test_tx();
#endif
#if !defined(WT_SUITE) || (WT_SUITE == 4)
    test_rx();
#endif
#if !defined(WT_SUITE) || (WT_SUITE == 5)
    test_recon();
#endif
#if !defined(WT_SUITE) || (WT_SUITE == 6)
    test_fuzz();
#endif
#if !defined(WT_SUITE) || (WT_SUITE == 7)
    test_rx_groups();
#endif
#if !defined(WT_SUITE) || (WT_SUITE == 8)
    test_rx_burst();
#endif
#endif /* WT_APP */
    WT_PRINTF("%lu passed, %lu failed\n", wt_passed, wt_failed);
#if defined(__AVR__)
    /* simavr exits when the CPU sleeps with interrupts off. */
    cli();
    sleep_cpu();
    for (;;) {
    }
#else
    return (wt_failed == 0u) ? 0 : 1;
#endif
}
