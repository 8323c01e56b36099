"""Stability verdicts (ground.controller.stability) against independent computations.

* ``x' = −x(t − τ)``: the roots are ``s = W_k(−τ)/τ`` (Lambert W branches; Corless et al. 1996),
  counted directly; the count in ``Re s > 0`` is ``2(⌊(τ − π/2)/2π⌋ + 1)`` past ``π/2`` (the
  closed form of Hayes 1950 for ``s + e^{−sτ}``).
* A loop unstable at τ = 0 and stable only in a window of the delay: the verdict is compared with
  the eigenvalues of a fine Chebyshev discretization of the generator (no root count, no
  certificate), away from the window edges.
* ``design`` → ``analyze margin`` → ``analyze hinf`` on one controller file agree for a
  hand-written file of that loop (the defaults of the three designs are checked in
  tests/controller/test_design_cli.py).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.special import lambertw
from typer.testing import CliRunner

from ground.cli.main import app
from ground.controller.dde import RetardedDDE
from ground.controller.stability import stability_verdict


def _lambert_unstable_count(tau: float) -> int:
    """Roots of s + e^{−sτ} = 0 in Re s > 0: s = W_k(−τ)/τ, over the branches that can reach it."""
    k_max = int(tau / (2 * math.pi)) + 3
    return sum(1 for k in range(-k_max, k_max + 1) if lambertw(-tau, k).real > 0.0)


@pytest.mark.parametrize("tau", [0.5, 1.5, 1.6, 2.0, 8.0, 30.0, 300.0])
def test_scalar_loop_matches_lambert_w(tau: float) -> None:
    v = stability_verdict([[0.0]], [[-1.0]], tau)
    n = _lambert_unstable_count(tau)
    assert v.unstable_roots == n
    assert v.stable is (n == 0) and v.certified
    assert v.delay_margin_s == pytest.approx(math.pi / 2, abs=1e-9)


def test_scalar_loop_huge_delay_closed_form() -> None:
    tau = 1e6
    v = stability_verdict([[0.0]], [[-1.0]], tau)
    assert v.unstable_roots == 2 * (math.floor((tau - math.pi / 2) / (2 * math.pi)) + 1)
    assert not v.stable and v.spectral_abscissa is None  # beyond the spectrum's range
    assert v.methods == ("root_count",)


#: Slightly unstable oscillator with delayed position feedback −0.3 x1(t − τ): unstable at
#: τ = 0 (trace 0.1 > 0), stable only for τ in a window near 4–5 s.
A0 = np.array([[0.0, 1.0], [-1.0, 0.1]])
A1 = np.array([[0.0, 0.0], [-0.3, 0.0]])


def _discretized_abscissa(tau: float) -> float:
    lam = np.linalg.eigvals(RetardedDDE(A0, [(A1, tau)]).generator_matrix(96))
    return float(lam.real.max())


def test_window_loop_against_discretized_spectrum() -> None:
    v0 = stability_verdict(A0, A1, 0.0, window_max_s=6.0)
    assert not v0.stable and v0.delay_margin_s == 0.0
    assert len(v0.windows_s) == 1
    lo, hi = v0.windows_s[0]
    assert 3.5 < lo < hi < 5.5
    for tau in (0.0, 1.0, lo - 0.05, 0.5 * (lo + hi), hi + 0.05, 5.8):
        v = stability_verdict(A0, A1, tau)
        assert v.stable is (_discretized_abscissa(tau) < 0.0), tau
        assert v.stable is (lo < tau < hi)


def test_cyclic_state_is_removed() -> None:
    """A state that feeds nothing (column zero) has s = 0 for every controller: not counted."""
    A = np.zeros((3, 3))
    A[:2, :2] = A0
    A[2, 0] = 1.0  # x3 integrates x1, nothing reads x3
    B1 = np.zeros((3, 3))
    B1[:2, :2] = A1
    v = stability_verdict(A, B1, 4.6)
    assert v.removed_states == (2,) and v.stable
    C = np.array([[0.0, 0.0, 1.0]])  # measured: kept, and then the root s = 0 counts
    assert not stability_verdict(A, B1, 4.6, C).stable


def test_bad_delay_is_refused() -> None:
    for tau in (-1.0, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="finite"):
            stability_verdict(A0, A1, tau)


def test_margin_and_hinf_agree_on_a_loop_unstable_at_zero_delay(
    write_controller, strict_json
) -> None:
    from ground.controller.hinf import hinf_norm

    runner = CliRunner()
    path = write_controller([[-0.3, 0.0]], A=A0.tolist(), tau1_s=2.3, tau2_s=2.3, rate_hz=10.0)
    r = runner.invoke(app, ["analyze", "margin", "--controller", path, "--json"])
    assert r.exit_code == 0, r.output
    m = strict_json(r.stdout)
    assert m["delay_margin_s"] == 0.0  # unstable at τ = 0 ...
    assert m["stable_at_design_delay"] is True  # ... and stable at τ1 + τ2 = 4.6 s
    assert m["stability"]["methods"] == ["root_count", "spectrum"]
    r = runner.invoke(app, ["analyze", "hinf", "--controller", path, "--json"])
    assert r.exit_code == 0, r.output
    h = strict_json(r.stdout)

    def H(w: np.ndarray) -> np.ndarray:  # direct evaluation of C(sI − A − e^{−sτ}BK)⁻¹Q
        s = 1j * w
        return 1.0 / (s * s - 0.1 * s + 1.0 + 0.3 * np.exp(-4.6 * s))

    assert h["hinf_norm"] == pytest.approx(hinf_norm(H).norm, rel=1e-6)
    r = runner.invoke(app, ["analyze", "hinf", "--controller", path, "--tau", "0", "--json"])
    assert r.exit_code == 1 and "unstable" in r.stderr
    assert "error" in strict_json(r.stdout)
