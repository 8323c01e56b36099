/* test_recon.c — reconstruction schemes (thesis 3.2.9, eq. 3.8) and float32 precision. */
#include <math.h>
#include <string.h>

#include "wnc_recon.h"
#include "wnc_test.h"

/* Solve the absolute-time Vandermonde system of eq. 3.8 in float32 (Gaussian elimination with
 * partial pivoting) and evaluate theta(t - 2T). This is the formulation the core avoids. */
static float vandermonde_f32(float kT, float T, const float phi[3], float t)
{
    float a[3][4];
    float x[3];
    int i;
    int j;
    int r;
    for (i = 0; i < 3; ++i) {
        float ti = kT - (float)i * T;
        a[i][0] = ti * ti;
        a[i][1] = ti;
        a[i][2] = 1.0f;
        a[i][3] = phi[i]; /* phi(kT), phi(kT - T), phi(kT - 2T) */
    }
    for (j = 0; j < 3; ++j) {
        int p = j;
        for (r = j + 1; r < 3; ++r) {
            if (fabsf(a[r][j]) > fabsf(a[p][j])) {
                p = r;
            }
        }
        for (i = 0; i < 4; ++i) {
            float tmp = a[j][i];
            a[j][i] = a[p][i];
            a[p][i] = tmp;
        }
        for (r = j + 1; r < 3; ++r) {
            float m = a[r][j] / a[j][j];
            for (i = j; i < 4; ++i) {
                a[r][i] -= m * a[j][i];
            }
        }
    }
    for (j = 2; j >= 0; --j) {
        float acc = a[j][3];
        for (i = j + 1; i < 3; ++i) {
            acc -= a[j][i] * x[i];
        }
        x[j] = acc / a[j][j];
    }
    t -= 2.0f * T;
    return (x[0] * t + x[1]) * t + x[2];
}

static double test_signal(double t)
{
    /* Thesis 3.2.9 test signal. */
    return sin(2.0 * t) * sin(3.0 * t) / (2.0 + cos(4.0 * t));
}

static void test_formulas(void)
{
    wnc_recon_t r;
    float v[2];
    float out[2];
    uint32_t k;
    uint32_t t;
    const uint32_t T = 70u;
    /* Quadratic q(t) = 0.5 + 0.25 t' - 0.125 t'^2 (t' = t/T): DQI must reproduce q(t - 2T)
     * exactly (up to float rounding) for every t, LIN_DELAYED must be exact for a line. */
    CHECK(wnc_recon_init(&r, 2u, T) == WNC_OK);
    CHECK(wnc_recon_eval(&r, WNC_RECON_ZOH, 0u, out) == WNC_E_NOTREADY);
    for (k = 0u; k < 6u; ++k) {
        float tk = (float)k;
        v[0] = 0.5f + 0.25f * tk - 0.125f * tk * tk;
        v[1] = 2.0f - 3.0f * tk;
        CHECK(wnc_recon_push(&r, 1000u + k * T, v) == WNC_OK);
        if (k == 1u) {
            CHECK(wnc_recon_eval(&r, WNC_RECON_DQI, 1000u + T, out) == WNC_E_NOTREADY);
            CHECK(wnc_recon_eval(&r, WNC_RECON_LIN_DELAYED, 1000u + T, out) == 0);
        }
        if (k < 2u) {
            continue;
        }
        for (t = 0u; t <= T; t += 7u) {
            float tp = (float)k + (float)t / (float)T - 2.0f; /* (t - 2T) in units of T */
            CHECK(wnc_recon_eval(&r, WNC_RECON_DQI, 1000u + k * T + t, out) == 0);
            CHECK_NEAR(out[0], 0.5f + 0.25f * tp - 0.125f * tp * tp, 1e-5f);
            CHECK_NEAR(out[1], 2.0f - 3.0f * tp, 1e-5f);
            tp += 1.0f; /* LIN_DELAYED: delay T */
            CHECK(wnc_recon_eval(&r, WNC_RECON_LIN_DELAYED, 1000u + k * T + t, out) == 0);
            CHECK_NEAR(out[1], 2.0f - 3.0f * tp, 1e-5f);
            /* ZOH holds phi_k; FOH extrapolates the last two samples (exact for a line). */
            CHECK(wnc_recon_eval(&r, WNC_RECON_ZOH, 1000u + k * T + t, out) == 0);
            CHECK(out[1] == 2.0f - 3.0f * (float)k);
            CHECK(wnc_recon_eval(&r, WNC_RECON_FOH, 1000u + k * T + t, out) == 0);
            CHECK_NEAR(out[1], 2.0f - 3.0f * (tp + 1.0f), 1e-5f);
        }
    }
    /* Outside [t_k, t_k + T]: clamped and reported stale, no extrapolation. */
    CHECK(wnc_recon_eval(&r, WNC_RECON_DQI, 1000u + 5u * T + T + 50u, out) == 1);
    CHECK(wnc_recon_eval(&r, WNC_RECON_DQI, 1000u + 5u * T + T, v) == 0);
    CHECK(out[0] == v[0] && out[1] == v[1]);
    CHECK(wnc_recon_eval(&r, WNC_RECON_DQI, 1000u + 5u * T - 1u, out) == 1);
    CHECK(wnc_recon_eval(&r, (wnc_recon_mode_t)9, 0u, out) == WNC_E_ARG);
    CHECK(wnc_recon_init(&r, 0u, T) == WNC_E_ARG);
    CHECK(wnc_recon_init(&r, 2u, 0u) == WNC_E_ARG);
    /* Continuity of DQI across a push: end of one interval == start of the next (phi_{k-1}). */
    CHECK(wnc_recon_local(WNC_RECON_DQI, 1.0f, 4.0f, -2.0f, 1.0f) == 4.0f);
    CHECK(wnc_recon_local(WNC_RECON_DQI, 1.0f, 4.0f, -2.0f, 0.0f) == 1.0f);
    CHECK(wnc_recon_local(WNC_RECON_DQI, 1.0f, 4.0f, -2.0f, 2.0f) == -2.0f);
}

/* Eq. 3.8 in absolute kT loses float32 precision as kT grows; the local form does not.
 * Reference: the same interpolant in local form in double (32-bit on AVR, where the reference is
 * as precise as the local float form, so the local error is 0 there). */
static void test_vandermonde_precision(void)
{
    static const float kts[4] = {1.0f, 100.0f, 1000.0f, 10000.0f};
    const float T = 0.07f;
    float err_abs[4];
    float err_loc[4];
    int n;
    for (n = 0; n < 4; ++n) {
        float worst_abs = 0.0f;
        float worst_loc = 0.0f;
        int j;
        /* Eight sample instants near each magnitude, worst case over them and over s. */
        for (j = 0; j < 8; ++j) {
            float kT = kts[n] + 0.37f * (float)j;
            float phi[3];
            int i;
            phi[0] = (float)test_signal((double)kT);
            phi[1] = (float)test_signal((double)kT - (double)T);
            phi[2] = (float)test_signal((double)kT - 2.0 * (double)T);
            for (i = 0; i <= 10; ++i) {
                double s = (double)i / 10.0;
                double d1 = (double)phi[1] - (double)phi[2];
                double d2 = (double)phi[0] - 2.0 * (double)phi[1] + (double)phi[2];
                double ref = (double)phi[2] + s * (d1 + 0.5 * (s - 1.0) * d2);
                float loc = wnc_recon_local(WNC_RECON_DQI, phi[2], phi[1], phi[0], (float)s);
                float abs_v = vandermonde_f32(kT, T, phi, kT + (float)s * T);
                float e1 = (float)fabs((double)abs_v - ref);
                float e2 = (float)fabs((double)loc - ref);
                worst_abs = (e1 > worst_abs) ? e1 : worst_abs;
                worst_loc = (e2 > worst_loc) ? e2 : worst_loc;
            }
        }
        err_abs[n] = worst_abs;
        err_loc[n] = worst_loc;
        WT_PRINTF("recon: kT = %ld s: max |error| x1e6: vandermonde f32 %ld, local f32 %ld\n",
                  (long)kts[n], (long)(worst_abs * 1e6f), (long)(worst_loc * 1e6f));
    }
    /* Local form: float32 rounding only (|phi| < 1: 1e-6) at every kT. */
    for (n = 0; n < 4; ++n) {
        CHECK(err_loc[n] < 1e-6f);
    }
    /* Absolute form: fine at kT = 1 s, useless at kT = 1000 s (error of order of the signal,
     * |phi| <= 0.6), growing with kT. Thresholds: 1e-4 at 1 s, 1e-2 at 1000 s. */
    CHECK(err_abs[0] < 1e-4f);
    CHECK(err_abs[2] > 1e-2f);
    CHECK(err_abs[3] > err_abs[1]);
}

/* The evaluation keeps backward differences (computed at push) instead of the samples: it must
 * agree with the stateless local form (the formula checked against eq. 3.8 above) for every mode.
 * Reference: wnc_recon_local() on the same three samples and the exact s = dt / T (double).
 * Tolerance: samples in [-1, 1], a handful of float32 roundings in either form plus the rounding
 * of s: 2e-6 (measured on the host: < 6e-7). */
static void test_eval_matches_local(void)
{
    static const wnc_recon_mode_t modes[4] = {WNC_RECON_ZOH, WNC_RECON_FOH, WNC_RECON_LIN_DELAYED,
                                              WNC_RECON_DQI};
    static const uint32_t periods[5] = {1u, 3u, 70u, 17500u, 0x7FFFFFFFul};
    wnc_recon_t r;
    float phi[3][3]; /* [sample k-2, k-1, k][signal] */
    float out[3];
    float worst = 0.0f;
    int trial;
    wt_seed(0x5eed1234u);
    for (trial = 0; trial < 10 * WT_SCALE; ++trial) {
        const uint32_t T = periods[trial % 5];
        const uint32_t t0 = wt_rand();
        int k;
        int m;
        uint8_t i;
        CHECK(wnc_recon_init(&r, 3u, T) == WNC_OK);
        for (k = 0; k < 3; ++k) {
            for (i = 0u; i < 3u; ++i) {
                phi[k][i] = (float)((int32_t)wt_below(2000001u) - 1000000) * 1e-6f;
            }
            CHECK(wnc_recon_push(&r, t0 + (uint32_t)k * T, phi[k]) == WNC_OK);
        }
        for (m = 0; m < 4; ++m) {
            int j;
            for (j = 0; j < 6; ++j) {
                const uint32_t dt = (j == 5) ? T : ((T > 1u) ? wt_below(T) : 0u);
                const float s = (float)((double)dt / (double)T);
                CHECK(wnc_recon_eval(&r, modes[m], t0 + 2u * T + dt, out) == 0);
                for (i = 0u; i < 3u; ++i) {
                    float ref = wnc_recon_local(modes[m], phi[0][i], phi[1][i], phi[2][i], s);
                    float e = (out[i] > ref) ? (out[i] - ref) : (ref - out[i]);
                    worst = (e > worst) ? e : worst;
                    if (modes[m] == WNC_RECON_ZOH) {
                        CHECK(out[i] == phi[2][i]); /* ZOH returns the sample itself */
                    }
                }
            }
        }
    }
    WT_PRINTF("recon: eval vs local form, worst |difference| x1e9: %ld\n", (long)(worst * 1e9f));
    CHECK(worst < 2e-6f);
}

/* s = dt * (1/T) with 1/T from Newton's iteration (no division): against dt / T in double,
 * read through LIN_DELAYED on the samples 0, 1 (output = s). Tolerance 3 float32 ulps of 1. */
static void test_local_time(void)
{
    static const uint32_t periods[6] = {1u, 2u, 7u, 17500u, 16777217u, 0x7FFFFFFFul};
    wnc_recon_t r;
    float v;
    float out;
    int n;
    for (n = 0; n < 6; ++n) {
        const uint32_t T = periods[n];
        uint32_t j;
        CHECK(wnc_recon_init(&r, 1u, T) == WNC_OK);
        v = 0.0f;
        CHECK(wnc_recon_push(&r, 100u, &v) == WNC_OK);
        v = 1.0f;
        CHECK(wnc_recon_push(&r, 100u + T, &v) == WNC_OK);
        for (j = 0u; j <= 8u; ++j) {
            const uint32_t dt = (uint32_t)(((uint64_t)T * (uint64_t)j) / 8u);
            CHECK(wnc_recon_eval(&r, WNC_RECON_LIN_DELAYED, 100u + T + dt, &out) == 0);
            CHECK_NEAR(out, (float)((double)dt / (double)T), 3.6e-7f);
            CHECK(out >= 0.0f && out <= 1.0f);
        }
    }
}

static float bits_f32(uint32_t u)
{
    float f;
    memcpy(&f, &u, sizeof f);
    return f;
}

/* Samples a scheme does not use do not change its output (issue 12 item 3: FOH and LIN_DELAYED
 * computed phi_k + a (d + 0 * D2h), so a NaN/inf phi_{k-2}, or an overflowing difference in it,
 * gave NaN). Reproducer: n = 1, T = 10, samples NaN, 1, 2 at s = 0.5: FOH 2.5, LIN_DELAYED 1.5;
 * then random bit patterns (NaN, inf, subnormals included) for the unused samples against the
 * same history with 0 there, bit for bit. */
static void test_unused_samples(void)
{
    static const wnc_recon_mode_t modes[3] = {WNC_RECON_ZOH, WNC_RECON_FOH, WNC_RECON_LIN_DELAYED};
    wnc_recon_t r;
    wnc_recon_t ref;
    float v;
    float out;
    float out_ref;
    int trial;
    uint32_t differ = 0u;
    CHECK(wnc_recon_init(&r, 1u, 10u) == WNC_OK);
    v = bits_f32(0x7FC00000u);
    CHECK(wnc_recon_push(&r, 0u, &v) == WNC_OK);
    v = 1.0f;
    CHECK(wnc_recon_push(&r, 10u, &v) == WNC_OK);
    v = 2.0f;
    CHECK(wnc_recon_push(&r, 20u, &v) == WNC_OK);
    CHECK(wnc_recon_eval(&r, WNC_RECON_FOH, 25u, &out) == 0);
    CHECK(out == 2.5f);
    CHECK(wnc_recon_eval(&r, WNC_RECON_LIN_DELAYED, 25u, &out) == 0);
    CHECK(out == 1.5f);
    CHECK(wnc_recon_eval(&r, WNC_RECON_ZOH, 25u, &out) == 0);
    CHECK(out == 2.0f);
    /* An overflowing difference two samples back: -3e38, 3e38, 3e38. */
    v = -3e38f;
    CHECK(wnc_recon_push(&r, 30u, &v) == WNC_OK);
    v = 3e38f;
    CHECK(wnc_recon_push(&r, 40u, &v) == WNC_OK);
    CHECK(wnc_recon_push(&r, 50u, &v) == WNC_OK);
    CHECK(wnc_recon_eval(&r, WNC_RECON_FOH, 55u, &out) == 0 && out == 3e38f);
    CHECK(wnc_recon_eval(&r, WNC_RECON_LIN_DELAYED, 55u, &out) == 0 && out == 3e38f);
    wt_seed(0x0badf00du);
    for (trial = 0; trial < 50 * WT_SCALE; ++trial) {
        const float p1 = (float)((int32_t)wt_below(2001u) - 1000) * 0.01f;
        const float p2 = (float)((int32_t)wt_below(2001u) - 1000) * 0.01f;
        const uint32_t dt = wt_below(11u);
        int m;
        CHECK(wnc_recon_init(&r, 1u, 10u) == WNC_OK);
        CHECK(wnc_recon_init(&ref, 1u, 10u) == WNC_OK);
        /* Two unused samples of any bit pattern before phi_{k-1}, phi_k (ZOH: three). */
        v = bits_f32(wt_rand());
        (void)wnc_recon_push(&r, 0u, &v);
        v = bits_f32(wt_rand());
        (void)wnc_recon_push(&r, 10u, &v);
        v = 0.0f;
        (void)wnc_recon_push(&ref, 0u, &v);
        (void)wnc_recon_push(&ref, 10u, &v);
        v = p1;
        (void)wnc_recon_push(&r, 20u, &v);
        (void)wnc_recon_push(&ref, 20u, &v);
        v = p2;
        (void)wnc_recon_push(&r, 30u, &v);
        (void)wnc_recon_push(&ref, 30u, &v);
        for (m = 0; m < 3; ++m) {
            CHECK(wnc_recon_eval(&r, modes[m], 30u + dt, &out) == 0);
            CHECK(wnc_recon_eval(&ref, modes[m], 30u + dt, &out_ref) == 0);
            differ += (memcmp(&out, &out_ref, sizeof out) != 0) ? 1u : 0u;
        }
        CHECK(wnc_recon_eval(&r, WNC_RECON_ZOH, 30u + dt, &out) == 0 && out == p2);
    }
    CHECK(differ == 0u);
}

void test_recon(void)
{
    test_formulas();
    test_vandermonde_precision();
    test_eval_matches_local();
    test_local_time();
    test_unused_samples();
}
