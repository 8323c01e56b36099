"""The result store of a sweep: a zarr group that xarray opens as a Dataset, and a journal.

``DIR/sweep.zarr`` holds one float64 variable per numeric metric (dotted names of
:func:`scenarios.sweep.task.flatten_metrics`; ``metric.seed`` for one named like an axis), with the
swept parameters as dimensions and coordinates, and an ``int8`` variable ``done``.
``DIR/points.jsonl`` is the journal: one line per finished point with its values, appended and
flushed to disk (``fsync``) as the point arrives. A point is finished if and only if its line is
complete in the journal, so a sweep killed at any instant resumes without redoing a finished point
and without trusting a half-written one.

The journal is the record; the zarr group is its labelled array form, rewritten from it (one
chunk per variable: a write per variable, not per variable and point) when :meth:`SweepStore.flush`
is called: by :meth:`SweepStore.write` unless told not to, and by the runner every
:data:`FLUSH_S` or more (:func:`flush_interval_s`) and at every exit. (A chunk per point made
every point cost one zarr write per metric, ~0.45 s of the client's CPU for the quadrotor's 139
metrics, as much as the point's own co-simulation: the client, not the workers, set the pace of a
sweep.) A store whose group is
behind its journal (killed between flushes) is brought up to date by ``--resume``.

The store is created (in a temporary folder, then renamed) when the first point has finished,
because only then are the scenario's metric names known. The variables are the union of the
points' metric sets: a later point with a metric the others lack adds its variable (NaN at the
points before it). NaN alone cannot say "this point has no such metric", because a metric may
be NaN itself (``None`` in the scenario's metrics, a 0/0 ratio), so a variable that some finished
point lacks gets an ``int8`` mask ``present.<metric>`` (1 where the point had it), written at the
flush that first needs it. The journal keeps every value of every point.
"""

from __future__ import annotations

import json
import math
import os
import shutil
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from scenarios.sweep.grid import Axis, shape

__all__ = [
    "JOURNAL",
    "PRESENT",
    "STORE",
    "SweepSpec",
    "SweepStore",
    "flush_interval_s",
    "open_dataset",
]

#: The zarr group inside the output folder.
STORE = "sweep.zarr"
#: The journal of finished points inside the output folder.
JOURNAL = "points.jsonl"
#: Version of the layout (stored; a different one is refused on resume). 2: values in the journal,
#: one chunk per variable.
FORMAT = 2
#: Prefix of the mask of a variable that some finished point lacks (:meth:`SweepStore.flush`).
PRESENT = "present."
#: Shortest interval, in s, between two rewrites of the zarr group by :func:`run_sweep
#: <scenarios.sweep.runner.run_sweep>` while points arrive (longer if a flush is slow:
#: :func:`flush_interval_s`).
FLUSH_S = 10.0
#: The zarr group is rewritten at most this fraction of the time: a flush that took ``d`` s waits
#: at least ``d / FLUSH_SHARE`` for the next one (on a loaded machine a flush of the quadrotor's
#: ~150 variables took 0.5 s: every 10 s, the client spent 5 % of a core on it, 80 s of CPU in
#: a 27-minute sweep).
FLUSH_SHARE = 0.02


def flush_interval_s(last_flush_s: float) -> float:
    """Seconds until the next rewrite of the group after one that took ``last_flush_s``.

    Parameters
    ----------
    last_flush_s : float
        Wall time of the last flush, in s.

    Returns
    -------
    float
        ``max(FLUSH_S, last_flush_s / FLUSH_SHARE)``.

    Examples
    --------
    >>> flush_interval_s(0.05), flush_interval_s(0.5)
    (10.0, 25.0)
    """
    return max(FLUSH_S, last_flush_s / FLUSH_SHARE)


@dataclass(frozen=True)
class SweepSpec:
    """What a sweep runs: the scenario, its fixed settings and its axes.

    Parameters
    ----------
    scenario : str
        Registered scenario name.
    axes : tuple of Axis
        Swept parameters (store dimensions, in this order).
    fixed : dict
        ``{parameter: value}`` set at every point (``--set``).
    """

    scenario: str
    axes: tuple[Axis, ...]
    fixed: Mapping[str, float] = field(default_factory=dict)

    def as_json(self) -> dict[str, Any]:
        """The JSON form kept in the store's attributes (compared on resume)."""
        return {
            "format": FORMAT,
            "scenario": self.scenario,
            "axes": [a.spec for a in self.axes],
            "fixed": dict(sorted(self.fixed.items())),
        }

    def assignment(self, point: Mapping[str, float]) -> dict[str, float]:
        """The full settings of one point (fixed settings and grid values)."""
        return {**self.fixed, **point}


def _flat(index: Sequence[int], dims: tuple[int, ...]) -> int:
    return int(np.ravel_multi_index(tuple(index), dims))


class SweepStore:
    """The store and journal of one sweep in ``out_dir``.

    Parameters
    ----------
    out_dir : pathlib.Path
        Output folder (created if missing).
    spec : SweepSpec
        The sweep.

    Raises
    ------
    ValueError
        If ``out_dir`` holds a store of another sweep (or of another layout).
    """

    def __init__(self, out_dir: Path, spec: SweepSpec) -> None:
        self.out_dir = Path(out_dir)
        self.spec = spec
        self.path = self.out_dir / STORE
        self.journal = self.out_dir / JOURNAL
        self.dims = shape(spec.axes)
        self._group: Any = None
        self._variables: tuple[str, ...] = ()
        #: the values of every finished point (from the journal), written at each flush
        self._values: dict[str, Any] = {}
        self._done = np.zeros(self.dims, dtype=np.int8)
        self._dirty = False
        self._masks: set[str] = set()
        self._present: dict[str, Any] = {}
        self._handles: dict[str, Any] = {}
        if self.path.exists():
            stored = self._stored_spec()
            if stored != spec.as_json():
                raise ValueError(
                    f"--resume: {self.path} holds another sweep ({_describe(stored)}), "
                    f"not {_describe(spec.as_json())}"
                )

    def exists(self) -> bool:
        """Whether the store has been created (a first point has finished)."""
        return self.path.exists()

    def _stored_spec(self) -> dict[str, Any]:
        import zarr

        try:
            attrs = zarr.open_group(str(self.path), mode="r").attrs
            return dict(json.loads(str(attrs["wnc_sweep"])))
        except (KeyError, ValueError, OSError, TypeError) as exc:
            raise ValueError(f"{self.path} is not a wnc sweep store ({exc})") from None

    def finished(self) -> set[int]:
        """Flat indices (C order) of the finished points: the complete lines of the journal."""
        return set(self._journal_points())

    def _journal_points(self) -> dict[int, dict[str, Any]]:
        """Flat index -> stored values of every complete journal line (in journal order)."""
        if not self.path.exists() or not self.journal.exists():
            return {}
        points: dict[int, dict[str, Any]] = {}
        n = int(np.prod(self.dims))
        for line in self.journal.read_text().splitlines(keepends=True):
            if not line.endswith("\n"):
                break  # torn last line: that point was not finished
            try:
                entry = json.loads(line)
                flat = int(entry["point"])
                values = dict(entry["values"])
            except (ValueError, KeyError, TypeError):
                break
            if 0 <= flat < n:
                points[flat] = values
        return points

    def _arrays(self, group: Any, floats: Sequence[str], ints: Sequence[str] = ()) -> None:
        """Create empty variables in ``group`` (metadata only: the chunks are written by
        flush()), as ``xarray.Dataset.to_zarr`` lays them out: the axes in ``dimension_names``,
        one chunk per variable (the flush writes each variable once), NaN the fill value of
        the floats. Plain zarr, because creating the quadrotor's ~150 variables through
        xarray and dask cost the client 3.5 s of CPU (imports included) for every sweep, time
        taken from the workers on a machine with as many workers as cores."""
        names = [a.name for a in self.spec.axes]
        for v in floats:
            group.create_array(
                v, shape=self.dims, chunks=self.dims, dtype="f8", fill_value=np.nan,
                dimension_names=names,
            )  # fmt: skip
        for v in ints:
            group.create_array(
                v, shape=self.dims, chunks=self.dims, dtype="i1", fill_value=0,
                dimension_names=names,
            )  # fmt: skip

    def _create(self, variables: Sequence[str]) -> None:
        import zarr

        self.out_dir.mkdir(parents=True, exist_ok=True)
        tmp = self.out_dir / (STORE + ".partial")
        shutil.rmtree(tmp, ignore_errors=True)
        group = zarr.open_group(
            str(tmp),
            mode="w",
            zarr_format=3,
            attributes={"wnc_sweep": json.dumps(self.spec.as_json(), sort_keys=True)},
        )
        for a in self.spec.axes:  # the coordinates
            group.create_array(
                a.name, data=np.asarray(a.values, dtype=np.float64), dimension_names=[a.name]
            )
        self._arrays(group, variables, ["done"])
        self.journal.write_text("")
        os.replace(tmp, self.path)

    def _add(self, floats: Sequence[str], masks: Sequence[str] = ()) -> None:
        """Add empty variables to the group (a metric new at a later point, or a mask)."""
        self._arrays(self._group, floats, masks)
        self._handles.clear()

    def _handle(self, name: str) -> Any:
        """The zarr array of a variable (looked up once: a lookup reads its metadata)."""
        if name not in self._handles:
            self._handles[name] = self._group[name]
        return self._handles[name]

    def _open(self) -> None:
        import zarr

        self._group = zarr.open_group(str(self.path), mode="r+")
        self._handles.clear()
        coords = {a.name for a in self.spec.axes} | {"done"}
        keys = list(self._group.array_keys())
        self._masks = {k for k in keys if k.startswith(PRESENT)}
        stored = [k for k in keys if k not in coords and k not in self._masks]
        journal = self._journal_points()
        # a point journaled just before its new variable reached the group (killed in between)
        seen = {k for values in journal.values() for k in values}
        new = sorted(seen - set(stored))
        if new:
            self._add(new)
        self._variables = tuple(stored) + tuple(new)
        self._values = {v: np.full(self.dims, np.nan) for v in self._variables}
        self._present = {v: np.zeros(self.dims, dtype=np.int8) for v in self._variables}
        self._done[...] = 0
        for flat, values in journal.items():
            self._set(np.unravel_index(flat, self.dims), values)
        self._dirty = True  # the group may be behind the journal (killed between flushes)

    def _set(self, idx: tuple[Any, ...], values: Mapping[str, Any]) -> None:
        for name in self._variables:
            v = values.get(name)
            self._values[name][idx] = np.nan if v is None else float(v)
            self._present[name][idx] = 0 if v is None else 1
        self._done[idx] = 1

    def partial(self) -> list[str]:
        """Variables that some finished point lacks (each has its mask ``present.<name>``)."""
        done = self._done == 1
        return [v for v in self._variables if np.any(done & (self._present[v] == 0))]

    def write(self, index: Sequence[int], metrics: Mapping[str, float], flush: bool = True) -> int:
        """Record one finished point: its journal line (with its values), then the zarr group.

        Parameters
        ----------
        index : sequence of int
            Position of the point on the axes.
        metrics : mapping
            :func:`~scenarios.sweep.task.flatten_metrics` of its run.
        flush : bool
            Rewrite the zarr group now (:meth:`flush`); ``False``: the point is finished (in the
            journal) and reaches the group at the next flush.

        Returns
        -------
        int
            Number of variables this point added to the store (metrics no earlier point had).
        """
        values = {self._variable(k): float(v) for k, v in metrics.items()}
        if self._group is None:
            if not self.path.exists():
                self._create(sorted(values))
            self._open()
        new = sorted(set(values) - set(self._variables))
        if new:
            self._add(new)
            self._variables += tuple(new)
            for name in new:
                self._values[name] = np.full(self.dims, np.nan)
                self._present[name] = np.zeros(self.dims, dtype=np.int8)
        idx = tuple(int(i) for i in index)
        kept = {k: (v if math.isfinite(v) else repr(v)) for k, v in values.items()}
        line = {"point": _flat(idx, self.dims), "index": list(idx), "values": kept}
        with self.journal.open("a") as fh:
            fh.write(json.dumps(line, allow_nan=False) + "\n")
            fh.flush()
            os.fsync(fh.fileno())
        self._set(idx, values)
        self._dirty = True
        if flush:
            self.flush()
        return len(new)

    def flush(self) -> None:
        """Rewrite the zarr group from the journal's points (nothing to do if it is up to date)."""
        if self._group is None:
            if not self.path.exists():
                return
            self._open()
        if not self._dirty:
            return
        partial = self.partial()
        masks = [PRESENT + v for v in partial if PRESENT + v not in self._masks]
        if masks:
            self._add([], masks)
            self._masks.update(masks)
        for name in self._variables:
            self._handle(name)[...] = self._values[name]
        for name in partial:
            self._handle(PRESENT + name)[...] = self._present[name]
        self._handle("done")[...] = self._done
        self._dirty = False

    def _variable(self, metric: str) -> str:
        """Variable name of a metric (``metric.seed`` for one named like an axis, ``done`` or a
        mask)."""
        taken = {a.name for a in self.spec.axes} | {"done"}
        clash = metric in taken or metric.startswith(PRESENT)
        return f"metric.{metric}" if clash else metric


def _describe(spec: Mapping[str, Any]) -> str:
    axes = " ".join(f"--grid {a}" for a in spec.get("axes", []))
    fixed = " ".join(f"--set {k}={v!r}" for k, v in dict(spec.get("fixed", {})).items())
    return " ".join(p for p in (str(spec.get("scenario")), axes, fixed) if p)


def open_dataset(out_dir: Path) -> Any:
    """The results of the sweep in ``out_dir`` as an ``xarray.Dataset`` (loaded in memory).

    Parameters
    ----------
    out_dir : pathlib.Path
        Output folder of ``wnc sweep``.

    Returns
    -------
    xarray.Dataset
        One variable per metric (NaN at unfinished points), ``done`` (1 at finished points),
        ``present.<metric>`` for a metric that some finished point lacks (1 where it has it).

    Raises
    ------
    ValueError
        If there is no sweep store in ``out_dir``.
    """
    import xarray as xr

    path = Path(out_dir) / STORE
    if not path.is_dir():
        raise ValueError(f"{out_dir} holds no sweep store ({STORE})")
    try:
        return xr.open_zarr(str(path), consolidated=False).load()
    except (ValueError, OSError, KeyError) as exc:
        raise ValueError(f"{path} cannot be read: {exc}") from None
