"""Steps 7–11 of the stepwise safe switching (thesis §6.5.2): from the start trim ``ρ_s`` to the
final trim ``ρ_f`` through a shortest chain of adjacent nominal points, with an intermediate trim
in each overlap of consecutive target areas.

Step 9 picks, among the areas holding ``ρ_s`` and ``ρ_f``, the pair with the fewest switches
(ties: the nearest centres in ``J_T``); Step 10 is a breadth-first shortest path on the adjacency
graph (:func:`scipy.sparse.csgraph.shortest_path`, unit weights); Step 11 takes
:func:`~ground.controller.switching.areas.overlap_point` in each overlap. A trim outside every
target area, or two areas in different components of the web, is refused with the reason.
"""

from __future__ import annotations

import functools
import itertools
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ground.controller.switching.areas import adjacency, adjacency_graph, j_t, overlap_point
from ground.controller.switching.bank import Bank

__all__ = ["Plan", "PlanRefusedError", "Trim", "containing", "plan", "trim_of"]

Array = NDArray[np.float64]

#: Slack on the boundary of a target area (m/s): a trim on the boundary counts as inside.
_ON_BOUNDARY = 1e-9


class PlanRefusedError(ValueError):
    """No safe plan exists; the message is the reason (one sentence)."""


@dataclass(frozen=True)
class Trim:
    """A trim ``ρ = (ū_1, ū_2, ȳ_1, ȳ_2)`` given by its performance outputs.

    Attributes
    ----------
    y : tuple of float
        ``(v_x, v_z)`` in m/s.
    u : tuple of float
        Trim inputs (V) from the §6.2 formulas.
    """

    y: tuple[float, ...]
    u: tuple[float, ...]

    def to_json(self) -> dict[str, Any]:
        """``{"vx_m_s", "vz_m_s", "rho"}`` (``rho`` the 4-vector)."""
        return {"vx_m_s": self.y[0], "vz_m_s": self.y[1], "rho": [*self.u, *self.y]}


@functools.cache
def _quadrotor() -> Any:
    """The quadrotor model, loaded once: parsing its data file at every trim made a plan of
    three trims cost 6.8 ms of CPU (1.3 ms without), more than the live station's 5 ms tick
    between whose ticks a request is planned."""
    from plants.registry import get_plant

    return get_plant("quadrotor")


def trim_of(y: ArrayLike) -> Trim:
    """The quadrotor trim with performance outputs ``y`` (inputs from the §6.2 formulas).

    Parameters
    ----------
    y : array_like, shape (2,)
        ``(v_x, v_z)`` in m/s.

    Returns
    -------
    Trim
    """
    v = np.asarray(y, dtype=float)
    op = _quadrotor().trim(vx_m_s=float(v[0]), vz_m_s=float(v[1]))
    return Trim(tuple(float(a) for a in v), tuple(float(a) for a in op.u))


@dataclass(frozen=True)
class Plan:
    """A safe sequence (Steps 10–11).

    Attributes
    ----------
    points : list of str
        ``χ̄_{k_0} … χ̄_{k_σ}`` by name.
    trims : list of Trim
        ``ρ_0 = ρ_s, ρ_1, …, ρ_σ = ρ_f``; leg ``λ`` goes ``ρ_{λ−1} → ρ_λ`` under
        ``C(χ̄_{k_{λ−1}})``.
    """

    points: list[str]
    trims: list[Trim]

    def legs(self) -> list[tuple[str, Trim, Trim]]:
        """``(controller, from, to)`` per leg (Step 13)."""
        return [(self.points[i], self.trims[i], self.trims[i + 1]) for i in range(len(self.points))]

    def to_json(self) -> dict[str, Any]:
        """Plain-JSON form."""
        return {
            "points": self.points,
            "trims": [t.to_json() for t in self.trims],
            "legs": [
                {"controller": c, "from": a.to_json(), "to": b.to_json()} for c, a, b in self.legs()
            ],
        }


def containing(bank: Bank, y: ArrayLike) -> list[int]:
    """Indices of the target areas that hold the trim with outputs ``y`` (eq. 6.28).

    Parameters
    ----------
    bank : Bank
        With areas.
    y : array_like, shape (2,)
        ``[0 I] ρ`` (m/s).

    Returns
    -------
    list of int
    """
    mu = float(bank.settings["mu"])
    return [
        j
        for j, p in enumerate(bank.points)
        if float(j_t(y, p.controller.y_bar, mu)) <= p.gamma_star + _ON_BOUNDARY
    ]


def plan(bank: Bank, y_from: ArrayLike, y_to: ArrayLike) -> Plan:
    """Steps 7–11: a shortest safe sequence from ``ρ_s`` to ``ρ_f``.

    Parameters
    ----------
    bank : Bank
        With target areas.
    y_from, y_to : array_like, shape (2,)
        ``[0 I] ρ_s`` and ``[0 I] ρ_f`` (m/s).

    Returns
    -------
    Plan

    Raises
    ------
    PlanRefusedError
        If a trim lies outside every target area or no chain of adjacent areas joins them.
    """
    from scipy.sparse.csgraph import shortest_path

    if not bank.has_areas():
        raise PlanRefusedError("the bank has no target areas (run wnc switching areas --compute)")
    ys = np.asarray(y_from, dtype=float)
    yf = np.asarray(y_to, dtype=float)
    src, dst = containing(bank, ys), containing(bank, yf)
    if not src:
        raise PlanRefusedError(f"the start trim {ys.tolist()} m/s lies outside every target area")
    if not dst:
        raise PlanRefusedError(f"the final trim {yf.tolist()} m/s lies outside every target area")
    mu = float(bank.settings["mu"])
    centres = bank.centres
    gammas = [p.gamma_star for p in bank.points]
    graph = adjacency_graph(adjacency(centres, gammas, mu))
    dist, pred = shortest_path(graph, directed=False, unweighted=True, return_predecessors=True)
    best: tuple[float, float, int, int] | None = None
    for a in src:
        for b in dst:
            if np.isfinite(dist[a, b]):
                key = (float(dist[a, b]), float(j_t(centres[b], centres[a], mu)), a, b)
                best = key if best is None or key < best else best
    if best is None:
        raise PlanRefusedError("no chain of adjacent target areas joins the two trims")
    _, _, a, b = best
    chain = [b]
    while chain[-1] != a:
        chain.append(int(pred[a, chain[-1]]))
    chain.reverse()
    trims = [trim_of(ys)]
    for j, k in itertools.pairwise(chain):
        trims.append(trim_of(overlap_point(centres[j], centres[k], gammas[j], gammas[k], mu)))
    trims.append(trim_of(yf))
    return Plan([bank.points[j].name for j in chain], trims)
