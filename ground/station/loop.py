"""The station's real-time loop: the ground node ticking at ``T_s / r_p`` of the host's
monotonic clock, over a serial port.

One thread. Between ticks the loop waits in ``select`` on the radio port with a timeout to the
next tick instant; bytes are read (and stamped, :meth:`GroundNode.radio_in`) as soon as they
arrive, after the ground node was advanced to that instant. At a tick instant the ground node
runs the tick (release, reconstruction, controller, transmitter) and the command frame is written
at once; the bookkeeping (lateness, supervision, telemetry, commands from outside) comes after
the write, so it does not delay the frame. The tick's *lateness* is the instant its work began
minus its scheduled instant; its *cost* is the time from there to the frame written.

Real-time discipline, as far as Python allows: the garbage collector is frozen and disabled for
the run (its full passes stalled the HIL bridges for up to 0.2 s, docs/benchmarks.md), the
lateness and cost samples go into preallocated arrays, and every import happens before the
first tick. The ground node's own per-tick log (lists of small arrays) is what the record is
made of.
"""

from __future__ import annotations

import math
import os
import time
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from ground.node.estimation import EstimatorStage
from ground.node.ground_node import GroundNode
from ground.protocol.core import RX_FLAG_COMPLETE
from ground.protocol.pacing import Pacer, wait_readable
from ground.station.inputs import StationInputs, link_delays_s
from ground.station.port import read_available
from ground.station.realtime import no_gc
from ground.station.signing import StationSigning, TimestampStore
from ground.station.supervision import LinkSupervisor
from ground.station.switching import StationSwitching

__all__ = ["Output", "Station", "StationOptions", "StationRun", "quantiles_s"]

Array = NDArray[np.float64]

_READ_CHUNK = 4096
#: Longest wait in select, so that a stop request is honoured promptly [s].
_MAX_WAIT_S = 0.05
#: Silence that ends the discarding of stale input at the start, and its longest duration [s].
_DRAIN_QUIET_S = 0.02
_DRAIN_MAX_S = 0.2
#: Units of the estimator's propagation run after each tick's frame (a cycle of 14 ticks needs
#: 15: the sigma points and one per tick; the release finishes the rest).
_IDLE_UNITS = 1
#: Ticks kept for the running p99 of the telemetry.
_P99_WINDOW = 2000


class Output(Protocol):
    """Where telemetry and events go (JSON lines, console, zenoh, MAVLink)."""

    def telemetry(self, msg: dict[str, Any]) -> None:
        """One telemetry message (once per measurement cycle).

        Parameters
        ----------
        msg : dict
            Strict-JSON-able fields (``t_s``, ``y``, ``u``, ... see ``docs/station.md``).
        """
        ...

    def event(self, msg: dict[str, Any]) -> None:
        """One event.

        Parameters
        ----------
        msg : dict
            ``{"t_s", "event", "message", "node"}``.
        """
        ...

    def close(self) -> None:
        """Release the output (idempotent)."""
        ...


@dataclass(frozen=True)
class StationOptions:
    """How the station runs.

    Attributes
    ----------
    node_name : str
        Name of the node on the bus and in the record.
    late_bound_s : float
        A tick that starts later than this after its instant is counted and raised as an event.
    link_loss_cycles : int
        Measurement cycles without a complete one that make a link loss.
    omega_profile : callable or None
        External command ``ω(t)`` (deviation) from ``release_s`` on, e.g. the climb of §5.4.
    release_s : float
        Station time at which ``omega_profile`` starts, s.
    start_grace_s : float
        Time for the first complete cycle before a ``link_not_up`` event, s.
    """

    node_name: str = "node"
    late_bound_s: float = 1e-3
    link_loss_cycles: int = 3
    omega_profile: Callable[[float], Any] | None = None
    release_s: float = 0.0
    start_grace_s: float = 2.0


@dataclass
class StationRun:
    """What a run did (the record is made from it).

    Attributes
    ----------
    gnode : GroundNode
        The ground node, with its per-tick log (station time, s).
    lateness_s, cost_s : ndarray
        Per tick: lateness and tick-path cost, s.
    idle_s : ndarray
        Per tick: time of the estimator's work after the frame (:meth:`EstimatorStage.idle`;
        zeros without a staging estimator), s.
    events : list of dict
        Every event, in order.
    telemetry_count : int
        Telemetry messages published.
    down_frames : list of (float, bytes)
        Command frames written, with their station instants.
    bytes_in, frames_dropped : int
        Bytes read; command frames the port did not take (nobody reading).
    t0_monotonic_s : float
        ``time.monotonic()`` at station time 0 (to align with a plant-side record).
    stop : str
        Why the run ended.
    late_ticks : int
        Ticks later than the bound.
    link : dict
        Final link state (:class:`~ground.station.supervision.LinkState`).
    signing : dict
        ``{"signed", "link_id", "first_timestamp", "next_timestamp", "state_file",
        "key_file"}`` of the command link (MAVLink 2 signing, :mod:`ground.station.signing`).
    """

    gnode: GroundNode
    lateness_s: Array
    cost_s: Array
    idle_s: Array = field(default_factory=lambda: np.zeros(0))
    events: list[dict[str, Any]] = field(default_factory=list)
    telemetry_count: int = 0
    down_frames: list[tuple[float, bytes]] = field(default_factory=list)
    bytes_in: int = 0
    frames_dropped: int = 0
    t0_monotonic_s: float = 0.0
    stop: str = ""
    late_ticks: int = 0
    link: dict[str, Any] = field(default_factory=dict)
    signing: dict[str, Any] = field(default_factory=dict)


def quantiles_s(samples: Array) -> dict[str, float | None]:
    """p50, p99 and max of a sample (None for an empty one).

    Parameters
    ----------
    samples : ndarray
        Durations, s.

    Returns
    -------
    dict
        ``{"p50_s", "p99_s", "max_s"}``.

    Examples
    --------
    >>> quantiles_s(np.array([0.0, 1.0, 2.0]))["p50_s"]
    1.0
    """
    if samples.size == 0:
        return {"p50_s": None, "p99_s": None, "max_s": None}
    p50, p99 = np.percentile(samples, [50.0, 99.0])
    return {"p50_s": float(p50), "p99_s": float(p99), "max_s": float(samples.max())}


class _Override:
    """The controller, with the station's stop: after ``stop`` the commands are the node's
    safe values (``Δu = u_safe − ū``), held until the end of the run."""

    def __init__(self, controller: Any, u_bar: Array, u_safe: Array) -> None:
        self._ctrl = controller
        self._hold = np.asarray(u_safe, dtype=float) - u_bar
        self.stopped = False

    def step(self, psi_dev: Array, omega: Array) -> Array:
        du = self._ctrl.step(psi_dev, omega)
        return self._hold if self.stopped else du


class Station:
    """The live ground station of one node (see module docstring).

    Parameters
    ----------
    inputs : StationInputs
        Node description, controller file and operating point (checked).
    controller : object
        The controller runtime (``step(psi_dev, omega) -> du``) ticking at ``cfg.sub_s``.
    fd : int
        Non-blocking file descriptor of the radio port.
    options : StationOptions
        Bounds, names, command profile.
    outputs : sequence of Output
        Telemetry and event sinks.
    commands : deque, optional
        Commands from outside (``{"omega": [...]}``, ``{"stop": true}``, ``{"trim": [vx, vz]}``),
        appended by another thread (a zenoh subscriber); the loop takes them after a tick.
    clock : callable
        Monotonic clock, s.
    switching : StationSwitching, optional
        The switching supervisor over a bank (:mod:`ground.station.switching`); ``controller``
        is then its supervisor, which the ground node also tells the cycle starts and the link
        state. None (default): one controller, trim requests are rejected.
    estimator : EstimatorStage, optional
        The ground node's state estimator (:func:`ground.node.estimation.estimator_stage`);
        None (default): released vectors go to the reconstruction as they arrived.
    signing : StationSigning, optional
        Sign the command frames with this key, timestamps from ``first_timestamp`` on, stored in
        its state file while running and at the end (:mod:`ground.station.signing`). None
        (default): unsigned commands, for a board without signing code (the Uno).
    """

    def __init__(
        self,
        inputs: StationInputs,
        controller: Any,
        fd: int,
        options: StationOptions,
        outputs: Sequence[Output] = (),
        commands: deque[dict[str, Any]] | None = None,
        clock: Callable[[], float] = time.monotonic,
        switching: StationSwitching | None = None,
        estimator: EstimatorStage | None = None,
        signing: StationSigning | None = None,
    ) -> None:
        self.inputs = inputs
        self.signing = signing
        self._ts_store = (
            TimestampStore(signing.state) if signing is not None and signing.state else None
        )
        self.switching = switching
        self.estimator = estimator
        self.cfg = inputs.cfg
        self.opts = options
        self._fd = fd
        self._outputs = list(outputs)
        self.commands: deque[dict[str, Any]] = commands if commands is not None else deque()
        self._clock = clock
        safe = np.array([c.safe for c in self.cfg.commands], dtype=float)
        self._ctrl = _Override(controller, inputs.u_bar, safe)
        self._omega_ext = np.zeros(inputs.n_omega)
        self._omega_zero = np.zeros(inputs.n_omega)
        self.sup = LinkSupervisor(
            self.cfg.uplink_cycle_s(), options.link_loss_cycles, options.start_grace_s
        )
        self._cycle_ticks = max(round(self.cfg.uplink_cycle_s() / self.cfg.sub_s), 1)
        self._stop_reason = ""
        # τ_ψ (design) + guard: the part of the measured signals' delay the scheme fixes
        self._tau_up_s = link_delays_s(self.cfg)[1] + self.cfg.guard_s
        self._rel_late_s = 0.0
        self._rel_complete = False

    # -- commands and outputs ----------------------------------------------------------------
    def _omega(self, t_s: float) -> Array:
        prof = self.opts.omega_profile
        base = self._omega_zero
        if prof is not None and t_s >= self.opts.release_s:
            base = np.asarray(prof(t_s - self.opts.release_s), dtype=float)
        return base + self._omega_ext  # a new array: the ground node's log keeps it

    def _emit(self, run: StationRun, events: list[dict[str, Any]]) -> None:
        for ev in events:
            ev.setdefault("node", self.opts.node_name)
            run.events.append(ev)
            for out in self._outputs:
                out.event(ev)

    def _take_commands(self, run: StationRun, t_s: float) -> None:
        while self.commands:
            cmd = self.commands.popleft()
            if cmd.get("stop") is True:
                if not self._ctrl.stopped:
                    self._ctrl.stopped = True
                    self._emit(
                        run,
                        [
                            {
                                "t_s": round(t_s, 6),
                                "event": "stop",
                                "message": "stop requested: commands held at the node's safe "
                                "values",
                            }
                        ],
                    )
            elif "trim" in cmd:
                if self.switching is None:
                    self._emit(
                        run,
                        [
                            _ev(
                                t_s,
                                "refused",
                                "trim request refused: the station runs no bank "
                                "(wnc station run --bank)",
                            )
                        ],
                    )
                elif self._ctrl.stopped:
                    self._emit(run, [_ev(t_s, "refused", "trim request refused: stopped")])
                else:
                    self._emit(run, self.switching.request(cmd["trim"], t_s))
            elif "invalid" in cmd:
                self._emit(run, [_ev(t_s, "bad_command", f"command rejected: {cmd['invalid']}")])
            elif "omega" in cmd:
                self._omega_ext[:] = cmd["omega"]  # length and values checked on receipt
                self._emit(
                    run,
                    [
                        {
                            "t_s": round(t_s, 6),
                            "event": "command",
                            "message": f"external command omega = {list(cmd['omega'])}",
                        }
                    ],
                )

    def _telemetry(self, run: StationRun, t_s: float, n_ticks: int) -> dict[str, Any]:
        log = run.gnode.log
        lo = max(n_ticks - _P99_WINDOW, 0)
        window = run.lateness_s[lo:n_ticks]
        p99 = float(np.percentile(window, 99.0)) if window.size else None
        link = self.sup.link
        fresh = self._rel_complete and not log.stale[-1]
        return {
            "node": self.opts.node_name,
            "t_s": round(t_s, 6),
            "y": [float(v) for v in log.psi_r[-1]],
            "u": [float(v) for v in log.u[-1]],
            "omega": [float(v) for v in log.omega[-1]],
            # the scheme's sample-to-use delay while it holds (docs/station.md, "Delays"); the
            # command link's needs the plant's receiver, which the radio link does not report
            "delay_up_s": self._tau_up_s if fresh else None,
            "delay_up_late_s": round(self._rel_late_s, 6) if fresh else None,
            "delay_down_s": None,
            "incomplete_up": link.incomplete,
            "complete": link.complete,
            "incomplete_down": None,
            "tick_late_p99_s": p99,
            "late_ticks": run.late_ticks,
            "link": link.state,
            "rejected": link.rejected,
            "resyncs": link.resyncs,
            "stopped": self._ctrl.stopped,
            "controller": self.inputs.name if self.switching is None else self.switching.active,
            "estimator": "none" if self.estimator is None else self.estimator.kind,
        }

    # -- the loop ----------------------------------------------------------------------------
    def run(self, duration_s: float | None) -> StationRun:
        """Run until ``duration_s`` (None: until interrupted) or the port closes.

        A ``KeyboardInterrupt`` (^C, or SIGTERM mapped to it by the CLI) ends the run cleanly:
        the returned record holds everything up to that instant.

        Parameters
        ----------
        duration_s : float or None
            Run time, s.

        Returns
        -------
        StationRun
        """
        cfg = self.cfg
        sub_s = cfg.sub_s
        n_cap = (math.ceil(duration_s / sub_s) + 16) if duration_s is not None else 1 << 16
        inputs = self.inputs
        gnode = GroundNode(
            cfg,
            self._ctrl,
            inputs.psi_bar,
            inputs.u_bar,
            self._omega,
            t0_s=0.0,
            record=True,
            estimator=self.estimator,
            supervisor=None if self.switching is None else self.switching.sup,
            key=None if self.signing is None else self.signing.key,
            sign_timestamp=None if self.signing is None else self.signing.first_timestamp,
        )
        run = StationRun(gnode, np.zeros(n_cap), np.zeros(n_cap), np.zeros(n_cap))
        log = gnode.log
        sup = self.sup
        self._drain()
        with no_gc():
            self._loop(run, duration_s)
        n = len(log.t_tick)
        run.lateness_s = run.lateness_s[:n]
        run.cost_s = run.cost_s[:n]
        run.idle_s = run.idle_s[:n]
        run.stop = self._stop_reason
        run.link = sup.link.to_json()
        self._store_timestamp(run, log.t_tick[-1] if n else 0.0, final=True)
        sg = self.signing
        run.signing = {
            "signed": sg is not None,
            "link_id": cfg.downlink_id if sg is not None else None,
            "first_timestamp": sg.first_timestamp if sg is not None else None,
            "next_timestamp": gnode.sign_timestamp,
            "state_file": str(sg.state) if sg is not None and sg.state else None,
            "key_file": str(sg.key_file) if sg is not None and sg.key_file else None,
        }
        return run

    def _store_timestamp(self, run: StationRun, t_s: float, final: bool = False) -> None:
        """Store the next signing timestamp when due (MAVLink: at least once a minute)."""
        ts = run.gnode.sign_timestamp
        if self._ts_store is None or ts is None:
            return
        problem = self._ts_store.save(ts, t_s, force=final)
        if problem:
            self._emit(run, [_ev(t_s, "signing_state", problem)])

    def _loop(self, run: StationRun, duration_s: float | None) -> None:
        gnode = run.gnode
        log = gnode.log
        sub_s = self.cfg.sub_s
        perf = time.perf_counter
        late_bound = self.opts.late_bound_s
        sup = self.sup
        n_done = 0  # ticks accounted for
        n_rel = 0  # releases accounted for
        next_late_event_s = -math.inf
        late_since_event = 0
        n_grow = run.lateness_s.size
        pacer = Pacer(self._fd, duration_s, self._clock, max_wait_s=_MAX_WAIT_S)
        run.t0_monotonic_s = pacer.start()
        try:
            while True:
                if pacer.expired(pacer.now_s()):
                    self._stop_reason = "duration"
                    break
                ready, now = pacer.wait_until((n_done + 1) * sub_s)
                c0 = perf()
                data: bytes | None = b""
                if ready:
                    data = self._read()
                    if data is None:
                        self._stop_reason = "radio port closed"
                        self._emit(run, [_ev(now, "port_closed", "the radio port was closed")])
                        break
                out = gnode.advance(now)
                for t_f, frame in out.radio:
                    self._write(run, t_f, frame)
                if data:
                    gnode.radio_in(data)
                    run.bytes_in += len(data)
                n_ticks = len(log.t_tick)
                if n_ticks == n_done:
                    continue
                c1 = perf()
                # -- after the frame: bookkeeping of the ticks just run --
                if n_ticks > run.lateness_s.size:  # no duration: grow (rarely)
                    run.lateness_s = np.concatenate([run.lateness_s, np.zeros(n_grow)])
                    run.cost_s = np.concatenate([run.cost_s, np.zeros(n_grow)])
                    run.idle_s = np.concatenate([run.idle_s, np.zeros(n_grow)])
                for i in range(n_done, n_ticks):
                    late = now - log.t_tick[i]
                    run.lateness_s[i] = late
                    if late > late_bound:
                        run.late_ticks += 1
                        late_since_event += 1
                run.cost_s[n_ticks - 1] = c1 - c0
                while n_rel < len(log.releases):
                    t_r, _, _, flags = log.releases[n_rel]
                    self._rel_late_s = now - t_r
                    self._rel_complete = bool(flags & RX_FLAG_COMPLETE)
                    self._emit(run, sup.on_release(t_r, bool(flags & RX_FLAG_COMPLETE)))
                    n_rel += 1
                self._emit(run, sup.check(now))
                if late_since_event and now >= next_late_event_s:
                    self._emit(
                        run,
                        [
                            _ev(
                                now,
                                "late_ticks",
                                f"{late_since_event} tick(s) started more than "
                                f"{late_bound * 1e3:g} ms late (worst so far "
                                f"{float(run.lateness_s[:n_ticks].max()) * 1e3:.2f} ms)",
                            )
                        ],
                    )
                    late_since_event = 0
                    next_late_event_s = now + 1.0
                if self.commands:
                    self._take_commands(run, now)
                if self.switching is not None:
                    self._emit(run, self.switching.new_events())
                if n_ticks // self._cycle_ticks != n_done // self._cycle_ticks:
                    self._emit(run, sup.on_counters(now, gnode.counters()))
                    self._store_timestamp(run, now)
                    msg = self._telemetry(run, now, n_ticks)
                    run.telemetry_count += 1
                    for o in self._outputs:
                        o.telemetry(msg)
                n_done = n_ticks
                if self.estimator is not None:
                    # the UKF's next propagation, a little after each tick's frame (its whole
                    # step on the release tick would not fit one tick)
                    i0 = perf()
                    if self.estimator.idle(_IDLE_UNITS):
                        run.idle_s[n_ticks - 1] = perf() - i0
        except KeyboardInterrupt:
            self._stop_reason = "interrupted"

    def _drain(self) -> None:
        """Discard what the port delivers until it has been silent for ``_DRAIN_QUIET_S`` (at
        most ``_DRAIN_MAX_S``): frames queued before the start (in the radio module or a
        bridge) belong to no cycle this run will release, and made the receiver re-lock dozens
        of times on a backlog."""
        t_end = self._clock() + _DRAIN_MAX_S
        while self._clock() < t_end:
            if not wait_readable(self._fd, _DRAIN_QUIET_S) or not self._read():
                return

    def _read(self) -> bytes | None:
        """Bytes waiting on the port (b"" if none), None if the port was closed (hang-up)."""
        return read_available(self._fd, _READ_CHUNK)

    def _write(self, run: StationRun, t_s: float, frame: bytes) -> None:
        run.down_frames.append((t_s, frame))
        try:
            n = os.write(self._fd, frame)
        except BlockingIOError:
            n = 0
        except OSError:
            n = 0
        if n < len(frame):
            run.frames_dropped += 1


def _ev(t_s: float, kind: str, message: str) -> dict[str, Any]:
    return {"t_s": round(t_s, 6), "event": kind, "message": message}
