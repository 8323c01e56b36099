"""Host side of the bench link: encode sensor frames, decode actuator/status frames, and split a
UART byte stream that carries both radio (MAVLink 2) and bench frames (Arduino Uno).

The frame layout is the firmware's (``firmware/app/wnc_bench.h``): CAN frames (11-bit id, up to
8 bytes) described by the DBC that :func:`ground.protocol.node_config.bench_database` builds,
sent on a UART as ``0xA5 | id lo | id hi | dlc | data | crc8``. cantools encodes and decodes the
payloads; only the thin UART framing is written here (no library frames CAN over a UART this way).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ground.node.interface import NodeStatus
from ground.protocol.node_config import (
    BENCH_ACTUATOR_BASE_ID,
    BENCH_SENSOR_BASE_ID,
    BENCH_STATUS_ID,
    NodeConfig,
    bench_database,
)

__all__ = [
    "BENCH_STX",
    "MAVLINK2_STX",
    "BenchCodec",
    "StreamSplitter",
    "crc8",
    "frame",
    "unwrap_count",
]

BENCH_STX = 0xA5
MAVLINK2_STX = 0xFD
_MAX_DLC = 8


def crc8(data: bytes) -> int:
    """CRC-8, polynomial 0x07, initial value 0 (as ``wnc_bench.c``).

    Hand-written: eight lines, and the firmware's exact variant (CRC-8/SMBUS, no reflection, no
    final XOR) is what matters.

    Parameters
    ----------
    data : bytes
        Bytes covered by the CRC (for a bench frame: id lo, id hi, dlc, data).

    Returns
    -------
    int
        The CRC, 0 … 255.

    Examples
    --------
    >>> hex(crc8(b"123456789"))  # the CRC-8/SMBUS check value
    '0xf4'
    """
    c = 0
    for b in data:
        c ^= b
        for _ in range(8):
            c = ((c << 1) ^ 0x07) & 0xFF if c & 0x80 else (c << 1) & 0xFF
    return c


def frame(can_id: int, data: bytes) -> bytes:
    """One bench frame on the UART: ``0xA5 | id lo | id hi | dlc | data | crc8``.

    Parameters
    ----------
    can_id : int
        11-bit CAN identifier of the message (from
        :func:`ground.protocol.node_config.bench_database`).
    data : bytes
        Payload, at most 8 bytes (the dlc is its length).

    Returns
    -------
    bytes
        The frame, ``5 + len(data)`` bytes.

    Raises
    ------
    ValueError
        If ``data`` is longer than 8 bytes.

    Examples
    --------
    >>> frame(0x123, b"\\x01\\x02").hex(" ")
    'a5 23 01 02 01 02 19'
    """
    if len(data) > _MAX_DLC:
        raise ValueError("a bench frame carries at most 8 bytes")
    body = bytes((can_id & 0xFF, can_id >> 8, len(data))) + data
    return bytes((BENCH_STX,)) + body + bytes((crc8(body),))


class BenchCodec:
    """Sensor frames out, actuator and status frames in, for one node description.

    Parameters
    ----------
    cfg : NodeConfig
        Node description; its DBC (:func:`ground.protocol.node_config.bench_database`) defines
        the frames.
    """

    def __init__(self, cfg: NodeConfig) -> None:
        self.cfg = cfg
        self.db = bench_database(cfg)
        self._measured = [m.name for m in cfg.measured]
        self._commands = [c.name for c in cfg.commands]

    def sensor_frames(self, values: list[float] | tuple[float, ...]) -> bytes:
        """UART bytes of the SENSORS_k frames carrying ``values`` (the plant's measured order).

        Parameters
        ----------
        values : sequence of float
            One value per measured signal of the node config, in SI units (two per frame).

        Returns
        -------
        bytes
            The concatenated bench frames.

        Raises
        ------
        ValueError
            If the number of values differs from the number of measured signals.
        """
        if len(values) != len(self._measured):
            raise ValueError(f"expected {len(self._measured)} measured values, got {len(values)}")
        out = bytearray()
        for k in range(0, len(values), 2):
            msg = self.db.get_message_by_frame_id(BENCH_SENSOR_BASE_ID + k // 2)
            payload = msg.encode(
                {
                    n: float(v)
                    for n, v in zip(self._measured[k : k + 2], values[k : k + 2], strict=True)
                }
            )
            out += frame(msg.frame_id, payload)
        return bytes(out)

    def decode(
        self, can_id: int, data: bytes
    ) -> dict[str, float] | tuple[NodeStatus, int, int] | None:
        """Actuator values by name, (status, tick, release count byte) for STATUS, or None.

        Parameters
        ----------
        can_id : int
            CAN identifier of the bench frame.
        data : bytes
            Its payload.

        Returns
        -------
        dict of str to float, or (NodeStatus, int, int), or None
            Decoded actuator signals of an ACTUATORS frame; for the STATUS frame the node status,
            the firmware tick it refers to and the low byte of the node's release counter (see
            :func:`unwrap_count`); ``None`` for any other identifier.
        """
        if can_id == BENCH_STATUS_ID:
            sig = self.db.get_message_by_frame_id(can_id).decode(data)
            status = NodeStatus(
                bool(sig["safe"]), bool(sig["have_complete"]), int(sig["incomplete"])
            )
            return status, int(sig["tick"]), int(sig["released"])
        if BENCH_ACTUATOR_BASE_ID <= can_id < BENCH_ACTUATOR_BASE_ID + 0x100:
            return dict(self.db.get_message_by_frame_id(can_id).decode(data))
        return None


def unwrap_count(total: int, low_byte: int) -> int:
    """Extend a counter reported by its low byte, given the last extended value.

    Parameters
    ----------
    total : int
        The extended count so far (0 at start).
    low_byte : int
        The newly reported low byte (0 … 255); the counter must have moved by less than 256
        since ``total`` (a release every cycle, a report every tick: at most one step).

    Returns
    -------
    int
        The extended count, ``>= total``.

    Examples
    --------
    >>> unwrap_count(254, 1)
    257
    """
    return total + ((low_byte - total) & 0xFF)


@dataclass
class StreamSplitter:
    """Split a UART byte stream into MAVLink 2 frames (radio) and bench frames.

    The same rule as ``wnc_demux_push`` in the firmware: a frame starts with 0xFD (length from
    its header) or 0xA5 (length from its dlc); bytes outside frames are counted and dropped.

    Parameters
    ----------
    dropped : int
        Count of bytes dropped outside frames (starts at 0, never decremented).
    bad_crc : int
        Count of bench frames dropped for a wrong CRC-8 (starts at 0, never decremented).
    _buf : bytearray
        Internal: bytes of an incomplete frame carried over to the next :meth:`push`; leave
        at its default (empty).

    Examples
    --------
    >>> s = StreamSplitter()
    >>> s.push(b"\\x00" + frame(0x123, b"\\x01"))  # one stray byte, then a bench frame
    [(6, 'bench', 291, b'\\x01')]
    >>> s.dropped
    1
    """

    dropped: int = 0
    bad_crc: int = 0
    _buf: bytearray = field(default_factory=bytearray)

    def missing(self) -> int:
        """Bytes still to come for the frame begun at the end of the stream (0: none begun).

        Returns
        -------
        int
            The begun frame's length minus the bytes of it received; while its header is still
            incomplete, the shortest frame of its kind minus what came.

        Examples
        --------
        >>> s = StreamSplitter()
        >>> s.push(frame(0x123, b"\\x01\\x02")[:4])  # 0xA5, id, dlc 2: data and CRC to come
        []
        >>> s.missing()
        3
        """
        buf = self._buf
        if not buf:
            return 0
        if buf[0] == MAVLINK2_STX:
            need = 12 + buf[1] + (13 if buf[2] & 0x01 else 0) if len(buf) >= 3 else 12
        else:
            need = 5 + min(buf[3], _MAX_DLC) if len(buf) >= 4 else 5
        return max(need - len(buf), 1)

    def push(self, data: bytes) -> list[tuple[int, str, int, bytes]]:
        """Feed bytes; return the frames they complete, in order.

        Parameters
        ----------
        data : bytes
            Next bytes of the UART stream (any chunking).

        Returns
        -------
        list of (end, kind, can_id, payload)
            ``end``: index in ``data`` of the byte that completed the frame (for time stamps);
            ``kind``: ``"radio"`` (payload = the whole MAVLink 2 frame, can_id 0) or ``"bench"``
            (the CAN id and data bytes).
        """
        carried = len(self._buf)  # bytes of earlier calls at the front of the buffer
        self._buf += data
        buf = self._buf
        done: list[tuple[int, str, int, bytes]] = []
        consumed = 0
        while consumed < len(buf):
            head = buf[consumed]
            if head == MAVLINK2_STX:
                if len(buf) - consumed < 3:
                    break
                need = 12 + buf[consumed + 1] + (13 if buf[consumed + 2] & 0x01 else 0)
                if len(buf) - consumed < need:
                    break
                done.append((consumed + need - 1 - carried, "radio", 0,
                             bytes(buf[consumed : consumed + need])))  # fmt: skip
            elif head == BENCH_STX:
                if len(buf) - consumed < 4:
                    break
                dlc = min(buf[consumed + 3], _MAX_DLC)
                need = 5 + dlc
                if len(buf) - consumed < need:
                    break
                body = bytes(buf[consumed + 1 : consumed + 4 + dlc])
                if crc8(body) == buf[consumed + 4 + dlc]:
                    done.append((consumed + need - 1 - carried, "bench", body[0] | body[1] << 8,
                                 body[3:]))  # fmt: skip
                else:
                    self.bad_crc += 1
            else:
                self.dropped += 1
                need = 1
            consumed += need
        del buf[:consumed]
        return done
