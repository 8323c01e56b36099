"""Delay-independent stability test of thesis §2.3.1 (conditions a–c, after [15]).

System ``x' = A1 x(t) + A3 x(t − h)``. §2.3.1 states it is stable for every ``h ≥ 0`` if and
only if

a) ``A1`` is Hurwitz,
b) ``ρ(A1⁻¹ A3) < 1``, or ``ρ(A1⁻¹ A3) = 1`` but ``det(A1 + A3) ≠ 0``, and
c) ``ρ((jωI − A1)⁻¹ A3) < 1`` for every ``ω > 0``,

with ``ρ`` the spectral radius. Condition (c) is a supremum over ω; it is evaluated by a sweep
(grid including ω → 0 and a log grid) with golden-section refinement of the largest peak
(:func:`ground.controller.hinf.hinf_norm` with the spectral radius as gain), and reported as
the supremum value so the margin to 1 is visible.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ground.controller.hinf import frequency_grid, hinf_norm

__all__ = ["DelayIndependentResult", "delay_independent_stability"]

Array = NDArray[np.float64]

#: |ρ − 1| below this counts as "ρ = 1" in condition (b).
RHO_ONE_TOL = 1e-12


@dataclass(frozen=True)
class DelayIndependentResult:
    """Outcome of the three conditions, with the numbers behind them.

    Attributes
    ----------
    a : bool
        ``A1`` Hurwitz; ``spectral_abscissa_a1`` is its largest real part.
    b : bool
        Condition (b); ``rho_b = ρ(A1⁻¹A3)`` and ``det_sum = det(A1 + A3)``.
    c : bool
        Condition (c); ``rho_c_sup`` is ``sup_{ω>0} ρ((jωI − A1)⁻¹A3)`` at ``omega_c_rad_s``.
    """

    a: bool
    b: bool
    c: bool
    spectral_abscissa_a1: float
    rho_b: float
    det_sum: float
    rho_c_sup: float
    omega_c_rad_s: float

    @property
    def stable(self) -> bool:
        """All three conditions hold."""
        return self.a and self.b and self.c

    def to_json(self) -> dict[str, float | bool]:
        """Plain-JSON form."""
        return {
            "a": self.a,
            "b": self.b,
            "c": self.c,
            "stable_independent_of_delay": self.stable,
            "spectral_abscissa_a1": self.spectral_abscissa_a1,
            "rho_b": self.rho_b,
            "det_A1_plus_A3": self.det_sum,
            "rho_c_sup": self.rho_c_sup,
            "omega_c_rad_s": self.omega_c_rad_s,
        }


def _spectral_radius(M: NDArray[np.complex128]) -> Array:
    return np.abs(np.linalg.eigvals(M)).max(axis=-1)


def delay_independent_stability(
    A1: ArrayLike, A3: ArrayLike, omega_grid: Array | None = None
) -> DelayIndependentResult:
    """Evaluate conditions (a)–(c) of §2.3.1 for ``x' = A1 x + A3 x(t − h)``.

    Parameters
    ----------
    A1, A3 : array_like, shape (n, n)
    omega_grid : ndarray, optional
        Sweep grid for (c), increasing from 0. Default: 0 and 600 log points on
        ``[10⁻⁶ ω_b, 10 ω_b]`` with ``ω_b = ‖A1‖₂ + ‖A3‖₂``; beyond ``ω_b``,
        ``ρ ≤ ‖A3‖/(ω − ‖A1‖) < 1``, so the supremum that matters lies inside the grid.
        (ω = 0 is included: the limit ω → 0 of the spectral radius is ``ρ(A1⁻¹A3)``.)

    Returns
    -------
    DelayIndependentResult

    Examples
    --------
    Scalar ``x' = a x + b x(t − h)`` is delay-independently stable iff ``|b| < −a``:

    >>> delay_independent_stability([[-2.0]], [[1.0]]).stable
    True
    >>> delay_independent_stability([[-2.0]], [[-3.0]]).stable
    False
    >>> delay_independent_stability([[-1.0]], [[-1.0]]).stable  # b = a < 0: ρ → 1 as ω → 0+
    True
    """
    A1 = np.atleast_2d(np.asarray(A1, dtype=float))
    A3 = np.atleast_2d(np.asarray(A3, dtype=float))
    n = A1.shape[0]
    alpha = float(np.linalg.eigvals(A1).real.max())
    a = alpha < 0.0
    if a:
        rho_b = float(_spectral_radius(np.linalg.solve(A1, A3)))
    else:
        rho_b = float("nan")
    det_sum = float(np.linalg.det(A1 + A3))
    b = a and (rho_b < 1.0 - RHO_ONE_TOL or (abs(rho_b - 1.0) <= RHO_ONE_TOL and det_sum != 0.0))
    eye = np.eye(n)

    def resolvent_times_A3(w: Array) -> NDArray[np.complex128]:
        M = 1j * w[:, None, None] * eye - A1
        return np.linalg.solve(M, np.broadcast_to(A3, M.shape).astype(complex))

    if omega_grid is None:
        omega_b = float(np.linalg.norm(A1, 2) + np.linalg.norm(A3, 2))
        omega_grid = frequency_grid(1e-6 * omega_b, 10.0 * omega_b, 600)
    omega_pos = float(omega_grid[1])

    def rho(w: Array) -> NDArray[np.complex128]:
        # Condition (c) is over ω > 0 only: at ω = 0, ρ = ρ(A1⁻¹A3) may equal 1, which (b)
        # allows (issue 14, failure C). The sweep therefore starts at the first positive
        # grid point; hinf_norm's "elementwise" gain of a 1×1 matrix is its modulus.
        w = np.maximum(np.asarray(w, dtype=float), omega_pos)
        return _spectral_radius(resolvent_times_A3(w))[:, None, None].astype(complex)

    if a:
        res = hinf_norm(rho, omega_grid, measure="elementwise")
        rho_pos, omega_c = res.norm, max(res.omega_peak_rad_s, omega_pos)
        # The supremum over ω > 0 includes the limit ω → 0+, ρ(A1⁻¹A3).
        rho_c = max(rho_pos, rho_b)
        if rho_b >= rho_pos:
            omega_c = 0.0
    else:
        rho_pos = rho_c = omega_c = float("nan")
    # ρ < 1 at every ω > 0: on the grid, and at the limit ω → 0+ either ρ(A1⁻¹A3) < 1 or
    # ρ(A1⁻¹A3) = 1 approached from below with det(A1 + A3) ≠ 0 (then the supremum 1 is not
    # attained).
    limit_ok = rho_b < 1.0 - RHO_ONE_TOL or (b and abs(rho_b - 1.0) <= RHO_ONE_TOL)
    c = a and rho_pos < 1.0 and limit_ok
    return DelayIndependentResult(a, b, c, alpha, rho_b, det_sum, rho_c, omega_c)
