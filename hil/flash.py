"""Write a firmware image to an Arduino board through its serial bootloader, with avrdude.

The board table lives in ``hil/data/boards.toml``. This module checks the image against the
board before anything is sent (:func:`hil.image.check_image`), builds the exact avrdude command
(so ``--dry-run`` can show it), runs it, and turns avrdude's failure messages into plain words:
a user at the bench should learn *what to do*, not just that "stk500_recv(): programmer is not
responding".
"""

from __future__ import annotations

import shutil
import subprocess
import tomllib
from dataclasses import dataclass
from pathlib import Path

from hil.image import ImageError, check_image

__all__ = ["BOARDS", "Board", "FlashError", "FlashResult", "avrdude_command", "explain", "flash"]

_BOARDS_FILE = Path(__file__).resolve().parent / "data" / "boards.toml"


@dataclass(frozen=True)
class Board:
    """Programmer settings of one board (see ``hil/data/boards.toml``).

    Parameters
    ----------
    name : str
        Table name in the board file (``"uno"``, ``"mega2560"``), the ``--board`` value.
    description : str
        Human-readable description.
    mcu : str
        MCU name for simavr and avr-gcc (``"atmega328p"``).
    avrdude_part : str
        avrdude part id (``-p``, e.g. ``"m328p"``).
    programmer : str
        avrdude programmer id of the bootloader's protocol (``-c``, e.g. ``"arduino"``).
    baud : int
        Default bootloader baud rate, in bit/s.
    f_cpu_hz : int
        CPU clock, in Hz.
    bootloader_start : int
        Byte address of the bootloader in flash (the image must end below it).
    """

    name: str
    description: str
    mcu: str
    avrdude_part: str
    programmer: str
    baud: int
    f_cpu_hz: int
    bootloader_start: int


def _load_boards() -> dict[str, Board]:
    with _BOARDS_FILE.open("rb") as fh:
        raw = tomllib.load(fh)
    return {
        name: Board(
            name=name,
            description=entry["description"],
            mcu=entry["mcu"],
            avrdude_part=entry["avrdude_part"],
            programmer=entry["programmer"],
            baud=int(entry["baud"]),
            f_cpu_hz=int(entry["f_cpu_hz"]),
            bootloader_start=int(entry["bootloader_start"]),
        )
        for name, entry in raw.items()
    }


BOARDS: dict[str, Board] = _load_boards()


class FlashError(RuntimeError):
    """Flashing failed; ``str(err)`` is the plain-words explanation, ``.log`` avrdude's output.

    Parameters
    ----------
    message : str
        Plain-words explanation (:func:`explain`, or why avrdude was not run).
    log : str
        avrdude's combined stdout and stderr (empty if it did not run).
    command : list of str
        The command line that ran (empty if none did).
    """

    def __init__(self, message: str, log: str, command: list[str]) -> None:
        super().__init__(message)
        self.log = log
        self.command = command


@dataclass(frozen=True)
class FlashResult:
    """A successful write: the command that ran and avrdude's output.

    Parameters
    ----------
    command : list of str
        The avrdude command line (:func:`avrdude_command`).
    log : str
        avrdude's combined stdout and stderr.
    bytes_written : int or None
        Flash bytes avrdude reports written, or ``None`` if its output did not say.
    """

    command: list[str]
    log: str
    bytes_written: int | None


def avrdude_command(
    board: str, port: str, image: Path, *, avrdude: str = "avrdude", baud: int | None = None
) -> list[str]:
    """The avrdude command line that writes and verifies ``image`` on ``board`` at ``port``.

    ``-D`` keeps avrdude from sending a chip erase, which the Arduino bootloaders do not
    implement (they erase page by page while writing); verification after writing is avrdude's
    default and is kept on.

    Parameters
    ----------
    board : str
        Board name, a key of :data:`BOARDS`.
    port : str
        Serial port of the board (``/dev/ttyACM0``, or a pseudo-terminal for the simulated
        board).
    image : pathlib.Path
        Intel HEX image to write.
    avrdude : str
        avrdude executable.
    baud : int, optional
        Bootloader baud rate in bit/s (default: the board's).

    Returns
    -------
    list of str
        The argument vector, program first.

    Raises
    ------
    KeyError
        Unknown board (the message lists the known ones).

    Examples
    --------
    >>> " ".join(avrdude_command("uno", "/dev/ttyACM0", Path("fw.hex")))
    'avrdude -p m328p -c arduino -P /dev/ttyACM0 -b 115200 -D -U flash:w:fw.hex:i'
    """
    try:
        b = BOARDS[board]
    except KeyError:
        raise KeyError(f"unknown board {board!r}; known: {', '.join(sorted(BOARDS))}") from None
    return [
        avrdude,
        "-p", b.avrdude_part,
        "-c", b.programmer,
        "-P", port,
        "-b", str(baud or b.baud),
        "-D",
        "-U", f"flash:w:{image}:i",
    ]  # fmt: skip


# (substring of avrdude's output, explanation); first match wins, most specific first.
_EXPLANATIONS: tuple[tuple[str, str], ...] = (
    (
        "permission denied",
        "No permission to open the serial port. Add yourself to the 'dialout' "
        "group (sudo usermod -aG dialout $USER, then log in again) or run with sufficient rights.",
    ),
    (
        "no such file or directory",
        "The serial port does not exist. Is the board plugged in? "
        "List candidates with: ls /dev/ttyUSB* /dev/ttyACM*",
    ),
    (
        "device or resource busy",
        "Another program holds the serial port (a serial monitor, "
        "`wnc hil run`, ModemManager). Close it and try again.",
    ),
    (
        "verification mismatch",
        "The image was written but reading it back gave different bytes. "
        "Retry once; if it persists the flash may be worn or the image overlaps the bootloader.",
    ),
    (
        "verification error",
        "The image was written but reading it back gave different bytes. "
        "Retry once; if it persists the flash may be worn or the image overlaps the bootloader.",
    ),
    (
        "expected signature",
        "The chip on the other end is not the one this board type expects. "
        "Check --board (uno = ATmega328P, mega2560 = ATmega2560).",
    ),
    (
        "not in sync",
        "The bootloader did not answer. Check --board and the port, press reset "
        "just before flashing if auto-reset is disabled, and make sure nothing else drives RX/TX.",
    ),
    (
        "not responding",
        "The bootloader did not answer. Check --board and the port, press reset "
        "just before flashing if auto-reset is disabled, and make sure nothing else drives RX/TX.",
    ),
    ("timeout", "The bootloader stopped answering. Check the cable and the baud rate."),
    (
        "can't open input file",
        "The image file cannot be read. Check the path (an Intel HEX "
        "file, as `make firmware` writes to build/firmware/).",
    ),
    ("invalid", "avrdude rejected the image file or an option; see its output below."),
)


def explain(log: str) -> str:
    """Plain-words explanation of an avrdude failure from its combined output.

    Parameters
    ----------
    log : str
        avrdude's combined stdout and stderr; matched case-insensitively against known
        messages, most specific first.

    Returns
    -------
    str
        What to do; a generic sentence when no known message matches.

    Examples
    --------
    >>> explain("avrdude: stk500_recv(): programmer is not responding")[:30]
    'The bootloader did not answer.'
    """
    low = log.lower()
    for needle, text in _EXPLANATIONS:
        if needle in low:
            return text
    return "avrdude failed; its output follows."


def _bytes_written(log: str) -> int | None:
    for line in log.splitlines():
        words = line.replace("avrdude:", "").split()
        if len(words) >= 4 and words[1:4] == ["bytes", "of", "flash"] and "written" in line:
            return int(words[0])
    return None


def flash(
    board: str,
    port: str,
    image: Path,
    *,
    avrdude: str = "avrdude",
    baud: int | None = None,
    timeout_s: float = 120.0,
) -> FlashResult:
    """Write and verify ``image``; raise :class:`FlashError` with an explanation on failure.

    Success is decided from avrdude's report, not only its exit code: on a pseudo-terminal
    (the simulated board) avrdude ends with a harmless modem-control ioctl error.

    Parameters
    ----------
    board : str
        Board name, a key of :data:`BOARDS`.
    port : str
        Serial port of the board.
    image : pathlib.Path
        Intel HEX image to write.
    avrdude : str
        avrdude executable (looked up on ``PATH``).
    baud : int, optional
        Bootloader baud rate in bit/s (default: the board's).
    timeout_s : float
        Wall-clock limit for avrdude, in s.

    Returns
    -------
    FlashResult

    Raises
    ------
    FlashError
        If the image does not pass :func:`hil.image.check_image` for the board (missing, not
        Intel HEX, bad checksum, too large, built for another MCU), avrdude is not installed,
        does not finish within
        ``timeout_s``, fails, or finishes without verifying the flash.
    KeyError
        Unknown board.
    """
    image = Path(image)
    try:
        check_image(image, BOARDS[board])
    except ImageError as exc:
        raise FlashError(str(exc), "", []) from None
    if shutil.which(avrdude) is None:
        raise FlashError(
            f"{avrdude!r} not found; install it (Debian: apt-get install avrdude, or `make setup`)",
            "",
            [],
        )
    cmd = avrdude_command(board, port, image, avrdude=avrdude, baud=baud)
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout_s, check=False)
    except subprocess.TimeoutExpired as exc:
        log = (exc.stdout or "") + (exc.stderr or "") if isinstance(exc.stdout, str) else ""
        raise FlashError(f"avrdude did not finish within {timeout_s:.0f} s", log, cmd) from None
    log = proc.stdout + proc.stderr
    written = _bytes_written(log)
    verified = "bytes of flash verified" in log
    if proc.returncode != 0 and not (written and verified and "error" not in _tail(log)):
        raise FlashError(explain(log), log, cmd)
    if not verified:
        raise FlashError("avrdude finished without verifying the flash", log, cmd)
    return FlashResult(command=cmd, log=log, bytes_written=written)


def _tail(log: str) -> str:
    """avrdude's lines after the verification report, lower case, without the pty ioctl noise."""
    after = log.lower().split("bytes of flash verified", 1)[-1]
    return "\n".join(line for line in after.splitlines() if "tiocm" not in line)
