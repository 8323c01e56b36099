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
is called: by :meth:`SweepStore.write` unless told not to, and by the runner at most every
:data:`FLUSH_S` and at every exit. (A chunk per point made every point cost one zarr write per
metric, ~0.45 s of the client's CPU for the quadrotor's 139 metrics, as much as the point's own
co-simulation: the client, not the workers, set the pace of a sweep.) A store whose group is
behind its journal (killed between flushes) is brought up to date by ``--resume``.

The store is created (in a temporary folder, then renamed) when the first point has finished,
because only then are the scenario's metric names known.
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

__all__ = ["JOURNAL", "STORE", "SweepSpec", "SweepStore", "open_dataset"]

#: The zarr group inside the output folder.
STORE = "sweep.zarr"
#: The journal of finished points inside the output folder.
JOURNAL = "points.jsonl"
#: Version of the layout (stored; a different one is refused on resume). 2: values in the journal,
#: one chunk per variable.
FORMAT = 2
#: Longest interval, in s, between two rewrites of the zarr group by :func:`run_sweep
#: <scenarios.sweep.runner.run_sweep>` while points arrive.
FLUSH_S = 10.0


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

    def _create(self, variables: Sequence[str]) -> None:
        import dask.array as da
        import xarray as xr

        names = [a.name for a in self.spec.axes]
        chunks = self.dims  # one chunk per variable: the flush writes each variable once
        data = {
            v: (names, da.full(self.dims, np.nan, chunks=chunks, dtype=np.float64))
            for v in variables
        }
        data["done"] = (names, da.zeros(self.dims, chunks=chunks, dtype=np.int8))
        ds = xr.Dataset(
            data,
            coords={a.name: np.asarray(a.values, dtype=np.float64) for a in self.spec.axes},
            attrs={"wnc_sweep": json.dumps(self.spec.as_json(), sort_keys=True)},
        )
        encoding: dict[str, dict[str, Any]] = {v: {"chunks": chunks} for v in data}
        for v in variables:
            encoding[v]["_FillValue"] = np.nan
        self.out_dir.mkdir(parents=True, exist_ok=True)
        tmp = self.out_dir / (STORE + ".partial")
        shutil.rmtree(tmp, ignore_errors=True)
        # Metadata and coordinates only; the chunks are written by flush().
        ds.to_zarr(str(tmp), mode="w", encoding=encoding, compute=False, consolidated=False)
        self.journal.write_text("")
        os.replace(tmp, self.path)

    def _open(self) -> None:
        import zarr

        self._group = zarr.open_group(str(self.path), mode="r+")
        coords = {a.name for a in self.spec.axes} | {"done"}
        self._variables = tuple(k for k in self._group.array_keys() if k not in coords)
        self._values = {v: np.full(self.dims, np.nan) for v in self._variables}
        self._done[...] = 0
        for flat, values in self._journal_points().items():
            self._set(np.unravel_index(flat, self.dims), values)
        self._dirty = True  # the group may be behind the journal (killed between flushes)

    def _set(self, idx: tuple[Any, ...], values: Mapping[str, Any]) -> None:
        for name in self._variables:
            v = values.get(name)
            self._values[name][idx] = np.nan if v is None else float(v)
        self._done[idx] = 1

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
            Number of metrics of this point the store has no variable for (dropped).
        """
        values = {self._variable(k): float(v) for k, v in metrics.items()}
        if self._group is None:
            if not self.path.exists():
                self._create(sorted(values))
            self._open()
        idx = tuple(int(i) for i in index)
        kept = {k: (v if math.isfinite(v) else repr(v)) for k, v in values.items()
                if k in self._values}  # fmt: skip
        line = {"point": _flat(idx, self.dims), "index": list(idx), "values": kept}
        with self.journal.open("a") as fh:
            fh.write(json.dumps(line, allow_nan=False) + "\n")
            fh.flush()
            os.fsync(fh.fileno())
        self._set(idx, values)
        self._dirty = True
        if flush:
            self.flush()
        return len(set(values) - set(self._variables))

    def flush(self) -> None:
        """Rewrite the zarr group from the journal's points (nothing to do if it is up to date)."""
        if self._group is None:
            if not self.path.exists():
                return
            self._open()
        if not self._dirty:
            return
        for name in self._variables:
            self._group[name][...] = self._values[name]
        self._group["done"][...] = self._done
        self._dirty = False

    def _variable(self, metric: str) -> str:
        """Variable name of a metric (``metric.seed`` for one named like an axis or ``done``)."""
        taken = {a.name for a in self.spec.axes} | {"done"}
        return f"metric.{metric}" if metric in taken else metric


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
        One variable per metric (NaN at unfinished points), ``done`` (1 at finished points).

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
