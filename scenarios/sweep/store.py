"""The result store of a sweep: a zarr group that xarray opens as a Dataset, and a journal.

``DIR/sweep.zarr`` holds one float64 variable per numeric metric (dotted names of
:func:`scenarios.sweep.task.flatten_metrics`; ``metric.seed`` for one named like an axis), with the
swept parameters as dimensions and coordinates, chunked one point per chunk so that writing a point
touches only its own chunks, and an ``int8`` variable ``done``. ``DIR/points.jsonl`` is the
journal: one line per finished point, appended and flushed to disk only after all its chunks are
written. A point is finished if and only if its line is complete in the journal, so a sweep killed
at any instant resumes without redoing a finished point and without trusting a half-written one
(its chunks are simply written again).

The store is created (in a temporary folder, then renamed) when the first point has finished,
because only then are the scenario's metric names known.
"""

from __future__ import annotations

import json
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
#: Version of the layout (stored; a different one is refused on resume).
FORMAT = 1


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
        if not self.path.exists() or not self.journal.exists():
            return set()
        done: set[int] = set()
        n = int(np.prod(self.dims))
        for line in self.journal.read_text().splitlines(keepends=True):
            if not line.endswith("\n"):
                break  # torn last line: that point was not finished
            try:
                flat = int(json.loads(line)["point"])
            except (ValueError, KeyError, TypeError):
                break
            if 0 <= flat < n:
                done.add(flat)
        return done

    def _create(self, variables: Sequence[str]) -> None:
        import dask.array as da
        import xarray as xr

        names = [a.name for a in self.spec.axes]
        chunks = (1,) * len(names)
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
        # Metadata and coordinates only; the chunks are written point by point.
        ds.to_zarr(str(tmp), mode="w", encoding=encoding, compute=False, consolidated=False)
        self.journal.write_text("")
        os.replace(tmp, self.path)

    def _open(self) -> None:
        import zarr

        self._group = zarr.open_group(str(self.path), mode="r+")
        coords = {a.name for a in self.spec.axes} | {"done"}
        self._variables = tuple(k for k in self._group.array_keys() if k not in coords)

    def write(self, index: Sequence[int], metrics: Mapping[str, float]) -> int:
        """Write one finished point: its metrics, ``done``, then its journal line.

        Parameters
        ----------
        index : sequence of int
            Position of the point on the axes.
        metrics : mapping
            :func:`~scenarios.sweep.task.flatten_metrics` of its run.

        Returns
        -------
        int
            Number of metrics of this point the store has no variable for (dropped).
        """
        values = {self._variable(k): v for k, v in metrics.items()}
        if self._group is None:
            if not self.path.exists():
                self._create(sorted(values))
            self._open()
        idx = tuple(int(i) for i in index)
        for name in self._variables:
            self._group[name][idx] = values.get(name, np.nan)
        self._group["done"][idx] = 1
        with self.journal.open("a") as fh:
            fh.write(json.dumps({"point": _flat(idx, self.dims), "index": list(idx)}) + "\n")
            fh.flush()
            os.fsync(fh.fileno())
        return len(set(values) - set(self._variables))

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
