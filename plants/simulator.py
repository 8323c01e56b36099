"""Fixed-step delay simulator: ``x' = f(x, u(t − τ1), ξ)``, measurements delayed by ``τ2``.

The loop simulated is (thesis ch. 4–6, one delay per direction, eq. 6.4 form)::

    ψ(t) = measured(x(t))              plant sensors
    ψ_d(t) = ψ(t − τ2)                 what the controller sees   (measurement delay τ2)
    u(t) = K[ψ_d](t)                   controller command
    u_a(t) = u(t − τ1)                 what the plant receives    (command delay τ1)
    x'(t) = f(x(t), u_a(t), ξ(t))

for any :class:`~plants.base.Plant` (no plant-specific code), a batch of scenarios at
once (leading axis of ``x0``), with classical RK4 at a fixed step ``dt``. The run is
deterministic: no randomness, and the same inputs give bit-identical arrays.

Delays are whole numbers of steps
    ``τ1`` and ``τ2`` must be integer multiples of ``dt`` (checked). Reasons: the thesis delays
    are multiples of the period ``T_s`` (τ = 3·(n_s + 1)·T_s), so a ``dt`` dividing ``T_s`` is
    exact; the breakpoints of the delayed solution (where its derivatives jump, at multiples of
    the loop delay) then fall on grid nodes, so no interpolation straddles a kink; and the RK4
    stage times ``t_k``, ``t_k + dt/2``, ``t_k + dt`` shifted by a delay land on grid nodes or
    mid-steps only. Linear interpolation inside the buffer (the other option) would cost the
    method its order: its O(dt²) error at the mid-step enters every step.

How each input source is treated
    * ``u_fn(t)`` (open loop): evaluated exactly at the delayed stage times ``t_s − τ1``; before
      ``t = 0`` the input history is used. RK4 keeps order 4 for smooth ``u_fn``.
    * A **continuous state-space block** ``(A_c, B_c, C_c, D_c)`` (a tuple, or a
      ``control.StateSpace`` with ``dt = 0``) is integrated together with the plant. The ring
      buffers hold ``ψ`` and ``u`` at every grid node *and* mid-step; the mid-step values come
      from the cubic Hermite interpolant of the state on that step (values and derivatives at
      both ends, error O(dt⁴)), so delayed stage values are read, not extrapolated, and the
      method keeps order 4 (verified in ``tests/plants/test_simulator_convergence.py``). It maps
      deviations: ``u = ū + C_c x_c + D_c (ψ_d − ψ̄)``, with ``(ū, ψ̄)`` from ``op``.
    * A **callback** ``step(t, psi_delayed) -> u`` is a *sampled* controller: called once per
      step at ``t_k`` with ``ψ(t_k − τ2)``, its output is held over the step (zero-order hold,
      like a DAC) and reaches the plant ``τ1`` later. Stateful controllers (firmware in
      lockstep) are safe: each call is one sample. A **discrete** ``control.StateSpace``
      (``dt > 0``, a multiple of the simulation step) is run this way, in deviations like the
      continuous block. A sampled controller makes the loop first-order accurate in ``dt`` as an
      approximation of a continuous law, but exact (to RK4 accuracy) as a sampled-data system.

Signals given as functions (``u_fn``, ``xi_fn``) are evaluated at the RK4 stage times. At a grid
node the last stage of the step ending there sees the signal's value *at* the node, so a jump
exactly on a node (a zero-order-hold disturbance, say) already acts, with RK4 weight 1/6, in the
step before it: piecewise-constant signals cost O(dt) per jump, smooth ones keep order 4. The
one jump handled as a left limit is the switch from the history to ``u_fn`` at ``t = 0``.

Initial histories (``t < 0``) are constant unless given: ``u = op.u`` (zeros without ``op``),
``ψ = measured(x0)`` (the plant at rest at ``x0``).

Examples
--------
>>> import numpy as np
>>> from plants.simulator import simulate
>>> class Integrator:  # x' = u, psi = x: with u = -psi(t - 1) this is x' = -x(t - 1)
...     name = "integrator"; state_names = input_names = measured_names = output_names = ("x",)
...     disturbance_names = ()
...     def f(self, x, u, xi): return u
...     def outputs(self, x): return x
...     def measured(self, x): return x
>>> gain = (np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), -np.ones((1, 1)))  # u = -psi
>>> res = simulate(Integrator(), np.ones(1), 2.0, 0.01, tau2_s=1.0, controller=gain)
>>> round(float(res.x[-1, 0]), 10)  # exact: t²/2 − 2t + 3/2 at t = 2
-0.5
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from plants.base import OperatingPoint, Plant
from plants.sim_buffers import RingBuffer

__all__ = ["DiscreteStateSpaceController", "SimResult", "StateSpaceBlock", "simulate"]

Array = NDArray[np.float64]
Signal = Callable[[float], ArrayLike]
Callback = Callable[[float, Array], ArrayLike]

# Relative tolerance for "τ is a whole number of steps" and "t_final is a whole number of steps".
_GRID_RTOL = 1e-9


@dataclass(frozen=True)
class SimResult:
    """Recorded trajectories (every ``record_every`` steps, ``t = 0`` and ``t_final`` included).

    Arrays have shape ``(batch, n_t, n)``, or ``(n_t, n)`` when ``x0`` was one-dimensional.

    Attributes
    ----------
    t : ndarray, shape (n_t,)
        Times (s).
    x : ndarray
        Plant state.
    u_applied : ndarray
        Input the plant receives, ``u(t − τ1)`` (for a sampled controller, the value held over
        the step that starts at ``t``).
    u_command : ndarray
        Controller (or ``u_fn``) output ``u(t)``.
    y : ndarray
        Performance outputs ``plant.outputs(x)``.
    psi_delayed : ndarray
        What the controller sees, ``ψ(t − τ2)``.
    xc : ndarray or None
        State of a continuous state-space controller, else ``None``.
    dt_s, tau1_s, tau2_s : float
        Step and delays used.
    """

    t: Array
    x: Array
    u_applied: Array
    u_command: Array
    y: Array
    psi_delayed: Array
    xc: Array | None
    dt_s: float
    tau1_s: float
    tau2_s: float


@dataclass(frozen=True)
class StateSpaceBlock:
    """Continuous controller ``x_c' = A x_c + B δψ_d``, ``δu = C x_c + D δψ_d``.

    Parameters
    ----------
    A, B, C, D : ndarray
        Shapes ``(n_c, n_c)``, ``(n_c, n_psi)``, ``(n_u, n_c)``, ``(n_u, n_psi)``; ``n_c = 0``
        gives a static gain ``δu = D δψ_d`` (e.g. the delayed state feedback of ch. 5–6).
    """

    A: Array
    B: Array
    C: Array
    D: Array

    @classmethod
    def from_any(cls, ctrl: Any) -> StateSpaceBlock:
        """From a tuple ``(A, B, C, D)`` or a continuous ``control.StateSpace``."""
        if isinstance(ctrl, tuple):
            A, B, C, D = (np.atleast_2d(np.asarray(m, dtype=float)) for m in ctrl)
        else:
            A, B, C, D = (np.asarray(m, dtype=float) for m in (ctrl.A, ctrl.B, ctrl.C, ctrl.D))
        n_c = A.shape[0] if A.size else 0
        A = A.reshape(n_c, n_c)
        B = B.reshape(n_c, D.shape[1])
        C = C.reshape(D.shape[0], n_c)
        return cls(A, B, C, D)


class DiscreteStateSpaceController:
    """Sampled controller ``x_c[j+1] = A x_c[j] + B δψ_d[j]``, ``δu[j] = C x_c[j] + D δψ_d[j]``.

    Usable as the ``controller`` callback of :func:`simulate`; it updates every ``period_steps``
    calls and holds its output in between (zero-order hold).

    Parameters
    ----------
    A, B, C, D : ndarray
        Discrete-time matrices (period ``period_steps · dt``).
    period_steps : int
        Controller period in simulation steps (>= 1).
    u_bar, psi_bar : ndarray
        Operating point: the block maps ``δψ = ψ − ψ̄`` to ``u = ū + δu``.
    batch : int
        Number of scenarios (the state is ``(batch, n_c)``).
    """

    def __init__(
        self,
        A: ArrayLike,
        B: ArrayLike,
        C: ArrayLike,
        D: ArrayLike,
        period_steps: int,
        u_bar: ArrayLike,
        psi_bar: ArrayLike,
        batch: int,
    ) -> None:
        blk = StateSpaceBlock.from_any((A, B, C, D))
        if period_steps < 1:
            raise ValueError(f"period_steps must be >= 1, got {period_steps}")
        self._blk = blk
        self._period = period_steps
        self._u_bar = np.asarray(u_bar, dtype=float)
        self._psi_bar = np.asarray(psi_bar, dtype=float)
        self._xc = np.zeros((batch, blk.A.shape[0]))
        self._u = np.zeros((batch, blk.D.shape[0]))
        self._calls = 0

    def __call__(self, t_s: float, psi_delayed: Array) -> Array:
        """One simulation step: update on the controller's sample instants, else hold."""
        if self._calls % self._period == 0:
            e = psi_delayed - self._psi_bar
            self._u = self._u_bar + self._xc @ self._blk.C.T + e @ self._blk.D.T
            self._xc = self._xc @ self._blk.A.T + e @ self._blk.B.T
        self._calls += 1
        return self._u


def _whole_steps(value_s: float, dt_s: float, what: str) -> int:
    n = round(value_s / dt_s)
    if n < 0 or abs(n * dt_s - value_s) > _GRID_RTOL * max(1.0, abs(value_s)):
        raise ValueError(
            f"{what} = {value_s} s must be a non-negative whole multiple of dt = {dt_s} s"
        )
    return int(n)


def _signal(
    spec: Signal | ArrayLike | None, default: Array, shape: tuple[int, int]
) -> Callable[[float], Array]:
    """Turn a constant, a callable of t or None into ``t -> array of shape`` (batch, n)."""
    if spec is None:
        spec = default
    if callable(spec):
        fn = spec

        def call(t: float) -> Array:
            v = np.asarray(fn(t), dtype=float)
            return v if v.shape == shape else np.broadcast_to(v, shape).copy()

        return call
    const = np.broadcast_to(np.asarray(spec, dtype=float), shape).copy()
    return lambda t: const


def _hermite_mid(x0: Array, f0: Array, x1: Array, f1: Array, dt: float) -> Array:
    """Cubic Hermite interpolant at the mid-step (error O(dt⁴))."""
    return 0.5 * (x0 + x1) + (dt / 8.0) * (f0 - f1)


def simulate(
    plant: Plant,
    x0: ArrayLike,
    t_final_s: float,
    dt_s: float,
    *,
    tau1_s: float = 0.0,
    tau2_s: float = 0.0,
    op: OperatingPoint | None = None,
    u_fn: Signal | None = None,
    controller: Callback | Any | None = None,
    xi_fn: Signal | None = None,
    u_history: Signal | ArrayLike | None = None,
    psi_history: Signal | ArrayLike | None = None,
    xc0: ArrayLike | None = None,
    record_every: int = 1,
) -> SimResult:
    """Simulate a plant with command delay ``τ1`` and measurement delay ``τ2`` (RK4, fixed step).

    Parameters
    ----------
    plant : Plant
        Any plant of the :class:`~plants.base.Plant` protocol (only ``f``, ``measured``,
        ``outputs`` and the name tuples are used).
    x0 : array_like, shape (n_x,) or (batch, n_x)
        Initial state(s); a 2-D ``x0`` simulates ``batch`` scenarios at once.
    t_final_s : float
        Horizon (s), a whole number of steps.
    dt_s : float
        Step (s); see :func:`~plants.sim_step.suggest_step`.
    tau1_s, tau2_s : float
        Command and measurement delays (s), whole multiples of ``dt_s``.
    op : OperatingPoint, optional
        Operating point: default input history ``op.u``, disturbance ``op.xi`` and the offsets
        of state-space controllers.
    u_fn : callable, optional
        Open-loop command ``u_fn(t) -> (n_u,) or (batch, n_u)``, evaluated at ``t − τ1``.
    controller : callable or state-space, optional
        ``step(t, psi_delayed) -> u`` (sampled, zero-order hold), a tuple ``(A_c, B_c, C_c, D_c)``
        or ``control.StateSpace`` (continuous: integrated with the plant; discrete: sampled).
        Exactly one of ``u_fn`` and ``controller`` may be given; neither means ``u = ū``.
    xi_fn : callable, optional
        Disturbance ``xi_fn(t) -> (n_xi,) or (batch, n_xi)`` (undelayed); default ``op.xi``.
    u_history, psi_history : array_like or callable, optional
        ``u(t)`` and ``ψ(t)`` for ``t < 0`` (constant or a function of ``t``); defaults ``op.u``
        and ``measured(x0)``. A jump of ``u`` at ``t = 0`` (history vs first command) is exact;
        a ``ψ`` history that does not end at ``measured(x0)`` makes a state-space controller's
        command jump at ``τ2``, which with ``τ1 > 0`` costs O(dt) (it acts one step early).
    xc0 : array_like, optional
        Initial state of a continuous state-space controller (default zeros).
    record_every : int
        Record every this many steps (the last step is always recorded).

    Returns
    -------
    SimResult

    Raises
    ------
    ValueError
        On a delay or horizon that is not a whole number of steps, on both ``u_fn`` and
        ``controller``, or on inconsistent shapes.
    """
    x0 = np.asarray(x0, dtype=float)
    squeeze = x0.ndim == 1
    x = np.atleast_2d(x0).copy()
    batch, n_x = x.shape
    if dt_s <= 0:
        raise ValueError(f"dt must be positive, got {dt_s}")
    if record_every < 1:
        raise ValueError(f"record_every must be >= 1, got {record_every}")
    if u_fn is not None and controller is not None:
        raise ValueError("give either u_fn (open loop) or controller, not both")
    n_steps = _whole_steps(t_final_s, dt_s, "t_final")
    m1 = _whole_steps(tau1_s, dt_s, "tau1")
    m2 = _whole_steps(tau2_s, dt_s, "tau2")
    n_u = len(plant.input_names)
    n_xi = len(plant.disturbance_names)
    psi_x0 = np.asarray(plant.measured(x), dtype=float)
    n_psi = psi_x0.shape[1]
    u_bar = op.u if op is not None else np.zeros(n_u)
    psi_bar = op.psi if op is not None else np.zeros(n_psi)
    xi_bar = op.xi if op is not None else np.zeros(n_xi)
    u_hist = _signal(u_history, u_bar, (batch, n_u))
    psi_hist = _signal(psi_history, psi_x0, (batch, n_psi))
    xi_at = _signal(xi_fn, xi_bar, (batch, n_xi))
    xi_const = xi_fn is None

    # Controller normalisation: open loop, sampled callback or continuous block.
    block: StateSpaceBlock | None = None
    step_fn: Callback | None = None
    if controller is None:
        if u_fn is None:
            u_fn = _signal(None, u_bar, (batch, n_u))
    elif isinstance(controller, tuple) or (
        hasattr(controller, "A") and getattr(controller, "dt", 0) in (0, None)
    ):
        block = StateSpaceBlock.from_any(controller)
    elif hasattr(controller, "A"):  # discrete control.StateSpace
        ss: Any = controller  # control.StateSpace (untyped library)
        period = dt_s if ss.dt is True else float(ss.dt)
        step_fn = DiscreteStateSpaceController(
            ss.A,
            ss.B,
            ss.C,
            ss.D,
            _whole_steps(period, dt_s, "controller dt"),
            u_bar,
            psi_bar,
            batch,
        )
    elif callable(controller):
        step_fn = controller
    else:
        raise ValueError(f"unsupported controller {controller!r}")

    rec_steps = list(range(0, n_steps + 1, record_every))
    if rec_steps[-1] != n_steps:
        rec_steps.append(n_steps)
    rec_of = [-1] * (n_steps + 1)  # record slot of each step, -1 if not recorded
    for r, k in enumerate(rec_steps):
        rec_of[k] = r
    n_rec = len(rec_steps)
    rec_t = np.empty(n_rec)
    rec_x = np.empty((n_rec, batch, n_x))
    rec_ua = np.empty((n_rec, batch, n_u))
    rec_uc = np.empty((n_rec, batch, n_u))
    rec_psi = np.empty((n_rec, batch, n_psi))
    rec_xc: Array | None = None

    args = (plant, x, n_steps, dt_s, m1, m2, rec_of, xi_at, xi_const)
    recs = (rec_t, rec_x, rec_ua, rec_uc, rec_psi)
    if block is not None:
        n_c = block.A.shape[0]
        xc = np.zeros((batch, n_c)) if xc0 is None else np.broadcast_to(xc0, (batch, n_c)).copy()
        rec_xc = np.empty((n_rec, batch, n_c))
        _run_block(*args, recs, rec_xc, block, xc, u_bar, psi_bar, u_hist, psi_hist)
    elif step_fn is not None:
        _run_sampled(*args, recs, step_fn, u_hist, psi_hist)
    else:
        assert u_fn is not None
        u_open = _signal(u_fn, u_bar, (batch, n_u))
        _run_open(*args, recs, u_open, u_hist, psi_hist)

    rec_y = np.asarray(plant.outputs(rec_x.reshape(n_rec * batch, n_x)), dtype=float)
    rec_y = rec_y.reshape(n_rec, batch, -1)

    def out(a: Array) -> Array:
        a = np.moveaxis(a, 0, 1)
        return a[0] if squeeze else a

    return SimResult(
        t=rec_t,
        x=out(rec_x),
        u_applied=out(rec_ua),
        u_command=out(rec_uc),
        y=out(rec_y),
        psi_delayed=out(rec_psi),
        xc=None if rec_xc is None else out(rec_xc),
        dt_s=float(dt_s),
        tau1_s=float(tau1_s),
        tau2_s=float(tau2_s),
    )


def _rk4_stages(
    plant: Plant,
    x: Array,
    dt: float,
    u_stage: tuple[Array, Array, Array],
    xi_stage: tuple[Array, Array, Array],
    f0: Array,
) -> Array:
    """One classical RK4 step given the input at the three stage times; returns ``x_{k+1}``."""
    h = 0.5 * dt
    k2 = plant.f(x + h * f0, u_stage[1], xi_stage[1])
    k3 = plant.f(x + h * k2, u_stage[1], xi_stage[1])
    k4 = plant.f(x + dt * k3, u_stage[2], xi_stage[2])
    return x + (dt / 6.0) * (f0 + 2.0 * (k2 + k3) + k4)


def _xi_step(
    xi_at: Callable[[float], Array], xi_const: bool, xi0: Array, t_k: float, dt: float
) -> tuple[Array, Array]:
    """The disturbance at the middle and the end of the step from ``t_k``."""
    if xi_const:
        return xi0, xi0
    return xi_at(t_k + 0.5 * dt), xi_at(t_k + dt)


def _record(
    recs: tuple[Array, ...], r: int, t: float, x: Array, u_a: Array, u_c: Array, psi: Array
) -> None:
    """Write recorded row ``r``: time, state, applied and commanded input, delayed output."""
    rec_t, rec_x, rec_ua, rec_uc, rec_psi = recs
    rec_t[r], rec_x[r], rec_ua[r], rec_uc[r], rec_psi[r] = t, x, u_a, u_c, psi


def _run_open(
    plant: Plant,
    x: Array,
    n_steps: int,
    dt: float,
    m1: int,
    m2: int,
    rec_of: list[int],
    xi_at: Callable[[float], Array],
    xi_const: bool,
    recs: tuple[Array, ...],
    u_fn: Callable[[float], Array],
    u_hist: Callable[[float], Array],
    psi_hist: Callable[[float], Array],
) -> None:
    """Open loop: ``u_fn`` evaluated exactly at the delayed stage times (half-step index h)."""
    rec_psi = recs[4]
    h = 0.5 * dt

    def u_at_half(i: int, end: bool = False) -> Array:
        # u(i·dt/2), history before 0; at the end of a step (stage 4) time 0 is a left limit, so
        # a jump between the history and u_fn(0) is applied from the step that starts there.
        return u_fn(i * h) if i > 0 or (i == 0 and not end) else u_hist(i * h)

    # ψ is only needed where it is recorded, τ2 later.
    psi_buf = RingBuffer(m2 + 1, rec_psi.shape[1:], lambda i: psi_hist(i * dt), -m2)
    xi0 = xi_at(0.0)
    u_next = u_at_half(-2 * m1)
    xi_next = xi0
    for k in range(n_steps + 1):
        t_k = k * dt
        if k + m2 <= n_steps and rec_of[k + m2] >= 0:
            psi_buf.write(k, plant.measured(x))
        u0 = u_next if 2 * (k - m1) != 0 else u_at_half(0)
        xi_k = xi_next
        r = rec_of[k]
        if r >= 0:
            _record(recs, r, t_k, x, u0, u_at_half(2 * k), psi_buf.read(k - m2))
        if k == n_steps:
            break
        u_mid = u_at_half(2 * k + 1 - 2 * m1)
        u_next = u_at_half(2 * k + 2 - 2 * m1, end=True)
        xi_mid, xi_next = _xi_step(xi_at, xi_const, xi0, t_k, dt)
        f0 = plant.f(x, u0, xi_k)
        x = _rk4_stages(plant, x, dt, (u0, u_mid, u_next), (xi_k, xi_mid, xi_next), f0)


def _run_sampled(
    plant: Plant,
    x: Array,
    n_steps: int,
    dt: float,
    m1: int,
    m2: int,
    rec_of: list[int],
    xi_at: Callable[[float], Array],
    xi_const: bool,
    recs: tuple[Array, ...],
    step_fn: Callback,
    u_hist: Callable[[float], Array],
    psi_hist: Callable[[float], Array],
) -> None:
    """Sampled controller: one call per step at ``t_k``, output held, delays in grid steps."""
    rec_ua, rec_psi = recs[2], recs[4]
    batch, n_u = rec_ua.shape[1:]
    psi_buf = RingBuffer(m2 + 1, rec_psi.shape[1:], lambda i: psi_hist(i * dt), -m2)
    u_buf = RingBuffer(m1 + 1, (batch, n_u), lambda i: u_hist(i * dt), -m1)
    xi0 = xi_at(0.0)
    xi_next = xi0
    for k in range(n_steps + 1):
        t_k = k * dt
        psi_buf.write(k, plant.measured(x))
        psi_d = psi_buf.read(k - m2)
        u_cmd = np.asarray(step_fn(t_k, psi_d.copy()), dtype=float)
        u_buf.write(k, np.broadcast_to(u_cmd, (batch, n_u)))
        u_a = u_buf.read(k - m1).copy()
        xi_k = xi_next
        r = rec_of[k]
        if r >= 0:
            _record(recs, r, t_k, x, u_a, u_cmd, psi_d)
        if k == n_steps:
            break
        xi_mid, xi_next = _xi_step(xi_at, xi_const, xi0, t_k, dt)
        f0 = plant.f(x, u_a, xi_k)
        x = _rk4_stages(plant, x, dt, (u_a, u_a, u_a), (xi_k, xi_mid, xi_next), f0)


def _run_block(
    plant: Plant,
    x: Array,
    n_steps: int,
    dt: float,
    m1: int,
    m2: int,
    rec_of: list[int],
    xi_at: Callable[[float], Array],
    xi_const: bool,
    recs: tuple[Array, ...],
    rec_xc: Array,
    blk: StateSpaceBlock,
    xc: Array,
    u_bar: Array,
    psi_bar: Array,
    u_hist: Callable[[float], Array],
    psi_hist: Callable[[float], Array],
) -> None:
    """Continuous controller integrated with the plant; buffers at half-step resolution.

    Half-step index ``i`` is time ``i·dt/2``. At the start of step ``k`` the grid sample ``2k``
    is written; once ``f(x_k)`` is known the mid-step sample ``2k − 1`` of the previous step is
    completed from the Hermite interpolant. With ``m ≥ 1`` every read (``2k + s − 2m``,
    ``s ∈ {0, 1, 2}``) is at most ``2k``, hence already written.
    """
    rec_ua, rec_psi = recs[2], recs[4]
    batch, n_u = rec_ua.shape[1:]
    h = 0.5 * dt
    AT, BT, CT, DT = blk.A.T, blk.B.T, blk.C.T, blk.D.T
    psi_buf = RingBuffer(2 * m2 + 2, rec_psi.shape[1:], lambda i: psi_hist(i * h), -2 * m2)
    u_buf = RingBuffer(2 * m1 + 2, (batch, n_u), lambda i: u_hist(i * h), -2 * m1)

    def psi_d_at(i: int, x_stage: Array) -> Array:  # ψ(i·dt/2 − τ2) at a stage
        return plant.measured(x_stage) if m2 == 0 else psi_buf.read(i - 2 * m2)

    # A stage at the end of a step that reads exactly t = 0 takes the left limit (the history),
    # so that a jump at t = 0 reaches the plant from the step that starts at τ, not one before.
    psi_left0, u_left0 = psi_hist(0.0), u_hist(0.0)

    def command(xc_s: Array, psi_d: Array) -> Array:
        return u_bar + xc_s @ CT + (psi_d - psi_bar) @ DT

    def stage(i: int, x_s: Array, xc_s: Array, xi_s: Array) -> tuple[Array, Array, Array, Array]:
        end = i % 2 == 0  # the last stage of the step
        psi_d = psi_left0 if end and i == 2 * m2 > 0 else psi_d_at(i, x_s)
        if m1 == 0:
            u_a = command(xc_s, psi_d)
        else:
            u_a = u_left0 if end and i == 2 * m1 else u_buf.read(i - 2 * m1)
        return plant.f(x_s, u_a, xi_s), xc_s @ AT + (psi_d - psi_bar) @ BT, u_a, psi_d

    xi0 = xi_at(0.0)
    xi_next = xi0
    # values at the end of the previous step (none before step 0)
    x_prev: Array | None = None
    f_prev: Array | None = None
    xc_prev: Array | None = None
    fc_prev: Array | None = None
    u_end: Array | None = None
    psi_end: Array | None = None
    for k in range(n_steps + 1):
        t_k = k * dt
        psi_k = plant.measured(x)
        if m2 > 0:
            psi_buf.write(2 * k, psi_k)
        psi_d = psi_k if m2 == 0 else psi_buf.read(2 * k - 2 * m2)
        u_cmd = command(xc, psi_d)
        if m1 > 0:
            u_buf.write(2 * k, u_cmd)
        u_a = u_cmd if m1 == 0 else u_buf.read(2 * k - 2 * m1)
        xi_k = xi_next
        f0 = plant.f(x, u_a, xi_k)
        fc0 = xc @ AT + (psi_d - psi_bar) @ BT
        if k > 0 and (m1 > 0 or m2 > 0):
            assert x_prev is not None and f_prev is not None  # set at the end of step k - 1
            # The Hermite interpolant of step k−1 needs the derivative at t_k from the left: the
            # same as f0 unless the inputs jump at t_k (e.g. history → first command at τ1).
            # Without a delay the signal is a function of the current state, hence continuous.
            psi_left = psi_end if m2 > 0 and psi_end is not None else psi_d
            u_left = u_end if m1 > 0 and u_end is not None else command(xc, psi_left)
            f_left, fc_left = f0, fc0
            if not np.array_equal(u_left, u_a):
                f_left = plant.f(x, u_left, xi_k)
            if not np.array_equal(psi_left, psi_d):
                fc_left = xc @ AT + (psi_left - psi_bar) @ BT
            x_mid = _hermite_mid(x_prev, f_prev, x, f_left, dt)
            psi_mid = plant.measured(x_mid)
            if m2 > 0:
                psi_buf.write(2 * k - 1, psi_mid)
            if m1 > 0:
                assert xc_prev is not None and fc_prev is not None
                xc_mid = _hermite_mid(xc_prev, fc_prev, xc, fc_left, dt)
                psi_d_mid = psi_mid if m2 == 0 else psi_buf.read(2 * k - 1 - 2 * m2)
                u_buf.write(2 * k - 1, command(xc_mid, psi_d_mid))
        r = rec_of[k]
        if r >= 0:
            _record(recs, r, t_k, x, u_a, u_cmd, psi_d)
            rec_xc[r] = xc
        if k == n_steps:
            break
        xi_mid, xi_next = _xi_step(xi_at, xi_const, xi0, t_k, dt)
        i = 2 * k
        f1, fc1, _, _ = stage(i + 1, x + h * f0, xc + h * fc0, xi_mid)
        f2, fc2, _, _ = stage(i + 1, x + h * f1, xc + h * fc1, xi_mid)
        f3, fc3, u_end, psi_end = stage(i + 2, x + dt * f2, xc + dt * fc2, xi_next)
        u_end, psi_end = u_end.copy(), psi_end.copy()  # buffer views: keep the values
        x_prev, f_prev, xc_prev, fc_prev = x, f0, xc, fc0
        x = x + (dt / 6.0) * (f0 + 2.0 * (f1 + f2) + f3)
        xc = xc + (dt / 6.0) * (fc0 + 2.0 * (fc1 + fc2) + fc3)
