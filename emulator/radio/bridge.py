"""Real-time radio bridge: the 802.15.4 model between two serial byte streams.

Each side (A, B) stands for one radio module in transparent mode (Digi XBee 802.15.4 style):
bytes written to its serial port are cut into 802.15.4 frames, sent through
:class:`~emulator.radio.network.RadioNetwork` (CSMA-CA, ACK and retries, IFS, airtime, losses,
bursts), and each delivered frame's payload is written to the other side's serial port at its
delivery instant, on the host's monotonic clock.

Framing (the transparent-mode packetizer, :class:`Packetizer`)
---------------------------------------------------------------
A frame is closed when the serial input has been silent for the packetization timeout (XBee
``RO``, in character times at the port's baud rate: default 3 characters of 10 bits at
115 200 baud = 260 µs), or as soon as ``max_payload_bytes`` are buffered (XBee 802.15.4: 100 B
of RF payload), whichever comes first. The frame enters the MAC queue of its module at that
instant (model time = host monotonic time since the start). Bytes are stamped when the bridge
reads them, before any other work. The serial transfer time itself (10 bits per byte at the
baud rate) is not added: a real device's UART adds it physically, a pty has none.

Channels
--------
``channels=2`` (default) gives each direction its own network, A → B seeded ``2·seed`` and
B → A seeded ``2·seed + 1``, node A at 0 m and node B at ``distance_m``: the two networks of
``wnc sim`` (thesis §3.2.6). ``channels=1`` puts both modules on one channel (a single pair of
modules on one RF channel): the directions then defer to each other in CSMA-CA and can collide.

Real-time loop
--------------
One thread, ``select`` on both ports with a timeout to the next due instant (next radio event,
packetization deadline, end of the run). On each wake: read what arrived (stamp = now), close
the frames whose deadline passed (at their deadline), start the full ones (at the stamp), then
``advance`` the networks to now and write the deliveries. The *lateness* of a frame is the
time its last byte was handed to the kernel minus its model delivery instant.
"""

from __future__ import annotations

import errno
import gc
import math
import os
import select
import time
import tty
from collections import deque
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from emulator.radio.network import RadioNetwork
from emulator.radio.params import RadioParams, load_radio_params
from ground.protocol.serial_port import SerialPortError, open_serial_port

__all__ = [
    "BridgeConfig",
    "BridgeError",
    "Packetizer",
    "RadioBridge",
    "SerialEnd",
    "load_link",
    "make_pty",
    "open_serial",
    "parse_link_overrides",
]

SIDES = ("a", "b")
_READ_CHUNK = 4096
_MAX_SLEEP_S = 1.0
_MAX_OUT_BYTES = 1 << 20  # per side: frames beyond this while the reader is stalled are dropped


class BridgeError(ValueError):
    """Bad input of the bridge (path, option, value): the message is one sentence for a user."""


@dataclass(frozen=True)
class BridgeConfig:
    """Framing and link set-up of a bridge.

    Attributes
    ----------
    radio : RadioParams
        Parameters of the network(s) (:func:`~emulator.radio.params.load_radio_params`).
    max_payload_bytes : int
        Largest frame payload (XBee 802.15.4: 100 B; at most ``radio.max_payload_bytes``).
    packet_timeout_chars : float
        Packetization timeout in character times (XBee ``RO``, default 3).
    baud : int
        Baud rate of the serial ports, bit/s (sets the character time, 10 bits per character).
    channels : int
        1: both directions share one network; 2: one network per direction.
    distance_m : float
        Distance between the two modules, m.
    seed : int
        Seed of the networks (A → B uses ``2·seed``, B → A ``2·seed + 1``, as ``wnc sim``).
    ack_request : bool
        Data frames ask for an ACK and are retried (XBee ``MM`` = 802.15.4 with ACKs).
    """

    radio: RadioParams
    max_payload_bytes: int = 100
    packet_timeout_chars: float = 3.0
    baud: int = 115_200
    channels: int = 2
    distance_m: float = 20.0
    seed: int = 1
    ack_request: bool = True

    def __post_init__(self) -> None:
        if not 1 <= self.max_payload_bytes <= self.radio.max_payload_bytes:
            raise BridgeError(
                f"the maximum payload must be 1 to {self.radio.max_payload_bytes} B"
                f" (got {self.max_payload_bytes})"
            )
        if not (math.isfinite(self.packet_timeout_chars) and self.packet_timeout_chars >= 0.0):
            raise BridgeError("the packetization timeout must be a finite number >= 0")
        if self.baud <= 0:
            raise BridgeError("the baud rate must be > 0")
        if self.channels not in (1, 2):
            raise BridgeError("channels must be 1 (shared) or 2 (one per direction)")
        if not (math.isfinite(self.distance_m) and self.distance_m >= 0.0):
            raise BridgeError("the distance must be a finite number of metres >= 0")

    @property
    def packet_timeout_s(self) -> float:
        """Packetization timeout, s: ``packet_timeout_chars · 10 / baud``."""
        return self.packet_timeout_chars * 10.0 / self.baud


def parse_link_overrides(items: list[str] | None) -> dict[str, float]:
    """Parse ``KEY=NUMBER`` radio overrides (the grammar of ``wnc sim --radio``).

    Parameters
    ----------
    items : list of str or None
        E.g. ``["ge_p_good_to_bad=0.05", "ge_p_bad_to_good=0.5"]``.

    Returns
    -------
    dict
        Field name → value; names are checked against :class:`RadioParams`.

    Raises
    ------
    BridgeError
        On a malformed item, a value that is not a number (NaN included) or an unknown name.

    Examples
    --------
    >>> parse_link_overrides(["mac_min_be=0"])
    {'mac_min_be': 0.0}
    """
    names = set(RadioParams.__dataclass_fields__) - {"sources", "units"}
    out: dict[str, float] = {}
    for item in items or []:
        key, sep, text = item.partition("=")
        key = key.strip()
        try:
            value = float(text) if sep else math.nan
        except ValueError:
            value = math.nan
        if math.isnan(value):
            raise BridgeError(f"a link option is KEY=NUMBER, got {item!r}")
        if key not in names:
            raise BridgeError(f"unknown link option {key!r} (not a radio parameter)")
        out[key] = value
    return out


def load_link(overrides: Mapping[str, float]) -> RadioParams:
    """Radio parameters with ``overrides``; a rejected value becomes a :class:`BridgeError`."""
    try:
        return load_radio_params(None, **overrides)
    except (ValueError, TypeError) as exc:
        raise BridgeError(f"bad link option: {exc}") from None


class Packetizer:
    """Transparent-mode framing of one serial input: timeout or maximum payload.

    Parameters
    ----------
    max_payload_bytes : int
        A frame is started as soon as this many bytes are buffered.
    timeout_s : float
        Silence after the last byte that closes a frame (0: every read is a frame).

    Examples
    --------
    >>> p = Packetizer(4, 1e-3)
    >>> p.feed(0.0, b"abcdef")
    [(0.0, b'abcd', 0.0)]
    >>> p.deadline_s, p.due(0.0005), p.due(0.002)
    (0.001, [], [(0.001, b'ef', 0.0)])
    """

    __slots__ = ("_buf", "_max", "_t_first_s", "_timeout_s", "deadline_s")

    def __init__(self, max_payload_bytes: int, timeout_s: float) -> None:
        self._max = int(max_payload_bytes)
        self._timeout_s = float(timeout_s)
        self._buf = bytearray()
        self._t_first_s = math.inf  # read stamp of the first buffered byte
        self.deadline_s = math.inf  # when the buffered bytes form a frame (inf: empty)

    @property
    def buffered_bytes(self) -> int:
        """Bytes waiting for the timeout."""
        return len(self._buf)

    def due(self, t_s: float) -> list[tuple[float, bytes, float]]:
        """Frames closed by the timeout at or before ``t_s``.

        Parameters
        ----------
        t_s : float
            Current time, s.

        Returns
        -------
        list of (float, bytes, float)
            ``(close time s, payload, read stamp of its first byte s)``: none or one.
        """
        if self._buf and self.deadline_s <= t_s:
            frame = (self.deadline_s, bytes(self._buf), self._t_first_s)
            self._buf.clear()
            self.deadline_s = self._t_first_s = math.inf
            return [frame]
        return []

    def feed(self, t_s: float, data: bytes) -> list[tuple[float, bytes, float]]:
        """Add bytes read at ``t_s``; return the frames this closes, in order (as :meth:`due`).

        A buffer whose timeout expired before ``t_s`` is closed first (those bytes were a frame
        before the new ones arrived); full frames are closed at ``t_s``.

        Parameters
        ----------
        t_s : float
            Read stamp of ``data``, s (not before the previous call's).
        data : bytes
            Bytes read from the serial port (may be empty).

        Returns
        -------
        list of (float, bytes, float)
            ``(close time s, payload, read stamp of its first byte s)``, in order.
        """
        out = self.due(t_s)
        if not data:
            return out
        buf = self._buf
        if not buf:
            self._t_first_s = t_s
        buf += data
        while len(buf) >= self._max:
            out.append((t_s, bytes(buf[: self._max]), self._t_first_s))
            del buf[: self._max]
            self._t_first_s = t_s  # what is left was all read now (the old part was < max)
        if buf:
            self.deadline_s = t_s + self._timeout_s
        else:
            self.deadline_s = self._t_first_s = math.inf
        return out


@dataclass
class SerialEnd:
    """One open serial port of the bridge (a device, a pty slave, or a pty master we made).

    Attributes
    ----------
    fd : int
        Non-blocking file descriptor the bridge reads and writes.
    name : str
        Path for messages (for a pty made with :func:`make_pty`, the slave a user opens).
    keep : list
        Objects to keep alive and close with the port (pyserial object, pty slave fd).
    """

    fd: int
    name: str
    keep: list[Any] = field(default_factory=list)

    def close(self) -> None:
        """Close the port and what it keeps open."""
        for obj in self.keep:
            if isinstance(obj, int):
                os.close(obj)
            else:
                obj.close()
        self.keep.clear()


def open_serial(path: str, baud: int) -> SerialEnd:
    """Open a serial device or pty for the bridge: raw, non-blocking, exclusive.

    Parameters
    ----------
    path : str
        Device path (``/dev/ttyUSB0``, ``/dev/pts/7``, ...).
    baud : int
        Baud rate set on the device (ignored by ptys).

    Returns
    -------
    SerialEnd

    Raises
    ------
    BridgeError
        If the path does not exist, is not a tty, or cannot be opened (busy, permission).
    """
    try:
        port = open_serial_port(path, baud)
    except SerialPortError as exc:
        raise BridgeError(str(exc)) from None
    return SerialEnd(port.fileno(), path, [port])


def make_pty() -> SerialEnd:
    """Make a raw pty pair; the bridge keeps the master, a user opens the slave (``name``).

    The bridge also keeps the slave open, so that the master never reads EIO while no user
    has the slave open (bytes for an absent user wait in the pty, up to its buffer).
    """
    master, slave = os.openpty()
    tty.setraw(slave)
    os.set_blocking(master, False)
    return SerialEnd(master, os.ttyname(slave), [master, slave])


@dataclass
class _Direction:
    """Counters of one direction (``src`` → ``dst``)."""

    src: str
    dst: str
    net: RadioNetwork
    frame_ids: list[int] = field(default_factory=list)
    bytes_offered: int = 0
    delivered: int = 0
    bytes_delivered: int = 0
    dropped_overflow: int = 0
    lateness_s: list[float] = field(default_factory=list)
    delay_s: list[float] = field(default_factory=list)  # first byte read -> written


def _stats(samples: list[float]) -> dict[str, float | None]:
    if not samples:
        return {"p50_s": None, "p99_s": None, "max_s": None}
    a = np.asarray(samples)
    return {
        "p50_s": float(np.percentile(a, 50)),
        "p99_s": float(np.percentile(a, 99)),
        "max_s": float(a.max()),
    }


class _PortClosedError(Exception):
    """A port of the bridge was closed by its other end (EIO / EOF)."""


class RadioBridge:
    """The radio model between two open serial ends, in real time.

    Parameters
    ----------
    config : BridgeConfig
    end_a, end_b : SerialEnd
        The two modules' serial ports (:func:`open_serial` or :func:`make_pty`).
    clock : callable
        Monotonic clock in s (default :func:`time.monotonic`).
    """

    def __init__(
        self,
        config: BridgeConfig,
        end_a: SerialEnd,
        end_b: SerialEnd,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.config = config
        self._ends = {"a": end_a, "b": end_b}
        self._clock = clock
        nets = []
        for k in range(config.channels):
            net = RadioNetwork(config.radio, rng_seed=config.seed * 2 + k)
            net.add_node("a", 0.0)
            net.add_node("b", config.distance_m)
            nets.append(net)
        self._nets = nets
        self._dirs = {"a": _Direction("a", "b", nets[0]), "b": _Direction("b", "a", nets[-1])}
        self._pkt = {
            s: Packetizer(config.max_payload_bytes, config.packet_timeout_s) for s in SIDES
        }
        self._t_read: dict[tuple[str, int], float] = {}  # (src, frame id) -> first byte read
        # Per destination side: frames to write, [model delivery s, first byte read s,
        # direction, bytes left to write, frame length].
        self._out: dict[str, deque[list[Any]]] = {s: deque() for s in SIDES}
        self._out_bytes = dict.fromkeys(SIDES, 0)
        self.elapsed_s = 0.0
        self.stop_reason = ""

    # ------------------------------------------------------------------ loop
    def run(self, duration_s: float | None = None) -> dict[str, Any]:
        """Bridge until ``duration_s`` has passed (``None``: until interrupted or a port closes).

        Parameters
        ----------
        duration_s : float or None
            Length of the run on the monotonic clock, s (> 0).

        Returns
        -------
        dict
            :meth:`report` at the end of the run; ``report()["stop"]`` says why it ended
            (``"duration"``, ``"interrupted"`` or ``"<port> closed"``).

        Raises
        ------
        BridgeError
            If the duration is not a finite number > 0.
        """
        if duration_s is not None and not (math.isfinite(duration_s) and duration_s > 0.0):
            raise BridgeError("the duration must be a finite number of seconds > 0")
        end_s = math.inf if duration_s is None else float(duration_s)
        clock, pkt, nets = self._clock, self._pkt, self._nets
        fd_side = {self._ends[s].fd: s for s in SIDES}
        read_fds = list(fd_side)
        t0 = clock()
        self.stop_reason = "duration"
        # A full collection walks every frame trace kept so far (tens of ms after a few thousand
        # frames, seen as lateness spikes in bench/radio/bench_bridge.py); the loop's objects
        # hold no reference cycles, so reference counting frees them without the collector.
        gc_was_on = gc.isenabled()
        gc.disable()
        try:
            while True:
                now = clock() - t0
                if now >= end_s:
                    break
                wake = min(end_s, pkt["a"].deadline_s, pkt["b"].deadline_s)
                for net in nets:
                    wake = min(wake, net.next_event_time())
                writing = [self._ends[s].fd for s in SIDES if self._out[s]]
                # Capped: an idle bridge without --duration has no due instant (inf).
                timeout_s = min(max(0.0, wake - now), _MAX_SLEEP_S)
                ready, _, _ = select.select(read_fds, writing, [], timeout_s)
                now = clock() - t0  # the stamp of every byte read below
                for s in SIDES:
                    for frame in pkt[s].due(now):
                        self._send(s, *frame)
                for fd in ready:
                    s = fd_side[fd]
                    for frame in pkt[s].feed(now, self._read(s)):
                        self._send(s, *frame)
                for net in nets:
                    for d in net.advance(now):
                        self._queue_out(d.src, d.dst, d.t_s, d.frame_id, d.payload)
                self._flush_writes(t0)
        except KeyboardInterrupt:
            self.stop_reason = "interrupted"
        except _PortClosedError as exc:
            self.stop_reason = f"{exc.args[0]} closed"
        finally:
            self.elapsed_s = clock() - t0
            if gc_was_on:
                gc.enable()
        return self.report()

    def _read(self, side: str) -> bytes:
        try:
            data = os.read(self._ends[side].fd, _READ_CHUNK)
        except BlockingIOError:
            return b""
        except OSError as exc:
            if exc.errno == errno.EIO:  # the other end of the pty is gone
                raise _PortClosedError(self._ends[side].name) from None
            raise
        if not data:
            raise _PortClosedError(self._ends[side].name)
        return data

    def _send(self, side: str, t_s: float, payload: bytes, t_first_s: float) -> None:
        d = self._dirs[side]
        # t_s >= now_s by construction (deadlines are handled at the first wake after them,
        # before the networks advance); max() only absorbs float rounding.
        fid = d.net.send(
            max(t_s, d.net.now_s), d.src, d.dst, payload, ack_request=self.config.ack_request
        )
        d.frame_ids.append(fid)
        d.bytes_offered += len(payload)
        self._t_read[(side, fid)] = t_first_s

    def _queue_out(self, src: str, dst: str, t_s: float, fid: int, payload: bytes) -> None:
        t_read = self._t_read.pop((src, fid))
        d = self._dirs[src]
        if self._out_bytes[dst] + len(payload) > _MAX_OUT_BYTES:
            d.dropped_overflow += 1  # the reader of dst has stalled for a long time
            return
        self._out[dst].append([t_s, t_read, d, memoryview(payload), len(payload)])
        self._out_bytes[dst] += len(payload)

    def _flush_writes(self, t0: float) -> None:
        for side in SIDES:
            queue = self._out[side]
            fd = self._ends[side].fd
            while queue:
                item = queue[0]
                try:
                    n = os.write(fd, item[3])
                except BlockingIOError:
                    break
                except OSError as exc:
                    if exc.errno == errno.EIO:
                        raise _PortClosedError(self._ends[side].name) from None
                    raise
                self._out_bytes[side] -= n
                if n < len(item[3]):
                    item[3] = item[3][n:]
                    break
                queue.popleft()
                t_done = self._clock() - t0
                d: _Direction = item[2]
                d.delivered += 1
                d.bytes_delivered += item[4]
                d.lateness_s.append(t_done - item[0])
                d.delay_s.append(t_done - item[1])

    # ------------------------------------------------------------------ report
    def report(self) -> dict[str, Any]:
        """Counters per direction and overall lateness (JSON-safe: ``None`` for no sample).

        Returns
        -------
        dict
            ``{"elapsed_s", "stop", "config": {...}, "a_to_b": {...}, "b_to_a": {...},
            "lateness": {p50_s, p99_s, max_s}}``; each direction has ``frames_offered``,
            ``frames_delivered``, ``frames_lost`` (the model lost them: no ACK after the
            retries, channel access failure, or a frame without ACK request not received),
            ``frames_in_flight`` (not yet delivered or written at the stop),
            ``frames_dropped_overflow``, bytes offered/delivered, ``bytes_unframed``,
            ``lateness`` and ``delay`` (first byte read → last byte written) statistics.
        """
        cfg = self.config
        out: dict[str, Any] = {
            "elapsed_s": self.elapsed_s,
            "stop": self.stop_reason,
            "config": {
                "max_payload_bytes": cfg.max_payload_bytes,
                "packet_timeout_s": cfg.packet_timeout_s,
                "channels": cfg.channels,
                "distance_m": cfg.distance_m,
                "seed": cfg.seed,
                "ack_request": cfg.ack_request,
            },
        }
        late: list[float] = []
        for side, key in (("a", "a_to_b"), ("b", "b_to_a")):
            d = self._dirs[side]
            traces = d.net.traces
            lost = sum(
                1
                for fid in d.frame_ids
                if not traces[fid].delivered and traces[fid].mac_status != "pending"
            )
            offered = len(d.frame_ids)
            out[key] = {
                "frames_offered": offered,
                "frames_delivered": d.delivered,
                "frames_lost": lost,
                "frames_in_flight": offered - d.delivered - lost - d.dropped_overflow,
                "frames_dropped_overflow": d.dropped_overflow,
                "bytes_offered": d.bytes_offered,
                "bytes_delivered": d.bytes_delivered,
                "bytes_unframed": self._pkt[side].buffered_bytes,
                "lateness": _stats(d.lateness_s),
                "delay": _stats(d.delay_s),
            }
            late += d.lateness_s
        out["lateness"] = _stats(late)
        return out
