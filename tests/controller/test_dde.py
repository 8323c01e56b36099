"""Characteristic roots of retarded DDEs (ground.controller.dde) against closed forms."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.special

from ground.controller.dde import (
    RetardedDDE,
    chebyshev_differentiation,
    chebyshev_points,
)


def lambert_roots(a: float, b: float, tau: float, branches: range) -> np.ndarray:
    """Roots of s = a + b e^{−sτ}: s = a + W_k(bτ e^{−aτ})/τ (closed form, all branches k)."""
    r = np.array(
        [a + scipy.special.lambertw(b * tau * np.exp(-a * tau), k) / tau for k in branches]
    )
    return r[np.lexsort((-r.imag, -r.real))]


@pytest.mark.parametrize(
    ("a", "b", "tau"),
    [
        (-0.5, -2.0, 0.8),  # oscillatory, stable
        (0.0, -1.0, 1.0),  # x' = −x(t − 1)
        (0.3, -1.2, 0.5),  # unstable without delay term dominating
        (-1.0, 0.5, 2.0),  # positive feedback, real rightmost root
    ],
)
def test_scalar_roots_match_lambert_w(a: float, b: float, tau: float) -> None:
    # Reference: Lambert W closed form (scipy.special.lambertw), branches −4..4.
    ref = lambert_roots(a, b, tau, range(-4, 5))
    got = RetardedDDE([[a]], [([[b]], tau)]).rightmost_roots(5, n_cheb=32)
    # Five roots, plus the conjugate partner of the fifth (pairs are never split).
    assert got.size >= 5 and np.all(np.isin(np.conj(got), got))
    # The rightmost 5 of the closed-form set, matched root by root (Newton-polished).
    for s in got:
        assert np.min(np.abs(ref - s)) < 1e-10 * (1 + abs(s))
    assert abs(got[0].real - ref[0].real) < 1e-10


def test_roots_satisfy_characteristic_equation_multi_delay() -> None:
    A0 = np.array([[0.0, 1.0], [-2.0, -0.3]])
    A1 = np.array([[0.0, 0.0], [-0.5, 0.1]])
    A2 = np.array([[0.1, 0.0], [0.0, -0.2]])
    dde = RetardedDDE(A0, [(A1, 0.4), (A2, 1.1)])
    roots = dde.rightmost_roots(6)
    for s in roots:
        # Independent check: smallest singular value of M(s) vanishes at a root.
        sv = np.linalg.svd(dde.char_matrix(s), compute_uv=False)
        assert sv[-1] < 1e-11 * sv[0]
    # Spectral convergence: a finer discretization gives the same rightmost roots.
    finer = dde.rightmost_roots(6, n_cheb=48)
    np.testing.assert_allclose(roots, finer, atol=1e-10)


def test_zero_delay_reduces_to_matrix_eigenvalues() -> None:
    A0 = np.array([[-1.0, 2.0], [0.0, -3.0]])
    A1 = np.array([[0.5, 0.0], [1.0, 0.2]])
    roots = RetardedDDE(A0, [(A1, 0.0)]).rightmost_roots(2)
    ref = np.linalg.eigvals(A0 + A1)
    np.testing.assert_allclose(np.sort_complex(roots), np.sort_complex(ref), atol=1e-12)


def test_stability_at_quarter_period_delay() -> None:
    # x' = −x(t − τ) is stable iff τ < π/2 (classical; Lambert W).
    assert RetardedDDE([[0.0]], [([[-1.0]], 1.5)]).is_stable()
    assert not RetardedDDE([[0.0]], [([[-1.0]], 1.65)]).is_stable()


def test_chebyshev_differentiation_is_exact_on_polynomials() -> None:
    t = chebyshev_points(8)
    D = chebyshev_differentiation(8)
    np.testing.assert_allclose(D @ t**5, 5 * t**4, atol=1e-11)
    np.testing.assert_allclose(D @ np.ones_like(t), 0.0, atol=1e-13)


def test_invalid_input_is_rejected() -> None:
    with pytest.raises(ValueError, match="square"):
        RetardedDDE(np.zeros((2, 3)), [])
    with pytest.raises(ValueError, match=">= 0"):
        RetardedDDE([[0.0]], [([[1.0]], -1.0)])
    with pytest.raises(ValueError, match="shape"):
        RetardedDDE([[0.0]], [(np.eye(2), 1.0)])
