"""Stability verdict of a delayed loop at given delays: one function for design, analyze and files.

A loop ``x' = A0 x + A1 x(t − τ)`` is stable at τ when every characteristic root of
``det(sI − A0 − A1 e^{−sτ}) = 0`` has ``Re s < 0``. That is a property of the spectrum at τ,
not of the delay margin: a loop unstable at τ = 0 can be stable in a window of delays (the
crane of ch. 3 is), and a margin is only the first interval. :func:`stability_verdict` decides
by two independent methods and requires them to agree:

* **root counting** (Cooke & van den Driessche 1986; Gu, Kharitonov & Chen 2003, §2.5): the
  number of roots in ``Re s > 0`` at τ is the number at τ = 0 (eigenvalues of ``A0 + A1``; for a
  retarded system the roots born at τ = 0+ come from ``Re s = −∞``) plus ``±2`` for every
  imaginary-axis crossing ``jω`` passed on the way, ``jω`` recurring at ``τ_c + 2πk/ω``. The
  crossing set comes from the Kronecker method (all frequencies, n ≤ ``KRONECKER_MAX_N``) or the
  frequency sweep; the direction ``sign Re(ds/dτ)`` of a crossing is the same for every k
  (``Re (ds/dτ)⁻¹`` does not depend on τ_k, see :func:`_crossing_direction`). This gives exact
  verdicts for any τ (``τ = 10⁶ s`` too) and the stable delay windows;
* **the certified rightmost root** at τ (:mod:`ground.controller.root_certificate`), run where
  its Chebyshev discretization resolves the roots (``τ ≤ SPECTRUM_MAX_TAU_S``).

A verdict the methods cannot give (no certificate, or the two disagree) is ``stable = False``
with the reason: it is never reported stable on trust.

Cyclic coordinates (a state that feeds nothing and is measured by nothing, e.g. the crane's
slewing angle) have a root at ``s = 0`` for every delay that no controller moves; they are
removed before the analysis and listed in :attr:`StabilityVerdict.removed_states`
(:func:`non_cyclic_states`).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ground.controller.analysis_warnings import AnalysisWarning
from ground.controller.dde import RetardedDDE
from ground.controller.delay_margin import (
    KRONECKER_MAX_N,
    Crossing,
    crossings_kronecker,
    crossings_sweep,
)

__all__ = [
    "SPECTRUM_MAX_TAU_S",
    "StabilityVerdict",
    "controller_verdict",
    "non_cyclic_states",
    "stability_verdict",
]

Array = NDArray[np.float64]

#: The certified spectrum is computed only up to this delay (s): beyond, the Chebyshev
#: discretization of ``[−τ, 0]`` needs more intervals than ``MAX_CHEB`` to resolve the roots that
#: crowd the axis, and the root count alone decides.
SPECTRUM_MAX_TAU_S = 20.0
#: Default upper end (s) of the delay range in which stable windows are listed.
WINDOW_MAX_TAU_S = 2.0
#: A delay this close (relative to 1 + τ) to a crossing is on the axis: not stable.
ON_AXIS_RTOL = 1e-9


@dataclass(frozen=True)
class StabilityVerdict:
    """Whether a delayed loop is stable at one total delay, and why.

    Attributes
    ----------
    stable : bool
        Every root has ``Re s < 0`` at ``tau_s``, established by the methods listed in
        ``methods`` (``False`` also when it could not be established: see ``reason``).
    tau_s : float
        Total loop delay analysed, in s.
    unstable_roots : int or None
        Roots in ``Re s ≥ 0`` by the root count (None if not counted).
    spectral_abscissa : float or None
        Largest real part of the certified rightmost root (None if not computed).
    certified : bool
        The verdict is backed by a method that certifies it (a root count, or a certified
        spectrum) and no method contradicts it.
    methods : tuple of str
        ``"root_count"``, ``"spectrum"``: the methods that agreed on the verdict.
    delay_margin_s : float
        First crossing from τ = 0 (0 if unstable at τ = 0, ``inf`` if never).
    windows_s : list of [float, float]
        Stable delay intervals in ``[0, window_max_s]`` (root count; empty if not counted).
    window_max_s : float
        Upper end of the range searched for windows, in s.
    removed_states : tuple of int
        Cyclic states removed before the analysis (indices into the full state).
    reason : str
        One sentence for a user.
    warnings : tuple of AnalysisWarning
    """

    stable: bool
    tau_s: float
    unstable_roots: int | None
    spectral_abscissa: float | None
    certified: bool
    methods: tuple[str, ...]
    delay_margin_s: float
    windows_s: list[list[float]]
    window_max_s: float
    removed_states: tuple[int, ...] = ()
    reason: str = ""
    warnings: tuple[AnalysisWarning, ...] = field(default=())

    def to_json(self) -> dict[str, Any]:
        """Strict-JSON dictionary (an infinite margin as ``null`` with ``delay_margin_infinite``).

        Returns
        -------
        dict
        """
        finite = bool(np.isfinite(self.delay_margin_s))
        return {
            "stable": self.stable,
            "tau_s": self.tau_s,
            "unstable_roots": self.unstable_roots,
            "spectral_abscissa": self.spectral_abscissa,
            "certified": self.certified,
            "methods": list(self.methods),
            "delay_margin_s": self.delay_margin_s if finite else None,
            "delay_margin_infinite": not finite,
            "stable_delay_windows_s": self.windows_s,
            "window_max_s": self.window_max_s,
            "removed_states": list(self.removed_states),
            "reason": self.reason,
            "warnings": [w.to_json() for w in self.warnings],
        }


def non_cyclic_states(A0: ArrayLike, A1: ArrayLike, C: ArrayLike | None = None) -> list[int]:
    """Indices of the states that feed a derivative, the delayed feedback or an output.

    A state whose columns in ``A0``, ``A1`` (and ``C``) are all zero is cyclic: its root
    ``s = 0`` does not depend on the loop, and it affects nothing the loop or a user sees.

    Parameters
    ----------
    A0, A1 : array_like, shape (n, n)
    C : array_like, shape (p, n), optional
        Outputs; a measured state is kept.

    Returns
    -------
    list of int
        Increasing indices of the states kept.

    Examples
    --------
    >>> non_cyclic_states([[0.0, 0.0], [1.0, 0.0]], [[-1.0, 0.0], [0.0, 0.0]])
    [0]
    """
    A0 = np.atleast_2d(np.asarray(A0, dtype=float))
    A1 = np.atleast_2d(np.asarray(A1, dtype=float))
    cols = [A0, A1] if C is None else [A0, A1, np.atleast_2d(np.asarray(C, dtype=float))]
    return [j for j in range(A0.shape[0]) if any(M[:, j].any() for M in cols)]


def _crossing_direction(A0: Array, A1: Array, c: Crossing) -> int:
    """``sign Re(ds/dτ)`` of the root ``jω`` at ``τ_c``: +1 towards the right half-plane.

    On ``M(s, τ) = sI − A0 − A1 e^{−sτ}`` with null vectors ``M v = 0``, ``u^H M = 0``:
    ``(ds/dτ)⁻¹ = −u^H M_s v / u^H M_τ v`` with ``M_s = I + τ A1 e^{−sτ}``, ``M_τ = s A1 e^{−sτ}``,
    so ``(ds/dτ)⁻¹ = −u^H v / u^H M_τ v − τ/s``; the last term is imaginary at ``s = jω``, so the
    sign of the real part is the same at every recurrence ``τ_c + 2πk/ω``.
    """
    s = 1j * c.omega_rad_s
    z = np.exp(-s * c.tau_s)
    n = A0.shape[0]
    M = s * np.eye(n) - A0 - z * A1
    U, _, Vh = np.linalg.svd(M)
    u, v = U[:, -1], Vh[-1].conj()
    inv = -(u.conj() @ v) / (u.conj() @ (s * z * A1) @ v)
    return 1 if inv.real > 0.0 else -1


def _crossings(A0: Array, A1: Array) -> tuple[list[Crossing], list[AnalysisWarning]]:
    if A0.shape[0] <= KRONECKER_MAX_N:
        return crossings_kronecker(A0, A1), []
    return crossings_sweep(A0, A1)


def _families(crossings: list[Crossing]) -> list[Crossing]:
    """One crossing per family ``τ₀ + k·2π/ω``, at its first delay ``τ₀ < 2π/ω``.

    The crossing methods may list the same root pair at two of its recurrences (the Kronecker
    pencil gave ω = 1.0025 rad/s at τ = 0.1002 and 6.3676 s for ẋ = [[0, 1], [−2, 0.1]]x +
    [[0, 0], [1, 0]]x(t − τ)); counted twice, the later copy cancelled a real crossing and a
    stretch with 2 roots in Re s > 0 was reported stable.
    """
    out: list[Crossing] = []
    for c in sorted(crossings, key=lambda c: c.tau_s):
        base = c.tau_s - c.period_s * np.floor(c.tau_s / c.period_s * (1.0 + 1e-12))
        same = any(
            abs(d.omega_rad_s - c.omega_rad_s) <= 1e-7 * (1.0 + c.omega_rad_s)
            and min(abs(d.tau_s - base), d.period_s - abs(d.tau_s - base)) <= 1e-7 * (1.0 + base)
            for d in out
        )
        if not same:
            out.append(c if base == c.tau_s else replace(c, tau_s=float(max(base, 0.0))))
    return out


def _count(n0: int, steps: list[tuple[float, float, int]], tau_s: float) -> tuple[int, bool]:
    """Unstable roots at ``tau_s`` from the count at 0 and the crossings; also on-axis flag."""
    count = n0
    on_axis = False
    for tau_c, period, sign in steps:
        if abs(tau_s - tau_c) <= ON_AXIS_RTOL * (1.0 + tau_s):
            on_axis = True
        if tau_s <= tau_c:
            continue
        k, rem = divmod(tau_s - tau_c, period)
        if min(rem, period - rem) <= ON_AXIS_RTOL * (1.0 + tau_s):
            on_axis = True
        count += 2 * sign * (int(k) + 1)
    return count, on_axis


def _windows(n0: int, steps: list[tuple[float, float, int]], tau_max_s: float) -> list[list[float]]:
    """Intervals of ``[0, tau_max_s]`` with no root in ``Re s ≥ 0`` (from the root count)."""
    events: list[tuple[float, int]] = []
    for tau_c, period, sign in steps:
        t = tau_c
        while t < tau_max_s:
            events.append((t, sign))
            t += period
    events.sort()
    out: list[list[float]] = []
    count, start = n0, 0.0
    for t, sign in events:
        if count == 0 and t > start:
            out.append([start, t])
        count += 2 * sign
        start = t
    if count == 0 and tau_max_s > start:
        out.append([start, tau_max_s])
    merged: list[list[float]] = []
    for lo, hi in out:
        if merged and abs(merged[-1][1] - lo) < 1e-12:
            merged[-1][1] = hi
        else:
            merged.append([lo, hi])
    return merged


def stability_verdict(
    A0: ArrayLike,
    A1: ArrayLike,
    tau_s: float,
    C: ArrayLike | None = None,
    window_max_s: float = WINDOW_MAX_TAU_S,
) -> StabilityVerdict:
    """Verdict on ``x' = A0 x + A1 x(t − τ)`` at ``τ = tau_s`` (root count and spectrum).

    Parameters
    ----------
    A0, A1 : array_like, shape (n, n)
        Undelayed and delayed matrices (for a controller: ``A`` and ``B K L``).
    tau_s : float
        Total loop delay in s, finite and ``≥ 0``.
    C : array_like, shape (p, n), optional
        Outputs (states measured by C are never removed as cyclic).
    window_max_s : float
        Stable windows are listed in ``[0, max(window_max_s, 1.5 τ)]``.

    Returns
    -------
    StabilityVerdict

    Raises
    ------
    ValueError
        If ``tau_s`` is negative or not finite, or the matrices are not square of one size.

    Examples
    --------
    ``x' = −x(t − τ)`` is stable for τ < π/2 only:

    >>> stability_verdict([[0.0]], [[-1.0]], 1.0).stable
    True
    >>> v = stability_verdict([[0.0]], [[-1.0]], 2.0)
    >>> v.stable, v.unstable_roots, round(v.delay_margin_s, 6)
    (False, 2, 1.570796)
    """
    tau_s = float(tau_s)
    if not (np.isfinite(tau_s) and tau_s >= 0.0):
        raise ValueError(f"the delay must be a finite number >= 0 s, got {tau_s!r}")
    A0 = np.atleast_2d(np.asarray(A0, dtype=float))
    A1 = np.atleast_2d(np.asarray(A1, dtype=float))
    if A0.shape != A1.shape or A0.shape[0] != A0.shape[1]:
        raise ValueError(f"A0 and A1 must be square of one size, got {A0.shape} and {A1.shape}")
    keep = non_cyclic_states(A0, A1, C)
    removed = tuple(j for j in range(A0.shape[0]) if j not in keep)
    A0, A1 = A0[np.ix_(keep, keep)], A1[np.ix_(keep, keep)]
    window_max_s = max(float(window_max_s), 1.5 * tau_s) if tau_s <= 1e3 else window_max_s
    warns: list[AnalysisWarning] = []

    eig0 = np.linalg.eigvals(A0 + A1)
    zero_root = bool(np.any(np.abs(eig0) <= 1e-12 * (1.0 + np.abs(eig0).max())))
    n0 = int(np.sum(eig0.real > 0.0)) + (1 if zero_root else 0)
    crossings, w = _crossings(A0, A1)
    crossings = _families(crossings)
    warns.extend(w)
    steps = [
        (c.tau_s, c.period_s, 0 if c.degenerate else _crossing_direction(A0, A1, c))
        for c in crossings
    ]
    count, on_axis = _count(n0, steps, tau_s)
    on_axis = on_axis or zero_root
    margin = 0.0 if n0 > 0 else min((c.tau_s for c in crossings), default=float("inf"))
    windows = [] if zero_root else _windows(n0, steps, window_max_s)
    count_ok = count >= 0

    abscissa: float | None = None
    spec_certified = False
    if tau_s <= SPECTRUM_MAX_TAU_S:
        res = RetardedDDE(A0, [(A1, tau_s)]).rightmost(1)
        abscissa = res.abscissa
        spec_certified = res.certified
        warns.extend(res.warnings)

    count_stable = count_ok and count == 0 and not on_axis
    methods: tuple[str, ...]
    if not count_ok:
        stable, certified, methods = False, False, ()
        reason = f"the root count at τ = {tau_s:g} s is inconsistent ({count}); no verdict"
    elif abscissa is not None and spec_certified and (abscissa < 0.0) != count_stable:
        stable, certified, methods = False, False, ()
        reason = (
            f"the root count ({count} unstable) and the certified rightmost root "
            f"(Re s = {abscissa:.6g}) disagree at τ = {tau_s:g} s; no verdict"
        )
    else:
        stable, certified = count_stable, True
        methods = ("root_count", "spectrum") if spec_certified else ("root_count",)
        if zero_root:
            reason = "a root at s = 0 for every delay (A0 + A1 is singular): not stable"
        elif on_axis:
            reason = f"a root is on the imaginary axis at τ = {tau_s:g} s: not stable"
        elif stable:
            reason = f"all roots in Re s < 0 at τ = {tau_s:g} s"
        else:
            reason = f"{count} root(s) in Re s > 0 at τ = {tau_s:g} s"
    return StabilityVerdict(
        stable=stable,
        tau_s=tau_s,
        unstable_roots=count if count_ok else None,
        spectral_abscissa=abscissa,
        certified=certified,
        methods=methods,
        delay_margin_s=float(margin),
        windows_s=windows,
        window_max_s=float(window_max_s),
        removed_states=removed,
        reason=reason,
        warnings=tuple(warns),
    )


def controller_verdict(cf: Any, tau_s: float | None = None) -> StabilityVerdict:
    """:func:`stability_verdict` of a controller file's loop ``x' = A x + B K L x(t − τ)``.

    Parameters
    ----------
    cf : ControllerFile
        The controller (:mod:`ground.controller.controller_file`).
    tau_s : float, optional
        Total delay; default the file's ``τ1 + τ2``.

    Returns
    -------
    StabilityVerdict
    """
    lm = cf.linear_model
    A, B, C, L = (np.asarray(lm[k], dtype=float) for k in ("A", "B", "C", "L"))
    tau = cf.tau1_s + cf.tau2_s if tau_s is None else tau_s
    return stability_verdict(A, B @ np.asarray(cf.K, dtype=float) @ L, tau, C)
