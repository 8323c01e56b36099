"""Imaginary-axis crossings of ``x' = A0 x + A1 x(t − τ)`` by the frequency-sweeping test, O(n³)
per frequency (for large n; the Kronecker method of :mod:`ground.controller.delay_margin` is
O(n⁶)).

Source: the frequency-sweeping test of Gu, Kharitonov & Chen, *Stability of Time-Delay Systems*
(Birkhäuser 2003), ch. 2 (commensurate delays; after Chen, Gu & Nett, Syst. Control Lett. 26,
1995). ``s = jω`` (ω > 0) is a root at delay τ iff
``det(jωI − A0 − A1 e^{−jωτ}) = det(jωI − A0) · det(I − e^{−jωτ} P(ω)) = 0`` with
``P(ω) = (jωI − A0)⁻¹ A1``, i.e. iff ``P(ω)`` has an eigenvalue ``μ = e^{jωτ}`` on the unit
circle; then ``τ = arg(μ)/ω mod 2π/ω``. Every crossing frequency satisfies
``ω ≤ ω_b = ‖A0‖₂ + ‖A1‖₂`` (``jω`` is an eigenvalue of ``A0 + zA1``, ``|z| = 1``).

Implementation: the log-moduli ``ℓ_k(ω) = log|μ_k(ω)|``, sorted decreasingly, are continuous in
ω. They are sampled on a logarithmic grid on ``[ω_lo, 1.05 ω_b]`` (and at ω = 0 when A0 is
invertible), the grid is refined adaptively where a modulus near 1 moves fast, every sign
change of an ``ℓ_k`` is bracketed and refined by Brent's method, and near-tangencies (a local
minimum of ``|ℓ_k|`` close to 0) are refined by golden section and kept if they reach the unit
circle. Every candidate is then confirmed on the exact characteristic equation by
:func:`ground.controller.delay_margin.confirm_crossing` (shared with the Kronecker method).

Not resolved: a modulus that touches 1 between two grid points without being near 1 at either
(cannot happen once the refinement criterion holds, up to the grid's step bound) and poles of
``P`` on the axis (``A0`` with an imaginary eigenvalue exactly at a grid point).
"""

from __future__ import annotations

import numpy as np
import scipy.optimize
from numpy.typing import ArrayLike, NDArray

from ground.controller.analysis_warnings import AnalysisWarning

__all__ = ["sweep_candidates"]

Array = NDArray[np.float64]

#: Initial logarithmic grid points.
N_INIT = 200
#: Refine an interval while a log-modulus with |ℓ| < NEAR_UNIT that keeps its sign moves by
#: more than REL_STEP times its distance to the unit circle (it could have touched the circle
#: in between), or while the interval is wider than the ratio NEAR_RATIO.
REL_STEP = 1.0
#: ... with the distance floored at STEP_FLOOR (next to a bracketed sign change).
STEP_FLOOR = 0.1
NEAR_UNIT = 0.5
NEAR_RATIO = 1.2
#: Lowest swept frequency relative to ω_b (below: crossings at τ ≥ π/ω would be ~1e9/ω_b s).
OMEGA_LO_REL = 1e-9
#: Grid point budget (one n × n eigenproblem each).
MAX_POINTS = 20_000
#: A local minimum of |ℓ_k| is refined as a possible tangency when the parabola through the
#: three grid values around it comes within this of 0 (or crosses it).
TANGENCY_SCREEN = 1e-2
#: A refined tangency counts if |ℓ_k| reaches below this.
TANGENCY_TOL = 1e-9
#: Relative accuracy of a bracketed crossing frequency before the exact confirmation.
OMEGA_RTOL = 1e-10
#: Log-moduli are clipped to ±LOG_CLIP (μ = 0 for a singular A1, μ → ∞ at a pole of P).
LOG_CLIP = 700.0


def _log_moduli(A0: Array, A1: Array, omega: Array) -> Array:
    """Sorted (decreasing) ``log|μ_k(ω)|`` of ``P(ω) = (jωI − A0)⁻¹A1``, shape (k, n)."""
    n = A0.shape[0]
    M = 1j * omega[:, None, None] * np.eye(n) - A0
    P = np.linalg.solve(M, np.broadcast_to(A1.astype(complex), M.shape))
    return _sorted_log_moduli(np.linalg.eigvals(P))


def _sorted_log_moduli(mu: NDArray[np.complexfloating] | NDArray[np.floating]) -> Array:
    """``log|μ|`` sorted decreasingly, clipped to ±LOG_CLIP (a singular A1 gives μ = 0)."""
    with np.errstate(divide="ignore"):
        ell = np.clip(np.log(np.abs(mu)), -LOG_CLIP, LOG_CLIP)
    return -np.sort(-ell, axis=-1)


def _unit_eigenvalue(A0: Array, A1: Array, omega: float) -> complex:
    n = A0.shape[0]
    mu = np.linalg.eigvals(np.linalg.solve(1j * omega * np.eye(n) - A0, A1.astype(complex)))
    return complex(mu[np.argmin(np.abs(np.abs(mu) - 1.0))])


def sweep_candidates(
    A0: ArrayLike, A1: ArrayLike, n_init: int = N_INIT, max_points: int = MAX_POINTS
) -> tuple[list[tuple[float, float]], list[AnalysisWarning]]:
    """Candidate crossings ``(ω, τ)`` (unconfirmed) of the frequency-sweeping test.

    Parameters
    ----------
    A0, A1 : array_like, shape (n, n)
    n_init : int
        Initial grid points.
    max_points : int
        Budget of grid points (eigenproblems) for the adaptive refinement.

    Returns
    -------
    pairs : list of (float, float)
        ``(ω, τ)`` with ``τ ∈ [0, 2π/ω)``.
    warnings : list of AnalysisWarning
        ``sweep_unresolved`` if the budget ran out before the grid met its criterion.

    Notes
    -----
    Cost: ``O(n³)`` per grid point; a few hundred to a few thousand points.
    """
    A0 = np.atleast_2d(np.asarray(A0, dtype=float))
    A1 = np.atleast_2d(np.asarray(A1, dtype=float))
    omega_b = float(np.linalg.norm(A0, 2) + np.linalg.norm(A1, 2))
    warns: list[AnalysisWarning] = []
    if omega_b == 0.0:
        return [], warns
    w = np.geomspace(OMEGA_LO_REL * omega_b, 1.05 * omega_b, n_init)
    L = _log_moduli(A0, A1, w)
    while True:
        dL = np.abs(np.diff(L, axis=0))
        dist = np.minimum(np.abs(L[:-1]), np.abs(L[1:]))
        same_sign = (L[:-1] > 0.0) == (L[1:] > 0.0)
        ratio = w[1:] / w[:-1]
        fast = np.any(
            (dist < NEAR_UNIT)
            & (
                (same_sign & (dL > REL_STEP * np.maximum(dist, STEP_FLOOR)))
                | (ratio[:, None] > NEAR_RATIO)
            ),
            axis=1,
        )
        bad = np.flatnonzero(fast & (ratio > 1.0 + 1e-12))
        if bad.size == 0:
            break
        if w.size + bad.size > max_points:
            warns.append(
                AnalysisWarning(
                    "sweep_unresolved",
                    f"frequency sweep stopped at its budget of {max_points} points before "
                    "every modulus near 1 was resolved",
                )
            )
            break
        w_new = np.sqrt(w[bad] * w[bad + 1])
        w = np.insert(w, bad + 1, w_new)
        L = np.insert(L, bad + 1, _log_moduli(A0, A1, w_new), axis=0)
    omegas: list[float] = []
    # ω = 0 as the left end: P(0) = −A0⁻¹A1 when A0 is invertible.
    if np.linalg.cond(A0) < 1e12:
        L0 = _sorted_log_moduli(np.linalg.eigvals(-np.linalg.solve(A0, A1)))
        for k in np.flatnonzero((L0 > 0.0) != (L[0] > 0.0)):
            omegas.append(_brent_k(A0, A1, int(k), 0.0, float(w[0])))
    for i, k in zip(*np.nonzero((L[:-1] > 0.0) != (L[1:] > 0.0)), strict=True):
        omegas.append(_brent_k(A0, A1, int(k), float(w[i]), float(w[i + 1])))
    absL = np.abs(L)
    pos = L > 0.0
    # A tangency candidate: a local minimum of |ℓ_k| with no sign change on either side (those
    # are bracketed crossings already).
    interior = (
        (absL[1:-1] < absL[:-2])
        & (absL[1:-1] <= absL[2:])
        & (absL[1:-1] < NEAR_UNIT)
        & (pos[1:-1] == pos[:-2])
        & (pos[1:-1] == pos[2:])
    )
    x = np.log(w)
    for i, k in zip(*np.nonzero(interior), strict=True):
        if not _parabola_near_zero(x[i : i + 3], L[i : i + 3, k]):
            continue
        w_t, v_t = _tangency(A0, A1, int(k), float(w[i]), float(w[i + 2]))
        if v_t < TANGENCY_TOL:
            omegas.append(w_t)
    pairs = []
    for om in omegas:
        if om <= 0.0:
            continue
        mu = _unit_eigenvalue(A0, A1, om)
        pairs.append((om, float(np.mod(np.angle(mu), 2.0 * np.pi) / om)))
    return pairs, warns


def _brent_k(A0: Array, A1: Array, k: int, lo: float, hi: float) -> float:
    def f(om: float) -> float:
        if om == 0.0:
            return float(_sorted_log_moduli(np.linalg.eigvals(-np.linalg.solve(A0, A1)))[k])
        return float(_log_moduli(A0, A1, np.array([om]))[0, k])

    # Loose on purpose: confirm_crossing polishes (ω, τ) on the exact equation afterwards.
    return float(scipy.optimize.brentq(f, lo, hi, xtol=1e-300, rtol=OMEGA_RTOL))


def _parabola_near_zero(x: Array, y: Array) -> bool:
    """Whether the parabola through three points has its extremum within TANGENCY_SCREEN of 0
    or beyond it (sign change)."""
    c2, c1, c0 = np.polyfit(x - x[1], y, 2)
    if c2 == 0.0:
        return bool(np.min(np.abs(y)) < TANGENCY_SCREEN)
    xm = float(np.clip(-c1 / (2.0 * c2), x[0] - x[1], x[2] - x[1]))
    ym = c0 + c1 * xm + c2 * xm * xm
    return bool(abs(ym) < TANGENCY_SCREEN or np.sign(ym) != np.sign(y[1]))


def _tangency(A0: Array, A1: Array, k: int, lo: float, hi: float) -> tuple[float, float]:
    res = scipy.optimize.minimize_scalar(
        lambda om: abs(float(_log_moduli(A0, A1, np.array([om]))[0, k])),
        bounds=(lo, hi),
        method="bounded",
        options={"xatol": 1e-10 * hi},
    )
    return float(res.x), float(res.fun)
