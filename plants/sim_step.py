"""Choice of the fixed RK4 step from the eigenvalues of a linearization.

Two limits, the smaller wins, and the result is then shrunk so that it divides the delays:

* **stability**: for every decaying mode ``λ`` the product ``λ·dt`` must lie inside the
  stability region ``|R(z)| <= 1`` of classical RK4, ``R(z) = 1 + z + z²/2 + z³/6 + z⁴/24``
  (real-axis limit ≈ 2.785, imaginary-axis limit 2√2), times a safety factor. The boundary is
  found per eigenvalue along its ray ``z = s·λ`` (scan, then bisection), not with the real-axis
  constant, because the plants have lightly damped complex modes.
* **accuracy**: RK4's local error for a mode is ``|λ·dt|⁵/120`` relative to the state; per unit
  of the mode's own evolution (one e-fold or radian, ``|λ|·dt`` per step) that is
  ``|λ·dt|⁴/120``. Requiring it below ``rtol`` gives ``|λ|·dt <= (120·rtol)^(1/4)`` for the
  fastest mode (growing modes included; the zero eigenvalue of a cyclic coordinate is ignored).
  This is a per-mode estimate: coupled, non-normal modes make the error in physical coordinates
  larger (measured on the crane at the default ``rtol = 1e-5``: 1e-4 of a state's peak over 40
  steps, see ``tests/plants/test_simulator_plants.py``); check by halving ``dt`` (error ÷ 16).
* **delay quantisation**: the simulator requires each delay to be a whole number of steps (so
  that no interpolation error is added at the delay and the breakpoints of the delayed solution
  fall on grid nodes); ``dt`` is rounded down to ``unit / N`` with ``unit`` the greatest common
  divisor of the times given in ``divides_s`` (delays, controller period).

Examples
--------
>>> import numpy as np
>>> s = step_for_eigenvalues(np.array([-100.0, -1.0 + 10.0j, -1.0 - 10.0j]), divides_s=(0.09,))
>>> round(s.dt_s, 6), s.limited_by
(0.001837, 'accuracy')
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from math import ceil
from typing import cast

import numpy as np
from numpy.typing import NDArray

from plants.base import OperatingPoint, Plant

__all__ = [
    "StepSuggestion",
    "rk4_stability_limit",
    "step_for_eigenvalues",
    "suggest_step",
]

# Relative tolerance used to tell "on the boundary" |R| = 1 from "outside" in rk4_stability_limit.
_BOUNDARY_TOL = 1e-12
# A growth factor of the exact solution above this counts as "not a decaying mode".
_ZERO_REAL_TOL = 1e-12
# Denominator limit when turning the delays into exact fractions (1 µs resolution is plenty).
_FRACTION_DENOMINATOR = 10**6


@dataclass(frozen=True)
class StepSuggestion:
    """A suggested RK4 step and the reasons for it.

    Attributes
    ----------
    dt_s : float
        The step to use (divides every entry of ``divides_s``).
    dt_stability_s, dt_accuracy_s : float
        The two limits before quantisation (``inf`` when a limit does not apply).
    lambda_fastest : complex
        Eigenvalue of largest modulus.
    limited_by : str
        ``"stability"`` or ``"accuracy"``.
    divides_s : tuple of float
        The times ``dt_s`` divides exactly.
    """

    dt_s: float
    dt_stability_s: float
    dt_accuracy_s: float
    lambda_fastest: complex
    limited_by: str
    divides_s: tuple[float, ...]

    def explain(self) -> str:
        """One line of text with the numbers behind the choice."""
        return (
            f"dt = {self.dt_s:.6g} s (limited by {self.limited_by}; stability limit "
            f"{self.dt_stability_s:.4g} s, accuracy limit {self.dt_accuracy_s:.4g} s, "
            f"fastest eigenvalue {self.lambda_fastest:.4g}, |λ|·dt = "
            f"{abs(self.lambda_fastest) * self.dt_s:.3g}; divides {list(self.divides_s)})"
        )


def _rk4_amplification(z: NDArray[np.complex128]) -> NDArray[np.float64]:
    return np.abs(1.0 + z + z**2 / 2.0 + z**3 / 6.0 + z**4 / 24.0)


def rk4_stability_limit(lam: complex) -> float:
    """Largest ``s`` with ``|R(s·λ)| <= 1`` on ``[0, s]`` for classical RK4.

    Parameters
    ----------
    lam : complex
        An eigenvalue with negative or zero real part (``λ != 0``).

    Returns
    -------
    float
        The step limit in seconds (``inf`` if ``λ = 0``).

    Raises
    ------
    ValueError
        If ``Re λ > 0``: a growing mode has no stability limit (use accuracy).

    Examples
    --------
    >>> round(rk4_stability_limit(-1.0), 4), round(rk4_stability_limit(1j), 4)
    (2.7853, 2.8284)
    """
    lam = complex(lam)
    if lam == 0:
        return float("inf")
    if lam.real > _ZERO_REAL_TOL * abs(lam):
        raise ValueError(f"eigenvalue {lam} grows: no stability limit")
    # The region lies inside |z| < 3 (its extent is 2.785 on the real and 2√2 on the imaginary
    # axis); scan s·|λ| in (0, 3.5] and bisect the first exit.
    r = np.linspace(1e-3, 3.5, 3500) / abs(lam)
    outside = _rk4_amplification(cast(NDArray[np.complex128], r * lam)) > 1.0 + _BOUNDARY_TOL
    if not outside.any():  # pragma: no cover - the region is bounded, cannot happen
        return float(r[-1])
    i = int(np.argmax(outside))
    lo, hi = (float(r[i - 1]) if i > 0 else 0.0), float(r[i])
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if _rk4_amplification(np.array(mid * lam)) > 1.0 + _BOUNDARY_TOL:
            hi = mid
        else:
            lo = mid
    return lo


def _common_unit(times_s: tuple[float, ...]) -> Fraction | None:
    fracs = [Fraction(t).limit_denominator(_FRACTION_DENOMINATOR) for t in times_s if t > 0]
    if not fracs:
        return None
    num = 0
    den = 1
    for f in fracs:
        den = den * f.denominator // np.gcd(den, f.denominator)
    for f in fracs:
        num = int(np.gcd(num, f.numerator * (den // f.denominator)))
    return Fraction(num, den)


def step_for_eigenvalues(
    eigenvalues: NDArray[np.complex128] | NDArray[np.float64],
    *,
    rtol: float = 1e-5,
    safety: float = 0.5,
    divides_s: tuple[float, ...] = (),
    dt_max_s: float | None = None,
) -> StepSuggestion:
    """RK4 step for a linear(ized) system with the given eigenvalues.

    Parameters
    ----------
    eigenvalues : array_like
        Eigenvalues of the (closed- or open-loop) state matrix, in 1/s.
    rtol : float
        Allowed relative error per unit of evolution of the fastest mode (see module docs).
    safety : float
        Fraction of the RK4 stability limit that is used (0 < safety <= 1).
    divides_s : tuple of float
        Times the step must divide exactly (delays ``τ1, τ2``, a controller period); zeros are
        ignored.
    dt_max_s : float, optional
        Upper bound (e.g. the output period wanted).

    Returns
    -------
    StepSuggestion

    Raises
    ------
    ValueError
        If no eigenvalue is nonzero and neither ``dt_max_s`` nor ``divides_s`` bounds the step.
    """
    if not 0.0 < safety <= 1.0:
        raise ValueError(f"safety must be in (0, 1], got {safety}")
    lams = np.asarray(eigenvalues, dtype=complex).ravel()
    nonzero = lams[np.abs(lams) > 0]
    dt_stab = float("inf")
    for lam in nonzero:
        if lam.real <= _ZERO_REAL_TOL * abs(lam):
            dt_stab = min(dt_stab, safety * rk4_stability_limit(lam))
    fastest = complex(nonzero[np.argmax(np.abs(nonzero))]) if nonzero.size else 0j
    dt_acc = (120.0 * rtol) ** 0.25 / abs(fastest) if nonzero.size else float("inf")
    dt = min(dt_stab, dt_acc, dt_max_s if dt_max_s is not None else float("inf"))
    limited_by = "stability" if dt_stab <= dt_acc else "accuracy"
    unit = _common_unit(tuple(divides_s))
    if unit is not None:
        unit_s = float(unit)
        dt = unit_s / max(1, ceil(unit_s / dt * (1.0 - 1e-12))) if np.isfinite(dt) else unit_s
    if not np.isfinite(dt):
        raise ValueError("no eigenvalue, delay or dt_max_s bounds the step")
    return StepSuggestion(
        dt_s=float(dt),
        dt_stability_s=dt_stab,
        dt_accuracy_s=dt_acc,
        lambda_fastest=fastest,
        limited_by=limited_by,
        divides_s=tuple(float(t) for t in divides_s if t > 0),
    )


def suggest_step(
    plant: Plant,
    op: OperatingPoint,
    *,
    rtol: float = 1e-5,
    safety: float = 0.5,
    divides_s: tuple[float, ...] = (),
    dt_max_s: float | None = None,
) -> StepSuggestion:
    """RK4 step for open-loop simulation of ``plant`` near ``op`` (from ``plant.linearize``).

    Parameters
    ----------
    plant : Plant
        Any plant implementing the :class:`~plants.base.Plant` protocol.
    op : OperatingPoint
        Where to linearize.
    rtol, safety, divides_s, dt_max_s
        As in :func:`step_for_eigenvalues`.

    Returns
    -------
    StepSuggestion

    Notes
    -----
    Feedback moves the eigenvalues; for a closed loop call :func:`step_for_eigenvalues` with the
    closed-loop (delay-free) eigenvalues as a first estimate, and check by halving ``dt``.
    """
    A = plant.linearize(op).A
    return step_for_eigenvalues(
        cast(NDArray[np.complex128], np.linalg.eigvals(A)),
        rtol=rtol,
        safety=safety,
        divides_s=divides_s,
        dt_max_s=dt_max_s,
    )
