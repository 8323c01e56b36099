"""PNG figures of a co-simulation run in the style of the thesis (one quantity per figure).

Matplotlib with the Agg backend (no display). Each figure: time on the x axis, the co-simulated
(nonlinear) response as a continuous line and, where the thesis shows one, the linear closed loop
as a dotted line (Figs 3.5–3.7, 5.4–5.5).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "Curve",
    "Figure",
    "contour_png",
    "delay_histogram_png",
    "delay_series_png",
    "write_figures",
]

Array = NDArray[np.float64]


@dataclass
class Curve:
    """One line of a figure.

    Parameters
    ----------
    t : ndarray, shape (n,)
        Time, in s.
    v : ndarray, shape (n,)
        Values, in the unit of the figure's ``ylabel``.
    label : str
        Legend entry.
    style : str
        Matplotlib format string (``"-"`` continuous, ``":"`` dotted for the linear loop).
    """

    t: Array
    v: Array
    label: str
    style: str = "-"


@dataclass
class Figure:
    """One PNG: file name, title (with the thesis figure number), y label, curves.

    Parameters
    ----------
    name : str
        File name without the ``.png`` suffix.
    title : str
        Title, with the thesis figure number it reproduces.
    ylabel : str
        Label of the y axis, with the unit (``"z [m]"``).
    curves : list of Curve
        The lines, drawn in order; a legend is drawn when there is more than one.
    """

    name: str
    title: str
    ylabel: str
    curves: list[Curve] = field(default_factory=list)


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def write_figures(figures: Sequence[Figure], out_dir: Path) -> list[Path]:
    """Write every figure as ``out_dir/<name>.png``; return the paths.

    Parameters
    ----------
    figures : sequence of Figure
        The figures to draw (x axis: ``t [s]``).
    out_dir : Path
        Existing folder to write into; existing files are overwritten.

    Returns
    -------
    list of Path
        The PNG files written, in the order of ``figures``.
    """
    plt = _pyplot()
    paths = []
    for f in figures:
        fig, ax = plt.subplots(figsize=(6.4, 3.6), dpi=100)
        for c in f.curves:
            ax.plot(c.t, c.v, c.style, label=c.label, linewidth=1.2)
        ax.set_xlabel("t [s]")
        ax.set_ylabel(f.ylabel)
        ax.set_title(f.title, fontsize=10)
        ax.grid(True, alpha=0.3)
        if len(f.curves) > 1:
            ax.legend(fontsize=8)
        fig.tight_layout()
        path = out_dir / f"{f.name}.png"
        fig.savefig(path)
        plt.close(fig)
        paths.append(path)
    return paths


def delay_histogram_png(
    delays: Mapping[str, Sequence[float] | NDArray[Any]], path: Path, title: str
) -> Path:
    """Histogram of measured delays (ms), one series per key.

    Parameters
    ----------
    delays : dict of str to sequence of float
        Legend label → delays in s (plotted in ms); empty series are left out.
    path : Path
        PNG file to write.
    title : str
        Figure title.

    Returns
    -------
    Path
        ``path``.
    """
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 3.6), dpi=100)
    for label, v in delays.items():
        if len(v):
            ms = 1e3 * np.asarray(v)
            # Constant delays have zero spread: give the bins a width of their own (0.05 ms).
            bins = np.linspace(ms.min() - 0.5, ms.max() + 0.5, max(int(np.ptp(ms) / 0.05), 20) + 1)
            ax.hist(ms, bins=bins, alpha=0.6, label=f"{label} (n = {ms.size})")
    ax.set_xlabel("delay [ms]")
    ax.set_ylabel("count")
    ax.set_title(title, fontsize=10)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def delay_series_png(
    delays: Mapping[str, Sequence[float] | NDArray[Any]],
    path: Path,
    title: str,
    nominal_s: Mapping[str, float] | None = None,
) -> Path:
    """Measured delays as a time series, one panel per link: samples, min–max band, nominal τ.

    A histogram of constant delays is a single bar (issue 15: invisible next to a spread
    series); the series shows that the delay stays constant and where it sits.

    Parameters
    ----------
    delays : dict of str to sequence of float
        Link label (human, e.g. ``"uplink (sensors → ground)"``) → delays in s, in the order
        they were measured (plotted in ms over the cycle number); empty series are left out.
    path : Path
        PNG file to write.
    title : str
        Figure title.
    nominal_s : dict of str to float, optional
        Nominal delay τ of a link (same keys), drawn as a dashed line.

    Returns
    -------
    Path
        ``path``.
    """
    plt = _pyplot()
    series = {k: 1e3 * np.asarray(v, dtype=float) for k, v in delays.items() if len(v)}
    fig, axes = plt.subplots(
        max(len(series), 1), 1, figsize=(6.4, 1.2 + 1.9 * max(len(series), 1)), dpi=100,
        squeeze=False,
    )  # fmt: skip
    for ax, (label, ms) in zip(axes[:, 0], series.items(), strict=False):
        n = np.arange(ms.size)
        lo, hi = float(ms.min()), float(ms.max())
        spread_us = 1e3 * (hi - lo)
        spread = f"{spread_us:.3g} µs" if spread_us >= 1e-3 else "constant"
        ax.axhspan(lo, hi, color="C0", alpha=0.2, label=f"min–max ({spread})")
        ax.plot(n, ms, ".", ms=2, color="C0", label=f"measured (n = {ms.size})")
        nominal = (nominal_s or {}).get(label)
        if nominal is not None:
            ax.axhline(
                1e3 * nominal, ls="--", color="k", lw=1, label=f"nominal τ = {1e3 * nominal:.4g} ms"
            )
        pad = max(0.05 * (hi - lo), 0.5)
        low = min(lo, 1e3 * nominal) if nominal is not None else lo
        high = max(hi, 1e3 * nominal) if nominal is not None else hi
        ax.set_ylim(low - pad, high + pad)
        ax.set_ylabel("delay [ms]")
        ax.set_title(label, fontsize=9)
        ax.legend(fontsize=7, loc="best")
    axes[-1, 0].set_xlabel("cycle")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def contour_png(
    x: Array,
    y: Array,
    z: Array,
    xlabel: str,
    ylabel: str,
    title: str,
    path: Path,
    zlabel: str = "%",
) -> Path:
    """Filled contour plot ``z[i, j]`` over ``x[j]``, ``y[i]`` (Figs 5.9–5.12).

    Parameters
    ----------
    x : ndarray, shape (n_x,)
        Abscissae of the grid columns.
    y : ndarray, shape (n_y,)
        Ordinates of the grid rows.
    z : ndarray, shape (n_y, n_x)
        Values (in percent for the ε maps).
    xlabel, ylabel : str
        Axis labels, with units.
    title : str
        Figure title.
    path : Path
        PNG file to write.
    zlabel : str
        Label of the colour bar (unit of ``z``).

    Returns
    -------
    Path
        ``path``.
    """
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(5.0, 4.2), dpi=100)
    cs = ax.contourf(x, y, z, levels=12)
    ax.contour(x, y, z, levels=12, colors="k", linewidths=0.4)
    fig.colorbar(cs, ax=ax, label=zlabel)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path
