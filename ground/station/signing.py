"""The station's signing timestamps (MAVLink 2 signing of the command link, issue 12).

The C transmitter signs each command frame with the link key and a 48-bit timestamp (10 µs
units since 2015-01-01) that it increments by one per frame (``wnc_encode_signed``); the
plant-side decoder accepts a frame only if its timestamp is newer than the last one accepted on
its stream (system id, component id, signing link id = the node description's ``downlink_id``).
What the station must add is MAVLink 2's rule for the first timestamp of a session
("Timestamp handling" of the MAVLink signing guide): start at the larger of the system clock
and a timestamp stored persistently, and store the current one at least once a minute. A
station restarted after its host's clock stepped back (NTP, a wrong RTC) then still signs newer
frames than the board accepted before, instead of being rejected as a replay until the clock has
caught up.

The store is a small text file next to the key file (``<key file>.timestamp``, mode 0600) with
the newest timestamp used on any link signed with that key. Saving keeps the larger of the
file's and the station's value, so two stations sharing a key file never move it back.
"""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass
from pathlib import Path

__all__ = [
    "MAVLINK_EPOCH_S",
    "SAVE_INTERVAL_S",
    "TIMESTAMP_MAX",
    "SigningStateError",
    "StationSigning",
    "TimestampStore",
    "load_timestamp",
    "save_timestamp",
    "start_timestamp",
    "state_path",
    "wall_timestamp",
]

#: 2015-01-01T00:00:00Z in Unix seconds: the epoch of MAVLink 2 signing timestamps.
MAVLINK_EPOCH_S = 1420070400
#: Largest 48-bit timestamp.
TIMESTAMP_MAX = (1 << 48) - 1
#: How often a running station stores its timestamp, s (MAVLink: at least once a minute).
SAVE_INTERVAL_S = 30.0
_HEADER = "# WNC signing timestamp: newest MAVLink 2 signing timestamp used with this key\n"


class SigningStateError(ValueError):
    """A signing-state file that cannot be used; the message is one sentence."""


def wall_timestamp(unix_s: float | None = None) -> int:
    """The system clock as a signing timestamp.

    Parameters
    ----------
    unix_s : float, optional
        Unix time, s (default ``time.time()``).

    Returns
    -------
    int
        10 µs units since 2015-01-01, at least 1.

    Examples
    --------
    >>> wall_timestamp(MAVLINK_EPOCH_S + 1.5)
    150000
    """
    t = time.time() if unix_s is None else unix_s
    return max(round((t - MAVLINK_EPOCH_S) * 1e5), 1)


def state_path(key_path: Path) -> Path:
    """Where the timestamp of key file ``key_path`` is stored.

    Examples
    --------
    >>> state_path(Path("keys/link.key")).as_posix()
    'keys/link.key.timestamp'
    """
    return key_path.with_name(key_path.name + ".timestamp")


def load_timestamp(path: Path) -> int:
    """The stored timestamp, 0 if the file does not exist.

    Parameters
    ----------
    path : pathlib.Path
        The state file (:func:`state_path`).

    Returns
    -------
    int

    Raises
    ------
    SigningStateError
        If the file cannot be read or holds no timestamp (one sentence).
    """
    try:
        text = path.read_text(encoding="ascii")
    except FileNotFoundError:
        return 0
    except (OSError, UnicodeDecodeError) as exc:
        why = exc.strerror if isinstance(exc, OSError) else "not text"
        raise SigningStateError(f"signing timestamp file {path} cannot be read ({why})") from None
    lines = [ln.strip() for ln in text.splitlines() if ln.strip() and not ln.startswith("#")]
    value = int(lines[0]) if len(lines) == 1 and lines[0].isdigit() else -1
    if not 0 <= value <= TIMESTAMP_MAX:
        raise SigningStateError(
            f"signing timestamp file {path} holds no 48-bit timestamp: remove it only if no "
            "board may have accepted frames newer than this host's clock"
        )
    return value


def start_timestamp(path: Path | None, unix_s: float | None = None) -> int:
    """The first timestamp of a session: the larger of the clock and the stored one plus one.

    Parameters
    ----------
    path : pathlib.Path or None
        The state file; None: the clock alone.
    unix_s : float, optional
        Unix time, s (default now).

    Returns
    -------
    int

    Raises
    ------
    SigningStateError
        From :func:`load_timestamp`, or when the stored timestamp leaves no 48-bit room.
    """
    stored = load_timestamp(path) if path is not None else 0
    ts = max(wall_timestamp(unix_s), stored + 1)
    if ts > TIMESTAMP_MAX:
        raise SigningStateError(f"signing timestamp file {path} is at the 48-bit limit")
    return ts


def save_timestamp(path: Path, timestamp: int) -> int:
    """Store ``timestamp`` unless the file already holds a newer one (atomic, mode 0600).

    Parameters
    ----------
    path : pathlib.Path
        The state file.
    timestamp : int
        The newest timestamp used (the transmitter's next one minus one is enough; the next
        one is stored, which costs nothing).

    Returns
    -------
    int
        The value the file holds afterwards.

    Raises
    ------
    OSError
        If the file cannot be written.
    SigningStateError
        If the existing file is unreadable (:func:`load_timestamp`).
    """
    value = max(int(timestamp), load_timestamp(path))
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
    try:
        os.write(fd, f"{_HEADER}{value}\n".encode("ascii"))
        os.fsync(fd)  # a power cut must not leave an older value than the frames on the air
    finally:
        os.close(fd)
    os.replace(tmp, path)
    return value


@dataclass(frozen=True)
class StationSigning:
    """How a station signs its commands.

    Attributes
    ----------
    key : bytes
        The 32-byte link key (:func:`ground.protocol.link_key.load_key`).
    first_timestamp : int
        Timestamp of the session's first frame (:func:`start_timestamp`).
    state : pathlib.Path or None
        The state file the timestamp is stored in (None: not stored, e.g. a test).
    key_file : pathlib.Path or None
        The key file it was read from (for the record: the path, never the key).
    """

    key: bytes
    first_timestamp: int
    state: Path | None = None
    key_file: Path | None = None

    @classmethod
    def from_key_file(cls, key_path: Path, unix_s: float | None = None) -> StationSigning:
        """Read the key and the stored timestamp of ``key_path``.

        Parameters
        ----------
        key_path : pathlib.Path
            The link key file.
        unix_s : float, optional
            Unix time, s (default now).

        Returns
        -------
        StationSigning

        Raises
        ------
        ground.protocol.link_key.KeyFileError, SigningStateError
            One sentence each.
        """
        from ground.protocol.link_key import load_key

        key = load_key(key_path)
        state = state_path(key_path)
        return cls(key, start_timestamp(state, unix_s), state, key_path)


class TimestampStore:
    """Stores a running station's timestamp at most every ``interval_s`` (and at the end).

    Parameters
    ----------
    path : pathlib.Path
        The state file.
    interval_s : float
        Shortest time between two saves, s.
    """

    def __init__(self, path: Path, interval_s: float = SAVE_INTERVAL_S) -> None:
        self.path = path
        self.interval_s = interval_s
        self._next_s = -math.inf
        self.failed = False

    def save(self, timestamp: int, now_s: float, force: bool = False) -> str | None:
        """Store ``timestamp`` if due (or ``force``).

        Parameters
        ----------
        timestamp : int
            The transmitter's next timestamp.
        now_s : float
            Station time, s.
        force : bool
            Save even if the interval has not passed (the end of a run).

        Returns
        -------
        str or None
            One sentence if this save failed and none failed before, else None.
        """
        if not force and now_s < self._next_s:
            return None
        self._next_s = now_s + self.interval_s
        try:
            save_timestamp(self.path, timestamp)
        except (OSError, SigningStateError) as exc:
            first = not self.failed
            self.failed = True
            why = exc.strerror if isinstance(exc, OSError) else str(exc)
            return f"cannot store the signing timestamp in {self.path} ({why})" if first else None
        return None
