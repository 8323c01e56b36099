"""Real-time pieces shared by the real-board bridges (:mod:`hil.serial_link`, :mod:`hil.can_link`).

A real board cannot be advanced in lockstep like the simulated one
(:class:`hil.board_node.BoardNode`): its firmware runs on its own crystal. The bridges therefore
run the co-simulation timeline on the host's monotonic clock (:class:`WallClock`):
``advance(t_s)`` waits until ``t_s`` seconds have passed since the start, then hands over what
the board sent meanwhile, each item stamped with the host instant it arrived.

Actuator values are stamped more precisely than "when the bytes arrived": the STATUS frame that
closes each tick's report carries the board tick the values were computed at
(``wnc_app_bench_report``). :class:`BenchAssembler` maps board ticks to host time with the offset
``min(t_arrival − tick / tick_hz)`` over all reports so far: the report that crossed the link
fastest fixes the offset, so a stamp is the computation instant plus the link's *minimum* latency
(constant), never later than the arrival, and UART or USB queueing jitter does not move it.
"""

from __future__ import annotations

import gc
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any, Protocol

from ground.node.interface import NodeOutput
from ground.protocol.node_config import NodeConfig
from hil.bench_link import BenchCodec, unwrap_count

__all__ = [
    "BenchAssembler",
    "FrameSource",
    "HilLinkError",
    "Item",
    "RealtimeBoardNode",
    "WallClock",
    "no_data_hint",
    "realtime_section",
    "repeat_until_realtime",
]

_TICK_WRAP = 1 << 32
#: Pause after the collection of :func:`realtime_section` (> the readers' poll periods) [s].
_SETTLE_S = 0.05


class HilLinkError(RuntimeError):
    """A real-board link failed (port missing, permission, no data, disconnect); the message says
    what to check, in plain words."""


def no_data_hint(what: str, timeout_s: float, plant: str, board: str) -> str:
    """The message for a board that sent nothing usable within ``timeout_s``.

    Parameters
    ----------
    what : str
        The link that stayed silent (``"/dev/ttyUSB0"``, ``"CAN channel can0"``).
    timeout_s : float
        How long the bridge waited [s].
    plant, board : str
        Node description and board name, for the flash command of the hint.

    Returns
    -------
    str
    """
    image = f"build/firmware/{board}-{plant}-hil.hex"
    how = (
        f"try `make firmware && wnc flash --board {board} --port PORT {image}`"
        if board in ("uno", "mega2560")
        else f"flash {image} (`make firmware` builds it)"
    )
    return (
        f"no data from the board on {what} within {timeout_s:g} s: is the HIL image flashed? "
        f"{how} (and check the baud rate and the cable)"
    )


@contextmanager
def realtime_section() -> Iterator[None]:
    """Keep the garbage collector's full passes out of a real-time run.

    A full collection walks every tracked object and holds the GIL meanwhile; with the
    controller design (sympy) and the CLI loaded that took up to 0.2 s here, stalling every
    thread of the bridge (measured with ``wnc hil run --scenario quadrotor-climb`` at commit
    3243666: 85 advances more than T_s / r_p late, the board in its safe state; see
    docs/benchmarks.md). Collecting once and freezing the survivors (:func:`gc.freeze`) leaves
    the collector only the run's new objects.
    """
    gc.collect()
    gc.freeze()
    # The collection held the GIL: let the reader threads take the bytes that queued up
    # meanwhile, so that the run does not start with a backlog stamped late.
    time.sleep(_SETTLE_S)
    try:
        yield
    finally:
        gc.unfreeze()


def repeat_until_realtime(
    run_once: Callable[[], tuple[Any, Any]],
    max_stall_s: float,
    attempts: int,
    undisturbed: Callable[[Any], bool] | None = None,
) -> Any:
    """Repeat a real-time run until the host kept real time; for checks that assume it.

    Parameters
    ----------
    run_once : callable
        ``run_once() -> (result, node)``; ``node.stats["late_max_s"]`` is the longest the host
        fell behind the timeline (:class:`RealtimeBoardNode`).
    max_stall_s : float
        A run whose longest stall is below this counts as real time [s].
    attempts : int
        Most runs.
    undisturbed : callable, optional
        ``undisturbed(result) -> bool``: what the protocol itself saw, e.g. no incomplete
        command cycle in the measurement window (a stall shorter than ``max_stall_s`` can still
        delay a frame past its slot).

    Returns
    -------
    object
        The result of the first valid run.

    Raises
    ------
    RuntimeError
        If no attempt was valid (the message lists the stalls).
    """
    stalls = []
    for _ in range(attempts):
        result, node = run_once()
        late = node.stats["late_max_s"]
        if late < max_stall_s and (undisturbed is None or undisturbed(result)):
            return result
        stalls.append(round(late, 4))
    raise RuntimeError(
        f"the host did not keep real time in {attempts} runs (longest stalls {stalls} s)"
    )


class WallClock:
    """The host's monotonic clock, as seconds since :meth:`start` (the timeline's origin).

    Parameters
    ----------
    now_fn : callable
        Monotonic time source in seconds (default :func:`time.monotonic`).
    sleep_fn : callable
        Sleep function (default :func:`time.sleep`).
    """

    def __init__(
        self,
        now_fn: Callable[[], float] = time.monotonic,
        sleep_fn: Callable[[float], None] = time.sleep,
    ) -> None:
        self._now = now_fn
        self._sleep = sleep_fn
        self.t0 = now_fn()

    def start(self) -> None:
        """Make the present instant the timeline's 0."""
        self.t0 = self._now()

    def raw(self) -> float:
        """The clock's raw reading (``now_fn()``), the time base of the frame stamps."""
        return self._now()

    def now_s(self) -> float:
        """Seconds since :meth:`start`."""
        return self._now() - self.t0

    def to_timeline(self, t_host: float) -> float:
        """A raw reading of ``now_fn`` as seconds since :meth:`start`.

        Parameters
        ----------
        t_host : float
            A raw clock reading (:meth:`raw`, or a frame's arrival stamp), in s.

        Returns
        -------
        float
            The same instant on the timeline, in s.
        """
        return t_host - self.t0

    def wait_until(self, t_s: float) -> float:
        """Sleep until ``t_s`` seconds since start (return at once if that has passed).

        Parameters
        ----------
        t_s : float
            Timeline instant to wait for, in s since :meth:`start`.

        Returns
        -------
        float
            How late the call returned [s] (``now − t_s``, >= 0 up to the clock's resolution;
            large values mean the host cannot keep up with real time).
        """
        while True:
            left = t_s - self.now_s()
            if left <= 0.0:
                return -left
            self._sleep(left)


class BenchAssembler:
    """Bench frames from the board (ACTUATORS_k, STATUS) → actuator records and status.

    The same rule as :class:`hil.board_node.BoardNode`: the STATUS frame closes each tick's
    report, the actuator frames before it belong to the same tick; a report with a missing
    actuator frame is dropped (counted in :attr:`incomplete_reports`).

    Parameters
    ----------
    cfg : NodeConfig
        Node description the board's image was built from.
    """

    def __init__(self, cfg: NodeConfig) -> None:
        self.cfg = cfg
        self.codec = BenchCodec(cfg)
        self._names = [c.name for c in cfg.commands]
        self._pending: dict[str, float] = {}
        self._last_tick = -1
        self._offset_s: float | None = None
        self._last_stamp = float("-inf")
        self.reports = 0
        self.incomplete_reports = 0
        self.released = 0
        """The board's release counter, unwrapped from its STATUS frames."""

    def _unwrap(self, tick: int) -> int:
        # The board's 32-bit tick counter wraps (every 4.8 h at 250 kHz): extend it.
        if self._last_tick < 0:
            self._last_tick = tick
            return tick
        wrapped = self._last_tick & ~(_TICK_WRAP - 1) | tick
        if wrapped < self._last_tick - _TICK_WRAP // 2:
            wrapped += _TICK_WRAP
        self._last_tick = max(self._last_tick, wrapped)
        return wrapped

    def push(self, out: NodeOutput, t_arrival_s: float, can_id: int, payload: bytes) -> None:
        """Add one bench frame that arrived at ``t_arrival_s`` (timeline seconds) to ``out``.

        Parameters
        ----------
        out : NodeOutput
            Collects the actuator record (at each STATUS) and the latest status.
        t_arrival_s : float
            Host instant the frame's last byte arrived.
        can_id : int
            Frame identifier.
        payload : bytes
            Frame data.
        """
        decoded = self.codec.decode(can_id, payload)
        if isinstance(decoded, tuple):
            status, tick, released_lsb = decoded
            self.released = unwrap_count(self.released, released_lsb)
            out.status = status
            t_tick_s = self._unwrap(tick) / self.cfg.tick_hz
            offset = t_arrival_s - t_tick_s
            if self._offset_s is None or offset < self._offset_s:
                self._offset_s = offset
            # Never later than the arrival, never before the previous stamp.
            t_stamp = max(t_tick_s + self._offset_s, self._last_stamp)
            self._last_stamp = t_stamp
            self.reports += 1
            if len(self._pending) == len(self._names):
                out.actuators.append((t_stamp, tuple(self._pending[n] for n in self._names)))
            else:
                self.incomplete_reports += 1
            self._pending = {}
        elif decoded is not None:
            self._pending.update(decoded)


#: One received frame: (host instant [s, raw monotonic], kind "radio"/"bench", CAN id, payload).
Item = tuple[float, str, int, bytes]


class FrameSource(Protocol):
    """A link from the board that delivers whole frames stamped with their host arrival instant."""

    #: what the link is, for messages ("/dev/ttyUSB0", "CAN channel can0")
    name: str

    def take(self, until_raw_s: float) -> list[Item]:
        """Frames that arrived up to ``until_raw_s`` (raw monotonic seconds), in order.

        Parameters
        ----------
        until_raw_s : float
            Raw monotonic clock reading, in s; frames stamped later stay queued.

        Returns
        -------
        list of Item
            ``(host instant [s, raw monotonic], "radio" | "bench", CAN id, payload)`` per frame.

        Raises
        ------
        HilLinkError
            If the link failed (the message says how).
        """
        ...

    def close(self) -> None:
        """Release the link (idempotent)."""
        ...


class RealtimeBoardNode:
    """A real board as a :class:`ground.node.interface.PlantSideNode`, in real time.

    ``advance(t_s)`` waits until ``t_s`` seconds since the start (host monotonic clock), then
    returns the radio frames (stamped with their arrival instant) and the actuator values
    (stamped by :class:`BenchAssembler`) the board sent meanwhile; ``radio_in`` and
    ``sensors_in`` write at once. The timeline starts when the board's first status report has
    arrived (so that a board reset by opening its port has booted).

    Parameters
    ----------
    cfg : NodeConfig
        Node description the board's image was built from.
    sources : list of FrameSource
        Links the board sends on (radio and bench frames may come on one or on several).
    write_radio : callable or None
        Sends the bytes of a radio frame to the board now (None: the board's radio is not bridged
        by the host, then ``radio_in`` raises).
    write_sensors : callable
        Sends sensor values (the plant's measured order) over the bench link now.
    board : str
        Board name (for messages).
    first_data_timeout_s : float
        How long to wait for the first status report at start, and the longest silence of the
        bench link tolerated during the run [s].
    clock : WallClock, optional
        The timeline's clock (default: a new :class:`WallClock`).

    Raises
    ------
    HilLinkError
        If no status report arrives within ``first_data_timeout_s``.
    """

    def __init__(
        self,
        cfg: NodeConfig,
        sources: list[FrameSource],
        write_radio: Callable[[bytes], None] | None,
        write_sensors: Callable[[list[float] | tuple[float, ...]], None],
        board: str,
        first_data_timeout_s: float,
        clock: WallClock | None = None,
    ) -> None:
        self.cfg = cfg
        self.board = board
        self.clock = clock or WallClock()
        self._sources = sources
        self._write_radio = write_radio
        self._write_sensors = write_sensors
        self._timeout_s = float(first_data_timeout_s)
        self._asm = BenchAssembler(cfg)
        self._t_s = 0.0
        self._last_report_raw = 0.0
        #: statistics of the run: how late advance() returned (max, and how many times by more
        #: than a tick T_s / r_p), frames and reports seen
        self.stats = {"late_max_s": 0.0, "late_over_sub": 0, "radio_frames": 0, "reports": 0}
        self._closed = False
        try:
            self._wait_first_report()
        except BaseException:
            self.close()
            raise
        self.start()

    def start(self) -> None:
        """Make the present instant the timeline's 0 (the constructor does; call it again right
        before a run that was set up after connecting). Frames received before are dropped."""
        self.clock.start()
        self._take(self.clock.t0)  # frames of before the start are on no timeline
        self._asm = BenchAssembler(self.cfg)
        self._t_s = 0.0
        self._last_report_raw = self.clock.t0

    def _wait_first_report(self) -> None:
        clock = self.clock
        deadline = clock.t0 + self._timeout_s
        sink = NodeOutput()
        while True:
            now_raw = clock.raw()
            for _, kind, can_id, payload in self._take(now_raw):
                if kind == "bench":
                    self._asm.push(sink, 0.0, can_id, payload)
            if self._asm.reports:
                break
            if now_raw > deadline:
                names = " and ".join(s.name for s in self._sources)
                raise HilLinkError(no_data_hint(names, self._timeout_s, self.cfg.plant, self.board))
            clock.wait_until(clock.now_s() + min(0.01, self._timeout_s))

    def _take(self, until_raw_s: float) -> list[Item]:
        items: list[Item] = []
        for src in self._sources:
            items += src.take(until_raw_s)
        if len(self._sources) > 1:
            items.sort(key=lambda it: it[0])
        return items

    @property
    def time_s(self) -> float:
        """The present instant of the timeline (seconds since the start)."""
        return max(self.clock.now_s(), self._t_s)

    def released(self) -> int:
        """Command vectors the board has released, as of its latest STATUS frame (see
        :meth:`hil.board_node.BoardNode.released`)."""
        return self._asm.released

    def radio_in(self, frame: bytes) -> None:
        """Send the bytes of a radio frame to the board now.

        Raises
        ------
        HilLinkError
            If the board's radio is not bridged by the host or the write failed.
        """
        if self._write_radio is None:
            raise HilLinkError(
                f"the {self.board}'s radio UART is not connected to the host: give its serial "
                "port (--radio-port) to bridge the radio"
            )
        self._write_radio(frame)

    def sensors_in(self, values: list[float] | tuple[float, ...]) -> None:
        """Send sensor values (the plant's measured order, SI) over the bench link now."""
        self._write_sensors(values)

    def advance(self, t_s: float) -> NodeOutput:
        """Wait until ``t_s``, then return what the board sent since the last call.

        Raises
        ------
        HilLinkError
            On a failed link, or when the bench link has been silent longer than
            ``first_data_timeout_s``.
        """
        late = self.clock.wait_until(t_s)
        self.stats["late_max_s"] = max(self.stats["late_max_s"], late)
        if late > self.cfg.sub_s:  # the host missed a whole tick: real time broke for a moment
            self.stats["late_over_sub"] += 1
        self._t_s = max(self._t_s, t_s)
        until_raw = self.clock.t0 + t_s
        out = NodeOutput()
        n_reports = self._asm.reports
        for t_raw, kind, can_id, payload in self._take(until_raw):
            t = self.clock.to_timeline(t_raw)
            if kind == "radio":
                out.radio.append((t, payload))
                self.stats["radio_frames"] += 1
            else:
                self._asm.push(out, t, can_id, payload)
                self._last_report_raw = t_raw
        if self._asm.reports > n_reports:
            self.stats["reports"] = self._asm.reports
        elif until_raw - self._last_report_raw > self._timeout_s:
            names = " and ".join(s.name for s in self._sources)
            raise HilLinkError(
                f"the board stopped reporting on {names} {until_raw - self._last_report_raw:.1f} s "
                "ago (reset, hung, or unplugged?)"
            )
        return out

    def close(self) -> None:
        """Close every link (idempotent)."""
        if self._closed:
            return
        self._closed = True
        for src in self._sources:
            src.close()

    def __enter__(self) -> RealtimeBoardNode:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
