"""Settling time of the decoupled closed loop (thesis §6.5.2, the unnumbered equation before the
stepwise safe switching algorithm).

For the diagonal element ``h_v = z_1 / Π_q (T_{v,q} s + 1)`` (eq. 6.12) the thesis defines the
settling time ``t_{s,v}`` of output ``v`` as the root of

    Σ_q exp(−(t_{s,v} − τ_1 − τ_2) / T_{v,q}) / Π_{i≠q} (1 − T_{v,i}/T_{v,q}) = ε_s

for distinct lags, and the waiting time of Step 14 as ``t_s = max(t_{s,1}, t_{s,2})``. The left
side is, by partial fractions, ``1 − y(t − τ_1 − τ_2)`` with ``y`` the unit-step response of
``1/Π_q (T_{v,q} s + 1)``: the signed error of the step response delayed by ``τ_1 + τ_2``. Note
that ``h_v`` itself carries only ``z_1``; the printed equation delays by the whole loop delay
``τ_1 + τ_2`` and this module solves it exactly as printed (``tau_s`` is that sum).

The step response of a chain of first-order lags is strictly increasing (its impulse response,
a convolution of positive exponentials, is positive), so the error falls strictly from 1 at
``t = τ`` to 0 and the equation has exactly one root for ``0 < ε_s < 1``. It is bracketed and
solved by :func:`scipy.optimize.brentq`; :func:`settling_time_expm` solves the same equation
through a state-space step response (matrix exponential, no partial fractions) as the
independent check.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "SettlingTimes",
    "check_lags",
    "settling_error",
    "settling_time",
    "settling_time_expm",
    "settling_times",
]

Array = NDArray[np.float64]

#: Relative spacing below which two lags count as equal (the printed formula divides by
#: ``1 − T_i/T_q``; closer lags make the terms cancel catastrophically in float64).
_MIN_REL_GAP = 1e-6


def check_lags(T_s: Sequence[float] | Array) -> Array:
    """Validate the lags ``T_{v,1..n}`` of eq. 6.12 for the settling-time equation.

    Parameters
    ----------
    T_s : sequence of float
        Time constants, in s.

    Returns
    -------
    ndarray
        The lags as floats.

    Raises
    ------
    ValueError
        One sentence if a lag is not a finite positive number, if there are none or more than
        10, or if two lags are equal within a relative 1e-6 (the printed formula needs
        ``T_{v,1} ≠ … ≠ T_{v,5}``).

    Examples
    --------
    >>> check_lags([0.3, 0.4]).tolist()
    [0.3, 0.4]
    """
    T = np.asarray([float(v) for v in T_s], dtype=float)
    if T.size == 0 or T.size > 10:
        raise ValueError(f"expected 1 to 10 lags, got {T.size}")
    if not np.all(np.isfinite(T)) or np.any(T <= 0.0):
        raise ValueError("every lag must be a finite number > 0 s")
    Ts = np.sort(T)
    if Ts.size > 1 and np.any(np.diff(Ts) <= _MIN_REL_GAP * Ts[1:]):
        raise ValueError(
            "the lags must be distinct (the settling-time equation divides by T_i - T_q)"
        )
    return T


def settling_error(t_s: float | Array, T_s: Sequence[float] | Array, tau_s: float) -> Array:
    """Left side of the settling-time equation of §6.5.2, as printed.

    Parameters
    ----------
    t_s : float or ndarray
        Time(s) since the step, in s (``t ≥ tau_s``: before that the printed sum exceeds 1).
    T_s : sequence of float
        Distinct lags ``T_{v,q}``, in s.
    tau_s : float
        ``τ_1 + τ_2``, in s.

    Returns
    -------
    ndarray
        ``Σ_q exp(−(t − τ)/T_q) / Π_{i≠q}(1 − T_i/T_q)``, same shape as ``t_s``.

    Examples
    --------
    >>> float(settling_error(0.5, [0.2], 0.5))  # one lag: exp(0) = 1
    1.0
    """
    T = check_lags(T_s)
    t = np.asarray(t_s, dtype=float)
    total = np.zeros_like(t)
    for q, Tq in enumerate(T):
        den = math.prod(1.0 - Ti / Tq for i, Ti in enumerate(T) if i != q)
        total = total + np.exp(-(t - tau_s) / Tq) / den
    return total


def _check(tau_s: float, eps: float) -> None:
    if not (math.isfinite(tau_s) and tau_s >= 0.0):
        raise ValueError("tau must be a finite number >= 0 s")
    if not (math.isfinite(eps) and 0.0 < eps < 1.0):
        raise ValueError("eps must be a number in (0, 1)")


def _bracket(f: Callable[[float], float], tau_s: float, T: Array) -> tuple[float, float]:
    hi = tau_s + float(T.sum())
    while f(hi) > 0.0:
        hi = tau_s + 2.0 * (hi - tau_s)
    return tau_s, hi


def settling_time(T_s: Sequence[float], tau_s: float, eps: float) -> float:
    """Root ``t_{s,v}`` of the settling-time equation of §6.5.2 (Brent's method).

    Parameters
    ----------
    T_s : sequence of float
        Distinct lags ``T_{v,q}`` of eq. 6.12, in s.
    tau_s : float
        ``τ_1 + τ_2``, in s (>= 0).
    eps : float
        ``ε_s`` in (0, 1) (a fraction: 0.01 is 1 %).

    Returns
    -------
    float
        ``t_{s,v}`` in s, with an absolute tolerance of 1e-12 s.

    Raises
    ------
    ValueError
        On invalid lags, delay or ``ε_s`` (one sentence).

    Examples
    --------
    >>> round(settling_time([1.0], 0.0, math.exp(-2.0)), 9)  # exp(−t/1) = e^−2
    2.0
    """
    from scipy.optimize import brentq

    _check(tau_s, eps)
    T = check_lags(T_s)

    def f(t: float) -> float:
        return float(settling_error(t, T, tau_s)) - eps

    lo, hi = _bracket(f, tau_s, T)
    return float(brentq(f, lo, hi, xtol=1e-12, rtol=4 * np.finfo(float).eps))


def settling_time_expm(T_s: Sequence[float], tau_s: float, eps: float) -> float:
    """The same root through a state-space step response (independent check).

    The chain ``1/Π_q (T_q s + 1)`` is realized as a cascade of first-order lags; its step
    response ``y(t) = 1 − c e^{At} A^{-1}`` … is evaluated with :func:`scipy.linalg.expm`
    (no partial fractions, so equal lags are no problem here), and ``1 − y(t − τ) = ε_s`` is
    solved by bisection to 1e-10 s.

    Parameters
    ----------
    T_s : sequence of float
        Positive lags, in s.
    tau_s : float
        ``τ_1 + τ_2``, in s.
    eps : float
        ``ε_s`` in (0, 1).

    Returns
    -------
    float
        ``t_{s,v}`` in s.

    Examples
    --------
    >>> round(settling_time_expm([1.0], 0.0, math.exp(-2.0)), 6)
    2.0
    """
    from scipy.linalg import expm

    _check(tau_s, eps)
    T = np.asarray([float(v) for v in T_s], dtype=float)
    if T.size == 0 or not np.all(np.isfinite(T)) or np.any(T <= 0.0):
        raise ValueError("every lag must be a finite number > 0 s")
    n = T.size
    A = np.zeros((n, n))
    for k in range(n):  # x_k' = (x_{k-1} − x_k)/T_k, x_{-1} = unit step
        A[k, k] = -1.0 / T[k]
        if k > 0:
            A[k, k - 1] = 1.0 / T[k]
    b = np.zeros(n)
    b[0] = 1.0 / T[0]
    x_inf = -np.linalg.solve(A, b)  # all ones

    def err(t: float) -> float:
        # x(t) = (I − e^{At}) x_inf from rest; the error is 1 − x_n(t − τ).
        x = x_inf - expm(A * (t - tau_s)) @ x_inf
        return 1.0 - float(x[-1])

    lo, hi = _bracket(lambda t: err(t) - eps, tau_s, T)
    while hi - lo > 1e-10:
        mid = 0.5 * (lo + hi)
        if err(mid) > eps:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


@dataclass(frozen=True)
class SettlingTimes:
    """Step 14 waiting time: ``t_s = max(t_{s,1}, t_{s,2})`` and its parts, in s.

    Attributes
    ----------
    t_s : float
        The waiting time.
    per_output : tuple of float
        ``t_{s,v}`` per performance output.
    """

    t_s: float
    per_output: tuple[float, ...]


def settling_times(lags_s: Sequence[Sequence[float]], tau_s: float, eps: float) -> SettlingTimes:
    """``t_{s,v}`` for every output and ``t_s = max_v t_{s,v}`` (Step 14 of §6.5.2).

    Parameters
    ----------
    lags_s : sequence of sequence of float
        ``T_{v,1..5}`` per output ``v``, in s.
    tau_s : float
        ``τ_1 + τ_2``, in s.
    eps : float
        ``ε_s`` in (0, 1).

    Returns
    -------
    SettlingTimes

    Examples
    --------
    >>> r = settling_times([[1.0], [2.0]], 0.0, math.exp(-1.0))
    >>> round(r.t_s, 9), [round(v, 9) for v in r.per_output]
    (2.0, [1.0, 2.0])
    """
    per = tuple(settling_time(T, tau_s, eps) for T in lags_s)
    if not per:
        raise ValueError("expected the lags of at least one output")
    return SettlingTimes(t_s=max(per), per_output=per)
