"""The link key file: the MAVLink 2 signing secret shared by the ground station and the firmware.

One file holds one 32-byte secret. ``wnc keys new`` writes it (mode 0600); the firmware's
configuration-header generator (:mod:`ground.protocol.node_config`, ``--key``) compiles it into
the images that verify signed commands (Mega 2560, PIC32, the emulated node), and the ground
station signs its command frames with it. The format (TOML, so that a person can read what the
file is; the secret itself is opaque)::

    # WNC link key (MAVLink 2 signing secret of the command link). Keep it secret.
    format = "wnc-link-key"
    version = 1
    key = "<64 hexadecimal digits: the 32-byte secret>"

The reader refuses, with one sentence naming the file and the problem: a missing file, a file
that group or other users may read or write (as ssh refuses a private key), text that is not
TOML, another ``format``/``version``, and a ``key`` that is not 64 hex digits.
"""

from __future__ import annotations

import os
import secrets
import stat
import tomllib
from pathlib import Path

__all__ = [
    "DEFAULT_KEY_PATH",
    "FORMAT",
    "KEY_BYTES",
    "KEY_ENV",
    "VERSION",
    "KeyFileError",
    "default_key_path",
    "load_key",
    "write_key",
]

#: Length of the MAVLink 2 signing secret, bytes.
KEY_BYTES = 32
#: Value of the ``format`` field.
FORMAT = "wnc-link-key"
#: Value of the ``version`` field.
VERSION = 1
#: The key file the build and the ground station use when nothing else is named: outside
#: ``build/`` on purpose, so that ``make clean`` does not replace the key of flashed boards.
DEFAULT_KEY_PATH = Path(__file__).resolve().parents[2] / "keys" / "link.key"
#: Environment variable naming another key file (the build and the ground station read it).
KEY_ENV = "WNC_KEY_FILE"


class KeyFileError(ValueError):
    """A key file that cannot be used; the message is one sentence naming file and problem."""


def default_key_path() -> Path:
    """The key file in use: ``$WNC_KEY_FILE`` if set and not empty, else :data:`DEFAULT_KEY_PATH`.

    Returns
    -------
    pathlib.Path
    """
    env = os.environ.get(KEY_ENV, "")
    return Path(env) if env else DEFAULT_KEY_PATH


def _render(key: bytes) -> str:
    return (
        "# WNC link key (MAVLink 2 signing secret of the command link). Keep it secret:\n"
        "# whoever has it can command the plant. Made by `wnc keys new`.\n"
        f'format = "{FORMAT}"\n'
        f"version = {VERSION}\n"
        f'key = "{key.hex()}"\n'
    )


def write_key(path: Path, key: bytes | None = None, *, force: bool = False) -> bytes:
    """Write a key file with mode 0600 (created so; never readable by others, not even briefly).

    Parameters
    ----------
    path : pathlib.Path
        File to write; its directory is created (mode 0700) if missing.
    key : bytes, optional
        The 32-byte secret; default a fresh one from :func:`secrets.token_bytes`.
    force : bool
        Replace an existing file (default: refuse).

    Returns
    -------
    bytes
        The secret written.

    Raises
    ------
    KeyFileError
        If the file exists and ``force`` is false, or the key is not 32 bytes.
    OSError
        If the file cannot be written.
    """
    key = secrets.token_bytes(KEY_BYTES) if key is None else bytes(key)
    if len(key) != KEY_BYTES:
        raise KeyFileError(f"a link key has {KEY_BYTES} bytes, not {len(key)}")
    path = Path(path)
    if path.exists() and not force:
        raise KeyFileError(
            f"key file {path} exists; pass --force to replace it (boards flashed with the old"
            " key then reject the commands until they are rebuilt and flashed)"
        )
    path.parent.mkdir(mode=0o700, parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
    try:
        os.fchmod(fd, 0o600)  # the umask cannot widen it, and an old tmp file is narrowed
        os.write(fd, _render(key).encode())
    finally:
        os.close(fd)
    os.replace(tmp, path)
    return key


def load_key(path: Path | None = None) -> bytes:
    """Read and check a key file.

    Parameters
    ----------
    path : pathlib.Path, optional
        The file; default :func:`default_key_path`.

    Returns
    -------
    bytes
        The 32-byte secret.

    Raises
    ------
    KeyFileError
        One sentence: missing file, permissions wider than 0600, not TOML, wrong format or
        version, or a key that is not 64 hexadecimal digits.
    """
    path = default_key_path() if path is None else Path(path)
    try:
        st = path.stat()
    except FileNotFoundError:
        raise KeyFileError(
            f"key file {path} not found: create it with `wnc keys new {path}`"
        ) from None
    except OSError as exc:
        raise KeyFileError(f"key file {path} cannot be read ({exc.strerror})") from None
    if not stat.S_ISREG(st.st_mode):
        raise KeyFileError(f"key file {path} is not a regular file")
    mode = stat.S_IMODE(st.st_mode)
    if mode & 0o077:
        raise KeyFileError(
            f"key file {path} has mode {mode:04o}, open to other users: run `chmod 600 {path}`"
            " (and make a new key if others may have read it)"
        )
    try:
        raw = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        reason = exc.strerror if isinstance(exc, OSError) else "not a TOML key file"
        raise KeyFileError(f"key file {path} is unreadable: {reason}") from None
    if raw.get("format") != FORMAT or raw.get("version") != VERSION:
        raise KeyFileError(
            f"key file {path} is not a {FORMAT} version {VERSION} file (format ="
            f" {raw.get('format')!r}, version = {raw.get('version')!r})"
        )
    text = raw.get("key")
    text = text if isinstance(text, str) else ""
    try:
        key = bytes.fromhex(text)
    except ValueError:
        key = b""
    if len(key) != KEY_BYTES or len(text) != 2 * KEY_BYTES:
        raise KeyFileError(
            f"key file {path}: key must be {2 * KEY_BYTES} hexadecimal digits"
            f" ({KEY_BYTES} bytes)"
        )
    return key
