"""The record of a station run in the files of ``wnc sim``: ``trace.npz``, ``trace.csv``,
``metrics.json`` (written by :func:`emulator.cosim.output.write_run` from the CLI), plus
``events.jsonl`` written as the events happen (:class:`EventLog`), so that a run killed hard
still leaves its events.

Arrays of ``trace.npz`` (station time, s, since the start): ``t_ground``, ``psi_r``, ``u_cmd``,
``omega`` (the names of ``wnc sim``'s ground-side arrays), ``stale``, ``lateness_s``,
``tick_cost_s``, ``estimator_idle_s`` (the estimator's work after a tick's frame), ``releases``
(rows: tick instant, cycle, scheduled release instant, flags) and
the command frames as written (``down_frame_t``, ``down_frame_len``, ``down_frame_bytes``
concatenated), from which a plant-side record gives the command delays.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, TextIO

import numpy as np
from numpy.typing import NDArray

from ground.station.loop import StationOptions, StationRun, quantiles_s

__all__ = ["EventLog", "run_record"]


class EventLog:
    """An :class:`~ground.station.loop.Output` appending each event to ``DIR/events.jsonl``.

    Parameters
    ----------
    out_dir : pathlib.Path
        Record folder (created).
    """

    def __init__(self, out_dir: Path) -> None:
        out_dir.mkdir(parents=True, exist_ok=True)
        self._fh: TextIO | None = (out_dir / "events.jsonl").open("w", buffering=1)

    def telemetry(self, msg: dict[str, Any]) -> None:
        """Telemetry is in the trace, not here.

        Parameters
        ----------
        msg : dict
            Ignored.
        """

    def event(self, msg: dict[str, Any]) -> None:
        """Append one event line (flushed: line-buffered).

        Parameters
        ----------
        msg : dict
            The event (strict JSON).
        """
        if self._fh is not None:
            self._fh.write(json.dumps(msg, allow_nan=False) + "\n")

    def close(self) -> None:
        """Close the file (idempotent)."""
        if self._fh is not None:
            self._fh.close()
            self._fh = None


def _rows(items: list[Any], width: int) -> NDArray[np.float64]:
    if not items:
        return np.zeros((0, width))
    return np.asarray(items, dtype=float).reshape(len(items), width)


def run_record(
    run: StationRun, opts: StationOptions, controller: str, duration_s: float | None
) -> tuple[dict[str, Any], dict[str, NDArray[Any]], dict[str, NDArray[Any]]]:
    """``(metrics, arrays, csv_columns)`` of a run, for ``write_run``.

    Parameters
    ----------
    run : StationRun
        The finished (or interrupted) run.
    opts : StationOptions
        Its options.
    controller : str
        Controller name (file stem).
    duration_s : float or None
        Requested run time, s.

    Returns
    -------
    tuple
        JSON-able metrics (no NaN), arrays for ``trace.npz``, equal-length columns for
        ``trace.csv``.
    """
    g = run.gnode
    cfg = g.cfg
    log = g.log
    n = len(log.t_tick)
    q, m = len(cfg.measured), len(cfg.commands)
    t = np.asarray(log.t_tick, dtype=float)
    psi = _rows(log.psi_r, q)
    u = _rows(log.u, m)
    n_om = len(log.omega[0]) if log.omega else 0
    omega = _rows(log.omega, n_om)
    rel = [
        (tr, c, g.ticks_to_time(r, tr), f) for tr, c, r, f in log.releases
    ]  # the release instant on the station's time axis
    frames = run.down_frames
    arrays: dict[str, NDArray[Any]] = {
        "t_ground": t,
        "psi_r": psi,
        "u_cmd": u,
        "omega": omega,
        "stale": np.asarray(log.stale, dtype=bool),
        "lateness_s": run.lateness_s[:n],
        "tick_cost_s": run.cost_s[:n],
        "estimator_idle_s": run.idle_s[:n],
        "releases": _rows(rel, 4),
        "down_frame_t": np.asarray([f[0] for f in frames], dtype=float),
        "down_frame_len": np.asarray([len(f[1]) for f in frames], dtype=np.int64),
        "down_frame_bytes": np.frombuffer(b"".join(f[1] for f in frames), dtype=np.uint8),
    }
    cols: dict[str, NDArray[Any]] = {"t_s": t}
    for i, s in enumerate(cfg.measured):
        cols[f"{s.name}_r"] = psi[:, i]
    for i, c in enumerate(cfg.commands):
        cols[c.name] = u[:, i]
    for i in range(n_om):
        cols[f"omega_{i}"] = omega[:, i]
    cols["lateness_s"] = arrays["lateness_s"]
    counters = g.counters()
    metrics = {
        "scenario": "station",
        "node": opts.node_name,
        "plant": cfg.plant,
        "controller": controller,
        "duration_s": duration_s,
        "elapsed_s": float(t[-1]) if n else 0.0,
        "stop": run.stop,
        "t0_monotonic_s": run.t0_monotonic_s,
        "release_s": opts.release_s if opts.omega_profile is not None else None,
        "signals": {
            "measured": [s.name for s in cfg.measured],
            "commands": [c.name for c in cfg.commands],
        },
        "ticks": n,
        "tick_s": cfg.sub_s,
        "lateness": quantiles_s(run.lateness_s[:n]),
        "tick_cost": quantiles_s(run.cost_s[:n]),
        "late_bound_s": opts.late_bound_s,
        "late_ticks": run.late_ticks,
        "link": run.link,
        "counters": counters,
        "bytes_in": run.bytes_in,
        "command_frames": len(frames),
        "command_frames_dropped": run.frames_dropped,
        "events": len(run.events),
        "telemetry_messages": run.telemetry_count,
        "estimator": _estimator(g.estimator),
        "estimator_idle": quantiles_s(run.idle_s[:n][run.idle_s[:n] > 0.0]),
        "signing": run.signing,
    }
    return metrics, arrays, cols


def _estimator(stage: Any) -> dict[str, Any]:
    """``{"kind", counts...}`` of the ground node's estimator (``{"kind": "none"}`` without)."""
    if stage is None:
        return {"kind": "none"}
    return {"kind": stage.kind, **stage.stats.to_json()}
