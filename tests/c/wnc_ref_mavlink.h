/*
 * wnc_ref_mavlink.h — the reference MAVLink C library that mavgen generates from wnc.xml, with
 * its helpers (encoder, parser, signing), for the host programs that check the core against it
 * (tests/c/ref_mavlink.c, tests/fuzz/fuzz_decoder.c). The generated code's warnings are silenced
 * around the include only. Host only: the helpers keep global per-channel state.
 */
#ifndef WNC_REF_MAVLINK_H
#define WNC_REF_MAVLINK_H

#if defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wconversion"
#pragma GCC diagnostic ignored "-Wsign-conversion"
#pragma GCC diagnostic ignored "-Wpedantic"
#pragma GCC diagnostic ignored "-Wcast-align"
#pragma GCC diagnostic ignored "-Wunused-parameter"
#pragma GCC diagnostic ignored "-Wunused-function"
#pragma GCC diagnostic ignored "-Wfloat-conversion"
#pragma GCC diagnostic ignored "-Wdouble-promotion"
#pragma GCC diagnostic ignored "-Wpragmas"
#pragma GCC diagnostic ignored "-Waddress-of-packed-member"
#if defined(__clang__)
#pragma GCC diagnostic ignored "-Wimplicit-int-conversion"
#pragma GCC diagnostic ignored "-Wshorten-64-to-32"
#endif
#endif
#include "wnc/mavlink.h"
#if defined(__GNUC__)
#pragma GCC diagnostic pop
#endif

#include <string.h>

#include "wnc_codec.h"

/* 1 if the reference's message m carries exactly the fields of the core's frame f. */
static inline int same_fields(const wnc_frame_t *f, const mavlink_message_t *m)
{
    if (m->sysid != f->sysid || m->compid != f->compid || m->seq != f->seq) {
        return 0;
    }
    if (f->kind == WNC_FRAME_SLOT) {
        float v = mavlink_msg_wnc_slot_get_value(m);
        return m->msgid == MAVLINK_MSG_ID_WNC_SLOT &&
               mavlink_msg_wnc_slot_get_cycle(m) == f->cycle && memcmp(&v, &f->value[0], 4) == 0 &&
               mavlink_msg_wnc_slot_get_link_id(m) == f->link_id &&
               mavlink_msg_wnc_slot_get_slot(m) == f->slot &&
               mavlink_msg_wnc_slot_get_repeat(m) == f->repeat &&
               mavlink_msg_wnc_slot_get_n_slots(m) == f->n_slots;
    }
    if (f->kind == WNC_FRAME_GROUP) {
        float v[20];
        unsigned i;
        int same = 1;
        (void)mavlink_msg_wnc_group_get_values(m, v);
        for (i = 0; i < 20u; ++i) {
            float want = (i < f->n_values) ? f->value[i] : 0.0f;
            same = same && memcmp(&v[i], &want, 4) == 0;
        }
        return same && m->msgid == MAVLINK_MSG_ID_WNC_GROUP &&
               mavlink_msg_wnc_group_get_cycle(m) == f->cycle &&
               mavlink_msg_wnc_group_get_link_id(m) == f->link_id &&
               mavlink_msg_wnc_group_get_slot(m) == f->slot &&
               mavlink_msg_wnc_group_get_repeat(m) == f->repeat &&
               mavlink_msg_wnc_group_get_n_slots(m) == f->n_slots &&
               mavlink_msg_wnc_group_get_n_values(m) == f->n_values;
    }
    return m->msgid == MAVLINK_MSG_ID_WNC_DONE && mavlink_msg_wnc_done_get_cycle(m) == f->cycle &&
           mavlink_msg_wnc_done_get_link_id(m) == f->link_id &&
           mavlink_msg_wnc_done_get_repeat(m) == f->repeat &&
           mavlink_msg_wnc_done_get_n_slots(m) == f->n_slots;
}

#endif /* WNC_REF_MAVLINK_H */
