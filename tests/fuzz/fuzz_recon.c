/*
 * fuzz_recon.c — libFuzzer harness of the reconstruction (wnc_recon.h) with any float bit
 * patterns as samples (NaN, inf, subnormals, huge values), any periods, push instants and
 * evaluation instants. Asserts:
 * - return codes: WNC_E_ARG for an unknown mode or an invalid period at init; WNC_E_NOTREADY
 *   (output untouched) while fewer samples than the mode needs were pushed; otherwise 0, or 1
 *   exactly when t is outside [t_k, t_k + T] (wrap-aware);
 * - ZOH returns phi_k bit for bit;
 * - each scheme depends only on the samples it uses: the output equals, bit for bit, that of a
 *   fresh reconstructor given only those samples, with phi_{k-2} replaced by NaN for FOH and
 *   LIN_DELAYED (issue 12 item 3);
 * - for finite samples below 1e30 in magnitude, the output is finite and within 1e-5 of the
 *   largest sample's magnitude of the formulas of wnc_recon.h evaluated in double with
 *   s = dt / T (an independent computation).
 */
#include "fuzz_common.h"
#include "wnc_recon.h"

#define SAMPLE_LIMIT 1e30f

static float hist[3][WNC_MAX_SIGNALS]; /* phi_{k-2}, phi_{k-1}, phi_k as pushed */
static uint32_t hist_t[3];

static int need_of(wnc_recon_mode_t mode)
{
    return (mode == WNC_RECON_ZOH) ? 1 : ((mode == WNC_RECON_DQI) ? 3 : 2);
}

/* The formulas of wnc_recon.h in double, DQI in forward Newton form from phi_{k-2}: written
 * apart on purpose (the core uses backward differences from phi_k in float). */
static double reference(wnc_recon_mode_t mode, double p0, double p1, double p2, double s)
{
    switch (mode) {
    case WNC_RECON_ZOH:
        return p2;
    case WNC_RECON_FOH:
        return p2 + s * (p2 - p1);
    case WNC_RECON_LIN_DELAYED:
        return p1 + s * (p2 - p1);
    default:
        return p0 + s * (p1 - p0) + 0.5 * s * (s - 1.0) * (p2 - 2.0 * p1 + p0);
    }
}

static void check_eval(const wnc_recon_t *r, uint8_t n, uint32_t period, uint8_t count,
                       wnc_recon_mode_t mode, uint32_t t)
{
    static wnc_recon_t shadow;
    float out[WNC_MAX_SIGNALS];
    float out2[WNC_MAX_SIGNALS];
    const float sentinel = 12345.0f;
    uint32_t dt;
    uint8_t i;
    int rc;
    int need;
    int expect_stale;
    double s;
    for (i = 0u; i < WNC_MAX_SIGNALS; ++i) {
        out[i] = sentinel;
    }
    rc = wnc_recon_eval(r, mode, t, out);
    if ((unsigned)mode > (unsigned)WNC_RECON_DQI) {
        FUZZ_CHECK(rc == WNC_E_ARG);
        return;
    }
    need = need_of(mode);
    if (count < need) {
        FUZZ_CHECK(rc == WNC_E_NOTREADY);
        for (i = 0u; i < WNC_MAX_SIGNALS; ++i) {
            FUZZ_CHECK(fz_same_bits(out[i], sentinel));
        }
        return;
    }
    dt = t - hist_t[2];
    expect_stale = (dt >= 0x80000000u) || (dt > period);
    FUZZ_CHECK(rc == expect_stale);
    for (i = n; i < WNC_MAX_SIGNALS; ++i) {
        FUZZ_CHECK(fz_same_bits(out[i], sentinel)); /* only n values written */
    }
    /* A fresh reconstructor with only the samples the mode uses (NaN for an unused phi_{k-2}). */
    FUZZ_CHECK(wnc_recon_init(&shadow, n, period) == WNC_OK);
    if (mode == WNC_RECON_DQI) {
        FUZZ_CHECK(wnc_recon_push(&shadow, hist_t[0], hist[0]) == WNC_OK);
    } else {
        float nan_vec[WNC_MAX_SIGNALS];
        const uint32_t nan_bits = 0x7FC00001u;
        for (i = 0u; i < WNC_MAX_SIGNALS; ++i) {
            memcpy(&nan_vec[i], &nan_bits, sizeof nan_bits);
        }
        FUZZ_CHECK(wnc_recon_push(&shadow, hist_t[0], nan_vec) == WNC_OK);
    }
    FUZZ_CHECK(wnc_recon_push(&shadow, hist_t[1], hist[1]) == WNC_OK);
    FUZZ_CHECK(wnc_recon_push(&shadow, hist_t[2], hist[2]) == WNC_OK);
    FUZZ_CHECK(wnc_recon_eval(&shadow, mode, t, out2) == rc);
    FUZZ_CHECK(memcmp(out, out2, (size_t)n * sizeof(float)) == 0);
    s = (dt >= 0x80000000u) ? 0.0 : ((dt >= period) ? 1.0 : (double)dt / (double)period);
    for (i = 0u; i < n; ++i) {
        const int first = 3 - need;
        double worst = 0.0;
        int j;
        int ok = 1;
        if (mode == WNC_RECON_ZOH) {
            FUZZ_CHECK(fz_same_bits(out[i], hist[2][i]));
            continue;
        }
        for (j = first; j < 3; ++j) {
            const float x = hist[j][i];
            ok = ok && fz_finite(x) && x < SAMPLE_LIMIT && x > -SAMPLE_LIMIT;
            if (ok) {
                const double a = (x < 0.0f) ? -(double)x : (double)x;
                worst = (a > worst) ? a : worst;
            }
        }
        if (ok) {
            const double ref = reference(mode, hist[0][i], hist[1][i], hist[2][i], s);
            const double err = (double)out[i] - ref;
            FUZZ_CHECK(fz_finite(out[i]));
            FUZZ_CHECK(err <= 1e-5 * worst + 1e-37 && -err <= 1e-5 * worst + 1e-37);
        }
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static wnc_recon_t r;
    fz_in_t in = {data, size, 0u};
    const uint8_t b0 = fz_u8(&in);
    const uint8_t n = (uint8_t)(b0 % (WNC_MAX_SIGNALS + 1u)); /* 0: invalid */
    const uint32_t period = (b0 & 0x80u) ? fz_u32(&in) : (uint32_t)fz_u16(&in);
    uint8_t count = 0u;
    uint32_t t = fz_u32(&in);
    int rc = wnc_recon_init(&r, n, period);
    if (n < 1u || period == 0u || period >= 0x80000000u) {
        FUZZ_CHECK(rc == WNC_E_ARG);
        return 0;
    }
    FUZZ_CHECK(rc == WNC_OK);
    memset(hist, 0, sizeof hist);
    memset(hist_t, 0, sizeof hist_t);
    while (fz_more(&in)) {
        const uint8_t op = fz_u8(&in);
        if ((op & 3u) < 2u) { /* push, normally one period later; op bit 2: any instant */
            float v[WNC_MAX_SIGNALS];
            uint8_t i;
            for (i = 0u; i < n; ++i) {
                v[i] = (op & 8u) ? (float)(int8_t)fz_u8(&in) * 0.25f : fz_f32(&in);
            }
            t = (op & 4u) ? fz_u32(&in) : t + period;
            FUZZ_CHECK(wnc_recon_push(&r, t, v) == WNC_OK);
            memmove(hist[0], hist[1], sizeof hist[0]);
            memmove(hist[1], hist[2], sizeof hist[1]);
            memset(hist[2], 0, sizeof hist[2]);
            memcpy(hist[2], v, (size_t)n * sizeof(float));
            hist_t[0] = hist_t[1];
            hist_t[1] = hist_t[2];
            hist_t[2] = t;
            if (count < 3u) {
                count++;
            }
        } else { /* evaluate: inside the interval (op bit 2 clear) or anywhere */
            const wnc_recon_mode_t mode = (wnc_recon_mode_t)((op >> 3) % 5u);
            const uint32_t at = (op & 4u) ? hist_t[2] + fz_u32(&in)
                                          : hist_t[2] + (uint32_t)((uint64_t)fz_u16(&in) *
                                                                   period / 65535u);
            check_eval(&r, n, period, count, mode, at);
        }
    }
    return 0;
}

/* Seeds: the thesis-style use (pushes one period apart, evaluations across the interval) with
 * small values, with float bit patterns, and with NaN / inf / 3e38 in the history. */
size_t fuzz_seed(unsigned k, uint8_t *buf, size_t cap)
{
    fz_out_t o = {buf, cap, 0u, 0};
    static const uint32_t specials[6] = {0x7FC00000u, 0x7F800000u, 0xFF800000u, 0x7F61B1E6u,
                                         0x00000001u, 0x3F800000u};
    unsigned j;
    if (k >= 5u) {
        return 0u;
    }
    fz_put_u8(&o, (uint8_t)(1u + k)); /* n = 1 + k signals, 16-bit period */
    fz_put_u8(&o, (uint8_t)(10u + 60u * k));
    fz_put_u8(&o, (uint8_t)k);
    fz_put_u32(&o, 0xFFFFFF00u * (k & 1u)); /* first instant (odd k: near the wrap) */
    for (j = 0u; j < 12u; ++j) {
        unsigned i;
        unsigned m;
        if (k == 0u) {
            fz_put_u8(&o, 8u); /* push small values */
            for (i = 0u; i < 1u + k; ++i) {
                fz_put_u8(&o, (uint8_t)(j * 3u + i));
            }
        } else {
            fz_put_u8(&o, 0u); /* push float bit patterns */
            for (i = 0u; i < 1u + k; ++i) {
                fz_put_u32(&o, (k >= 3u && (j + i) % 4u == 1u) ? specials[(j + i + k) % 6u]
                                                                 : 0x3E800000u + 0x1000u * j);
            }
        }
        for (m = 0u; m < 5u; ++m) {
            fz_put_u8(&o, (uint8_t)(2u | (m << 3))); /* evaluate mode m inside the interval */
            fz_put_u8(&o, (uint8_t)(j * 40u));
            fz_put_u8(&o, (uint8_t)(j * 20u));
        }
    }
    return o.n;
}
