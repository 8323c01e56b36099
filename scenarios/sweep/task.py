"""One point of a sweep: the ``wnc sim`` call, its metrics flattened to numbers.

This is what a Dask worker runs. The scenario is looked up by name in the worker's own registry
(the worker imports :mod:`scenarios`), so nothing but names and numbers crosses the network. The
designed loops are cached per process (``functools.lru_cache`` in
:mod:`scenarios.controllers`): a worker designs a loop once for every distinct node
description and reuses it for all its points.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

__all__ = ["TIMING_KEYS", "flatten_metrics", "run_point"]

#: Metrics that measure the host, not the loop (wall-clock time): left out of the store, so that
#: two runs of the same sweep give the same store.
TIMING_KEYS = ("run.wall_s", "run.real_time_factor", "run.timing_s")


def _walk(prefix: str, value: Any, out: dict[str, float]) -> None:
    if any(prefix == k or prefix.startswith(k + ".") for k in TIMING_KEYS):
        return
    if isinstance(value, bool):
        out[prefix] = 1.0 if value else 0.0
    elif isinstance(value, int | float):
        out[prefix] = float(value)
    elif value is None:
        out[prefix] = math.nan
    elif isinstance(value, Mapping):
        for k, v in value.items():
            _walk(f"{prefix}.{k}" if prefix else str(k), v, out)
    elif isinstance(value, list | tuple):
        for i, v in enumerate(value):
            _walk(f"{prefix}.{i}", v, out)
    # strings (names, thesis references) are not metrics


def flatten_metrics(metrics: Mapping[str, Any]) -> dict[str, float]:
    """The numeric leaves of a scenario's metrics as ``{"a.b.0": value}`` (host timing left out).

    Parameters
    ----------
    metrics : mapping
        ``ScenarioResult.metrics`` (nested dicts and lists of numbers, strings, ``None``).

    Returns
    -------
    dict
        Dotted key -> float (bools as 0/1, ``None`` as NaN); strings are dropped.

    Examples
    --------
    >>> flatten_metrics({"eps": 1.5, "range": [0, 2], "run": {"wall_s": 3.0, "n": 4}})
    {'eps': 1.5, 'range.0': 0.0, 'range.1': 2.0, 'run.n': 4.0}
    """
    out: dict[str, float] = {}
    _walk("", metrics, out)
    return out


def run_point(scenario_name: str, assignment: Mapping[str, float]) -> dict[str, float]:
    """Run one point of a sweep exactly as ``wnc sim`` runs it (no files written).

    Parameters
    ----------
    scenario_name : str
        Registered scenario.
    assignment : mapping
        ``{parameter: value}`` of the point (fixed settings included), checked by
        :func:`scenarios.sweep.params.check_values`.

    Returns
    -------
    dict
        :func:`flatten_metrics` of the run's metrics.
    """
    from scenarios import ScenarioOptions, get_scenario
    from scenarios.sweep.params import point_call

    scenario = get_scenario(scenario_name)
    options, extra = point_call(scenario, assignment)
    result = scenario(Path("out") / scenario_name, ScenarioOptions(**options), **extra)
    return flatten_metrics(result.metrics)
