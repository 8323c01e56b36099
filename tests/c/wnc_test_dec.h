/*
 * wnc_test_dec.h — decoder counter helper shared by tests/c/test_fuzz.c and
 * tests/fuzz/fuzz_decoder.c: the sum of the rejection counters (every rejected frame increments
 * exactly one of them, wnc_codec.h).
 */
#ifndef WNC_TEST_DEC_H
#define WNC_TEST_DEC_H

#include "wnc_codec.h"

static inline uint32_t rejections(const wnc_dec_counters_t *c)
{
    uint32_t n = c->bad_crc + c->bad_length + c->unknown_id + c->slot_out_of_range + c->bad_incompat;
#if WNC_WITH_SIGNING
    n += c->bad_signature;
#endif
    return n;
}

#endif /* WNC_TEST_DEC_H */
