"""The radio's serial port of the station: ``serial:PATH[:BAUD]`` opened raw, non-blocking and
exclusive (an XBee 802.15.4 module in transparent mode, or a pty of ``wnc radio bridge``)."""

from __future__ import annotations

import errno
import os
from dataclasses import dataclass
from typing import Any

from ground.protocol.serial_port import SerialPortError, open_serial_port

__all__ = ["RadioPort", "StationError", "open_radio", "parse_radio", "read_available"]

#: Baud rate when the spec gives none (the node descriptions' radio UART, 250 kbit/s).
DEFAULT_BAUD = 250_000


class StationError(ValueError):
    """Bad input of the station (option, file, port): the message is one sentence for a user."""


@dataclass
class RadioPort:
    """An open serial port.

    Attributes
    ----------
    fd : int
        Non-blocking file descriptor.
    name : str
        The path, for messages.
    handle : object
        The pyserial object that owns ``fd`` (closed by :meth:`close`).
    """

    fd: int
    name: str
    handle: Any

    def close(self) -> None:
        """Close the port (idempotent)."""
        if self.handle is not None:
            self.handle.close()
            self.handle = None


def parse_radio(spec: str) -> tuple[str, int]:
    """``serial:PATH[:BAUD]`` → ``(PATH, BAUD)``.

    Parameters
    ----------
    spec : str
        The ``--radio`` option.

    Returns
    -------
    tuple of (str, int)
        Device path and baud rate (default 250 000).

    Raises
    ------
    StationError
        On another scheme, an empty path or a baud rate that is not a positive integer.

    Examples
    --------
    >>> parse_radio("serial:/dev/ttyUSB0:115200")
    ('/dev/ttyUSB0', 115200)
    >>> parse_radio("serial:/dev/pts/3")
    ('/dev/pts/3', 250000)
    """
    scheme, sep, rest = spec.partition(":")
    if scheme != "serial" or not sep or not rest:
        raise StationError(f"--radio must be serial:PATH[:BAUD], got {spec!r}")
    path, sep, baud_text = rest.partition(":")
    if not path:
        raise StationError(f"--radio must be serial:PATH[:BAUD], got {spec!r}")
    if not sep:
        return path, DEFAULT_BAUD
    if not baud_text.isdigit() or int(baud_text) <= 0:
        raise StationError(f"--radio baud rate must be a positive integer, got {baud_text!r}")
    return path, int(baud_text)


def open_radio(path: str, baud: int) -> RadioPort:
    """Open a serial device or pty: raw, non-blocking, with pyserial's exclusive lock.

    Parameters
    ----------
    path : str
        Device path.
    baud : int
        Baud rate (ignored by ptys).

    Returns
    -------
    RadioPort

    Raises
    ------
    StationError
        If the path does not exist, is not a tty, or is busy or cannot be configured.
    """
    try:
        port = open_serial_port(path, baud, "radio port ")
    except SerialPortError as exc:
        raise StationError(str(exc)) from None
    # Bytes that queued up before we opened the port belong to no cycle we will run: dropped
    # (a backlog of old frames made the receiver re-lock dozens of times at start).
    port.reset_input_buffer()
    return RadioPort(port.fileno(), path, port)


def read_available(fd: int, max_bytes: int = 4096) -> bytes | None:
    """What a non-blocking port holds now: bytes, ``b""`` if nothing, None if it was closed.

    Parameters
    ----------
    fd : int
        Non-blocking file descriptor (a serial device or pty).
    max_bytes : int
        Most bytes read.

    Returns
    -------
    bytes or None
        None on a hang-up (EIO, ENXIO, EBADF, or end of file: the other end went away).
    """
    try:
        data = os.read(fd, max_bytes)
    except BlockingIOError:
        return b""
    except OSError as exc:
        if exc.errno in (errno.EIO, errno.EBADF, errno.ENXIO):
            return None
        raise
    return data if data else None
