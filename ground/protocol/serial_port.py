"""Opening the serial port of a radio module: a device or a pty, raw, non-blocking, exclusive.

One opener for both ends of a live link: the station's radio port (:mod:`ground.station.port`)
and the ports of the radio bridge (:mod:`emulator.radio.bridge`). It lives in the protocol layer
because that is the one layer both may import (docs/architecture.md).
"""

from __future__ import annotations

import os
from typing import Any

__all__ = ["SerialPortError", "open_serial_port"]


class SerialPortError(ValueError):
    """The port cannot be used; the message is one sentence naming the path."""


def open_serial_port(path: str, baud: int, label: str = "") -> Any:
    """Open a serial device or pty: raw (pyserial's termios set-up), non-blocking, exclusive.

    Parameters
    ----------
    path : str
        Device path (``/dev/ttyUSB0``, ``/dev/pts/7``, ...).
    baud : int
        Baud rate set on the device (ignored by ptys).
    label : str
        Words before the path in messages (``"radio port "``).

    Returns
    -------
    serial.Serial
        The open port (``fileno()`` is its non-blocking descriptor); the caller closes it.

    Raises
    ------
    SerialPortError
        If the path does not exist, cannot be opened, is not a tty, or is busy (pyserial's
        exclusive lock) or cannot be configured.
    """
    import serial  # pyserial: termios set-up (raw, baud) and the exclusive lock (flock)

    if not os.path.exists(path):
        raise SerialPortError(f"{label}{path} does not exist")
    try:
        fd = os.open(path, os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK)
    except OSError as exc:
        raise SerialPortError(f"cannot open {label}{path}: {exc.strerror}") from None
    try:
        is_tty = os.isatty(fd)
    finally:
        os.close(fd)
    if not is_tty:
        raise SerialPortError(f"{label}{path} is not a serial device (not a tty)")
    try:
        return serial.Serial(path, baudrate=baud, timeout=0, exclusive=True)
    except (serial.SerialException, ValueError, OSError) as exc:
        raise SerialPortError(f"{label}{path} is busy or cannot be configured ({exc})") from None
