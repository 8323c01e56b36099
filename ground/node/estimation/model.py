"""The estimator's model of one loop: linear approximant at the trim, discretized at the cycle.

The plant-side node samples ψ at the start of every measurement cycle and applies a new actuator
value at every tick ``T_sub = T_s / r_p`` (held in between, as PWM holds a duty cycle). Between
two samples ``n_sub = C / T_sub`` actuator values act, so the exact discretization of the linear
approximant ``δẋ = A δx + B δu + E δξ`` (eq. 6.2; ``E`` is ``LinearModel.Q``) at the cycle
period is

    δx_{c+1} = Φ δx_c + Σ_j Γ_j δu_j + w_c,   Φ = e^{A C},  Γ_j = e^{A (n_sub − 1 − j) T_sub} Γ_sub,

with ``Γ_sub = ∫_0^{T_sub} e^{A s} ds B``. Process noise ``w_c``: the disturbance models that
exist are bounded random levels held for ``xi_hold`` and then filtered (§5.4,
:func:`plants.disturbances.quadrotor_random_air`); the model treats ``δξ`` as one independent
level per cycle, uniform on ``[−β, β]`` (variance ``β²/3``), so ``Q_c = Γ_ξ (β²/3) Γ_ξᵀ`` with
``Γ_ξ = ∫_0^C e^{A s} ds E``. Measurement noise per signal: ``σ² + q²/12`` (sensor σ, uniform
quantization error of step ``q``), floored so that a noiseless sensor still gives a positive
definite innovation covariance. The disturbance does not reach every state within one cycle, so
``Q_c`` alone is nearly singular and the filter would trust the linear model exactly in those
directions; a model-error term per measured signal (the approximant's one-cycle prediction
error on the nonlinear plant) keeps it honest.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.linalg import expm

__all__ = ["CycleModel", "cycle_model", "measurement_variance"]

Array = NDArray[np.float64]

#: Floor of the measurement standard deviation, relative to the signal's full scale: keeps the
#: innovation covariance invertible for a noiseless sensor while the filtered value stays within
#: 1e-9 of the full scale of the measurement (the no-added-delay acceptance test: 1e-6).
SIGMA_FLOOR_REL = 1e-9


@dataclass(frozen=True)
class CycleModel:
    """Linear approximant discretized at the measurement cycle (see module docstring).

    Parameters
    ----------
    Phi : ndarray, shape (n_x, n_x)
        ``e^{A C}``.
    Gamma : ndarray, shape (n_x, n_sub · n_u)
        ``[Γ_0 … Γ_{n_sub−1}]``: the input matrix of the stacked actuator values of one cycle.
    Gamma_sub, Phi_sub : ndarray
        Discretization at one tick (``Γ_sub``, ``e^{A T_sub}``).
    Qc : ndarray, shape (n_x, n_x)
        Process-noise covariance per cycle.
    L : ndarray, shape (n_psi, n_x)
        Measured outputs ``δψ = L δx``.
    R : ndarray, shape (n_psi,)
        Measurement-noise variance per signal.
    n_sub : int
        Ticks per cycle.
    sub_s : float
        Tick period ``T_sub``, in s.
    """

    Phi: Array
    Gamma: Array
    Phi_sub: Array
    Gamma_sub: Array
    Qc: Array
    L: Array
    R: Array
    n_sub: int
    sub_s: float


def measurement_variance(sigma: ArrayLike, quant_step: ArrayLike, full_scale: ArrayLike) -> Array:
    """Per-signal measurement-noise variance ``σ² + q²/12``, floored (:data:`SIGMA_FLOOR_REL`).

    Parameters
    ----------
    sigma : array_like
        Sensor noise standard deviation per signal (unit of the signal), >= 0.
    quant_step : array_like
        Quantization step per signal (0: none), >= 0.
    full_scale : array_like
        Span of each signal (e.g. ADC scale × 1024), > 0.

    Returns
    -------
    ndarray
        Variances.

    Examples
    --------
    >>> v = measurement_variance([0.1, 0.0], [0.0, 0.012], [10.0, 10.0])
    >>> [round(float(x), 12) for x in v]
    [0.01, 1.2e-05]
    """
    s = np.asarray(sigma, dtype=float)
    q = np.asarray(quant_step, dtype=float)
    fs = np.asarray(full_scale, dtype=float)
    return np.maximum(s**2 + q**2 / 12.0, (SIGMA_FLOOR_REL * fs) ** 2)


def _van_loan_integral(A: Array, M: Array, t_s: float) -> tuple[Array, Array]:
    """``(e^{A t}, ∫_0^t e^{A s} ds M)`` from one matrix exponential (block form)."""
    n, m = A.shape[0], M.shape[1]
    blk = np.zeros((n + m, n + m))
    blk[:n, :n] = A * t_s
    blk[:n, n:] = M * t_s
    e = expm(blk)
    return e[:n, :n], e[:n, n:]


def cycle_model(
    A: ArrayLike,
    B: ArrayLike,
    E: ArrayLike,
    L: ArrayLike,
    sub_s: float,
    n_sub: int,
    xi_bound: Sequence[float] | ArrayLike,
    meas_var: ArrayLike,
    model_var: ArrayLike | None = None,
) -> CycleModel:
    """Discretize the linear approximant at the cycle ``n_sub · T_sub`` (module docstring).

    Parameters
    ----------
    A, B, E, L : array_like
        ``∂f/∂x``, ``∂f/∂u``, ``∂f/∂ξ`` and the measured-output matrix at the trim.
    sub_s : float
        Tick period ``T_sub`` (actuator update), in s, > 0.
    n_sub : int
        Ticks per measurement cycle, >= 1.
    xi_bound : array_like
        Bound ``β`` of each disturbance channel (``|δξ_i| <= β_i``), in its unit.
    meas_var : array_like
        Measurement-noise variance per signal (:func:`measurement_variance`).
    model_var : array_like, optional
        Model-error variance per cycle of each measured signal (the linear approximant's
        one-cycle prediction error on the nonlinear plant), mapped to the state by ``L⁺``
        and added to ``Q_c``; None: none.

    Returns
    -------
    CycleModel

    Raises
    ------
    ValueError
        On a non-positive tick or cycle, or inconsistent shapes.
    """
    A = np.atleast_2d(np.asarray(A, dtype=float))
    n_x = A.shape[0]
    B = np.asarray(B, dtype=float).reshape(n_x, -1)
    E = np.asarray(E, dtype=float).reshape(n_x, -1)
    L = np.asarray(L, dtype=float).reshape(-1, n_x)
    beta = np.asarray(xi_bound, dtype=float).reshape(-1)
    R = np.asarray(meas_var, dtype=float).reshape(-1)
    if not (sub_s > 0.0 and n_sub >= 1):
        raise ValueError("the tick period must be > 0 and a cycle at least one tick")
    if beta.size != E.shape[1] or R.size != L.shape[0]:
        raise ValueError("one disturbance bound per channel and one variance per signal")
    phi_sub, gam_sub = _van_loan_integral(A, B, sub_s)
    n_u = B.shape[1]
    gamma = np.empty((n_x, n_sub * n_u))
    g = gam_sub
    for j in range(n_sub - 1, -1, -1):  # the last tick's input acts over one tick only
        gamma[:, j * n_u : (j + 1) * n_u] = g
        g = phi_sub @ g
    phi, gam_xi = _van_loan_integral(A, E, n_sub * sub_s)
    qc = gam_xi @ np.diag(beta**2 / 3.0) @ gam_xi.T
    if model_var is not None:
        Lp = np.linalg.pinv(L)
        qc = qc + Lp @ np.diag(np.asarray(model_var, dtype=float).reshape(-1)) @ Lp.T
    return CycleModel(phi, gamma, phi_sub, gam_sub, 0.5 * (qc + qc.T), L, R, n_sub, sub_s)
