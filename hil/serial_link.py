"""A real board over serial ports (pyserial), in real time: :class:`SerialBoardNode`.

The board runs the board-in-the-loop image (``make firmware``: ``<board>-<plant>-hil.hex``) and
the host plays both its radio module and its bench: radio frames (MAVLink 2) and bench frames
(``0xA5 …``, :mod:`hil.bench_link`) travel on the board's UARTs.

* Arduino Uno: one UART carries both (at the radio baud rate, as ``firmware/avr`` sets it); the
  host splits the stream with :class:`hil.bench_link.StreamSplitter`.
* Arduino Mega 2560: bench on UART0 (the USB port), radio on UART1; give a second USB-serial
  adapter on UART1 as ``radio_port`` to bridge the radio (optional).

A reader thread per port stamps each chunk of bytes with the host's monotonic clock as it
arrives; a frame is stamped with the chunk that completed it. USB-serial adapters deliver bytes
in USB packets (FTDI's latency timer defaults to 16 ms, more than a sub-slot T_s / r_p): the
bridge asks the driver for low-latency mode, and reports whether it got it
(:attr:`SerialStream.low_latency`).
"""

from __future__ import annotations

import threading
import time
from collections import deque
from typing import Any

from ground.protocol.node_config import NodeConfig
from ground.protocol.serial_port import open_error_message
from hil.bench_link import BenchCodec, StreamSplitter
from hil.flash import BOARDS
from hil.realtime import HilLinkError, Item, RealtimeBoardNode, WallClock

__all__ = ["FIRST_DATA_TIMEOUT_S", "SerialBoardNode", "SerialStream", "open_serial"]

#: Longest wait for the board's first report after opening the port (it resets on open and its
#: bootloader waits about 1 s), and longest silence tolerated during a run [s].
FIRST_DATA_TIMEOUT_S = 2.0
#: Poll period of the reader thread: bounds how long close() waits for it [s].
_READ_POLL_S = 0.02
#: A write that cannot finish in this time means the board does not read [s].
_WRITE_TIMEOUT_S = 0.5


def open_serial(port: str, baud: int) -> Any:
    """Open ``port`` at ``baud`` (8N1, no flow control) with plain-words errors.

    Unlike :func:`ground.protocol.serial_port.open_serial_port` (non-blocking, for a select
    loop) the board bridge reads from a thread with a timeout and accepts pyserial URLs
    (``socket://``, ``rfc2217://``), so it opens through ``serial_for_url``; the error
    sentences are the shared ones.

    Parameters
    ----------
    port : str
        Device path (``/dev/ttyUSB0``) or a pyserial URL.
    baud : int
        Baud rate.

    Returns
    -------
    serial.Serial
        Open port with a read timeout of ``_READ_POLL_S``.

    Raises
    ------
    HilLinkError
        Port missing, no permission, busy, or a baud rate the port refuses.
    """
    import serial

    try:
        ser = serial.serial_for_url(
            port, baudrate=baud, timeout=_READ_POLL_S, write_timeout=_WRITE_TIMEOUT_S
        )
    except serial.SerialException as exc:
        raise HilLinkError(open_error_message(port, exc, "serial port ")) from None
    except ValueError as exc:
        raise HilLinkError(f"cannot use {port} at {baud} baud: {exc}") from None
    return ser


class SerialStream:
    """One serial port to the board: a reader thread stamping chunks, and whole frames out.

    Parameters
    ----------
    port : str
        Device path.
    baud : int
        Baud rate.
    now_fn : callable
        Monotonic clock the chunks are stamped with (that of the node's :class:`WallClock`).

    Raises
    ------
    HilLinkError
        If the port cannot be opened.
    """

    def __init__(self, port: str, baud: int, now_fn: Any = time.monotonic) -> None:
        self.name = port
        self._ser = open_serial(port, baud)
        self._ser.reset_input_buffer()  # bytes queued before the open are not this run's
        self.low_latency = False
        try:
            self._ser.set_low_latency_mode(True)
            self.low_latency = True
        except (AttributeError, NotImplementedError, ValueError, OSError):
            pass  # not a Linux tty with ASYNC_LOW_LATENCY (pty, URL, other OS)
        self._now = now_fn
        self.splitter = StreamSplitter()
        self._chunks: deque[tuple[float, bytes]] = deque()
        self._lock = threading.Lock()
        self._error: str | None = None
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._read_loop, name=f"wnc-{port}", daemon=True)
        self._thread.start()

    def _read_loop(self) -> None:
        import serial

        ser = self._ser
        while not self._stop.is_set():
            try:
                data = ser.read(ser.in_waiting or 1)
            except (serial.SerialException, OSError, TypeError) as exc:
                # TypeError: pyserial reading a port closed under it.
                if not self._stop.is_set():
                    self._error = f"lost the connection to the board on {self.name} ({exc})"
                return
            if data:
                t = self._now()
                with self._lock:
                    self._chunks.append((t, data))

    def _check(self) -> None:
        if self._error is not None:
            raise HilLinkError(self._error + ": unplugged, or reset into its bootloader?")

    def take(self, until_raw_s: float) -> list[Item]:
        """Frames completed by the chunks that arrived up to ``until_raw_s``, in order.

        Raises
        ------
        HilLinkError
            If the reader lost the port.
        """
        with self._lock:
            chunks = []
            while self._chunks and self._chunks[0][0] <= until_raw_s:
                chunks.append(self._chunks.popleft())
            failed = self._error is not None and not self._chunks
        items: list[Item] = []
        for t, data in chunks:
            items += [(t, kind, cid, payload) for _, kind, cid, payload in self.splitter.push(data)]
        if failed and not items:
            self._check()
        return items

    def write(self, data: bytes) -> None:
        """Send ``data`` now.

        Raises
        ------
        HilLinkError
            If the port failed or the board does not read.
        """
        import serial

        self._check()
        try:
            self._ser.write(data)
        except serial.SerialTimeoutException:
            raise HilLinkError(
                f"writing to {self.name} timed out after {_WRITE_TIMEOUT_S} s: the board does "
                "not read (wrong port? flow control?)"
            ) from None
        except (serial.SerialException, OSError) as exc:
            self._error = f"lost the connection to the board on {self.name} ({exc})"
            self._check()

    def close(self) -> None:
        """Stop the reader and close the port (idempotent)."""
        self._stop.set()
        if self._thread.is_alive() and self._thread is not threading.current_thread():
            self._thread.join(timeout=1.0)
        self._ser.close()


class SerialBoardNode(RealtimeBoardNode):
    """A real board over serial ports as a plant-side node, in real time.

    Parameters
    ----------
    cfg : NodeConfig
        Node description the board's HIL image was built from.
    port : str
        Serial port of the board's UART0 (``/dev/ttyUSB0``, ``/dev/ttyACM0``).
    baud : int, optional
        Baud rate of ``port`` (default: the firmware's: radio baud on the Uno, whose one UART
        carries both links, bench baud on the Mega).
    board : str
        ``"uno"`` or ``"mega2560"`` (``hil/data/boards.toml``).
    radio_port : str, optional
        Mega only: serial port wired to the board's UART1 (the radio). Without it the radio is
        not bridged (``radio_in`` raises).
    radio_baud : int, optional
        Baud rate of ``radio_port`` (default: the firmware's radio baud).
    first_data_timeout_s : float
        Longest wait for the first report, and longest silence during the run [s].
    clock : WallClock, optional
        The timeline's clock.

    Raises
    ------
    ValueError
        Unknown board, or a radio port for the Uno.
    HilLinkError
        Port missing or not permitted, or no report from the board in time.

    Examples
    --------
    >>> from ground.protocol.node_config import load_node_config
    >>> SerialBoardNode(load_node_config("quadrotor"), "/dev/nonexistent")
    Traceback (most recent call last):
    ...
    hil.realtime.HilLinkError: serial port /dev/nonexistent does not exist: is the board or radio \
plugged in? (ls /dev/ttyUSB* /dev/ttyACM* lists the connected ones)
    """

    def __init__(
        self,
        cfg: NodeConfig,
        port: str,
        baud: int | None = None,
        board: str = "uno",
        radio_port: str | None = None,
        radio_baud: int | None = None,
        first_data_timeout_s: float = FIRST_DATA_TIMEOUT_S,
        clock: WallClock | None = None,
    ) -> None:
        if board not in BOARDS:
            raise ValueError(f"unknown board {board!r}; known: {', '.join(BOARDS)}")
        shared = board == "uno"
        if shared and radio_port is not None:
            raise ValueError("the Uno has one UART: radio and bench frames share `port`")
        clock = clock or WallClock()
        now_fn = clock.raw  # the chunks are stamped on the timeline's own clock
        default_baud = cfg.radio_baud if shared else cfg.bench_baud
        bench = SerialStream(port, baud or default_baud, now_fn)
        self.streams = [bench]
        radio = bench if shared else None
        if radio_port is not None:
            try:
                radio = SerialStream(radio_port, radio_baud or cfg.radio_baud, now_fn)
            except BaseException:
                bench.close()
                raise
            self.streams.append(radio)
        codec = BenchCodec(cfg)

        def write_sensors(values: list[float] | tuple[float, ...]) -> None:
            bench.write(codec.sensor_frames(values))

        super().__init__(
            cfg,
            list(self.streams),
            radio.write if radio is not None else None,
            write_sensors,
            board,
            first_data_timeout_s,
            clock,
        )
