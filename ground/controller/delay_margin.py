"""Delay margin of ``x' = A0 x + A1 x(t − τ)``: first imaginary-axis crossing as τ grows from 0.

Three independent methods; :func:`delay_margin_report` runs the crossing-set methods and raises
:class:`~ground.controller.analysis_warnings.MethodDisagreementError` when they disagree:

* :func:`crossings_sweep` — **frequency-sweeping test**, ``O(n³)`` per frequency, adaptive in ω
  (:mod:`ground.controller.frequency_sweep`; Gu, Kharitonov & Chen 2003, ch. 2): the method for
  large n (n = 64 in seconds);
* :func:`crossings_kronecker` — **frequency sweep in closed form** (Chen, Gu & Nett, Syst.
  Control Lett. 26, 1995; Walton & Marshall 1987 for the scalar idea). If ``jω`` is a root for
  some delay, ``z = e^{−jωτ}`` lies on the unit circle and ``jω`` is an eigenvalue of
  ``A0 + z A1``; its conjugate ``−jω`` is an eigenvalue of ``A0 + z̄ A1``, so the Kronecker sum
  ``(A0 + zA1) ⊕ (A0 + z⁻¹A1)`` is singular. Multiplying by ``z`` gives the quadratic eigenvalue
  problem ``[z² (A1 ⊗ I) + z (A0 ⊕ A0) + (I ⊗ A1)] w = 0`` of size n², whose unit-modulus
  eigenvalues give *every* crossing frequency and, through ``arg z``, every crossing delay
  ``τ = (−arg z + 2πk)/ω``. ``O(n⁶)``: kept as the check for ``n ≤ KRONECKER_MAX_N``;
* :func:`delay_margin_spectral` — the certified rightmost root
  (:mod:`ground.controller.root_certificate`) tracked on a τ grid and bracketed by Brent's
  method at the first sign change of the spectral abscissa.

Every crossing candidate of the first two is confirmed by :func:`confirm_crossing` on the exact
characteristic equation (Brent on ``Re s(τ) = 0``); a root that touches the axis without
crossing (``Re s(τ)`` has a maximum 0) ends the stability interval too and is reported as a
degenerate crossing with a warning (issue 14, failure D).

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

from ground.controller.analysis_warnings import AnalysisWarning, MethodDisagreementError
from ground.controller.dde import RetardedDDE
from ground.controller.frequency_sweep import sweep_candidates

__all__ = [
    "Crossing",
    "DelayMargin",
    "RegionalMargin",
    "confirm_crossing",
    "crossings_kronecker",
    "crossings_sweep",
    "delay_margin",
    "delay_margin_report",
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
    degenerate : bool
        The root touches the axis at ``tau_s`` without crossing it (``Re s`` has a maximum 0
        there); the delay is located only to about ``√ε``.
    """

    omega_rad_s: float
    tau_s: float
    period_s: float
    degenerate: bool = False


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


#: A root whose largest real part over τ near a candidate reaches above −TOUCH_TOL·(1 + |s|)
#: without changing sign is a tangential touch of the axis (a degenerate crossing): the system
#: is not stable at that delay, so it ends the stability interval.
TOUCH_TOL = 1e-10


def confirm_crossing(
    A0: Array, A1: Array, omega: float, tau: float
) -> tuple[float, float, bool] | None:
    """Confirm an approximate crossing ``(ω, τ)`` on the exact characteristic equation.

    Brent on ``Re s(τ) = 0`` near ``τ`` (``s(τ)`` the root Newton-tracked from ``jω``); if
    ``Re s`` does not change sign nearby, golden-section maximisation of ``Re s(τ)`` decides
    whether the root touches the axis (a tangential, degenerate crossing: issue 14, failure D).

    Parameters
    ----------
    A0, A1 : ndarray, shape (n, n)
    omega, tau : float
        Candidate crossing frequency (rad/s) and delay (s).

    Returns
    -------
    (omega_rad_s, tau_s, degenerate) or None
        ``None`` for a spurious candidate (no root reaches the axis near τ).
    """

    def root_at(t: float) -> complex:
        with np.errstate(over="ignore", invalid="ignore"):
            s, _, _ = RetardedDDE(A0, [(A1, t)]).newton_polish(1j * omega)
        return s

    def re(t: float) -> float:
        return float(root_at(t).real)

    def accept(t_star: float, degenerate: bool) -> tuple[float, float, bool] | None:
        s = root_at(t_star)
        tol = (TOUCH_TOL if degenerate else CONFIRM_TOL) * (1.0 + abs(s))
        if not abs(s.real) <= max(tol, CONFIRM_TOL * (1.0 + abs(s))):
            return None
        if abs(abs(s.imag) - omega) > 0.1 * omega:
            return None
        return float(abs(s.imag)), float(t_star), degenerate

    step0 = 1e-6 * max(tau, 1e-3)
    step = step0
    lo, hi = max(tau - step, 0.0), tau + step
    f_lo, f_hi = re(lo), re(hi)
    for _ in range(12):
        if not (np.isfinite(f_lo) and np.isfinite(f_hi)):
            break
        if f_lo * f_hi <= 0.0:
            if f_lo == 0.0:
                return accept(lo, False)
            if f_hi == 0.0:
                return accept(hi, False)
            try:
                t_star = scipy.optimize.brentq(
                    re, lo, hi, xtol=TAU_XTOL_S, rtol=4 * np.finfo(float).eps
                )
            except ValueError:  # Newton left the root's basin (NaN) inside the bracket
                break
            return accept(float(t_star), False)
        step *= 4.0
        lo, hi = max(tau - step, 0.0), tau + step
        f_lo, f_hi = re(lo), re(hi)
    # No sign change: a touch? Maximise Re s(τ) near the candidate.
    span = 1e-3 * max(tau, 1e-3)
    res = scipy.optimize.minimize_scalar(
        lambda t: -re(t) if np.isfinite(re(t)) else np.inf,
        bounds=(max(tau - span, 0.0), tau + span),
        method="bounded",
        options={"xatol": 1e-13 * max(tau, 1.0)},
    )
    if not np.isfinite(res.fun):
        return None
    return accept(float(res.x), True)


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
                degenerate = False
                if polish:
                    refined = confirm_crossing(A0, A1, omega, tau)
                    if refined is None:
                        continue
                    w_c, tau, degenerate = refined
                _add_crossing(found, Crossing(w_c, tau, 2.0 * np.pi / w_c, degenerate))
    return sorted(found, key=lambda c: c.tau_s)


def _add_crossing(found: list[Crossing], c: Crossing) -> None:
    """Append ``c`` unless the same crossing (ω and τ to 1e-7) is already in ``found``."""
    for d in found:
        if abs(d.omega_rad_s - c.omega_rad_s) < 1e-7 * (1 + c.omega_rad_s) and abs(
            d.tau_s - c.tau_s
        ) < 1e-7 * (1 + c.tau_s):
            return
    found.append(c)


def crossings_sweep(
    A0: ArrayLike, A1: ArrayLike, first_only: bool = False
) -> tuple[list[Crossing], list[AnalysisWarning]]:
    """Imaginary-axis crossings by the frequency-sweeping test, ``O(n³)`` per frequency.

    See :mod:`ground.controller.frequency_sweep`; each candidate is confirmed by
    :func:`confirm_crossing` (as in :func:`crossings_kronecker`).

    Parameters
    ----------
    A0, A1 : array_like, shape (n, n)
    first_only : bool
        Confirm candidates in order of increasing delay and stop at the first confirmed one
        (all a margin needs; large n has many candidates).

    Returns
    -------
    crossings : list of Crossing
        Sorted by ``tau_s``.
    warnings : list of AnalysisWarning
    """
    A0 = np.atleast_2d(np.asarray(A0, dtype=float))
    A1 = np.atleast_2d(np.asarray(A1, dtype=float))
    pairs, warns = sweep_candidates(A0, A1)
    # arg μ ≈ 2π is a crossing at τ → 0+ whose phase rounded to the other side of the cut.
    pairs += [(w, 0.0) for w, t in pairs if t >= 2.0 * np.pi / w * (1.0 - 1e-9)]
    found: list[Crossing] = []
    for omega, tau in sorted(pairs, key=lambda p: p[1]):
        if first_only and found and tau > found[0].tau_s * (1.0 + 1e-6) + 1e-9:
            break
        refined = confirm_crossing(A0, A1, omega, tau)
        if refined is not None:
            w_c, t_c, degenerate = refined
            _add_crossing(found, Crossing(w_c, t_c, 2.0 * np.pi / w_c, degenerate))
            found.sort(key=lambda c: c.tau_s)
    return sorted(found, key=lambda c: c.tau_s), warns


def _is_hurwitz(M: Array) -> bool:
    return bool(np.max(np.linalg.eigvals(M).real) < 0.0)


#: Largest n for which the O(n⁶) Kronecker method runs as the cross-check of the sweep.
KRONECKER_MAX_N = 10
#: Two methods agree if their margins differ by less than this (relative to 1 + τ); a
#: degenerate (touching) crossing is located only to about √ε, hence DEGENERATE_AGREE_RTOL.
AGREE_RTOL = 1e-8
DEGENERATE_AGREE_RTOL = 1e-5


@dataclass(frozen=True)
class DelayMargin:
    """Delay margin with the methods that produced and checked it.

    Attributes
    ----------
    tau_s : float
        Largest ``τ*`` with the system stable for every ``τ ∈ [0, τ*)``; 0 if unstable (or a
        root at ``s = 0``) without delay, ``inf`` if no root ever reaches the axis.
    omega_rad_s : float
        Crossing frequency at ``τ*`` (NaN if none).
    degenerate : bool
        The first crossing is a tangential touch (see :class:`Crossing`).
    by_method : dict of str to float
        The margin from each method run (``"sweep"``, ``"kronecker"``); they agree to
        ``AGREE_RTOL`` or :class:`~ground.controller.analysis_warnings.MethodDisagreementError`
        is raised.
    warnings : tuple of AnalysisWarning
    """

    tau_s: float
    omega_rad_s: float
    degenerate: bool
    by_method: dict[str, float]
    warnings: tuple[AnalysisWarning, ...]


def _agree(a: float, b: float, rtol: float) -> bool:
    if np.isinf(a) or np.isinf(b):
        return bool(a == b)
    return abs(a - b) <= rtol * (1.0 + max(abs(a), abs(b)))


def delay_margin_report(
    A0: ArrayLike, A1: ArrayLike, methods: tuple[str, ...] | None = None
) -> DelayMargin:
    """Delay margin by the frequency sweep, cross-checked by the Kronecker method for small n.

    Parameters
    ----------
    A0, A1 : array_like, shape (n, n)
    methods : tuple of {"sweep", "kronecker"}, optional
        Methods to run; default both for ``n ≤ KRONECKER_MAX_N``, the sweep alone above.

    Returns
    -------
    DelayMargin

    Raises
    ------
    MethodDisagreementError
        If two methods give different first crossings and the certified spectral abscissa just
        after the earlier one is not positive (when it is, the earlier one is returned with a
        ``method_missed_crossing`` warning: every returned crossing is confirmed on the exact
        equation, so the later method missed it).

    Examples
    --------
    >>> m = delay_margin_report([[0.0]], [[-1.0]])
    >>> round(m.tau_s, 12), sorted(m.by_method)
    (1.570796326795, ['kronecker', 'sweep'])
    """
    A0 = np.atleast_2d(np.asarray(A0, dtype=float))
    A1 = np.atleast_2d(np.asarray(A1, dtype=float))
    if methods is None:
        methods = ("sweep", "kronecker") if A0.shape[0] <= KRONECKER_MAX_N else ("sweep",)
    if not _is_hurwitz(A0 + A1):
        return DelayMargin(0.0, float("nan"), False, dict.fromkeys(methods, 0.0), ())
    warns: list[AnalysisWarning] = []
    firsts: dict[str, Crossing | None] = {}
    for name in methods:
        if name == "sweep":
            cr, w = crossings_sweep(A0, A1, first_only=True)
            warns.extend(w)
        elif name == "kronecker":
            cr = crossings_kronecker(A0, A1)
        else:
            raise ValueError(f"unknown margin method {name!r}")
        firsts[name] = cr[0] if cr else None
    taus = {k: (c.tau_s if c else float("inf")) for k, c in firsts.items()}
    ref_name = methods[0]
    ref = firsts[ref_name]
    degenerate = any(c is not None and c.degenerate for c in firsts.values())
    rtol = DEGENERATE_AGREE_RTOL if degenerate else AGREE_RTOL
    first = min((c for c in firsts.values() if c is not None), key=lambda c: c.tau_s, default=ref)
    late = {k: t for k, t in taus.items() if not _agree(t, taus[ref_name], rtol)}
    if late:
        # Every crossing returned is confirmed on the exact equation, so a disagreement means
        # one method missed the earlier crossing (the Kronecker pencil cannot resolve
        # z = e^{−jωτ} ≈ 1 at τ → 0+ for extremely non-normal loops). The certified spectral
        # abscissa arbitrates: just after the earlier crossing the system must be unstable
        # (refuting the later method's claim); otherwise this is an error.
        assert first is not None
        t_min = first.tau_s
        t_next = min(t for t in taus.values() if t > t_min * (1.0 + rtol) + rtol)
        probe = t_min + min(1e-3 * (t_min + 1e-9), 0.5 * (t_next - t_min))
        res = RetardedDDE(A0, [(A1, probe)]).rightmost(1)
        warns.extend(res.warnings)
        if first.degenerate or not res.abscissa > 0.0:
            raise MethodDisagreementError(
                "delay margin: "
                + ", ".join(f"{k} gives {t:.12g} s" for k, t in taus.items())
                + f", and the spectral abscissa at τ = {probe:.6g} s is {res.abscissa:.3g}"
            )
        missed = sorted(k for k, t in taus.items() if t > t_min * (1.0 + rtol) + rtol)
        warns.append(
            AnalysisWarning(
                "method_missed_crossing",
                f"{', '.join(missed)} missed the crossing at τ = {t_min:.9g} s that the other "
                "method and the certified spectral scan confirm",
            )
        )
    if first is None:
        return DelayMargin(float("inf"), float("nan"), False, taus, tuple(warns))
    if first.degenerate:
        warns.append(
            AnalysisWarning(
                "degenerate_crossing",
                f"at τ = {first.tau_s:.9g} s a root touches the imaginary axis at "
                f"ω = {first.omega_rad_s:.9g} rad/s without crossing it; the margin is located "
                "only to about 1e-8 relative",
            )
        )
    return DelayMargin(first.tau_s, first.omega_rad_s, first.degenerate, taus, tuple(warns))


def delay_margin(A0: ArrayLike, A1: ArrayLike) -> float:
    """Delay margin (frequency sweep, cross-checked by the Kronecker method for small n).

    Parameters
    ----------
    A0, A1 : array_like, shape (n, n)

    Returns
    -------
    float
        Largest ``τ*`` such that the system is stable for every ``τ ∈ [0, τ*)``; ``0.0`` if
        ``A0 + A1`` is not Hurwitz (unstable, or a root at ``s = 0`` for every delay);
        ``inf`` if no root ever reaches the imaginary axis (stable independently of the delay).
        A root touching the axis at ``τ*`` without crossing ends the interval too.

    Raises
    ------
    MethodDisagreementError
        If the methods disagree (see :func:`delay_margin_report`).

    Examples
    --------
    >>> round(delay_margin([[0.0]], [[-1.0]]), 9)  # x' = −x(t − τ): π/2
    1.570796327
    """
    return delay_margin_report(A0, A1).tau_s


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
