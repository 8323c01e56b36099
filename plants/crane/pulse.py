"""The smooth pulse ρ(t, τ1, τ2, T1, T2, T3) of thesis eq. 3.5.

The printed ρ is ``σ(t,τ1) − σ(t,τ2)`` minus two exponential sums whose step factors σ were lost
by OCR.  Read with them, ``ρ = h(t − τ1) − h(t − τ2)`` where ``h`` is the unit-step response of the
third-order lag ``1/((T1 s + 1)(T2 s + 1)(T3 s + 1))``: that is the printed exponential sum (its
value at ``t = τ`` is 1), and it has the property the text states (continuous first and second
time derivatives).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["PulseSpec", "smooth_pulse", "smooth_step"]


@dataclass(frozen=True)
class PulseSpec:
    """Timing of the pulse (3.5): start ``tau1_s``, end ``tau2_s``, lag constants ``T*_s``.

    Parameters
    ----------
    tau1_s, tau2_s : float
        Start and end of the pulse, in s (``tau1_s < tau2_s``).
    T1_s, T2_s, T3_s : float
        Time constants of the third-order lag, in s (positive, pairwise different: the printed
        exponential sum of eq. 3.5 has simple poles only).

    Raises
    ------
    ValueError
        If the timings violate these conditions.
    """

    tau1_s: float
    tau2_s: float
    T1_s: float
    T2_s: float
    T3_s: float

    def __post_init__(self) -> None:
        ts = (self.T1_s, self.T2_s, self.T3_s)
        if not self.tau1_s < self.tau2_s:
            raise ValueError("eq. 3.5 needs tau1 < tau2")
        if min(ts) <= 0.0 or len(set(ts)) != 3:
            raise ValueError("eq. 3.5 needs T1, T2, T3 positive and different among themselves")

    @classmethod
    def from_params(cls, params: Mapping[str, float]) -> PulseSpec:
        """Read ``pulse_tau1, pulse_tau2, pulse_T1..3`` from the crane parameters."""
        return cls(*(params[f"pulse_{k}"] for k in ("tau1", "tau2", "T1", "T2", "T3")))

    def to_json(self) -> dict[str, float]:
        """Plain dict of the five timings."""
        return asdict(self)


def smooth_step(s: ArrayLike, T1: float, T2: float, T3: float) -> NDArray[np.float64]:
    """Unit-step response of ``1/((T1 s+1)(T2 s+1)(T3 s+1))`` at times ``s`` (0 for s < 0).

    Parameters
    ----------
    s : array_like
        Times since the step, in s (not the Laplace variable).
    T1, T2, T3 : float
        Lag time constants, in s (positive, pairwise different).

    Returns
    -------
    ndarray
        Response in ``[0, 1]``, same shape as ``s``.

    Examples
    --------
    >>> float(smooth_step(-1.0, 0.1, 0.2, 0.3)), round(float(smooth_step(10.0, 0.1, 0.2, 0.3)), 9)
    (0.0, 1.0)
    """
    s = np.asarray(s, dtype=float)
    sp = np.maximum(s, 0.0)
    den = (T1 - T2) * (T1 - T3) * (T2 - T3)
    tail = (
        np.exp(-sp / T1) * T1**2 * (T2 - T3)
        - np.exp(-sp / T2) * T2**2 * (T1 - T3)
        + np.exp(-sp / T3) * T3**2 * (T1 - T2)
    ) / den
    return np.where(s >= 0.0, 1.0 - tail, 0.0)


def smooth_pulse(t: ArrayLike, spec: PulseSpec) -> NDArray[np.float64]:
    """ρ(t) of eq. 3.5: a unit pulse from τ1 to τ2 with C² edges.

    Parameters
    ----------
    t : array_like
        Time [s].
    spec : PulseSpec

    Returns
    -------
    ndarray
        Same shape as ``t``; 0 before τ1, ≈ 1 on the plateau, back to 0 after τ2.

    Examples
    --------
    >>> spec = PulseSpec(1.0, 11.0, 0.2, 0.3, 0.4)
    >>> float(smooth_pulse(0.5, spec)), round(float(smooth_pulse(9.0, spec)), 6)
    (0.0, 1.0)
    """
    lag = (spec.T1_s, spec.T2_s, spec.T3_s)
    return smooth_step(np.asarray(t) - spec.tau1_s, *lag) - smooth_step(
        np.asarray(t) - spec.tau2_s, *lag
    )
