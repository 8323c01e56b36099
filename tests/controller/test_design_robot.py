"""Ch. 4 reference checks: D/O diagonal structure, both ‖(h_Ξ)_i‖∞, allotment, delay margin."""

from __future__ import annotations

import numpy as np
import pytest

from ground.controller.design.robot import assemble_K, design


@pytest.fixture(scope="module")
def printed():
    return design()


def test_printed_K_reference_values(printed) -> None:
    _, s = printed
    # §4.4 prints J = 0.5642; READING.md: it is ‖(h_Ξ)_1‖∞ alone. Ours 0.564254 (refined peak);
    # the print is 0.5642 (truncated, or a coarser grid peak): agreement within 1e-4.
    assert s["h_xi_inf_norms"][0] == pytest.approx(0.5642, abs=1e-4)
    # the real max is the second element (measured 7.1022, no thesis value)
    assert s["J"] == s["h_xi_inf_norms"][1] > 7.0
    assert s["J"] == pytest.approx(s["J_elementwise_check"], rel=1e-9)  # two H∞ paths
    assert s["xi_offdiag_max"] < 1e-12  # D/O diagonal (§4.3.2)
    assert s["delay_margin_s"] == pytest.approx(s["delay_margin_spectral_s"], abs=1e-6)
    assert s["delay_margin_s"] > 0.33  # stable at τ1 + τ2 of §4.4
    assert s["decoupling_offdiag_rel"] < 1e-8
    q1, q3 = s["allotment_q1_q3_dc"]
    assert q1 == pytest.approx(1.0 * q3, rel=1e-9)  # eq. 4.10 with μ = 1


def test_do_sparsity_diagonalizes_for_random_gains() -> None:
    from ground.controller.controller_file import load_design_data
    from ground.controller.delay_loop import DelayedStateFeedback
    from plants.registry import get_plant

    rb = get_plant("robot")
    lm = rb.linearize(rb.trim())
    free = load_design_data("robot")["free_entries"]
    Ks = assemble_K(np.random.default_rng(3).uniform(-1, 1, (5, len(free))), free, (3, 6))
    H = DelayedStateFeedback(lm.A, lm.B, lm.Q, lm.C).disturbance_response(Ks, 0.33)
    assert np.abs(H[..., 0, 1]).max() < 1e-12 and np.abs(H[..., 1, 0]).max() < 1e-12


def test_small_search_respects_structure_and_stability() -> None:
    cf, s = design(search=True, n_total=15, seed=1)
    K = cf.K
    zero = [(0, 1), (0, 4), (1, 0), (1, 2), (1, 3), (1, 5), (2, 1), (2, 4)]  # §4.3.2
    assert all(K[i, j] == 0.0 for i, j in zero)
    assert s["delay_margin_s"] > 0.33
    assert cf.design["search"]["n_accepted"] <= 15
    assert s["J"] == pytest.approx(cf.design["search"]["cost"], rel=1e-6)
