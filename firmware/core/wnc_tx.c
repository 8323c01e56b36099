/* wnc_tx.c — transmitter of the synchronised scheme (thesis 3.2.8; contract in wnc_tx.h). */
#include "wnc_tx.h"

#include <string.h>

#include "wnci_util.h"

/* The frame index k = slot * r_p + repeat of a cycle fits wnc_tx_t.k (uint16_t). */
WNC_STATIC_ASSERT(((uint32_t)WNC_MAX_SIGNALS + 1u) * (uint32_t)WNC_MAX_REPEATS <= 0xFFFFu, k_fits);

static void count_n(uint32_t *c, uint32_t n)
{
    *c = (n > (UINT32_MAX - *c)) ? UINT32_MAX : (*c + n);
}

int wnc_tx_init(wnc_tx_t *tx, const wnc_link_cfg_t *cfg, uint32_t t0, uint32_t first_cycle)
{
    int rc;
    if ((tx == NULL) || (cfg == NULL)) {
        return WNC_E_ARG;
    }
    rc = wnc_link_cfg_check(cfg);
    if (rc != WNC_OK) {
        return rc;
    }
    memset(tx, 0, sizeof *tx);
    tx->cfg = *cfg;
    tx->sub_ticks = cfg->slot_ticks / cfg->repeats;
    tx->cycle = first_cycle;
    tx->t_next = t0;
    tx->t_cycle_start = t0;
    return WNC_OK;
}

#if WNC_WITH_SIGNING
void wnc_tx_set_signing(wnc_tx_t *tx, wnc_signing_t *signing)
{
    if (tx != NULL) {
        tx->signing = signing;
    }
}
#endif

uint32_t wnc_tx_next_due(const wnc_tx_t *tx)
{
    return (tx == NULL) ? 0u : tx->t_next;
}

int wnc_tx_tick(wnc_tx_t *tx, uint32_t now, const float *sample, uint8_t *buf, size_t cap,
                size_t *len)
{
    uint32_t behind;
    wnc_frame_t f;
    int rc;
    if ((tx == NULL) || (sample == NULL) || (buf == NULL) || (len == NULL)) {
        return WNC_E_ARG;
    }
    *len = 0u;
    behind = now - tx->t_next; /* wrap-safe: "due" means behind < 2^31 */
    if (behind >= 0x80000000ul) {
        return 0;
    }
    if (behind >= tx->sub_ticks) {
        /* Skip the overdue frames older than the latest due one, in O(1) (rare path). */
        const uint16_t per_cycle =
            (uint16_t)(((uint16_t)wnc_link_n_slots(&tx->cfg) + 1u) * tx->cfg.repeats);
        uint32_t steps = behind / tx->sub_ticks;
        uint16_t k = (uint16_t)((uint16_t)tx->slot * tx->cfg.repeats + tx->rep);
        k = (uint16_t)(k + (uint16_t)(steps % per_cycle));
        tx->cycle += steps / per_cycle;
        if (k >= per_cycle) {
            k = (uint16_t)(k - per_cycle);
            tx->cycle++;
        }
        tx->k = k;
        tx->slot = (uint8_t)(k / tx->cfg.repeats);
        tx->rep = (uint8_t)(k % tx->cfg.repeats);
        tx->t_next += steps * tx->sub_ticks;
        count_n(&tx->cnt.skipped, steps);
    }
    /* Steps 1 and 7: sample and hold at the first call of a cycle. */
    if (!tx->have_held || (tx->held_cycle != tx->cycle)) {
        memcpy(tx->held, sample, (size_t)tx->cfg.n_signals * sizeof(float));
        tx->held_cycle = tx->cycle;
        tx->t_cycle_start =
            tx->t_next - ((uint32_t)tx->slot * tx->cfg.repeats + tx->rep) * tx->sub_ticks;
        tx->have_held = 1u;
        wnci_count(&tx->cnt.cycles);
    }
    f.cycle = tx->cycle;
    f.link_id = tx->cfg.link_id;
    f.n_slots = wnc_link_n_slots(&tx->cfg);
    f.repeat = tx->rep;
    f.seq = tx->seq;
    f.sysid = tx->cfg.sysid;
    f.compid = tx->cfg.compid;
    if (tx->slot < f.n_slots) { /* steps 3-5: value slot (one signal, or a group) */
        f.slot = tx->slot;
#if WNC_MAX_GROUP > 1
        {
            uint8_t first = wnc_link_group(&tx->cfg, tx->slot, &f.n_values);
            f.kind = (uint8_t)((f.n_values == 1u) ? WNC_FRAME_SLOT : WNC_FRAME_GROUP);
            memcpy(f.value, &tx->held[first], (size_t)f.n_values * sizeof(float));
        }
#else
        f.kind = (uint8_t)WNC_FRAME_SLOT;
        f.n_values = 1u;
        f.value[0] = tx->held[tx->slot];
#endif
    } else { /* step 6: loop-completion slot */
        f.kind = (uint8_t)WNC_FRAME_DONE;
        f.slot = 0u;
        f.n_values = 0u;
    }
#if WNC_WITH_SIGNING
    rc = (tx->signing != NULL) ? wnc_encode_signed(&f, tx->signing, buf, cap, len)
                               : wnc_encode(&f, buf, cap, len);
#else
    rc = wnc_encode(&f, buf, cap, len);
#endif
    if (rc != WNC_OK) {
        *len = 0u;
        if (rc == WNC_E_NOSPACE) {
            wnci_count(&tx->cnt.no_space);
        }
        return rc;
    }
    /* Advance to the next frame (steps 4, 7, 8). */
    tx->seq++;
    tx->t_next += tx->sub_ticks;
    tx->k++;
    if (++tx->rep >= tx->cfg.repeats) {
        tx->rep = 0u;
        if (++tx->slot > wnc_link_n_slots(&tx->cfg)) {
            tx->slot = 0u;
            tx->k = 0u;
            tx->cycle++;
        }
    }
    wnci_count(&tx->cnt.frames_sent);
    return 1;
}
