/* test_delay.c — cycle length and per-direction delay (wnc_delay.h). */
#include "wnc_delay.h"
#include "wnc_test.h"

void test_delay(void)
{
    double tau = -1.0;
    uint32_t ticks = 0u;
    /* Thesis ch. 4 / 6 with T_s = 10 ms (READING.md "The delay every chapter uses"):
     * 3 commands -> 0.12 s, 6 measurements -> 0.21 s, 2 commands -> 0.09 s.
     * Independent check: closed form 3 (n_s + 1) T_s. Tolerance 1e-6 s (float64 on host; AVR has
     * 32-bit double, relative eps 6e-8). */
    CHECK(wnc_delay_tau_s(3u, 0.01, WNC_RECON_DQI, &tau) == WNC_OK);
    CHECK_NEAR(tau, 0.12, 1e-6);
    CHECK(wnc_delay_tau_s(6u, 0.01, WNC_RECON_DQI, &tau) == WNC_OK);
    CHECK_NEAR(tau, 0.21, 1e-6);
    CHECK(wnc_delay_tau_s(2u, 0.01, WNC_RECON_DQI, &tau) == WNC_OK);
    CHECK_NEAR(tau, 0.09, 1e-6);
    CHECK(wnc_delay_tau_s(6u, 0.01, WNC_RECON_ZOH, &tau) == WNC_OK);
    CHECK_NEAR(tau, 0.07, 1e-6);
    CHECK(wnc_delay_tau_s(6u, 0.01, WNC_RECON_LIN_DELAYED, &tau) == WNC_OK);
    CHECK_NEAR(tau, 0.14, 1e-6);
    /* Ticks: n_s = 6, T_s = 10 ticks -> C = 70, tau(DQI) = 210 exactly. */
    CHECK(wnc_delay_cycle_ticks(6u, 10u, &ticks) == WNC_OK);
    CHECK(ticks == 70u);
    CHECK(wnc_delay_tau_ticks(6u, 10u, WNC_RECON_DQI, &ticks) == WNC_OK);
    CHECK(ticks == 210u);
    CHECK(wnc_delay_tau_ticks(3u, 10u, WNC_RECON_FOH, &ticks) == WNC_OK);
    CHECK(ticks == 40u);
    /* Errors: bad arguments, overflow beyond 2^31 - 1 ticks, NaN. */
    CHECK(wnc_delay_tau_s(0u, 0.01, WNC_RECON_DQI, &tau) == WNC_E_ARG);
    CHECK(wnc_delay_tau_s((uint8_t)(WNC_MAX_SIGNALS + 1), 0.01, WNC_RECON_DQI, &tau) ==
          WNC_E_ARG);
    CHECK(wnc_delay_tau_s(3u, 0.0, WNC_RECON_DQI, &tau) == WNC_E_ARG);
    CHECK(wnc_delay_tau_s(3u, 0.0 / 0.0, WNC_RECON_DQI, &tau) == WNC_E_ARG);
    CHECK(wnc_delay_tau_s(3u, 0.01, (wnc_recon_mode_t)7, &tau) == WNC_E_ARG);
    CHECK(wnc_delay_tau_s(3u, 0.01, WNC_RECON_DQI, NULL) == WNC_E_ARG);
    ticks = 12345u;
    CHECK(wnc_delay_cycle_ticks(8u, 0x7FFFFFFFul / 9u + 1u, &ticks) == WNC_E_RANGE);
    CHECK(ticks == 12345u);
    CHECK(wnc_delay_cycle_ticks(8u, 0x7FFFFFFFul / 9u, &ticks) == WNC_OK);
    CHECK(wnc_delay_tau_ticks(8u, 0x7FFFFFFFul / 9u, WNC_RECON_DQI, &ticks) == WNC_E_RANGE);
    CHECK(wnc_delay_cycle_ticks(3u, 0u, &ticks) == WNC_E_ARG);
    {
        wnc_link_cfg_t cfg = {10u, 6u, 2u, 1u, 1u, 1u, 0u, {0u}};
        CHECK(wnc_link_cfg_check(&cfg) == WNC_OK);
        cfg.slot_ticks = 11u; /* not divisible by r_p */
        CHECK(wnc_link_cfg_check(&cfg) == WNC_E_CONFIG);
        cfg.slot_ticks = 10u;
        cfg.repeats = 1u; /* r_p >= 2 (thesis step 3) */
        CHECK(wnc_link_cfg_check(&cfg) == WNC_E_CONFIG);
        cfg.repeats = 2u;
        cfg.slot_ticks = 0x40000000ul;
        CHECK(wnc_link_cfg_check(&cfg) == WNC_E_RANGE);
        CHECK(wnc_link_cfg_check(NULL) == WNC_E_ARG);
    }
    /* Slot groups: tau = 3 (n_g + 1) T_s. 6 signals in one group at T_s = 35 ms: the cycle of
     * 2 slots is 0.07 s and tau 0.21 s, the thesis layout's delay at T_s = 10 ms. */
    CHECK(wnc_delay_tau_s(1u, 0.035, WNC_RECON_DQI, &tau) == WNC_OK);
    CHECK_NEAR(tau, 0.21, 1e-6);
    CHECK(wnc_delay_tau_s(1u, 0.035, WNC_RECON_ZOH, &tau) == WNC_OK);
    CHECK_NEAR(tau, 0.07, 1e-6);
    {
        wnc_link_cfg_t cfg = {10u, 6u, 2u, 1u, 1u, 1u, 3u, {2u, 3u, 1u}};
        CHECK(wnc_link_cfg_check(&cfg) == WNC_OK);
        CHECK(wnc_link_n_slots(&cfg) == 3u);
        {
            uint8_t len = 0u;
            CHECK(wnc_link_group(&cfg, 0u, &len) == 0u && len == 2u);
            CHECK(wnc_link_group(&cfg, 1u, &len) == 2u && len == 3u);
            CHECK(wnc_link_group(&cfg, 2u, &len) == 5u && len == 1u);
        }
        cfg.group_len[2] = 2u; /* sum 7 != n_s */
        CHECK(wnc_link_cfg_check(&cfg) == WNC_E_CONFIG);
        cfg.group_len[2] = 0u; /* empty group */
        CHECK(wnc_link_cfg_check(&cfg) == WNC_E_CONFIG);
        cfg.n_groups = 7u; /* more groups than signals */
        CHECK(wnc_link_cfg_check(&cfg) == WNC_E_CONFIG);
        cfg.n_groups = 1u;
        cfg.group_len[0] = 6u;
        CHECK(wnc_link_cfg_check(&cfg) == ((WNC_MAX_GROUP >= 6) ? WNC_OK : WNC_E_CONFIG));
        /* The range check uses n_g: 3 (1 + 1) T_s < 2^31 allows a longer slot than n_s = 6. */
        cfg.slot_ticks = 0x7FFFFFFFul / 6u - ((0x7FFFFFFFul / 6u) % 2u);
        CHECK(wnc_link_cfg_check(&cfg) == ((WNC_MAX_GROUP >= 6) ? WNC_OK : WNC_E_CONFIG));
        cfg.group_len[0] = 1u;
        cfg.n_groups = 6u;
        cfg.group_len[1] = cfg.group_len[2] = cfg.group_len[3] = 1u;
        cfg.group_len[4] = cfg.group_len[5] = 1u;
        CHECK(wnc_link_cfg_check(&cfg) == WNC_E_RANGE);
    }
}
