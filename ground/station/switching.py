"""Stepwise safe switching in the live station (thesis §6.5.2, Steps 7–16): a controller bank in
the ground node, operator trim requests from the bus, the supervisor's events to the outputs.

With ``wnc station run --bank BANK.json`` the ground node's controller is a
:class:`~ground.controller.switching.supervisor.SwitchingSupervisor` over every point of the
bank (the co-simulation's ``GroundNode(supervisor=...)``): it switches only at a tick where a
command cycle starts and only while the measured-signal link is complete, otherwise it defers.
An operator request ``{"trim": [vx, vz]}`` on ``wnc/<node>/command`` is planned from the
measured trim (planner over the bank's adjacency, intermediate trims in the overlaps) and
executed; a request outside every target area, with no chain of adjacent areas, or while a plan
is still running is *refused* (not queued: a queued request would be planned from a trim the
operator has not seen yet) with a ``refused`` event naming the reason, and nothing changes.

The waiting time of Step 14 is ``t_s = max(t_s,1, t_s,2)`` of the settling-time equation for the
bank's ``ε_s``, the largest over the bank's controllers (each leg waits long enough whichever
controller drives it).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ground.controller.switching.bank import Bank, BankError, load_bank, switching_settings
from ground.controller.switching.planner import PlanRefusedError, containing, trim_of
from ground.controller.switching.settling_time import settling_times
from ground.controller.switching.supervisor import SwitchingSupervisor
from ground.protocol.node_config import NodeConfig
from ground.station.inputs import StationInputs, check_match
from ground.station.port import StationError

__all__ = ["StationSwitching", "bank_wait_s", "load_bank_inputs"]

Array = NDArray[np.float64]

#: Supervisor event kinds and their station event names.
_KINDS = {
    "step": "switching_step",
    "switch": "controller_switch",
    "settled": "switching_settled",
    "deferred": "switch_deferred",
    "replan": "switching_replan",
    "arrived": "switching_done",
    "refused": "refused",
}


def _lags_s(shape: dict[str, Any]) -> list[float]:
    """``T_{v,1..5}`` of a stored lag shape ``h = z1 / Π(T s + 1)`` (roots of its denominator)."""
    den = np.asarray(shape["den"], dtype=float)
    return sorted(float(-1.0 / r.real) for r in np.roots(den))


def bank_wait_s(bank: Bank, eps_s: float) -> float:
    """Step 14's ``t_s`` for the bank: the largest over its controllers.

    Parameters
    ----------
    bank : Bank
        Controllers with stored lag shapes (``design["shapes"]``).
    eps_s : float
        ``ε_s`` in (0, 1).

    Returns
    -------
    float
        Waiting time, s.
    """
    waits = []
    for p in bank.points:
        cf = p.controller.cf
        lags = [_lags_s(s) for s in cf.design["shapes"]]
        waits.append(settling_times(lags, float(cf.tau1_s) + float(cf.tau2_s), eps_s).t_s)
    return max(waits)


def load_bank_inputs(
    cfg: NodeConfig, bank_path: str, y_start: ArrayLike | None
) -> tuple[StationInputs, Bank, Array]:
    """Load a bank file, check every controller against the node and pick the start controller.

    Parameters
    ----------
    cfg : NodeConfig
        The node description.
    bank_path : str
        ``--bank``.
    y_start : array_like or None
        ``--trim``: performance outputs the plant rests at when the run starts (m/s); default the
        first point's nominal trim.

    Returns
    -------
    (StationInputs, Bank, ndarray)
        Inputs of the start controller (its operating point is the ground node's), the bank and
        the start trim.

    Raises
    ------
    StationError
        One sentence: an unreadable or malformed bank, no target areas, another plant or tick,
        a controller that does not fit the node, a start trim outside every target area.
    """
    try:
        bank = load_bank(bank_path)
    except BankError as exc:
        raise StationError(f"--bank {exc}") from None
    if bank.plant != cfg.plant:
        raise StationError(
            f"--bank {bank_path} is for plant {bank.plant!r}, the node {cfg.plant!r}"
        )
    if not bank.has_areas():
        raise StationError(f"--bank {bank_path} has no target areas (wnc switching areas)")
    if abs(float(bank.settings["dt"]) - cfg.sub_s) > 1e-12:
        raise StationError(
            f"--bank {bank_path} ticks every {bank.settings['dt']} s, the node every {cfg.sub_s} s"
        )
    for p in bank.points:
        # realized at the node tick by the supervisor (bank dt checked above)
        check_match(cfg, p.controller.cf, f"{bank_path} point {p.name}", check_rate=False)
    y0 = bank.points[0].controller.y_bar if y_start is None else np.asarray(y_start, float)
    inside = containing(bank, y0)
    if not inside:
        raise StationError(f"--trim {y0.tolist()} m/s lies outside every target area of the bank")
    start = bank.points[inside[0]].controller
    inputs = StationInputs(
        cfg,
        start.cf,
        np.asarray(start.op.psi, dtype=float),
        np.asarray(start.op.u, dtype=float),
        int(np.asarray(start.cf.linear_model["C"]).shape[0]),
        start.name,
    )
    return inputs, bank, np.asarray(y0, dtype=float)


class StationSwitching:
    """The supervisor of one station and the translation of its events (module docstring).

    Parameters
    ----------
    bank : Bank
        With target areas, ticking at the node tick.
    inputs : StationInputs
        Of the start controller (:func:`load_bank_inputs`): the ground node's operating point.
    y_start : array_like, shape (2,)
        Trim the plant rests at when the run starts (m/s).
    eps_s : float, optional
        ``ε_s`` of the waiting time (default the bank's).
    t_wait_s : float, optional
        Waiting time of Step 14 instead of the settling-time equation's (tests).
    """

    def __init__(
        self,
        bank: Bank,
        inputs: StationInputs,
        y_start: ArrayLike,
        *,
        eps_s: float | None = None,
        t_wait_s: float | None = None,
    ) -> None:
        cfg = inputs.cfg
        eps = float(bank.settings["eps_s"]) if eps_s is None else float(eps_s)
        self.t_wait_s = bank_wait_s(bank, eps) if t_wait_s is None else float(t_wait_s)
        self.sup = SwitchingSupervisor(
            bank,
            cfg.sub_s,
            self.t_wait_s,
            y_start,
            psi_bar_node=inputs.psi_bar,
            u_bar_node=inputs.u_bar,
            start=inputs.name,
            bumpless_tau_s=float(switching_settings()["bumpless_tau"]),
        )
        self._cycle_s = cfg.downlink_cycle_s()  # command-link cycle (groups counted)
        self._seen = 0
        trim_of(y_start)  # the planner's imports (plant registry) now, not at a request

    @property
    def active(self) -> str:
        """Name of the controller in use."""
        return self.sup.active

    def cycle_of(self, t_s: float) -> int:
        """Command-link cycle number of a tick instant (cycles start at 0).

        Parameters
        ----------
        t_s : float
            Station time of a tick, s.

        Returns
        -------
        int
        """
        return round(t_s / self._cycle_s)

    def request(self, y_to: list[float], t_s: float) -> list[dict[str, Any]]:
        """An operator request: plan and start it, or refuse it.

        Parameters
        ----------
        y_to : list of float
            Requested ``(v_x, v_z)``, m/s (finite, checked on receipt).
        t_s : float
            Station time of the request.

        Returns
        -------
        list of dict
            Station events: ``plan`` (legs, intermediate trims, waiting time) or ``refused``.
        """
        if self.sup.busy:
            return [
                _event(
                    t_s,
                    "refused",
                    f"trim request {y_to} refused: a plan is still running",
                    {"to": list(y_to), "reason": "busy"},
                )
            ]
        try:
            p = self.sup.request(y_to, t_s)
        except PlanRefusedError as exc:
            self._seen = len(self.sup.events)  # the supervisor's own refused event, said here
            return [
                _event(
                    t_s,
                    "refused",
                    f"trim request {y_to} refused: {exc}",
                    {"to": list(y_to), "reason": str(exc)},
                )
            ]
        legs = p.to_json()["legs"]
        text = " -> ".join(f"{leg['controller']}:{leg['to']['vx_m_s']:.4g},"
                           f"{leg['to']['vz_m_s']:.4g}" for leg in legs)  # fmt: skip
        return [
            _event(
                t_s,
                "plan",
                f"trim request {y_to}: {len(legs)} leg(s) {text}, wait {self.t_wait_s:.3f} s each",
                {"plan": p.to_json(), "wait_s": self.t_wait_s},
            )
        ]

    def new_events(self) -> list[dict[str, Any]]:
        """The supervisor's events since the last call, as station events."""
        evs = self.sup.events[self._seen :]
        self._seen = len(self.sup.events)
        return [self._station_event(e) for e in evs]

    def _station_event(self, e: Any) -> dict[str, Any]:
        d = dict(e.detail)
        cycle = self.cycle_of(e.t_s)
        kind = _KINDS.get(e.kind, e.kind)
        if e.kind == "step":
            d["wait_s"] = self.t_wait_s
            msg = (f"step {d['from']} -> {d['to']} m/s with {d['controller']} at cycle {cycle}, "
                   f"settle wait {self.t_wait_s:.3f} s")  # fmt: skip
        elif e.kind == "switch":
            msg = f"controller {d['from']} -> {d['to']} at cycle {cycle}"
        elif e.kind == "deferred":
            msg = f"{d['action']} deferred at cycle {cycle}: the link is incomplete"
        elif e.kind in ("settled", "arrived", "replan"):
            msg = f"{e.kind}: measured trim {[round(v, 4) for v in d['rho_star']]} m/s"
        else:
            msg = f"{e.kind}: {d}"
        d["cycle"] = cycle
        d.setdefault("controller", self.sup.active)
        return _event(e.t_s, kind, msg, d)


def _event(t_s: float, kind: str, message: str, detail: dict[str, Any]) -> dict[str, Any]:
    return {"t_s": round(float(t_s), 6), "event": kind, "message": message, **detail}
