/* wnc_recon.c — ZOH, FOH, delayed linear and delayed quadratic reconstruction (thesis 3.2.9).
 * Local-time Newton form; see wnc_recon.h for the formulas and why not the Vandermonde form. */
#include "wnc_recon.h"

#include <string.h>

/* Newton iterations for the reciprocal x = 1/T from x0 = 2^-bits(T) (so that e0 = 1 - T x0 is in
 * (0, 1/2] and e_{i+1} = e_i^2): 5 steps reach 2^-32, the 6th absorbs float rounding. Only
 * multiplies and subtractions: no float division (a soft-float routine of ~300 B on AVR) is
 * linked, and none runs per evaluation. */
#define RECIP_NEWTON_STEPS 6u

/* IEEE-754 single-precision bit pattern of 1.0f. */
#define ONE_F32_BITS 0x3F800000ul

WNC_STATIC_ASSERT(sizeof(float) == sizeof(uint32_t), float_is_32_bit);

static float reciprocal(uint32_t t)
{
    const float tf = (float)t;
    float x = 1.0f;
    uint8_t i;
    while (t != 0u) {
        t >>= 1;
        x *= 0.5f;
    }
    for (i = 0u; i < RECIP_NEWTON_STEPS; ++i) {
        x = x * (2.0f - tf * x);
    }
    return x;
}

int wnc_recon_init(wnc_recon_t *r, uint8_t n_signals, uint32_t period_ticks)
{
    if ((r == NULL) || (n_signals < 1u) || (n_signals > WNC_MAX_SIGNALS) || (period_ticks == 0u) ||
        (period_ticks >= 0x80000000ul)) {
        return WNC_E_ARG;
    }
    memset(r, 0, sizeof *r);
    r->n = n_signals;
    r->period_ticks = period_ticks;
    r->inv_period = reciprocal(period_ticks);
    return WNC_OK;
}

int wnc_recon_push(wnc_recon_t *r, uint32_t t_k, const float *vec)
{
    uint8_t i;
    if ((r == NULL) || (vec == NULL)) {
        return WNC_E_ARG;
    }
    /* Backward differences of the new sample (once per push, not per evaluation): with the
     * previous phi_k and d, d' = phi_new - phi_k and D2h' = (d' - d) / 2. Rows not yet backed by
     * enough samples hold differences against 0; the modes that read them need count >= 2, 3. */
    for (i = 0u; i < r->n; ++i) {
        const float d = vec[i] - r->coef[0][i];
        r->coef[2][i] = 0.5f * (d - r->coef[1][i]);
        r->coef[1][i] = d;
        r->coef[0][i] = vec[i];
    }
    r->t_last = t_k;
    if (r->count < 3u) {
        r->count++;
    }
    return WNC_OK;
}

float wnc_recon_local(wnc_recon_mode_t mode, float p0, float p1, float p2, float s)
{
    float d1;
    switch (mode) {
    case WNC_RECON_ZOH:
        return p2;
    case WNC_RECON_FOH:
        return p2 + s * (p2 - p1);
    case WNC_RECON_LIN_DELAYED:
        return p1 + s * (p2 - p1);
    case WNC_RECON_DQI:
        /* theta in Newton form on the nodes 0, 1, 2 (t_{k-2}, t_{k-1}, t_k) at s, i.e.
         * phi_r(t) = theta(t - 2T) of eq. 3.8 in local time. */
        d1 = p1 - p0;
        return p0 + s * (d1 + 0.5f * (s - 1.0f) * ((p2 - p1) - d1));
    default:
        return 0.0f;
    }
}

int wnc_recon_eval(const wnc_recon_t *r, wnc_recon_mode_t mode, uint32_t t, float *out)
{
    uint8_t need;
    uint8_t i;
    uint32_t dt;
    float s;
    float a;
    float b;
    const float *p;
    const float *d;
    const float *h;
    int stale = 0;
    if ((r == NULL) || (out == NULL)) {
        return WNC_E_ARG;
    }
    /* Samples each mode needs: ZOH 1, FOH and LIN_DELAYED 2, DQI 3 (enum values 0..3). */
    if ((unsigned)mode > (unsigned)WNC_RECON_DQI) {
        return WNC_E_ARG;
    }
    need = (mode == WNC_RECON_ZOH) ? 1u : ((mode == WNC_RECON_DQI) ? 3u : 2u);
    if (r->count < need) {
        return WNC_E_NOTREADY;
    }
    dt = t - r->t_last;
    if (dt >= 0x80000000ul) { /* before t_k */
        s = 0.0f;
        stale = 1;
    } else if (dt >= r->period_ticks) { /* end of the interval; beyond: next sample overdue */
        s = 1.0f;
        stale = (dt > r->period_ticks) ? 1 : 0;
    } else {
        uint32_t bits;
        s = (float)dt * r->inv_period;
        /* Rounding can give 1 + 1 ulp for T > 2^23: clamp. s >= 0, so its IEEE-754 bits order
         * like the values (an integer compare: no float comparison routine linked on AVR). */
        memcpy(&bits, &s, sizeof bits);
        if (bits > ONE_F32_BITS) {
            s = 1.0f;
        }
    }
    p = r->coef[0];
    d = r->coef[1];
    /* One loop for every mode, out = phi_k + a (d + b D2h) (formulas: wnc_recon_t):
     * FOH a = s, LIN_DELAYED a = s - 1, both with b = 0 and d in place of D2h; DQI a = s - 2,
     * b = s - 1. ZOH copies phi_k. FOH and LIN_DELAYED must not read D2h: 0 * D2h is NaN when
     * phi_{k-2}, a sample they do not use, is NaN or inf or its difference overflows; 0 * d adds
     * an exact 0 to the finite d these schemes use anyway. The mode is looked at once. */
    if (mode == WNC_RECON_ZOH) {
        memcpy(out, p, (size_t)r->n * sizeof(float));
        return stale;
    }
    b = 0.0f;
    h = d;
    if (mode == WNC_RECON_FOH) {
        a = s;
    } else if (mode == WNC_RECON_LIN_DELAYED) {
        a = s - 1.0f;
    } else {
        a = s - 2.0f;
        b = s - 1.0f;
        h = r->coef[2];
    }
    for (i = 0u; i < r->n; ++i) {
        out[i] = p[i] + a * (d[i] + b * h[i]);
    }
    return stale;
}
