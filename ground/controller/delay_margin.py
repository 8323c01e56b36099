"""Delay margin of ``x' = A0 x + A1 x(t − τ)``: first imaginary-axis crossing as τ grows from 0.

Two independent methods, which the tests require to agree to 1e-6 s:

* :func:`crossings_kronecker` — **frequency sweep in closed form** (Chen, Gu & Nett, Automatica
  31, 1995; Walton & Marshall 1987 for the scalar idea). If ``jω`` is a root for some delay,
  ``z = e^{−jωτ}`` lies on the unit circle and ``jω`` is an eigenvalue of ``A0 + z A1``; its
  conjugate ``−jω`` is an eigenvalue of ``A0 + z̄ A1``, so the Kronecker sum
  ``(A0 + zA1) ⊕ (A0 + z⁻¹A1)`` is singular. Multiplying by ``z`` gives the quadratic eigenvalue
  problem ``[z² (A1 ⊗ I) + z (A0 ⊕ A0) + (I ⊗ A1)] w = 0`` of size n², whose unit-modulus
  eigenvalues give *every* crossing frequency and, through ``arg z``, every crossing delay
  ``τ = (−arg z + 2πk)/ω``. Each crossing is then polished (Newton on the root, Brent on
  ``Re s(τ) = 0``).
* :func:`delay_margin_spectral` — the rightmost root from the spectral discretization of
  :mod:`ground.controller.dde`, tracked on a τ grid and bracketed by Brent's method at the first
  sign change of the spectral abscissa.

``ω = 0``: a root at ``s = 0`` does not depend on τ (``det(A0 + A1) = 0``); it is reported as an
unstable delay-free system (margin 0), never as a crossing.

Regional stability (all roots left of ``Re s = λ``, ch. 2): substituting ``s = μ + λ`` gives
``A0 − λI`` and ``A1 e^{−λτ}``. The second factor depends on τ, so the Kronecker test does not
apply directly: :func:`regional_delay_margin` uses the spectral method with bisection, and
checks the result by freezing ``e^{−λτ*}``: the frozen system must have a crossing at τ*.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.optimize
from numpy.typing import ArrayLike, NDArray

from ground.controller.dde import RetardedDDE

__all__ = [
    "Crossing",
    "RegionalMargin",
    "crossings_kronecker",
    "delay_margin",
    "delay_margin_spectral",
    "regional_delay_margin",
    "spectral_abscissa",
]

Array = NDArray[np.float64]

#: Eigenvalues z of the Kronecker pencil with ||z| − 1| below this are crossing candidates
#: (loose on purpose: rounding in a large pencil moves them; every candidate is confirmed on
#: the exact characteristic equation before it counts).
UNIT_CIRCLE_TOL = 1e-4
#: An eigenvalue λ of A0 + zA1 is a crossing candidate if |Re λ| is below this fraction of |λ|
#: (or below UNIT_CIRCLE_TOL·(1 + |λ|)). Loose because for strongly non-normal loops (the
#: ill-conditioned quadrotor placements) a z computed near 1 moves λ off the axis by several
#: per cent; the confirmation step decides.
IMAG_AXIS_REL = 0.1
#: Phases |arg z| below this are treated as "z ≈ 1" (sign unresolved, see crossings_kronecker).
NEAR_ONE_PHASE = 1e-3
#: A polished crossing counts only if its root satisfies |Re s| below this (relative to 1 + |s|).
CONFIRM_TOL = 1e-8
#: Chebyshev intervals of the spectral discretization used for tracking the rightmost root.
#: Fewer than the RetardedDDE default: only the rightmost root is needed, and Newton polishes
#: it to machine precision (checked against the Kronecker method in the tests).
DEFAULT_N_CHEB = 16
#: Tolerance on τ of the Brent refinements, in seconds.
TAU_XTOL_S = 1e-12


@dataclass(frozen=True)
class Crossing:
    """A root ``s = jω`` (ω > 0) of ``det(sI − A0 − A1 e^{−sτ})`` at delay ``τ``.

    Attributes
    ----------
    omega_rad_s : float
        Crossing frequency ω > 0.
    tau_s : float
        Smallest nonnegative delay with that crossing; the same frequency recurs at
        ``tau_s + 2πk/ω``.
    period_s : float
        ``2π/ω``.
    """

    omega_rad_s: float
    tau_s: float
    period_s: float


def spectral_abscissa(
    A0: ArrayLike, A1: ArrayLike, tau_s: float, n_cheb: int = DEFAULT_N_CHEB
) -> float:
    """Largest real part of the roots of ``det(sI − A0 − A1 e^{−sτ}) = 0``.

    Parameters
    ----------
    A0, A1 : array_like, shape (n, n)
    tau_s : float
        Delay (s), ``≥ 0``.
    n_cheb : int
        Chebyshev intervals of the spectral discretization.

    Returns
    -------
    float
    """
    return RetardedDDE(A0, [(A1, tau_s)]).spectral_abscissa(n_cheb)


def _polish_crossing(A0: Array, A1: Array, omega: float, tau: float) -> tuple[float, float] | None:
    """Refine an approximate crossing ``(ω, τ)``: Brent on ``Re s(τ) = 0`` near ``τ``.

    Returns ``None`` if no sign change of ``Re s`` is found near ``τ`` (a spurious candidate,
    or a tangential touch that does not change stability) or the refined root is not on the
    imaginary axis.
    """

    def root_at(t: float) -> complex:
        s, _, _ = RetardedDDE(A0, [(A1, t)]).newton_polish(1j * omega)
        return s

    def re(t: float) -> float:
        return float(root_at(t).real)

    step = 1e-6 * max(tau, 1e-3)
    lo, hi = max(tau - step, 0.0), tau + step
    f_lo, f_hi = re(lo), re(hi)
    for _ in range(20):
        if not (np.isfinite(f_lo) and np.isfinite(f_hi)):
            return None
        if f_lo * f_hi <= 0.0:
            break
        step *= 4.0
        lo, hi = max(tau - step, 0.0), tau + step
        f_lo, f_hi = re(lo), re(hi)
    else:
        return None
    if f_lo == 0.0:
        t_star = lo
    elif f_hi == 0.0:
        t_star = hi
    else:
        try:
            t_star = scipy.optimize.brentq(
                re, lo, hi, xtol=TAU_XTOL_S, rtol=4 * np.finfo(float).eps
            )
        except ValueError:  # Newton left the root's basin (NaN) inside the bracket
            return None
    s = root_at(t_star)
    if abs(s.real) > CONFIRM_TOL * (1.0 + abs(s)) or abs(abs(s.imag) - omega) > 0.1 * omega:
        return None
    return float(abs(s.imag)), float(t_star)


def crossings_kronecker(A0: ArrayLike, A1: ArrayLike, polish: bool = True) -> list[Crossing]:
    """All imaginary-axis crossings (ω > 0) of ``x' = A0 x + A1 x(t − τ)``, τ ≥ 0.

    Parameters
    ----------
    A0, A1 : array_like, shape (n, n)
    polish : bool
        Refine each crossing to ``TAU_XTOL_S`` on the exact characteristic equation, and keep
        only candidates confirmed there (a root crosses the imaginary axis). With ``False``
        the unconfirmed candidates are returned (a superset, possibly with spurious entries).

    Returns
    -------
    list of Crossing
        Sorted by ``tau_s``; empty if no root ever reaches the imaginary axis at ω > 0.

    Notes
    -----
    Cost: one generalized eigenproblem of size ``2n²`` (``O(n⁶)``) plus an ``n × n``
    eigenproblem per unit-modulus eigenvalue.
    """
    A0 = np.atleast_2d(np.asarray(A0, dtype=float))
    A1 = np.atleast_2d(np.asarray(A1, dtype=float))
    n = A0.shape[0]
    eye = np.eye(n)
    P2 = np.kron(A1, eye)
    P1 = np.kron(A0, eye) + np.kron(eye, A0)
    P0 = np.kron(eye, A1)
    m = n * n
    # Companion linearization of z² P2 + z P1 + P0.
    L = np.block([[np.zeros((m, m)), np.eye(m)], [-P0, -P1]])
    R = np.block([[np.eye(m), np.zeros((m, m))], [np.zeros((m, m)), P2]])
    alpha, beta = scipy.linalg.eig(L, R, right=False, homogeneous_eigvals=True)
    finite = np.abs(beta) > 1e-12 * np.abs(alpha)
    z_all = alpha[finite] / beta[finite]
    z_unit = z_all[np.abs(np.abs(z_all) - 1.0) < UNIT_CIRCLE_TOL]
    found: list[Crossing] = []
    # ω → 0 candidates are the τ-independent root s = 0 (det(A0 + A1) = 0), not crossings.
    omega_floor = 1e-8 * (1.0 + np.linalg.norm(A0, 2) + np.linalg.norm(A1, 2))
    for z in z_unit:
        z = z / abs(z)
        lam = np.linalg.eigvals(A0 + z * A1)
        for ev in lam:
            omega = float(ev.imag)
            near_axis = abs(ev.real) <= max(
                IMAG_AXIS_REL * abs(ev), UNIT_CIRCLE_TOL * (1 + abs(ev))
            )
            if not near_axis or abs(omega) < omega_floor:
                continue
            # e^{−jωτ} = z. A root jω with ω < 0 is the conjugate of −jω at z̄: same τ.
            if omega < 0.0:
                omega, zz = -omega, np.conj(z)
            else:
                zz = z
            phase = float(np.angle(zz))
            taus = [float(np.mod(-phase, 2.0 * np.pi) / omega)]
            if abs(phase) < NEAR_ONE_PHASE:
                # z ≈ 1: the sign of the tiny phase is not resolved by the pencil; try the
                # near-zero delay as well (ill-conditioned loops cross at τ → 0+).
                taus.append(abs(phase) / omega)
            for tau in taus:
                w_c = omega
                if polish:
                    refined = _polish_crossing(A0, A1, omega, tau)
                    if refined is None:
                        continue
                    w_c, tau = refined
                if any(
                    abs(c.omega_rad_s - w_c) < 1e-7 * (1 + w_c) and abs(c.tau_s - tau) < 1e-7
                    for c in found
                ):
                    continue
                found.append(Crossing(w_c, tau, 2.0 * np.pi / w_c))
    return sorted(found, key=lambda c: c.tau_s)


def _is_hurwitz(M: Array) -> bool:
    return bool(np.max(np.linalg.eigvals(M).real) < 0.0)


def delay_margin(A0: ArrayLike, A1: ArrayLike) -> float:
    """Delay margin by the Kronecker-sum frequency sweep.

    Parameters
    ----------
    A0, A1 : array_like, shape (n, n)

    Returns
    -------
    float
        Largest ``τ*`` such that the system is stable for every ``τ ∈ [0, τ*)``; ``0.0`` if
        ``A0 + A1`` is not Hurwitz (unstable, or a root at ``s = 0`` for every delay);
        ``inf`` if no root ever crosses (stable independently of the delay).

    Notes
    -----
    For extremely non-normal systems a crossing at τ → 0+ (``z ≈ 1``) can be missed; cross-check
    with :func:`delay_margin_spectral` (``DelayedStateFeedback.margin`` reports both and their
    minimum).

    Examples
    --------
    >>> round(delay_margin([[0.0]], [[-1.0]]), 9)  # x' = −x(t − τ): π/2
    1.570796327
    """
    A0 = np.atleast_2d(np.asarray(A0, dtype=float))
    A1 = np.atleast_2d(np.asarray(A1, dtype=float))
    if not _is_hurwitz(A0 + A1):
        return 0.0
    crossings = crossings_kronecker(A0, A1)
    return crossings[0].tau_s if crossings else float("inf")


def _first_crossing_spectral(
    abscissa: Callable[[float], float],
    level: float,
    tau_upper_s: float,
    n_grid: int,
) -> float:
    if abscissa(0.0) >= level:
        return 0.0
    grid = np.linspace(0.0, tau_upper_s, n_grid + 1)
    prev = 0.0
    for t in grid[1:]:
        if abscissa(float(t)) >= level:
            return float(
                scipy.optimize.brentq(
                    lambda x: abscissa(x) - level,
                    prev,
                    float(t),
                    xtol=TAU_XTOL_S,
                    rtol=4 * np.finfo(float).eps,
                )
            )
        prev = float(t)
    return float("inf")


def _abscissa_of_delay(A0: Array, A1: Array, n_cheb: int) -> Callable[[float], float]:
    """``τ ↦`` spectral abscissa of ``ẋ = A0 x + A1 x(t − τ)`` (eigenvalues of A0 + A1 at 0)."""

    def abscissa(t: float) -> float:
        if t == 0.0:
            return float(np.max(np.linalg.eigvals(A0 + A1).real))
        return spectral_abscissa(A0, A1, t, n_cheb)

    return abscissa


def delay_margin_spectral(
    A0: ArrayLike,
    A1: ArrayLike,
    tau_upper_s: float,
    n_grid: int = 40,
    n_cheb: int = DEFAULT_N_CHEB,
) -> float:
    """Delay margin from the tracked rightmost root (spectral method + Brent).

    Parameters
    ----------
    A0, A1 : array_like, shape (n, n)
    tau_upper_s : float
        Search interval ``[0, tau_upper_s]``.
    n_grid : int
        Grid intervals on which the sign of the spectral abscissa is sampled; a crossing and
        return within one grid step would be missed.
    n_cheb : int
        Chebyshev intervals of the discretization.

    Returns
    -------
    float
        First τ at which the spectral abscissa reaches 0 (to ``TAU_XTOL_S``); ``0.0`` if
        unstable at τ = 0; ``inf`` if none in the search interval.
    """
    A0 = np.atleast_2d(np.asarray(A0, dtype=float))
    A1 = np.atleast_2d(np.asarray(A1, dtype=float))
    abscissa = _abscissa_of_delay(A0, A1, n_cheb)
    return _first_crossing_spectral(abscissa, 0.0, tau_upper_s, n_grid)


@dataclass(frozen=True)
class RegionalMargin:
    """Result of :func:`regional_delay_margin`.

    Attributes
    ----------
    tau_s : float
        Largest τ* with every root in ``Re s < λ`` for all ``τ ∈ [0, τ*)``.
    lam : float
        The abscissa λ.
    frozen_check_s : float or None
        Independent check of τ*: the crossing delay nearest to τ* of the frozen shifted system
        ``(A0 − λI, A1 e^{−λτ*})`` (Kronecker method; complex roots), or the root near τ* of
        ``det(A0 − λI + A1 e^{−λτ}) = 0`` (a real root crossing λ). Equals ``tau_s`` when the
        methods agree; ``None`` if τ* is 0 or inf or no check applies.
    """

    tau_s: float
    lam: float
    frozen_check_s: float | None


def regional_delay_margin(
    A0: ArrayLike,
    A1: ArrayLike,
    lam: float,
    tau_upper_s: float,
    n_grid: int = 40,
    n_cheb: int = DEFAULT_N_CHEB,
) -> RegionalMargin:
    """Largest delay keeping every characteristic root left of ``Re s = λ`` (ch. 2, [16]).

    Parameters
    ----------
    A0, A1 : array_like, shape (n, n)
    lam : float
        Abscissa λ (``λ = 0`` is ordinary stability).
    tau_upper_s : float
        Search interval ``[0, tau_upper_s]``.
    n_grid, n_cheb : int
        As in :func:`delay_margin_spectral`.

    Returns
    -------
    RegionalMargin
    """
    A0 = np.atleast_2d(np.asarray(A0, dtype=float))
    A1 = np.atleast_2d(np.asarray(A1, dtype=float))
    abscissa = _abscissa_of_delay(A0, A1, n_cheb)
    tau = _first_crossing_spectral(abscissa, lam, tau_upper_s, n_grid)
    check = None
    if 0.0 < tau < float("inf"):
        eye = np.eye(A0.shape[0])
        shifted0 = A0 - lam * eye
        candidates = [
            c.tau_s + k * c.period_s
            for c in crossings_kronecker(shifted0, A1 * np.exp(-lam * tau))
            for k in range(4)
        ]

        # A real root crossing Re s = λ is an ω = 0 crossing of the shifted system, which the
        # Kronecker test excludes: there det(A0 − λI + A1 e^{−λτ}) = 0 instead.
        def det_shifted(t: float) -> float:
            return float(np.linalg.det(shifted0 + A1 * np.exp(-lam * t)))

        lo, hi = tau * (1.0 - 1e-3), tau * (1.0 + 1e-3)
        if det_shifted(lo) * det_shifted(hi) <= 0.0:
            candidates.append(float(scipy.optimize.brentq(det_shifted, lo, hi, xtol=TAU_XTOL_S)))
        if candidates:
            check = float(min(candidates, key=lambda t: abs(t - tau)))
    return RegionalMargin(tau, lam, check)
