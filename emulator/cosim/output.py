"""Files of a scenario run: ``trace.npz``, ``trace.csv``, ``metrics.json`` and the PNG figures."""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Any, cast

import numpy as np
from numpy.typing import NDArray

__all__ = ["split_samples", "write_run"]


def split_samples(delays: dict[str, Any]) -> tuple[dict[str, Any], dict[str, NDArray[Any]]]:
    """Separate the raw delay samples (arrays) from the JSON-able delay report.

    Parameters
    ----------
    delays : dict
        ``{link: link_report(...)}`` (see :func:`emulator.cosim.delays.link_report`).

    Returns
    -------
    (dict, dict)
        The report without ``samples`` and ``{"<link>_<name>": array}``.
    """
    report, arrays = {}, {}
    for link, rep in delays.items():
        rep = dict(rep)
        for name, arr in rep.pop("samples", {}).items():
            arrays[f"delay_{link}_{name}"] = np.asarray(arr)
        report[link] = rep
    return report, arrays


def _jsonable(o: Any) -> Any:
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, np.generic):
        return o.item()
    raise TypeError(f"not JSON serializable: {type(o)}")


def write_run(
    out_dir: Path,
    metrics: dict[str, Any],
    arrays: dict[str, NDArray[Any]],
    csv_columns: dict[str, NDArray[Any]],
) -> dict[str, Path]:
    """Write ``trace.npz`` (all arrays), ``trace.csv`` (columns on the plant grid) and
    ``metrics.json``.

    Parameters
    ----------
    out_dir : pathlib.Path
        Folder (created).
    metrics : dict
        JSON-able metrics.
    arrays : dict
        Arrays of any shape for the NPZ.
    csv_columns : dict
        Equal-length 1-D columns for the CSV, in order.

    Returns
    -------
    dict
        Paths by kind.
    """
    out_dir.mkdir(parents=True, exist_ok=True)
    npz = out_dir / "trace.npz"
    np.savez_compressed(npz, **cast(dict[str, Any], arrays))  # numpy's stub: **kwds as bool
    csv_path = out_dir / "trace.csv"
    names = list(csv_columns)
    cols = [np.asarray(csv_columns[n]) for n in names]
    with csv_path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(names)
        for row in zip(*cols, strict=True):
            w.writerow([f"{v:.9g}" for v in row])
    js = out_dir / "metrics.json"
    js.write_text(json.dumps(metrics, indent=2, default=_jsonable) + "\n")
    return {"npz": npz, "csv": csv_path, "metrics": js}
