"""The bench link over CAN (python-can), and a real board with its radio on a serial port.

The bench frames are CAN frames already (``firmware/app/wnc_bench.h``): SENSORS_k (0x100 + k,
host → board), ACTUATORS_k (0x200 + k, board → host) and STATUS (0x300), each described by the
DBC that :func:`ground.protocol.node_config.bench_database` builds; cantools encodes and decodes
their payloads. On CAN the UART framing (0xA5, crc8) is not used: the bus has its own.

:class:`CanBench` is the bus end; :class:`CanBoardNode` combines it with a serial radio port
(:class:`hil.serial_link.SerialStream`) into a real-time plant-side node for boards whose bench
link is a CAN controller (PIC32).
"""

from __future__ import annotations

import threading
import time
from collections import deque
from pathlib import Path
from typing import Any

from ground.protocol.node_config import BENCH_SENSOR_BASE_ID, NodeConfig, bench_database
from hil.realtime import HilLinkError, Item, RealtimeBoardNode, WallClock
from hil.serial_link import FIRST_DATA_TIMEOUT_S, SerialStream

__all__ = ["CanBench", "CanBoardNode"]

#: Poll period of the receiving thread: bounds how long close() waits for it [s].
_RECV_POLL_S = 0.02
#: A frame the controller cannot queue in this time means the bus is down [s].
_SEND_TIMEOUT_S = 0.1


def _open_message(channel: str, interface: str, exc: Exception) -> str:
    hint = ""
    if interface == "socketcan":
        hint = (
            f"; is the interface up? (sudo ip link set {channel} up type can bitrate 500000; "
            "ip link show lists the CAN interfaces)"
        )
    return f"cannot open CAN channel {channel!r} on interface {interface!r}: {exc}{hint}"


class CanBench:
    """The bench link on a CAN bus: SENSORS_k out, ACTUATORS_k and STATUS in.

    Parameters
    ----------
    cfg : NodeConfig
        Node description (its DBC gives identifiers and signal layout).
    channel : str
        CAN channel (``can0``; any name for ``interface="virtual"``).
    interface : str
        python-can interface (``socketcan``, ``virtual``, …).
    bitrate : int, optional
        Bit rate for interfaces that set it on open (socketcan takes it from ``ip link``).
    dbc_out : str or Path, optional
        Also write the bench DBC there (the same text as
        ``python -m ground.protocol.node_config dbc``).
    now_fn : callable
        Monotonic clock the received frames are stamped with on arrival.

    Raises
    ------
    HilLinkError
        If the bus cannot be opened (the message says what to check).

    Examples
    --------
    >>> from ground.protocol.node_config import load_node_config
    >>> bench = CanBench(load_node_config("quadrotor"), "doc", "virtual")
    >>> [hex(i) for i, _ in bench.sensor_messages([0.1, 1.0, 0.0, 0.0, 0.0, 0.0])]
    ['0x100', '0x101', '0x102']
    >>> bench.close()
    """

    def __init__(
        self,
        cfg: NodeConfig,
        channel: str,
        interface: str = "socketcan",
        bitrate: int | None = None,
        dbc_out: str | Path | None = None,
        now_fn: Any = time.monotonic,
    ) -> None:
        import can

        self.cfg = cfg
        self.db = bench_database(cfg)
        self.name = f"CAN channel {channel} ({interface})"
        if dbc_out is not None:
            self.write_dbc(dbc_out)
        self._measured = [m.name for m in cfg.measured]
        self._sensor_msgs = [
            self.db.get_message_by_frame_id(BENCH_SENSOR_BASE_ID + k // 2)
            for k in range(0, len(self._measured), 2)
        ]
        kwargs: dict[str, Any] = {"interface": interface, "channel": channel}
        if bitrate is not None:
            kwargs["bitrate"] = bitrate
        try:
            self.bus = can.Bus(**kwargs)
        except (can.CanError, OSError, ValueError, ImportError) as exc:
            raise HilLinkError(_open_message(channel, interface, exc)) from None
        self._now = now_fn
        self._frames: deque[Item] = deque()
        self._lock = threading.Lock()
        self._error: str | None = None
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._recv_loop, name=f"wnc-{channel}", daemon=True)
        self._thread.start()

    def write_dbc(self, path: str | Path) -> Path:
        """Write the bench DBC to ``path`` (parents created); return the path."""
        out = Path(path)
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(self.db.as_dbc_string())
        return out

    def sensor_messages(self, values: list[float] | tuple[float, ...]) -> list[tuple[int, bytes]]:
        """(identifier, payload) of the SENSORS_k frames carrying ``values`` (measured order).

        Raises
        ------
        ValueError
            If the number of values is not the node's number of measured signals.
        """
        if len(values) != len(self._measured):
            raise ValueError(f"expected {len(self._measured)} measured values, got {len(values)}")
        frames = []
        for k, msg in enumerate(self._sensor_msgs):
            names = self._measured[2 * k : 2 * k + 2]
            data = msg.encode(dict(zip(names, map(float, values[2 * k : 2 * k + 2]), strict=True)))
            frames.append((msg.frame_id, bytes(data)))
        return frames

    def send_sensors(self, values: list[float] | tuple[float, ...]) -> None:
        """Send the SENSORS_k frames of ``values`` now.

        Raises
        ------
        HilLinkError
            If the bus refused a frame (bus off, no other node acknowledging, queue full).
        """
        import can

        if self._error is not None:
            raise HilLinkError(self._error)
        for can_id, data in self.sensor_messages(values):
            msg = can.Message(arbitration_id=can_id, data=data, is_extended_id=False)
            try:
                self.bus.send(msg, timeout=_SEND_TIMEOUT_S)
            except (can.CanError, OSError) as exc:
                raise HilLinkError(
                    f"sending on {self.name} failed ({exc}): is the board on the bus and the "
                    "bit rate right?"
                ) from None

    def _recv_loop(self) -> None:
        import can

        while not self._stop.is_set():
            try:
                msg = self.bus.recv(timeout=_RECV_POLL_S)
            except (can.CanError, OSError, ValueError) as exc:
                if not self._stop.is_set():
                    self._error = f"lost {self.name} ({exc})"
                return
            if msg is None or msg.is_error_frame or msg.is_remote_frame or msg.is_extended_id:
                continue
            t = self._now()
            with self._lock:
                self._frames.append((t, "bench", int(msg.arbitration_id), bytes(msg.data)))

    def take(self, until_raw_s: float) -> list[Item]:
        """Bench frames received up to ``until_raw_s`` (stamped on arrival), in order.

        Raises
        ------
        HilLinkError
            If the receiver lost the bus.
        """
        with self._lock:
            items = []
            while self._frames and self._frames[0][0] <= until_raw_s:
                items.append(self._frames.popleft())
            failed = self._error is not None and not self._frames
        if failed and not items:
            raise HilLinkError(str(self._error))
        return items

    def close(self) -> None:
        """Stop receiving and shut the bus down (idempotent)."""
        if self._stop.is_set():
            return
        self._stop.set()
        self._thread.join(timeout=1.0)
        self.bus.shutdown()


class _RadioOnly:
    """A serial radio port as a frame source that ignores bench frames (they travel on CAN)."""

    def __init__(self, stream: SerialStream) -> None:
        self.stream = stream
        self.name = stream.name

    def take(self, until_raw_s: float) -> list[Item]:
        return [it for it in self.stream.take(until_raw_s) if it[1] == "radio"]

    def close(self) -> None:
        self.stream.close()


class CanBoardNode(RealtimeBoardNode):
    """A real board with its bench link on CAN and its radio UART on a serial port, in real time.

    Parameters
    ----------
    cfg : NodeConfig
        Node description the board's HIL image was built from.
    radio_port : str
        Serial port wired to the board's radio UART.
    can_channel : str
        CAN channel of the bench link.
    can_interface : str
        python-can interface (``socketcan``, ``virtual``).
    radio_baud : int, optional
        Baud rate of ``radio_port`` (default: the firmware's radio baud).
    board : str
        Board name (for messages).
    can_bitrate : int, optional
        Bit rate, for interfaces that set it on open.
    dbc_out : str or Path, optional
        Also write the bench DBC there.
    first_data_timeout_s : float
        Longest wait for the first report, and longest silence during the run [s].
    clock : WallClock, optional
        The timeline's clock.

    Raises
    ------
    HilLinkError
        A port or bus that cannot be opened, or no report from the board in time.
    """

    def __init__(
        self,
        cfg: NodeConfig,
        radio_port: str,
        can_channel: str,
        can_interface: str = "socketcan",
        radio_baud: int | None = None,
        board: str = "pic32",
        can_bitrate: int | None = None,
        dbc_out: str | Path | None = None,
        first_data_timeout_s: float = FIRST_DATA_TIMEOUT_S,
        clock: WallClock | None = None,
    ) -> None:
        clock = clock or WallClock()
        radio = SerialStream(radio_port, radio_baud or cfg.radio_baud, clock.raw)
        try:
            self.bench = CanBench(cfg, can_channel, can_interface, can_bitrate, dbc_out, clock.raw)
        except BaseException:
            radio.close()
            raise
        self.radio = radio
        super().__init__(
            cfg,
            [_RadioOnly(radio), self.bench],
            radio.write,
            self.bench.send_sensors,
            board,
            first_data_timeout_s,
            clock,
        )
