"""What ``wnc hil run`` runs against a real board: a link check, or a closed-loop scenario.

* :func:`link_check` — the plant-side node's self-test (:func:`emulator.node.ideal_loop.run_loop`)
  against the board in real time: sensor values ``100·i + k`` up (every vector must hold one
  sampling instant, released once per uplink cycle), a command ramp down (the delayed quadratic
  reconstruction reproduces a ramp exactly, so the applied values must be the ramp delayed by a
  constant ``3·C`` plus the link latency). Returns the table of checks.
* :func:`closed_loop` — a co-simulation scenario (quadrotor climb of §5.4, crane steps of
  §3.2.11), handed in by the caller, with the board as the plant-side node (the scenarios'
  ``node_factory`` hook): the co-simulation engine runs the plant emulator, the two radio
  networks and the ground station, paced by the board's real time; the scenario's own metrics and
  comparison with the thesis's linear closed loop, plus the bridge's real-time statistics. This
  module does not import the co-simulation: boards are below it (docs/architecture.md).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ground.node.interface import PlantSideNode
from ground.protocol.node_config import NodeConfig
from hil.realtime import realtime_section

__all__ = [
    "closed_loop",
    "frames_whole",
    "link_check",
    "update_index",
    "vector_whole",
]

#: Link check: the ramp of each command runs over this part of its [min, max] range during the
#: run (inside the range: a saturated value is not a ramp any more).
_RAMP_SPAN = (0.25, 0.75)
#: Link check: a downlink delay sample is "on the ramp" within this much of the median [s]
#: (float32 rounding of the values is ~1e-6 s; the host's stamp settles to ~5e-5 s).
_DELAY_TOL_S = 2e-4
#: Link check: cycles after leaving the safe state before the delay is measured (lock and the
#: three fresh cycles of the reconstruction, wnc_app.h).
_SETTLE_CYCLES = 6
#: Link check: the run must be at least this long to measure anything [s].
_MIN_LINK_S = 1.0
#: Link check: the node must leave its safe state this soon (lock within a few cycles, then
#: three fresh cycles; measured ~0.1 s on the quadrotor node) [s].
_LIVE_WITHIN_S = 1.0
#: Link check: fractions that must hold despite host stalls (a stall is real time broken, not
#: the link): vectors of one sampling instant, complete vectors, ticks on the ramp's delay.
_WHOLE_FRACTION = 0.8
_COMPLETE_FRACTION = 0.8
_ON_RAMP_FRACTION = 0.9

Progress = Callable[[float], None] | None


class _Paced:
    """A node wrapper that reports the timeline's progress (every ~1 % of the run)."""

    def __init__(
        self, node: PlantSideNode, duration_s: float, progress: Progress, t_from_s: float = 0.0
    ) -> None:
        self.node = node
        self._progress = progress
        self._every = max(duration_s / 100.0, 0.01)
        self._next = 0.0
        self._t_from = t_from_s
        #: status reports with the outputs in the safe state, from ``t_from_s`` on
        self.safe_reports = 0

    @property
    def time_s(self) -> float:
        return self.node.time_s

    def radio_in(self, frame: bytes) -> None:
        self.node.radio_in(frame)

    def sensors_in(self, values: list[float] | tuple[float, ...]) -> None:
        self.node.sensors_in(values)

    def advance(self, t_s: float) -> Any:
        out = self.node.advance(t_s)
        if out.status is not None and out.status.safe and t_s >= self._t_from:
            self.safe_reports += 1
        if self._progress is not None and t_s >= self._next:
            self._progress(t_s)
            self._next = t_s + self._every
        return out


def update_index(values: Any) -> Any:
    """Which sensor update each value of a released vector comes from.

    The ideal loop sends value ``i`` of update ``k`` as ``100·i + k``
    (:mod:`emulator.node.ideal_loop`).

    Parameters
    ----------
    values : sequence of float
        A released uplink vector.

    Returns
    -------
    ndarray
        ``k`` of each value.
    """
    return np.asarray(values, dtype=float) - 100.0 * np.arange(len(values))


def vector_whole(values: Any) -> bool:
    """True if all values of a released vector come from one sensor update (one instant).

    Parameters
    ----------
    values : sequence of float
        A released uplink vector of the ideal loop.

    Returns
    -------
    bool
    """
    idx = update_index(values)
    return bool(np.all(idx == idx[0]))


def frames_whole(values: Any) -> bool:
    """True if each SENSORS_k frame (two values) of a vector is whole and the vector mixes at
    most two consecutive updates, the newer one in the first frames.

    The firmware applies each bench frame on arrival (``wnc_app.c``, ``on_bench_frame``), so a
    board tick that falls while an update's frames are arriving samples the first frames new
    and the rest old. In lockstep (:class:`hil.board_node.BoardNode`) sends and ticks never
    interleave; in real time they can (measured: about 1 vector in 200 on a pty; on a UART the
    three frames of the quadrotor take 1.6 ms of the 5 ms tick, so more).

    Parameters
    ----------
    values : sequence of float
        A released uplink vector of the ideal loop.

    Returns
    -------
    bool
    """
    idx = update_index(values)
    pairs = idx[: len(idx) // 2 * 2].reshape(-1, 2)
    ordered = bool(np.all(np.diff(idx) <= 0)) and idx[0] - idx[-1] <= 1
    return bool(np.all(pairs[:, 0] == pairs[:, 1])) and ordered


def _ramp(cfg: NodeConfig, duration_s: float) -> tuple[Callable[[float], list[float]], Any]:
    lo, hi = _RAMP_SPAN
    base = np.array([c.min + lo * (c.max - c.min) for c in cfg.commands])
    slope = np.array([(hi - lo) * (c.max - c.min) / duration_s for c in cfg.commands])

    def command(t: float) -> list[float]:
        return (base + slope * t).tolist()

    return command, slope


def _row(check: str, measured: Any, expected: str, ok: bool | None) -> dict[str, Any]:
    return {
        "check": check,
        "measured": measured,
        "expected": expected,
        "ok": None if ok is None else bool(ok),
    }


def link_check(
    node: PlantSideNode,
    cfg: NodeConfig,
    duration_s: float,
    progress: Progress = None,
    sensors: bool = True,
) -> dict[str, Any]:
    """Run the ideal-loop self-test against ``node`` in real time and check the links.

    Parameters
    ----------
    node : PlantSideNode
        A real-time board node (:class:`hil.serial_link.SerialBoardNode`, ...), just started.
    cfg : NodeConfig
        Its node description.
    duration_s : float
        Length of the run [s] (>= 1 s; a few seconds give a steady measurement).
    progress : callable, optional
        Called with the timeline instant about every 1 % of the run.
    sensors : bool
        Send sensor values over the bench link (the HIL image reads them from there).

    Returns
    -------
    dict
        ``rows`` (check, measured, expected, ok; ok None: informative), ``ok`` (no row
        failed), and the raw figures.

    Raises
    ------
    ValueError
        If ``duration_s`` is too short to measure.
    hil.realtime.HilLinkError
        If the link fails during the run.
    """
    from emulator.node.ideal_loop import actuator_arrays, run_loop
    from ground.protocol.core import lib as core_lib

    if duration_s < _MIN_LINK_S:
        raise ValueError(f"a link check needs at least {_MIN_LINK_S:g} s (got {duration_s:g} s)")
    command, slope = _ramp(cfg, duration_s)
    restart = getattr(node, "start", None)
    with realtime_section():
        if restart is not None:
            restart()  # the timeline's 0 is now, after the set-up
        paced = _Paced(node, duration_s, progress)
        rec = run_loop(paced, cfg, duration_s, command, delay_s=0.0, sensors=sensors)
    c_up, c_down = cfg.uplink_cycle_s(), cfg.downlink_cycle_s()
    n_m = len(cfg.measured)
    per_cycle = (n_m + 1) * cfg.repeats
    released = rec.released
    complete = [r for r in released if r.complete]
    if complete and not any(complete[0].values):
        complete = complete[1:]  # sampled before the first sensor frame reached the board
    whole = [vector_whole(r.values) for r in complete]
    frames_ok = all(frames_whole(r.values) for r in complete)
    # wnc_rx.h: release instants are periodic once the receiver has seen one full lock window
    # since it locked; the first releases may move while its min-filter settles.
    settle = int(core_lib.WNC_RX_LOCK_WINDOW) + 1
    t_rel = np.array([r.t_release for r in released], dtype=np.int64)
    period_dev = (
        int(np.max(np.abs(np.diff(t_rel)[settle:] - round(c_up * cfg.tick_hz))))
        if len(t_rel) > settle + 1
        else None
    )
    samples = np.array([r.values[0] for r in complete])
    spacing = (
        float(np.median(np.diff(samples) / np.diff([r.cycle for r in complete])))
        if len(complete) > 2
        else None
    )
    t, u = actuator_arrays(rec) if rec.actuators else (np.zeros(0), np.zeros((0, 0)))
    t_live = [ts for ts, st in rec.statuses if not st.safe]
    # Command cycles the node counted incomplete in the measurement window (wnc_rx.h: a frame
    # later than its slot, e.g. after a host stall, breaks the constant delay for some ticks).
    t_meas = (t_live[0] if t_live else 0.0) + _SETTLE_CYCLES * c_down
    inc = [st.incomplete for ts, st in rec.statuses if ts > t_meas]
    incomplete_window = inc[-1] - inc[0] if inc else None
    delay_med = extra = spread = on_ramp = None
    if t_live and len(t):
        live = t > t_meas
        if live.sum() > 2:
            delay = (np.array([command(x) for x in t[live]]) - u[live]) / slope
            med = np.median(delay, axis=0)
            good = np.all(np.abs(delay - med) < _DELAY_TOL_S, axis=1)
            on_ramp = float(good.mean())
            delay_med = float(np.median(delay))
            extra = delay_med - 3 * c_down
            spread = float(np.ptp(delay[good])) if good.any() else None
    n_cycles = duration_s / c_up
    consecutive = bool(np.all(np.diff([r.cycle for r in released]) == 1))
    stats = dict(getattr(node, "stats", {}))
    late = stats.get("late_max_s")
    rows = [
        # Every cycle released once, in order; at the end the cycle in progress and the one
        # whose release instant falls after the run are missing.
        _row(
            "uplink cycles released, consecutive",
            len(released),
            f">= {int(n_cycles) - 2}",
            consecutive and len(released) >= int(n_cycles) - 2,
        ),
        _row(
            "uplink vectors complete",
            len(complete),
            f">= {_COMPLETE_FRACTION:.0%} of released",
            len(complete) >= _COMPLETE_FRACTION * max(len(released) - 1, 1),
        ),
        _row(
            "uplink vectors whole (one sampling instant)",
            sum(whole),
            f">= {_WHOLE_FRACTION:.0%} of {len(whole)}, every frame whole",
            bool(whole) and frames_ok and sum(whole) >= _WHOLE_FRACTION * len(whole),
        ),
        # Informative: vectors sampled while an update's frames were arriving (frames_whole).
        _row(
            "uplink vectors straddling a sensor update",
            len(whole) - sum(whole),
            "few (firmware applies each bench frame on arrival) (info)",
            None,
        ),
        _row(
            "uplink release period deviation, after lock [ticks]",
            period_dev,
            f"< T_sub = {round(cfg.sub_s * cfg.tick_hz)}",
            period_dev is not None and period_dev < cfg.sub_s * cfg.tick_hz,
        ),
        _row(
            "uplink sample spacing [sensor updates/cycle]",
            spacing,
            f"{per_cycle}",
            spacing == per_cycle,
        ),
        _row(
            "downlink: node left the safe state at [s]",
            t_live[0] if t_live else None,
            f"< {_LIVE_WITHIN_S:g}",
            bool(t_live) and t_live[0] < _LIVE_WITHIN_S,
        ),
        _row(
            "downlink ramp on a constant delay [fraction]",
            on_ramp,
            f">= {_ON_RAMP_FRACTION:g} within {_DELAY_TOL_S * 1e3:g} ms",
            on_ramp is not None and on_ramp >= _ON_RAMP_FRACTION,
        ),
        _row(
            "downlink delay - 3C [ms]",
            None if extra is None else extra * 1e3,
            f"0 .. T_sub = {cfg.sub_s * 1e3:g} (link latency)",
            extra is not None and -1e-6 <= extra < cfg.sub_s,
        ),
        _row(
            "downlink cycles incomplete while measuring",
            incomplete_window,
            "0 (info: each breaks the ramp for a few cycles)",
            None,
        ),
        # Informative (ok None): a host stall longer than T_sub breaks real time for a moment;
        # its effects, if any, show in the rows above.
        _row(
            "host lateness, max [ms]",
            None if late is None else late * 1e3,
            f"< T_sub = {cfg.sub_s * 1e3:g} (info)",
            None,
        ),
    ]
    return {
        "rows": rows,
        "ok": all(r["ok"] is not False for r in rows),
        "duration_s": duration_s,
        "downlink_delay_s": delay_med,
        "downlink_delay_expected_s": 3 * c_down,
        "downlink_delay_spread_s": spread,
        "downlink_incomplete_while_measuring": incomplete_window,
        "uplink_cycle_s": c_up,
        "downlink_cycle_s": c_down,
        "node_stats": stats,
    }


def closed_loop(
    connect: Callable[[], Any],
    cfg: NodeConfig,
    scenario: Callable[[Path, bool, Progress, Callable[..., Any]], Any],
    warmup_s: float,
    out_dir: Path | None = None,
    progress: Progress = None,
) -> dict[str, Any]:
    """Run a closed-loop scenario in real time with a board as the plant-side node.

    The scenario is the co-simulation's own (the same plant, controller, radios, reference and
    metrics as ``wnc sim``), given the board through its ``node_factory`` hook; the caller
    (``wnc hil run``) looks it up and checks that it is for the image's plant.

    Parameters
    ----------
    connect : callable
        Returns the connected board node (:class:`~hil.realtime.RealtimeBoardNode`); called
        when the scenario needs its node, after the controller is designed, so that the design
        does not eat into the real-time run.
    cfg : NodeConfig
        Node description of the board's image (its plant must be the scenario's).
    scenario : callable
        The scenario with its seed and horizon set, ``scenario(out_dir, write, progress,
        node_factory)`` returning a :class:`scenarios.ScenarioResult` (``metrics``, ``table``,
        ``out_dir``).
    warmup_s : float
        The scenario's warm-up before the release, in s (the safe-state count starts there).
    out_dir : pathlib.Path, optional
        Write the scenario's folder there (figures, trace, metrics); None: write nothing.
    progress : callable, optional
        Called with the simulated time since release about every 1 % of the run.

    Returns
    -------
    dict
        ``metrics`` (the scenario's, plus ``node_stats`` and
        ``safe_state_advances_after_release``), ``table`` (metric, ours, thesis) and
        ``out_dir``.

    Raises
    ------
    hil.realtime.HilLinkError
        If the link fails during the run.
    """
    from contextlib import ExitStack

    t_rel = float(warmup_s)
    nodes: list[Any] = []
    paced: list[_Paced] = []
    with ExitStack() as stack:

        def factory(cfg_: NodeConfig, t0_s: float) -> _Paced:
            # The scenario built its controller already: connect now, freeze the collector
            # (realtime_section) and start the timeline; the run follows at once.
            node = connect()
            nodes.append(node)
            stack.callback(node.close)
            stack.enter_context(realtime_section())
            node.start()
            paced.append(_Paced(node, 1.0, None, t_from_s=t_rel + t0_s))
            return paced[-1]

        result = scenario(
            out_dir if out_dir is not None else Path("."), out_dir is not None, progress, factory
        )
    stats = dict(getattr(nodes[0], "stats", {})) if nodes else {}
    metrics = {
        **result.metrics,
        "mode": "board in the loop, real time",
        "node_stats": stats,
        "safe_state_advances_after_release": paced[0].safe_reports if paced else None,
    }
    fitted = {
        link: [v for v in rep.get("fitted_delay_s", {}).values() if v is not None]
        for link, rep in result.metrics.get("delays", {}).items()
    }
    table = [
        *result.table,
        # The end-to-end rows come from the board's release counter (its STATUS frames); the
        # delays fitted on the signals are an independent check (emulator.cosim.delays).
        *[
            (f"{link} delay fitted on the signals, median [s]", float(np.median(v)), "-")
            for link, v in fitted.items()
            if v
        ],
        ("host lateness, max [s]", stats.get("late_max_s"), f"< T_sub = {cfg.sub_s:g}"),
        ("advances later than T_sub [count]", stats.get("late_over_sub"), 0),
        (
            "node in the safe state after release [advances]",
            metrics["safe_state_advances_after_release"],
            0,
        ),
    ]
    if out_dir is not None:
        import json

        (out_dir / "hil.json").write_text(
            json.dumps(
                {k: metrics[k] for k in ("mode", "node_stats", "safe_state_advances_after_release")}
            )
            + "\n"
        )
    return {"metrics": metrics, "table": table, "out_dir": result.out_dir if out_dir else None}
