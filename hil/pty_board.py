"""A byte-level board emulator behind a pseudo-terminal, for the real-time bridges without hardware.

:class:`PtyBoard` runs the firmware application's own C code on the host
(:class:`emulator.node.emulated.EmulatedNode`) in real time and speaks the board-in-the-loop
image's UART protocol (``firmware/app/main.c`` with ``WNC_APP_HIL=1``, Uno: one shared UART) at
the far end of a pty: every sub-slot T_s / r_p of the host clock it runs a tick, writes the
uplink frame and then the bench report (``wnc_app_bench_report``: ACTUATORS_k and STATUS with
the tick instant); every byte it receives goes to ``wnc_app_on_bytes``, whose demultiplexer routes
radio frames to the core receiver and bench SENSORS_k frames to the measured values — as on the
board. :attr:`PtyBoard.port` is what :class:`hil.serial_link.SerialBoardNode` opens.

With ``can_channel`` the bench link goes on a CAN bus instead (python-can, e.g. the ``virtual``
interface), as on a board with a CAN controller: the same report bytes are split into their
frames (:class:`hil.bench_link.StreamSplitter`) and sent as CAN frames; received SENSORS_k frames
are decoded with the node's DBC (:class:`hil.bench_link.BenchCodec` semantics) and set as the
measured values. The pty then carries the radio only (:class:`hil.can_link.CanBoardNode`).
"""

from __future__ import annotations

import math
import os
import select
import threading
import time
import tty
from typing import Any

from emulator.node.emulated import EmulatedNode
from ground.node.interface import NodeOutput
from ground.protocol.node_config import BENCH_SENSOR_BASE_ID, NodeConfig, bench_database
from hil.bench_link import StreamSplitter

__all__ = ["PtyBoard"]

_TICK_WRAP = 1 << 32
#: Size of the report buffer (main.c's ``report[64]``).
_REPORT_CAP = 64
#: Longest sleep of the board loop, so that stop() is honoured promptly [s].
_POLL_S = 0.05


class PtyBoard:
    """The plant-side firmware as a board on a pseudo-terminal (see module docstring).

    Parameters
    ----------
    cfg : NodeConfig
        Node description (a host build of its app must exist: ``make build``).
    can_channel : str, optional
        Put the bench link on this CAN channel (default: on the pty, shared with the radio).
    can_interface : str
        python-can interface of ``can_channel``.

    Examples
    --------
    >>> from ground.protocol.node_config import load_node_config
    >>> with PtyBoard(load_node_config("quadrotor")) as board:
    ...     board.port.startswith("/dev/")
    True
    """

    def __init__(
        self, cfg: NodeConfig, can_channel: str | None = None, can_interface: str = "virtual"
    ) -> None:
        self.cfg = cfg
        # The pty is one shared UART (the Uno's), unless the bench link is on CAN: then the
        # sensor values must not enter the radio bytes' stream between two parts of a frame.
        self.node = EmulatedNode(cfg, shared_uart=can_channel is None)
        self._node_lock = threading.Lock()  # the CAN receiver sets sensor values meanwhile
        self._master, self._slave = os.openpty()
        tty.setraw(self._slave)  # a UART: no echo, no line discipline
        os.set_blocking(self._master, False)
        #: path of the board's end, to open with pyserial
        self.port = os.ttyname(self._slave)
        #: bytes received and sent, bytes dropped because nobody read the port
        self.counts = {"rx_bytes": 0, "tx_bytes": 0, "tx_dropped": 0, "reports": 0}
        # The report is the firmware's own C encoder (wnc_app_bench_report) on the node's state;
        # EmulatedNode exposes no wrapper for it, so its cffi handles are used directly.
        self._ffi, self._lib, self._app = self.node._ffi, self.node._lib, self.node._app
        self._report = self._ffi.new("uint8_t[]", _REPORT_CAP)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="wnc-pty-board", daemon=True)
        self._unplugged = False
        self._bus: Any = None  # a python-can bus with CAN (untyped here), else None
        self._can_thread: threading.Thread | None = None
        if can_channel is not None:
            import can

            self._can = can
            self._bus = can.Bus(interface=can_interface, channel=can_channel)
            self._db = bench_database(cfg)
            self._split = StreamSplitter()
            self._can_thread = threading.Thread(target=self._can_run, daemon=True)
            self._can_thread.start()
        self._thread.start()

    def _write(self, data: bytes) -> None:
        try:
            n = os.write(self._master, data)
        except BlockingIOError:
            n = 0  # nobody reads the port: the bytes are lost, as on a UART
        except OSError:
            return
        self.counts["tx_bytes"] += n
        self.counts["tx_dropped"] += len(data) - n

    def _emit(self, out: NodeOutput) -> None:
        for _, frame in out.radio:
            self._write(frame)
        if out.actuators:
            t_tick = out.actuators[-1][0]
            now = round(t_tick * self.cfg.tick_hz) % _TICK_WRAP
            n = self._lib.wnc_app_bench_report(self._app, now, self._report, _REPORT_CAP)
            report = bytes(self._ffi.buffer(self._report, n))
            if self._bus is None:
                self._write(report)
            else:
                for _, _, can_id, data in self._split.push(report):
                    msg = self._can.Message(arbitration_id=can_id, data=data, is_extended_id=False)
                    self._bus.send(msg)
            self.counts["reports"] += 1

    def _can_run(self) -> None:
        names = [m.name for m in self.cfg.measured]
        values = [0.0] * len(names)
        n_frames = (len(names) + 1) // 2
        last_k, pending = -1, False
        while not self._stop.is_set():
            msg = self._bus.recv(timeout=_POLL_S)
            if msg is None:
                continue
            k = msg.arbitration_id - BENCH_SENSOR_BASE_ID
            if not 0 <= k < n_frames:
                continue
            if k <= last_k and pending:  # a new update began before the last frame came
                self._sensors_in(values)
            sig = self._db.get_message_by_frame_id(msg.arbitration_id).decode(bytes(msg.data))
            for j in range(2):
                if 2 * k + j < len(names):
                    values[2 * k + j] = float(sig[names[2 * k + j]])
            last_k, pending = k, True
            # One update's frames go to the board together, at its last frame: on the board
            # they arrive within ~0.3 ms (three frames at 1 Mbit/s), while this thread receives
            # them with the host scheduler's jitter (milliseconds inside a large test process),
            # which would let board ticks fall between them far more often than on the bus.
            if k == n_frames - 1:
                self._sensors_in(values)
                pending = False

    def _sensors_in(self, values: list[float]) -> None:
        with self._node_lock:
            self.node.sensors_in(values)

    def _run(self) -> None:
        t0 = time.monotonic()
        sub = self.cfg.sub_s
        node = self.node
        while not self._stop.is_set():
            now = time.monotonic() - t0
            with self._node_lock:
                self._emit(node.advance(now))
            t_next = (math.floor(node.time_s / sub + 1e-9) + 1) * sub
            wait = min(max(t_next - (time.monotonic() - t0), 0.0), _POLL_S)
            try:
                ready, _, _ = select.select([self._master], [], [], wait)
            except (OSError, ValueError):
                return  # unplugged
            if not ready:
                continue
            try:
                data = os.read(self._master, 4096)
            except BlockingIOError:
                continue
            except OSError:
                return
            with self._node_lock:
                self._emit(node.advance(time.monotonic() - t0))  # bytes are stamped "now"
                node.radio_in(data)  # shared UART: the demultiplexer routes bench frames
            self.counts["rx_bytes"] += len(data)

    def measured(self) -> tuple[float, ...]:
        """The sensor values the app holds (last accepted bench SENSORS frames)."""
        return tuple(float(v) for v in self._app.measured)

    def unplug(self) -> None:
        """Pull the cable: stop the board and close its end of the pty (the host sees a hangup)."""
        self._stop.set()
        self._thread.join(timeout=1.0)
        if self._can_thread is not None:
            self._can_thread.join(timeout=1.0)
            self._bus.shutdown()
            self._can_thread = None
        if not self._unplugged:
            self._unplugged = True
            os.close(self._master)
            os.close(self._slave)

    def close(self) -> None:
        """Stop the board and release the pty (idempotent)."""
        self.unplug()

    def __enter__(self) -> PtyBoard:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
