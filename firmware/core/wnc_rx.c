/* wnc_rx.c — receiver with a locked cycle clock (contract and timing model in wnc_rx.h). */
#include "wnc_rx.h"

#include <string.h>

#include "wnci_util.h"

/* Slot presence is a uint32_t bitmask; the window fill counters are uint8_t. */
WNC_STATIC_ASSERT(WNC_MAX_SIGNALS <= 31, slot_mask_fits_uint32);
WNC_STATIC_ASSERT(WNC_RX_LOCK_WINDOW <= 255, window_index_fits_uint8);

/* Wrap-safe signed difference a - b of two tick counts (intervals < 2^31). */
static int32_t diff(uint32_t a, uint32_t b)
{
    uint32_t d = a - b;
    return (d >= 0x80000000ul) ? -(int32_t)(uint32_t)(~d) - 1 : (int32_t)d;
}

/* The values are not cleared: a cycle is released with them only once every group's first
 * copy has written its entries (mask full), so no stale value can leave the buffer. */
static WNCI_NOINLINE void buf_reset(wnc_rx_cycle_buf_t *b, uint32_t cycle)
{
    memset(b, 0, offsetof(wnc_rx_cycle_buf_t, value));
    b->cycle = cycle;
}

/* Recompute the offset estimate: est += min(rise, min over the window of (entry - est)), with
 * rise = (C >> WNC_RX_RISE_SHIFT) + 1: a falling window minimum is followed at once, a rising one
 * by at most rise ticks per released cycle (the true offset moves only by clock drift; a faster
 * rise is delay: timing model in wnc_rx.h). The differences are taken to est, so the minimum
 * is a plain signed one (modulo 2^32, whatever the entries). */
static void update_est(wnc_rx_t *rx)
{
    uint8_t i;
    int32_t m = (int32_t)(rx->cycle_ticks >> WNC_RX_RISE_SHIFT) + 1; /* C < 2^31 */
    for (i = 0u; i < rx->win_n; ++i) {
        const int32_t d = diff(rx->window[i], rx->est);
        if (d < m) {
            m = d;
        }
    }
    rx->est += (uint32_t)m;
}

/* (Re-)lock on a frame whose arrival-minus-nominal is e. */
static WNCI_NOINLINE void lock(wnc_rx_t *rx, uint32_t cycle, uint32_t e)
{
    rx->locked = 1u;
    rx->cur = cycle;
    rx->est = e;
    rx->win_n = 0u;
    rx->win_pos = 0u;
    rx->contra = 0u;
    /* Buffers are indexed by cycle parity. */
    buf_reset(&rx->buf[cycle & 1u], cycle);
    buf_reset(&rx->buf[(cycle + 1u) & 1u], cycle + 1u);
}

int wnc_rx_init(wnc_rx_t *rx, const wnc_link_cfg_t *cfg, uint32_t guard_ticks)
{
    uint32_t cycle_ticks;
    int rc;
    if ((rx == NULL) || (cfg == NULL)) {
        return WNC_E_ARG;
    }
    rc = wnc_link_cfg_check(cfg);
    if (rc != WNC_OK) {
        return rc;
    }
    cycle_ticks = ((uint32_t)wnc_link_n_slots(cfg) + 1u) * cfg->slot_ticks; /* < 2^31: checked */
    if (guard_ticks >= cycle_ticks) {
        return WNC_E_ARG;
    }
    memset(rx, 0, sizeof *rx);
    rx->cfg = *cfg;
    rx->cycle_ticks = cycle_ticks;
    rx->sub_ticks = cfg->slot_ticks / cfg->repeats;
    rx->guard_ticks = guard_ticks;
    wnc_dec_init(&rx->dec);
    return WNC_OK;
}

int wnc_rx_push_frame(wnc_rx_t *rx, uint32_t now, const wnc_frame_t *f)
{
    uint32_t k;
    uint32_t e;
    int32_t d;
    wnc_rx_cycle_buf_t *b;
    uint8_t n_slots;
    uint8_t first = 0u;
    uint8_t len = 0u;
    if ((rx == NULL) || (f == NULL)) {
        return WNC_E_ARG;
    }
    if (f->link_id != rx->cfg.link_id) {
        wnci_count(&rx->cnt.wrong_link);
        return 0;
    }
    n_slots = wnc_link_n_slots(&rx->cfg);
#if WNC_MAX_GROUP > 1
    if ((f->kind != (uint8_t)WNC_FRAME_DONE) && (f->slot < n_slots)) {
        first = wnc_link_group(&rx->cfg, f->slot, &len);
    }
    /* A value frame must carry exactly its group: WNC_SLOT for a group of one, WNC_GROUP with
     * the group's length otherwise (len stays 0 for a slot out of range). */
    if ((f->n_slots != n_slots) || (f->repeat >= rx->cfg.repeats) ||
        (f->kind > (uint8_t)WNC_FRAME_GROUP) ||
        ((f->kind == (uint8_t)WNC_FRAME_SLOT) && (len != 1u)) ||
        ((f->kind == (uint8_t)WNC_FRAME_GROUP) && ((len < 2u) || (f->n_values != len)))) {
#else
    /* No group support: value frames are WNC_SLOT, slot i carries signal i. */
    first = f->slot;
    len = 1u;
    if ((f->n_slots != n_slots) || (f->repeat >= rx->cfg.repeats) ||
        ((f->kind == (uint8_t)WNC_FRAME_SLOT) && (f->slot >= n_slots)) ||
        (f->kind > (uint8_t)WNC_FRAME_DONE)) {
#endif
        wnci_count(&rx->cnt.bad_slot);
        return WNC_REJ_SLOT_RANGE;
    }
    /* Nominal transmit instant in transmitter ticks: frame k of cycle f->cycle. */
    k = ((f->kind == (uint8_t)WNC_FRAME_DONE) ? (uint32_t)n_slots : (uint32_t)f->slot) *
            rx->cfg.repeats +
        f->repeat;
    e = now - (f->cycle * rx->cycle_ticks + k * rx->sub_ticks);
    if (!rx->locked) {
        lock(rx, f->cycle, e);
    }
    d = diff(f->cycle, rx->cur);
    if ((d < -2) || (d > 1)) {
        /* Contradicts the cycle clock: transmitter restart or lost lock? */
        if (++rx->contra >= (uint8_t)WNC_RX_RESYNC_FRAMES) {
            wnci_count(&rx->cnt.resyncs);
            lock(rx, f->cycle, e);
            d = 0;
        } else {
            wnci_count((d < 0) ? &rx->cnt.late : &rx->cnt.ahead);
            return 0;
        }
    } else {
        rx->contra = 0u;
    }
    if (d < 0) {
        wnci_count(&rx->cnt.late);
        return 0;
    }
    b = &rx->buf[f->cycle & 1u];
    WNC_ASSERT(b->cycle == f->cycle);
    if (!b->used) {
        b->used = 1u;
        b->min_e = e;
    } else if (diff(e, b->min_e) < 0) {
        b->min_e = e;
    }
    if (f->kind == (uint8_t)WNC_FRAME_DONE) {
        if (b->done) {
            wnci_count(&rx->cnt.duplicates);
            return 0;
        }
        b->done = 1u;
    } else {
        if ((b->mask & ((uint32_t)1u << f->slot)) != 0u) {
            wnci_count(&rx->cnt.duplicates);
            return 0;
        }
        b->mask |= (uint32_t)1u << f->slot;
#if WNC_MAX_GROUP > 1
        memcpy(&b->value[first], f->value, (size_t)len * sizeof(float));
#else
        (void)len;
        b->value[first] = f->value[0];
#endif
    }
    wnci_count(&rx->cnt.frames_ok);
    return 1;
}

int wnc_rx_push_bytes(wnc_rx_t *rx, uint32_t now, const uint8_t *bytes, size_t n)
{
    int stored = 0;
    int res;
    size_t used;
    wnc_frame_t f;
    if ((rx == NULL) || ((bytes == NULL) && (n > 0u))) {
        return WNC_E_ARG;
    }
    while (n > 0u) {
        used = wnc_dec_push_bytes(&rx->dec, bytes, n, &f, &res);
        bytes += used;
        n -= used;
        if ((res == 1) && (wnc_rx_push_frame(rx, now, &f) == 1) && (stored < 0x7FFF)) {
            ++stored;
        }
    }
    return stored;
}

int wnc_rx_next_release(const wnc_rx_t *rx, uint32_t *t_release)
{
    if ((rx == NULL) || (t_release == NULL)) {
        return WNC_E_ARG;
    }
    if (!rx->locked) {
        return 0;
    }
    /* R_c = (c + 1) C + est + guard: end of the completion slot on the locked clock. */
    *t_release = (rx->cur + 1u) * rx->cycle_ticks + rx->est + rx->guard_ticks;
    return 1;
}

int wnc_rx_tick(wnc_rx_t *rx, uint32_t now, wnc_rx_out_t *out)
{
    uint32_t t_release;
    wnc_rx_cycle_buf_t *b;
    uint32_t full;
    uint8_t n;
    uint8_t flags;
    if ((rx == NULL) || (out == NULL)) {
        return WNC_E_ARG;
    }
    if ((wnc_rx_next_release(rx, &t_release) != 1) || (diff(now, t_release) < 0)) {
        return 0;
    }
    n = rx->cfg.n_signals;
    full = ((uint32_t)1u << wnc_link_n_slots(&rx->cfg)) - 1u; /* n_g <= 31 (wnc_config.h) */
    b = &rx->buf[rx->cur & 1u];
    WNC_ASSERT(b->cycle == rx->cur);
    memset(out, 0, sizeof *out);
    out->cycle = rx->cur;
    out->t_release = t_release;
    if (b->used && (b->mask == full)) {
        flags = WNC_RX_FLAG_COMPLETE;
        memcpy(rx->last, b->value, (size_t)n * sizeof(float));
        rx->have_last = 1u;
    } else {
        wnci_count(&rx->cnt.incomplete);
        flags = rx->have_last ? WNC_RX_FLAG_HELD : WNC_RX_FLAG_NO_VECTOR;
    }
    /* A complete vector was just copied to `last`: one copy serves release and hold (flash). */
    if (rx->have_last) {
        memcpy(out->value, rx->last, (size_t)n * sizeof(float));
    }
    if (!b->done) {
        flags |= WNC_RX_FLAG_NO_DONE;
        wnci_count(&rx->cnt.no_done);
    }
    out->flags = flags;
    wnci_count(&rx->cnt.released);
    /* The window learns from released cycles only, so R_c never depends on cycle c's copies. */
    if (b->used) {
        rx->window[rx->win_pos] = b->min_e;
        rx->win_pos = (uint8_t)((rx->win_pos + 1u) % (uint8_t)WNC_RX_LOCK_WINDOW);
        if (rx->win_n < (uint8_t)WNC_RX_LOCK_WINDOW) {
            rx->win_n++;
        }
        update_est(rx);
    }
    rx->cur++;
    /* The buffer of the released cycle now collects cycle cur + 1. */
    buf_reset(b, rx->cur + 1u);
    return 1;
}
