"""Performance costs of the nonlinear against the linear closed loop (thesis §6.4.1, §6.5.1).

The costs compare, over ``[t_0, T_max]``, the performance outputs ``y(t)`` of the nonlinear
closed loop ``S_NL,CL(χ̄)`` (absolute values) with ``δy(t)|_{ξ=0} + ȳ`` of the linear closed loop
``S_L,CL(χ̄)`` (deviations from the nominal point ``ȳ`` of the controller's trim), both driven
by the same step command. They are returned in percent, as the thesis prints them; the
thresholds ``ε̃, ε_1, ε_o`` of (6.19)–(6.20) are fractions (``ε̃ = 0.04`` is 4 %), as in §6.5.3.1
("well under the 4 % limits").

* :func:`j_inf` eq. 6.17a, :func:`j_2` eq. 6.17b, :func:`j_tilde` eq. 6.17c,
* :func:`j_1` eq. 6.18a (the limits ``t → ∞`` taken at ``T_max``, which the thesis chooses so
  that the linear loop has settled), :func:`j_o` eq. 6.18b,
* :func:`good_performance` the hard constraints (6.19a,b) and the test (6.20),
* :func:`step_command` the external command (6.21)/(6.23) of a transition ``ρ_s → ρ_f``.

Integrals are trapezoidal on the samples given (the ``t_0−`` of the ``H_2`` norm is the first
sample, the instant just before the step acts); suprema are the sample maxima.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "Costs",
    "StepPair",
    "costs",
    "good_performance",
    "j_1",
    "j_2",
    "j_inf",
    "j_o",
    "j_tilde",
    "step_command",
]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class StepPair:
    """The two closed-loop responses to one step command, sampled on ``[t_0, T_max]``.

    Parameters
    ----------
    t_s : ndarray, shape (n,)
        Increasing sample instants; ``t_s[0]`` is ``t_0`` (``t_0−`` for the values before the
        step: the step acts after the first sample).
    y : ndarray, shape (n, p)
        Performance outputs of the nonlinear closed loop, absolute (m/s for the quadrotor).
    dy : ndarray, shape (n, p)
        Performance outputs of the linear closed loop, as deviations ``δy`` from ``y_bar``.
    y_bar : ndarray, shape (p,)
        Nominal performance outputs ``ȳ`` of the controller's trim ``χ̄``.

    Raises
    ------
    ValueError
        On inconsistent shapes, fewer than two samples, non-increasing or non-finite times, or
        non-finite values.
    """

    t_s: Array
    y: Array
    dy: Array
    y_bar: Array

    def __post_init__(self) -> None:
        t = np.asarray(self.t_s, dtype=float)
        y = np.atleast_2d(np.asarray(self.y, dtype=float))
        dy = np.atleast_2d(np.asarray(self.dy, dtype=float))
        yb = np.asarray(self.y_bar, dtype=float).reshape(-1)
        if t.ndim != 1 or t.size < 2:
            raise ValueError("a step response needs at least two samples")
        if y.shape != (t.size, yb.size) or dy.shape != y.shape:
            raise ValueError("y, dy must be (n_samples, n_outputs) and y_bar (n_outputs,)")
        for a in (t, y, dy, yb):
            if not np.all(np.isfinite(a)):
                raise ValueError("the responses contain non-finite values")
        if np.any(np.diff(t) <= 0.0):
            raise ValueError("the sample instants must increase")
        object.__setattr__(self, "t_s", t)
        object.__setattr__(self, "y", y)
        object.__setattr__(self, "dy", dy)
        object.__setattr__(self, "y_bar", yb)

    @property
    def deviation(self) -> Array:
        """``y(t) − δy(t)|_{ξ=0} − ȳ``: the nonlinear minus the linear loop (numerators)."""
        return self.y - self.dy - self.y_bar

    @property
    def linear_step(self) -> Array:
        """``δy(t) − δy(t_0−)``: the linear loop's move (denominators of 6.17)."""
        return self.dy - self.dy[0]

    @property
    def linear_final_step(self) -> Array:
        """``lim_{t→∞} (δy(t) − δy(t_0−))``, taken at ``T_max`` (shape (p,))."""
        return self.dy[-1] - self.dy[0]


def _ratio(num: float, den: float) -> float:
    if not den > 0.0:
        raise ValueError("the linear loop does not move (zero step command): the costs are 0/0")
    return 100.0 * num / den


def _l2sq(t: Array, f: Array) -> Array:
    """``∫ f_i(t)^2 dt`` per column (trapezoidal)."""
    return np.asarray(np.trapezoid(f**2, t, axis=0), dtype=float)


def j_inf(pair: StepPair) -> float:
    """``J_∞`` of eq. 6.17a, in percent.

    ``max_i ‖y_i − δy_i − ȳ_i‖_∞ / max_i ‖δy_i − δy_i(t_0−)‖_∞ × 100 %``.

    Parameters
    ----------
    pair : StepPair

    Returns
    -------
    float

    Raises
    ------
    ValueError
        If the linear loop does not move.

    Examples
    --------
    >>> t = np.array([0.0, 1.0, 2.0])
    >>> p = StepPair(t, np.array([[1.0], [1.6], [2.0]]), np.array([[0.0], [0.5], [1.0]]), [1.0])
    >>> round(j_inf(p), 12)  # max |0, 0.1, 0| / max |0, 0.5, 1|
    10.0
    """
    num = float(np.max(np.abs(pair.deviation)))
    den = float(np.max(np.abs(pair.linear_step)))
    return _ratio(num, den)


def j_2(pair: StepPair) -> float:
    """``J_2`` of eq. 6.17b, in percent.

    ``(Σ_i ‖y_i − δy_i − ȳ_i‖_2² / Σ_i ‖δy_i − δy_i(t_0−)‖_2²)^{1/2} × 100 %`` with
    ``‖f‖_2² = ∫_{t_0−}^{T_max} f² dt``.

    Parameters
    ----------
    pair : StepPair

    Returns
    -------
    float

    Raises
    ------
    ValueError
        If the linear loop does not move.

    Examples
    --------
    >>> t = np.array([0.0, 1.0])
    >>> p = StepPair(t, np.array([[0.0], [1.2]]), np.array([[0.0], [1.0]]), [0.0])
    >>> round(j_2(p), 12)  # sqrt(0.2²/2 / (1²/2))
    20.0
    """
    num = float(np.sum(_l2sq(pair.t_s, pair.deviation)))
    den = float(np.sum(_l2sq(pair.t_s, pair.linear_step)))
    return _ratio(float(np.sqrt(num)), float(np.sqrt(den)))


def j_tilde(pair: StepPair, mu: float) -> float:
    """``J̃ = (1 − μ) J_∞ + μ J_2`` of eq. 6.17c, in percent.

    Parameters
    ----------
    pair : StepPair
    mu : float
        Weight ``μ ∈ [0, 1]`` (§6.4.2: 0.3).

    Returns
    -------
    float

    Raises
    ------
    ValueError
        If ``mu`` is outside ``[0, 1]`` or the linear loop does not move.

    Examples
    --------
    >>> t = np.array([0.0, 1.0])
    >>> p = StepPair(t, np.array([[0.0], [1.2]]), np.array([[0.0], [1.0]]), [0.0])
    >>> round(j_tilde(p, 0.5), 12)  # (20 + 20) / 2
    20.0
    """
    if not 0.0 <= mu <= 1.0:
        raise ValueError("mu must be in [0, 1]")
    return (1.0 - mu) * j_inf(pair) + mu * j_2(pair)


def j_1(pair: StepPair) -> float:
    """Steady-state error cost ``J_1`` of eq. 6.18a, in percent (limits taken at ``T_max``).

    Parameters
    ----------
    pair : StepPair

    Returns
    -------
    float

    Raises
    ------
    ValueError
        If the linear loop does not move.

    Examples
    --------
    >>> t = np.array([0.0, 1.0])
    >>> p = StepPair(t, np.array([[0.0, 0.0], [1.03, 0.96]]), np.zeros((2, 2)) + [[0, 0], [1, 1]],
    ...              [0.0, 0.0])
    >>> round(j_1(p), 12)  # sqrt((0.03² + 0.04²) / 2) = 0.05/sqrt(2)
    3.535533905933
    """
    num = float(np.sum(pair.deviation[-1] ** 2))
    den = float(np.sum(pair.linear_final_step**2))
    return _ratio(float(np.sqrt(num)), float(np.sqrt(den)))


def j_o(pair: StepPair) -> float:
    """Overshoot cost ``J_o`` of eq. 6.18b, in percent.

    ``o(y_i, δy_i)(t) = max(0, |y_i(t) − y_i(t_0)| − |lim δy_i − δy_i(t_0)|)``: how far the
    nonlinear output moves beyond the linear loop's final step.

    Parameters
    ----------
    pair : StepPair

    Returns
    -------
    float

    Raises
    ------
    ValueError
        If the linear loop does not move.

    Examples
    --------
    >>> t = np.array([0.0, 1.0, 2.0])
    >>> p = StepPair(t, np.array([[0.0], [1.1], [1.0]]), np.array([[0.0], [0.9], [1.0]]), [0.0])
    >>> round(j_o(p), 12)  # peak 1.1 over a step of 1
    10.0
    """
    final = np.abs(pair.linear_final_step)
    moved = np.abs(pair.y - pair.y[0])
    over = np.max(np.maximum(moved - final, 0.0), axis=0)
    num = float(np.sum(over**2))
    den = float(np.sum(final**2))
    return _ratio(float(np.sqrt(num)), float(np.sqrt(den)))


@dataclass(frozen=True)
class Costs:
    """All costs of one transition, in percent (eqs. 6.17a–c, 6.18a–b).

    Attributes
    ----------
    j_inf_pct, j_2_pct, j_tilde_pct, j_1_pct, j_o_pct : float
    """

    j_inf_pct: float
    j_2_pct: float
    j_tilde_pct: float
    j_1_pct: float
    j_o_pct: float


def costs(pair: StepPair, mu: float) -> Costs:
    """Every cost of :class:`StepPair` ``pair`` (eqs. 6.17a–c, 6.18a–b).

    Parameters
    ----------
    pair : StepPair
    mu : float
        Weight of eq. 6.17c.

    Returns
    -------
    Costs

    Examples
    --------
    >>> t = np.array([0.0, 1.0])
    >>> p = StepPair(t, np.array([[0.0], [1.2]]), np.array([[0.0], [1.0]]), [0.0])
    >>> round(costs(p, 0.3).j_1_pct, 12)
    20.0
    """
    ji, j2 = j_inf(pair), j_2(pair)
    if not 0.0 <= mu <= 1.0:
        raise ValueError("mu must be in [0, 1]")
    return Costs(ji, j2, (1.0 - mu) * ji + mu * j2, j_1(pair), j_o(pair))


def good_performance(c: Costs, eps_tilde: float, eps_1: float, eps_o: float) -> bool:
    """The good-performance test: (6.20) ``J̃ ≤ ε̃`` under (6.19a,b) ``J_1 ≤ ε_1``, ``J_o ≤ ε_o``.

    Parameters
    ----------
    c : Costs
        Costs in percent.
    eps_tilde, eps_1, eps_o : float
        Thresholds as fractions (``0.04`` = 4 %, §6.5.3.1).

    Returns
    -------
    bool

    Examples
    --------
    >>> good_performance(Costs(3.0, 2.0, 2.7, 1.0, 0.0), 0.04, 0.05, 0.05)
    True
    >>> good_performance(Costs(3.0, 2.0, 2.7, 6.0, 0.0), 0.04, 0.05, 0.05)  # (6.19a) fails
    False
    """
    return (
        c.j_1_pct <= 100.0 * eps_1
        and c.j_o_pct <= 100.0 * eps_o
        and c.j_tilde_pct <= 100.0 * eps_tilde
    )


def step_command(
    y_s: ArrayLike, y_f: ArrayLike, y_bar: ArrayLike, t0_s: float = 0.0
) -> Callable[[float], Array]:
    """External command of a transition ``ρ_s → ρ_f`` under ``C(χ̄_j)`` (eqs. 6.21, 6.23).

    ``δω(t) = [0 I]{(ρ_s − χ̄_j) + (ρ_f − ρ_s) u_s(t − t_0)}``: the stationary command
    ``φ = ȳ_s − ȳ_j`` that holds the loop at ``ρ_s``, plus the step ``φ̃ = ȳ_f − ȳ_s``. Only the
    performance-output part ``[0 I]ρ`` of a trim enters, so the trims are given by it.

    Parameters
    ----------
    y_s, y_f : array_like, shape (p,)
        Performance outputs of the start and final trims (``[0 I]ρ_s``, ``[0 I]ρ_f``).
    y_bar : array_like, shape (p,)
        Performance outputs of the controller's nominal trim ``χ̄_j``.
    t0_s : float
        Step instant ``t_0``, in s.

    Returns
    -------
    callable
        ``t -> δω(t)`` (``u_s(0) = 1``).

    Examples
    --------
    >>> w = step_command([2.0, 1.0], [3.0, 1.5], [1.0, 0.0], t0_s=1.0)
    >>> w(0.5).tolist(), w(1.0).tolist()
    ([1.0, 1.0], [2.0, 1.5])
    """
    phi = np.asarray(y_s, dtype=float) - np.asarray(y_bar, dtype=float)
    phi_step = np.asarray(y_f, dtype=float) - np.asarray(y_s, dtype=float)
    after = phi + phi_step

    def omega(t: float) -> Array:
        return after.copy() if t >= t0_s else phi.copy()

    return omega
