"""The contracting random search of thesis §4.3.3 / §6.3.2 (steps 0–15), generic and seeded.

Given a vectorized cost ``cost(candidates: (n, d)) -> (n,)`` that returns ``+inf`` for an
infeasible candidate (e.g. unstable somewhere on ``[0, τ_max]``), the search samples uniformly
in a box ``center ± half_width`` (Step 1), keeps feasible samples only (Step 7, "if not, repeat
Step 7"), records the best of each loop of ``n_loop`` feasible samples (Step 11), and after
``n_rep`` loops recentres the box between the best and the worst of the ``n_rep`` loop minima
(Steps 12–13). It stops when

* a sample has cost ``< e_max`` (Step 9 → Step 15, ``stop_reason = "early_stop"``),
* the box has converged (Step 14, ``"converged"``),
* ``n_total`` feasible samples have been drawn (Step 5, ``"budget"``), or
* ``max_draws`` raw samples (feasible or not) have been evaluated without filling the loops —
  a guard the thesis does not have (its Step 7 can loop forever), ``"draw_budget"``, or
* ``max_time_s`` of wall-clock time have passed (another guard, for benchmarks),
  ``"time_budget"``.

The two chapters differ in Steps 13–14; both are available:

================  ==============================  ==================================
setting           §4.3.3 (robot)                  §6.3.2 (quadrotor)
================  ==============================  ==================================
``width_factor``  0.5: ``w = |x_min − x_max|/2``  1.0: ``w = |x_min − x_max|``
``convergence``   ``"absolute"``: all ``w ≤ λ``   ``"relative"``: all ``w ≤ λ|c|``
================  ==============================  ==================================

(§5.3.2 prints the §4.3.3 rules.) Candidates are evaluated in batches of ``batch_size`` to use
the vectorized cost; samples are consumed in draw order, so the result equals that of the
one-at-a-time algorithm with the same random stream, except that up to one batch per box is
evaluated and not used (counted in ``n_evaluations``).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["SearchReport", "contracting_random_search"]

Array = NDArray[np.float64]
Cost = Callable[[Array], Array]


@dataclass
class SearchReport:
    """What the search returns.

    Attributes
    ----------
    x : ndarray, shape (d,)
        Step 15's choice: the early-stop sample, else the last Step-12 minimiser (else, if the
        budget ran out before the first Step 12, the best sample seen).
    cost : float
        Its cost.
    stop_reason : {"early_stop", "converged", "budget", "draw_budget", "time_budget"}
    best_x, best_cost :
        Best feasible sample seen overall (can differ from ``x`` because the box moves).
    n_accepted : int
        Feasible samples used (the thesis's ``i_max``).
    n_evaluations : int
        Rows passed to ``cost`` (feasible or not, used or not).
    n_infeasible : int
        Rows for which ``cost`` returned ``inf`` / NaN.
    n_iterations : int
        Completed box updates (Step 13).
    elapsed_s : float
        Wall-clock time of the search.
    history : list of dict
        Per box update: ``iteration``, ``J_min``, ``J_max`` and their parameters ``x_min``,
        ``x_max`` (Step 12), the new ``center`` and ``half_width`` (Step 13).
    names : tuple of str
        Parameter names (for reports).
    """

    x: Array
    cost: float
    stop_reason: str
    best_x: Array
    best_cost: float
    n_accepted: int
    n_evaluations: int
    n_infeasible: int
    n_iterations: int
    elapsed_s: float
    history: list[dict[str, Any]] = field(default_factory=list)
    names: tuple[str, ...] = ()

    def to_json(self) -> dict[str, Any]:
        """Plain-JSON form (arrays as lists)."""
        return {
            "x": self.x.tolist(),
            "cost": self.cost,
            "names": list(self.names),
            "stop_reason": self.stop_reason,
            "best_x": self.best_x.tolist(),
            "best_cost": self.best_cost,
            "n_accepted": self.n_accepted,
            "n_evaluations": self.n_evaluations,
            "n_infeasible": self.n_infeasible,
            "n_iterations": self.n_iterations,
            "elapsed_s": self.elapsed_s,
            "evaluations_per_s": self.n_evaluations / self.elapsed_s if self.elapsed_s else None,
            "history": [
                {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in h.items()}
                for h in self.history
            ],
        }


class _StopSearchError(Exception):
    def __init__(self, reason: str) -> None:
        self.reason = reason


class _Sampler:
    """Feasible samples from the current box, drawn in batches and consumed in order."""

    def __init__(
        self,
        cost: Cost,
        rng: np.random.Generator,
        batch_size: int,
        max_draws: int,
        deadline: float = np.inf,
    ) -> None:
        self.cost, self.rng, self.batch_size, self.max_draws = cost, rng, batch_size, max_draws
        self.deadline = deadline
        self.n_evaluations = 0
        self.n_infeasible = 0
        self.best_x: Array | None = None
        self.best_cost = float("inf")
        self._xs: list[Array] = []
        self._js: list[float] = []
        #: Called after each evaluated batch (progress of a search whose samples are rare).
        self.on_batch: Callable[[], None] | None = None

    def reset(self) -> None:
        self._xs, self._js = [], []

    def next(self, center: Array, half_width: Array) -> tuple[Array, float]:
        while not self._xs:
            if self.n_evaluations >= self.max_draws:
                raise _StopSearchError("draw_budget")
            if time.perf_counter() > self.deadline:
                raise _StopSearchError("time_budget")
            u = self.rng.uniform(-1.0, 1.0, size=(self.batch_size, center.size))
            cand = center + u * half_width
            J = np.asarray(self.cost(cand), dtype=float)
            if J.shape != (self.batch_size,):
                raise ValueError(f"cost returned shape {J.shape}, expected ({self.batch_size},)")
            self.n_evaluations += self.batch_size
            ok = np.isfinite(J)
            self.n_infeasible += int((~ok).sum())
            if ok.any():
                k = int(np.argmin(np.where(ok, J, np.inf)))
                if J[k] < self.best_cost:
                    self.best_cost, self.best_x = float(J[k]), cand[k].copy()
            self._xs = list(cand[ok])
            self._js = list(J[ok])
            if self.on_batch is not None:
                self.on_batch()
        return self._xs.pop(0), float(self._js.pop(0))


def contracting_random_search(
    cost: Cost,
    center: ArrayLike,
    half_width: ArrayLike,
    *,
    n_loop: int = 30,
    n_rep: int = 20,
    n_total: int = 3_000_000,
    threshold: float = 0.01,
    e_max: float = -np.inf,
    width_factor: float = 1.0,
    convergence: Literal["relative", "absolute"] = "relative",
    rng: np.random.Generator | int | None = None,
    batch_size: int = 256,
    max_draws: int | None = None,
    max_time_s: float | None = None,
    progress: bool | Callable[[int, int, float], None] = True,
    names: Sequence[str] = (),
) -> SearchReport:
    """Run the metaheuristic of §4.3.3 / §6.3.2.

    Parameters
    ----------
    cost : callable
        ``cost(x)`` with ``x`` of shape ``(n, d)`` returns ``(n,)`` costs, ``inf`` if infeasible.
    center, half_width : array_like, shape (d,)
        Initial box (initial data 1: ``(k)_c`` and ``(k)_w``).
    n_loop, n_rep, n_total : int
        Iteration parameters of the thesis (initial data 3).
    threshold : float
        Convergence threshold λ (initial data 4).
    e_max : float
        Early-stop threshold ``e_max`` / ``e_{d,max}`` (Step 9); ``-inf`` disables it.
    width_factor : float
        Step 13: ``w = width_factor · |x_min − x_max|`` (1.0 in §6.3.2, 0.5 in §4.3.3).
    convergence : {"relative", "absolute"}
        Step 14 test: ``w ≤ λ|c|`` for all parameters (§6.3.2) or ``w ≤ λ`` (§4.3.3).
    rng : numpy.random.Generator or int, optional
        Random stream or seed (default: seed 0, so runs are reproducible).
    batch_size : int
        Candidates per call of ``cost``.
    max_draws : int, optional
        Cap on evaluated rows; default ``100 · n_total``.
    max_time_s : float, optional
        Wall-clock cap (checked before each batch); default none.
    progress : bool or callable
        ``True``: a rich progress bar on stderr; a callable: called as
        ``progress(accepted, n_total, best_cost)`` after every evaluated batch, for a caller
        that reports progress its own way (``wnc design --search``); ``False``: nothing.
    names : sequence of str
        Parameter names, for the report.

    Returns
    -------
    SearchReport

    Examples
    --------
    >>> import numpy as np
    >>> sphere = lambda x: ((x - 0.3) ** 2).sum(axis=1)
    >>> r = contracting_random_search(sphere, [0, 0], [1, 1], n_loop=10, n_rep=5,
    ...                               threshold=1e-3, convergence="absolute",
    ...                               width_factor=0.5, rng=1, progress=False)
    >>> r.stop_reason, bool(r.cost < 0.05 < sphere(np.zeros((1, 2)))[0])
    ('converged', True)
    """
    center = np.asarray(center, dtype=float).copy()
    half_width = np.asarray(half_width, dtype=float).copy()
    if center.shape != half_width.shape or center.ndim != 1:
        raise ValueError("center and half_width must be 1-D of equal length")
    if convergence not in ("relative", "absolute"):
        raise ValueError(f"unknown convergence rule {convergence!r}")
    if not isinstance(rng, np.random.Generator):
        rng = np.random.default_rng(0 if rng is None else rng)
    t0 = time.perf_counter()
    deadline = t0 + max_time_s if max_time_s is not None else np.inf
    sampler = _Sampler(cost, rng, batch_size, max_draws or 100 * n_total, deadline)
    history: list[dict[str, Any]] = []
    i_max = 0
    early: tuple[Array, float] | None = None
    step12: tuple[Array, float] | None = None
    stop_reason = ""

    report = progress if callable(progress) else None
    if report is not None:
        sampler.on_batch = lambda: report(i_max, n_total, sampler.best_cost)
    bar, task = _progress(progress is True, n_total)
    try:
        while True:  # Step 2
            rep_best: list[tuple[float, Array]] = []
            for _i1 in range(n_rep):  # Step 3
                loop_best: tuple[float, Array] | None = None
                for _i2 in range(n_loop):  # Steps 4–6, 10
                    i_max += 1  # Step 5
                    if i_max > n_total:
                        raise _StopSearchError("budget")
                    x, J = sampler.next(center, half_width)  # Step 7–8
                    if J < e_max:  # Step 9
                        early = (x, J)
                        raise _StopSearchError("early_stop")
                    if loop_best is None or J < loop_best[0]:
                        loop_best = (J, x)
                assert loop_best is not None
                rep_best.append(loop_best)  # Step 11
                if bar is not None:
                    bar.update(task, completed=i_max, best=sampler.best_cost)
            # Step 12
            J_min, x_min = min(rep_best, key=lambda t: t[0])
            J_max, x_max = max(rep_best, key=lambda t: t[0])
            step12 = (x_min, J_min)
            # Step 13
            center = 0.5 * (x_min + x_max)
            half_width = width_factor * np.abs(x_min - x_max)
            sampler.reset()
            history.append(
                {
                    "iteration": len(history) + 1,
                    "J_min": J_min,
                    "J_max": J_max,
                    "x_min": x_min.copy(),
                    "x_max": x_max.copy(),
                    "center": center.copy(),
                    "half_width": half_width.copy(),
                }
            )
            # Step 14
            limit = threshold * np.abs(center) if convergence == "relative" else threshold
            if np.all(half_width <= limit):
                raise _StopSearchError("converged")
    except _StopSearchError as stop:
        stop_reason = stop.reason
    finally:
        if bar is not None:
            bar.stop()
    # Step 15
    if early is not None:
        x_final, J_final = early
    elif step12 is not None:
        x_final, J_final = step12
    elif sampler.best_x is not None:
        x_final, J_final = sampler.best_x, sampler.best_cost
    else:
        x_final, J_final = np.full(center.shape, np.nan), float("inf")
    best_x = sampler.best_x if sampler.best_x is not None else x_final
    return SearchReport(
        x=np.asarray(x_final, dtype=float),
        cost=float(J_final),
        stop_reason=stop_reason,
        best_x=np.asarray(best_x, dtype=float),
        best_cost=float(min(sampler.best_cost, J_final)),
        n_accepted=min(i_max, n_total) if stop_reason == "budget" else i_max,
        n_evaluations=sampler.n_evaluations,
        n_infeasible=sampler.n_infeasible,
        n_iterations=len(history),
        elapsed_s=time.perf_counter() - t0,
        history=history,
        names=tuple(names),
    )


def _progress(enabled: bool, total: int) -> tuple[Any, Any]:
    if not enabled:
        return None, None
    from rich.console import Console
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    bar = Progress(
        TextColumn("metaheuristic"),
        BarColumn(),
        TextColumn("{task.completed}/{task.total} samples  best J = {task.fields[best]:.6g}"),
        TimeElapsedColumn(),
        transient=True,
        console=Console(stderr=True),
    )
    task = bar.add_task("search", total=total, best=float("inf"))
    bar.start()
    return bar, task
