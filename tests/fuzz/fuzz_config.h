/*
 * fuzz_config.h — configuration header of the core for the fuzzers (WNC_CONFIG_HEADER): an
 * internal invariant of the core (WNC_ASSERT) that fails aborts, so libFuzzer reports it.
 */
#ifndef WNC_FUZZ_CONFIG_H
#define WNC_FUZZ_CONFIG_H

#include <stdlib.h>

#define WNC_ASSERT(x)                                                                          \
    do {                                                                                       \
        if (!(x)) {                                                                            \
            abort();                                                                           \
        }                                                                                      \
    } while (0)

#endif
