"""The switching supervisor of thesis §6.5.2, Steps 12–16, as the ground node's controller.

It holds one realized controller per nominal point of a bank and runs them all every tick:
the active one drives the plant, the others run in *shadow* with their own command for the
current target, so each precompensator is at its steady state when it takes over (the
precompensator's state depends on the command alone). Per leg ``λ`` of a plan it

* (Step 13) applies the step ``ρ_{λ−1} → ρ_λ`` with ``C(χ̄_{k_{λ−1}})`` (command 6.23),
* (Step 14) waits ``t_s = max(t_s,1, t_s,2)`` of the settling-time equation,
* (Step 15) reads ``ρ*_λ`` from the reconstructed measurements; if it lies in
  ``T(χ̄_{k_{λ−1}}) ∩ T(χ̄_{k_λ})`` it switches (Step 16), otherwise it re-plans from ``ρ*_λ``.

**Safe switching.** A switch (and the step of a new leg) happens only at a tick where a cycle of
the command link starts (the transmitter samples the command there, so one cycle never mixes two
controllers), and only when the link is complete: the last released measured vector was
complete and the reconstruction not stale. Otherwise the switch is *deferred* to the next cycle
start where both hold (an event records each deferral).

**Bumpless transfer** (the thesis is silent): at the switch instant the jump ``d = u_old − u_new``
of the two controllers' commands is computed and ``d·exp(−(t − t_sw)/τ_b)`` is added to the new
command, so the command is continuous at the switch and the offset fades with ``τ_b``
(``bumpless_tau`` of ``design_data/switching.toml``). Shadow running keeps ``d`` to the static
mismatch of the two linear designs at ``ρ*_λ``.

**Station API.** :meth:`SwitchingSupervisor.request` plans (Steps 7–11) from the current
measured trim to a requested one and executes the plan; a trim outside every target area is
refused with the reason (:class:`~ground.controller.switching.planner.PlanRefusedError`, and a
``refused`` event). :meth:`SwitchingSupervisor.execute` runs a given plan (the single-step
comparison of §6.5.3.2 uses it with one controller). The ground node calls
:meth:`SwitchingSupervisor.observe` before every :meth:`SwitchingSupervisor.step`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ground.controller.switching.bank import Bank
from ground.controller.switching.planner import (
    Plan,
    PlanRefusedError,
    Trim,
    containing,
    plan,
)
from ground.controller.switching.transition import PRE_ROLL_S

__all__ = ["Event", "SwitchingSupervisor"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Event:
    """One supervisor event.

    Attributes
    ----------
    t_s : float
        Timeline instant.
    kind : str
        ``"step"`` (a leg starts), ``"switch"``, ``"settled"`` (``ρ*_λ`` read), ``"deferred"``,
        ``"replan"``, ``"arrived"``, ``"refused"``.
    detail : dict
        Controller names, trims (m/s), reasons.
    """

    t_s: float
    kind: str
    detail: dict[str, Any] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        """``{"t_s", "kind", **detail}``."""
        return {"t_s": self.t_s, "kind": self.kind, **self.detail}


class SwitchingSupervisor:
    """Steps 12–16 on a bank (see the module docstring).

    Parameters
    ----------
    bank : Bank
        Nominal points, controllers and target areas.
    dt_s : float
        Controller tick (the node tick ``T_s / r_p``).
    t_wait_s : float
        ``t_s`` of Step 14 (:func:`~ground.controller.switching.settling_time.settling_times`).
    y_start : array_like, shape (2,)
        Performance outputs of the trim the loop rests at when the run starts (m/s).
    start : str, optional
        Name of the controller active at the start (default: the first area holding
        ``y_start``, else the first point).
    psi_bar_node, u_bar_node : array_like
        The ground node's operating point (it passes ``ψ − ψ̄_node`` and adds ``ū_node``).
    bumpless_tau_s : float
        ``τ_b`` of the bumpless transfer (s, > 0).
    delayless : bool
        Run the precompensators with every delay set to 0 (the delayless-design comparison).
    """

    def __init__(
        self,
        bank: Bank,
        dt_s: float,
        t_wait_s: float,
        y_start: ArrayLike,
        *,
        psi_bar_node: ArrayLike,
        u_bar_node: ArrayLike,
        start: str | None = None,
        bumpless_tau_s: float = 1.0,
        delayless: bool = False,
    ) -> None:
        if not (dt_s > 0 and t_wait_s > 0 and bumpless_tau_s > 0):
            raise ValueError("dt_s, t_wait_s and bumpless_tau_s must be > 0")
        self.bank = bank
        self.dt_s = float(dt_s)
        self.t_wait_s = float(t_wait_s)
        self.tau_b_s = float(bumpless_tau_s)
        self._names = [p.name for p in bank.points]
        self._ctrl = {p.name: p.controller for p in bank.points}
        self._rt = {p.name: p.controller.runtime(dt_s, delayless) for p in bank.points}
        self._psi_node = np.asarray(psi_bar_node, dtype=float).copy()
        self._u_node = np.asarray(u_bar_node, dtype=float).copy()
        y0 = np.asarray(y_start, dtype=float).copy()
        if start is None:
            inside = containing(bank, y0) if bank.has_areas() else []
            start = self._names[inside[0] if inside else 0]
        if start not in self._ctrl:
            raise ValueError(f"no controller named {start!r} in the bank")
        self.active = start
        self._target = y0  # current command target (performance outputs)
        self._y_meas = y0.copy()
        self._plan: Plan | None = None
        self._leg = 0
        self._t_leg: float | None = None  # start of the current leg
        self._pending_start: float | None = None  # a plan waiting for its first cycle start
        self._bump = np.zeros_like(self._u_node)
        self._t_bump = 0.0
        self._t = 0.0
        self._cycle_start = False
        self._link_ok = False
        self.events: list[Event] = []
        self.switch_times: list[float] = []
        zero = np.zeros(self._psi_node.size)
        for name, rt in self._rt.items():  # precompensators at rest under their command
            w = self._omega(name)
            for _ in range(round(PRE_ROLL_S / dt_s)):
                rt.step(zero, w)

    # --- station API ------------------------------------------------------------------------
    def request(self, y_to: ArrayLike, t_s: float | None = None) -> Plan:
        """Plan (Steps 7–11) from the current measured trim to ``y_to`` and execute it.

        Parameters
        ----------
        y_to : array_like, shape (2,)
            Requested ``(v_x, v_z)`` in m/s.
        t_s : float, optional
            Earliest start (timeline s; default now).

        Returns
        -------
        Plan

        Raises
        ------
        PlanRefusedError
            With the reason; a ``refused`` event is recorded and nothing changes.
        """
        t = self._t if t_s is None else float(t_s)
        try:
            p = plan(self.bank, self._y_meas, y_to)
        except PlanRefusedError as exc:
            detail = {"to": [float(v) for v in np.asarray(y_to)], "reason": str(exc)}
            self.events.append(Event(t, "refused", detail))
            raise
        self.execute(p, t)
        return p

    def execute(self, p: Plan, t_s: float | None = None) -> None:
        """Run plan ``p`` from its first leg (at the first cycle start at or after ``t_s``).

        Parameters
        ----------
        p : Plan
            Legs whose controllers are in the bank.
        t_s : float, optional
            Earliest start (timeline s; default now).
        """
        for name in p.points:
            if name not in self._ctrl:
                raise ValueError(f"plan uses {name!r}, which is not in the bank")
        self._plan = p
        self._leg = 0
        self._t_leg = None
        self._pending_start = self._t if t_s is None else float(t_s)

    @property
    def bump(self) -> Array:
        """Command jump ``d = u_old − u_new`` of the last switch (V; zeros before one)."""
        return self._bump.copy()

    @property
    def busy(self) -> bool:
        """A plan is being executed."""
        return self._plan is not None

    # --- ground-node hooks ------------------------------------------------------------------
    def observe(self, t_s: float, cycle_start: bool, link_complete: bool) -> None:
        """What the ground node knows at this tick, before :meth:`step`.

        Parameters
        ----------
        t_s : float
            Tick instant (timeline s).
        cycle_start : bool
            A cycle of the command link starts at this tick.
        link_complete : bool
            The last released measured vector was complete and the reconstruction is fresh.
        """
        self._t = float(t_s)
        self._cycle_start = bool(cycle_start)
        self._link_ok = bool(link_complete)

    def step(self, psi_dev: Array, omega: Array) -> Array:
        """One tick: the command deviation from the node's ``ū`` (the node's controller API).

        Parameters
        ----------
        psi_dev : ndarray
            ``ψ_r − ψ̄_node`` from the ground node.
        omega : ndarray
            The node's external command; added to the active controller's command (normally 0,
            the supervisor makes its own).

        Returns
        -------
        ndarray
            ``u − ū_node``.
        """
        psi = psi_dev + self._psi_node
        if self._link_ok:
            self._y_meas = np.asarray(self._ctrl[self.active].lm.C @ psi, dtype=float)
        before = self.active
        self._advance(self._t)
        outs = {}
        for name, rt in self._rt.items():
            c = self._ctrl[name]
            w = self._omega(name) + (omega if name == self.active else 0.0)
            outs[name] = c.op.u + rt.step(psi - c.op.psi, w)
        if self.active != before:
            # Bumpless: the command of this tick is the old controller's (with its fading bump);
            # the difference to the new one fades from here on.
            old = outs[before] + self._bump * math.exp(-(self._t - self._t_bump) / self.tau_b_s)
            self._bump = old - outs[self.active]
            self._t_bump = self._t
        u = outs[self.active] + self._bump * math.exp(-(self._t - self._t_bump) / self.tau_b_s)
        return u - self._u_node

    # --- internals --------------------------------------------------------------------------
    def _omega(self, name: str) -> Array:
        return np.asarray(self._target - self._ctrl[name].y_bar, dtype=float)

    def _safe_now(self, t: float, what: str, detail: dict[str, Any]) -> bool:
        if self._cycle_start and self._link_ok:
            return True
        if self._cycle_start:  # a boundary, but the link is incomplete: defer
            self.events.append(Event(t, "deferred", {"action": what, **detail}))
        return False

    def _start_leg(self, t: float) -> None:
        assert self._plan is not None
        name, a, b = self._plan.legs()[self._leg]
        if name != self.active:
            self._switch(t, name)
        self._target = np.asarray(b.y, dtype=float)
        self._t_leg = t
        self.events.append(
            Event(t, "step", {"controller": name, "from": list(a.y), "to": list(b.y)})
        )

    def _switch(self, t: float, name: str) -> None:
        self.events.append(Event(t, "switch", {"from": self.active, "to": name}))
        self.switch_times.append(t)
        self.active = name

    def _advance(self, t: float) -> None:
        if self._plan is None:
            return
        if self._pending_start is not None:
            if t + 1e-12 >= self._pending_start and self._safe_now(t, "start", {}):
                self._pending_start = None
                self._start_leg(t)
            return
        assert self._t_leg is not None
        if t - self._t_leg + 1e-12 < self.t_wait_s:
            return
        legs = self._plan.legs()
        rho_star = self._y_meas.tolist()
        if self._leg + 1 >= len(legs):
            self.events.append(Event(t, "arrived", {"rho_star": rho_star}))
            self._plan = None
            return
        cur, nxt = legs[self._leg][0], legs[self._leg + 1][0]
        inside = containing(self.bank, self._y_meas)
        idx = {n: i for i, n in enumerate(self._names)}
        if not (idx[cur] in inside and idx[nxt] in inside):  # Step 15: left the overlap
            final = legs[-1][2].y
            self.events.append(Event(t, "replan", {"rho_star": rho_star}))
            try:
                self.request(final, t)
            except PlanRefusedError:
                self._plan = None
            return
        if not self._safe_now(t, "switch", {"from": cur, "to": nxt}):
            return
        # Step 16: ρ_λ = ρ*_λ, next leg from the measured trim.
        self._leg += 1
        p = self._plan
        trims = list(p.trims)
        trims[self._leg] = Trim(tuple(rho_star), trims[self._leg].u)
        self._plan = Plan(p.points, trims)
        self.events.append(Event(t, "settled", {"rho_star": rho_star, "controller": cur}))
        self._start_leg(t)
