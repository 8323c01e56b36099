/* wnc_link.c — link configuration check (see wnc_common.h). */
#include "wnc_common.h"

#include "wnci_util.h"

void wnci_count(uint32_t *c)
{
    if (*c != UINT32_MAX) {
        ++*c;
    }
}

int wnc_link_cfg_check(const wnc_link_cfg_t *cfg)
{
    if (cfg == NULL) {
        return WNC_E_ARG;
    }
    if ((cfg->n_signals < 1u) || (cfg->n_signals > WNC_MAX_SIGNALS) || (cfg->repeats < 2u) ||
        (cfg->slot_ticks == 0u) || ((cfg->slot_ticks % cfg->repeats) != 0u)) {
        return WNC_E_CONFIG;
    }
#if WNC_MAX_REPEATS < 255 /* (a uint8_t cannot exceed 255: no comparison, no type-limits warning) */
    if (cfg->repeats > WNC_MAX_REPEATS) {
        return WNC_E_CONFIG;
    }
#endif
#if WNC_MAX_GROUP > 1
    if (cfg->n_groups > cfg->n_signals) {
        return WNC_E_CONFIG;
    }
    if (cfg->n_groups > 0u) {
        uint8_t g;
        uint16_t sum = 0u; /* <= 31 groups of <= 20 */
        for (g = 0u; g < cfg->n_groups; ++g) {
            if ((cfg->group_len[g] < 1u) || (cfg->group_len[g] > WNC_MAX_GROUP)) {
                return WNC_E_CONFIG;
            }
            sum = (uint16_t)(sum + cfg->group_len[g]);
        }
        if (sum != cfg->n_signals) {
            return WNC_E_CONFIG;
        }
    }
#else
    if (cfg->n_groups != 0u) {
        return WNC_E_CONFIG;
    }
#endif
    /* The longest interval the core handles is tau of DQI, 3 (n_g + 1) T_s < 2^31. */
    if (cfg->slot_ticks > (0x7FFFFFFFul / (3u * ((uint32_t)wnc_link_n_slots(cfg) + 1u)))) {
        return WNC_E_RANGE;
    }
    return WNC_OK;
}

#if WNC_MAX_GROUP > 1
uint8_t wnc_link_group(const wnc_link_cfg_t *cfg, uint8_t g, uint8_t *len)
{
    uint8_t first = 0u;
    uint8_t i;
    if (cfg->n_groups == 0u) {
        *len = 1u;
        return g;
    }
    for (i = 0u; i < g; ++i) {
        first = (uint8_t)(first + cfg->group_len[i]);
    }
    *len = cfg->group_len[g];
    return first;
}
#endif
