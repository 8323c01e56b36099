"""Plots of a stored sweep: contour maps in the style of Figs 5.9–5.12, lines with seed bands.

A contour map draws one metric over two swept parameters; a line plot draws it over one, with
the mean and the min–max band over the dimensions left (the seeds). Other swept parameters are
pinned with ``at``; unfinished points are NaN and left blank.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["plot_sweep"]


def _select(ds: Any, at: Mapping[str, float]) -> Any:
    for name, value in at.items():
        if name not in ds.dims:
            raise ValueError(f"--at {name}: not a swept parameter; swept: {', '.join(ds.dims)}")
        values = ds[name].values
        hit = np.flatnonzero(np.isclose(values, value, rtol=0.0, atol=1e-12 * max(1.0, abs(value))))
        if hit.size == 0:
            raise ValueError(
                f"--at {name}={value!r}: not a grid value; values: "
                + ", ".join(f"{v:g}" for v in values)
            )
        ds = ds.isel({name: int(hit[0])})
    return ds


def plot_sweep(
    ds: Any,
    *,
    x: str,
    z: str,
    path: Path,
    y: str | None = None,
    at: Mapping[str, float] | None = None,
) -> tuple[Path, str]:
    """Draw metric ``z`` of a sweep over ``x`` (and ``y``) into ``path``.

    Parameters
    ----------
    ds : xarray.Dataset
        :func:`scenarios.sweep.store.open_dataset` of a sweep.
    x : str
        Swept parameter of the horizontal axis.
    z : str
        Metric (a data variable).
    path : pathlib.Path
        PNG to write.
    y : str, optional
        Second swept parameter: a contour map (mean over the other dimensions); without it a
        line with the min–max band over the other dimensions.
    at : mapping, optional
        ``{parameter: grid value}`` pinning other swept parameters.

    Returns
    -------
    path : pathlib.Path
        The PNG written.
    note : str
        What was averaged and how many points are unfinished ("" if nothing to say).

    Raises
    ------
    ValueError
        For an unknown parameter or metric, a repeated one, or a value not on the grid.
    """
    variables = [v for v in ds.data_vars if v != "done"]
    if z not in variables:
        near = [v for v in variables if z.lower() in v.lower()][:8]
        hint = f"; similar: {', '.join(near)}" if near else ""
        raise ValueError(f"--z {z}: no such metric in the store{hint}")
    for flag, name in (("--x", x), ("--y", y)):
        if name is not None and name not in ds.dims:
            raise ValueError(f"{flag} {name}: not a swept parameter; swept: {', '.join(ds.dims)}")
    if y == x:
        raise ValueError("--x and --y must be two different parameters")
    pins = dict(at or {})
    if x in pins or (y is not None and y in pins):
        raise ValueError("--at pins a parameter that is also on an axis")
    sub = _select(ds, pins)
    keep = [x] if y is None else [y, x]
    rest = [d for d in sub[z].dims if d not in keep]
    data = sub[z].transpose(*keep, *rest)
    missing = int((sub["done"] == 0).sum())
    notes = []
    if rest:
        notes.append(f"over {', '.join(rest)}: {'band min-max' if y is None else 'mean'}")
    if missing:
        notes.append(f"{missing} unfinished points left blank")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    scenario = json.loads(str(ds.attrs.get("wnc_sweep", "{}"))).get("scenario", "sweep")
    title = f"{scenario}: {z}"
    if y is not None:
        from emulator.cosim.plots import contour_png

        grid = data.values.reshape(data.shape[0], data.shape[1], -1)
        with np.errstate(all="ignore"):
            zz = np.nanmean(grid, axis=2) if grid.shape[2] > 1 else grid[:, :, 0]
        contour_png(sub[x].values, sub[y].values, zz, x, y, title, path, zlabel=z)
    else:
        _band_png(sub[x].values, data.values.reshape(data.shape[0], -1), x, z, title, path)
    return path, "; ".join(notes)


def _band_png(xv: Any, zz: Any, xlabel: str, ylabel: str, title: str, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 3.6), dpi=100)
    with np.errstate(all="ignore"):
        mean = np.nanmean(zz, axis=1)
        lo, hi = np.nanmin(zz, axis=1), np.nanmax(zz, axis=1)
    if zz.shape[1] > 1:
        ax.fill_between(xv, lo, hi, alpha=0.3, linewidth=0, label=f"min-max of {zz.shape[1]}")
    ax.plot(xv, mean, "o-", linewidth=1.2, markersize=3, label="mean")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)
    ax.grid(True, linewidth=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
