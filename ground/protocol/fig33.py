"""Thesis Fig. 3.3: reconstruction error of ZOH, FOH and delayed interpolation versus ``T``.

Definitions (issue 2, §4, so that results are comparable): test signal
``phi(t) = sin(2t) sin(3t) / (2 + cos(4t))`` (thesis §3.2.9), horizon 0–50 s on a uniform grid
of ``GRID_S`` = 1 ms, samples exist for ``t < 0`` (no start-up transient), error norm
``p = 100 % ||phi_ref - phi_r||_2 / ||phi_ref||_2`` (thesis §3.2.9, the L2 norms over the horizon
by the trapezoidal rule).

Each scheme is reported twice:

* *compensated*: compared with the signal delayed by the scheme's own built-in delay
  (``phi(t)`` for ZOH and causal FOH, ``phi(t - T)`` for the linear interpolation delayed by T,
  ``phi(t - 2T)`` for delayed quadratic interpolation, as the thesis does for the latter);
* *uncompensated*: compared with ``phi(t)`` itself.

The reconstruction itself is done by a caller-supplied ``evaluator`` with the signature of
:func:`ground.protocol.reference.reconstruct`; the CLI passes the C core's evaluator
(:func:`ground.protocol.core.reconstruct_c`), tests also pass the numpy reference.
"""

from __future__ import annotations

import csv
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ground.protocol.reference import DELAY_PERIODS, Scheme, test_signal

__all__ = [
    "GRID_S",
    "HORIZON_S",
    "PERIODS_S",
    "SCHEME_LABELS",
    "Evaluator",
    "error_pct",
    "fig33_rows",
    "write_csv",
    "write_png",
]

#: Horizon of the experiment [s] (issue 2, §4).
HORIZON_S = 50.0
#: Evaluation grid step [s]; the issue asks for at most 1 ms.
GRID_S = 1e-3
#: Sampling periods of the figure [s] (thesis §3.2.9: "from 0.1 to 0.5 s"), plus intermediate ones.
PERIODS_S: tuple[float, ...] = (0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5)

#: Human-readable description of each scheme, reported in the JSON output.
SCHEME_LABELS: dict[Scheme, str] = {
    Scheme.ZOH: "zero-order hold, compared with phi(t)",
    Scheme.FOH: (
        "causal predictive first-order hold phi_k + s (phi_k - phi_{k-1}), compared with phi(t)"
    ),
    Scheme.LIN_DELAYED: "linear interpolation delayed by T, compared with phi(t - T)",
    Scheme.DQI: "delayed quadratic interpolation (eq. 3.8), compared with phi(t - 2T)",
}

Evaluator = Callable[[Scheme, NDArray[np.float64], int, NDArray[np.int64], int], NDArray[Any]]


def error_pct(reference: NDArray[np.float64], approx: NDArray[Any], dt_s: float) -> float:
    """Percentile error norm ``p = 100 % ||ref - approx||_2 / ||ref||_2`` (thesis §3.2.9).

    Parameters
    ----------
    reference, approx : numpy.ndarray
        Signals on one uniform grid.
    dt_s : float
        Grid step [s] (trapezoidal rule; it cancels in the ratio but keeps both norms L2 norms).

    Returns
    -------
    float
        Error in percent.

    Examples
    --------
    >>> import numpy as np
    >>> round(error_pct(np.ones(11), np.full(11, 0.9), 0.1), 6)
    10.0
    """
    ref = np.asarray(reference, dtype=float)
    err = ref - np.asarray(approx, dtype=float)
    num = np.sqrt(np.trapezoid(err * err, dx=dt_s))
    den = np.sqrt(np.trapezoid(ref * ref, dx=dt_s))
    return float(100.0 * num / den)


def _period_ticks(period_s: float, grid_s: float) -> int:
    ticks = round(period_s / grid_s)
    if ticks < 1 or abs(ticks * grid_s - period_s) > 1e-9 * max(1.0, period_s):
        raise ValueError(f"period {period_s} s is not a multiple of the grid step {grid_s} s")
    return ticks


def fig33_rows(
    evaluator: Evaluator,
    periods_s: Sequence[float] = PERIODS_S,
    horizon_s: float = HORIZON_S,
    grid_s: float = GRID_S,
) -> list[dict[str, float]]:
    """Reconstruction errors of every scheme for each sampling period.

    Parameters
    ----------
    evaluator : callable
        ``evaluator(scheme, samples, period_ticks, grid_ticks, first_index)`` returning the
        reconstructed signal on ``grid_ticks`` (see :func:`ground.protocol.reference.reconstruct`).
    periods_s : sequence of float
        Sampling periods ``T`` [s]; each must be a multiple of ``grid_s``.
    horizon_s : float
        The error is measured on ``[0, horizon_s]`` [s].
    grid_s : float
        Grid step [s]; also the tick of the reconstruction.

    Returns
    -------
    list of dict
        One row per period: ``T_s``, ``<scheme>_pct`` (compensated) and
        ``<scheme>_uncompensated_pct`` for every :class:`Scheme`.

    Examples
    --------
    >>> from ground.protocol.reference import reconstruct
    >>> row = fig33_rows(reconstruct, periods_s=[0.1], horizon_s=5.0)[0]
    >>> row["delayed_quadratic_pct"] < row["zoh_pct"]
    True
    """
    n_grid = round(horizon_s / grid_s)
    grid_ticks = np.arange(n_grid + 1, dtype=np.int64)
    t_s = np.asarray(grid_ticks * grid_s, dtype=np.float64)
    rows: list[dict[str, float]] = []
    for period_s in periods_s:
        m = _period_ticks(period_s, grid_s)
        # Samples from three periods before t = 0 (the DQI looks back two) to the last grid point.
        first_index = -3
        k = np.arange(first_index, n_grid // m + 1, dtype=np.int64)
        samples = test_signal(np.asarray(k * m * grid_s, dtype=np.float64))
        row: dict[str, float] = {"T_s": float(period_s)}
        for scheme in Scheme:
            approx = evaluator(scheme, samples, m, grid_ticks, first_index)
            delayed_ref = test_signal(t_s - DELAY_PERIODS[scheme] * m * grid_s)
            row[f"{scheme.value}_pct"] = error_pct(delayed_ref, approx, grid_s)
            row[f"{scheme.value}_uncompensated_pct"] = error_pct(test_signal(t_s), approx, grid_s)
        rows.append(row)
    return rows


def write_csv(rows: Sequence[dict[str, float]], path: Path) -> None:
    """Write the rows of :func:`fig33_rows` as CSV (one row per period, header line first).

    Parameters
    ----------
    rows : sequence of dict
        Output of :func:`fig33_rows`.
    path : pathlib.Path
        Destination file (parent created if missing).
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        for row in rows:
            writer.writerow({key: f"{value:.6g}" for key, value in row.items()})


def write_png(rows: Sequence[dict[str, float]], path: Path) -> None:
    """Plot error % versus ``T``: one colour per scheme, compensated solid, uncompensated dashed.

    Parameters
    ----------
    rows : sequence of dict
        Output of :func:`fig33_rows`.
    path : pathlib.Path
        Destination PNG (parent created if missing).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    period = [row["T_s"] for row in rows]
    fig, ax = plt.subplots(figsize=(7.0, 4.5), dpi=120)
    for i, scheme in enumerate(Scheme):
        colour = f"C{i}"
        ax.plot(
            period,
            [row[f"{scheme.value}_pct"] for row in rows],
            "-o",
            color=colour,
            label=f"{scheme.value} (vs φ(t − {DELAY_PERIODS[scheme]}T))",
        )
        if DELAY_PERIODS[scheme]:
            ax.plot(
                period,
                [row[f"{scheme.value}_uncompensated_pct"] for row in rows],
                "--",
                color=colour,
                label=f"{scheme.value}, uncompensated (vs φ(t))",
            )
    ax.set_yscale("log")
    ax.set_xlabel("sampling period T [s]")
    ax.set_ylabel("reconstruction error p [%]")
    ax.set_title("Thesis Fig. 3.3: φ(t) = sin 2t · sin 3t / (2 + cos 4t), 0–50 s")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)
