"""`wnc report DIR`: the same figures from a live record as from a co-simulation.

Both write the ground node's per-tick arrays in ``trace.npz`` (``t_ground``, ``psi_r``,
``u_cmd``); the figures are drawn from those, so a live run and ``wnc sim`` of the same loop
give directly comparable pictures. Signal names come from ``metrics.json`` (``signals``, the
station) or from the node description of the run's plant (a scenario's ``plant`` or the first
word of its name).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import typer

__all__ = ["ReportError", "report", "report_figures"]

_FOLDER = typer.Argument(..., help="Folder of `wnc station run --record` or `wnc sim`.")


class ReportError(ValueError):
    """The folder is not a readable record (one sentence)."""


def _names(metrics: dict[str, Any], q: int, m: int) -> tuple[list[str], list[str]]:
    sig = metrics.get("signals")
    if isinstance(sig, dict):
        return list(sig["measured"]), list(sig["commands"])
    plant = metrics.get("plant") or str(metrics.get("scenario", "")).split("-")[0]
    try:
        from ground.protocol.node_config import load_node_config

        cfg = load_node_config(plant)
        if (len(cfg.measured), len(cfg.commands)) == (q, m):
            return [s.name for s in cfg.measured], [c.name for c in cfg.commands]
    except (OSError, ValueError, KeyError):
        pass
    return [f"psi_{i}" for i in range(q)], [f"u_{i}" for i in range(m)]


def report_figures(folder: Path) -> list[Path]:
    """Write ``report_<name>.png`` per measured signal and command of the record in ``folder``.

    Parameters
    ----------
    folder : pathlib.Path
        A record (``metrics.json`` and ``trace.npz`` with ``t_ground``, ``psi_r``, ``u_cmd``).

    Returns
    -------
    list of pathlib.Path
        The PNG files written.

    Raises
    ------
    ReportError
        If the folder or its files are missing, unreadable or lack the ground-side arrays.
    """
    from emulator.cosim.plots import Curve, Figure, write_figures

    metrics_path, trace_path = folder / "metrics.json", folder / "trace.npz"
    if not folder.is_dir():
        raise ReportError(f"{folder} is not a folder")
    try:
        metrics = json.loads(metrics_path.read_text())
        with np.load(trace_path) as npz:
            t = np.asarray(npz["t_ground"], dtype=float)
            psi = np.asarray(npz["psi_r"], dtype=float)
            u = np.asarray(npz["u_cmd"], dtype=float)
    except FileNotFoundError as exc:
        missing = Path(str(exc.filename)).name
        raise ReportError(f"{folder} holds no record ({missing} missing)") from None
    except KeyError as exc:
        raise ReportError(f"{trace_path} lacks the ground-side array {exc}") from None
    except (OSError, ValueError) as exc:
        raise ReportError(f"{folder} holds an unreadable record ({exc})") from None
    if psi.ndim != 2 or u.ndim != 2 or not (t.size == psi.shape[0] == u.shape[0]):
        raise ReportError(f"{trace_path}: t_ground, psi_r and u_cmd do not have one row per tick")
    if t.size == 0:
        raise ReportError(f"{trace_path} has no ticks (the run stopped before its first tick)")
    measured, commands = _names(metrics, psi.shape[1], u.shape[1])
    source = "live station" if metrics.get("scenario") == "station" else "co-simulation"
    figs = [
        Figure(
            f"report_{n}",
            f"{n}: reconstructed at the ground node ({source})",
            n,
            [Curve(t, psi[:, i], "psi_r")],
        )
        for i, n in enumerate(measured)
    ]
    figs += [
        Figure(f"report_{n}", f"{n}: command sent ({source})", n, [Curve(t, u[:, i], "u")])
        for i, n in enumerate(commands)
    ]
    return write_figures(figs, folder)


def report(
    folder: Path = _FOLDER,
) -> None:
    """Draw the ground-side figures of a recorded run, live or simulated.

    One figure per measured signal (psi as the ground node reconstructed it) and per command, on
    the ground node's ticks (arrays t_ground, psi_r, u_cmd of trace.npz), written as
    report_<signal>.png into the folder.
    """
    try:
        paths = report_figures(folder)
    except ReportError as exc:
        typer.echo(f"error: {exc}", err=True)
        raise typer.Exit(code=2) from None
    for p in paths:
        typer.echo(str(p))
