"""One transition ``ρ_s → ρ_f`` under one bank controller ``C(χ̄_j)``: the nonlinear and the linear
closed loop side by side (thesis §6.4.1, §6.5.1–§6.5.2), batched over many transitions.

Both loops are simulated with the fixed-step delay simulator :func:`plants.simulator.simulate`
(RK4, command delay ``τ_1``, measurement delay ``τ_2``). The protocol of the thesis makes the
delays constant and known (that is its purpose); this module uses those constant delays directly
so that the target-area search can afford hundreds of transitions. The co-simulation with the
emulated firmware and radio (``wnc sim quadrotor-switching``) checks the result end to end.

The controller ``u = ū_j + K_j (ψ(t − τ_2) − ψ̄_j) + v(t)`` splits into the static feedback and
the precompensator's output ``v = G(s, z_1, z_2) δω``, which depends on the command alone (its
state is driven by ``δω`` only). ``v`` is therefore computed once per transition by running the
realized controller (:class:`~ground.controller.runtime.RuntimeController`) with ``ψ = 0``; the
plant loops then run as one batch. Both loops start at rest under the stationary command
``φ = ȳ_s − ȳ_j`` (eq. 6.21): the controller's state after a pre-roll of ``PRE_ROLL_S`` with
``δω = φ``, the linear loop at its equilibrium (``δy = φ`` by the unit DC gain), the nonlinear
loop at *its* equilibrium under ``φ`` (``ρ_s*``, found by Newton's method), as the thesis's
"retained at ρ_s" requires.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ground.controller.switching.costs import StepPair

__all__ = [
    "PRE_ROLL_S",
    "Transitions",
    "TrimController",
    "nonlinear_equilibrium",
    "simulate_transitions",
    "unit_step_responses",
]

Array = NDArray[np.float64]

#: Pre-roll of the precompensator under the stationary command (s). Its slowest pole is
#: −1/0.7 s⁻¹ (the lags of eq. 6.12; the realized G of the quadrotor has no slower one), so
#: after 25 s its state is within e^{−35} ≈ 6e−16 of the steady state.
PRE_ROLL_S = 25.0


@dataclass(frozen=True)
class TrimController:
    """A bank controller ``C(χ̄_j)``: its trim, linear model and realized controller file.

    Parameters
    ----------
    name : str
        Label (``"chi_1"``).
    op : OperatingPoint
        Nominal trim ``χ̄_j`` (``op.y`` its performance outputs, ``op.u`` its inputs).
    lm : LinearModel
        Linearization at ``op`` (the controller's design model).
    cf : ControllerFile
        The controller (``K``, realized ``G``, delays ``τ_1``, ``τ_2``).
    """

    name: str
    op: Any
    lm: Any
    cf: Any

    @property
    def y_bar(self) -> Array:
        """Performance outputs of ``χ̄_j`` (m/s)."""
        return np.asarray(self.op.y, dtype=float)

    @property
    def chi(self) -> Array:
        """``χ̄_j = (ū_1, ū_2, ȳ_1, ȳ_2)`` (V, V, m/s, m/s)."""
        return np.concatenate([np.asarray(self.op.u, dtype=float), self.y_bar])

    def runtime(self, dt_s: float, delayless: bool = False) -> Any:
        """A fresh realized controller ticking every ``dt_s`` (state at rest).

        Parameters
        ----------
        dt_s : float
            Tick, in s; ``τ_1``, ``τ_2`` must be whole multiples of it.
        delayless : bool
            Every delay of the precompensator set to 0 (``G(s, 1, 1)``, the "delayless design"
            comparison of §6.5.3.2; ``K`` is kept).
        """
        from ground.controller.runtime import RuntimeController

        rc = RuntimeController.from_controller_file(self.cf, dt_s)
        if not delayless:
            return rc
        r = self.cf.realization
        nw = len(r["A"])
        outputs = {
            tuple(o["exponents"]): (np.asarray(o["C"]), np.asarray(o["D"])) for o in r["outputs"]
        }
        A = np.asarray(r["A"], dtype=float).reshape(nw, nw)
        B = np.asarray(r["B"], dtype=float).reshape(nw, -1)
        return RuntimeController(self.cf.K, A, B, outputs, (0.0, 0.0), dt_s)


def unit_step_responses(ctrl: TrimController, n: int, dt_s: float) -> tuple[Array, Array]:
    """The precompensator's output to unit command steps, ``ψ = 0``, from rest.

    ``G`` is linear and time-invariant and its state is driven by ``δω`` alone, so for the
    command (6.21) ``v_k = G_0 φ + S_k φ̃`` with ``S_k`` the response to unit steps applied after
    tick 0 and ``G_0`` the steady state (the responses after :data:`PRE_ROLL_S`).

    Parameters
    ----------
    ctrl : TrimController
        The controller.
    n : int
        Ticks after the step instant.
    dt_s : float
        Tick, in s.

    Returns
    -------
    S : ndarray, shape (n + 1, m, p)
        ``S[k, :, c]``: output at tick ``k`` for a unit step of channel ``c`` (``S[0] = 0``).
    G0 : ndarray, shape (m, p)
        Steady-state gain of the realized precompensator.
    """
    p = ctrl.y_bar.size
    m = ctrl.lm.B.shape[1]
    zero = np.zeros(ctrl.lm.L.shape[0])
    pre = round(PRE_ROLL_S / dt_s)
    S = np.zeros((max(n, pre) + 1, m, p))
    for c in range(p):
        rc = ctrl.runtime(dt_s)
        unit = np.zeros(p)
        S[0, :, c] = rc.step(zero, unit)
        unit[c] = 1.0
        for k in range(1, S.shape[0]):
            S[k, :, c] = rc.step(zero, unit)
    return S[: n + 1], S[-1].copy()


def nonlinear_equilibrium(plant: Any, ctrl: TrimController, v_ss: Array) -> Array:
    """Rest state of the nonlinear loop under a constant precompensator output.

    Parameters
    ----------
    plant : Plant
        The nonlinear plant.
    ctrl : TrimController
        The controller (its ``K`` and trim).
    v_ss : ndarray, shape (m,)
        Steady precompensator output ``G_0 φ`` (:func:`unit_step_responses`).

    Returns
    -------
    ndarray
        ``x`` with ``f(x, ū + K(ψ(x) − ψ̄) + v_ss, 0) = 0`` (Newton from ``x̄``).

    Raises
    ------
    ValueError
        If no rest state is found.
    """
    from scipy.optimize import fsolve

    K = np.asarray(ctrl.cf.K, dtype=float)
    op = ctrl.op

    def resid(x: Array) -> Array:
        u = op.u + K @ (np.asarray(plant.measured(x), dtype=float) - op.psi) + v_ss
        return np.asarray(plant.f(x, u, op.xi), dtype=float)

    x, _info, ok, msg = fsolve(resid, op.x, full_output=True, xtol=1e-13)
    if ok != 1 or not np.all(np.isfinite(x)) or np.max(np.abs(resid(x))) > 1e-8:
        raise ValueError(f"no equilibrium of the nonlinear loop under this command ({msg})")
    return np.asarray(x, dtype=float)


@dataclass(frozen=True)
class Transitions:
    """Transitions ``ρ_s → ρ_f^{(b)}`` under one controller (:func:`simulate_transitions`).

    Attributes
    ----------
    t_s : ndarray, shape (n + 1,)
        Time since the step instant ``t_0 = 0``.
    y, dy : ndarray, shape (batch, n + 1, 2)
        Nonlinear outputs (absolute) and linear outputs (deviations from ``ȳ_j``).
    x, dx : ndarray, shape (batch, n + 1, 6)
        Nonlinear state (absolute) and linear state (deviation).
    u, du : ndarray, shape (batch, n + 1, 2)
        Commands applied to the nonlinear plant (absolute) and to the linear one (deviation).
    y_bar : ndarray, shape (2,)
        ``ȳ_j``.
    """

    t_s: Array
    y: Array
    dy: Array
    x: Array
    dx: Array
    u: Array
    du: Array
    y_bar: Array

    def pair(self, b: int) -> StepPair:
        """The :class:`~ground.controller.switching.costs.StepPair` of transition ``b``.

        Parameters
        ----------
        b : int
            Index in the batch.
        """
        return StepPair(self.t_s, self.y[b], self.dy[b], self.y_bar)


def simulate_transitions(
    ctrl: TrimController,
    y_s: ArrayLike,
    y_f: ArrayLike,
    duration_s: float,
    *,
    dt_s: float = 0.005,
    plant: Any | None = None,
    u_range: Sequence[float] | None = None,
    nonlinear: bool = True,
    xi: Callable[[float], ArrayLike] | None = None,
) -> Transitions:
    """Both closed loops for the step commands (6.23) ``ρ_s → ρ_f^{(b)}`` under ``C(χ̄_j)``.

    Parameters
    ----------
    ctrl : TrimController
        The controller ``C(χ̄_j)``.
    y_s : array_like, shape (2,)
        ``[0 I] ρ_s``: performance outputs of the start trim (m/s).
    y_f : array_like, shape (batch, 2) or (2,)
        ``[0 I] ρ_f`` of every transition (m/s).
    duration_s : float
        ``T_max − t_0``, in s (a whole number of ``dt_s``).
    dt_s : float
        Plant step and controller tick (s); the delays must be whole multiples of it.
    plant : Plant, optional
        The "nonlinear" plant (default the quadrotor of the registry). Any
        :class:`~plants.base.Plant`; a linear one gives the known answer "both loops coincide".
    u_range : (float, float), optional
        Saturation of the commands applied to the nonlinear plant (V), e.g. the command range of
        the node description; ``None``: no saturation.
    nonlinear : bool
        Simulate the nonlinear loop too; ``False``: the linear loop only (``y``, ``x``, ``u``
        are then the linear loop's, in absolute values).
    xi : callable, optional
        Disturbance ``ξ(t)`` of the nonlinear loop (``t`` since the step instant; shape ``(2,)``
        or ``(batch, 2)``, m/s), e.g. the scaled Dryden turbulence ``g̃_i ξ̃_i(t − t_0)`` of
        §6.4.2. The linear loop stays undisturbed: the costs compare with ``δy|_{ξ=0}``
        (eq. 6.17). ``None``: ``ξ = 0``.

    Returns
    -------
    Transitions

    Raises
    ------
    ValueError
        On shapes, a non-positive horizon, or when the nonlinear loop has no equilibrium under
        the stationary command.
    """
    from plants.registry import get_plant
    from plants.simulator import simulate

    nl = get_plant("quadrotor") if plant is None else plant
    ys = np.asarray(y_s, dtype=float).reshape(-1)
    yf = np.atleast_2d(np.asarray(y_f, dtype=float))
    if yf.shape[1] != ys.size or ys.size != ctrl.y_bar.size:
        raise ValueError("y_s and y_f must hold one value per performance output")
    if not duration_s > 0.0:
        raise ValueError("the horizon must be > 0 s")
    batch = yf.shape[0]
    n = round(duration_s / dt_s)
    phi = np.broadcast_to(ys - ctrl.y_bar, (batch, ys.size)).copy()
    steps = yf - ys
    tau1, tau2 = float(ctrl.cf.tau1_s), float(ctrl.cf.tau2_s)
    K = np.asarray(ctrl.cf.K, dtype=float)
    lm, op = ctrl.lm, ctrl.op
    S, G0 = unit_step_responses(ctrl, n, dt_s)
    v_ss = G0 @ phi[0]
    v = v_ss + np.einsum("kmp,bp->bkm", S, steps)  # (batch, n + 1, m)
    # Linear loop at rest under φ: (A + BK L) δx + B v_ss = 0.
    dx0 = np.linalg.solve(lm.A + lm.B @ K @ lm.L, -lm.B @ v_ss)
    du0 = K @ lm.L @ dx0 + v_ss
    if not nonlinear:
        res_l = _linear(ctrl, dx0, du0, v, n, dt_s, tau1, tau2, K)
        x_abs, u_abs = res_l.x + op.x, res_l.u_applied + op.u
        return _pack(
            res_l.t, res_l.y + ctrl.y_bar, res_l.y, x_abs, res_l.x, u_abs, res_l.u_applied, ctrl
        )
    x0 = nonlinear_equilibrium(nl, ctrl, v_ss)
    u0 = op.u + K @ (np.asarray(nl.measured(x0), dtype=float) - op.psi) + v_ss
    lo, hi = (-np.inf, np.inf) if u_range is None else (float(u_range[0]), float(u_range[1]))

    def k_of(t: float) -> int:
        return min(max(round(t / dt_s), 0), n)

    def nonlinear_law(t: float, psi_d: Array) -> Array:
        u = op.u + (np.atleast_2d(psi_d) - op.psi) @ K.T + v[:, k_of(t)]
        return np.clip(u, lo, hi)

    res_nl = simulate(
        nl,
        np.broadcast_to(x0, (batch, x0.size)).copy(),
        n * dt_s,
        dt_s,
        controller=nonlinear_law,
        u_history=np.clip(u0, lo, hi),
        tau1_s=tau1,
        tau2_s=tau2,
        xi_fn=xi,
    )
    res_l = _linear(ctrl, dx0, du0, v, n, dt_s, tau1, tau2, K)
    return _pack(
        res_nl.t, res_nl.y, res_l.y, res_nl.x, res_l.x, res_nl.u_applied, res_l.u_applied, ctrl
    )


def _linear(
    ctrl: TrimController,
    dx0: Array,
    du0: Array,
    v: Array,
    n: int,
    dt_s: float,
    tau1: float,
    tau2: float,
    K: Array,
) -> Any:
    from plants.sim_linear import LinearPlant
    from plants.simulator import simulate

    def linear_law(t: float, psi_d: Array) -> Array:
        k = min(max(round(t / dt_s), 0), n)
        return np.atleast_2d(psi_d) @ K.T + v[:, k]

    batch = v.shape[0]
    return simulate(
        LinearPlant.from_model(ctrl.lm),
        np.broadcast_to(dx0, (batch, dx0.size)).copy(),
        n * dt_s,
        dt_s,
        controller=linear_law,
        u_history=du0,
        tau1_s=tau1,
        tau2_s=tau2,
    )


def _pack(
    t: Array, y: Array, dy: Array, x: Array, dx: Array, u: Array, du: Array, ctrl: TrimController
) -> Transitions:
    def b3(a: Array) -> Array:
        a = np.asarray(a, dtype=float)
        return a if a.ndim == 3 else a[None]

    return Transitions(
        t_s=np.asarray(t, dtype=float),
        y=b3(y),
        dy=b3(dy),
        x=b3(x),
        dx=b3(dx),
        u=b3(u),
        du=b3(du),
        y_bar=ctrl.y_bar,
    )
