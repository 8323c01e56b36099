/*
 * wnc_test_config.h — configuration header of the core for the C tests (WNC_CONFIG_HEADER):
 * the core's internal invariants (WNC_ASSERT) count as test failures instead of being no-ops.
 */
#ifndef WNC_TEST_CONFIG_H
#define WNC_TEST_CONFIG_H

/* The target's own core configuration under test too (e.g. the AVR CRC hook, mk/core.mk). */
#ifdef WNC_TEST_PLATFORM_CONFIG
#include WNC_TEST_PLATFORM_CONFIG
#endif

void wt_assert_failed(int line);

#define WNC_ASSERT(x)                                                                          \
    do {                                                                                       \
        if (!(x)) {                                                                            \
            wt_assert_failed(__LINE__);                                                        \
        }                                                                                      \
    } while (0)

#endif
