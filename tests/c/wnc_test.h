/*
 * wnc_test.h — minimal unit-test harness shared by the host, qemu-mipsel and simavr builds.
 * Every CHECK counts one assertion; wt_finish() prints the closing line "N passed, N failed".
 * On AVR the strings live in flash (PSTR) and output goes to simavr's console register.
 * Test code may use globals and doubles (double is 32-bit on AVR: tolerances account for it).
 */
#ifndef WNC_TEST_H
#define WNC_TEST_H

#include <stdint.h>
#include <stdio.h>
#include <string.h>

#if defined(__AVR__)
#include <avr/pgmspace.h>
#define WT_STR(s) PSTR(s)
#define WT_PRINTF(fmt, ...) printf_P(PSTR(fmt), __VA_ARGS__)
/* Iteration scale: simavr runs the same tests with fewer random trials. */
#define WT_SCALE 1
/* Copy a const table entry (in flash on AVR) to RAM. */
#define WT_LOAD(dst, src) memcpy_P((dst), (src), sizeof *(dst))
#else
#define WT_LOAD(dst, src) memcpy((dst), (src), sizeof *(dst))
#define WT_STR(s) (s)
#define WT_PRINTF(fmt, ...) printf(fmt, __VA_ARGS__)
#define WT_SCALE 20
#endif

extern unsigned long wt_passed;
extern unsigned long wt_failed;

void wt_fail_at(const char *file, int line, const char *what);

#define CHECK(cond)                                                                            \
    do {                                                                                       \
        if (cond) {                                                                            \
            wt_passed++;                                                                       \
        } else {                                                                               \
            wt_fail_at(WT_STR(__FILE__), __LINE__, WT_STR(#cond));                             \
        }                                                                                      \
    } while (0)

#define CHECK_NEAR(a, b, tol) CHECK(((a) - (b) <= (tol)) && ((b) - (a) <= (tol)))

/* Deterministic PRNG (xorshift32) so that all three targets run the same trials. */
uint32_t wt_rand(void);
void wt_seed(uint32_t seed);
/* Uniform integer in [0, n). */
uint32_t wt_below(uint32_t n);

/* Suites (one per file). */
void test_delay(void);
void test_codec(void);
void test_tx(void);
void test_rx(void);
void test_rx_groups(void);
void test_rx_burst(void);
void test_recon(void);
void test_fuzz(void);
/* Application suites (tests/c/test_app_*.c, built with -DWT_APP per node configuration). */
void test_app_demux(void);
void test_app_safe(void);
void test_app_step(void);

#endif /* WNC_TEST_H */
