"""The plant-side node as the real firmware image on a simulated AVR board (lockstep).

:class:`BoardNode` is what the co-simulation uses in place of the emulated plant-side node when a
scenario runs with ``--board``: the timeline hands it radio frames and sensor values, advances it,
and collects the radio frames it sent and the actuator values it applied, each stamped with its
simulated time. Everything crosses the board's UARTs as bytes, as on the bench.
"""

from __future__ import annotations

from pathlib import Path

from ground.node.interface import NodeOutput
from ground.protocol.node_config import BENCH_STATUS_ID, NodeConfig
from hil.avr_board import AvrBoard
from hil.bench_link import BenchCodec, StreamSplitter, unwrap_count
from hil.flash import BOARDS

__all__ = ["BoardNode", "firmware_elf"]

_ROOT = Path(__file__).resolve().parents[1]
_SIMAVR_BITS_PER_BYTE = 11


def firmware_elf(board: str, node: str, hil: bool = True) -> Path:
    """Path of the firmware image ``make firmware-app`` builds for ``board`` and a node.

    Parameters
    ----------
    board : str
        Board name (``"uno"``, ``"mega2560"``; ``hil/data/boards.toml``).
    node : str
        Name of the node description (``firmware/config/<node>.toml``,
        :attr:`ground.protocol.node_config.NodeConfig.node_name`): several descriptions may
        share a plant (``quadrotor``, ``quadrotor-grouped``), and each has its own images.
    hil : bool
        The board-in-the-loop image (``-hil``: sensors and actuators over the bench link)
        rather than the one for real hardware.

    Returns
    -------
    pathlib.Path
        ``build/firmware/<board>-<node>[-hil].elf``; it is not checked to exist.

    Examples
    --------
    >>> firmware_elf("uno", "crane").name
    'uno-crane-hil.elf'
    >>> firmware_elf("uno", "quadrotor-grouped", hil=False).name
    'uno-quadrotor-grouped.elf'
    """
    return _ROOT / "build" / "firmware" / f"{board}-{node}{'-hil' if hil else ''}.elf"


class BoardNode:
    """One board running the plant-side firmware in board-in-the-loop mode.

    Parameters
    ----------
    cfg : NodeConfig
        Node description the image was built from (``firmware/config/<plant>.toml``).
    board : str
        ``"uno"`` or ``"mega2560"`` (see ``hil/data/boards.toml``).
    elf : pathlib.Path, optional
        Image to run (default: :func:`firmware_elf` of the node description's name, so that a
        grouped description runs its own image, not its plant's thesis-layout one).
    t0_s : float
        Timeline instant of the board's power-up (its cycle counter starts there).
    """

    def __init__(
        self, cfg: NodeConfig, board: str = "uno", elf: Path | None = None, t0_s: float = 0.0
    ) -> None:
        spec = BOARDS[board]
        self.cfg = cfg
        self.image = Path(elf or firmware_elf(board, cfg.node_name))
        self._identity = {"board": board, "mcu": spec.mcu, "image": str(self.image)}
        self.board = AvrBoard(self.image, spec.mcu, spec.f_cpu_hz)
        self._bench = BenchCodec(cfg)
        # bytes of the STATUS frame on the UART (bench_link.frame: 5 + dlc)
        self._status_len = 5 + self._bench.db.get_message_by_frame_id(BENCH_STATUS_ID).length
        self._radio_uart = "0" if board == "uno" else "1"
        self._bench_uart = "0"
        self._split = {u: StreamSplitter() for u in {self._radio_uart, self._bench_uart}}
        self._cmd_names = [c.name for c in cfg.commands]
        self._pending_act: dict[str, float] = {}
        self._last_tick = 0
        self._t0 = t0_s
        # simavr 1.6's UART model takes 11 bit times per 8N1 byte (tests/hil/test_lockstep_board).
        self._byte_s = {
            self._radio_uart: _SIMAVR_BITS_PER_BYTE / cfg.radio_baud,
            self._bench_uart: _SIMAVR_BITS_PER_BYTE / cfg.bench_baud,
        }
        self._line_free_s: dict[str, float] = {}
        self._sensors_in_s = 0.0  # instant the last sensor vector has entered the board
        self._released = 0  # the board's release counter, unwrapped from its STATUS frames
        self.sensor_vectors_skipped = 0
        """Sensor vectors not sent because the previous one was still entering the board."""
        self.released_at_reports: list[int] = []
        """The release count at each actuator record of the last :meth:`advance` (its STATUS
        frame's), so that a caller knows the tick of each release after a batch of ticks."""

    def counters(self) -> dict[str, object]:
        """What a run records about the plant-side node: the board and the image it ran.

        ``board``, ``mcu``, ``image`` (path), ``image_sidecar`` (the build sidecar of
        :mod:`hil.image`: MCU, plant, node description and its SHA-256, firmware version; None
        for an image built by hand), ``released`` (the board's release counter) and
        ``sensor_vectors_skipped``.

        Returns
        -------
        dict
        """
        from hil.image import read_sidecar

        return {
            **self._identity,
            "image_sidecar": read_sidecar(self.image),
            "released": self._released,
            "sensor_vectors_skipped": self.sensor_vectors_skipped,
        }

    @classmethod
    def factory(cls, board: str = "uno", elf: Path | None = None):  # -> Callable
        """A ``node_factory(cfg, t0_s)`` for the co-simulation (``emulator.cosim.loop``).

        Parameters
        ----------
        board : str
            Board name, as for the constructor.
        elf : pathlib.Path, optional
            Image to run (default: :func:`firmware_elf`).

        Returns
        -------
        callable
            ``(cfg, t0_s) -> BoardNode``.
        """

        def make(cfg: NodeConfig, t0_s: float) -> BoardNode:
            return cls(cfg, board, elf, t0_s)

        return make

    @property
    def time_s(self) -> float:
        """The board's current instant on the timeline."""
        return self._t0 + self.board.time_s

    def _queue(self, uart: str, data: bytes) -> float:
        """Queue ``data`` on ``uart``; return the instant its last byte will have entered it.

        The harness feeds a UART one byte per byte time behind what was queued before, so the
        line of each UART is busy until ``_line_free_s[uart]``.
        """
        start = max(self.time_s, self._line_free_s.get(uart, 0.0))
        end = start + len(data) * self._byte_s[uart]
        self._line_free_s[uart] = end
        self.board.uart_send(data, uart)
        return end

    def radio_in(self, frame: bytes) -> None:
        """Bytes arriving from the radio module now (they enter the UART at its baud rate).

        Parameters
        ----------
        frame : bytes
            Received bytes, queued on the radio UART (UART0 on the Uno, UART1 on the Mega).
        """
        self._queue(self._radio_uart, frame)

    def sensors_in(self, values: list[float] | tuple[float, ...]) -> None:
        """Sensor values arriving over the bench link now (the plant's measured order).

        The bench link carries one vector at a time, as fast as its UART allows: until the
        previous vector's last byte has entered the board (its UART time after the bytes queued
        before it, radio bytes too on the Uno's shared UART), newer values are not queued behind
        it (a co-simulation that samples its plant every 0.1 ms would otherwise fill the link
        without end and delay every vector more); the next call after that sends the values of
        its instant.

        Parameters
        ----------
        values : sequence of float
            One value per measured signal, in SI units, sent as bench SENSORS frames.
        """
        if self.time_s < self._sensors_in_s:
            self.sensor_vectors_skipped += 1
            return
        self._sensors_in_s = self._queue(self._bench_uart, self._bench.sensor_frames(values))

    def next_output_s(self) -> float | None:
        """When the board's next frame will be complete, if one is on its way, else None.

        A frame begun on a UART completes after its missing bytes at the UART's byte time; after
        the ACTUATORS frames of a tick its STATUS frame follows at once. A real-time caller
        (:mod:`hil.live_uno`) wakes then, so that it forwards frames as they complete.

        Returns
        -------
        float or None
            Timeline instant, s (at the earliest :attr:`time_s` plus one byte time).
        """
        best: float | None = None
        for uart, splitter in self._split.items():
            missing = splitter.missing()
            if missing == 0 and uart == self._bench_uart and self._pending_act:
                missing = self._status_len
            if missing:
                t = self.time_s + missing * self._byte_s[uart]
                best = t if best is None else min(best, t)
        return best

    @property
    def radio_uart(self) -> str:
        """The UART the radio module is on (``"0"`` on the Uno, ``"1"`` on the Mega)."""
        return self._radio_uart

    def line_free_s(self, uart: str) -> float:
        """Instant the bytes queued so far on ``uart`` will all have entered the board."""
        return self._line_free_s.get(uart, self.time_s)

    def pending_actuators(self) -> tuple[float, ...] | None:
        """Actuator values of the report under way: all its ACTUATORS frames arrived, its
        STATUS frame (which :meth:`advance` waits for) not yet; None otherwise.

        Returns
        -------
        tuple of float or None
            One value per command, the node config's order.
        """
        if len(self._pending_act) != len(self._cmd_names):
            return None
        return tuple(self._pending_act[n] for n in self._cmd_names)

    @property
    def sensors_entered_s(self) -> float:
        """Instant the last sensor vector sent has entered (or will have entered) the board."""
        return self._sensors_in_s

    def released(self) -> int:
        """Command vectors the board's receiver has released, as of its latest STATUS frame.

        The co-simulation polls it with each actuator record to find the tick at which each
        vector was released (the downlink's end-to-end delay, ``emulator/cosim/delays.py``).
        """
        return self._released

    def advance(self, t_s: float) -> NodeOutput:
        """Run the firmware to ``t_s`` and collect what it sent.

        Parameters
        ----------
        t_s : float
            Timeline instant to run to, in s (rounded to the nearest CPU cycle).

        Returns
        -------
        NodeOutput
            Radio frames, stamped with the cycle of their last byte; actuator values and the
            status, stamped with the firmware tick the STATUS frame reports.
        """
        self.board.run_until(t_s - self._t0)
        out = NodeOutput()
        self.released_at_reports = []
        f = self.board.freq_hz
        for uart, splitter in self._split.items():
            data, cycles = self.board.uart_recv(uart)
            if not data:
                continue
            # Each frame is stamped with the cycle of its last byte (when it is complete).
            for end, kind, can_id, payload in splitter.push(data):
                t = self._t0 + float(cycles[end]) / f
                if kind == "radio":
                    out.radio.append((t, payload))
                else:
                    self._on_bench(out, t, can_id, payload)
        return out

    def _unwrap(self, tick: int) -> int:
        # The board's 32-bit tick counter wraps (every 4.8 h at 250 kHz): extend it.
        wrapped = self._last_tick & ~0xFFFFFFFF | tick
        if wrapped < self._last_tick:
            wrapped += 1 << 32
        self._last_tick = wrapped
        return wrapped

    def _on_bench(self, out: NodeOutput, t: float, can_id: int, payload: bytes) -> None:
        decoded = self._bench.decode(can_id, payload)
        if isinstance(decoded, tuple):
            # The status frame closes each tick's report: the actuator frames before it belong
            # to the same tick, whose instant it carries (board ticks since power-up; the
            # timer starts a few microseconds after reset, see bsp_init).
            out.status, tick, released_lsb = decoded
            self._released = unwrap_count(self._released, released_lsb)
            t_values = self._t0 + self._unwrap(tick) / self.cfg.tick_hz
            if len(self._pending_act) == len(self._cmd_names):
                self.released_at_reports.append(self._released)
                out.actuators.append(
                    (t_values, tuple(self._pending_act[n] for n in self._cmd_names))
                )
            self._pending_act = {}
        elif decoded is not None:
            self._pending_act.update(decoded)
