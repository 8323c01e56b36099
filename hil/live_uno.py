"""The plant side in real time on the simulated Uno (``wnc node emulate PLANT --board uno-sim``).

The Uno's HIL image (``build/firmware/uno-<plant>-hil.elf``) runs on simavr
(:class:`hil.board_node.BoardNode`, the lockstep board of the co-simulation) paced to the host's
monotonic clock like a crystal: simulated instant ``s`` is host instant ``t0 + s``
(:class:`ground.protocol.pacing.Pacer`), whatever a run of simavr costs. The board runs ahead
of the clock by up to ``lead_s`` (1 ms; a run starts when half of it is used up), so that

- each radio frame the board sends is known before its instant and is written to the port when
  its last byte leaves the board's UART (held until then), not when a run that produced it
  happened to end (the runs cost 15-50 % of real time: written at their end, the uplink's
  arrival instants jittered by a run's cost and the station's clock lock with them);
- radio bytes read at host instant ``t`` enter the board's UART at simulated ``t + lead_s``,
  never in its past: the radio input has a fixed latency of ``lead_s`` (an XBee in transparent
  mode buffers for longer) instead of one that varied with the host (bytes entered at wherever
  the last run had left the board, and the board's receiver locked to those instants).

The lead is a trade: longer, the runs are fewer (each wake costs ~0.1 ms of Python); shorter,
the command link's constant is smaller. At 1 ms that constant (radio 2.5 ms, the frame's UART
time into the board ~1.2 ms, the lead) stays below one tick of 5 ms, so the board's actual
release stays within one tick of the co-simulation's, the premise of the trajectory tolerance
(``scenarios/live_climb.py``); at 2 ms it did not (5.7 ms measured). The loop cost 0.40 s of
CPU per second at 1 ms, 0.37 s at 2 ms (the board alone on a pty, ``SCHED_FIFO``, machine
loaded by a test run; docs/benchmarks.md).

Inside, the board advances in simulated time only, in steps of at most ``slice_s`` (a grid that
holds every tick instant) and to each instant a frame it is sending completes, so its reports
reach the plant model and the sensor values reach the board at simulated instants that do not
depend on the host's speed. A board that fell behind (a stall of the host) catches up in steps
of ``lead_s`` between looks at the port; its frames then go out late (``write_late`` in the
summary) and per tick the lateness is how far behind the clock it passed the tick (0 when
ahead).

The Uno has one UART for the radio and the bench link (``firmware/app``'s demultiplexer splits
them): what the board transmits is split (:class:`hil.bench_link.StreamSplitter`, inside
``BoardNode``) into radio frames, written to the radio port at their instants, and the bench report
(ACTUATORS, STATUS), which drives the plant model; radio bytes read from the port enter the
board's UART ``lead_s`` after the instant they were read, and the sensor values go in as bench
SENSORS frames on the same line, as on the bench.

Plant timing: the actuator values of tick ``k`` (its report arrives ≈ 3 ms after the tick, the
uplink frame going first) are held from ``t_k`` on (RK4, step ``dt_s``, as
:class:`emulator.node.realtime.RealtimePlantSide`); as soon as they are known, the plant state
at the next tick ``ψ(x(t_{k+1}))`` goes into the UART, so that the board holds the values of its
tick instant when the tick comes, unless the shared line was too busy (counted:
``sensors_late``; the firmware samples only at a cycle start, ``wnc_main.c``). The plant stands
at ``x0`` until the board leaves its safe state, as with the host build.

What the board does not report: its receiver's cycle number and scheduled release instant
``R_c`` (the STATUS frame carries the low byte of the release count only). The cycles come
from a shadow of the board's receiver: the same C receiver (:class:`ground.protocol.core.
Receiver`, the node description's command link) on the host, fed the same radio bytes at the
instant their last byte has entered the board and ticked at the board's tick instants, so it
locks, releases and resynchronizes on the same frames; each board release gets the cycle of
the shadow's release at the same tick (:func:`number_releases`; across a link loss the two
may release different counts, their stamps differing by the board's main-loop latency).
Neither counting releases from the first frame nor dividing the time between releases by the
cycle survives a resynchronization that moves the lock by whole cycles (a stall of ~0.1 s
does). Each release also gets the shadow's scheduled instant ``R_c`` (the board's, up to its
main-loop latency: its frame stamps are its main loop's, the shadow's the instant the last
byte entered the UART); the actual release, the first board tick at or after ``R_c``, is the
tick instant. The scheduled instant is what the command link's delay is measured to, as with
the host build (``scenarios/live_climb.py``): the actual one moves by a whole tick whenever
``R_c``'s sub-millisecond jitter crosses a board tick, which depends only on the arbitrary
phase between the station's and the board's tick grids.

The Uno image has no signing code (issue 12): a signed command frame is dropped by its decoder.
The loop checks the radio bytes for MAVLink 2 signed WNC frames (valid CRC) and stops with
:attr:`PlantSideRun.stop` = ``"signed commands"`` rather than let every command vanish.
"""

from __future__ import annotations

import math
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from emulator.node.realtime import PlantModel, PlantSideRun, RealtimePlantSide
from ground.node.ground_node import link_configs
from ground.node.interface import NodeOutput
from ground.protocol.core import Decoder, Receiver
from ground.protocol.node_config import NodeConfig
from ground.protocol.pacing import Pacer, next_grid_s, steps_per_tick, wait_readable
from hil.avr_board import BoardCrashError
from hil.bench_link import StreamSplitter
from hil.board_node import BoardNode, firmware_elf
from hil.realtime import realtime_section

__all__ = ["SIGNED_STOP", "SimUnoPlantSide", "SimUnoRun", "number_releases", "sim_uno_record"]

#: :attr:`PlantSideRun.stop` when the radio carries signed commands the Uno cannot verify.
SIGNED_STOP = "signed commands"
_READ_CHUNK = 4096
_MAVLINK2_INCOMPAT_SIGNED = 0x01
_EPS_S = 1e-9
#: How far the simulated board may run ahead of the host's clock: the fixed latency of its
#: radio input (module docstring) [s].
LEAD_S = 1e-3
#: A board this far past a byte's instant (cycle rounding of a run's end) is not late [s].
_INPUT_SLACK_S = 1e-6
_TICK_WRAP = 1 << 32


@dataclass
class SimUnoRun(PlantSideRun):
    """A plant-side run on the simulated Uno: :class:`PlantSideRun` and the board's extras.

    Attributes
    ----------
    t, x, u, released, incomplete, releases, safe, up_frames, lateness_s : list
        As :class:`~emulator.node.realtime.PlantSideRun` (``releases``: the cycle numbered by
        the shadow receiver, ``R_c`` NaN).
    t_release_s, t0_monotonic_s, stop, bytes_in : float or None, float, str, int
        As :class:`~emulator.node.realtime.PlantSideRun`.
    bad_signature, counters : list, dict
        As :class:`~emulator.node.realtime.PlantSideRun`: empty (the Uno has no signing code).
    sensors_late : int
        Sensor vectors whose last byte entered the board after the tick they were meant for
        (that tick used the previous vector).
    sensors_skipped : int
        Sensor vectors not sent because the previous one was still entering the board.
    rx_overflow_bytes : int
        Radio bytes the simulated UART's input queue refused (a flood faster than the line).
    signed_frames : int
        MAVLink 2 signed frames of the command link seen on the radio.
    first_cycle : int or None
        Cycle of the first command frame handed to the board (None: none arrived).
    slices : int
        Runs of the simulated MCU.
    tick_passed_late_s : list of float
        Per board tick ``k`` (index ``k - 1``): how long after ``k T_s/r_p`` the step that
        passed it ended, 0 when the board passed it ahead of the host's clock (the tick's
        lateness: nothing of the tick leaves the board before its instant).
    write_late_s : list of float
        Per radio frame of the board: how long after the instant its last byte left the
        board's UART it was written to the port.
    inputs_late : int
        Reads whose bytes found the board already past their instant (``t + lead_s``): they
        entered it late, by at most :attr:`input_late_max_s`.
    input_late_max_s : float
        The largest such lateness, s.
    """

    sensors_late: int = 0
    sensors_skipped: int = 0
    rx_overflow_bytes: int = 0
    signed_frames: int = 0
    first_cycle: int | None = None
    slices: int = 0
    tick_passed_late_s: list[float] = field(default_factory=list)
    write_late_s: list[float] = field(default_factory=list)
    inputs_late: int = 0
    input_late_max_s: float = 0.0


class SimUnoPlantSide(RealtimePlantSide):
    """Plant model + the Uno's HIL image on simavr on a radio port, in real time.

    Parameters
    ----------
    cfg : NodeConfig
        Node description the image was built from.
    plant : PlantModel
        The plant integrated between ticks.
    x0 : array_like
        Initial state (the stand).
    dt_s : float
        Plant step; must divide ``T_s / r_p``.
    fd : int
        Non-blocking file descriptor of the radio port.
    elf : pathlib.Path, optional
        Image (default ``build/firmware/uno-<plant>-hil.elf``).
    xi : array_like, optional
        Constant disturbance (default zeros).
    slice_s : float
        Longest simulated step of the MCU (the plant model sees the board's reports at this
        resolution at worst); must divide ``T_s / r_p``.
    clock : callable
        Monotonic clock, s.
    lead_s : float
        How far the board runs ahead of the clock, the fixed latency of its radio input, s
        (> 0).
    wait : callable
        ``wait(fd, timeout_s) -> readable`` (:func:`~ground.protocol.pacing.wait_readable`;
        a test passes one that moves a fake clock).

    Raises
    ------
    ValueError
        If ``dt_s`` or ``slice_s`` does not divide the node tick, or ``lead_s`` is not
        positive.
    FileNotFoundError
        If the image or the simavr harness is missing (``make build``).
    """

    def __init__(
        self,
        cfg: NodeConfig,
        plant: PlantModel,
        x0: ArrayLike,
        dt_s: float,
        fd: int,
        elf: Path | None = None,
        xi: ArrayLike | None = None,
        slice_s: float = 1e-3,
        clock: Callable[[], float] = time.monotonic,
        lead_s: float = LEAD_S,
        wait: Callable[[int, float], bool] = wait_readable,
    ) -> None:
        super().__init__(cfg, plant, x0, dt_s, fd, xi, clock)
        if not lead_s > 0:
            raise ValueError(f"lead {lead_s} s must be positive")
        self.lead_s = lead_s
        self._wait = wait
        self.slice_s = cfg.sub_s / steps_per_tick(slice_s, cfg.sub_s, "slice")
        self.elf = elf if elf is not None else firmware_elf("uno", cfg.plant)
        if not self.elf.exists():
            raise FileNotFoundError(
                f"the Uno image {self.elf} is missing; build it with `make firmware-app`"
            )
        #: the simulated board (its time starts when :meth:`run` starts the loop)
        self.board = BoardNode(cfg, "uno", self.elf)
        # The board's command receiver, once more on the host (module docstring).
        self._shadow = Receiver(link_configs(cfg)[1], round(cfg.guard_s * cfg.tick_hz))
        self._shadow_cycles: list[tuple[float, int, float]] = []
        # the board's radio frames until their instants: (due, record stamp, frame)
        self._held: deque[tuple[float, float, bytes]] = deque()
        self._pacer = Pacer(fd, None, clock, wait)  # replaced by run()'s

    def run(self, duration_s: float | None) -> SimUnoRun:
        """Run until ``duration_s`` (None: until interrupted), the port closes, the firmware
        crashes or signed commands arrive.

        Parameters
        ----------
        duration_s : float or None
            Run time, s.

        Returns
        -------
        SimUnoRun
            Everything up to the end (:func:`~emulator.node.realtime.plant_record` makes its
            arrays, :func:`sim_uno_record` the figures only this plant side has).
        """
        board = self.board
        rec = SimUnoRun()
        with realtime_section():
            self._run_board(rec, board, Pacer(self._fd, duration_s, self._clock, self._wait))
        rec.sensors_skipped = board.sensor_vectors_skipped
        rec.releases = number_releases(rec.releases, self._shadow_cycles, self.cfg.sub_s)
        return rec

    def _run_board(self, rec: SimUnoRun, board: BoardNode, pacer: Pacer) -> None:
        """The paced loop (module docstring): the board runs up to ``lead_s`` ahead of the
        monotonic clock, its radio frames are held to their instants, bytes read at ``t``
        enter its UART at ``t + lead_s``."""
        lead_s = self.lead_s
        state = _PlantState(self.x0.copy(), np.asarray([c.safe for c in self.cfg.commands]))
        board.sensors_in(self.plant.measured(state.x).tolist())
        down = _DownlinkWatch(self.cfg.downlink_id)
        self._pacer = pacer
        held = self._held
        rec.t0_monotonic_s = pacer.start()
        try:
            while True:
                if pacer.expired(pacer.now_s()):
                    rec.stop = "duration"
                    return
                # wake when a held frame is due, or when half the lead is used up
                wake = board.time_s - 0.5 * lead_s
                if held and held[0][0] < wake:
                    wake = held[0][0]
                ready, now = pacer.wait_until(wake)
                self._write_due(rec)  # first: a run would delay the frames
                if ready:
                    data = self._read()
                    if data is None:
                        rec.stop = "radio port closed"
                        return
                    if data and not self._radio_in(rec, board, state, down, data, now):
                        rec.stop = SIGNED_STOP
                        return
                # ahead to now + lead, in steps of at most one lead (a board that fell behind
                # catches up between looks at the port, so bytes still get their instant)
                self._advance(rec, board, state, min(now, board.time_s) + lead_s)
                self._write_due(rec)
        except KeyboardInterrupt:
            rec.stop = "interrupted"
        except BoardCrashError as exc:
            rec.stop = f"firmware crashed ({exc})"

    def _radio_in(
        self,
        rec: SimUnoRun,
        board: BoardNode,
        state: _PlantState,
        down: _DownlinkWatch,
        data: bytes,
        now: float,
    ) -> bool:
        """Bytes read at loop time ``now`` into the board's UART at ``now + lead_s``; False if
        they carry signed command frames (the Uno cannot verify them)."""
        rec.bytes_in += len(data)
        down.push(data, rec)
        if rec.signed_frames:
            return False
        t_in = now + self.lead_s
        self._advance(rec, board, state, t_in)
        behind = board.time_s - t_in
        if behind > _INPUT_SLACK_S:  # the board had run past the bytes' instant
            rec.inputs_late += 1
            rec.input_late_max_s = max(rec.input_late_max_s, behind)
        try:
            board.radio_in(data)
            # the shadow receiver takes them when their last byte is in the board
            t_last = board.line_free_s(board.radio_uart)
            self._shadow.push_bytes(round(t_last * self.cfg.tick_hz) % _TICK_WRAP, data)
        except ValueError:
            rec.rx_overflow_bytes += len(data)  # as a UART overrun: the bytes are lost
        return True

    def _advance(self, rec: SimUnoRun, board: BoardNode, state: _PlantState, t_s: float) -> None:
        """Run the board to simulated ``t_s`` in steps: the slice grid (which holds every tick
        instant) and each instant a frame the board is sending completes, so that its reports
        reach the plant model, and the sensor values the board, at simulated instants that do
        not depend on the host's speed."""
        slice_s = self.slice_s
        # a run moves the board by whole CPU cycles: closer than half a cycle is there
        half_cycle_s = 0.5 / board.board.freq_hz
        while board.time_s < t_s - half_cycle_s:
            step = min(t_s, next_grid_s(board.time_s + half_cycle_s, slice_s))
            t_out = board.next_output_s()
            if t_out is not None and t_out < step:
                step = t_out
            self._step(rec, board, state, step)

    def _step(self, rec: SimUnoRun, board: BoardNode, state: _PlantState, t_s: float) -> None:
        """Run the board to ``t_s``; hold its radio frames, apply its reports to the plant."""
        out = board.advance(t_s)
        rec.slices += 1
        sub_s = self.cfg.sub_s
        done = self._pacer.now_s()
        # ticks the board passed in this step (counted from where it is, which is the target
        # rounded to a CPU cycle: from the target, a tick a few ns after it was lost when the
        # cycle fell past it), and how far behind the host's clock it was
        k_last = math.floor((board.time_s + 0.5 / board.board.freq_hz) / sub_s)
        for k in range(len(rec.tick_passed_late_s) + 1, k_last + 1):
            t_k = k * sub_s
            rec.tick_passed_late_s.append(max(done - t_k, 0.0))
            now_ticks = round(t_k * self.cfg.tick_hz) % _TICK_WRAP
            released = self._shadow.tick(now_ticks)
            if released is not None:
                r_c = t_k - ((now_ticks - released.t_release) % _TICK_WRAP) / self.cfg.tick_hz
                self._shadow_cycles.append((t_k, released.cycle, r_c))
        # The uplink frame leaves when its last byte does (held to that instant); the record
        # stamps it with its tick, where the transmitter sampled.
        for t_f, frame in out.radio:
            self._held.append((t_f, math.floor(t_f / sub_s + _EPS_S) * sub_s, frame))
        if out.actuators:
            self._apply_reports(rec, board, state, out, done)
        self._send_early(rec, board, state)

    def _write_due(self, rec: SimUnoRun) -> None:
        """Write the held frames whose instant has come; record how late each went out."""
        held = self._held
        now = self._pacer.now_s()
        while held and held[0][0] <= now + _EPS_S:  # a wait may end a rounding error short
            due, stamp, frame = held.popleft()
            self._write_frames(rec, [(stamp, frame)])
            rec.write_late_s.append(now - due)

    def _apply_reports(
        self, rec: SimUnoRun, board: BoardNode, state: _PlantState, out: NodeOutput, done: float
    ) -> None:
        """Record the ticks whose report completed, integrate the plant over them and send the
        next tick's sensor values (unless :meth:`_send_early` sent the same already)."""
        sub_s = self.cfg.sub_s
        status = out.status
        safe = bool(status.safe) if status is not None else True
        incomplete = status.incomplete if status is not None else 0
        last = rec.released[-1] if rec.released else 0
        for (t_a, vals), released in zip(out.actuators, board.released_at_reports, strict=True):
            for n in range(last + 1, released + 1):  # cycles numbered after the run
                rec.releases.append((t_a, n, math.nan))
            last = max(last, released)
            if t_a > state.t_s + _EPS_S and state.flying:  # reports lost: the last values held
                state.x = self._rk4(state.x, state.u, round((t_a - state.t_s) / self.dt_s))
            state.t_s = t_a
            state.u = np.asarray(vals, dtype=float)
            rec.t.append(t_a)
            rec.x.append(state.x)
            rec.u.append(vals)
            rec.released.append(released)
            rec.incomplete.append(incomplete)
            rec.safe.append(safe)
            k = round(t_a / sub_s)
            passed = rec.tick_passed_late_s
            rec.lateness_s.append(passed[k - 1] if 0 < k <= len(passed) else max(done - t_a, 0.0))
            if not state.flying and not safe:
                state.flying = True
                rec.t_release_s = t_a
            if state.flying:
                state.x = self._rk4(state.x, state.u, self._steps)
                state.t_s = t_a + sub_s
        # the state of the next tick goes to the board now, to be there when the tick comes
        k_next = round(out.actuators[-1][0] / sub_s) + 1
        early = state.early_x if state.early_tick == k_next else None
        if early is None or not np.array_equal(early, state.x):
            self._send_sensors(rec, board, state.x, k_next)

    def _send_early(self, rec: SimUnoRun, board: BoardNode, state: _PlantState) -> None:
        """Send the next tick's sensor values as soon as the ACTUATORS frames of the tick under
        way are in, without waiting for its STATUS frame (13 bytes, 0.5 ms at 250 kbit/s): the
        shared line then has more time to carry them before the next tick."""
        vals = board.pending_actuators()
        if vals is None:
            return
        sub_s = self.cfg.sub_s
        k = math.floor(board.time_s / sub_s + _EPS_S)  # the tick whose report is under way
        if state.early_tick == k + 1 or (state.flying and round(state.t_s / sub_s) != k):
            return  # sent already, or a report is missing: the STATUS path decides
        x = (
            self._rk4(state.x, np.asarray(vals, dtype=float), self._steps)
            if state.flying
            else state.x
        )
        state.early_tick, state.early_x = k + 1, x
        self._send_sensors(rec, board, x, k + 1)

    def _send_sensors(self, rec: SimUnoRun, board: BoardNode, x: np.ndarray, k: int) -> None:
        """Sensor values of the plant state ``x`` to the board, for its tick ``k``."""
        skipped = board.sensor_vectors_skipped
        board.sensors_in(self.plant.measured(x).tolist())
        if board.sensor_vectors_skipped > skipped or board.sensors_entered_s > k * self.cfg.sub_s:
            rec.sensors_late += 1


@dataclass
class _PlantState:
    """The plant as the loop integrates it: state ``x`` at ``t_s``, actuators ``u`` held."""

    x: np.ndarray
    u: np.ndarray
    t_s: float = 0.0
    flying: bool = False
    early_tick: int = -1  # the tick the last early sensor vector was for, and its state
    early_x: np.ndarray | None = None


class _DownlinkWatch:
    """Looks at the radio bytes on their way to the board: the first command frame's cycle, and
    signed frames (which the Uno image cannot verify)."""

    def __init__(self, link_id: int) -> None:
        self._split = StreamSplitter()
        self._dec = Decoder()  # no key: a signed frame with a valid CRC counts as bad_signature
        self._link_id = link_id

    def push(self, data: bytes, rec: SimUnoRun) -> None:
        for _, kind, _, frame in self._split.push(data):
            if kind != "radio":
                continue
            if frame[2] & _MAVLINK2_INCOMPAT_SIGNED:
                before = self._dec.counters["bad_signature"]
                self._dec.push(frame)
                rec.signed_frames += self._dec.counters["bad_signature"] - before
            elif rec.first_cycle is None:
                for fr in self._dec.push(frame):
                    if fr.link_id == self._link_id:
                        rec.first_cycle = fr.cycle
                        break


def number_releases(
    releases: list[tuple[float, int, float]],
    shadow: list[tuple[float, int, float]],
    tick_s: float,
) -> list[tuple[float, int, float]]:
    """Cycle numbers and scheduled instants of the board's releases from its shadow receiver's,
    matched by instant.

    Parameters
    ----------
    releases : list of (float, int, float)
        ``(tick instant, n, R_c)`` of the board's n-th release, in order (``R_c`` unknown).
    shadow : list of (float, int, float)
        ``(tick instant, cycle, R_c)`` of each release of the shadow receiver, in order.
    tick_s : float
        Node tick ``T_s / r_p``: a shadow release matches within two ticks (the two stamp the
        same frames up to the board's main-loop latency, well below a tick).

    Returns
    -------
    list of (float, int, float)
        ``(tick instant, cycle, R_c)``; a release without a match follows the one before it,
        with ``R_c`` NaN.

    Examples
    --------
    >>> board = [(0.100008, 1, 0.0), (0.130008, 2, 0.0), (0.160008, 3, 0.0)]
    >>> number_releases(board, [(0.1, 7, 0.0985), (0.135, 8, 0.1305)], 0.005)
    [(0.100008, 7, 0.0985), (0.130008, 8, 0.1305), (0.160008, 9, nan)]
    """
    out: list[tuple[float, int, float]] = []
    j = 0
    for t, n, _ in releases:
        while j < len(shadow) and shadow[j][0] < t - 2.0 * tick_s:
            j += 1  # shadow releases the board did not make
        if j < len(shadow) and shadow[j][0] <= t + 2.0 * tick_s:
            _, cycle, r_c = shadow[j]
            j += 1
        else:
            cycle, r_c = (out[-1][1] + 1 if out else n - 1), math.nan
        out.append((t, cycle, r_c))
    return out


def sim_uno_record(rec: SimUnoRun) -> dict[str, object]:
    """JSON-able figures of a simulated-Uno run for the plant side's summary.

    Parameters
    ----------
    rec : SimUnoRun
        The run.

    Returns
    -------
    dict
        ``sensors_late``, ``sensors_skipped``, ``rx_overflow_bytes``, ``signed_frames``,
        ``first_cycle``, ``slices``, ``inputs_late``, ``input_late_max_s`` and ``write_late``
        (p50, p99, max of :attr:`SimUnoRun.write_late_s`, s; None without frames).
    """
    late = np.asarray(rec.write_late_s, dtype=float)
    write_late = (
        {k: float(np.quantile(late, q)) for k, q in (("p50_s", 0.5), ("p99_s", 0.99))}
        | {"max_s": float(late.max())}
        if late.size
        else None
    )
    return {
        "sensors_late": rec.sensors_late,
        "sensors_skipped": rec.sensors_skipped,
        "rx_overflow_bytes": rec.rx_overflow_bytes,
        "signed_frames": rec.signed_frames,
        "first_cycle": rec.first_cycle,
        "slices": rec.slices,
        "inputs_late": rec.inputs_late,
        "input_late_max_s": rec.input_late_max_s,
        "write_late": write_late,
    }
