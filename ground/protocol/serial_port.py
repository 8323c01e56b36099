"""Opening the serial port of a radio module: a device or a pty, raw, non-blocking, exclusive.

One opener for both ends of a live link: the station's radio port (:mod:`ground.station.port`)
and the ports of the radio bridge (:mod:`emulator.radio.bridge`). It lives in the protocol layer
because that is the one layer both may import (docs/architecture.md).
"""

from __future__ import annotations

import errno
import os
from typing import Any

__all__ = ["SerialPortError", "open_error_message", "open_serial_port"]


class SerialPortError(ValueError):
    """The port cannot be used; the message is one sentence naming the path."""


def open_error_message(path: str, exc: OSError, label: str = "") -> str:
    """One sentence for a failed open of a serial device, with what the user can do about it.

    Parameters
    ----------
    path : str
        Device path or pyserial URL that failed to open.
    exc : OSError
        The error (``serial.SerialException`` is one); its ``errno`` picks the advice.
    label : str
        Words before the path (``"radio port "``).

    Returns
    -------
    str
        The message, without a trailing newline.
    """
    code = exc.errno
    if code == errno.ENOENT:
        return (
            f"{label}{path} does not exist: is the board or radio plugged in? "
            "(ls /dev/ttyUSB* /dev/ttyACM* lists the connected ones)"
        )
    if code in (errno.EACCES, errno.EPERM):
        return (
            f"no permission to open {label}{path}: add your user to the 'dialout' group "
            "(sudo usermod -aG dialout $USER, then log in again)"
        )
    if code == errno.EBUSY:
        return f"{label}{path} is busy: close the program that has it open (serial monitor?)"
    return f"cannot open {label}{path}: {exc.strerror or exc}"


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

    try:
        fd = os.open(path, os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK)
    except OSError as exc:
        raise SerialPortError(open_error_message(path, exc, label)) from None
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
