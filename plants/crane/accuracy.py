"""Accuracy of the crane's linear approximant, thesis §3.2.3 (eqs. 3.5–3.6).

Every scenario perturbs the three PID commands by the smooth pulse (3.5),
``w_i(t) = w̄_i + ŵ_i ρ(t)``, integrates the nonlinear model (3.1) and its linear approximant
(3.3) side by side, and scores each signal ``φ ∈ {y1, y2, y3, ψ1, …, ψ5}`` with the norm (3.6)

    p = 100 % · ‖φ − δφ − φ̄‖₂ / ‖φ − φ̄‖₂   on [0, τ_max].

The accuracy level is the maximum of ``p`` over all signals and scenarios.  Choices the thesis
leaves open (READING.md) and how they are made here:

* pulse timings τ1, τ2, T1..T3 and τ_max: ``pulse_*`` and ``tau_max`` in ``data/crane.toml``;
* ``|ŵ_i| < 0.15`` is read as *relative* ("deviate from their nominal values about 15 %"):
  ``ŵ_i = h_i w̄_i``; ``relative=False`` takes ``ŵ_i = h_i`` in SI units instead;
* "all combinations" is the grid ``h_i ∈ levels`` (default ``±bound, ±bound/2``) for all three
  commands together; a zero level is allowed (the all-zero row is dropped) but then some signals
  move only at second order and the ratio (3.6) loses meaning (e.g. y3 when only w1 moves:
  p > 100 %).

Integration: scipy ``solve_ivp`` (DOP853, tight tolerances) of the stacked batch, split at the
pulse edges τ1, τ2 where ρ''' jumps.  The nonlinear and the linear responses share one call.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.integrate import solve_ivp, trapezoid

from plants.base import OperatingPoint
from plants.crane.model import Crane
from plants.crane.pulse import PulseSpec, smooth_pulse

__all__ = ["AccuracyResult", "accuracy_experiment", "norm_ratio_percent", "scenario_grid"]

Array = NDArray[np.float64]

SIGNALS = ("y1", "y2", "y3", "psi1", "psi2", "psi3", "psi4", "psi5")


@dataclass(frozen=True)
class AccuracyResult:
    """Outcome of :func:`accuracy_experiment`.

    Attributes
    ----------
    signals : tuple of str
        ``y1..y3, psi1..psi5``.
    w_hat : ndarray, shape (S, 3)
        Pulse amplitudes ``ŵ`` of each scenario, SI units.
    percent : ndarray, shape (S, 8)
        ``p`` of eq. 3.6 per scenario and signal [%].
    max_percent : float
        The accuracy level (max over ``percent``).
    worst_signal : str
        Signal where the maximum occurs.
    worst_w_hat : ndarray, shape (3,)
        Scenario where the maximum occurs.
    pulse : PulseSpec
    tau_max_s : float
    relative : bool
        Whether ``levels`` were fractions of ``w̄`` (True) or SI amplitudes.
    levels : tuple of float
    operating_point : OperatingPoint
    """

    signals: tuple[str, ...]
    w_hat: Array
    percent: Array
    max_percent: float
    worst_signal: str
    worst_w_hat: Array
    pulse: PulseSpec
    tau_max_s: float
    relative: bool
    levels: tuple[float, ...]
    operating_point: OperatingPoint

    def per_signal_max(self) -> dict[str, float]:
        """Maximum ``p`` over the scenarios, per signal [%]."""
        return {s: float(v) for s, v in zip(self.signals, self.percent.max(axis=0), strict=True)}

    def to_json(self) -> dict[str, Any]:
        """Plain-JSON form used by ``wnc plant accuracy --json``."""
        return {
            "plant": "crane",
            "thesis_section": "3.2.3",
            "accuracy_percent": self.max_percent,
            "worst_signal": self.worst_signal,
            "worst_w_hat": self.worst_w_hat.tolist(),
            "per_signal_max_percent": self.per_signal_max(),
            "n_scenarios": int(self.w_hat.shape[0]),
            "levels": list(self.levels),
            "relative": self.relative,
            "pulse": self.pulse.to_json(),
            "tau_max_s": self.tau_max_s,
            "operating_point": self.operating_point.label,
            "thesis_claim_percent": 10.16,
        }


def scenario_grid(levels: Sequence[float]) -> Array:
    """Every combination ``(h1, h2, h3)`` of ``levels`` except the all-zero one.

    The all-zero "pulse" perturbs nothing, so (3.6) would be 0/0 there.

    Parameters
    ----------
    levels : sequence of float

    Returns
    -------
    ndarray, shape (S, 3)
    """
    h = np.array(list(itertools.product([float(v) for v in levels], repeat=3)))
    return h[np.any(h != 0.0, axis=1)]


def norm_ratio_percent(phi: Array, dphi: Array, phi_bar: Array, t: Array) -> Array:
    """Eq. 3.6 along the last-but-one (time) axis: ``100·‖φ − δφ − φ̄‖₂ / ‖φ − φ̄‖₂``.

    Parameters
    ----------
    phi, dphi : ndarray, shape (..., T, n)
        Nonlinear signal and linear deviation.
    phi_bar : ndarray, shape (n,)
        Nominal value.
    t : ndarray, shape (T,)
        Time grid (integrals by the trapezoidal rule).
    """
    dev = phi - phi_bar
    num = np.sqrt(trapezoid((dev - dphi) ** 2, t, axis=-2))
    den = np.sqrt(trapezoid(dev**2, t, axis=-2))
    return 100.0 * num / den


def _simulate(
    crane: Crane,
    op: OperatingPoint,
    w_hat: Array,
    pulse: PulseSpec,
    t_eval: Array,
    rtol: float,
    atol: float,
) -> tuple[Array, Array]:
    """Nonlinear states ``x`` and linear ``δx`` at ``t_eval``; shapes (S, T, 16)."""
    lin = crane.linearize(op)
    n_s, n_x = w_hat.shape[0], op.x.size

    def rhs(t: float, z: Array) -> Array:
        zz = z.reshape(2, n_s, n_x)
        rho = float(smooth_pulse(t, pulse))
        w = op.u + w_hat * rho
        dx = crane.f(zz[0], w, np.broadcast_to(op.xi, (n_s, op.xi.size)))
        ddx = zz[1] @ lin.A.T + (w_hat * rho) @ lin.B.T
        return np.concatenate([dx.ravel(), ddx.ravel()])

    z = np.concatenate([np.tile(op.x, n_s), np.zeros(n_s * n_x)])
    edges = [t_eval[0], pulse.tau1_s, pulse.tau2_s, t_eval[-1]]
    edges = sorted({e for e in edges if t_eval[0] <= e <= t_eval[-1]})
    out = np.empty((t_eval.size, z.size))
    for a, b in itertools.pairwise(edges):
        sel = np.flatnonzero((t_eval >= a) & (t_eval <= b))
        te = np.union1d(t_eval[sel], [b])
        sol = solve_ivp(rhs, (a, b), z, method="DOP853", t_eval=te, rtol=rtol, atol=atol)
        if not sol.success:
            raise RuntimeError(f"integration failed on [{a}, {b}] s: {sol.message}")
        out[sel] = sol.y.T[np.searchsorted(te, t_eval[sel])]
        z = sol.y[:, -1]
    zz = out.reshape(t_eval.size, 2, n_s, n_x)
    return np.moveaxis(zz[:, 0], 0, 1), np.moveaxis(zz[:, 1], 0, 1)


def accuracy_experiment(
    crane: Crane | None = None,
    *,
    levels: Sequence[float] | None = None,
    scenarios: Array | None = None,
    relative: bool = True,
    pulse: PulseSpec | None = None,
    tau_max_s: float | None = None,
    trim_options: Mapping[str, float] | None = None,
    dt_s: float = 0.01,
    rtol: float = 1e-8,
    atol: float = 1e-12,
) -> AccuracyResult:
    """Reproduce the accuracy test of §3.2.3 (eqs. 3.5–3.6) at the §3.2.2 operating point.

    Parameters
    ----------
    crane : Crane, optional
        Plant (default parameters if omitted).
    levels : sequence of float, optional
        Values of ``h_i``; every combination for the three commands is one scenario.
        Default ``w_hat_bound · (−1, −1/2, 1/2, 1)`` (64 scenarios).
    scenarios : ndarray, shape (S, 3), optional
        Explicit rows ``(h1, h2, h3)`` instead of the grid of ``levels``.
    relative : bool
        ``ŵ_i = h_i w̄_i`` if True (default), else ``ŵ_i = h_i``.
    pulse : PulseSpec, optional
        Default from ``data/crane.toml``.
    tau_max_s : float, optional
        Horizon of the norm (3.6); default ``tau_max`` of ``data/crane.toml``.
    trim_options : Mapping, optional
        Options of :meth:`Crane.trim` (default: the §3.2.2 point ω = π/20, x2* = x5* = 0.5).
    dt_s : float
        Output grid of the integrals [s].
    rtol, atol : float
        Integrator tolerances (results change < 1e-4 %-points from 1e-6 to 1e-9).

    Returns
    -------
    AccuracyResult
    """
    crane = crane or Crane()
    params = crane.params
    pulse = pulse or PulseSpec.from_params(params)
    tau_max = float(params["tau_max"] if tau_max_s is None else tau_max_s)
    bound = params["w_hat_bound"]
    lv = tuple(float(v) for v in (levels or (-bound, -bound / 2, bound / 2, bound)))
    op = crane.trim(**(trim_options or {}))
    if scenarios is None:
        h = scenario_grid(lv)
    else:
        h = np.atleast_2d(np.asarray(scenarios, dtype=float))
        lv = tuple(sorted({float(v) for v in h.ravel()}))
    w_hat = h * op.u if relative else h
    t = np.linspace(0.0, tau_max, round(tau_max / dt_s) + 1)
    x, dx = _simulate(crane, op, w_hat, pulse, t, rtol, atol)
    lin = crane.linearize(op)
    phi = np.concatenate([crane.outputs(x), crane.measured(x)], axis=-1)
    dphi = np.concatenate([dx @ lin.C.T, dx @ lin.L.T], axis=-1)
    phi_bar = np.concatenate([op.y, op.psi])
    percent = norm_ratio_percent(phi, dphi, phi_bar, t)
    s, j = np.unravel_index(int(np.nanargmax(percent)), percent.shape)
    return AccuracyResult(
        signals=SIGNALS,
        w_hat=w_hat,
        percent=percent,
        max_percent=float(percent[s, j]),
        worst_signal=SIGNALS[j],
        worst_w_hat=w_hat[s],
        pulse=pulse,
        tau_max_s=tau_max,
        relative=relative,
        levels=lv,
        operating_point=op,
    )
