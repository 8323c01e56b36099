"""Ch. 3 design checks: protocol delays, α of eq. 3.16 vs the print, stability windows."""

from __future__ import annotations

import numpy as np
import pytest

from ground.controller.design.crane import alpha_from_zeros, design


@pytest.fixture(scope="module")
def crane():
    return design()


def test_delays_from_the_protocol(crane) -> None:
    cf, _ = crane
    # τ = 3(n_s+1)T_s (READING.md): 5 measurements -> 0.18 s, 3 commands -> 0.12 s
    assert cf.tau1_s == pytest.approx(0.18) and cf.tau2_s == pytest.approx(0.12)
    assert cf.actuation == "tau2"  # eq. 3.9: the command delay is τ2 in ch. 3


def test_alpha_reproduces_the_print_with_reversed_index(crane) -> None:
    cf, _ = crane
    a = cf.design["alpha"]
    printed = cf.design["alpha_printed"]  # §3.2.11, 5 significant digits
    assert a[0] == 0.0 and a[2] == 0.0  # purely imaginary zeros: even polynomial
    assert a[1] == pytest.approx(printed[3], rel=2e-4)  # 0.0526658 vs 0.052667
    assert a[3] == pytest.approx(printed[1], rel=1e-3)  # 4.2262e-5 vs 4.2283e-5
    # and the polynomial vanishes at the cancelled zeros
    num = np.concatenate([np.asarray(a)[::-1], [1.0]])
    for z in cf.design["transmission_zeros"]:
        zc = complex(*z)
        if abs(zc.real) < 1e-6:
            assert abs(np.polyval(num, zc)) < 1e-9


def test_alpha_from_zeros_rejects_zero_at_origin() -> None:
    with pytest.raises(ValueError, match="s = 0"):
        alpha_from_zeros(np.array([0.0 + 0.0j]), 1e-6)


def test_stability_windows_are_bounded_by_crossings(crane) -> None:
    from ground.controller.delay_margin import spectral_abscissa
    from plants.registry import get_plant

    cf, s = crane
    assert s["spectral_abscissa_at_0"] > 0  # printed K: unstable without delay (measured)
    assert s["stable_at_design_delay"]
    tau = cf.tau1_s + cf.tau2_s
    assert any(lo < tau < hi for lo, hi in s["stable_delay_windows_s"])
    cr = get_plant("crane")
    lm = cr.linearize(cr.trim())
    keep = list(range(1, 16))
    A0 = lm.A[np.ix_(keep, keep)]
    A1 = (lm.B @ cf.K @ lm.L)[np.ix_(keep, keep)]
    lo, hi = s["stable_delay_windows_s"][0]
    for edge in (lo, hi):  # the rightmost root is on the axis at each edge (spectral method)
        assert abs(spectral_abscissa(A0, A1, edge)) < 1e-6
